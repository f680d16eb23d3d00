//! The plan document: what `armada plan` and `armada assemble` write, and what `simulate`,
//! `export`, `serve` and the robot processes read.
//!
//! A plan holds how it was made (the design, the request or mission type, the team, the
//! allocator), what it decided (each task's robot with its bid and why; each task that could
//! not be allocated with the reason and the fixes), and the mission itself: each robot's FSA,
//! the sub-FSAs they run and the globals, with where each FSA came from (the case, its
//! similarity, what matched and what did not, every adaptation). It reads and writes as JSON
//! and as TOML (`kind = "plan"`); the FSAs in it can be edited, and `armada validate` checks
//! the edited plan as it checks a mission.

use crate::error::ParseError;
use crate::fsa::{Fsa, Mission, Params, RobotMission};
use crate::request::Request;
use crate::team::Team;
use crate::validate::{Diagnostic, Place, PlacePart, Report, validate_mission};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The version of the plan document this build writes and reads.
pub const PLAN_VERSION: u32 = 1;

/// How the plan was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// CBR and pre-mission CNP: tasks allocated while planning.
    Premission,
    /// CBR and runtime CNP: a leader and bidders allocate while the mission runs.
    Runtime,
    /// Both: the pre-mission allocation, with the bidder role kept for re-auction.
    Hybrid,
}

impl Design {
    /// The design's name as the paper gives it: pre-mission, runtime or hybrid.
    pub fn describe(self) -> &'static str {
        match self {
            Design::Premission => "pre-mission",
            Design::Runtime => "runtime",
            Design::Hybrid => "hybrid",
        }
    }
}

/// Whether every task found a robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// Every task has a robot and an FSA.
    Ok,
    /// Some task could not be allocated (see `failures`).
    Failed,
}

/// One term of a bid: what it weighed, and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BidTerm {
    /// What it is (`distance`, `fuel on arrival`, `time to intercept` ...).
    pub name: String,
    /// Its score, 0 to 1.
    pub score: f64,
    /// In words (`312 units to the task`).
    pub detail: String,
}

/// A task and the robot that won it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Assignment {
    /// The task's id in the request.
    pub task_id: u32,
    /// The task's type as the request names it (`InterceptTask`).
    pub task: String,
    /// The winner's id in the plan's team (a key of the plan's `robots`).
    pub robot: String,
    /// The winning bid, 0 < b <= 1.
    pub bid: f64,
    /// Why the bid is what it is, in a sentence.
    #[serde(default)]
    pub why: String,
    /// The bid's terms.
    #[serde(default)]
    pub terms: Vec<BidTerm>,
    /// The case its FSA was built from.
    pub case_id: String,
}

/// A robot that came close to taking a task, and what it lacked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NearMiss {
    /// The robot's id in the plan's team.
    pub robot: String,
    /// The constraints it did not meet, in words.
    pub lacks: Vec<String>,
}

/// A task no robot could take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFailure {
    /// The task's id in the request.
    pub task_id: u32,
    /// The task's type as the request names it (`InterceptTask`).
    pub task: String,
    /// Why, in a sentence.
    pub reason: String,
    /// The constraints no robot met.
    #[serde(default)]
    pub unmet: Vec<String>,
    /// The robots that came closest.
    #[serde(default)]
    pub closest: Vec<NearMiss>,
    /// What would fix it, likeliest first, each a sentence for the operator.
    #[serde(default)]
    pub fixes: Vec<String>,
}

/// Where a robot's FSA came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// Its part: `task`, `leader`, `bidder` or `idle`.
    pub role: String,
    /// The task it does, for a task robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_id: Option<u32>,
    /// The case it was built from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub case_id: Option<String>,
    /// How similar the case was to what was asked, 0 to 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub similarity: Option<f64>,
    /// The features the case matched.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub matched: Vec<String>,
    /// The features it did not match, in words.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mismatched: Vec<String>,
    /// Every change made to the case, in words.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub adaptations: Vec<String>,
}

