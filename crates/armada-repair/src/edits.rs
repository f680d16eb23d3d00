//! Repairs as concrete edits of a plan: move, add or delete a waypoint, change a parameter or a
//! global, swap a task's robot, or take a task's FSA from another case. Each edit applies to a
//! plan and gives a new plan, or says why it cannot.

use crate::problems::PointRef;
use armada_mission::fsa::{Editor, Fsa, Params, State, Transition};
use armada_mission::plan::{Plan, Provenance};
use armada_mission::value::{Value, fmt_number};
use serde::Serialize;
use std::fmt;

/// One edit of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "edit", rename_all = "snake_case")]
pub enum Edit {
    /// Move a point (the state's, and the transitions' that wait for it).
    MovePoint {
        /// The point as it is, and where it is held.
        point: PointRef,
        /// Where it goes, in map coordinates (rounded to a tenth when applied).
        to: [f64; 2],
    },
    /// Delete a point of a list of waypoints.
    DeletePoint {
        /// The point, in its list (a lone point is not deleted).
        point: PointRef,
    },
    /// Go by points first: before a GoTo state, a new GoTo state to each; in a list of
    /// waypoints, new ones before the point.
    AddWaypoint {
        /// The point the robot goes by them on the way to.
        before: PointRef,
        /// The points to go by, in order.
        via: Vec<[f64; 2]>,
    },
    /// Change a state's parameter.
    SetParam {
        /// The robot whose FSA (or a sub-FSA it runs) holds the state.
        robot: String,
        /// The sub-FSA, or none for the robot's own.
        #[serde(skip_serializing_if = "Option::is_none")]
        fsa: Option<String>,
        /// The state's id.
        state: String,
        /// The parameter's name (`avoid_obstacle_gain`, `Area` ...).
        param: String,
        /// Its value before, if it had one.
        #[serde(skip_serializing_if = "Option::is_none")]
        from: Option<Value>,
        /// Its value after: what the edited plan gives the state.
        to: Value,
    },
    /// Change a global parameter of the mission.
    SetGlobal {
        /// The global's name (`MaxVelocity` ...).
        name: String,
        /// Its value before, if it had one.
        #[serde(skip_serializing_if = "Option::is_none")]
        from: Option<Value>,
        /// The global's value in the edited plan.
        to: Value,
    },
    /// Give a task to another robot (its FSA with it).
    SwapRobot {
        /// The task's id in the plan.
        task_id: u32,
        /// The robot that has it now (its FSA goes to the other).
        from: String,
        /// The robot it goes to.
        to: String,
        /// That robot's bid for it.
        bid: f64,
    },
    /// Build a task's FSA from another case of the library.
    UseCase {
        /// The task's id in the plan.
        task_id: u32,
        /// The robot that has the task, whose FSA is rebuilt.
        robot: String,
        /// The case it was built from.
        #[serde(skip_serializing_if = "Option::is_none")]
        was: Option<String>,
        /// The case to build it from.
        case_id: String,
        /// That case's similarity to the task.
        similarity: f64,
        /// The FSA adapted from it.
        #[serde(skip)]
        fsa: Fsa,
    },
}

fn pt(p: [f64; 2]) -> String {
    format!("({}, {})", fmt_number((p[0] * 10.0).round() / 10.0), fmt_number((p[1] * 10.0).round() / 10.0))
}

fn place(p: &PointRef) -> String {
    let fsa = p.fsa.as_deref().map(|f| format!("sub-FSA {f}, ")).unwrap_or_default();
    let index = p.index.map(|i| format!(" point {}", i + 1)).unwrap_or_default();
    format!("{}: {fsa}state {} {}{index}", p.robot, p.state, p.param)
}

impl fmt::Display for Edit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Edit::MovePoint { point, to } => {
                write!(f, "move {} from {} to {}", place(point), pt(point.at), pt(*to))
            }
            Edit::DeletePoint { point } => write!(f, "delete {} {}", place(point), pt(point.at)),
            Edit::AddWaypoint { before, via } => {
                let via: Vec<String> = via.iter().map(|p| pt(*p)).collect();
                write!(f, "go by {} before {} {}", via.join(" then "), place(before), pt(before.at))
            }
            Edit::SetParam { robot, fsa, state, param, from, to } => {
                let fsa = fsa.as_deref().map(|n| format!("sub-FSA {n}, ")).unwrap_or_default();
                let from = from.as_ref().map(|v| v.to_string()).unwrap_or_else(|| "its default".into());
                write!(f, "set {robot}: {fsa}state {state} {param} from {from} to {to}")
            }
            Edit::SetGlobal { name, from, to } => {
                let from = from.as_ref().map(|v| v.to_string()).unwrap_or_else(|| "unset".into());
                write!(f, "set the global {name} from {from} to {to}")
            }
            Edit::SwapRobot { task_id, from, to, bid } => {
                write!(f, "give task {task_id} to {to} instead of {from} (its bid {bid:.3})")
            }
            Edit::UseCase { task_id, robot, was, case_id, similarity, .. } => {
                let was = was.as_deref().map(|w| format!(" instead of {w}")).unwrap_or_default();
                write!(
                    f,
                    "build task {task_id}'s FSA ({robot}) from case {case_id}{was} (similarity {similarity:.2})"
                )
            }
        }
    }
}

