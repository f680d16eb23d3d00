//! What the world holds: its robots, vessels, mines, objects and tasks, each with the state the
//! phases of a step read and change. Indices into the world's lists (`usize`) name robots,
//! mines and objects between them; they never change during a run.

use crate::remote::Tag;
use crate::scenario::{MineSpec, ObjectSpec, TaskGoal, TaskSpec, VesselSpec};
use armada_cnp::Message;
use armada_mission::team::{Robot, Sensor, VehicleType};
use armada_runtime::world::{Fault, Notice};
use armada_runtime::{Executor, Vec2};
use serde::Serialize;
use std::sync::Arc;

/// Where a robot stands in the mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// Running its FSA: it perceives, thinks and moves every step.
    Active,
    /// Its FSA has ended (or it has none): it stays where it is, seen by the others.
    Finished,
    /// Out of the mission (out of fuel, or its process gone): it does nothing and is not seen.
    Lost {
        /// What the trace and the report say of it (`out of fuel`).
        reason: String,
    },
}

/// Work a robot is doing where it stands, which keeps it still until `until` (neutralising a
/// mine with a duration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Work {
    /// The mine, by index.
    pub mine: usize,
    /// The world time the work is done at.
    pub until: f64,
}

/// A remote robot's part as its process last reported it.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct RemoteReport {
    /// The states its FSA is in, outermost first.
    pub states: Vec<String>,
    /// The tasks whose contracts it holds.
    pub contracts: Vec<u32>,
}

/// The messages of remote robots the radio has delivered to a remote robot and the world has
/// not yet handed to its process.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct RemoteInbox {
    /// Notices, in the order they arrived.
    pub notices: Vec<Tag>,
    /// Contract Net messages, in the order they arrived.
    pub cnp: Vec<Tag>,
}

/// A robot in the world.
pub struct SimRobot {
    /// The team file's id; the trace and the metrics name the robot by it.
    pub id: Arc<str>,
    /// What terrain it may be on and what it counts as an obstacle.
    pub vehicle: VehicleType,
    /// In map coordinates.
    pub position: Vec2,
    /// Compass degrees of its last move (0 until it first moves).
    pub heading: f64,
    /// Map units per second; its commands are capped to it.
    pub max_speed: f64,
    /// Fuel left, a fraction of a full tank; at 0 the robot is lost.
    pub fuel: f64,
    /// Map units a full tank lasts.
    pub(super) range_on_full: f64,
    /// The sensors still working (a sensor fault takes one out).
    pub sensors: Vec<Sensor>,
    /// How far its radio reaches; `None`: the whole map.
    pub comms_range: Option<f64>,
    /// Active, finished or lost.
    pub status: Status,
    /// The faults that have struck it, each once, in the order they struck.
    pub faults: Vec<Fault>,
    /// Map units moved so far.
    pub distance: f64,
    /// Fuel burnt and leaked so far, in full tanks.
    pub fuel_used: f64,
    /// The object it carries, by index.
    pub(super) holding: Option<usize>,
    pub(super) work: Option<Work>,
    /// A local robot's FSA. Boxed: it comes out of the robot for every tick, and a box moves as
    /// one pointer.
    pub(super) exec: Option<Box<Executor>>,
    /// Notices delivered to a local robot, for its next tick.
    pub(super) inbox: Vec<Notice>,
    /// Contract Net messages delivered to a local robot, for its next tick.
    pub(super) cnp_inbox: Vec<Message>,
    /// What its tests of objects found (object id, positive), in order.
    pub(super) tests: Vec<(String, bool)>,
    /// Whether it is the team's command-and-control vehicle: it sees what its teammates
    /// within radio reach report (the mines they have found, the vessels they see).
    pub leader: bool,
    /// The mines its teammates have reported to it (a leader's), by index, sorted.
    pub(super) reported_mines: Vec<usize>,
    /// The mines it has sensed itself and not seen neutralised, by index, sorted: what it
    /// reports to a leader that takes over (kept only in a world with leader failover).
    pub(super) contacts: Vec<usize>,
    /// The robots whose liveliness went since its last tick, for its next (a local robot's).
    pub(super) lost_news: Vec<String>,
    /// Whether its FSA runs outside the world (see [`super::World::make_remote`]).
    pub remote: bool,
    pub(super) remote_report: RemoteReport,
    pub(super) remote_inbox: RemoteInbox,
    /// Whether it is lost only because its remote process is gone (it may rejoin).
    pub(super) absent: bool,
}

impl SimRobot {
    /// A robot of the team where the team file puts it, running `exec` if it has an FSA.
    pub(super) fn new(r: &Robot, exec: Option<Box<Executor>>) -> SimRobot {
        SimRobot {
            id: r.id.as_str().into(),
            vehicle: r.vehicle,
            position: Vec2::from_point(r.position),
            heading: 0.0,
            max_speed: r.speed(),
            fuel: r.fuel,
            range_on_full: r.fuel_efficiency.unwrap_or_else(|| r.vehicle.default_fuel_efficiency()) * 1000.0,
            sensors: r.sensors.clone(),
            comms_range: r.comms_range,
            status: if exec.is_some() { Status::Active } else { Status::Finished },
            faults: Vec::new(),
            distance: 0.0,
            fuel_used: 0.0,
            holding: None,
            work: None,
            exec,
            inbox: Vec::new(),
            cnp_inbox: Vec::new(),
            tests: Vec::new(),
            leader: r.leader,
            reported_mines: Vec::new(),
            contacts: Vec::new(),
            lost_news: Vec::new(),
            remote: false,
            remote_report: RemoteReport::default(),
            remote_inbox: RemoteInbox::default(),
            absent: false,
        }
    }

