#![no_main]
//! `cargo +nightly fuzz run plan_json`: the plan.json reader.

include!("common.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| plan_json(data));
