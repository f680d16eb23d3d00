//! The mission model: a mission is a set of robot missions, each a finite state acceptor (FSA)
//! whose states run behaviours and whose transitions fire on perceptual triggers.
//!
//! Missions read and write as TOML and JSON with the same shape (`kind = "mission"`). Order is
//! kept where it means something: a state's outgoing transitions are tried in the order they
//! are listed. Parameter maps are sorted by name, so output is deterministic.

use crate::error::ParseError;
use crate::value::Value;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The version of the mission document this build writes and reads.
pub const MISSION_VERSION: u32 = 1;

/// Parameter values by name.
pub type Params = BTreeMap<String, Value>;

/// A whole mission: every robot's FSA, the named sub-FSAs they run, and global parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    /// Always `"mission"`: tells the document apart from requests, teams and plans.
    #[serde(default = "mission_kind")]
    pub kind: String,
    /// The document version ([`MISSION_VERSION`]).
    #[serde(default = "mission_version")]
    pub version: u32,
    /// The mission's name.
    pub name: String,
    /// The behaviour architecture it was written for (MissionLab's `bindArch`, `AuRA.naval`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub architecture: Option<String>,
    /// Global parameters (NumberOfRobots, MaxVelocity, Aggressiveness ...).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub globals: Params,
    /// One FSA per robot, in the order the robots are listed.
    #[serde(default, rename = "robot", skip_serializing_if = "Vec::is_empty")]
    pub robots: Vec<RobotMission>,
    /// Named FSAs that a state can run (a behavioural assemblage such as CNP_ExecuteWonTask).
    #[serde(default, rename = "sub_fsa", skip_serializing_if = "BTreeMap::is_empty")]
    pub sub_fsas: BTreeMap<String, Fsa>,
    /// The runtime design's leader failover: the robots that may take over the leader's FSA
    /// when the leader is lost, in the order they do (the first still alive leads). Empty: no
    /// robot takes over. The runtime assembler fills it (a plan's `successors`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub successors: Vec<String>,
}

fn mission_kind() -> String {
    "mission".to_string()
}

fn mission_version() -> u32 {
    MISSION_VERSION
}

impl Mission {
    /// An empty mission of that name.
    pub fn new(name: impl Into<String>) -> Self {
        Mission {
            kind: mission_kind(),
            version: MISSION_VERSION,
            name: name.into(),
            architecture: None,
            globals: Params::new(),
            robots: Vec::new(),
            sub_fsas: BTreeMap::new(),
            successors: Vec::new(),
        }
    }

    /// The robot mission of that robot.
    pub fn robot(&self, id: &str) -> Option<&RobotMission> {
        self.robots.iter().find(|r| r.id == id)
    }

    /// Reads a mission from armada's TOML form. Checks the shape only; see
    /// [`crate::validate::validate_mission`] for the meaning.
    pub fn from_toml(text: &str) -> Result<Mission, ParseError> {
        let m: Mission = toml::from_str(text).map_err(|e| ParseError::from_toml(text, &e))?;
        m.check_header()?;
        Ok(m)
    }

    /// Reads a mission from JSON.
    pub fn from_json(text: &str) -> Result<Mission, ParseError> {
        let m: Mission = serde_json::from_str(text).map_err(|e| ParseError::from_json(&e))?;
        m.check_header()?;
        Ok(m)
    }

    fn check_header(&self) -> Result<(), ParseError> {
        if self.kind != "mission" {
            return Err(ParseError::new(
                1,
                1,
                format!("expected kind = \"mission\", found kind = {:?}", self.kind),
            ));
        }
        if self.version != MISSION_VERSION {
            return Err(ParseError::new(
                1,
                1,
                format!(
                    "this armada reads mission documents of version {MISSION_VERSION}, found version {}",
                    self.version
                ),
            ));
        }
        Ok(())
    }

    /// The mission in armada's TOML form: robots, FSAs, states and transitions as sections,
    /// parameters and editor metadata inline.
    pub fn to_toml(&self) -> String {
        use crate::toml_layout::{Section, write};
        // A mission holds only strings, numbers, booleans, lists and string-keyed maps, all of
        // which TOML can hold, so the conversion cannot fail.
        #[allow(clippy::expect_used)]
        let table = toml::Table::try_from(self).expect("a mission is always representable in TOML");
        write(
            &table,
            &[
                ("globals", Section::Header),
                ("robot", Section::Header),
                ("fsa", Section::Header),
                ("state", Section::Header),
                ("transition", Section::Header),
                ("sub_fsa", Section::Named),
            ],
        )
    }

