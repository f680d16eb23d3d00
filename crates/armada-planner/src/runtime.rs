//! The runtime design (the paper's IV-B, steps 1 to 6): for a mission type, the leader case and
//! the bidder case are retrieved from the library and adapted, the leader's for the team's
//! command-and-control vehicle, the bidder's for every other robot (the same FSA but for its
//! deployment point); the tasks a bidder may win are built from the library's task cases as
//! sub-FSAs anchored at a placeholder that the runtime moves to each won task's place.

use crate::premission::PlanError;
use armada_cbr::adapt::adapt_runtime;
use armada_cbr::{Adaptation, CaseKind, CaseStore, IndexValue, Match, Query, RobotSlot, adapt, features};
use armada_mission::fsa::{Fsa, Params};
use armada_mission::names::{RunTask, TaskFsaName};
use armada_mission::plan::{Design, Plan, PlanStatus, Provenance};
use armada_mission::team::{Robot, Sensor, Team, VehicleType};
use armada_mission::value::Point;
use armada_mission::vocabulary::vocabulary;
use std::collections::BTreeMap;

/// Where a task FSA built for the runtime design stands for the won task's place: the runtime
/// moves every point equal to it to the task's location (and areas with it). Far off any map,
/// so it cannot be mistaken for a real place.
pub const TASK_ANCHOR: Point = [-99999.0, -99999.0];

/// The id of the leader the mission type adds when no robot of the team is marked `leader`.
pub const NOTIONAL_LEADER: &str = "leader";

/// What the operator asks the runtime design for.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RuntimeRequest {
    /// The mission type: its name (`NMC`) or command-line name (`nmc`).
    pub mission_type: String,
    /// Deployment points by robot id (the robot's own position otherwise).
    pub deploy: BTreeMap<String, Point>,
    /// The mission's global parameters (MaxVelocity, Aggressiveness ...).
    pub globals: Params,
}

/// The mission type's vocabulary name, from its name or command-line name.
fn mission_type_name(asked: &str) -> Result<String, PlanError> {
    let v = vocabulary();
    v.mission_type
        .iter()
        .find(|m| m.name.eq_ignore_ascii_case(asked) || m.cli.eq_ignore_ascii_case(asked))
        .map(|m| m.name.clone())
        .ok_or_else(|| PlanError::UnknownMissionType {
            found: asked.to_string(),
            expected: v.mission_type.iter().map(|m| m.cli.clone()).collect::<Vec<_>>().join(", "),
        })
}

/// The team with its leader: the robot marked `leader`, or a notional command-and-control
/// UAV added at the team's centre. The leader comes back first.
pub(crate) fn with_leader(team: &Team) -> (Team, String, bool) {
    if let Some(r) = team.robots.iter().find(|r| r.leader) {
        return (team.clone(), r.id.clone(), false);
    }
    let n = team.robots.len().max(1) as f64;
    let centre =
        team.robots.iter().fold([0.0, 0.0], |c, r| [c[0] + r.position[0] / n, c[1] + r.position[1] / n]);
    let mut leader = Robot::new(NOTIONAL_LEADER, VehicleType::Uav, [centre[0].round(), centre[1].round()]);
    leader.max_speed = Some(20.0);
    leader.sensors = vec![Sensor::EoIr, Sensor::Radar];
    leader.leader = true;
    let mut t = team.clone();
    t.robots.push(leader);
    (t, NOTIONAL_LEADER.to_string(), true)
}

/// The CNP_InjectTask constraints of the leader's FSA, by task type, as query features.
fn injected_constraints(leader: &Fsa) -> BTreeMap<String, Vec<(String, String)>> {
    let mut out: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    for s in leader.states.iter().filter(|s| s.behavior == "CNP_InjectTask") {
        let Some(task) = s.params.get("task_name").and_then(|v| v.as_str()) else { continue };
        let constraints = s.params.get("task_constraints").and_then(|v| v.as_str()).unwrap_or("");
        let items = constraints
            .split(',')
            .filter_map(|item| {
                let mut parts = item.split(':');
                let (name, _, value) = (parts.next()?, parts.next()?, parts.next()?);
                (value != "*" && !name.starts_with("TARGET_LOCATION"))
                    .then(|| (name.to_string(), value.to_string()))
            })
            .collect();
        out.insert(task.to_string(), items);
    }
    out
}

