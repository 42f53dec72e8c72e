//! The `convert` property of `fuzz/properties.rs` on any bytes (a test replays its reproducers).
#![no_main]

// Each target checks one of the properties.
#[allow(dead_code)]
#[path = "../properties.rs"]
mod properties;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| properties::convert(data));