/// A plan: the mission a design assembled for a team, with how it was made (assignments,
/// failures, provenance) so that it can be explained, rehearsed and repaired.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Always `"plan"`.
    pub kind: String,
    /// The document version, [`PLAN_VERSION`]; a newer one is refused when read.
    pub version: u32,
    /// The plan's name.
    pub name: String,
    /// The design that made it.
    pub design: Design,
    /// Whether every task found a robot.
    pub status: PlanStatus,
    /// The allocator (`cnp` or `optimal`), for the pre-mission and hybrid designs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allocator: Option<String>,
    /// The runtime mission type (`nmc`, `intercept` ...), for the runtime design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission_type: Option<String>,
    /// The map overlay the mission is placed on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
    /// The tasks with their robots.
    #[serde(default)]
    pub assignments: Vec<Assignment>,
    /// The tasks no robot could take.
    #[serde(default)]
    pub failures: Vec<TaskFailure>,
    /// Things the operator should know (a robot left idle, a case that matched only in part).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// The mission's global parameters.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub globals: Params,
    /// Each robot's FSA, by robot id.
    #[serde(default)]
    pub robots: BTreeMap<String, Fsa>,
    /// The sub-FSAs the robots' states run.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub sub_fsas: BTreeMap<String, Fsa>,
    /// Where each robot's FSA came from (and in a runtime plan, each task FSA, by its
    /// sub-FSA name).
    #[serde(default)]
    pub provenance: BTreeMap<String, Provenance>,
    /// The runtime design's leader failover: the robots, in order, that take over the
    /// leader's FSA when the leader is lost (the first of them still alive leads; the
    /// assembler lists every bidder, by id). Empty: nobody takes over (the other designs,
    /// and runtime plans made before failover).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub successors: Vec<String>,
    /// The team the plan was made for.
    pub team: Team,
    /// The request it was made from (pre-mission and hybrid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub request: Option<Request>,
}

impl Plan {
    /// A plan with no assignments, FSAs or provenance yet, its status `Ok` until a failure
    /// is added.
    pub fn new(name: impl Into<String>, design: Design, team: Team) -> Plan {
        Plan {
            kind: "plan".into(),
            version: PLAN_VERSION,
            name: name.into(),
            design,
            status: PlanStatus::Ok,
            allocator: None,
            mission_type: None,
            map: None,
            assignments: Vec::new(),
            failures: Vec::new(),
            warnings: Vec::new(),
            globals: Params::new(),
            robots: BTreeMap::new(),
            sub_fsas: BTreeMap::new(),
            provenance: BTreeMap::new(),
            successors: Vec::new(),
            team,
            request: None,
        }
    }

    /// The mission the plan holds: each robot's FSA in the team's order, the sub-FSAs, the
    /// globals.
    pub fn mission(&self) -> Mission {
        let mut m = Mission::new(self.name.clone());
        m.globals = self.globals.clone();
        m.sub_fsas = self.sub_fsas.clone();
        m.successors = self.successors.clone();
        let mut ids: Vec<&String> =
            self.team.robots.iter().map(|r| &r.id).filter(|id| self.robots.contains_key(*id)).collect();
        // FSAs for robots the team file lacks (a leader added by the mission type) come after.
        ids.extend(self.robots.keys().filter(|id| self.team.robot(id).is_none()));
        for id in ids {
            m.robots.push(RobotMission {
                id: id.clone(),
                actuator: Params::new(),
                editor: Default::default(),
                fsa: self.robots[id].clone(),
            });
        }
        m
    }

    /// Reads a plan from JSON.
    pub fn from_json(text: &str) -> Result<Plan, ParseError> {
        let p: Plan = serde_json::from_str(text).map_err(|e| ParseError::from_json(&e))?;
        p.check_header()?;
        Ok(p)
    }

    /// Reads a plan from TOML.
    pub fn from_toml(text: &str) -> Result<Plan, ParseError> {
        let p: Plan = toml::from_str(text).map_err(|e| ParseError::from_toml(text, &e))?;
        p.check_header()?;
        Ok(p)
    }

    fn check_header(&self) -> Result<(), ParseError> {
        if self.kind != "plan" {
            return Err(ParseError::new(1, 1, format!("expected kind = \"plan\", found \"{}\"", self.kind)));
        }
        if self.version != PLAN_VERSION {
            return Err(ParseError::new(
                1,
                1,
                format!("this armada reads plans of version {PLAN_VERSION}, found version {}", self.version),
            ));
        }
        Ok(())
    }