fn provenance(role: &str, found: &Match, case_id: &str, adaptations: Vec<String>) -> Provenance {
    Provenance {
        role: role.into(),
        task_id: None,
        case_id: Some(case_id.to_string()),
        similarity: Some(found.similarity),
        matched: found.matched.iter().map(|f| format!("{}={}", f.feature, f.asked)).collect(),
        mismatched: Vec::new(),
        adaptations,
    }
}

/// Assembles the runtime design for a mission type over a team, from the case library.
pub fn assemble_runtime(
    request: &RuntimeRequest,
    team: &Team,
    store: &dyn CaseStore,
) -> Result<Plan, PlanError> {
    let mission_type = mission_type_name(&request.mission_type)?;
    if team.robots.is_empty() {
        return Err(PlanError::EmptyTeam);
    }
    for id in request.deploy.keys() {
        // The notional leader may be deployed when the mission type adds it.
        let notional = id == NOTIONAL_LEADER && !team.robots.iter().any(|r| r.leader);
        if team.robot(id).is_none() && !notional {
            return Err(PlanError::UnknownRobot {
                robot: id.to_string(),
                known: team.robots.iter().map(|r| r.id.clone()).collect::<Vec<_>>().join(", "),
            });
        }
    }
    let (team, leader_id, added) = with_leader(team);
    let find = |query: Query, role: &str| -> Result<(Match, armada_cbr::Case), PlanError> {
        store.best(&query)?.ok_or_else(|| PlanError::NoRuntimeCase {
            role: role.to_string(),
            mission_type: mission_type.clone(),
        })
    };
    let (leader_found, leader_case) = find(Query::runtime_leader(&mission_type), "leader")?;
    let (bidder_found, bidder_case) = find(Query::runtime_bidder(&mission_type), "bidder")?;
    let slot = |r: &Robot| RobotSlot::at(&r.id, request.deploy.get(&r.id).copied().unwrap_or(r.position));
    let leader = team.robots.iter().find(|r| r.id == leader_id);
    let mut slots: Vec<RobotSlot> = leader.map(slot).into_iter().collect();
    slots.extend(team.robots.iter().filter(|r| r.id != leader_id).map(slot));
    if slots.len() < 2 {
        return Err(PlanError::NoBidders { leader: leader_id });
    }
    let mut adaptation = Adaptation { robots: slots, ..Adaptation::default() };
    adaptation.max_velocity = request.globals.get("MaxVelocity").and_then(|v| v.as_f64());
    adaptation.aggressiveness = request.globals.get("Aggressiveness").and_then(|v| v.as_f64());
    let adapted = adapt_runtime(&leader_case, &bidder_case, &adaptation).map_err(|e| {
        PlanError::AdaptRuntime { case_id: format!("{}+{}", leader_case.id, bidder_case.id), source: e }
    })?;
    let mut plan =
        Plan::new(format!("{} runtime mission", request.mission_type), Design::Runtime, team.clone());
    plan.mission_type = Some(request.mission_type.to_ascii_lowercase());
    plan.globals = adapted.mission.globals.clone();
    for (k, v) in &request.globals {
        plan.globals.insert(k.clone(), v.clone());
    }
    // The adaptation bakes Aggressiveness into the gains; the runtime must not apply it again.
    plan.globals.remove("Aggressiveness");
    plan.sub_fsas = adapted.mission.sub_fsas.clone();
    for rm in &adapted.mission.robots {
        plan.robots.insert(rm.id.clone(), rm.fsa.clone());
    }
    let changes: Vec<String> =
        adapted.changes.iter().map(|c| c.to_string()).chain(adapted.notes.iter().cloned()).collect();
    for id in plan.robots.keys() {
        // Each robot's own changes and the mission's globals (not the count of robots in one
        // case alone, which the assembly then sets for the whole team).
        let for_robot: Vec<String> = changes
            .iter()
            .filter(|c| !c.starts_with("robot ") || c.starts_with(&format!("robot \"{id}\"")))
            .filter(|c| !c.starts_with("global \"NumberOfRobots\": set to"))
            .cloned()
            .collect();
        let p = if *id == leader_id {
            provenance("leader", &leader_found, &leader_case.id, for_robot)
        } else {
            provenance("bidder", &bidder_found, &bidder_case.id, for_robot)
        };
        plan.provenance.insert(id.clone(), p);
    }
    if added {
        plan.warnings.push(format!(
            "no robot of the team is marked leader = true: added a notional command-and-control UAV \"{NOTIONAL_LEADER}\" at {:?}",
            team.robot(NOTIONAL_LEADER).map(|r| r.position).unwrap_or([0.0, 0.0])
        ));
    }
    // Leader failover: every bidder runs FSAs of the same primitives as the leader's, so any
    // may take it over; the first alive by id leads (plan.robots is ordered by id).
    plan.successors = plan.robots.keys().filter(|id| **id != leader_id).cloned().collect();
    build_task_fsas(&mut plan, &leader_id, store)?;
    plan.status = PlanStatus::Ok;
    Ok(plan)
}

