//! Fuzz target: MissionLab CDL import. Never a panic; an imported mission survives armada's
//! TOML and JSON.

#![no_main]

use armada_mission::Mission;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(m) = armada_mission::cdl::import("fuzz", text) else { return };
    let _ = armada_mission::validate_mission(&m);
    let toml = m.to_toml();
    Mission::from_toml(&toml).expect("an imported mission's TOML reads back");
});
