//! cargo-fuzz target: see [`fuzz::show_file`] for the property.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz::show_file(data));
