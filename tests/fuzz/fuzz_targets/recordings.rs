//! cargo-fuzz target: see [`fuzz::recordings`] for the property.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz::recordings(data));
