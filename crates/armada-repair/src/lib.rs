//! armada-repair: when a rehearsal goes wrong, what to change (after the CBR Wizard's mission
//! repair, the paper's reference [15]).
//!
//! It rehearses a plan, finds the problems an operator would complain about ([`problems`]),
//! takes the operator's own complaints ([`complaint`]), proposes concrete edits of the plan
//! for each ([`edits`]), rehearses every edited plan again on the same seed, and ranks the
//! edits by what the re-run shows: the problem gone first, then the tasks done, the problems
//! left and the time. It is pure: the plan and (for a case from the library) a case store come
//! in; the same plan, seed and complaints give the same report.

pub mod complaint;
pub mod edits;
pub mod problems;
pub mod zones;

use armada_cbr::{Adaptation, CaseStore, Query, RobotSlot, adapt};
use armada_cnp::{Instant, RobotProfile, TaskSpec};
use armada_mission::plan::Plan;
use armada_mission::team::VehicleType;
use armada_mission::validate::has_errors;
use armada_mission::value::Value;
use armada_runtime::Vec2;
use armada_sim::Metrics;
use armada_sim::map::Map;
use armada_sim::rehearsal::{PlanTaskId, RehearsalError, scenario_from_plan};
use armada_sim::scenario::FaultSpec;
use armada_sim::scenario::ScenarioProblem;
use armada_sim::world::{SimError, TraceRecord, World};
use complaint::{Complaint, ComplaintMismatch};
use edits::{Edit, apply};
use problems::{PointRef, Problem, ProblemKind, Rehearsed, RobotFsa, fsas_of, robot_points, terrain_ok};
use serde::Serialize;
use std::cmp::Ordering;
use zones::{Zone, ZoneKind};

/// How to rehearse and what the operator says.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The rehearsal's seed.
    pub seed: u64,
    /// The time limit, if not the rehearsal's own.
    pub time_limit: Option<f64>,
    /// Faults to strike in every rehearsal.
    pub faults: Vec<FaultSpec>,
    /// The operator's complaints.
    pub complaints: Vec<Complaint>,
}

/// Why a plan cannot be repaired at all: it cannot be rehearsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RepairError {
    /// The plan cannot be made into a rehearsal scenario.
    #[error(transparent)]
    Scenario(#[from] RehearsalError),
    /// The scenario, with the faults asked for, fails the simulator's checks.
    #[error(transparent)]
    Check(#[from] ScenarioProblem),
    /// The simulated world cannot be built: a robot's FSA cannot run.
    #[error(transparent)]
    World(#[from] SimError),
}

/// A rehearsal's outcome in brief.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Whether every task was done.
    pub success: bool,
    /// Tasks done by the end, of [`Summary::tasks_total`].
    pub tasks_done: usize,
    /// Tasks in all.
    pub tasks_total: usize,
    /// Simulated seconds to the end.
    pub time: f64,
    /// Problems the finder found in the rehearsal (the operator's complaints not counted).
    pub problems: usize,
}

impl Summary {
    fn of(m: &Metrics, problems: usize) -> Summary {
        Summary {
            success: m.success,
            tasks_done: m.tasks_done,
            tasks_total: m.tasks_total,
            time: m.time,
            problems,
        }
    }
}

/// One repair: an edit, why, and what rehearsing the edited plan showed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Repair {
    /// Its number, from 1, across the report (what `--apply` takes).
    pub number: usize,
    /// The problem it repairs (its index in the report's problems).
    pub problem: usize,
    /// The edit, as the plan's JSON names it (its fields flattened beside the repair's).
    #[serde(flatten)]
    pub edit: Edit,
    /// The edit in words.
    pub description: String,
    /// Why it is proposed.
    pub reason: String,
    /// Whether the re-run no longer shows the problem.
    pub fixed: bool,
    /// The re-run.
    pub after: Summary,
}

