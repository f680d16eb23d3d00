//! The repository's example files, compiled in (by the build script, from `examples/`): the
//! requests (`*.feature.data`), the team (`team.toml`) and the scenarios with the team and
//! mission files they name (`scenarios/`). Experiments read their inputs from here, so they
//! give the same figures from any directory. This module does no IO.

use armada_mission::request::Request;
use armada_mission::team::Team;
use armada_sim::Scenario;
use armada_sim::scenario::ScenarioFile;

include!(concat!(env!("OUT_DIR"), "/builtin_examples.rs"));

/// Every example file: (path under `examples/`, text), sorted by path.
pub fn files() -> &'static [(&'static str, &'static str)] {
    EXAMPLE_FILES
}

/// The text of an example file, by its path under `examples/`.
pub fn file(path: &str) -> Option<&'static str> {
    EXAMPLE_FILES.iter().find(|(p, _)| *p == path).map(|(_, t)| *t)
}

/// Why an example cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExampleError {
    /// No such file among the examples.
    #[error("examples/{path}: no such example file (the examples are {known})")]
    Missing {
        /// The path asked for.
        path: String,
        /// Every example's path, comma-separated.
        known: String,
    },
    /// The file does not read.
    #[error("examples/{path}:{message}")]
    Invalid {
        /// The file's path under `examples/`.
        path: String,
        /// `LINE:COLUMN: what` from the parser; for a scenario, a space and the scenario's own
        /// message (which names its file).
        message: String,
    },
}

fn missing(path: &str) -> ExampleError {
    ExampleError::Missing {
        path: path.to_string(),
        known: EXAMPLE_FILES.iter().map(|(p, _)| *p).collect::<Vec<_>>().join(", "),
    }
}

/// Reads an example scenario (`scenarios/NAME.toml`) and the files it names.
pub fn scenario(path: &str) -> Result<Scenario, ExampleError> {
    let text = file(path).ok_or_else(|| missing(path))?;
    let parsed = ScenarioFile::parse(text)
        .map_err(|e| ExampleError::Invalid { path: path.to_string(), message: e.to_string() })?;
    let dir = match path.rfind('/') {
        Some(i) => &path[..=i],
        None => "",
    };
    let shown = format!("examples/{path}");
    parsed
        .resolve(&shown, &mut |p| {
            let full = format!("{dir}{p}");
            file(&full)
                .map(|t| (format!("examples/{full}"), t.as_bytes().to_vec()))
                .ok_or_else(|| format!("no such example file (the scenario {shown} names \"{p}\")"))
        })
        // The scenario error already names its file; keep its message whole.
        .map_err(|e| ExampleError::Invalid { path: path.to_string(), message: format!(" {e}") })
}

/// Reads an example request (`NAME.feature.data`).
pub fn request(path: &str) -> Result<Request, ExampleError> {
    let text = file(path).ok_or_else(|| missing(path))?;
    armada_mission::request::feature_data::parse(text)
        .map_err(|e| ExampleError::Invalid { path: path.to_string(), message: e.to_string() })
}

/// Reads an example team (`team.toml`).
pub fn team(path: &str) -> Result<Team, ExampleError> {
    let text = file(path).ok_or_else(|| missing(path))?;
    Team::from_toml(text)
        .map_err(|e| ExampleError::Invalid { path: path.to_string(), message: e.to_string() })
}

/// The example requests, by path: every `*.feature.data` at the top of `examples/`.
pub fn request_paths() -> Vec<&'static str> {
    EXAMPLE_FILES
        .iter()
        .map(|(p, _)| *p)
        .filter(|p| !p.contains('/') && p.ends_with(".feature.data"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_experiments_scenarios_the_requests_and_the_team_read() {
        for s in crate::runtime_vs_lesioned::SCENARIOS {
            scenario(s.file).unwrap_or_else(|e| panic!("{e}"));
        }
        assert!(request_paths().len() >= 2, "{:?}", request_paths());
        for p in request_paths() {
            request(p).unwrap_or_else(|e| panic!("{e}"));
        }
        team("team.toml").unwrap();
    }

    #[test]
    fn a_missing_example_names_the_ones_there_are() {
        let e = scenario("scenarios/nope.toml").unwrap_err().to_string();
        assert!(e.starts_with("examples/scenarios/nope.toml: no such example file"), "{e}");
        assert!(e.contains("scenarios/track.toml"), "{e}");
    }
}
