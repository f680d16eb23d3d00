//! What the simulator's integration tests share: the example scenarios, read as the CLI reads
//! them (the files a scenario names relative to its own directory).

#![allow(clippy::unwrap_used, dead_code)] // tests fail loudly; not every test file uses each

use armada_sim::Metrics;
use armada_sim::scenario::{Scenario, ScenarioFile};
use armada_sim::world::World;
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

/// Runs a scenario step by step, checking at every step that no task has two contractors.
pub fn run_checked(s: Scenario, seed: u64) -> Metrics {
    let mut world = World::new(s, seed).unwrap();
    let mut trace = Vec::new();
    while !world.is_over() {
        world.step(&mut trace, false);
        trace.clear();
        for (task, holders) in world.contractors() {
            assert!(holders.len() <= 1, "seed {seed}, t = {}: task {task} held by {holders:?}", world.time);
        }
    }
    world.finish()
}