/// Why an edit cannot be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct EditError(pub String);

fn fsa_mut<'p>(plan: &'p mut Plan, robot: &str, fsa: Option<&str>) -> Result<&'p mut Fsa, EditError> {
    match fsa {
        None => plan
            .robots
            .get_mut(robot)
            .ok_or_else(|| EditError(format!("the plan has no FSA for robot \"{robot}\""))),
        Some(name) => plan
            .sub_fsas
            .get_mut(name)
            .ok_or_else(|| EditError(format!("the plan has no sub-FSA \"{name}\""))),
    }
}

fn same_point(v: &Value, p: [f64; 2]) -> bool {
    v.as_point().is_some_and(|q| (q[0] - p[0]).abs() < 1e-6 && (q[1] - p[1]).abs() < 1e-6)
}

fn round(p: [f64; 2]) -> [f64; 2] {
    [(p[0] * 10.0).round() / 10.0, (p[1] * 10.0).round() / 10.0]
}

/// Applies an edit, giving the edited plan.
pub fn apply(plan: &Plan, edit: &Edit) -> Result<Plan, EditError> {
    let mut out = plan.clone();
    match edit {
        Edit::MovePoint { point, to } => {
            let fsa = fsa_mut(&mut out, &point.robot, point.fsa.as_deref())?;
            let to = Value::point(round(*to));
            let state = fsa
                .states
                .iter_mut()
                .find(|s| s.id == point.state)
                .ok_or_else(|| EditError(format!("no state \"{}\"", point.state)))?;
            match (point.index, state.params.get_mut(&point.param)) {
                (Some(i), Some(Value::List(items))) if i < items.len() => items[i] = to,
                (None, Some(v)) => {
                    *v = to.clone();
                    // The transitions that wait for the robot at the point wait at the new one.
                    for t in fsa.transitions.iter_mut().filter(|t| t.from == point.state) {
                        if let Some(v) = t.params.get_mut(&point.param).filter(|v| same_point(v, point.at)) {
                            *v = to.clone();
                        }
                    }
                }
                _ => return Err(EditError(format!("state \"{}\" has no such point", point.state))),
            }
        }
        Edit::DeletePoint { point } => {
            let fsa = fsa_mut(&mut out, &point.robot, point.fsa.as_deref())?;
            let state = fsa.states.iter_mut().find(|s| s.id == point.state);
            match (point.index, state.and_then(|s| s.params.get_mut(&point.param))) {
                (Some(i), Some(Value::List(items))) if i < items.len() && items.len() > 1 => {
                    items.remove(i);
                }
                _ => return Err(EditError("only a point of a list of several can be deleted".into())),
            }
        }
        Edit::AddWaypoint { before, via } => {
            let fsa = fsa_mut(&mut out, &before.robot, before.fsa.as_deref())?;
            match before.index {
                Some(i) => {
                    let state = fsa.states.iter_mut().find(|s| s.id == before.state);
                    match state.and_then(|s| s.params.get_mut(&before.param)) {
                        Some(Value::List(items)) if i <= items.len() => {
                            for (k, p) in via.iter().enumerate() {
                                items.insert(i + k, Value::point(round(*p)));
                            }
                        }
                        _ => {
                            return Err(EditError(format!(
                                "state \"{}\" has no list {}",
                                before.state, before.param
                            )));
                        }
                    }
                }
                None => {
                    // Each detour goes before the state, the last one nearest it.
                    let mut next = before.state.clone();
                    for p in via.iter().rev() {
                        next = add_detour_state(fsa, &next, Value::point(round(*p)))?;
                    }
                }
            }
        }
        Edit::SetParam { robot, fsa, state, param, to, .. } => {
            let f = fsa_mut(&mut out, robot, fsa.as_deref())?;
            let s = f
                .states
                .iter_mut()
                .find(|s| s.id == *state)
                .ok_or_else(|| EditError(format!("no state \"{state}\"")))?;
            s.params.insert(param.clone(), to.clone());
        }
        Edit::SetGlobal { name, to, .. } => {
            out.globals.insert(name.clone(), to.clone());
        }
        Edit::SwapRobot { task_id, from, to, bid } => {
            if out.robots.contains_key(to) {
                return Err(EditError(format!("robot \"{to}\" has an FSA already")));
            }
            let fsa =
                out.robots.remove(from).ok_or_else(|| EditError(format!("robot \"{from}\" has no FSA")))?;
            out.robots.insert(to.clone(), fsa);
            let p = out.provenance.remove(from).unwrap_or_default();
            out.provenance.insert(from.clone(), Provenance { role: "idle".into(), ..Provenance::default() });
            out.provenance.insert(to.clone(), p);
            let a = out
                .assignments
                .iter_mut()
                .find(|a| a.task_id == *task_id)
                .ok_or_else(|| EditError(format!("no task {task_id} is assigned")))?;
            a.robot = to.clone();
            a.bid = *bid;
            a.why = format!("repair: given to {to} instead of {from}");
            a.terms.clear();
        }
        Edit::UseCase { task_id, robot, case_id, similarity, fsa, .. } => {
            out.robots.insert(robot.clone(), fsa.clone());
            if let Some(p) = out.provenance.get_mut(robot) {
                p.case_id = Some(case_id.clone());
                p.similarity = Some(*similarity);
                p.adaptations.push(format!("repair: rebuilt from case {case_id}"));
            }
            if let Some(a) = out.assignments.iter_mut().find(|a| a.task_id == *task_id) {
                a.case_id = case_id.clone();
            }
        }
    }
    Ok(out)
}

