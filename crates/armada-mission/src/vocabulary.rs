//! The request vocabulary: the global, task and robot features an operator sets, the task types
//! that can be placed on the map and the runtime mission types (data: `data/vocabulary.toml`).

use crate::request::OptionType;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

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

/// A known feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Its id in its list.
    pub id: u32,
    /// Its name.
    pub name: String,
    /// Its option type.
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

/// The whole vocabulary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vocabulary {
    /// Global features.
    pub global: Vec<FeatureSpec>,
    /// Task features.
    pub task_feature: Vec<FeatureSpec>,
    /// Robot features.
    pub robot_feature: Vec<FeatureSpec>,
    /// Task types.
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
