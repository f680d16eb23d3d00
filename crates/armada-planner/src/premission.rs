//! The pre-mission design (the paper's IV-A, steps 1 to 7): the request's tasks are auctioned
//! in order by Contract Net; each task's case is retrieved from the library by the task's type
//! and constraints and adapted to the task's place and to the robot that won it; the plan holds
//! one FSA per robot, the robot-to-task map with the bids and why, where every FSA came from,
//! and for each task no robot could take, the reason and what would fix it.

use armada_cbr::adapt::AdaptError;
use armada_cbr::{Adaptation, CaseStore, Match, Query, RobotSlot, StoreError, adapt};
use armada_cnp::{
    Allocator, BidTerms, SpecError, TaskSpec, TeamAllocation, TeamAssignment, TeamFailure, Terms,
    allocate_request,
};
use armada_mission::document::Document;
use armada_mission::fsa::{Fsa, Params};
use armada_mission::plan::{
    Assignment, BidTerm, Design, NearMiss, Plan, PlanStatus, Provenance, TaskFailure,
};
use armada_mission::request::{FeatureValue, Request, Task, validate_request};
use armada_mission::team::{Robot, Team};
use armada_mission::validate::{Diagnostic, Place, PlacePart, Severity, has_errors};
use armada_mission::value::{Value, fmt_number};
use std::collections::BTreeMap;

/// How to plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// The allocator: the paper's sequential auction, or the optimal assignment.
    pub allocator: Allocator,
}

impl Default for Options {
    fn default() -> Self {
        Options { allocator: Allocator::Cnp }
    }
}

/// Why a plan cannot be made at all (as opposed to a plan whose tasks could not all be
/// allocated, which is a plan with failures).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The request is not valid.
    #[error("the request is not valid: {}", .0.iter().filter(|d| d.severity == armada_mission::Severity::Error).map(|d| d.to_string()).collect::<Vec<_>>().join("; "))]
    InvalidRequest(Vec<Diagnostic>),
    /// A task's constraints cannot be read as CNP constraints.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The case library failed.
    #[error("the case library: {0}")]
    Store(#[from] StoreError),
    /// The library has no case at all for a task.
    #[error(
        "task {task_id} \"{task}\": the case library has no case to build it from; add one (armada cases add FILE)"
    )]
    NoCase {
        /// The task's id.
        task_id: u32,
        /// The task's type (`InterceptTask` ...), which no case of the library is for.
        task: String,
    },
    /// The runtime design was asked for a mission type the vocabulary does not have.
    #[error("expected a mission type ({expected}), found \"{found}\"")]
    UnknownMissionType {
        /// What was asked.
        found: String,
        /// The mission types, by command-line name.
        expected: String,
    },
    /// The team has no robots.
    #[error("the team has no robots")]
    EmptyTeam,
    /// A robot named (by --deploy) is not in the team.
    #[error("the team has no robot \"{robot}\" (it has {known})")]
    UnknownRobot {
        /// The robot id as given.
        robot: String,
        /// The team's robots.
        known: String,
    },
    /// The library has no runtime case for the mission type.
    #[error(
        "the case library has no runtime {role} case for mission type {mission_type}; add one (armada cases add FILE)"
    )]
    NoRuntimeCase {
        /// `leader` or `bidder`.
        role: String,
        /// The mission type by its vocabulary name (`NMC` ...), or the design that asked.
        mission_type: String,
    },
    /// The runtime design needs bidders besides the leader.
    #[error(
        "the team has only its leader \"{leader}\": the runtime design needs robots to bid for the tasks"
    )]
    NoBidders {
        /// The leader's id: the robot marked leader, or the notional UAV added.
        leader: String,
    },
    /// The runtime cases could not be adapted.
    #[error("cases {case_id} cannot be adapted: {source}")]
    AdaptRuntime {
        /// The leader and bidder cases (`leader+bidder`), or the bidder case alone.
        case_id: String,
        /// Why: the value or the case at fault.
        source: AdaptError,
    },
    /// A retrieved case could not be adapted.
    #[error("task {task_id} \"{task}\": case \"{case_id}\" cannot be adapted: {reason}")]
    Adapt {
        /// The task's id.
        task_id: u32,
        /// The task's type (`InterceptTask` ...).
        task: String,
        /// The retrieved case's id.
        case_id: String,
        /// Why.
        #[source]
        reason: AdaptFailure,
    },
}