    /// The plan as pretty JSON.
    pub fn to_json(&self) -> String {
        // Plain data with string keys: cannot fail (non-finite numbers, which validation
        // reports, become null).
        #[allow(clippy::expect_used)]
        serde_json::to_string_pretty(self).expect("a plan is always representable in JSON")
    }

    /// The plan as TOML, its FSAs laid out for editing.
    pub fn to_toml(&self) -> String {
        use crate::toml_layout::{Section, write};
        #[allow(clippy::expect_used)]
        let table = toml::Table::try_from(self).expect("a plan is always representable in TOML");
        write(
            &table,
            &[
                ("globals", Section::Header),
                ("assignments", Section::Header),
                ("failures", Section::Header),
                ("robots", Section::Named),
                ("sub_fsas", Section::Named),
                ("provenance", Section::Named),
                ("state", Section::Header),
                ("transition", Section::Header),
                ("team", Section::Header),
                ("robot", Section::Header),
            ],
        )
    }

    /// Every problem in it: the mission's, and a plan's own (assignments to robots or FSAs it
    /// does not have).
    pub fn validate(&self) -> Vec<Diagnostic> {
        let mut report = Report::default();
        let top = Place::default();
        for a in &self.assignments {
            let place = top.with(PlacePart::Task { id: a.task_id, name: a.task.clone() });
            if !self.robots.contains_key(&a.robot) {
                report.error(
                    &place,
                    format!("is assigned to robot \"{}\", which has no FSA in the plan", a.robot),
                );
            }
            if !(a.bid > 0.0 && a.bid <= 1.0) {
                report.error(&place, format!("expected a bid above 0 and at most 1, found {}", a.bid));
            }
        }
        if let Err(m) = self.team.check() {
            report.error(&top.with(PlacePart::Field { name: "team".into() }), m);
        }
        let mut d = report.diagnostics;
        if !self.robots.is_empty() || !self.sub_fsas.is_empty() {
            d.extend(validate_mission(&self.mission()));
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fsa::{Editor, State};
    use crate::team::{Robot, VehicleType};

    fn plan() -> Plan {
        let mut team = Team::default();
        team.robots.push(Robot::new("usv1", VehicleType::Usv, [10.0, 20.0]));
        let mut p = Plan::new("demo", Design::Premission, team);
        p.allocator = Some("cnp".into());
        p.robots.insert(
            "usv1".into(),
            Fsa {
                name: None,
                start: "Start".into(),
                editor: Editor::default(),
                anchor: None,
                states: vec![State {
                    id: "Start".into(),
                    behavior: "Stop".into(),
                    params: Params::new(),
                    run: None,
                    editor: Editor::default(),
                }],
                transitions: vec![],
            },
        );
        p.assignments.push(Assignment {
            task_id: 2,
            task: "InterceptTask".into(),
            robot: "usv1".into(),
            bid: 0.8,
            why: "the nearest".into(),
            terms: vec![BidTerm {
                name: "distance".into(),
                score: 0.8,
                detail: "40 units to the task".into(),
            }],
            case_id: "intercept-surface".into(),
        });
        p.provenance.insert(
            "usv1".into(),
            Provenance { role: "task".into(), task_id: Some(2), ..Default::default() },
        );
        p
    }

    #[test]
    fn a_plan_round_trips_through_json_and_toml() {
        let p = plan();
        assert_eq!(Plan::from_json(&p.to_json()).unwrap(), p);
        let toml = p.to_toml();
        assert_eq!(Plan::from_toml(&toml).map_err(|e| format!("{e}\n{toml}")).unwrap(), p);
        assert!(toml.contains("[robots.usv1]"), "{toml}");
    }

    #[test]
    fn a_plan_validates_its_mission_and_its_assignments() {
        let mut p = plan();
        assert_eq!(p.validate(), vec![]);
        p.assignments[0].robot = "uav9".into();
        p.assignments[0].bid = 0.0;
        let msgs: Vec<String> = p.validate().iter().map(|d| d.to_string()).collect();
        assert_eq!(
            msgs,
            [
                "error: task 2 \"InterceptTask\": is assigned to robot \"uav9\", which has no FSA in the plan",
                "error: task 2 \"InterceptTask\": expected a bid above 0 and at most 1, found 0",
            ]
        );
    }
}
