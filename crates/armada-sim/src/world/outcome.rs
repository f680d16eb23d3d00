//! What a run reports: the trace's records, and at the end the metrics with every task's,
//! robot's and auction's outcome ([`World::finish`]).

use super::World;
use super::entities::{Status, TaskStatus};
use armada_runtime::Event;
use serde::Serialize;

/// One line of a trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum TraceRecord {
    /// A robot's pose and state after a step (asked for with `poses`).
    Pose {
        /// World seconds.
        t: f64,
        /// The robot's id.
        robot: String,
        /// Map x.
        x: f64,
        /// Map y.
        y: f64,
        /// Compass degrees.
        heading: f64,
        /// A fraction of a full tank.
        fuel: f64,
        /// Its FSA's states, outermost first.
        state: Vec<String>,
    },
    /// Something a robot's FSA did.
    Robot {
        /// World seconds.
        t: f64,
        /// The robot's id.
        robot: String,
        /// What its executor reported.
        #[serde(flatten)]
        event: Event,
    },
    /// Something that happened in the world (a fault, a task done, a mine neutralised ...).
    World {
        /// World seconds.
        t: f64,
        /// As the report prints it (`task done: task-2 by uav1`).
        what: String,
    },
}

/// The outcome of a rehearsal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Whether every task was done.
    pub success: bool,
    /// Simulated seconds until the end.
    pub time: f64,
    /// Tasks in the scenario.
    pub tasks_total: usize,
    /// Tasks done.
    pub tasks_done: usize,
    /// Tasks not done: `tasks_total - tasks_done`.
    pub tasks_failed: usize,
    /// Tasks given to another robot during the mission.
    pub reallocations: usize,
    /// Robots lost.
    pub robots_lost: usize,
    /// Messages sent: one per receiver in range, notices and Contract Net messages alike.
    pub messages_sent: usize,
    /// Of those, lost on the way.
    pub messages_lost: usize,
    /// Each task's outcome, in the scenario's order.
    pub tasks: Vec<TaskOutcome>,
    /// Each robot's distance, fuel and end, in the team's order.
    pub robots: Vec<RobotOutcome>,
    /// The tasks auctioned during the mission (a runtime design's), each with how it ended.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub auctions: Vec<AuctionOutcome>,
}

/// How a task auctioned during the mission ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AuctionOutcome {
    /// The leader's numbering of the task.
    pub task: u32,
    /// Its type (EODTask ...).
    pub name: String,
    /// Where it was, when injected.
    pub at: Option<[f64; 2]>,
    /// World seconds when it was injected.
    pub injected: f64,
    /// The robots it was awarded to, in turn.
    pub contractors: Vec<String>,
    /// Why it was auctioned again, each time (a renege and what the reneger lost, a yield, a
    /// contractor presumed lost ...).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub reallocated: Vec<String>,
    /// Whether its contractor reported it done.
    pub done: bool,
    /// Who did it, or why it failed, as the leader's initiator says.
    pub detail: String,
}

/// A task's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskOutcome {
    /// The scenario's id of the task.
    pub id: String,
    /// Done (when, by whom) or failed (why).
    #[serde(flatten)]
    pub status: TaskStatus,
}

/// A robot's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotOutcome {
    /// The robot's id.
    pub id: String,
    /// Map units covered.
    pub distance: f64,
    /// Fuel burnt and leaked, in full tanks.
    pub fuel_used: f64,
    /// A fraction of a full tank.
    pub fuel_left: f64,
    /// Active (the run ended first), finished or lost.
    #[serde(flatten)]
    pub status: Status,
    /// The states it ended in, outermost first.
    pub state: Vec<String>,
}

impl World {
    /// Settles open tasks and auctions at the end and reports the outcome.
    pub fn finish(&mut self) -> Metrics {
        let limit_reached = self.time >= self.scenario.time_limit - 1e-9;
        self.fail_open_tasks(limit_reached);
        self.end_open_auctions(limit_reached);
        let done = self.tasks.iter().filter(|t| matches!(t.status, TaskStatus::Done { .. })).count();
        let failed = self.tasks.len() - done;
        Metrics {
            success: failed == 0,
            time: self.time,
            tasks_total: self.tasks.len(),
            tasks_done: done,
            tasks_failed: failed,
            reallocations: self.reallocations,
            robots_lost: self.robots.iter().filter(|r| r.is_lost()).count(),
            messages_sent: self.radio.sent,
            messages_lost: self.radio.lost,
            tasks: self
                .tasks
                .iter()
                .map(|t| TaskOutcome { id: t.id.clone(), status: t.status.clone() })
                .collect(),
            robots: self
                .robots
                .iter()
                .map(|r| RobotOutcome {
                    id: r.id.to_string(),
                    distance: r.distance,
                    fuel_used: r.fuel_used,
                    fuel_left: r.fuel,
                    status: r.status.clone(),
                    state: r.state_path(),
                })
                .collect(),
            auctions: self.auctions.values().map(|a| a.outcome.clone()).collect(),
        }
    }

    fn fail_open_tasks(&mut self, limit_reached: bool) {
        for t in &mut self.tasks {
            if t.status == TaskStatus::Open {
                let reason = if self.terminated {
                    "the mission was terminated before it was done".to_string()
                } else if limit_reached {
                    format!("not done by the time limit ({} s)", self.scenario.time_limit)
                } else {
                    "no robot was left to do it".to_string()
                };
                t.status = TaskStatus::Failed { reason };
            }
        }
    }

    fn end_open_auctions(&mut self, limit_reached: bool) {
        let everyone_stopped = self.robots.iter().all(|r| r.status != Status::Active);
        for a in self.auctions.values_mut().filter(|a| !a.ended) {
            let end = if self.terminated {
                "the mission was terminated".to_string()
            } else if limit_reached {
                format!("the time limit ({} s) was reached", self.scenario.time_limit)
            } else if everyone_stopped {
                "no robot was left running".to_string()
            } else {
                "the rehearsal ended, every task done,".to_string()
            };
            a.outcome.detail = match a.outcome.contractors.last() {
                Some(c) => format!("not reported done: {end} while {c} held it"),
                None => format!("not awarded: {end} first"),
            };
            a.ended = true;
        }
    }
}
