//! The query: what retrieval looks for. A case kind, and features with the values asked for,
//! built from a request's task, from a runtime mission type, or from `KEY=VALUE` pairs.

use crate::case::{CaseKind, IndexValue};
use crate::features;
use armada_mission::request::{Feature, FeatureValue, Task};
use std::collections::BTreeMap;

/// A `KEY=VALUE` word of [`Query::from_pairs`] that is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PairError {
    /// The word has no `=`.
    #[error("expected KEY=VALUE, found {pair:?}")]
    NoEquals {
        /// The word as given.
        pair: String,
    },
    /// The key or the value is blank.
    #[error("expected KEY=VALUE with both given, found {pair:?}")]
    Blank {
        /// The word as given.
        pair: String,
    },
}

/// What retrieval looks for.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Query {
    /// Only cases of this kind (any kind when none).
    pub kind: Option<CaseKind>,
    /// The features asked for. A feature not asked for does not count either way.
    pub features: BTreeMap<String, IndexValue>,
}

impl Query {
    /// A query for cases of a kind, asking nothing yet.
    pub fn new(kind: Option<CaseKind>) -> Query {
        Query { kind, features: BTreeMap::new() }
    }

    /// The query with one more feature asked for (`*` asks nothing and is dropped).
    pub fn with(mut self, feature: impl Into<String>, value: IndexValue) -> Query {
        let feature = feature.into();
        if value == IndexValue::Any {
            self.features.remove(&feature);
        } else {
            self.features.insert(feature, value);
        }
        self
    }

    /// The features asked, `NAME=VALUE` in the tree's priority order (then by name), and the
    /// kind: `task: Task=InterceptTask ENVIRONMENT=AIR`.
    pub fn describe(&self) -> String {
        let mut asked: Vec<(&String, &IndexValue)> = self.features.iter().collect();
        let order = |n: &str| features::LEVELS.iter().position(|l| *l == n).unwrap_or(features::LEVELS.len());
        asked.sort_by(|a, b| order(a.0).cmp(&order(b.0)).then(a.0.cmp(b.0)));
        let kind = self.kind.map_or_else(|| "any kind".to_string(), |k| k.to_string());
        let words: Vec<String> = asked.iter().map(|(k, v)| format!("{k}={v}")).collect();
        if words.is_empty() { format!("{kind}: anything") } else { format!("{kind}: {}", words.join(" ")) }
    }

    /// The query for a task of a request: the task case of its type, with its features (a
    /// toggle's chosen option, a slider's value) and its hard constraints (which win over a
    /// feature of the same name), for a mission of `robots` robots.
    pub fn for_task(task: &Task, robots: usize) -> Query {
        let mut q = Query::new(Some(CaseKind::Task)).with(features::TASK, IndexValue::symbol(&task.name));
        let constraints = task.constraints.iter().flatten();
        for f in task.features.iter().chain(constraints) {
            if let Some(v) = feature_value(f) {
                q = q.with(features::canonical_feature(&f.name), v);
            }
        }
        q.with(features::NUMBER_OF_ROBOTS, IndexValue::Number(robots as f64))
    }

    /// The query for the runtime bidder case of a mission type (`NMC` or its command-line
    /// name `nmc` ...).
    pub fn runtime_bidder(mission_type: &str) -> Query {
        Query::runtime(CaseKind::RuntimeBidder, mission_type)
    }

    /// The query for the runtime leader case of a mission type.
    pub fn runtime_leader(mission_type: &str) -> Query {
        Query::runtime(CaseKind::RuntimeLeader, mission_type)
    }

    fn runtime(kind: CaseKind, mission_type: &str) -> Query {
        let mission = features::canonical_symbol(features::MISSION, mission_type);
        Query::new(Some(kind)).with(features::MISSION, IndexValue::symbol(mission))
    }