/// What repair found and proposes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The rehearsal of the plan as it is.
    pub before: Summary,
    /// Its problems, and the operator's complaints.
    pub problems: Vec<Problem>,
    /// For each problem, its repairs, best first.
    pub repairs: Vec<Repair>,
}

/// A rehearsal with everything the finder reads.
pub struct Rehearsal {
    /// The rehearsal's outcome: tasks, robots, auctions, time.
    pub metrics: Metrics,
    /// The trace, with poses.
    pub trace: Vec<TraceRecord>,
    /// The map it ran on: the built-in map of the plan's overlay, else open sea round the
    /// robots and tasks.
    pub map: Map,
    /// The zones robots must keep out of.
    pub zones: Vec<Zone>,
    /// What it shows: the finder's problems, in [`problems::find`]'s order.
    pub problems: Vec<Problem>,
}

/// Rehearses a plan (with poses in the trace) and finds its problems.
pub fn rehearse(plan: &Plan, opts: &Options) -> Result<Rehearsal, RepairError> {
    let mut scenario = scenario_from_plan(plan, opts.time_limit).map_err(RepairError::Scenario)?;
    scenario.faults.extend(opts.faults.iter().cloned());
    scenario.check().map_err(RepairError::Check)?;
    let map = scenario.map.clone();
    let mut world = World::new(scenario, opts.seed)?;
    let mut trace = Vec::new();
    while !world.is_over() {
        world.step(&mut trace, true);
    }
    let metrics = world.finish();
    let mut zones = zones::of_plan(plan);
    let mut forbidden = 0;
    for c in &opts.complaints {
        if let Complaint::Zone { corners } = c {
            forbidden += 1;
            zones.push(Zone {
                kind: ZoneKind::Forbidden,
                number: forbidden,
                corners: corners.iter().map(|p| Vec2::from_point(*p)).collect(),
            });
        }
    }
    let problems =
        problems::find(&Rehearsed { plan, map: &map, zones: &zones, metrics: &metrics, trace: &trace });
    Ok(Rehearsal { metrics, trace, map, zones, problems })
}

/// Checks that a complaint names what the plan has: its task, its robot, that robot's state.
pub fn check_complaint(plan: &Plan, c: &Complaint) -> Result<(), ComplaintMismatch> {
    let robot_ok = |r: &str| {
        if plan.robots.contains_key(r) {
            Ok(())
        } else {
            Err(ComplaintMismatch::NoRobot {
                robot: r.to_string(),
                known: plan.robots.keys().cloned().collect(),
            })
        }
    };
    match c {
        Complaint::Task { task_id } => {
            if plan.assignments.iter().any(|a| a.task_id == *task_id) {
                Ok(())
            } else {
                let known = plan.assignments.iter().map(|a| a.task_id.to_string()).collect();
                Err(ComplaintMismatch::NoTask { task_id: *task_id, known })
            }
        }
        Complaint::Robot { robot } | Complaint::Point { robot, .. } => robot_ok(robot),
        Complaint::Behavior { robot, state } => {
            robot_ok(robot)?;
            if fsas_of(plan, robot).iter().any(|f| f.fsa.state(state).is_some()) {
                Ok(())
            } else {
                Err(ComplaintMismatch::NoState { robot: robot.clone(), state: state.clone() })
            }
        }
        Complaint::Zone { .. } => Ok(()),
    }
}

/// Finds a plan's problems and proposes its repairs, each rehearsed.
pub fn diagnose(plan: &Plan, store: Option<&dyn CaseStore>, opts: &Options) -> Result<Report, RepairError> {
    let base = rehearse(plan, opts)?;
    let mut problems = base.problems.clone();
    problems.extend(opts.complaints.iter().filter_map(|c| complaint_problem(plan, c)));
    let mut repairs = Vec::new();
    for (k, problem) in problems.iter().enumerate() {
        for tried in rehearse_candidates(plan, &base, problem, store, opts) {
            repairs.push(Repair {
                number: repairs.len() + 1,
                problem: k,
                description: tried.edit.to_string(),
                edit: tried.edit,
                reason: tried.reason,
                fixed: tried.fixed,
                after: tried.after,
            });
        }
    }
    Ok(Report { before: Summary::of(&base.metrics, base.problems.len()), problems, repairs })
}

