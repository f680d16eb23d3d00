//! The hybrid design (armada's; the paper's future work, MissionLab's declared and never built
//! CNP_MODE_PREMISSION_AND_RUNTIME): the pre-mission plan, whose robots keep the bidder role.
//! The tasks are allocated and their FSAs built before the mission as in the pre-mission design;
//! at the start a leader hands each task to the robot the plan gave it to (an award the robot
//! takes without an auction), and from then on watches it as in the runtime design: a robot
//! that fails reneges, and the task is auctioned again among the others, who run the task's
//! own pre-mission FSA.

use crate::premission::{Options, PlanError, plan_premission};
use crate::runtime::{build_task_fsas, with_leader};
use armada_cbr::{Adaptation, CaseKind, CaseStore, Query, RobotSlot, adapt};
use armada_cnp::TaskSpec;
use armada_mission::fsa::{Editor, Fsa, Params, State, Transition};
use armada_mission::names::{RunTask, TaskFsaName, TaskNotice};
use armada_mission::plan::{Design, Plan, Provenance};
use armada_mission::request::Request;
use armada_mission::team::Team;
use armada_mission::value::{Value, fmt_number};

/// A task's constraints as a CNP_InjectTask writes them, with its place.
fn constraints_text(spec: &TaskSpec) -> String {
    let r = &spec.requirements;
    let mut items = Vec::new();
    if let Some(env) = r.environment {
        items.push(format!("ENVIRONMENT:0:{}", env.name()));
    }
    if r.stealthy {
        items.push("MISSION_STEALTHINESS:0:STEALTHY".to_string());
    }
    for s in r.sensors.iter() {
        items.push(format!("{}:0:True", s.name()));
    }
    if let Some([x, y]) = spec.location {
        items.push(format!("TARGET_LOCATION_X:2:{}", fmt_number(x)));
        items.push(format!("TARGET_LOCATION_Y:2:{}", fmt_number(y)));
    }
    items.join(",")
}

fn state(id: &str, behavior: &str, params: Params) -> State {
    State { id: id.into(), behavior: behavior.into(), params, run: None, editor: Editor::default() }
}

fn immediate(from: &str, to: &str) -> Transition {
    Transition {
        from: from.into(),
        to: to.into(),
        trigger: "Immediate".into(),
        params: Params::new(),
        editor: Editor::default(),
    }
}

/// The hybrid leader's FSA: hand each planned task to its robot, one a tick, then watch.
fn leader_fsa(request: &Request, plan: &Plan) -> Result<Fsa, PlanError> {
    let mut states = vec![state("Start", "Stop", Params::new())];
    let mut transitions = Vec::new();
    let mut last = "Start".to_string();
    for a in &plan.assignments {
        let Some(task) = request.task(a.task_id) else { continue };
        let spec = TaskSpec::from_task(task)?;
        let id = format!("Award{}", a.task_id);
        let params: Params = [
            ("task_name".to_string(), Value::Text(a.task.clone())),
            ("task_id".to_string(), Value::Text(a.task_id.to_string())),
            ("task_constraints".to_string(), Value::Text(constraints_text(&spec))),
            ("awarded_to".to_string(), Value::Text(a.robot.clone())),
            ("awarded_bid".to_string(), Value::Float((a.bid * 1000.0).round() / 1000.0)),
        ]
        .into();
        states.push(state(&id, "CNP_InjectTask", params));
        transitions.push(immediate(&last, &id));
        last = id;
    }
    // Watching never ends of itself (a dead end would end the leader, and its auctions with it).
    states.push(state("Monitor", "Stop", Params::new()));
    transitions.push(immediate(&last, "Monitor"));
    transitions.push(Transition { trigger: "Never".into(), ..immediate("Monitor", "Monitor") });
    Ok(Fsa::new("Start", states, transitions))
}

/// The won-task sub-FSA dispatches the runtime task types (Run_EODTask ...); a planned task of
/// another type gets its own arm: started, run (its own FSA, by StartSubMission), completed on
/// its end, reneged on a fault or low fuel, as the runtime types are.
fn add_dispatch_arms(plan: &mut Plan) {
    let Some(exec) = plan.sub_fsas.get("CNP_ExecuteWonTask") else { return };
    let has_arm = |task: &str| exec.states.iter().any(|s| s.behavior == RunTask::of(task).to_string());
    let mut missing: Vec<(String, u32)> = Vec::new();
    for a in &plan.assignments {
        if !has_arm(&a.task) && !missing.iter().any(|(t, _)| *t == a.task) {
            missing.push((a.task.clone(), a.task_id));
        }
    }
    let Some(exec) = plan.sub_fsas.get_mut("CNP_ExecuteWonTask") else { return };
    for (task, first_id) in missing {
        let started = format!("Started{task}");
        let mut run = state(&task, "StartSubMission", Params::new());
        // The run names one planned task of the type; the runtime takes the held task's own.
        run.run = Some(TaskFsaName::of_task(&task, first_id).to_string());
        exec.states.push(state(&started, "CNP_NotifyWonTaskStarted", Params::new()));
        exec.states.push(run);
        let on = |from: &str, to: &str, trigger: &str, params: Params| Transition {
            trigger: trigger.into(),
            params,
            ..immediate(from, to)
        };
        let text = |k: &str, v: String| -> Params { [(k.to_string(), Value::Text(v))].into() };
        exec.transitions.push(on("Dispatch", &started, "CNP_WonTaskIs", text("task_name", task.clone())));
        exec.transitions.push(immediate(&started, &task));
        exec.transitions.push(on(
            &task,
            "Completed",
            "Notified",
            text("notify_message", TaskNotice::completed(&task).to_string()),
        ));
        exec.transitions.push(on(&task, "Renege", "FaultDetected", Params::new()));
        exec.transitions.push(on(
            &task,
            "Renege",
            "FuelLow",
            [("fuel_fraction".to_string(), Value::Float(0.1))].into(),
        ));
    }
}

