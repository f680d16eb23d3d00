//! The world a pre-mission or hybrid plan's tasks imply, built so that the plan's own FSAs can
//! be run in it.
//!
//! The map is the request's overlay (a built-in map of that name); the team stands where the
//! team file puts it. Each allocated task gets what its robot's FSA looks for, at the task's
//! place: a mine for a mine hunter, a vessel for an interceptor or a tracker (on the move), an
//! explosive, a person, a container. Each task gets the goal its type and its FSA imply:
//! a vessel intercepted, kept under watch, inspected; a mine neutralised if the FSA
//! neutralises, found if it only reports; an explosive disposed of; a place reached.

use super::{DEFAULT_TIME_LIMIT, PlanTaskId, RehearsalError};
use crate::map::Map;
use crate::scenario::{
    CommsSpec, MineSpec, ObjectSpec, Scenario, TaskGoal, TaskSpec, VesselSpec, builtin_map,
};
use armada_mission::fsa::Fsa;
use armada_mission::names::TaskFsaName;
use armada_mission::plan::{Design, Plan};
use armada_mission::request::Task;
use armada_mission::value::Value;
use armada_runtime::world::class_key;
use std::collections::BTreeSet;

/// The built-in map an overlay name stands for: `shore_ovl`, `shore.ovl` and `shore` are the
/// shore map.
pub fn map_for_overlay(overlay: &str) -> Option<&'static str> {
    let base = overlay.trim().to_ascii_lowercase();
    let base =
        base.strip_suffix(".ovl").or_else(|| base.strip_suffix("_ovl")).unwrap_or(&base).replace('_', "-");
    crate::scenario::BUILTIN_MAPS.iter().copied().find(|m| *m == base)
}

/// The object classes an FSA acts on or watches (but its teammates), as class keys.
fn classes_of(fsa: &Fsa) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let params = fsa.states.iter().map(|s| &s.params).chain(fsa.transitions.iter().map(|t| &t.params));
    for p in params {
        for key in ["Objects", "Object", "Targets"] {
            if let Some(Value::Text(s)) = p.get(key) {
                for c in s.split('|').map(class_key).filter(|c| !c.is_empty() && c != "friendly_robot") {
                    out.insert(c);
                }
            }
        }
    }
    out
}

fn uses(fsa: &Fsa, behaviors: &[&str]) -> bool {
    fsa.states.iter().any(|s| behaviors.contains(&s.behavior.as_str()))
}