/// An edit worth trying for a problem, and why it is proposed.
struct Candidate {
    edit: Edit,
    reason: String,
}

impl Candidate {
    fn new(edit: Edit, reason: impl Into<String>) -> Candidate {
        Candidate { edit, reason: reason.into() }
    }
}

/// A candidate whose edited plan was rehearsed again.
struct Tried {
    edit: Edit,
    reason: String,
    /// Whether the re-run no longer shows the problem.
    fixed: bool,
    /// The re-run.
    after: Summary,
    /// Its place among the problem's candidates, as proposed.
    proposed: usize,
}

impl Tried {
    /// The ranking, best first: the problem fixed, then the most tasks done, the fewest
    /// problems left, the shortest time, and (all else equal) the order proposed.
    fn best_first(&self, other: &Tried) -> Ordering {
        other
            .fixed
            .cmp(&self.fixed)
            .then(other.after.tasks_done.cmp(&self.after.tasks_done))
            .then(self.after.problems.cmp(&other.after.problems))
            .then(self.after.time.total_cmp(&other.after.time))
            .then(self.proposed.cmp(&other.proposed))
    }
}

/// Every candidate for a problem whose edit applies and leaves a valid plan, rehearsed on the
/// same seed, best first. A candidate whose plan cannot be rehearsed is dropped.
fn rehearse_candidates(
    plan: &Plan,
    base: &Rehearsal,
    problem: &Problem,
    store: Option<&dyn CaseStore>,
    opts: &Options,
) -> Vec<Tried> {
    let mut tried: Vec<Tried> = Vec::new();
    for Candidate { edit, reason } in candidates(plan, base, problem, store) {
        let Ok(edited) = apply(plan, &edit) else { continue };
        if has_errors(&edited.validate()) {
            continue;
        }
        let Ok(after) = rehearse(&edited, opts) else { continue };
        let fixed = is_fixed(problem, &after, &edit);
        let summary = Summary::of(&after.metrics, after.problems.len());
        tried.push(Tried { edit, reason, fixed, after: summary, proposed: tried.len() });
    }
    tried.sort_by(Tried::best_first);
    tried
}

/// Whether the re-run no longer shows the problem.
fn is_fixed(problem: &Problem, after: &Rehearsal, edit: &Edit) -> bool {
    match &problem.kind {
        ProblemKind::Complaint { complaint } => match complaint {
            Complaint::Task { task_id } => after.metrics.tasks.iter().any(|t| {
                t.id == PlanTaskId(*task_id).to_string()
                    && matches!(t.status, armada_sim::world::TaskStatus::Done { .. })
            }),
            // The operator said what is wrong; the edit changes it, and the re-run must not
            // lose a task for it.
            Complaint::Robot { robot } => !after.problems.iter().any(|p| p.robot.as_deref() == Some(robot)),
            Complaint::Point { .. } | Complaint::Behavior { .. } => {
                !matches!(edit, Edit::SwapRobot { .. }) && after.metrics.tasks_failed == 0
            }
            Complaint::Zone { .. } => true,
        },
        _ => !after.problems.iter().any(|p| p.same_as(problem)),
    }
}

/// A complaint as a problem of the plan (a zone's complaint shows as the zone's entries).
fn complaint_problem(plan: &Plan, c: &Complaint) -> Option<Problem> {
    let (robot, state) = match c {
        Complaint::Zone { .. } => return None,
        Complaint::Task { task_id } => {
            (plan.assignments.iter().find(|a| a.task_id == *task_id).map(|a| a.robot.clone()), None)
        }
        Complaint::Robot { robot } => (Some(robot.clone()), None),
        Complaint::Point { robot, near, .. } => {
            (Some(robot.clone()), nearest_point(plan, robot, *near).map(|p| p.state))
        }
        Complaint::Behavior { robot, state } => (Some(robot.clone()), Some(state.clone())),
    };
    Some(Problem {
        message: format!("the operator says: {c}"),
        kind: ProblemKind::Complaint { complaint: c.clone() },
        robot,
        state,
        time: None,
    })
}

