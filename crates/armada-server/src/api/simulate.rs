//! `POST /api/simulate`: rehearses a plan in armada-sim on the server and returns what the
//! page plays back: the map, the world's robots, vessels, mines, objects and tasks, frames
//! sampled through the run (every robot's pose, fuel, status and states; the vessels' places;
//! which mines are cleared and objects disposed of; each task's status), the events of the
//! trace, and the metrics.
//!
//! A plan is rehearsed in the scenario `armada_sim::rehearsal::scenario_for_plan` gives it, as
//! `armada simulate PLAN.json` does: a pre-mission or hybrid plan in the world its tasks imply,
//! a runtime plan in its mission type's world.
//!
//! Rehearsals run as heavy work ([`AppState::heavy`]), at most `Config::simulations` at once;
//! a rehearsal past the request's budget stops between two steps.

use crate::body::JsonBody;
use crate::error::ApiError;
use crate::inputs;
use crate::state::{AppState, Budget, MAX_SIM_TIME};
use armada_mission::plan::Plan;
use armada_mission::validate::has_errors;
use armada_mission::vocabulary::vocabulary;
use armada_sim::Scenario;
use armada_sim::map::Map;
use armada_sim::rehearsal::{RehearsalError, runtime_world_text, scenario_for_plan};
use armada_sim::scenario::{FaultSpec, ScenarioFile, TaskGoal};
use armada_sim::world::{Metrics, Status, TaskStatus, TraceRecord, World};
use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The most frames a rehearsal sends back (a longer run is sampled more sparsely).
pub const MAX_FRAMES: usize = 4000;
/// The most trace events a rehearsal sends back.
pub const MAX_EVENTS: usize = 20_000;

/// The body of `POST /api/simulate`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateBody {
    /// The plan: its JSON object, or the text of a plan document.
    pub plan: serde_json::Value,
    /// The seed of the run's randomness.
    #[serde(default = "one")]
    pub seed: u64,
    /// Faults to strike: `{"robot": "uuv1", "kind": "drive", "at": 30}`; kinds `drive`,
    /// `radio`, `fuel_leak`, `sensor:NAME`.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// Stop at this simulated time, if before the world's own limit.
    #[serde(default)]
    pub time_limit: Option<f64>,
    /// The lesioned baseline (a runtime design without reneging and re-auction).
    #[serde(default)]
    pub lesion: bool,
    /// Seconds between frames (default 1; made larger when the run would give more than
    /// `MAX_FRAMES`).
    #[serde(default)]
    pub frame_every: Option<f64>,
}

fn one() -> u64 {
    1
}

/// A robot of the world.
#[derive(Debug, Serialize)]
pub struct RobotInfo {
    id: String,
    vehicle: String,
    leader: bool,
}

/// A vessel, mine or object of the world.
#[derive(Debug, Serialize)]
pub struct Thing {
    id: String,
    class: String,
    position: [f64; 2],
}

/// A task of the world.
#[derive(Debug, Serialize)]
pub struct TaskInfo {
    id: String,
    goal: TaskGoal,
    by: Option<String>,
}

/// The world at one instant. Robots as `[x, y, heading, fuel, state, status]` (state an index
/// into `states`; status 0 active, 1 finished, 2 lost), vessels as `[x, y]`, mines as whether
/// each is cleared, objects as `[x, y, disposed]`, tasks as 0 open, 1 done, 2 failed.
#[derive(Debug, Serialize)]
pub struct Frame {
    t: f64,
    robots: Vec<(f64, f64, f64, f64, usize, u8)>,
    vessels: Vec<(f64, f64)>,
    mines: Vec<bool>,
    objects: Vec<(f64, f64, bool)>,
    tasks: Vec<u8>,
}

/// The answer of `POST /api/simulate`.
#[derive(Debug, Serialize)]
pub struct Rehearsal {
    name: String,
    seed: u64,
    map: Map,
    dt: f64,
    frame_every: f64,
    robots: Vec<RobotInfo>,
    vessels: Vec<Thing>,
    mines: Vec<Thing>,
    objects: Vec<Thing>,
    tasks: Vec<TaskInfo>,
    states: Vec<String>,
    frames: Vec<Frame>,
    events: Vec<serde_json::Value>,
    events_truncated: bool,
    metrics: Metrics,
}

fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// `GET /api/worlds`: the world a runtime plan of each mission type is rehearsed in (its map
/// and what happens in it), so the runtime wizard can show the right map.
pub async fn worlds() -> Result<Json<serde_json::Value>, ApiError> {
    let mut out = Vec::new();
    for m in &vocabulary().mission_type {
        let Some(text) = runtime_world_text(&m.cli) else { continue };
        let file = ScenarioFile::parse(text)
            .map_err(|e| ApiError::internal(format!("the built-in world {}:{e}", m.cli)))?;
        let map = match &file.map {
            armada_sim::scenario::MapRef::Builtin(name) => name.clone(),
            armada_sim::scenario::MapRef::Overlay { overlay, .. } => overlay.clone(),
        };
        out.push(serde_json::json!({
            "mission_type": m.cli, "name": m.name, "description": m.description,
            "map": map, "world": file.description, "time_limit": file.time_limit,
        }));
    }
    Ok(Json(serde_json::json!({ "worlds": out })))
}

/// The scenario a plan is rehearsed in.
pub fn scenario_for(plan: &Plan, time_limit: Option<f64>) -> Result<Scenario, ApiError> {
    let problems = plan.validate();
    if has_errors(&problems) {
        return Err(ApiError::diagnostics("plan", "plan", problems));
    }
    let mut scenario = scenario_for_plan(plan, time_limit).map_err(|e| match e {
        RehearsalError::UnknownMissionType { .. } | RehearsalError::NoWorld(_) => {
            ApiError::invalid("plan.mission_type", format!("plan.mission_type: {e}"))
        }
        e => ApiError::invalid("plan", format!("plan: {e}")),
    })?;
    scenario.time_limit = scenario.time_limit.min(MAX_SIM_TIME);
    Ok(scenario)
}

/// Checks the body of `POST /api/simulate` and reads its plan.
pub fn simulate_input(body: &SimulateBody) -> Result<Plan, ApiError> {
    check_body(body)?;
    inputs::plan("plan", &body.plan)
}

fn check_body(body: &SimulateBody) -> Result<(), ApiError> {
    if let Some(t) = body.time_limit {
        if !(t > 0.0 && t <= MAX_SIM_TIME) {
            return Err(ApiError::invalid(
                "time_limit",
                format!("time_limit: expected seconds above 0 and at most {MAX_SIM_TIME}, found {t}"),
            ));
        }
    }
    if let Some(f) = body.frame_every {
        if !(f > 0.0 && f.is_finite()) {
            return Err(ApiError::invalid(
                "frame_every",
                format!("frame_every: expected seconds above 0, found {f}"),
            ));
        }
    }
    check_faults(&body.faults)
}

/// Checks each fault's time and kind (its robot is checked against the rehearsal's team).
pub fn check_faults(faults: &[FaultSpec]) -> Result<(), ApiError> {
    for (i, f) in faults.iter().enumerate() {
        if !(f.at >= 0.0 && f.at.is_finite()) {
            return Err(ApiError::invalid(
                &format!("faults[{i}].at"),
                format!("faults[{i}].at: expected a time of 0 seconds or more, found {}", f.at),
            ));
        }
        armada_sim::fault::parse_fault(&f.kind)
            .map_err(|m| ApiError::invalid(&format!("faults[{i}].kind"), format!("faults[{i}].kind: {m}")))?;
    }
    Ok(())
}

/// Checks that each fault strikes a robot of the team.
pub fn check_fault_robots(faults: &[FaultSpec], team: &armada_mission::team::Team) -> Result<(), ApiError> {
    for (i, f) in faults.iter().enumerate() {
        if team.robot(&f.robot).is_none() {
            let field = format!("faults[{i}].robot");
            return Err(ApiError::invalid(
                &field,
                format!(
                    "{field}: expected a robot of the rehearsal ({}), found \"{}\"",
                    team.robots.iter().map(|r| r.id.as_str()).collect::<Vec<_>>().join(", "),
                    f.robot
                ),
            ));
        }
    }
    Ok(())
}

fn status_code(s: &Status) -> u8 {
    match s {
        Status::Active => 0,
        Status::Finished => 1,
        Status::Lost { .. } => 2,
    }
}

fn task_code(s: &TaskStatus) -> u8 {
    match s {
        TaskStatus::Open => 0,
        TaskStatus::Done { .. } => 1,
        TaskStatus::Failed { .. } => 2,
    }
}

/// Interns state paths (`Patrol > Approach`) so each frame carries an index.
struct States {
    names: Vec<String>,
    index: BTreeMap<String, usize>,
}

