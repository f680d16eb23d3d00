//! A plan's robot FSA saved as a new case of the library (what `armada serve`'s save and
//! `armada cases add --from-plan` do).
//!
//! What the case is for comes from the plan: a task robot's case is indexed by its task's type,
//! features and constraints as the planner would query them (for one robot); a runtime leader's
//! or bidder's by the plan's mission type. The case's mission is the robot's FSA with the
//! sub-FSAs it runs and the plan's globals. Its slots are those of the case it was adapted
//! from that still fit, else a task-location slot for every state parameter at the task's place.
//!
//! Pure: the time is an argument, and the store is only read (for the source case); adding the
//! case to a library is the caller's.

use crate::case::{Case, CaseKind, IndexValue, Rating, Slot, SlotKind};
use crate::features;
use crate::query::Query;
use crate::store::CaseStore;
use crate::time::Timestamp;
use armada_mission::fsa::{Fsa, Mission, RobotMission};
use armada_mission::plan::Plan;
use armada_mission::request::Task;
use armada_mission::suggest::did_you_mean;
use std::collections::BTreeMap;

/// What the new case is called, who saves it and when.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SaveAs {
    /// The new case's id (see [`crate::case::check_id`]; the store refuses a bad one).
    pub id: String,
    /// What it does, in a line.
    pub name: String,
    /// The saver's notes, put before the line saying where the case came from; blank for none.
    pub notes: String,
    /// The program that saves it (`armada serve`): the case's author, and named in its notes.
    pub saved_by: String,
    /// When: the case's creation and last change.
    pub now: Timestamp,
}

/// Why a plan's robot FSA cannot become a case.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FromPlanError {
    /// The plan has no FSA for the robot named.
    #[error(
        "expected a robot with an FSA in the plan ({}), found \"{robot}\"{suggestion}",
        .known.join(", ")
    )]
    NoSuchRobot {
        /// The robot id as given.
        robot: String,
        /// The robots the plan has FSAs for, in id order.
        known: Vec<String>,
        /// `; did you mean "X"?`, or empty when no id is close.
        suggestion: String,
    },
    /// The robot has neither a task nor a runtime role, so the case could not be indexed.
    #[error(
        "\"{robot}\" has no task in the plan (its part is \"{role}\"), so the case would not say what it is for; save the FSA of a robot with a task"
    )]
    NoTask {
        /// The robot id as given.
        robot: String,
        /// Its part in the plan's provenance (`idle` ...; empty when the plan does not say).
        role: String,
    },
}

/// The id of the case the robot's FSA was adapted from, as the plan's provenance says; none
/// when it says nothing.
pub fn source_case_id<'p>(plan: &'p Plan, robot: &str) -> Option<&'p str> {
    plan.provenance.get(robot).and_then(|p| p.case_id.as_deref())
}

/// [`case_from_plan`], with the case the FSA was adapted from looked up in `store` (one the
/// store does not have is no source: the case then gets task-location slots of its own).
pub fn case_from_plan_in(
    store: &dyn CaseStore,
    plan: &Plan,
    robot: &str,
    save: &SaveAs,
) -> Result<Case, FromPlanError> {
    let source = source_case_id(plan, robot).and_then(|id| store.get(id).ok());
    case_from_plan(plan, robot, save, source.as_ref())
}

/// A new case from a plan's robot FSA: what it is for from the plan, the FSA with the sub-FSAs
/// it runs, and the slots and weights of `source` (the case it was adapted from) where they
/// still fit. The case is not validated here: a store refuses one with errors, and its
/// warnings are the caller's to show.
pub fn case_from_plan(
    plan: &Plan,
    robot: &str,
    save: &SaveAs,
    source: Option<&Case>,
) -> Result<Case, FromPlanError> {
    let Some(fsa) = plan.robots.get(robot) else {
        return Err(FromPlanError::NoSuchRobot {
            robot: robot.to_string(),
            known: plan.robots.keys().cloned().collect(),
            suggestion: did_you_mean(robot, plan.robots.keys().map(String::as_str)),
        });
    };
    let task =
        plan.provenance.get(robot).and_then(|p| p.task_id).and_then(|t| plan.request.as_ref()?.task(t));
    let (kind, index) = index_of(plan, robot, task)?;
    let mut mission = Mission::new(&save.id);
    mission.globals = plan.globals.clone();
    mission.sub_fsas = sub_fsas_run(plan, fsa);
    mission.robots.push(RobotMission {
        id: robot.to_string(),
        actuator: Default::default(),
        editor: Default::default(),
        fsa: fsa.clone(),
    });
    let mut slots = source.map(|c| slots_that_fit(c, &mission)).unwrap_or_default();
    if slots.is_empty() {
        if let Some(at) = task.and_then(|t| t.location) {
            slots = task_location_slots(&mission, fsa, at);
        }
    }
    Ok(Case {
        id: save.id.clone(),
        name: save.name.clone(),
        kind,
        index,
        weights: source.map(|c| c.weights.clone()).unwrap_or_default(),
        slots,
        mission,
        author: save.saved_by.clone(),
        notes: notes(plan, robot, save),
        rating: Rating::default(),
        created: save.now,
        updated: save.now,
    })
}