/// The robot's waypoint nearest a point.
fn nearest_point(plan: &Plan, robot: &str, near: [f64; 2]) -> Option<PointRef> {
    let near = Vec2::from_point(near);
    robot_points(plan, robot)
        .into_iter()
        .min_by(|a, b| Vec2::from_point(a.at).dist(near).total_cmp(&Vec2::from_point(b.at).dist(near)))
}

/// The nearest point to `p` where `ok` holds, searching rings 5 map units apart out to 500.
fn nearest_where(p: Vec2, ok: impl Fn(Vec2) -> bool) -> Option<Vec2> {
    for ring in 1..=100 {
        let r = ring as f64 * 5.0;
        let n = 16 + ring * 2;
        let mut best: Option<Vec2> = None;
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let q = p + Vec2::new(a.cos(), a.sin()) * r;
            if ok(q) && best.is_none_or(|b| q.dist(p) < b.dist(p)) {
                best = Some(q);
            }
        }
        if best.is_some() {
            return best;
        }
    }
    None
}

/// Whether a straight leg stays on terrain the vehicle can be on.
fn leg_clear(map: &Map, vehicle: VehicleType, a: Vec2, b: Vec2) -> bool {
    let n = (a.dist(b) / 2.0).ceil().max(1.0) as usize;
    (0..=n).all(|k| terrain_ok(map, vehicle, a + (b - a) * (k as f64 / n as f64)))
}

/// The points of a robot's state.
fn state_points(plan: &Plan, robot: &str, state: &str) -> Vec<PointRef> {
    robot_points(plan, robot).into_iter().filter(|p| p.state == state).collect()
}

/// Where the robot was when it entered `state` last before `t`.
fn position_entering(base: &Rehearsal, robot: &str, state: &str, t: f64) -> Option<Vec2> {
    let entered = base.trace.iter().rev().find_map(|r| match r {
        TraceRecord::Robot { t: at, robot: who, event: armada_runtime::Event::Entered { state: s, .. } }
            if who == robot && s == state && *at <= t + 1e-9 =>
        {
            Some(*at)
        }
        _ => None,
    })?;
    base.trace.iter().find_map(|r| match r {
        TraceRecord::Pose { t, robot: who, x, y, .. } if who == robot && *t >= entered - 1e-9 => {
            Some(Vec2::new(*x, *y))
        }
        _ => None,
    })
}

/// The vehicle of a robot of the plan's team.
fn vehicle_of(plan: &Plan, robot: &str) -> Option<VehicleType> {
    plan.team.robot(robot).map(|r| r.vehicle)
}

/// The edits worth trying for a problem, each with why, in the order they are proposed.
fn candidates(
    plan: &Plan,
    base: &Rehearsal,
    problem: &Problem,
    store: Option<&dyn CaseStore>,
) -> Vec<Candidate> {
    let mut out = Vec::new();
    match &problem.kind {
        ProblemKind::WaypointOnLand { point } => off_terrain_repairs(plan, &base.map, point, &mut out),
        ProblemKind::NoProgress { at } => no_progress_repairs(plan, base, problem, *at, store, &mut out),
        ProblemKind::ZoneEntered { zone, number, .. } => {
            zone_repairs(plan, base, problem, *zone, *number, &mut out);
        }
        ProblemKind::TaskNotDone { task_id, .. } => task_repairs(plan, *task_id, store, &mut out),
        ProblemKind::OutOfFuel => {
            if let Some(robot) = &problem.robot {
                robot_task_repairs(plan, robot, store, &mut out);
            }
        }
        ProblemKind::Complaint { complaint } => complaint_repairs(plan, complaint, store, &mut out),
        ProblemKind::AuctionFailed { .. } | ProblemKind::RenegedTwice { .. } => {}
    }
    out
}

