//! Fuzz target: MissionLab `.feature.data` requests. Never a panic; a request that parses and
//! can be written parses back to itself (the writer is lossless), and survives armada's TOML.

#![no_main]

use armada_mission::request::{feature_data, toml_form};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(req) = feature_data::parse(text) else { return };
    if let Ok(written) = feature_data::write(&req) {
        let again = feature_data::parse(&written).expect("the writer's output parses");
        assert_eq!(again, req, "feature-data round trip");
    }
    let _ = toml_form::parse(&toml_form::write(&req));
});