impl States {
    fn of(&mut self, path: Vec<String>) -> usize {
        let name = path.join(" > ");
        if let Some(i) = self.index.get(&name) {
            return *i;
        }
        self.names.push(name.clone());
        self.index.insert(name, self.names.len() - 1);
        self.names.len() - 1
    }
}

fn frame(world: &World, states: &mut States) -> Frame {
    Frame {
        t: r2(world.time),
        robots: world
            .robots
            .iter()
            .map(|r| {
                let state = states.of(r.state_path());
                (r2(r.position.x), r2(r.position.y), r2(r.heading), r2(r.fuel), state, status_code(&r.status))
            })
            .collect(),
        vessels: world.vessels.iter().map(|v| (r2(v.position.x), r2(v.position.y))).collect(),
        mines: world.mines.iter().map(|m| m.neutralized).collect(),
        objects: world.objects.iter().map(|o| (r2(o.position.x), r2(o.position.y), o.disposed)).collect(),
        tasks: world.tasks.iter().map(|t| task_code(&t.status)).collect(),
    }
}

/// Runs a rehearsal to its end (blocking: call it off the async threads), or until `budget`
/// is spent.
pub fn rehearse(
    scenario: Scenario,
    seed: u64,
    frame_every: f64,
    budget: &Budget,
) -> Result<Rehearsal, ApiError> {
    scenario.check().map_err(|m| ApiError::invalid("plan", format!("plan: cannot be rehearsed: {m}")))?;
    let name = scenario.name.clone();
    let map = scenario.map.clone();
    let robots = scenario
        .team
        .robots
        .iter()
        .map(|r| RobotInfo { id: r.id.clone(), vehicle: r.vehicle.name().to_string(), leader: r.leader })
        .collect();
    let vessels = scenario
        .vessels
        .iter()
        .map(|v| Thing { id: v.id.clone(), class: v.class.clone(), position: v.route[0] })
        .collect();
    let mines = scenario
        .mines
        .iter()
        .map(|m| Thing { id: m.id.clone(), class: "Mine".into(), position: m.position })
        .collect();
    let objects = scenario
        .objects
        .iter()
        .map(|o| Thing { id: o.id.clone(), class: o.class.clone(), position: o.position })
        .collect();
    let tasks = scenario
        .tasks
        .iter()
        .map(|t| TaskInfo { id: t.id.clone(), goal: t.goal.clone(), by: t.by.clone() })
        .collect();
    let mut world =
        World::new(scenario, seed).map_err(|e| ApiError::invalid("plan", format!("plan: {e}")))?;
    let dt = world.scenario.dt;
    let total_steps = (world.scenario.time_limit / dt).ceil().max(1.0) as usize;
    let mut every = ((frame_every / dt).round() as usize).max(1);
    every = every.max(total_steps.div_ceil(MAX_FRAMES));
    let mut states = States { names: Vec::new(), index: BTreeMap::new() };
    let mut frames = vec![frame(&world, &mut states)];
    let mut events = Vec::new();
    let mut events_truncated = false;
    let mut step = 0usize;
    let mut trace = Vec::new();
    while !world.is_over() {
        if budget.spent() {
            return Err(budget.exceeded());
        }
        trace.clear();
        world.step(&mut trace, false);
        for record in &trace {
            if matches!(record, TraceRecord::Pose { .. }) {
                continue;
            }
            if events.len() < MAX_EVENTS {
                events.push(serde_json::to_value(record).unwrap_or(serde_json::Value::Null));
            } else {
                events_truncated = true;
            }
        }
        step += 1;
        if step % every == 0 {
            frames.push(frame(&world, &mut states));
        }
    }
    if step % every != 0 {
        frames.push(frame(&world, &mut states));
    }
    let metrics = world.finish();
    Ok(Rehearsal {
        name,
        seed,
        map,
        dt,
        frame_every: dt * every as f64,
        robots,
        vessels,
        mines,
        objects,
        tasks,
        states: states.names,
        frames,
        events,
        events_truncated,
        metrics,
    })
}

/// `POST /api/simulate`.
pub async fn simulate(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<SimulateBody>,
) -> Result<Json<Rehearsal>, ApiError> {
    let out = state
        .rehearsal(move |budget| {
            let plan = simulate_input(&body)?;
            let mut scenario = scenario_for(&plan, body.time_limit)?;
            scenario.lesion |= body.lesion;
            check_fault_robots(&body.faults, &scenario.team)?;
            scenario.faults.extend(body.faults);
            rehearse(scenario, body.seed, body.frame_every.unwrap_or(1.0), budget)
        })
        .await?;
    Ok(Json(out))
}
