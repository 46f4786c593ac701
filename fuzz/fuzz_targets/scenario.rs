#![no_main]
//! `cargo +nightly fuzz run scenario`: the scenario reader and validator.

include!("common.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| scenario(data));