/// Builds the FSA of each task type a bidder may win (a Run_<Task> state of its sub-FSAs)
/// from the library's task case for it, anchored at [`TASK_ANCHOR`], and points the states at
/// them.
pub(crate) fn build_task_fsas(
    plan: &mut Plan,
    leader_id: &str,
    store: &dyn CaseStore,
) -> Result<(), PlanError> {
    let injected = plan.robots.get(leader_id).map(injected_constraints).unwrap_or_default();
    // What the leader saves the place of before it injects a task: the task's target.
    let target = plan.robots.get(leader_id).and_then(|f| {
        f.states
            .iter()
            .find(|s| s.behavior == "CNP_SaveTargetLocation")
            .and_then(|s| s.params.get("Targets"))
            .and_then(|v| v.as_str())
            .map(String::from)
    });
    let mut tasks: Vec<String> = plan
        .sub_fsas
        .values()
        .flat_map(|f| &f.states)
        .filter_map(|s| RunTask::task_of(&s.behavior).map(String::from))
        .collect();
    tasks.sort();
    tasks.dedup();
    let mut built: BTreeMap<String, Fsa> = BTreeMap::new();
    for task in &tasks {
        let mut query = Query::new(Some(CaseKind::Task)).with(features::TASK, IndexValue::symbol(task));
        for (name, value) in injected.get(task).into_iter().flatten() {
            let feature = features::canonical_feature(name);
            query =
                query.with(feature.clone(), IndexValue::symbol(features::canonical_symbol(&feature, value)));
        }
        query = query.with(features::NUMBER_OF_ROBOTS, IndexValue::Number(1.0));
        let Some((found, case)) = store.best(&query)? else {
            // A task the leader never injects may lack a case: the state stays unrunnable and
            // the plan says so; one it injects must have one.
            if injected.contains_key(task) {
                return Err(PlanError::NoCase { task_id: 0, task: task.clone() });
            }
            plan.warnings.push(format!(
                "the case library has no case for {task}: a bidder that won one could not run it (add one with armada cases add FILE)"
            ));
            continue;
        };
        let adaptation = Adaptation {
            task_location: Some(TASK_ANCHOR),
            target: target.clone().filter(|_| injected.contains_key(task)),
            robots: vec![RobotSlot::new("task")],
            ..Adaptation::default()
        };
        let adapted = adapt(&case, &adaptation).map_err(|e| PlanError::Adapt {
            task_id: 0,
            task: task.clone(),
            case_id: case.id.clone(),
            reason: e.into(),
        })?;
        let Some(rm) = adapted.mission.robots.first() else { continue };
        let mut fsa = rm.fsa.clone();
        fsa.anchor = Some(TASK_ANCHOR);
        for (name, sub) in adapted.mission.sub_fsas {
            plan.sub_fsas.entry(name).or_insert(sub);
        }
        let name = TaskFsaName::of_type(task).to_string();
        let changes =
            adapted.changes.iter().map(|c| c.to_string()).chain(adapted.notes.iter().cloned()).collect();
        plan.provenance.insert(name.clone(), provenance("task", &found, &case.id, changes));
        built.insert(name, fsa);
    }
    for (name, fsa) in built {
        plan.sub_fsas.insert(name, fsa);
    }
    for f in plan.sub_fsas.values_mut() {
        for s in &mut f.states {
            if let Some(task) = RunTask::task_of(&s.behavior) {
                let name = TaskFsaName::of_type(task).to_string();
                s.run = Some(name);
            }
        }
    }
    // A Run_ state whose task has no FSA would not validate; drop its run so validation names it.
    let present: Vec<String> = plan.sub_fsas.keys().cloned().collect();
    for f in plan.sub_fsas.values_mut() {
        for s in &mut f.states {
            if s.run.as_ref().is_some_and(|r| !present.contains(r)) {
                s.run = None;
            }
        }
    }
    Ok(())
}