    /// A query from `KEY=VALUE` words: names and toggle options are matched to the
    /// vocabulary ignoring case (`environment=surface` asks `ENVIRONMENT = SURFACE`), numbers
    /// are numbers. A word without `=` is an error naming it.
    pub fn from_pairs<'a>(
        kind: Option<CaseKind>,
        pairs: impl IntoIterator<Item = &'a str>,
    ) -> Result<Query, PairError> {
        let mut q = Query::new(kind);
        for pair in pairs {
            let Some((k, v)) = pair.split_once('=') else {
                return Err(PairError::NoEquals { pair: pair.to_string() });
            };
            let (k, v) = (k.trim(), v.trim());
            if k.is_empty() || v.is_empty() {
                return Err(PairError::Blank { pair: pair.to_string() });
            }
            let name = features::canonical_feature(k);
            let value = match IndexValue::parse(v) {
                IndexValue::Symbol(s) => IndexValue::Symbol(features::canonical_symbol(&name, &s)),
                other => other,
            };
            q = q.with(name, value);
        }
        Ok(q)
    }
}

/// The index value of a request feature: a toggle's chosen option or a slider's number; zones
/// and strings are not index features.
fn feature_value(f: &Feature) -> Option<IndexValue> {
    match &f.value {
        FeatureValue::Toggle { .. } => f.value.chosen().map(IndexValue::symbol),
        FeatureValue::Slider { value, .. } => Some(IndexValue::Number(*value)),
        FeatureValue::Polygons { .. } | FeatureValue::Strings { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armada_mission::request::feature_data;

    #[test]
    fn a_fig8_task_asks_its_type_features_and_constraints() {
        let text = "overlay shore_ovl\ncnp CNP_MODE_PERMISSION\n\
            task 2 \"InterceptTask\"\ncoordinate 410.88 254.08\n\
            feature 0 0.00 4 0 \"ENVIRONMENT\"\noption 0 \"AIR\"\noption 1 \"SURFACE\"\noption 2 \"UNDERWATER\"\noption 3 \"GROUND\"\n\
            feature 1 1.00 2 0 \"MISSION_STEALTHINESS\"\noption 0 \"STEALTHY\"\noption 1 \"NOT_STEALTHY\"\n\
            task-constraints 2 1 \"InterceptTask\"\n\
            task-constraint 0 1.00 4 0 \"ENVIRONMENT\"\noption 0 \"AIR\"\noption 1 \"SURFACE\"\noption 2 \"UNDERWATER\"\noption 3 \"GROUND\"\n";
        let request = feature_data::parse(text).unwrap();
        let q = Query::for_task(&request.tasks[0], 1);
        assert_eq!(q.kind, Some(CaseKind::Task));
        let asked: Vec<String> = q.features.iter().map(|(k, v)| format!("{k}={v}")).collect();
        // The constraint (SURFACE) wins over the feature (AIR).
        assert_eq!(
            asked,
            [
                "ENVIRONMENT=SURFACE",
                "MISSION_STEALTHINESS=NOT_STEALTHY",
                "NumberOfRobots=1",
                "Task=InterceptTask"
            ]
        );
    }

    #[test]
    fn pairs_are_matched_to_the_vocabulary() {
        let q = Query::from_pairs(
            None,
            ["task=intercepttask", "Environment=air", "NumberOfRobots=3", "Localization=UseMaps", "EO_IR=*"],
        )
        .unwrap();
        let asked: Vec<String> = q.features.iter().map(|(k, v)| format!("{k}={v}")).collect();
        assert_eq!(
            asked,
            ["ENVIRONMENT=AIR", "Localization=UseMaps", "NumberOfRobots=3", "Task=InterceptTask"]
        );
        assert_eq!(
            Query::from_pairs(None, ["Task"]).map_err(|e| e.to_string()),
            Err("expected KEY=VALUE, found \"Task\"".to_string())
        );
        assert_eq!(
            Query::from_pairs(None, ["Task= "]).map_err(|e| e.to_string()),
            Err("expected KEY=VALUE with both given, found \"Task= \"".to_string())
        );
    }

    #[test]
    fn runtime_queries_accept_either_mission_type_name() {
        assert_eq!(Query::runtime_leader("nmc"), Query::runtime_leader("NMC"));
        assert_eq!(Query::runtime_bidder("track").features["MISSION"], IndexValue::symbol("TARGET_TRACKING"));
    }
}