    /// The mission as pretty JSON.
    pub fn to_json(&self) -> String {
        // As for TOML: plain data with string keys. Non-finite numbers become null, which
        // validation reports before anyone writes such a mission.
        #[allow(clippy::expect_used)]
        serde_json::to_string_pretty(self).expect("a mission is always representable in JSON")
    }

    /// Every FSA of the mission with where it is: robots' first, then sub-FSAs by name.
    pub fn fsas(&self) -> impl Iterator<Item = (FsaOwner<'_>, &Fsa)> {
        let robots = self.robots.iter().map(|r| (FsaOwner::Robot(&r.id), &r.fsa));
        let subs = self.sub_fsas.iter().map(|(name, f)| (FsaOwner::SubFsa(name), f));
        robots.chain(subs)
    }
}

/// Whose FSA it is: a robot's, or a named sub-FSA.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FsaOwner<'a> {
    /// The FSA of this robot.
    Robot(&'a str),
    /// The sub-FSA of this name.
    SubFsa(&'a str),
}

/// One robot's part of the mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotMission {
    /// The robot's id (a team file's robot id, or MissionLab's robot name).
    pub id: String,
    /// Settings of the drive the FSA is bound to (max_vel, base_vel ...).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub actuator: Params,
    /// Where it came from (editor positions, labels, source names).
    #[serde(default, skip_serializing_if = "Editor::is_empty")]
    pub editor: Editor,
    /// The robot's own FSA: the one it starts in (its states may run the mission's sub-FSAs).
    pub fsa: Fsa,
}

/// A finite state acceptor: states, transitions between them, and the state it starts in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fsa {
    /// The FSA's own name in its source (MissionLab's `FSA1`), if it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The id of the state it starts in.
    pub start: String,
    /// Editor metadata of the FSA as a whole (MissionLab's `|The State Machine|`).
    #[serde(default, skip_serializing_if = "Editor::is_empty")]
    pub editor: Editor,
    /// For a task's FSA run when a task is won at runtime: the point that stands for the
    /// task's place. When the FSA starts for a won task, every point parameter equal to it
    /// becomes the task's location, and areas and paths move by the same offset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anchor: Option<crate::value::Point>,
    /// The states, in the order the file gives them (reports and exports keep it); ids are
    /// unique within the FSA.
    #[serde(default, rename = "state")]
    pub states: Vec<State>,
    /// The transitions; a state's outgoing ones are tried in this order.
    #[serde(default, rename = "transition", skip_serializing_if = "Vec::is_empty")]
    pub transitions: Vec<Transition>,
}

impl Fsa {
    /// An unnamed FSA of these states and transitions starting in `start`, with no editor
    /// metadata and no anchor.
    pub fn new(start: &str, states: Vec<State>, transitions: Vec<Transition>) -> Fsa {
        Fsa {
            name: None,
            start: start.to_string(),
            editor: Editor::default(),
            anchor: None,
            states,
            transitions,
        }
    }

    /// The state of that id.
    pub fn state(&self, id: &str) -> Option<&State> {
        self.states.iter().find(|s| s.id == id)
    }

    /// The transitions out of a state, in the order they are tried.
    pub fn outgoing<'a>(&'a self, id: &'a str) -> impl Iterator<Item = &'a Transition> + 'a {
        self.transitions.iter().filter(move |t| t.from == id)
    }
}

/// A state: while the robot is in it, it runs the behaviour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// Unique within its FSA.
    pub id: String,
    /// The behaviour (a catalogue primitive).
    pub behavior: String,
    /// The behaviour's parameters; the catalogue's defaults fill in the rest.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: Params,
    /// The sub-FSA (of the mission's `sub_fsa` table) the state runs, for an assemblage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<String>,
    /// Where an editor draws the state, and its CDL name (`$AN_2959`) for an imported one.
    #[serde(default, skip_serializing_if = "Editor::is_empty")]
    pub editor: Editor,
}

/// A transition: from one state to another when the trigger holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transition {
    /// The state it leaves.
    pub from: String,
    /// The state it enters.
    pub to: String,
    /// The trigger (a catalogue primitive).
    pub trigger: String,
    /// The trigger's parameters; the catalogue's defaults fill in the rest.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: Params,
    /// Where an editor draws the transition's label, and the label's text.
    #[serde(default, skip_serializing_if = "Editor::is_empty")]
    pub editor: Editor,
}

