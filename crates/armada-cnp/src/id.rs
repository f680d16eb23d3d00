//! The names the Contract Net gives its parties and what they auction: [`AgentId`] and
//! [`TaskId`]. Every other module of the crate speaks of agents and tasks by these, so they
//! live below all of them.

use serde::{Deserialize, Serialize};
use std::fmt;

/// An agent: a robot, or the initiator (the planner, or the runtime leader).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct AgentId(pub u32);

impl fmt::Display for AgentId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "agent {}", self.0)
    }
}

/// A task's id: its id in the request, or its row in a bid matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct TaskId(pub u32);

impl fmt::Display for TaskId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "task {}", self.0)
    }
}