/// Why a task's case gave no FSA for its robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AdaptFailure {
    /// Adaptation refused the case or the values given it.
    #[error(transparent)]
    Adapt(#[from] AdaptError),
    /// The adapted mission has no robot FSA to give the robot.
    #[error("the adapted case has no robot FSA")]
    NoRobotFsa,
}

/// Every check planning applies to a request, in one list: the request's own validation
/// (armada-mission: ids, values, the vocabulary's features, the planned globals' ranges),
/// then each task's constraints read as the Contract Net reads them. `plan` refuses a request
/// with an error here and `validate` reports the same list: one place decides.
pub fn check_request(request: &Request) -> Vec<Diagnostic> {
    let mut diagnostics = validate_request(request);
    for task in &request.tasks {
        if let Err(e) = TaskSpec::from_task(task) {
            let place = Place::default()
                .with(PlacePart::Task { id: task.id, name: task.name.clone() })
                .with(PlacePart::Field { name: "constraints".into() })
                .with(PlacePart::Feature { name: e.feature });
            diagnostics.push(Diagnostic { severity: Severity::Error, place, message: e.message });
        }
    }
    diagnostics
}

/// Every check a document gets before armada uses it: a request's are [`check_request`]'s
/// (what planning applies), any other document's its own validation.
pub fn check_document(doc: &Document) -> Vec<Diagnostic> {
    match doc {
        Document::Request(r) => check_request(r),
        other => other.validate(),
    }
}

/// The mission globals a request's global features give (the catalogue's names and types).
pub fn mission_globals(request: &Request) -> Params {
    let mut g = Params::new();
    for f in &request.globals {
        let v = match (&f.value, f.name.as_str()) {
            (FeatureValue::Slider { value, .. }, "NumberOfRobots") => Value::Int(value.round() as i64),
            (FeatureValue::Slider { value, .. }, _) => Value::Float(*value),
            (FeatureValue::Polygons { polygons, .. }, _) => Value::List(
                polygons
                    .iter()
                    .map(|p| Value::List(p.iter().map(|pt| Value::point(*pt)).collect()))
                    .collect(),
            ),
            (FeatureValue::Toggle { .. }, _) => match f.value.chosen() {
                Some(c) => Value::Text(c.to_string()),
                None => continue,
            },
            (FeatureValue::Strings { values, .. }, _) => match values.first() {
                Some(s) => Value::Text(s.clone()),
                None => continue,
            },
        };
        // Only the globals a mission knows; the rest stay in the request.
        if let Some(spec) = armada_mission::catalogue().global(&f.name) {
            if armada_mission::catalogue::check_value(spec, &v).is_ok() {
                g.insert(f.name.clone(), v);
            }
        }
    }
    g
}

/// A bid's terms as the plan shows them.
pub fn bid_terms(terms: &Terms) -> Vec<BidTerm> {
    match terms {
        Terms::External => Vec::new(),
        Terms::Computed(t) => computed_terms(t),
    }
}

fn computed_terms(t: &BidTerms) -> Vec<BidTerm> {
    let how = if t.intercept { "to intercept" } else { "to reach the task" };
    vec![
        BidTerm {
            name: "time".into(),
            score: t.time_score,
            detail: format!(
                "{} s {how} ({} units)",
                fmt_number(t.time.round()),
                fmt_number(t.distance.round())
            ),
        },
        BidTerm {
            name: "fuel on arrival".into(),
            score: t.fuel_on_arrival,
            detail: format!("{}% of a full tank left", fmt_number((t.fuel_on_arrival * 100.0).round())),
        },
    ]
}

fn describe_mismatch(m: &Match) -> Vec<String> {
    m.unmatched
        .iter()
        .map(|f| match &f.found {
            Some(found) => format!("{} (asked {}, case {})", f.feature, f.asked, found),
            None => format!("{} (asked {}, the case does not say)", f.feature, f.asked),
        })
        .collect()
}

