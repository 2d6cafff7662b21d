//! cargo-fuzz target: see [`fuzz::take_reader`] for the property.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz::take_reader(data));
