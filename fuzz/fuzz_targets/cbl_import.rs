//! Fuzz target: MissionLab `.cbl` case libraries and armada's case documents. Never a panic.

#![no_main]

use armada_cbr::{Case, Timestamp};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let now = Timestamp(1_800_000_000);
    let _ = armada_cbr::cbl::import("fuzz", text, now);
    let _ = Case::from_toml(text, now);
    let _ = Case::from_json(text, now);
});