/// Adds a case's sub-FSAs to the plan's, renaming one whose name is taken by a different FSA
/// (and the states that run it).
fn merge_sub_fsas(plan: &mut Plan, mut fsa: Fsa, subs: BTreeMap<String, Fsa>) -> Fsa {
    for (name, sub) in subs {
        let mut chosen = name.clone();
        let mut n = 2;
        while plan.sub_fsas.get(&chosen).is_some_and(|existing| *existing != sub) {
            chosen = format!("{name}_{n}");
            n += 1;
        }
        if chosen != name {
            for s in fsa.states.iter_mut().filter(|s| s.run.as_deref() == Some(name.as_str())) {
                s.run = Some(chosen.clone());
            }
        }
        plan.sub_fsas.insert(chosen, sub);
    }
    fsa
}

/// The allocation phase: every task auctioned over the team.
pub fn allocate(request: &Request, team: &Team, options: &Options) -> Result<TeamAllocation, PlanError> {
    Ok(allocate_request(request, team, options.allocator)?)
}

/// Plans a request for a team with a case library: the pre-mission design.
pub fn plan_premission(
    request: &Request,
    team: &Team,
    store: &dyn CaseStore,
    options: &Options,
) -> Result<Plan, PlanError> {
    let diagnostics = check_request(request);
    if has_errors(&diagnostics) {
        return Err(PlanError::InvalidRequest(diagnostics));
    }
    let allocation = allocate(request, team, options)?;
    let retrieved = retrieve(request, &allocation, store)?;
    assemble(request, team, options, &allocation, retrieved)
}

/// A task's case, found.
pub struct Retrieved {
    /// How the case ranked for the task: its similarity and the features it matched.
    pub found: Match,
    /// The case itself, to adapt.
    pub case: armada_cbr::Case,
}

/// The retrieval phase: the best case for each allocated task, in allocation order.
pub fn retrieve(
    request: &Request,
    allocation: &TeamAllocation,
    store: &dyn CaseStore,
) -> Result<Vec<Retrieved>, PlanError> {
    let mut out = Vec::with_capacity(allocation.assignments.len());
    for a in &allocation.assignments {
        // allocate_request awards only the request's own tasks.
        let Some(task) = request.task(a.task_id) else { continue };
        let query = Query::for_task(task, 1);
        match store.best(&query)? {
            Some((found, case)) => out.push(Retrieved { found, case }),
            None => return Err(PlanError::NoCase { task_id: task.id, task: task.name.clone() }),
        }
    }
    Ok(out)
}

/// The adaptation and assembly phase: each case adapted to its task and robot, and the plan.
pub fn assemble(
    request: &Request,
    team: &Team,
    options: &Options,
    allocation: &TeamAllocation,
    retrieved: Vec<Retrieved>,
) -> Result<Plan, PlanError> {
    let mut plan = empty_plan(request, team, options);
    for (award, found) in allocation.assignments.iter().zip(retrieved) {
        // allocate_request awards only the request's own tasks.
        let Some(task) = request.task(award.task_id) else { continue };
        add_task(&mut plan, request, task, &team.robots[award.robot_index], award, &found)?;
    }
    add_failures(&mut plan, request, team, &allocation.failures);
    add_idle_robots(&mut plan, team);
    plan.status = if plan.failures.is_empty() { PlanStatus::Ok } else { PlanStatus::Failed };
    Ok(plan)
}

/// The plan before any task is added: its name, team, allocator, map, globals and request.
fn empty_plan(request: &Request, team: &Team, options: &Options) -> Plan {
    let name =
        request.overlay.as_ref().map(|o| format!("plan for {o}")).unwrap_or_else(|| "plan".to_string());
    let mut plan = Plan::new(name, Design::Premission, team.clone());
    plan.allocator = Some(options.allocator.name().to_string());
    plan.map = request.overlay.clone();
    plan.globals = mission_globals(request);
    // The adaptation bakes Aggressiveness into each case's gains and stand-offs (and records
    // it); left among the globals, the runtime would apply it a second time.
    plan.globals.remove("Aggressiveness");
    plan.request = Some(request.clone());
    plan
}

