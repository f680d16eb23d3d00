//! What the simulator's integration tests share: the example scenarios, read as the CLI reads
//! them (the files a scenario names relative to its own directory).

#![allow(clippy::unwrap_used, dead_code)] // tests fail loudly; not every test file uses each

use armada_sim::scenario::{Scenario, ScenarioFile};
use std::path::{Path, PathBuf};

/// The directory of the example scenarios.
pub fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios")
}

/// The example scenario `NAME.toml`, resolved.
pub fn load(name: &str) -> Scenario {
    let dir = examples();
    let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
    ScenarioFile::parse(&text)
        .unwrap()
        .resolve(name, &mut |p| {
            std::fs::read(dir.join(p)).map(|t| (p.to_string(), t)).map_err(|e| e.to_string())
        })
        .unwrap()
}
