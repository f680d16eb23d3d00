//! The worlds runtime plans are rehearsed in, one per mission type (`data/worlds/`, after the
//! example scenarios `runtime-*.toml`): the sea-mines bay with a survey boat for `nmc`, a
//! vessel making for the pier for `intercept`, a patrolling vessel for `track`, an arriving
//! cargo vessel for `inspect`. The plan's team and FSAs are put in the world.

use super::RehearsalError;
use crate::scenario::{Scenario, ScenarioFile};
use armada_mission::plan::Plan;
use armada_mission::vocabulary::vocabulary;

/// The scenario file of a mission type's world (by command-line name). It names the plan
/// being rehearsed as `plan.json` and its team as `plan.team.toml`.
pub fn runtime_world_text(mission_type: &str) -> Option<&'static str> {
    Some(match mission_type {
        "nmc" => include_str!("../../data/worlds/nmc.toml"),
        "intercept" => include_str!("../../data/worlds/intercept.toml"),
        "track" => include_str!("../../data/worlds/track.toml"),
        "inspect" => include_str!("../../data/worlds/inspect.toml"),
        _ => return None,
    })
}

/// The files the worlds name besides the plan: the example scenarios' survey robots, with the
/// path messages show for them.
fn world_file(path: &str) -> Option<(&'static str, &'static str)> {
    Some(match path {
        "runtime-nmc-survey.team.toml" => (
            "examples/scenarios/runtime-nmc-survey.team.toml",
            include_str!("../../../../examples/scenarios/runtime-nmc-survey.team.toml"),
        ),
        "runtime-nmc-survey.mission.toml" => (
            "examples/scenarios/runtime-nmc-survey.mission.toml",
            include_str!("../../../../examples/scenarios/runtime-nmc-survey.mission.toml"),
        ),
        _ => return None,
    })
}

/// The command-line name of a plan's mission type (`VESSEL_INTERCEPTION` -> `intercept`).
fn mission_type_cli(asked: &str) -> Result<&'static str, RehearsalError> {
    let types = &vocabulary().mission_type;
    types
        .iter()
        .find(|m| m.name.eq_ignore_ascii_case(asked) || m.cli.eq_ignore_ascii_case(asked))
        .map(|m| m.cli.as_str())
        .ok_or_else(|| RehearsalError::UnknownMissionType {
            found: asked.to_string(),
            expected: types.iter().map(|m| m.cli.as_str()).collect::<Vec<_>>().join(", "),
        })
}

/// The scenario of a runtime plan: its mission type's world with the plan's team and FSAs.
pub fn runtime_scenario(plan: &Plan) -> Result<Scenario, RehearsalError> {
    let cli = mission_type_cli(plan.mission_type.as_deref().unwrap_or(""))?;
    let text = runtime_world_text(cli).ok_or_else(|| RehearsalError::NoWorld(cli.to_string()))?;
    let file = match ScenarioFile::parse(text) {
        Ok(file) => file,
        // A built-in file, parsed by this module's tests.
        Err(e) => unreachable!("the built-in world {cli}:{e}"),
    };
    let plan_json = plan.to_json();
    let team_toml = plan.team.to_toml();
    file.resolve(&format!("the {cli} world"), &mut |p| match p {
        "plan.json" => Ok(("plan.json".to_string(), plan_json.clone().into_bytes())),
        "plan.team.toml" => Ok(("the plan's team".to_string(), team_toml.clone().into_bytes())),
        other => world_file(other)
            .map(|(shown, text)| (shown.to_string(), text.as_bytes().to_vec()))
            .ok_or_else(|| format!("the built-in world names \"{other}\", which armada does not have")),
    })
    .map_err(RehearsalError::World)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mission_type_has_a_world_that_parses() {
        for m in &vocabulary().mission_type {
            let text = runtime_world_text(&m.cli).unwrap_or_else(|| panic!("no world for {}", m.cli));
            ScenarioFile::parse(text).unwrap();
        }
    }

    #[test]
    fn an_unknown_mission_type_is_refused_naming_the_known_ones() {
        let e = mission_type_cli("patrol").unwrap_err();
        assert_eq!(
            e.to_string(),
            "expected a mission type (nmc, intercept, track, inspect), found \"patrol\""
        );
        assert_eq!(mission_type_cli("VESSEL_INTERCEPTION"), Ok("intercept"));
    }
}