/// One awarded task in the plan: its case adapted to the task and the robot that won it, the
/// robot's FSA (with the case's sub-FSAs), a warning if the case matches only in part, where
/// the FSA came from, and the assignment with the bid and why.
fn add_task(
    plan: &mut Plan,
    request: &Request,
    task: &Task,
    robot: &Robot,
    award: &TeamAssignment,
    found: &Retrieved,
) -> Result<(), PlanError> {
    let case = &found.case;
    let cannot_adapt = |reason: AdaptFailure| PlanError::Adapt {
        task_id: task.id,
        task: task.name.clone(),
        case_id: case.id.clone(),
        reason,
    };
    let adaptation = Adaptation::for_task(request, task, vec![RobotSlot::at(&robot.id, robot.position)]);
    let adapted = adapt(case, &adaptation).map_err(|e| cannot_adapt(e.into()))?;
    let Some(rm) =
        adapted.mission.robots.iter().find(|m| m.id == robot.id).or(adapted.mission.robots.first())
    else {
        return Err(cannot_adapt(AdaptFailure::NoRobotFsa));
    };
    let fsa = merge_sub_fsas(plan, rm.fsa.clone(), adapted.mission.sub_fsas.clone());
    plan.robots.insert(robot.id.clone(), fsa);
    let mismatched = describe_mismatch(&found.found);
    if !mismatched.is_empty() {
        plan.warnings.push(format!(
            "task {} {}: case {} matches only in part: {}",
            task.id,
            task.name,
            case.id,
            mismatched.join("; ")
        ));
    }
    plan.provenance.insert(
        robot.id.clone(),
        Provenance {
            role: "task".into(),
            task_id: Some(task.id),
            case_id: Some(case.id.clone()),
            similarity: Some(found.found.similarity),
            matched: found.found.matched.iter().map(|f| format!("{}={}", f.feature, f.asked)).collect(),
            mismatched,
            adaptations: adapted
                .changes
                .iter()
                .map(|c| c.to_string())
                .chain(adapted.notes.iter().cloned())
                .collect(),
        },
    );
    plan.assignments.push(Assignment {
        task_id: task.id,
        task: task.name.clone(),
        robot: robot.id.clone(),
        bid: award.bid.value,
        why: award.explanation.clone(),
        terms: bid_terms(&award.bid.terms),
        case_id: case.id.clone(),
    });
    Ok(())
}

/// Each task no robot got: why, the constraints no robot met, the three robots that came
/// closest (fewest constraints failed, then id) and the fixes; with more tasks than robots,
/// that said in each reason and in a warning.
fn add_failures(plan: &mut Plan, request: &Request, team: &Team, failures: &[TeamFailure]) {
    let more_tasks = request.tasks.len() > team.robots.len();
    for f in failures {
        let mut closest: Vec<NearMiss> =
            f.refusals.iter().map(|r| NearMiss { robot: r.robot.clone(), lacks: r.lacks.clone() }).collect();
        closest.sort_by(|a, b| a.lacks.len().cmp(&b.lacks.len()).then_with(|| a.robot.cmp(&b.robot)));
        closest.truncate(3);
        let mut reason = f.reason.clone();
        let mut fixes = f.fixes.clone();
        if more_tasks && !team.robots.is_empty() {
            reason.push_str(&format!(
                " (the request has {} tasks for {} robots, and a robot holds one task)",
                request.tasks.len(),
                team.robots.len()
            ));
            fixes.push("add robots, or remove tasks: each robot does one task".into());
        }
        plan.failures.push(TaskFailure {
            task_id: f.task_id,
            task: f.task.clone(),
            reason,
            unmet: f.unmet_by_all.clone(),
            closest,
            fixes,
        });
    }
    if more_tasks {
        let left: Vec<String> = plan.failures.iter().map(|f| format!("{} {}", f.task_id, f.task)).collect();
        if !left.is_empty() {
            plan.warnings.push(format!(
                "more tasks ({}) than robots ({}): left without a robot: {}",
                request.tasks.len(),
                team.robots.len(),
                left.join(", ")
            ));
        }
    }
}

/// The robots given no task: a warning naming them, and each in the provenance as idle.
fn add_idle_robots(plan: &mut Plan, team: &Team) {
    let idle: Vec<&str> =
        team.robots.iter().filter(|r| !plan.robots.contains_key(&r.id)).map(|r| r.id.as_str()).collect();
    if !idle.is_empty() {
        plan.warnings.push(format!("left idle, no task was given to them: {}", idle.join(", ")));
    }
    for id in idle {
        plan.provenance.insert(id.to_string(), Provenance { role: "idle".into(), ..Provenance::default() });
    }
}
