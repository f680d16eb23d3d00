//! An operator's complaint about a rehearsed mission, in the CLI's words
//! (`--complain KIND:...`).

use serde::Serialize;
use std::fmt;

/// What the operator says is wrong.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "complaint", rename_all = "snake_case")]
pub enum Complaint {
    /// `task:N`: task N went wrong (even if the rehearsal counts it done).
    Task {
        /// The task's id in the plan.
        task_id: u32,
    },
    /// `robot:ID`: the robot does the wrong thing.
    Robot {
        /// The robot's id.
        robot: String,
    },
    /// `zone:X,Y;X,Y;X,Y...`: the robots must keep out of this polygon.
    Zone {
        /// Its corners in map coordinates, in order (three or more).
        corners: Vec<[f64; 2]>,
    },
    /// `point:ROBOT:X,Y` (the robot's waypoint nearest X,Y is wrong) or
    /// `point:ROBOT:X,Y=X2,Y2` (it belongs at X2,Y2).
    Point {
        /// The robot whose waypoint it is.
        robot: String,
        /// A point near the waypoint meant: the robot's nearest waypoint is the one.
        near: [f64; 2],
        /// Where it should be, if the operator says.
        to: Option<[f64; 2]>,
    },
    /// `behavior:ROBOT:STATE`: a behaviour of that state should be switched on or off.
    Behavior {
        /// The robot's id.
        robot: String,
        /// The state's id (in the robot's FSA or a sub-FSA it runs).
        state: String,
    },
}

impl fmt::Display for Complaint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Complaint::Task { task_id } => write!(f, "task {task_id} went wrong"),
            Complaint::Robot { robot } => write!(f, "{robot} does the wrong thing"),
            Complaint::Zone { corners } => {
                write!(f, "the robots must keep out of a zone of {} corners", corners.len())
            }
            Complaint::Point { robot, near, to: None } => {
                write!(f, "{robot}'s waypoint near ({}, {}) is wrong", near[0], near[1])
            }
            Complaint::Point { robot, near, to: Some(to) } => {
                write!(
                    f,
                    "{robot}'s waypoint near ({}, {}) belongs at ({}, {})",
                    near[0], near[1], to[0], to[1]
                )
            }
            Complaint::Behavior { robot, state } => {
                write!(f, "a behaviour of {robot}'s state {state} should be switched")
            }
        }
    }
}

/// A complaint that does not read: what was expected, and the text as given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected {expected}, found \"{found}\"")]
pub struct ComplaintError {
    /// The form expected (`task:N, N a task id` ...).
    pub expected: String,
    /// The whole complaint as given.
    pub found: String,
}

/// A complaint that names what the plan does not have (see [`crate::check_complaint`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ComplaintMismatch {
    /// The plan has no FSA for the robot named.
    #[error("the plan has no FSA for robot \"{robot}\" (it has {})", .known.join(", "))]
    NoRobot {
        /// The robot id as given.
        robot: String,
        /// The robots the plan has FSAs for, in id order.
        known: Vec<String>,
    },
    /// No robot of the plan has the task named.
    #[error("the plan gives no robot task {task_id} (its tasks: {})", .known.join(", "))]
    NoTask {
        /// The task id as given.
        task_id: u32,
        /// The ids of the plan's assigned tasks, in assignment order.
        known: Vec<String>,
    },
    /// None of the FSAs the robot runs has the state named.
    #[error("robot \"{robot}\" has no state \"{state}\"")]
    NoState {
        /// The robot id as given.
        robot: String,
        /// The state id as given.
        state: String,
    },
}

const KINDS: &str = "task:N, robot:ID, zone:X,Y;X,Y;X,Y, point:ROBOT:X,Y[=X,Y] or behavior:ROBOT:STATE";

fn point(s: &str) -> Option<[f64; 2]> {
    let (x, y) = s.split_once(',')?;
    let (x, y): (f64, f64) = (x.trim().parse().ok()?, y.trim().parse().ok()?);
    (x.is_finite() && y.is_finite()).then_some([x, y])
}

impl Complaint {
    /// Reads a complaint; the error says what was expected and what was found.
    pub fn parse(text: &str) -> Result<Complaint, ComplaintError> {
        let bad = |what: &str| ComplaintError { expected: what.to_string(), found: text.to_string() };
        let (kind, rest) = text.split_once(':').ok_or_else(|| bad(&format!("a complaint ({KINDS})")))?;
        match kind {
            "task" => rest
                .trim()
                .parse()
                .map(|task_id| Complaint::Task { task_id })
                .map_err(|_| bad("task:N, N a task id")),
            "robot" if !rest.trim().is_empty() => Ok(Complaint::Robot { robot: rest.trim().to_string() }),
            "zone" => {
                let corners: Option<Vec<[f64; 2]>> = rest.split(';').map(point).collect();
                match corners {
                    Some(c) if c.len() >= 3 => Ok(Complaint::Zone { corners: c }),
                    _ => Err(bad("zone:X,Y;X,Y;X,Y (three corners or more)")),
                }
            }
            "point" => {
                let (robot, at) =
                    rest.split_once(':').ok_or_else(|| bad("point:ROBOT:X,Y or point:ROBOT:X,Y=X,Y"))?;
                let (near, to) = match at.split_once('=') {
                    Some((a, b)) => (point(a), Some(point(b).ok_or_else(|| bad("point:ROBOT:X,Y=X,Y"))?)),
                    None => (point(at), None),
                };
                let near = near.ok_or_else(|| bad("point:ROBOT:X,Y or point:ROBOT:X,Y=X,Y"))?;
                if robot.trim().is_empty() {
                    return Err(bad("point:ROBOT:X,Y"));
                }
                Ok(Complaint::Point { robot: robot.trim().to_string(), near, to })
            }
            "behavior" | "behaviour" => match rest.split_once(':') {
                Some((robot, state)) if !robot.trim().is_empty() && !state.trim().is_empty() => {
                    Ok(Complaint::Behavior {
                        robot: robot.trim().to_string(),
                        state: state.trim().to_string(),
                    })
                }
                _ => Err(bad("behavior:ROBOT:STATE")),
            },
            _ => Err(bad(&format!("a complaint ({KINDS})"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complaints_read_or_say_what_was_expected() {
        assert_eq!(Complaint::parse("task:3"), Ok(Complaint::Task { task_id: 3 }));
        assert_eq!(
            Complaint::parse("point:usv1:10,20=30,40"),
            Ok(Complaint::Point { robot: "usv1".into(), near: [10.0, 20.0], to: Some([30.0, 40.0]) })
        );
        assert!(matches!(Complaint::parse("zone:0,0;10,0;10,10"), Ok(Complaint::Zone { .. })));
        let message = |text: &str| Complaint::parse(text).map_err(|e| e.to_string());
        assert_eq!(
            message("zone:0,0;10,0"),
            Err("expected zone:X,Y;X,Y;X,Y (three corners or more), found \"zone:0,0;10,0\"".into())
        );
        assert_eq!(
            message("speed:usv1"),
            Err(format!("expected a complaint ({KINDS}), found \"speed:usv1\""))
        );
        assert_eq!(message("point: :1,2"), Err("expected point:ROBOT:X,Y, found \"point: :1,2\"".into()));
    }
}
