//! Finding what went wrong: the problems an operator would complain about, read from a plan
//! and its rehearsal (metrics and trace), each tied to the robot, state and time where it
//! shows.

use crate::zones::{Zone, ZoneKind};
use armada_mission::fsa::Fsa;
use armada_mission::plan::Plan;
use armada_mission::team::VehicleType;
use armada_mission::value::Value;
use armada_runtime::{Event, Vec2};
use armada_sim::Metrics;
use armada_sim::map::Map;
use armada_sim::rehearsal::PlanTaskId;
use armada_sim::world::{Status, TaskStatus, TraceRecord};
use serde::Serialize;
use std::collections::BTreeMap;

/// How long a robot must stay put, moving, to count as making no progress (seconds).
pub const STUCK_AFTER: f64 = 60.0;
/// How far it may drift meanwhile and still count as put (map units).
pub const STUCK_WITHIN: f64 = 2.0;

/// The behaviours that move a robot toward something: staying put in one is no progress.
/// (Follow and StayWith keep station by design.)
const MOVERS: &[&str] =
    &["GoTo", "FollowWaypoints", "Survey", "MoveToward", "MoveAhead", "MoveForward", "Intercept"];

/// A point of an FSA's: the state (or transition) parameter that holds it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointRef {
    /// The robot whose FSA it is.
    pub robot: String,
    /// The sub-FSA, or none for the robot's own FSA.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fsa: Option<String>,
    /// The state whose parameter holds it.
    pub state: String,
    /// The parameter (`Goal_Location`, `Waypoints` ...).
    pub param: String,
    /// The point's place in a list of points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub index: Option<usize>,
    /// The point, in map coordinates.
    pub at: [f64; 2],
}

/// What kind of problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ProblemKind {
    /// A task not done by the time limit.
    TaskNotDone {
        /// The task's id.
        task_id: u32,
        /// Why it was not, in the simulator's words.
        reason: String,
    },
    /// A robot that ran out of fuel.
    OutOfFuel,
    /// A robot that stayed put for a minute in a state that should move it.
    NoProgress {
        /// Where it stayed, in map coordinates.
        at: [f64; 2],
    },
    /// A robot that entered a zone it must keep out of.
    ZoneEntered {
        /// The zone's kind.
        zone: ZoneKind,
        /// Which zone of that kind (from 1).
        number: usize,
        /// Where it entered.
        at: [f64; 2],
    },
    /// A waypoint on terrain the robot's vehicle cannot be on.
    WaypointOnLand {
        /// The point, and the state parameter that holds it.
        point: PointRef,
    },
    /// A task no robot could take (at planning, or at a runtime auction).
    AuctionFailed {
        /// The task's id.
        task_id: u32,
        /// Why no robot could take it: the planner's reason, or the auction's detail.
        reason: String,
    },
    /// What the operator said.
    Complaint {
        /// The complaint, as the operator gave it.
        complaint: crate::complaint::Complaint,
    },
    /// A task whose contract was reneged on more than once.
    RenegedTwice {
        /// The task's id.
        task_id: u32,
        /// Its contractors in turn.
        contractors: Vec<String>,
    },
}

/// A problem, where it shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Problem {
    /// What kind of problem, with what it needs to be repaired (its fields go in the JSON beside
    /// the problem's own).
    #[serde(flatten)]
    pub kind: ProblemKind,
    /// The robot it concerns.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The state it shows in (the robot's innermost state then).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state: Option<String>,
    /// When (simulated seconds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// The problem in words, for the operator: it names the robot, task, state or place.
    pub message: String,
}

impl Problem {
    /// Whether `other` is the same problem (as a re-run would find it again): same kind,
    /// robot and task, wherever and whenever it shows.
    pub fn same_as(&self, other: &Problem) -> bool {
        use ProblemKind as K;
        let kinds = match (&self.kind, &other.kind) {
            (K::TaskNotDone { task_id: a, .. }, K::TaskNotDone { task_id: b, .. })
            | (K::AuctionFailed { task_id: a, .. }, K::AuctionFailed { task_id: b, .. })
            | (K::RenegedTwice { task_id: a, .. }, K::RenegedTwice { task_id: b, .. }) => a == b,
            (K::OutOfFuel, K::OutOfFuel) | (K::NoProgress { .. }, K::NoProgress { .. }) => true,
            (K::ZoneEntered { zone: a, number: n, .. }, K::ZoneEntered { zone: b, number: m, .. }) => {
                a == b && n == m
            }
            (K::Complaint { complaint: a }, K::Complaint { complaint: b }) => a == b,
            (K::WaypointOnLand { point: a }, K::WaypointOnLand { point: b }) => {
                a.fsa == b.fsa && a.state == b.state && a.param == b.param && a.index == b.index
            }
            _ => false,
        };
        kinds && self.robot == other.robot
    }
}

