//! Whether a scenario's parts fit together: every FSA has a robot, every task's target exists,
//! robots start where their vehicles can be, the numbers are sane. The first problem found is
//! reported, in the order the checks are written.

use super::{Scenario, TaskGoal};
use crate::fault::{UnknownFault, parse_fault};
use crate::map::Map;
use armada_mission::team::{Robot, VehicleType};
use armada_mission::value::fmt_number;
use armada_runtime::Vec2;

/// The most steps a rehearsal takes: two simulated days at the default step of 0.5 s. A tiny
/// `dt` would otherwise make a run that never ends.
pub const MAX_STEPS: u64 = 345_600;

/// Why a scenario's parts do not fit together. (Each variant's fields are what its message
/// names.)
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[allow(missing_docs)]
pub enum ScenarioProblem {
    /// The time step is out of range.
    #[error("expected dt from above 0 to 10 seconds, found {}", fmt_number(*.0))]
    Step(f64),
    /// The time limit is not a positive number of seconds.
    #[error("expected a time_limit above 0, found {}", fmt_number(*.0))]
    TimeLimit(f64),
    /// More steps than a rehearsal takes (a tiny `dt`, a huge `time_limit`).
    #[error(
        "expected at most {MAX_STEPS} steps (time_limit / dt), found {} s / {} s: give a larger dt or a shorter time_limit",
        fmt_number(*time_limit),
        fmt_number(*dt)
    )]
    TooManySteps { time_limit: f64, dt: f64 },
    /// The radio's loss or latency is out of range.
    #[error("expected comms.loss from 0 to 1 and comms.latency of 0 or more")]
    Comms,
    /// The random fault rate is out of range.
    #[error("expected fault_rate from 0 to 1 per robot per second, found {}", fmt_number(*.0))]
    FaultRate(f64),
    /// The mission has an FSA for a robot the team lacks.
    #[error(
        "the mission has an FSA for robot \"{robot}\", which the team does not have (the team has {team})"
    )]
    FsaWithoutRobot { robot: String, team: String },
    /// A robot starts off the map.
    #[error("robot \"{robot}\" starts at ({x}, {y}), outside the {width} x {height} map")]
    StartsOffMap { robot: String, x: f64, y: f64, width: f64, height: f64 },
    /// A robot starts on terrain its vehicle cannot be on.
    #[error("robot \"{robot}\" is a {vehicle} and starts on {terrain} at ({x}, {y})")]
    StartsOnWrongTerrain { robot: String, vehicle: VehicleType, terrain: &'static str, x: f64, y: f64 },
    /// A task names a robot to do it that the team lacks.
    #[error("task \"{task}\" is to be done by robot \"{robot}\", which the team does not have")]
    TaskRobot { task: String, robot: String },
    /// Two tasks share an id.
    #[error("the task id \"{0}\" is used twice")]
    DuplicateTask(String),
    /// A task's goal names something the scenario does not have.
    #[error("task \"{task}\" names {missing}, which the scenario does not have")]
    TaskTarget { task: String, missing: String },
    /// A vessel cannot sail.
    #[error("vessel \"{0}\" needs a route of at least one point and a speed of 0 or more")]
    VesselRoute(String),
    /// A fault strikes a robot the team lacks.
    #[error("a fault strikes robot \"{0}\", which the team does not have")]
    FaultRobot(String),
    /// A fault's kind is unknown.
    #[error("the fault on \"{robot}\" at {at}: {source}")]
    FaultKind { robot: String, at: f64, source: UnknownFault },
}

impl Scenario {
    /// Checks that the parts fit: every FSA has a robot, every task's target exists, robots
    /// start where their vehicles can be, numbers are sane.
    pub fn check(&self) -> Result<(), ScenarioProblem> {
        self.check_numbers()?;
        for r in &self.mission.robots {
            if self.team.robot(&r.id).is_none() {
                let team = self.team.robots.iter().map(|r| r.id.as_str()).collect::<Vec<_>>().join(", ");
                return Err(ScenarioProblem::FsaWithoutRobot { robot: r.id.clone(), team });
            }
        }
        for r in &self.team.robots {
            check_start(&self.map, r)?;
        }
        self.check_tasks()?;
        for v in &self.vessels {
            if v.route.is_empty() || !(v.speed >= 0.0 && v.speed.is_finite()) {
                return Err(ScenarioProblem::VesselRoute(v.id.clone()));
            }
        }
        for f in &self.faults {
            if self.team.robot(&f.robot).is_none() {
                return Err(ScenarioProblem::FaultRobot(f.robot.clone()));
            }
            parse_fault(&f.kind).map_err(|source| ScenarioProblem::FaultKind {
                robot: f.robot.clone(),
                at: f.at,
                source,
            })?;
        }
        Ok(())
    }