/// What an editor knows of an element and the mission does not need: its label and position
/// on the canvas, and its name in the file it came from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Editor {
    /// The label shown on the canvas (MissionLab's `|State1|`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// The position on the canvas (MissionLab's `<x,y>`).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "canvas_pos")]
    pub pos: Option<[i64; 2]>,
    /// The element's name in its source file (MissionLab's `$AN_2959`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

/// Reads `[x, y]`, refusing lists of other lengths (toml would fill a fixed-size array from
/// a longer list without complaint).
fn canvas_pos<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[i64; 2]>, D::Error> {
    let v: Vec<i64> = Vec::deserialize(d)?;
    match v.as_slice() {
        [x, y] => Ok(Some([*x, *y])),
        _ => Err(serde::de::Error::custom(format!(
            "expected an editor position [x, y], found a list of {} numbers",
            v.len()
        ))),
    }
}

impl Editor {
    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.label.is_none() && self.pos.is_none() && self.source.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Mission {
        let mut m = Mission::new("demo");
        m.globals.insert("MaxVelocity".into(), Value::Float(5.0));
        m.robots.push(RobotMission {
            id: "usv1".into(),
            actuator: Params::new(),
            editor: Editor::default(),
            fsa: Fsa {
                name: None,
                start: "Start".into(),
                editor: Editor::default(),
                anchor: None,
                states: vec![
                    State {
                        id: "Start".into(),
                        behavior: "Stop".into(),
                        params: Params::new(),
                        run: None,
                        editor: Editor::default(),
                    },
                    State {
                        id: "Go".into(),
                        behavior: "GoTo".into(),
                        params: [("Goal_Location".to_string(), Value::point([10.0, 20.5]))].into(),
                        run: None,
                        editor: Editor { label: Some("State1".into()), pos: Some([3, 4]), source: None },
                    },
                ],
                transitions: vec![Transition {
                    from: "Start".into(),
                    to: "Go".into(),
                    trigger: "Immediate".into(),
                    params: Params::new(),
                    editor: Editor::default(),
                }],
            },
        });
        m
    }

    #[test]
    fn toml_and_json_round_trip() {
        let m = sample();
        assert_eq!(Mission::from_toml(&m.to_toml()).unwrap(), m);
        assert_eq!(Mission::from_json(&m.to_json()).unwrap(), m);
    }

    #[test]
    fn toml_form_reads_as_people_write_it() {
        let text = r#"
kind = "mission"
version = 1
name = "demo"

[[robot]]
id = "usv1"

[robot.fsa]
start = "Start"

[[robot.fsa.state]]
id = "Start"
behavior = "Stop"

[[robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [10, 20.5] }

[[robot.fsa.transition]]
from = "Start"
to = "Go"
trigger = "Immediate"
"#;
        let m = Mission::from_toml(text).unwrap();
        assert_eq!(m.robots[0].fsa.states[1].params["Goal_Location"].as_point(), Some([10.0, 20.5]));
        assert_eq!(m.robots[0].fsa.outgoing("Start").count(), 1);
    }

    #[test]
    fn unknown_fields_are_refused_with_their_place() {
        let text = "kind = \"mission\"\nname = \"x\"\n[[robot]]\nid = \"a\"\nfsaa = 1\n";
        let err = Mission::from_toml(text).unwrap_err();
        assert_eq!(err.line, 5);
        assert!(err.message.contains("unknown field `fsaa`"), "{}", err.message);
    }

    #[test]
    fn editor_positions_have_two_coordinates() {
        let text =
            "name = \"x\"\n[[robot]]\nid = \"a\"\neditor = { pos = [1, 2, 3] }\n[robot.fsa]\nstart = \"S\"\n";
        let err = Mission::from_toml(text).unwrap_err();
        assert_eq!(err.to_string(), "4:18: expected an editor position [x, y], found a list of 3 numbers");
    }

    #[test]
    fn other_kinds_and_versions_are_refused() {
        let err = Mission::from_toml("kind = \"plan\"\nname = \"x\"\n").unwrap_err();
        assert_eq!(err.message, "expected kind = \"mission\", found kind = \"plan\"");
        let err = Mission::from_toml("version = 9\nname = \"x\"\n").unwrap_err();
        assert!(err.message.contains("found version 9"));
    }
}