/// What a finder reads.
pub struct Rehearsed<'a> {
    /// The plan as rehearsed (before any repair).
    pub plan: &'a Plan,
    /// The map it was rehearsed on.
    pub map: &'a Map,
    /// The zones robots must keep out of.
    pub zones: &'a [Zone],
    /// The rehearsal's outcome: tasks, robots, auctions, time.
    pub metrics: &'a Metrics,
    /// The trace, with poses.
    pub trace: &'a [TraceRecord],
}

/// Every problem, in a fixed order: the plan's own (waypoints on land, tasks no robot could
/// take), then what the rehearsal showed, by time, then robot.
pub fn find(r: &Rehearsed<'_>) -> Vec<Problem> {
    let mut out = Vec::new();
    waypoints_on_land(r, &mut out);
    for f in &r.plan.failures {
        out.push(Problem {
            kind: ProblemKind::AuctionFailed { task_id: f.task_id, reason: f.reason.clone() },
            robot: None,
            state: None,
            time: None,
            message: format!("task {} {}: no robot could take it: {}", f.task_id, f.task, f.reason),
        });
    }
    let mut shown = Vec::new();
    let walk = Walk::of(r.trace);
    for Stuck { robot, since, state, at } in walk.stuck(r) {
        shown.push(Problem {
            kind: ProblemKind::NoProgress { at: at.point() },
            message: format!(
                "{robot} made no progress for {STUCK_AFTER:.0} s in state {state}, at ({:.0}, {:.0})",
                at.x, at.y
            ),
            robot: Some(robot),
            state: Some(state),
            time: Some(since),
        });
    }
    for ZoneEntry { robot, t, state, zone, number, at } in walk.zone_entries(r) {
        shown.push(Problem {
            kind: ProblemKind::ZoneEntered { zone, number, at: at.point() },
            message: format!(
                "{robot} entered {} {number} at ({:.0}, {:.0}), at {t:.1} s, in state {state}",
                zone.describe(),
                at.x,
                at.y
            ),
            robot: Some(robot),
            state: Some(state),
            time: Some(t),
        });
    }
    for rec in r.trace {
        if let TraceRecord::World { t, what } = rec {
            if let Some(rest) = what.strip_prefix("lost: ") {
                if let Some(robot) = rest.strip_suffix(" (out of fuel)") {
                    let state = walk.state_at(robot, *t);
                    shown.push(Problem {
                        kind: ProblemKind::OutOfFuel,
                        message: format!(
                            "{robot} ran out of fuel at {t:.1} s{}",
                            state.as_deref().map(|s| format!(", in state {s}")).unwrap_or_default()
                        ),
                        robot: Some(robot.to_string()),
                        state,
                        time: Some(*t),
                    });
                }
            }
        }
    }
    shown.sort_by(|a, b| {
        a.time.unwrap_or(0.0).total_cmp(&b.time.unwrap_or(0.0)).then_with(|| a.robot.cmp(&b.robot))
    });
    out.extend(shown);
    for t in &r.metrics.tasks {
        let TaskStatus::Failed { reason } = &t.status else { continue };
        let Ok(PlanTaskId(task_id)) = t.id.parse::<PlanTaskId>() else { continue };
        if r.plan.failures.iter().any(|f| f.task_id == task_id) {
            continue;
        }
        let robot = r.plan.assignments.iter().find(|a| a.task_id == task_id).map(|a| a.robot.clone());
        let state = robot
            .as_ref()
            .and_then(|id| r.metrics.robots.iter().find(|o| o.id == *id))
            .and_then(|o| o.state.last().cloned());
        let name = r.plan.assignments.iter().find(|a| a.task_id == task_id).map(|a| a.task.clone());
        out.push(Problem {
            kind: ProblemKind::TaskNotDone { task_id, reason: reason.clone() },
            message: format!(
                "task {task_id} {} was not done: {reason}{}",
                name.unwrap_or_default(),
                robot.as_deref().map(|r| format!(" ({r} had it)")).unwrap_or_default()
            ),
            robot,
            state,
            time: Some(r.metrics.time),
        });
    }
    for a in &r.metrics.auctions {
        if !a.done {
            out.push(Problem {
                kind: ProblemKind::AuctionFailed { task_id: a.task, reason: a.detail.clone() },
                robot: a.contractors.last().cloned(),
                state: None,
                time: None,
                message: format!("auction {} ({}) failed: {}", a.task, a.name, a.detail),
            });
        }
        if a.contractors.len() >= 3 {
            out.push(Problem {
                kind: ProblemKind::RenegedTwice { task_id: a.task, contractors: a.contractors.clone() },
                robot: None,
                state: None,
                time: None,
                message: format!(
                    "task {} ({}) changed hands {} times: {}",
                    a.task,
                    a.name,
                    a.contractors.len() - 1,
                    a.contractors.join(", then ")
                ),
            });
        }
    }
    out
}