    fn check_numbers(&self) -> Result<(), ScenarioProblem> {
        if !(self.dt > 0.0 && self.dt <= 10.0) {
            return Err(ScenarioProblem::Step(self.dt));
        }
        if !(self.time_limit > 0.0 && self.time_limit.is_finite()) {
            return Err(ScenarioProblem::TimeLimit(self.time_limit));
        }
        if self.time_limit / self.dt > MAX_STEPS as f64 {
            return Err(ScenarioProblem::TooManySteps { time_limit: self.time_limit, dt: self.dt });
        }
        if !(0.0..=1.0).contains(&self.comms.loss) || self.comms.latency < 0.0 {
            return Err(ScenarioProblem::Comms);
        }
        if !(0.0..=1.0).contains(&self.fault_rate) {
            return Err(ScenarioProblem::FaultRate(self.fault_rate));
        }
        Ok(())
    }

    fn check_tasks(&self) -> Result<(), ScenarioProblem> {
        let mut ids: Vec<&str> = Vec::new();
        for t in &self.tasks {
            if let Some(by) = &t.by {
                if self.team.robot(by).is_none() {
                    return Err(ScenarioProblem::TaskRobot { task: t.id.clone(), robot: by.clone() });
                }
            }
            if ids.contains(&t.id.as_str()) {
                return Err(ScenarioProblem::DuplicateTask(t.id.clone()));
            }
            ids.push(&t.id);
            if let Some(missing) = self.missing_target(&t.goal) {
                return Err(ScenarioProblem::TaskTarget { task: t.id.clone(), missing });
            }
        }
        Ok(())
    }

    /// What a goal names that the scenario lacks, as the message says it.
    fn missing_target(&self, goal: &TaskGoal) -> Option<String> {
        let vessel = |id: &str| self.vessels.iter().any(|v| v.id == id);
        let object = |id: &str| self.objects.iter().any(|o| o.id == id);
        let mine = |id: &str| self.mines.iter().any(|m| m.id == id);
        match goal {
            TaskGoal::Neutralize { mine: m } => (!mine(m)).then(|| format!("mine \"{m}\"")),
            TaskGoal::Intercept { vessel: v, .. } | TaskGoal::Track { vessel: v, .. } => {
                (!vessel(v)).then(|| format!("vessel \"{v}\""))
            }
            TaskGoal::Dispose { object: o } => (!object(o)).then(|| format!("object \"{o}\"")),
            TaskGoal::Inspect { target, .. } => (!vessel(target) && !object(target) && !mine(target))
                .then(|| format!("object, vessel or mine \"{target}\"")),
            TaskGoal::Reach { robot: Some(r), .. } => {
                self.team.robot(r).is_none().then(|| format!("robot \"{r}\""))
            }
            TaskGoal::Reach { .. } => None,
        }
    }
}

fn check_start(map: &Map, r: &Robot) -> Result<(), ScenarioProblem> {
    let p = Vec2::from_point(r.position);
    if !map.contains(p) {
        return Err(ScenarioProblem::StartsOffMap {
            robot: r.id.clone(),
            x: p.x,
            y: p.y,
            width: map.width,
            height: map.height,
        });
    }
    let land = map.is_land(p);
    let wrong = if land {
        !crate::sensors::allowed_on_land(r.vehicle)
    } else {
        !crate::sensors::allowed_on_water(r.vehicle)
    };
    if wrong {
        return Err(ScenarioProblem::StartsOnWrongTerrain {
            robot: r.id.clone(),
            vehicle: r.vehicle,
            terrain: if land { "land" } else { "water" },
            x: p.x,
            y: p.y,
        });
    }
    Ok(())
}