    pub(super) fn radio_ok(&self) -> bool {
        !self.faults.contains(&Fault::Radio)
    }

    pub(super) fn drive_ok(&self) -> bool {
        !self.faults.contains(&Fault::Drive)
    }

    pub(super) fn is_lost(&self) -> bool {
        matches!(self.status, Status::Lost { .. })
    }

    /// The states its FSA is in, outermost first.
    pub fn state_path(&self) -> Vec<String> {
        match &self.exec {
            Some(e) => e.state_path(),
            None => self.remote_report.states.clone(),
        }
    }
}

/// A vessel under way on its route.
#[derive(Debug, Clone)]
pub struct Vessel {
    /// The scenario's id; tasks name the vessel by it.
    pub id: Arc<str>,
    /// What robots' FSAs look for it as (`Enemy_Vessel`).
    pub class: Arc<str>,
    /// In map coordinates.
    pub position: Vec2,
    /// Map units per second, towards its next waypoint; zero when stopped or moored.
    pub velocity: Vec2,
    pub(super) route: Vec<Vec2>,
    /// The index in `route` it is making for.
    pub(super) next: usize,
    pub(super) speed: f64,
    pub(super) depart: f64,
    pub(super) looping: bool,
    /// Whether a robot has intercepted it: it stays where it is.
    pub stopped: bool,
}

impl Vessel {
    pub(super) fn new(v: &VesselSpec) -> Vessel {
        Vessel {
            id: v.id.as_str().into(),
            class: v.class.as_str().into(),
            position: Vec2::from_point(v.route[0]),
            velocity: Vec2::ZERO,
            route: v.route.iter().map(|p| Vec2::from_point(*p)).collect(),
            next: 1,
            speed: v.speed,
            depart: v.depart,
            looping: v.looping,
            stopped: false,
        }
    }
}

/// A mine, from the map or the scenario.
#[derive(Debug, Clone)]
pub struct Mine {
    /// The scenario's id; tasks name the mine by it.
    pub id: Arc<str>,
    /// In map coordinates; mines do not move.
    pub position: Vec2,
    /// Whether it has been neutralised (it is then seen by no one).
    pub neutralized: bool,
    /// The robot that neutralised it, by index.
    pub neutralized_by: Option<usize>,
}

impl Mine {
    pub(super) fn new(m: &MineSpec) -> Mine {
        Mine {
            id: m.id.as_str().into(),
            position: Vec2::from_point(m.position),
            neutralized: false,
            neutralized_by: None,
        }
    }
}

/// An object robots pick up, test and dispose of (an explosive, a container ...).
#[derive(Debug, Clone)]
pub struct Object {
    /// The scenario's id; tasks name the object by it.
    pub id: Arc<str>,
    /// What robots' FSAs look for it as (`Explosive`).
    pub class: Arc<str>,
    /// In map coordinates; a held object moves with its holder.
    pub position: Vec2,
    /// The robot holding it, by index.
    pub held_by: Option<usize>,
    /// Whether it has been put in a disposal container (it is then seen by no one).
    pub disposed: bool,
    /// The robot that disposed of it, by index.
    pub disposed_by: Option<usize>,
    /// What a test of it finds.
    pub(super) tests_positive: bool,
}

impl Object {
    pub(super) fn new(o: &ObjectSpec) -> Object {
        Object {
            id: o.id.as_str().into(),
            class: o.class.as_str().into(),
            position: Vec2::from_point(o.position),
            held_by: None,
            disposed: false,
            disposed_by: None,
            tests_positive: o.tests_positive,
        }
    }
}

/// Where a task stands.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum TaskStatus {
    /// Not done yet.
    Open,
    /// Done: when, in world seconds, and by which robot (its id).
    Done {
        /// World seconds.
        at: f64,
        /// The robot's id.
        robot: String,
    },
    /// Not done by the end of the run.
    Failed {
        /// What the report says (`not done by the time limit (1800 s)`).
        reason: String,
    },
}

/// A watch a robot keeps over a task's target (track, inspect): since when, and which robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Watch {
    pub since: f64,
    pub robot: usize,
}

/// A task and its progress.
#[derive(Debug, Clone)]
pub struct SimTask {
    /// The scenario's id (a plan's task `N` is `task-N`).
    pub id: String,
    /// What the world counts as done.
    pub goal: TaskGoal,
    /// Open until done, or failed at the end.
    pub status: TaskStatus,
    /// The robot whose doing it counts, if only one's does.
    pub by: Option<String>,
    pub(super) watch: Option<Watch>,
}

impl SimTask {
    pub(super) fn new(t: &TaskSpec) -> SimTask {
        SimTask {
            id: t.id.clone(),
            goal: t.goal.clone(),
            status: TaskStatus::Open,
            by: t.by.clone(),
            watch: None,
        }
    }
}