/// Every point of an FSA's states (and the transitions that mirror them), with where it is.
pub fn points_of(robot: &str, fsa_name: Option<&str>, fsa: &Fsa) -> Vec<PointRef> {
    let mut out = Vec::new();
    for s in &fsa.states {
        for (param, v) in &s.params {
            let mk = |index: Option<usize>, at: [f64; 2]| PointRef {
                robot: robot.to_string(),
                fsa: fsa_name.map(String::from),
                state: s.id.clone(),
                param: param.clone(),
                index,
                at,
            };
            match (param.as_str(), v) {
                ("Goal_Location" | "Center", v) => {
                    if let Some(p) = v.as_point() {
                        out.push(mk(None, p));
                    }
                }
                ("Waypoints", Value::List(items)) => {
                    for (i, item) in items.iter().enumerate() {
                        if let Some(p) = item.as_point() {
                            out.push(mk(Some(i), p));
                        }
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// An FSA a robot runs.
#[derive(Debug, Clone, Copy)]
pub struct RobotFsa<'p> {
    /// The sub-FSA's name; none for the robot's own FSA.
    pub name: Option<&'p str>,
    /// The FSA, borrowed from the plan.
    pub fsa: &'p Fsa,
}

/// The FSAs a robot runs: its own first, then the sub-FSAs its states run (and those they
/// run), each once, in the order they are first run. Empty for a robot without an FSA.
pub fn fsas_of<'p>(plan: &'p Plan, robot: &str) -> Vec<RobotFsa<'p>> {
    let Some(own) = plan.robots.get(robot) else { return Vec::new() };
    let mut out = vec![RobotFsa { name: None, fsa: own }];
    let mut k = 0;
    while k < out.len() {
        let runs: Vec<&str> = out[k].fsa.states.iter().filter_map(|s| s.run.as_deref()).collect();
        for name in runs {
            if let Some((n, f)) = plan.sub_fsas.get_key_value(name) {
                if !out.iter().any(|m| m.name == Some(n.as_str())) {
                    out.push(RobotFsa { name: Some(n.as_str()), fsa: f });
                }
            }
        }
        k += 1;
    }
    out
}

/// Every point of every FSA a robot runs, in the order of [`fsas_of`].
pub fn robot_points(plan: &Plan, robot: &str) -> Vec<PointRef> {
    fsas_of(plan, robot).into_iter().flat_map(|f| points_of(robot, f.name, f.fsa)).collect()
}

/// Whether a vehicle may be at a point of the map.
pub fn terrain_ok(map: &Map, vehicle: VehicleType, p: Vec2) -> bool {
    map.contains(p)
        && match (vehicle, map.is_land(p)) {
            (VehicleType::Uav, _) => true,
            (VehicleType::Ugv, land) => land,
            (_, land) => !land,
        }
}

fn waypoints_on_land(r: &Rehearsed<'_>, out: &mut Vec<Problem>) {
    for robot in r.plan.robots.keys() {
        let Some(vehicle) = r.plan.team.robot(robot).map(|t| t.vehicle) else { continue };
        for point in robot_points(r.plan, robot) {
            if terrain_ok(r.map, vehicle, Vec2::from_point(point.at)) {
                continue;
            }
            let terrain =
                if r.map.is_land(Vec2::from_point(point.at)) { "on land" } else { "off its terrain" };
            out.push(Problem {
                message: format!(
                    "{robot} ({vehicle}): state {}'s {} ({}, {}) is {terrain}",
                    point.state, point.param, point.at[0], point.at[1]
                ),
                robot: Some(robot.clone()),
                state: Some(point.state.clone()),
                time: None,
                kind: ProblemKind::WaypointOnLand { point },
            });
        }
    }
}

/// Where a robot was at a time of its trace.
#[derive(Debug, Clone, Copy)]
struct Pose {
    /// Simulated seconds since the rehearsal began.
    t: f64,
    /// Its position on the map.
    at: Vec2,
}

/// A state a robot entered.
#[derive(Debug, Clone)]
struct Entered {
    /// When (simulated seconds).
    t: f64,
    /// The innermost state entered.
    state: String,
    /// That state's behaviour.
    behavior: String,
}

/// A stretch where a robot stayed put in a state that should move it.
struct Stuck {
    robot: String,
    /// When it came to the place it stayed at.
    since: f64,
    /// The state it stayed in.
    state: String,
    /// Where it was when the stretch reached [`STUCK_AFTER`].
    at: Vec2,
}

/// The first time a robot was inside a zone it must keep out of.
struct ZoneEntry {
    robot: String,
    /// When (simulated seconds).
    t: f64,
    /// Its innermost state then (empty if it had entered none).
    state: String,
    zone: ZoneKind,
    /// Which zone of that kind, from 1.
    number: usize,
    /// Where it was.
    at: Vec2,
}

/// Each robot's poses and the states it was in, from a trace.
struct Walk {
    /// Per robot, in time order.
    poses: BTreeMap<String, Vec<Pose>>,
    /// Per robot, in time order.
    states: BTreeMap<String, Vec<Entered>>,
    /// Per robot: when it finished, if it did.
    finished: BTreeMap<String, f64>,
}

impl Walk {
    fn of(trace: &[TraceRecord]) -> Walk {
        let mut w = Walk { poses: BTreeMap::new(), states: BTreeMap::new(), finished: BTreeMap::new() };
        for rec in trace {
            match rec {
                TraceRecord::Pose { t, robot, x, y, .. } => {
                    w.poses.entry(robot.clone()).or_default().push(Pose { t: *t, at: Vec2::new(*x, *y) });
                }
                TraceRecord::Robot { t, robot, event: Event::Entered { state, behavior, .. } } => {
                    w.states.entry(robot.clone()).or_default().push(Entered {
                        t: *t,
                        state: state.clone(),
                        behavior: behavior.clone(),
                    });
                }
                TraceRecord::Robot { t, robot, event: Event::Finished { .. } } => {
                    w.finished.entry(robot.clone()).or_insert(*t);
                }
                _ => {}
            }
        }
        w
    }

    /// The innermost state and its behaviour at time `t`.
    fn at(&self, robot: &str, t: f64) -> Option<(&str, &str)> {
        let entered = self.states.get(robot)?;
        // The last state entered at or before t (entries of one tick all count).
        entered.iter().rev().find(|e| e.t <= t + 1e-9).map(|e| (e.state.as_str(), e.behavior.as_str()))
    }

    fn state_at(&self, robot: &str, t: f64) -> Option<String> {
        self.at(robot, t).map(|(s, _)| s.to_string())
    }

    /// The first stretch of each robot's mission where it stayed put in a moving state.
    fn stuck(&self, r: &Rehearsed<'_>) -> Vec<Stuck> {
        let mut out = Vec::new();
        for (robot, poses) in &self.poses {
            // A robot out of fuel stays put too: that is its own problem.
            let out_of_fuel = r
                .metrics
                .robots
                .iter()
                .find(|o| o.id == *robot)
                .is_some_and(|o| matches!(o.status, Status::Lost { .. }) && o.fuel_left <= 0.0);
            let mut start = 0;
            for &Pose { t, at: p } in poses {
                while poses[start].at.dist(p) > STUCK_WITHIN {
                    start += 1;
                }
                let since = poses[start].t;
                if t - since < STUCK_AFTER {
                    continue;
                }
                let Some((state, behavior)) = self.at(robot, since) else { continue };
                let same_state = self.at(robot, t).map(|(s, _)| s) == Some(state);
                let finished = self.finished.get(robot).is_some_and(|f| *f <= t);
                if same_state && MOVERS.contains(&behavior) && !finished && !out_of_fuel {
                    out.push(Stuck { robot: robot.clone(), since, state: state.to_string(), at: p });
                    break;
                }
            }
        }
        out
    }

    /// The first time each robot entered each zone it must keep out of.
    fn zone_entries(&self, r: &Rehearsed<'_>) -> Vec<ZoneEntry> {
        let mut out = Vec::new();
        for (robot, poses) in &self.poses {
            let Some(vehicle) = r.plan.team.robot(robot).map(|t| t.vehicle) else { continue };
            for z in r.zones.iter().filter(|z| z.kind.applies_to(vehicle)) {
                if let Some(&Pose { t, at }) = poses.iter().find(|p| z.contains(p.at)) {
                    let state = self.state_at(robot, t).unwrap_or_default();
                    out.push(ZoneEntry {
                        robot: robot.clone(),
                        t,
                        state,
                        zone: z.kind,
                        number: z.number,
                        at,
                    });
                }
            }
        }
        out
    }
}
