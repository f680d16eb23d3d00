//! The index features: which features the decision tree branches on and in what order, their
//! default weights, how numbers compare, and how names written loosely are made canonical.
//!
//! Feature names are the request's vocabulary (armada-mission's `data/vocabulary.toml`, from
//! MissionLab's mission_expertrc), plus `Task` (the task type, the first node of MissionLab's
//! decision tree) and `MISSION` (the runtime mission type, mission_expertrc's `MISSION`).

use armada_mission::vocabulary::{FeatureScope, FeatureSpec, OptionType, vocabulary};

/// The task type feature (`InterceptTask` ...), the root of MissionLab's decision tree.
pub const TASK: &str = "Task";
/// The runtime mission type feature (`NMC`, `VESSEL_INTERCEPTION` ...).
pub const MISSION: &str = "MISSION";
/// How many robots a case's mission uses.
pub const NUMBER_OF_ROBOTS: &str = "NumberOfRobots";
/// Where the task is done.
pub const ENVIRONMENT: &str = "ENVIRONMENT";
/// Whether the task must be done unseen.
pub const STEALTH: &str = "MISSION_STEALTHINESS";

/// The decision tree's levels, in priority order: the tree branches on `Task` first, then on
/// the mission type, the environment, stealth, the robot count, the sensors and MISSION_TYPE.
/// Features not listed here are still scored, at the leaves.
pub const LEVELS: &[&str] = &[
    TASK,
    MISSION,
    ENVIRONMENT,
    STEALTH,
    NUMBER_OF_ROBOTS,
    "EO_IR",
    "EO_ESM",
    "SAR",
    "MAD",
    "SONAR",
    "RADAR",
    "CAMERA",
    "MISSION_TYPE",
];

/// The weight a feature has in similarity when a case does not give its own.
///
/// The task type weighs most (mission_expertrc's DEFAULT-TASK-WEIGHT 1.00), then the robot
/// count (its FEATURE-WEIGHT 0.90) and the environment, stealth and MISSION_TYPE (0.80), then
/// each sensor; a feature armada does not know weighs 0.5.
pub fn default_weight(feature: &str) -> f64 {
    match feature {
        TASK | MISSION => 1.0,
        NUMBER_OF_ROBOTS | ENVIRONMENT => 0.9,
        STEALTH | "MISSION_TYPE" => 0.8,
        "EO_IR" | "EO_ESM" | "SAR" | "MAD" | "SONAR" | "RADAR" | "CAMERA" => 0.6,
        _ => 0.5,
    }
}

/// The span over which two numbers of a feature go from the same (similarity 1) to as far
/// apart as the feature allows (similarity 0): the feature's slider range where the
/// vocabulary gives one. None for a feature with no known range; such numbers compare by
/// their relative difference.
pub fn numeric_span(feature: &str) -> Option<f64> {
    let spec = vocab_feature(feature)?;
    let (lo, hi) = spec.option_type.slider_range()?;
    Some(hi - lo)
}

/// The similarity of two numbers of a feature, from 0 to 1.
pub fn number_similarity(span: Option<f64>, a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    let scale = match span {
        Some(s) if s > 0.0 => s,
        _ => a.abs().max(b.abs()).max(1.0),
    };
    (1.0 - d / scale).clamp(0.0, 1.0)
}

/// The vocabulary's feature of that name, among task features first, then globals.
pub fn vocab_feature(name: &str) -> Option<&'static FeatureSpec> {
    let v = vocabulary();
    v.feature(FeatureScope::Task, name).or_else(|| v.feature(FeatureScope::Global, name))
}

/// Every feature name armada knows, for suggestions: `Task`, `MISSION` and the vocabulary's
/// task and global features.
pub fn known_features() -> Vec<&'static str> {
    let v = vocabulary();
    let mut out = vec![TASK, MISSION];
    for f in v.features(FeatureScope::Task).iter().chain(v.features(FeatureScope::Global)) {
        if !out.contains(&f.name.as_str()) {
            out.push(&f.name);
        }
    }
    out
}

/// The canonical spelling of a feature name written loosely (`environment`, `Environment`):
/// the known feature it matches ignoring case, or the name as given.
pub fn canonical_feature(name: &str) -> String {
    known_features()
        .into_iter()
        .find(|k| k.eq_ignore_ascii_case(name))
        .map_or_else(|| name.to_string(), str::to_string)
}

/// The canonical spelling of a symbol value of a feature: the option of the vocabulary's
/// toggle it matches ignoring case (`Surface` is `SURFACE`), a task type or mission type
/// matched the same way, or the value as given.
pub fn canonical_symbol(feature: &str, value: &str) -> String {
    let v = vocabulary();
    let found = match feature {
        TASK => v.task.iter().map(|t| t.name.as_str()).find(|t| t.eq_ignore_ascii_case(value)),
        MISSION => v
            .mission_type
            .iter()
            .find(|m| m.name.eq_ignore_ascii_case(value) || m.cli.eq_ignore_ascii_case(value))
            .map(|m| m.name.as_str()),
        _ => vocab_feature(feature)
            .filter(|f| f.option_type == OptionType::Toggle)
            .and_then(|f| f.options.iter().map(String::as_str).find(|o| o.eq_ignore_ascii_case(value))),
    };
    found.map_or_else(|| value.to_string(), str::to_string)
}

/// The options a feature's value must be one of, where armada knows them: a toggle's options,
/// the task types for `Task`, the mission types for `MISSION`.
pub fn known_symbols(feature: &str) -> Option<Vec<&'static str>> {
    let v = vocabulary();
    match feature {
        TASK => Some(v.task.iter().map(|t| t.name.as_str()).collect()),
        MISSION => Some(v.mission_type.iter().map(|m| m.name.as_str()).collect()),
        _ => vocab_feature(feature)
            .filter(|f| f.option_type == OptionType::Toggle)
            .map(|f| f.options.iter().map(String::as_str).collect()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loosely_written_names_become_the_vocabularys() {
        assert_eq!(canonical_feature("environment"), "ENVIRONMENT");
        assert_eq!(canonical_feature("task"), "Task");
        assert_eq!(canonical_feature("Localization"), "Localization");
        assert_eq!(canonical_symbol("ENVIRONMENT", "Surface"), "SURFACE");
        assert_eq!(canonical_symbol("Task", "intercepttask"), "InterceptTask");
        assert_eq!(canonical_symbol("MISSION", "nmc"), "NMC");
        assert_eq!(canonical_symbol("MISSION", "intercept"), "VESSEL_INTERCEPTION");
        assert_eq!(canonical_symbol("EO_IR", "true"), "True");
        assert_eq!(canonical_symbol("Localization", "usemaps"), "usemaps");
    }

    #[test]
    fn numbers_compare_over_their_sliders_range() {
        assert_eq!(numeric_span(NUMBER_OF_ROBOTS), Some(99.0));
        assert_eq!(number_similarity(Some(99.0), 1.0, 1.0), 1.0);
        assert!((number_similarity(Some(99.0), 1.0, 100.0)).abs() < 1e-12);
        assert_eq!(number_similarity(None, 5.0, 10.0), 0.5);
        assert_eq!(number_similarity(None, 0.0, 0.0), 1.0);
    }

    #[test]
    fn every_level_has_a_weight_from_0_to_1() {
        for l in LEVELS {
            let w = default_weight(l);
            assert!((0.0..=1.0).contains(&w), "{l}");
        }
    }
}
