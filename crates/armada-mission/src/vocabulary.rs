//! The request vocabulary: the global, task and robot features an operator sets with their
//! option types ([`OptionType`], which the request model's values are of), the task types that
//! can be placed on the map and the runtime mission types (data: `data/vocabulary.toml`).

use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// A feature's option type: how its value is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OptionType {
    /// Pick one of the options (0).
    Toggle,
    /// A slider from 0.1 to 1 (1).
    Slider1,
    /// A slider from 1 to 10 (2).
    Slider10,
    /// A slider from 1 to 100 (3).
    Slider100,
    /// Zones drawn on the map (4).
    Polygons,
    /// Strings (5).
    Strings,
}

impl OptionType {
    /// The number a `.feature.data` file writes.
    pub fn code(self) -> u32 {
        match self {
            OptionType::Toggle => 0,
            OptionType::Slider1 => 1,
            OptionType::Slider10 => 2,
            OptionType::Slider100 => 3,
            OptionType::Polygons => 4,
            OptionType::Strings => 5,
        }
    }

    /// The option type of a `.feature.data` number.
    pub fn from_code(code: u32) -> Option<OptionType> {
        Some(match code {
            0 => OptionType::Toggle,
            1 => OptionType::Slider1,
            2 => OptionType::Slider10,
            3 => OptionType::Slider100,
            4 => OptionType::Polygons,
            5 => OptionType::Strings,
            _ => return None,
        })
    }

    /// A slider's range.
    pub fn slider_range(self) -> Option<(f64, f64)> {
        match self {
            OptionType::Slider1 => Some((0.1, 1.0)),
            OptionType::Slider10 => Some((1.0, 10.0)),
            OptionType::Slider100 => Some((1.0, 100.0)),
            _ => None,
        }
    }

    /// The name as armada's TOML and JSON write it.
    pub fn name(self) -> &'static str {
        match self {
            OptionType::Toggle => "toggle",
            OptionType::Slider1 => "slider1",
            OptionType::Slider10 => "slider10",
            OptionType::Slider100 => "slider100",
            OptionType::Polygons => "polygons",
            OptionType::Strings => "strings",
        }
    }
}

/// Which list a feature belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureScope {
    /// Global features (`global-feature`).
    Global,
    /// Task features and task constraints (`feature`, `task-constraint`).
    Task,
    /// Robot constraints (`robot-constraint`).
    Robot,
}

/// A known feature: one entry of `data/vocabulary.toml`, as MissionLab's mission_expertrc
/// lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Its id in its list: the number a `.feature.data` line gives it.
    pub id: u32,
    /// As requests write it, upper case (`MISSION_STEALTHINESS`).
    pub name: String,
    /// How its value is chosen: the form a request's value of it must take.
    #[serde(rename = "type")]
    pub option_type: OptionType,
    /// For a toggle, its options.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub options: Vec<String>,
    /// The value a new request starts with (an option for a toggle, a number for a slider).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default: Option<toml::Value>,
    /// Whether it can be a hard constraint.
    #[serde(default)]
    pub constraint: bool,
    /// What it means.
    pub description: String,
}

/// A task type the operator can place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskType {
    /// Its name (`InterceptTask`).
    pub name: String,
    /// What it is.
    pub description: String,
}

/// A runtime mission type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionType {
    /// Its name as MissionLab writes it (`NMC`).
    pub name: String,
    /// Its name on armada's command line (`nmc`).
    pub cli: String,
    /// What it is.
    pub description: String,
}

/// The whole vocabulary, each list in the data file's order (the order a new request and the
/// wizard list them in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vocabulary {
    /// The features a request sets once for the whole mission (`global-feature`).
    pub global: Vec<FeatureSpec>,
    /// The features and hard constraints a request sets per task.
    pub task_feature: Vec<FeatureSpec>,
    /// The hardware constraints a request may state per robot (`robot-constraint`).
    pub robot_feature: Vec<FeatureSpec>,
    /// The task types an operator can place on the map.
    pub task: Vec<TaskType>,
    /// Runtime mission types.
    pub mission_type: Vec<MissionType>,
}

impl Vocabulary {
    /// The features of a list.
    pub fn features(&self, scope: FeatureScope) -> &[FeatureSpec] {
        match scope {
            FeatureScope::Global => &self.global,
            FeatureScope::Task => &self.task_feature,
            FeatureScope::Robot => &self.robot_feature,
        }
    }

    /// The feature of that name in a list.
    pub fn feature(&self, scope: FeatureScope, name: &str) -> Option<&FeatureSpec> {
        self.features(scope).iter().find(|f| f.name == name)
    }

    /// The task type of that name.
    pub fn task_type(&self, name: &str) -> Option<&TaskType> {
        self.task.iter().find(|t| t.name == name)
    }
}

/// The built-in vocabulary.
pub fn vocabulary() -> &'static Vocabulary {
    static VOCABULARY: OnceLock<Vocabulary> = OnceLock::new();
    VOCABULARY.get_or_init(|| {
        // Compiled in and checked by the test `builtin_vocabulary_is_sound`: cannot fail.
        #[allow(clippy::expect_used)]
        toml::from_str(include_str!("../data/vocabulary.toml")).expect("built-in vocabulary.toml is valid")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    #[test]
    fn builtin_vocabulary_is_sound() {
        let v: Vocabulary = toml::from_str(include_str!("../data/vocabulary.toml")).unwrap();
        for scope in [FeatureScope::Global, FeatureScope::Task, FeatureScope::Robot] {
            let list = v.features(scope);
            let ids: BTreeSet<u32> = list.iter().map(|f| f.id).collect();
            assert_eq!(ids.len(), list.len(), "{scope:?} ids are unique");
            for f in list {
                assert_eq!(
                    f.option_type == OptionType::Toggle,
                    !f.options.is_empty(),
                    "{}: toggles and only toggles list options",
                    f.name
                );
                if let (OptionType::Toggle, Some(d)) = (f.option_type, &f.default) {
                    assert!(f.options.iter().any(|o| Some(o.as_str()) == d.as_str()), "{}", f.name);
                }
            }
        }
    }

    #[test]
    fn fig8_features_have_figure_ids() {
        let v = vocabulary();
        assert_eq!(v.feature(FeatureScope::Global, "Aggressiveness").unwrap().id, 2);
        assert_eq!(v.feature(FeatureScope::Task, "MISSION_STEALTHINESS").unwrap().id, 1);
        assert!(v.task_type("InterceptTask").is_some());
    }
}
