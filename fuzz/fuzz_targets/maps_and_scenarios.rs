//! Fuzz target: MissionLab `.ovl` overlays, land box files and scenario files. Never a panic.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = armada_sim::map::parse_overlay("fuzz", text);
    let _ = armada_sim::map::parse_land_boxes(text);
    if let Ok(s) = armada_sim::scenario::ScenarioFile::parse(text) {
        // Files it names are read as the fuzzed text itself.
        let _ = s.resolve("fuzz", &mut |_| Ok(("fuzz".to_string(), text.to_string())));
    }
});