/// Deleting a point of a list of waypoints (a lone point cannot go).
fn deletion(point: &PointRef) -> Option<Candidate> {
    point
        .index
        .is_some()
        .then(|| Candidate::new(Edit::DeletePoint { point: point.clone() }, "the route goes on without it"))
}

/// A waypoint off its vehicle's terrain: moved to the nearest point the vehicle can reach, or
/// dropped from its list.
fn off_terrain_repairs(plan: &Plan, map: &Map, point: &PointRef, out: &mut Vec<Candidate>) {
    if let Some(v) = vehicle_of(plan, &point.robot) {
        if let Some(q) = nearest_where(Vec2::from_point(point.at), |q| terrain_ok(map, v, q)) {
            out.push(Candidate::new(
                Edit::MovePoint { point: point.clone(), to: q.point() },
                format!("the nearest point a {v} can reach"),
            ));
        }
    }
    out.extend(deletion(point));
}

/// A robot stuck in a state: a way round to each of the state's points, a sweep kept on the
/// map, its task's repairs, and harder steering round obstacles.
fn no_progress_repairs(
    plan: &Plan,
    base: &Rehearsal,
    problem: &Problem,
    at: [f64; 2],
    store: Option<&dyn CaseStore>,
    out: &mut Vec<Candidate>,
) {
    let (Some(robot), Some(state)) = (&problem.robot, &problem.state) else { return };
    let Some(v) = vehicle_of(plan, robot) else { return };
    let here = Vec2::from_point(at);
    for point in state_points(plan, robot, state) {
        if let Some(via) = way_round(&base.map, v, here, Vec2::from_point(point.at)) {
            out.push(Candidate::new(
                Edit::AddWaypoint { before: point.clone(), via: vec![via.point()] },
                "a way round what blocks the straight line",
            ));
        }
    }
    out.extend(area_kept_on_map(plan, &base.map, robot, state));
    robot_task_repairs(plan, robot, store, out);
    out.extend(steer_harder(plan, robot, state));
}

/// A point from which both legs (from `here`, on to `goal`) are clear: of the nearest ring
/// round `here` (60, 120 or 200 map units) that has any, the one of the shortest way.
fn way_round(map: &Map, v: VehicleType, here: Vec2, goal: Vec2) -> Option<Vec2> {
    let mut vias: Vec<Vec2> = Vec::new();
    for ring in [60.0, 120.0, 200.0] {
        for k in 0..16 {
            let a = std::f64::consts::TAU * k as f64 / 16.0;
            let q = here + Vec2::new(a.cos(), a.sin()) * ring;
            if leg_clear(map, v, here, q) && leg_clear(map, v, q, goal) {
                vias.push(q);
            }
        }
        if !vias.is_empty() {
            break;
        }
    }
    vias.sort_by(|a, b| (a.dist(here) + a.dist(goal)).total_cmp(&(b.dist(here) + b.dist(goal))));
    vias.first().copied()
}

/// A sweep whose area runs off the map: its corners kept 5 units inside the map's edges.
fn area_kept_on_map(plan: &Plan, m: &Map, robot: &str, state: &str) -> Option<Candidate> {
    let (fsa, area) = survey_area(plan, robot, state)?;
    let inside = |p: [f64; 2]| {
        [
            p[0].clamp(m.origin.x + 5.0, m.origin.x + m.width - 5.0),
            p[1].clamp(m.origin.y + 5.0, m.origin.y + m.height - 5.0),
        ]
    };
    let clipped: Vec<[f64; 2]> = area.iter().map(|p| inside(*p)).collect();
    (clipped != area).then(|| {
        Candidate::new(
            Edit::SetParam {
                robot: robot.to_string(),
                fsa,
                state: state.to_string(),
                param: "Area".into(),
                from: Some(Value::List(area.iter().map(|p| Value::point(*p)).collect())),
                to: Value::List(clipped.iter().map(|p| Value::point(*p)).collect()),
            },
            "its area runs off the map: the sweep stops at the edge",
        )
    })
}

