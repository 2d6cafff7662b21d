//! cargo-fuzz target: see [`fuzz::protocol_binary`] for the property.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz::protocol_binary(data));