/// Puts a new GoTo state to `via` before `state`: whatever led to `state` leads to it, and
/// it leads on to `state` when the robot is there.
fn add_detour_state(fsa: &mut Fsa, state: &str, via: Value) -> Result<String, EditError> {
    if fsa.state(state).is_none() {
        return Err(EditError(format!("no state \"{state}\"")));
    }
    let mut id = format!("{state}Detour");
    let mut n = 2;
    while fsa.state(&id).is_some() {
        id = format!("{state}Detour{n}");
        n += 1;
    }
    for t in fsa.transitions.iter_mut().filter(|t| t.to == state) {
        t.to = id.clone();
    }
    if fsa.start == state {
        fsa.start = id.clone();
    }
    let params: Params = [("Goal_Location".to_string(), via)].into();
    fsa.states.push(State {
        id: id.clone(),
        behavior: "GoTo".into(),
        params: params.clone(),
        run: None,
        editor: Editor::default(),
    });
    fsa.transitions.push(Transition {
        from: id.clone(),
        to: state.to_string(),
        trigger: "AtGoal".into(),
        params,
        editor: Editor::default(),
    });
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use armada_mission::plan::Design;
    use armada_mission::team::Team;

    fn plan() -> Plan {
        let text = r#"
kind = "mission"
name = "t"
[[robot]]
id = "r"
[robot.fsa]
start = "Start"
[[robot.fsa.state]]
id = "Start"
behavior = "Stop"
[[robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [10.0, 10.0] }
[[robot.fsa.state]]
id = "Done"
behavior = "Stop"
[[robot.fsa.transition]]
from = "Start"
to = "Go"
trigger = "Immediate"
[[robot.fsa.transition]]
from = "Go"
to = "Done"
trigger = "AtGoal"
params = { Goal_Location = [10.0, 10.0] }
"#;
        let m = armada_mission::fsa::Mission::from_toml(text).unwrap_or_else(|e| panic!("{e}"));
        let mut p = Plan::new("t", Design::Premission, Team::default());
        p.robots.insert("r".into(), m.robots[0].fsa.clone());
        p
    }

    fn point() -> PointRef {
        PointRef {
            robot: "r".into(),
            fsa: None,
            state: "Go".into(),
            param: "Goal_Location".into(),
            index: None,
            at: [10.0, 10.0],
        }
    }

    #[test]
    fn a_moved_point_moves_the_transition_that_waits_for_it() {
        let p = apply(&plan(), &Edit::MovePoint { point: point(), to: [20.0, 5.0] })
            .unwrap_or_else(|e| panic!("{e}"));
        let fsa = &p.robots["r"];
        assert_eq!(
            fsa.state("Go").map(|s| s.params["Goal_Location"].clone()),
            Some(Value::point([20.0, 5.0]))
        );
        assert_eq!(fsa.transitions[1].params["Goal_Location"], Value::point([20.0, 5.0]));
    }

    #[test]
    fn detours_go_before_the_state_in_order() {
        let edit = Edit::AddWaypoint { before: point(), via: vec![[1.0, 1.0], [2.0, 2.0]] };
        let p = apply(&plan(), &edit).unwrap_or_else(|e| panic!("{e}"));
        let fsa = &p.robots["r"];
        let next = |from: &str| {
            fsa.transitions.iter().find(|t| t.from == from).map(|t| t.to.clone()).unwrap_or_default()
        };
        let first = next("Start");
        assert_eq!(
            fsa.state(&first).map(|s| s.params["Goal_Location"].clone()),
            Some(Value::point([1.0, 1.0]))
        );
        let second = next(&first);
        assert_eq!(
            fsa.state(&second).map(|s| s.params["Goal_Location"].clone()),
            Some(Value::point([2.0, 2.0]))
        );
        assert_eq!(next(&second), "Go");
        assert!(
            apply(&plan(), &Edit::DeletePoint { point: point() }).is_err(),
            "a lone point is not deleted"
        );
    }
}
