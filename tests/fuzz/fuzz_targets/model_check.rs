//! cargo-fuzz target: see [`fuzz::model_check`] for the property.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz::model_check(data));