/// The state's avoid_obstacle_gain doubled, from 1 at the least to 10 at the most (from 0.5
/// when the state leaves it to its default).
fn steer_harder(plan: &Plan, robot: &str, state: &str) -> Option<Candidate> {
    let (fsa, gain) = find_state(plan, robot, state)?;
    let now = gain.unwrap_or(0.5);
    Some(Candidate::new(
        Edit::SetParam {
            robot: robot.to_string(),
            fsa,
            state: state.to_string(),
            param: "avoid_obstacle_gain".into(),
            from: gain.map(Value::Float),
            to: Value::Float((now * 2.0).clamp(1.0, 10.0)),
        },
        "steer harder round obstacles",
    ))
}

/// A robot that entered a zone: a point inside the zone moved out of it; the way to a point
/// beyond it routed round the zone's corners (at most two routes, shortest first).
fn zone_repairs(
    plan: &Plan,
    base: &Rehearsal,
    problem: &Problem,
    zone: ZoneKind,
    number: usize,
    out: &mut Vec<Candidate>,
) {
    let (Some(robot), Some(state)) = (&problem.robot, &problem.state) else { return };
    let Some(z) = base.zones.iter().find(|z| z.kind == zone && z.number == number) else { return };
    let Some(v) = vehicle_of(plan, robot) else { return };
    let start = problem.time.and_then(|t| position_entering(base, robot, state, t));
    for point in state_points(plan, robot, state) {
        let goal = Vec2::from_point(point.at);
        if z.contains(goal) {
            let map = &base.map;
            if let Some(q) = nearest_where(goal, |q| !z.contains(q) && terrain_ok(map, v, q)) {
                out.push(Candidate::new(
                    Edit::MovePoint { point: point.clone(), to: q.point() },
                    format!("the nearest point outside the {}", zone.describe()),
                ));
            }
            continue;
        }
        let Some(from) = start else { continue };
        for r in routes_round(&base.map, z, v, from, goal).into_iter().take(2) {
            out.push(Candidate::new(
                Edit::AddWaypoint { before: point.clone(), via: r.iter().map(|c| c.point()).collect() },
                format!("round the {} instead of through it", zone.describe()),
            ));
        }
    }
}

/// The routes from `from` to `goal` round a zone by one corner of its box (30 units out), or
/// where none is clear by two corners next to each other; shortest first.
fn routes_round(map: &Map, z: &Zone, v: VehicleType, from: Vec2, goal: Vec2) -> Vec<Vec<Vec2>> {
    let corners = z.around(30.0);
    let ok = |c: &Vec2| terrain_ok(map, v, *c);
    let clear = |a: Vec2, b: Vec2| !z.crosses(a, b) && leg_clear(map, v, a, b);
    let mut routes: Vec<Vec<Vec2>> =
        corners.iter().filter(|c| ok(c) && clear(from, **c) && clear(**c, goal)).map(|c| vec![*c]).collect();
    if routes.is_empty() {
        for i in 0..4 {
            for j in [(i + 1) % 4, (i + 3) % 4] {
                let (a, b) = (corners[i], corners[j]);
                if ok(&a) && ok(&b) && clear(from, a) && clear(a, b) && clear(b, goal) {
                    routes.push(vec![a, b]);
                }
            }
        }
    }
    let length = |r: &Vec<Vec2>| {
        let mut d = from.dist(r[0]) + r[r.len() - 1].dist(goal);
        for w in r.windows(2) {
            d += w[0].dist(w[1]);
        }
        d
    };
    routes.sort_by(|a, b| length(a).total_cmp(&length(b)));
    routes
}