/// What the case is for: a runtime role's mission type, else the robot's task as the planner
/// queries it (for one robot).
fn index_of(
    plan: &Plan,
    robot: &str,
    task: Option<&Task>,
) -> Result<(CaseKind, BTreeMap<String, IndexValue>), FromPlanError> {
    let role = plan.provenance.get(robot).map(|p| p.role.as_str()).unwrap_or("");
    let mission_type = plan.mission_type.as_deref().unwrap_or("");
    match (role, task) {
        ("leader", _) => Ok((CaseKind::RuntimeLeader, Query::runtime_leader(mission_type).features)),
        ("bidder", _) => Ok((CaseKind::RuntimeBidder, Query::runtime_bidder(mission_type).features)),
        (_, Some(task)) => {
            let mut index = Query::for_task(task, 1).features;
            index.insert(features::NUMBER_OF_ROBOTS.into(), IndexValue::Number(1.0));
            Ok((CaseKind::Task, index))
        }
        _ => Err(FromPlanError::NoTask { robot: robot.to_string(), role: role.to_string() }),
    }
}

/// The sub-FSAs an FSA runs, and those they run, by name.
fn sub_fsas_run(plan: &Plan, fsa: &Fsa) -> BTreeMap<String, Fsa> {
    let mut out = BTreeMap::new();
    let mut todo: Vec<&Fsa> = vec![fsa];
    while let Some(f) = todo.pop() {
        for name in f.states.iter().filter_map(|s| s.run.as_ref()) {
            if let Some(sub) = plan.sub_fsas.get(name) {
                if out.insert(name.clone(), sub.clone()).is_none() {
                    todo.push(sub);
                }
            }
        }
    }
    out
}

/// The source case's slots that name something of the new mission, made to name its one robot.
fn slots_that_fit(source: &Case, mission: &Mission) -> Vec<Slot> {
    source
        .slots
        .iter()
        .cloned()
        .map(|s| Slot { robot: None, ..s })
        .filter(|s| s.resolve(mission).is_ok())
        .collect()
}

/// A task-location slot for every state parameter of `fsa` whose value is the task's place.
fn task_location_slots(mission: &Mission, fsa: &Fsa, at: [f64; 2]) -> Vec<Slot> {
    let mut slots = Vec::new();
    for s in &fsa.states {
        for (param, v) in &s.params {
            if v.as_point() == Some(at) {
                let slot = Slot {
                    fill: SlotKind::TaskLocation,
                    robot: None,
                    sub_fsa: None,
                    state: Some(s.id.clone()),
                    transition: None,
                    param: param.clone(),
                };
                if slot.resolve(mission).is_ok() {
                    slots.push(slot);
                }
            }
        }
    }
    slots
}

