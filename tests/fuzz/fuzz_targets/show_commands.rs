//! cargo-fuzz target: see [`fuzz::show_commands`] for the property.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz::show_commands(data));