/// Plans a request for a team with the hybrid design.
pub fn plan_hybrid(
    request: &Request,
    team: &Team,
    store: &dyn CaseStore,
    options: &Options,
) -> Result<Plan, PlanError> {
    // The leader the team names watches the tasks; it is not one of the robots they go to.
    let bidders = Team { robots: team.robots.iter().filter(|r| !r.leader).cloned().collect() };
    let pre = plan_premission(request, &bidders, store, options)?;
    let (team_led, leader_id, added) = with_leader(team);
    let (found, bidder_case) = store.best(&Query::new(Some(CaseKind::RuntimeBidder)))?.ok_or_else(|| {
        PlanError::NoRuntimeCase { role: "bidder".into(), mission_type: "the hybrid design".into() }
    })?;
    let mut plan = Plan::new(pre.name.clone(), Design::Hybrid, team_led.clone());
    plan.allocator = pre.allocator.clone();
    plan.map = pre.map.clone();
    plan.assignments = pre.assignments.clone();
    plan.failures = pre.failures.clone();
    plan.warnings = pre.warnings.clone();
    plan.globals = pre.globals.clone();
    plan.request = pre.request.clone();
    plan.status = pre.status;
    // Each planned task's own FSA, for whoever holds the task.
    for a in &pre.assignments {
        let Some(fsa) = pre.robots.get(&a.robot) else { continue };
        let name = TaskFsaName::of_task(&a.task, a.task_id).to_string();
        plan.sub_fsas.insert(name.clone(), fsa.clone());
        if let Some(p) = pre.provenance.get(&a.robot) {
            plan.provenance.insert(name, Provenance { role: "task".into(), ..p.clone() });
        }
    }
    for (name, sub) in &pre.sub_fsas {
        plan.sub_fsas.entry(name.clone()).or_insert_with(|| sub.clone());
    }
    // Every robot but the leader bids: the planned ones for the tasks that come free, the idle
    // ones as reserves.
    for r in team_led.robots.iter().filter(|r| r.id != leader_id) {
        let adaptation =
            Adaptation { robots: vec![RobotSlot::at(&r.id, r.position)], ..Adaptation::default() };
        let adapted = adapt(&bidder_case, &adaptation)
            .map_err(|e| PlanError::AdaptRuntime { case_id: bidder_case.id.clone(), source: e })?;
        let Some(rm) = adapted.mission.robots.first() else { continue };
        plan.robots.insert(r.id.clone(), rm.fsa.clone());
        for (name, sub) in adapted.mission.sub_fsas {
            plan.sub_fsas.entry(name).or_insert(sub);
        }
        let task = pre.assignments.iter().find(|a| a.robot == r.id);
        plan.provenance.insert(
            r.id.clone(),
            Provenance {
                role: "bidder".into(),
                task_id: task.map(|a| a.task_id),
                case_id: Some(bidder_case.id.clone()),
                similarity: Some(found.similarity),
                adaptations: adapted
                    .changes
                    .iter()
                    .map(|c| c.to_string())
                    .filter(|c| !c.starts_with("global \"NumberOfRobots\""))
                    .collect(),
                ..Provenance::default()
            },
        );
    }
    add_dispatch_arms(&mut plan);
    plan.robots.insert(leader_id.clone(), leader_fsa(request, &pre)?);
    plan.provenance.insert(
        leader_id.clone(),
        Provenance {
            role: "leader".into(),
            adaptations: vec![
                "built by the hybrid design: hands each planned task to its robot, then watches it".into(),
            ],
            ..Provenance::default()
        },
    );
    if added {
        plan.warnings.push(format!(
            "no robot of the team is marked leader = true: added a notional command-and-control UAV \"{leader_id}\" to watch the tasks"
        ));
    }
    plan.globals.insert("NumberOfRobots".into(), Value::Int(plan.robots.len() as i64));
    build_task_fsas(&mut plan, &leader_id, store)?;
    Ok(plan)
}
