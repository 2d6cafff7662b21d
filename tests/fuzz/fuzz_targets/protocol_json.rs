//! cargo-fuzz target: see [`fuzz::protocol_json`] for the property.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz::protocol_json(data));