/// What the operator complained of: a task's or a robot's task's repairs, a waypoint moved or
/// dropped, a state's gains switched.
fn complaint_repairs(
    plan: &Plan,
    complaint: &Complaint,
    store: Option<&dyn CaseStore>,
    out: &mut Vec<Candidate>,
) {
    match complaint {
        Complaint::Task { task_id } => task_repairs(plan, *task_id, store, out),
        Complaint::Robot { robot } => robot_task_repairs(plan, robot, store, out),
        Complaint::Point { robot, near, to } => {
            if let Some(point) = nearest_point(plan, robot, *near) {
                if let Some(to) = to {
                    out.push(Candidate::new(
                        Edit::MovePoint { point: point.clone(), to: *to },
                        "where the operator says",
                    ));
                }
                out.extend(deletion(&point));
            }
        }
        Complaint::Behavior { robot, state } => switched_gains(plan, robot, state, out),
        Complaint::Zone { .. } => {}
    }
}

/// Each gain of the state's behaviour switched: off (0) if it pulls, on (1) if it does not.
fn switched_gains(plan: &Plan, robot: &str, state: &str, out: &mut Vec<Candidate>) {
    let Some((fsa, s)) = fsas_of(plan, robot)
        .into_iter()
        .find_map(|RobotFsa { name, fsa }| fsa.state(state).map(|s| (name.map(String::from), s.clone())))
    else {
        return;
    };
    let prim = armada_mission::catalogue::catalogue().behavior(&s.behavior);
    for spec in prim.map(|p| p.params.clone()).unwrap_or_default() {
        if !spec.name.ends_with("_gain") {
            continue;
        }
        let now = s.params.get(&spec.name).or(spec.default.as_ref()).and_then(Value::as_f64).unwrap_or(0.0);
        let (to, why) = if now > 0.0 { (0.0, "switch it off") } else { (1.0, "switch it on") };
        out.push(Candidate::new(
            Edit::SetParam {
                robot: robot.to_string(),
                fsa: fsa.clone(),
                state: state.to_string(),
                param: spec.name.clone(),
                from: s.params.get(&spec.name).cloned(),
                to: Value::Float(to),
            },
            format!("{why}: {} of {}", spec.name, s.behavior),
        ));
    }
}

/// A Survey state's area: which FSA, and the corners.
fn survey_area(plan: &Plan, robot: &str, state: &str) -> Option<(Option<String>, Vec<[f64; 2]>)> {
    fsas_of(plan, robot).into_iter().find_map(|RobotFsa { name, fsa }| {
        let s = fsa.state(state).filter(|s| s.behavior == "Survey")?;
        let Value::List(items) = s.params.get("Area")? else { return None };
        Some((name.map(String::from), items.iter().filter_map(Value::as_point).collect()))
    })
}

/// A state of the robot's FSAs: which FSA, and its avoid_obstacle_gain if it sets one.
fn find_state(plan: &Plan, robot: &str, state: &str) -> Option<(Option<String>, Option<f64>)> {
    fsas_of(plan, robot).into_iter().find_map(|RobotFsa { name, fsa }| {
        let s = fsa.state(state)?;
        armada_mission::catalogue::catalogue().behavior(&s.behavior)?.param("avoid_obstacle_gain")?;
        Some((name.map(String::from), s.params.get("avoid_obstacle_gain").and_then(Value::as_f64)))
    })
}

/// The repairs of the task a robot holds, if it holds one.
fn robot_task_repairs(plan: &Plan, robot: &str, store: Option<&dyn CaseStore>, out: &mut Vec<Candidate>) {
    if let Some(a) = plan.assignments.iter().find(|a| a.robot == robot) {
        task_repairs(plan, a.task_id, store, out);
    }
}