/// A class key written as a world class (`chemical_agent` -> `Chemical_Agent`).
fn class_name(key: &str) -> String {
    key.split('_')
        .map(|w| {
            let mut c = w.chars();
            match c.next() {
                Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect::<Vec<_>>()
        .join("_")
}

const VESSEL_CLASSES: [&str; 4] = ["enemy", "vessel", "contact", "submarine"];

/// Whether the straight line from `a` to `b` is on the map and at sea all the way.
fn at_sea(map: &Map, a: [f64; 2], b: [f64; 2]) -> bool {
    (0..=20).all(|i| {
        let t = f64::from(i) / 20.0;
        let p = armada_runtime::Vec2::new(a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t);
        map.contains(p) && !map.is_land(p)
    })
}

/// Where a vessel at `at` flees to from a pursuer at `from`: 300 units off (or less) at sea,
/// straight away from the pursuer if it can, else the nearest bearing to that which stays at
/// sea.
fn escape_route(map: &Map, at: [f64; 2], from: [f64; 2]) -> Option<[f64; 2]> {
    let away = (at[1] - from[1]).atan2(at[0] - from[0]);
    for len in [300.0, 200.0, 100.0] {
        // Bearings by how far they turn from "away": 0, +22.5, -22.5, +45 ...
        for k in 0..16 {
            let turn =
                f64::from((k + 1) / 2) * std::f64::consts::PI / 8.0 * if k % 2 == 0 { 1.0 } else { -1.0 };
            let a = away + turn;
            let to = [at[0] + len * a.cos(), at[1] + len * a.sin()];
            if at_sea(map, at, to) {
                return Some(to);
            }
        }
    }
    None
}

/// A square patrol around `at`, as large as stays at sea (none fits: the vessel stays put).
fn patrol_loop(map: &Map, at: [f64; 2]) -> Vec<[f64; 2]> {
    for s in [75.0, 50.0, 25.0] {
        let corners =
            [[at[0] - s, at[1] - s], [at[0] + s, at[1] - s], [at[0] + s, at[1] + s], [at[0] - s, at[1] + s]];
        if (0..4).all(|i| at_sea(map, corners[i], corners[(i + 1) % 4])) {
            return corners.to_vec();
        }
    }
    vec![at]
}

/// The smallest Near distance the FSA watches a class at.
fn near_distance(fsa: &Fsa, class: &str) -> Option<f64> {
    fsa.transitions
        .iter()
        .filter(|t| t.trigger == "Near")
        .filter(|t| matches!(t.params.get("Objects"), Some(Value::Text(s)) if s.split('|').any(|c| class_key(c) == class)))
        .filter_map(|t| t.params.get("Distance").and_then(Value::as_f64))
        .reduce(f64::min)
}

/// The largest stand-off the FSA follows at.
fn stand_off(fsa: &Fsa) -> Option<f64> {
    fsa.states
        .iter()
        .filter(|s| matches!(s.behavior.as_str(), "Follow" | "StayWith"))
        .map(|s| s.params.get("stand_off").and_then(Value::as_f64).unwrap_or(20.0))
        .reduce(f64::max)
}

/// What the plan's tasks put in the world, and the goals that count as each done.
#[derive(Default)]
struct Contents {
    mines: Vec<MineSpec>,
    vessels: Vec<VesselSpec>,
    objects: Vec<ObjectSpec>,
    tasks: Vec<TaskSpec>,
}

/// A vessel moored (speed 0), or under way on a route.
fn vessel(id: String, class: String, route: Vec<[f64; 2]>, speed: f64, looping: bool) -> VesselSpec {
    VesselSpec { id, class, route, speed, depart: 0.0, looping }
}

impl Contents {
    /// Puts in the world what task `task`'s FSA works on, at `at`, and returns the goal that
    /// counts as the task done. `pursuer` is where its robot starts.
    fn place(&mut self, map: &Map, task: &Task, fsa: &Fsa, at: [f64; 2], pursuer: [f64; 2]) -> TaskGoal {
        let id = |what: &str| format!("{what}-{}", task.id);
        let classes = classes_of(fsa);
        let vessel_class = classes.iter().find(|c| VESSEL_CLASSES.contains(&c.as_str())).cloned();
        let object_class =
            classes.iter().find(|c| !VESSEL_CLASSES.contains(&c.as_str()) && c.as_str() != "mine").cloned();
        match task.name.as_str() {
            "MineTask" | "MineOceanTask" | "EODTask" if classes.contains("mine") => {
                self.mines.push(MineSpec { id: id("mine"), position: at });
                if uses(fsa, &["Neutralize", "TerminateObject"]) {
                    TaskGoal::Neutralize { mine: id("mine") }
                } else {
                    // Found: some robot comes within sonar range of it.
                    TaskGoal::Inspect { target: id("mine"), distance: 60.0, duration: 0.0 }
                }
            }
            "EODTask" if object_class.is_some() && uses(fsa, &["PutInEOD"]) => {
                let class = class_name(object_class.as_deref().unwrap_or("explosive"));
                self.objects.push(ObjectSpec { id: id("object"), class, position: at, tests_positive: true });
                TaskGoal::Dispose { object: id("object") }
            }
            "InterceptTask" | "ShoreProtectionTask" if vessel_class.is_some() => {
                let class = vessel_class.as_deref().unwrap_or("enemy");
                let route = match escape_route(map, at, pursuer) {
                    Some(to) => vec![at, to],
                    None => vec![at],
                };
                self.vessels.push(vessel(id("vessel"), class_name(class), route, 3.0, false));
                // Intercepted: within the distance the FSA itself closes to (its Near on the
                // vessel), or 25, whichever is more.
                let distance = near_distance(fsa, class).unwrap_or(0.0).max(25.0) + 5.0;
                TaskGoal::Intercept { vessel: id("vessel"), distance }
            }
            "TrackTask" if vessel_class.is_some() => {
                let class = class_name(vessel_class.as_deref().unwrap_or("enemy"));
                let route = patrol_loop(map, at);
                let speed = if route.len() > 1 { 3.0 } else { 0.0 };
                self.vessels.push(vessel(id("vessel"), class, route, speed, true));
                // Watched: within the FSA's own stand-off (plus room to hold it), or 150.
                let distance = stand_off(fsa).map_or(150.0, |s| (s * 1.5).max(150.0));
                TaskGoal::Track { vessel: id("vessel"), distance, duration: 120.0 }
            }
            _ if vessel_class.is_some() => {
                let class = class_name(vessel_class.as_deref().unwrap_or("vessel"));
                self.vessels.push(vessel(id("vessel"), class, vec![at], 0.0, false));
                let (distance, duration) =
                    if task.name == "ObserveTask" { (150.0, 30.0) } else { (20.0, 10.0) };
                TaskGoal::Inspect { target: id("vessel"), distance, duration }
            }
            _ if object_class.is_some() => {
                let class = class_name(object_class.as_deref().unwrap_or("object"));
                self.objects.push(ObjectSpec { id: id("object"), class, position: at, tests_positive: true });
                TaskGoal::Inspect { target: id("object"), distance: 30.0, duration: 5.0 }
            }
            _ => TaskGoal::Reach { point: at, radius: 30.0, robot: None },
        }
    }
}

/// The plan's map: its overlay's built-in map, or else open sea around everything the plan
/// places.
fn plan_map(plan: &Plan) -> Result<Map, RehearsalError> {
    if let Some(name) = plan.map.as_deref().and_then(map_for_overlay) {
        let (map, _) = builtin_map(name).ok_or_else(|| RehearsalError::NoBuiltinMap(name.to_string()))?;
        return Ok(map);
    }
    let request = plan.request.as_ref();
    let mut pts: Vec<[f64; 2]> = plan.team.robots.iter().map(|r| r.position).collect();
    pts.extend(request.into_iter().flat_map(|r| r.tasks.iter().filter_map(|t| t.location)));
    let w = pts.iter().map(|p| p[0]).fold(0.0, f64::max) + 200.0;
    let h = pts.iter().map(|p| p[1]).fold(0.0, f64::max) + 200.0;
    Ok(Map::open(plan.map.as_deref().unwrap_or("open sea"), w, h))
}

/// What each allocated task puts in the world, and its goal.
fn contents(plan: &Plan, map: &Map) -> Contents {
    let mut contents = Contents::default();
    let centre = [map.width / 2.0, map.height / 2.0];
    for a in &plan.assignments {
        let Some(task) = plan.request.as_ref().and_then(|r| r.task(a.task_id)) else { continue };
        // A hybrid plan keeps each task's own FSA as `task:NAME#ID` (its robots run the bidder's).
        let own = plan.sub_fsas.get(&TaskFsaName::of_task(&task.name, task.id).to_string());
        let Some(fsa) = own.or_else(|| plan.robots.get(&a.robot)) else { continue };
        let at = task.via.last().copied().or(task.location).unwrap_or(centre);
        let pursuer = plan.team.robot(&a.robot).map_or(centre, |r| r.position);
        let goal = contents.place(map, task, fsa, at, pursuer);
        // In a hybrid plan a task may pass to another robot at runtime: any robot's work counts.
        let by = (plan.design != Design::Hybrid).then(|| a.robot.clone());
        contents.tasks.push(TaskSpec { id: PlanTaskId(task.id).to_string(), by, goal });
    }
    contents
}

/// The scenario that rehearses a pre-mission (or hybrid) plan.
pub fn scenario_from_plan(plan: &Plan, time_limit: Option<f64>) -> Result<Scenario, RehearsalError> {
    if plan.design == Design::Runtime {
        return Err(RehearsalError::RuntimePlan);
    }
    let map = plan_map(plan)?;
    let Contents { mines, vessels, objects, tasks } = contents(plan, &map);
    let scenario = Scenario {
        name: plan.name.clone(),
        map,
        mines,
        team: plan.team.clone(),
        mission: plan.mission(),
        lesion: false,
        vessels,
        objects,
        tasks,
        faults: Vec::new(),
        fault_rate: 0.0,
        comms: CommsSpec::default(),
        // The mission's own MissionTime, when it sets one (0 is none).
        time_limit: time_limit
            .or_else(|| plan.globals.get("MissionTime").and_then(Value::as_f64).filter(|t| *t > 0.0))
            .unwrap_or(DEFAULT_TIME_LIMIT),
        dt: 0.5,
    };
    scenario.check()?;
    Ok(scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlay_names_find_their_maps() {
        assert_eq!(map_for_overlay("shore_ovl"), Some("shore"));
        assert_eq!(map_for_overlay("sea-mines.ovl"), Some("sea-mines"));
        assert_eq!(map_for_overlay("sea_mines"), Some("sea-mines"));
        assert_eq!(map_for_overlay("panama_city_bay.ovl"), None);
        assert_eq!(class_name("chemical_agent"), "Chemical_Agent");
    }
}
