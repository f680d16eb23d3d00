//! Rehearsing a plan (the paper's "execution rehearsed ... prior to downloading to the actual
//! robots"): the scenario a plan of any design runs in, for every front end alike (`armada
//! simulate`, `armada run`, the server).
//!
//! A pre-mission or hybrid plan runs in the world its tasks imply (`premission`). A runtime
//! plan finds its tasks while it runs, so it runs in its mission type's world (`runtime`): the
//! sea-mines bay with a survey boat for `nmc`, a vessel on the shore map for the others.

mod premission;
mod runtime;

pub use premission::{map_for_overlay, scenario_from_plan};
pub use runtime::{runtime_scenario, runtime_world_text};

use crate::scenario::{Scenario, ScenarioError, ScenarioProblem};
use armada_mission::plan::{Design, Plan};

/// How long a plan's rehearsal runs when nothing else says.
pub const DEFAULT_TIME_LIMIT: f64 = 1800.0;

/// The id a plan's task gets in its rehearsal's world (`task-2` for the plan's task 2): what
/// the metrics and the trace call it, and what repair reads back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct PlanTaskId(pub u32);

impl std::fmt::Display for PlanTaskId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "task-{}", self.0)
    }
}

/// A world task's id that is not a plan task's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected a plan task's id in its rehearsal, task-N, found \"{0}\"")]
pub struct NotAPlanTask(pub String);

impl std::str::FromStr for PlanTaskId {
    type Err = NotAPlanTask;

    fn from_str(s: &str) -> Result<PlanTaskId, NotAPlanTask> {
        s.strip_prefix("task-")
            .and_then(|n| n.parse::<u32>().ok())
            .map(PlanTaskId)
            .ok_or_else(|| NotAPlanTask(s.to_string()))
    }
}

/// Why a plan cannot be rehearsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RehearsalError {
    /// A runtime plan was given where its tasks were to imply the world.
    #[error(
        "a runtime-design plan allocates its tasks while it runs; rehearse it with the scenario of its mission type"
    )]
    RuntimePlan,
    /// The plan's overlay names a built-in map that is not there.
    #[error("no built-in map {0}")]
    NoBuiltinMap(String),
    /// A runtime plan's mission type is not one armada knows.
    #[error("expected a mission type ({expected}), found \"{found}\"")]
    UnknownMissionType {
        /// The plan's mission type.
        found: String,
        /// The mission types, by command-line name.
        expected: String,
    },
    /// A known mission type without a world to rehearse it in.
    #[error("there is no world for mission type {0}")]
    NoWorld(String),
    /// The world and the plan do not fit together.
    #[error("cannot be rehearsed in {0}")]
    World(ScenarioError),
    /// The world its tasks imply does not fit together.
    #[error(transparent)]
    Scenario(#[from] ScenarioProblem),
}

/// The scenario a plan of any design is rehearsed in, its time limit cut to `time_limit`.
pub fn scenario_for_plan(plan: &Plan, time_limit: Option<f64>) -> Result<Scenario, RehearsalError> {
    let mut scenario = match plan.design {
        Design::Runtime => runtime_scenario(plan)?,
        Design::Premission | Design::Hybrid => scenario_from_plan(plan, time_limit)?,
    };
    if let Some(t) = time_limit {
        scenario.time_limit = scenario.time_limit.min(t);
    }
    Ok(scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_task_id_reads_back() {
        assert_eq!(PlanTaskId(3).to_string(), "task-3");
        assert_eq!("task-12".parse::<PlanTaskId>(), Ok(PlanTaskId(12)));
        assert_eq!(
            "clear-mine1".parse::<PlanTaskId>().unwrap_err().to_string(),
            "expected a plan task's id in its rehearsal, task-N, found \"clear-mine1\""
        );
    }
}