/// The repairs of a task that went wrong: a faster cap, another robot, another case.
fn task_repairs(plan: &Plan, task_id: u32, store: Option<&dyn CaseStore>, out: &mut Vec<Candidate>) {
    let Some(a) = plan.assignments.iter().find(|a| a.task_id == task_id) else { return };
    let Some(task) = plan.request.as_ref().and_then(|r| r.task(task_id)) else { return };
    let robot = plan.team.robot(&a.robot);
    if let (Some(cap), Some(r)) = (plan.globals.get("MaxVelocity").and_then(Value::as_f64), robot) {
        if cap < r.speed() {
            out.push(Candidate::new(
                Edit::SetGlobal {
                    name: "MaxVelocity".into(),
                    from: Some(Value::Float(cap)),
                    to: Value::Float(r.speed()),
                },
                format!("{} can go {} but the mission caps every robot at {cap}", a.robot, r.speed()),
            ));
        }
    }
    if let Ok(spec) = TaskSpec::from_task(task) {
        for idle in idle_bidders(plan, &spec).into_iter().take(3) {
            out.push(Candidate::new(
                Edit::SwapRobot { task_id, from: a.robot.clone(), to: idle.robot, bid: idle.bid },
                idle.why,
            ));
        }
    }
    let (Some(store), Some(request), Some(r)) = (store, &plan.request, robot) else { return };
    let mut other_cases = 0;
    for m in store.retrieve(&Query::for_task(task, 1), 4) {
        if m.case_id == a.case_id {
            continue;
        }
        let Ok(case) = store.get(&m.case_id) else { continue };
        let adaptation = Adaptation::for_task(request, task, vec![RobotSlot::at(&r.id, r.position)]);
        let Ok(adapted) = adapt(&case, &adaptation) else { continue };
        let Some(fsa) = adapted.mission.robots.first().map(|rm| rm.fsa.clone()) else { continue };
        if !adapted.mission.sub_fsas.is_empty() {
            continue;
        }
        out.push(Candidate::new(
            Edit::UseCase {
                task_id,
                robot: a.robot.clone(),
                was: Some(a.case_id.clone()),
                case_id: m.case_id.clone(),
                similarity: m.similarity,
                fsa,
            },
            format!("the library's next case for {} ({})", task.name, m.name),
        ));
        other_cases += 1;
        if other_cases >= 2 {
            break;
        }
    }
}

/// A robot of the team without a task that bids for one.
struct IdleBid {
    robot: String,
    /// Its bid, from 0 (exclusive) to 1.
    bid: f64,
    /// The bid in words.
    why: String,
}

/// The team's robots without an FSA in the plan (leaders aside) that bid for a task, highest
/// bid first, ties by id.
fn idle_bidders(plan: &Plan, spec: &TaskSpec) -> Vec<IdleBid> {
    let mut bids: Vec<IdleBid> = plan
        .team
        .robots
        .iter()
        .filter(|r| !plan.robots.contains_key(&r.id) && !r.leader)
        .filter_map(|r| {
            let bid = RobotProfile::of(r).evaluate(spec, Instant::ZERO).ok()?;
            Some(IdleBid {
                robot: r.id.clone(),
                bid: bid.value,
                why: format!("{} bids {:.3} for it and has no task", r.id, bid.value),
            })
        })
        .collect();
    bids.sort_by(|x, y| y.bid.total_cmp(&x.bid).then_with(|| x.robot.cmp(&y.robot)));
    bids
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tried(proposed: usize, fixed: bool, tasks_done: usize, problems: usize, time: f64) -> Tried {
        Tried {
            edit: Edit::SetGlobal { name: "MaxVelocity".into(), from: None, to: Value::Float(1.0) },
            reason: String::new(),
            fixed,
            after: Summary { success: false, tasks_done, tasks_total: 3, time, problems },
            proposed,
        }
    }

    #[test]
    fn a_fix_ranks_first_then_tasks_done_problems_left_time_and_the_order_proposed() {
        let mut all = [
            tried(0, false, 3, 0, 10.0),
            tried(1, true, 1, 2, 90.0),
            tried(2, true, 2, 2, 90.0),
            tried(3, true, 2, 1, 90.0),
            tried(4, true, 2, 1, 80.0),
            tried(5, true, 2, 1, 80.0),
        ];
        all.sort_by(Tried::best_first);
        let order: Vec<usize> = all.iter().map(|t| t.proposed).collect();
        assert_eq!(order, [4, 5, 3, 2, 1, 0]);
    }
}