/// The saver's notes, then where the case came from.
fn notes(plan: &Plan, robot: &str, save: &SaveAs) -> String {
    let origin = source_case_id(plan, robot).map(|c| format!(", adapted from case {c}")).unwrap_or_default();
    let saved = format!("Saved from plan \"{}\", robot {robot}{origin}, by {}.", plan.name, save.saved_by);
    if save.notes.trim().is_empty() { saved } else { format!("{}\n{saved}", save.notes.trim()) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::MemoryStore;
    use armada_mission::fsa::{Editor, State, Transition};
    use armada_mission::plan::{Design, Provenance};
    use armada_mission::team::Team;
    use armada_mission::value::Value;

    fn save(id: &str) -> SaveAs {
        SaveAs {
            id: id.into(),
            name: "Go there".into(),
            notes: String::new(),
            saved_by: "a test".into(),
            now: Timestamp(7),
        }
    }

    fn state(id: &str, behavior: &str, goal: Option<[f64; 2]>) -> State {
        State {
            id: id.into(),
            behavior: behavior.into(),
            params: goal.map(|g| ("Goal_Location".to_string(), Value::point(g))).into_iter().collect(),
            run: None,
            editor: Editor::default(),
        }
    }

    fn transition(from: &str, trigger: &str, to: &str) -> Transition {
        let goal = (trigger == "AtGoal").then(|| ("Goal_Location".to_string(), Value::point([3.0, 4.0])));
        Transition {
            from: from.into(),
            to: to.into(),
            trigger: trigger.into(),
            params: goal.into_iter().collect(),
            editor: Editor::default(),
        }
    }

    /// A plan whose robot "r" goes to a point, with the given part in the plan.
    fn plan(role: &str) -> Plan {
        let mut p = Plan::new("t", Design::Premission, Team::default());
        let fsa = Fsa {
            name: None,
            start: "Start".into(),
            editor: Editor::default(),
            anchor: None,
            states: vec![
                state("Start", "Stop", None),
                state("Go", "GoTo", Some([3.0, 4.0])),
                state("Done", "Stop", None),
            ],
            transitions: vec![transition("Start", "Immediate", "Go"), transition("Go", "AtGoal", "Done")],
        };
        p.robots.insert("r".into(), fsa);
        p.provenance.insert("r".into(), Provenance { role: role.into(), ..Provenance::default() });
        p
    }

    #[test]
    fn a_task_robots_case_is_found_by_its_task_and_slotted_at_the_tasks_place() {
        let request = armada_mission::request::feature_data::parse(
            "task 2 \"InterceptTask\"\ncoordinate 3 4\nfeature 0 1.00 4 0 \"ENVIRONMENT\"\noption 0 \"AIR\"\noption 1 \"SURFACE\"\noption 2 \"UNDERWATER\"\noption 3 \"GROUND\"\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let mut p = plan("task");
        p.request = Some(request);
        p.provenance.insert(
            "r".into(),
            Provenance { role: "task".into(), task_id: Some(2), ..Provenance::default() },
        );
        let case = case_from_plan(&p, "r", &save("mine"), None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(case.kind, CaseKind::Task);
        let index: Vec<String> = case.index.iter().map(|(k, v)| format!("{k}={v}")).collect();
        assert_eq!(index, ["ENVIRONMENT=SURFACE", "NumberOfRobots=1", "Task=InterceptTask"]);
        let slots: Vec<(SlotKind, Option<&str>, &str)> =
            case.slots.iter().map(|s| (s.fill, s.state.as_deref(), s.param.as_str())).collect();
        assert_eq!(slots, [(SlotKind::TaskLocation, Some("Go"), "Goal_Location")]);
        assert_eq!(case.notes, "Saved from plan \"t\", robot r, by a test.");
    }

    #[test]
    fn a_robot_the_plan_does_not_have_is_named_with_the_robots_it_has() {
        let e = case_from_plan(&plan("task"), "q", &save("x"), None).map_err(|e| e.to_string());
        assert_eq!(e, Err("expected a robot with an FSA in the plan (r), found \"q\"".to_string()));
    }

    #[test]
    fn a_robot_with_no_task_or_runtime_part_is_refused() {
        let e = case_from_plan(&plan("idle"), "r", &save("x"), None).map_err(|e| e.to_string());
        assert_eq!(
            e,
            Err("\"r\" has no task in the plan (its part is \"idle\"), so the case would not say what it is for; save the FSA of a robot with a task".to_string())
        );
    }

    #[test]
    fn a_bidder_becomes_a_bidder_case_of_the_plans_mission_type_with_its_saver_and_time() {
        let mut p = plan("bidder");
        p.mission_type = Some("nmc".into());
        let mut with_notes = save("bidder-copy");
        with_notes.notes = "  Try it.  ".into();
        let case = case_from_plan(&p, "r", &with_notes, None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(case.kind, CaseKind::RuntimeBidder);
        assert_eq!(case.index[features::MISSION], IndexValue::symbol("NMC"));
        assert_eq!(
            (case.author.as_str(), case.created, case.updated),
            ("a test", Timestamp(7), Timestamp(7))
        );
        assert_eq!(case.notes, "Try it.\nSaved from plan \"t\", robot r, by a test.");
        assert_eq!(case.mission.name, "bidder-copy");
        assert!(case.slots.is_empty(), "no task, so no place to make a slot of");
    }

    #[test]
    fn the_source_cases_slots_are_kept_where_they_fit_and_a_missing_source_is_no_source() {
        let mut p = plan("bidder");
        p.mission_type = Some("nmc".into());
        p.provenance.insert(
            "r".into(),
            Provenance { role: "bidder".into(), case_id: Some("src".into()), ..Provenance::default() },
        );
        let mut source = case_from_plan(&p, "r", &save("src"), None).unwrap_or_else(|e| panic!("{e}"));
        source.mission.robots[0].id = "someone".into();
        let slot = |state: &str| Slot {
            fill: SlotKind::TaskLocation,
            robot: Some("someone".into()),
            sub_fsa: None,
            state: Some(state.into()),
            transition: None,
            param: "Goal_Location".into(),
        };
        let fits = Slot { robot: None, ..slot("Go") };
        source.slots = vec![slot("Go"), slot("Gone")];
        let copy = case_from_plan(&p, "r", &save("copy"), Some(&source)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            copy.slots,
            std::slice::from_ref(&fits),
            "the robot dropped, the slot naming no state gone"
        );
        assert_eq!(copy.notes, "Saved from plan \"t\", robot r, adapted from case src, by a test.");
        // Looked up in a store: found, its slots kept; not found, none.
        let mut store = MemoryStore::new();
        let alone = case_from_plan_in(&store, &p, "r", &save("copy")).unwrap_or_else(|e| panic!("{e}"));
        assert!(alone.slots.is_empty());
        source.slots.truncate(1);
        crate::CaseStore::insert(&mut store, source).unwrap_or_else(|e| panic!("{e}"));
        let found = case_from_plan_in(&store, &p, "r", &save("copy")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(found.slots, [fits]);
    }
}
