//! The case: an expert-made, tested FSA mission with the index it is found by.
//!
//! A case holds an id, a name, its kind (a task case, the runtime bidder, or a runtime leader),
//! its index (feature -> value, in the request's vocabulary), optional feature weights, the
//! mission template with its slots (the parameters adaptation fills in: the task location, a
//! deployment point, waypoints, the target), author and notes, the operator's rating, and when
//! it was created and last changed.
//!
//! A case reads and writes as TOML, one case per file (`kind = "case"`), and as JSON of the
//! same shape:
//!
//! ```toml
//! kind = "case"
//! id = "intercept-surface"
//! name = "Intercept a vessel on the surface"
//! case_kind = "task"              # task | runtime-bidder | runtime-leader
//! author = "armada"
//!
//! [index]
//! Task = "InterceptTask"
//! ENVIRONMENT = "SURFACE"         # "*" matches any value
//! NumberOfRobots = 1
//!
//! [[slot]]                        # the task location goes to this parameter
//! fill = "task_location"          # task_location | deployment | waypoints | task_area | target
//! state = "Approach"              # or transition = 2 (its place, from 1, in the FSA's list)
//! param = "Goal_Location"
//!
//! [mission]                       # an armada mission (robot FSAs and sub-FSAs)
//! name = "intercept-surface"
//! ```

use crate::features;
use crate::time::Timestamp;
use armada_mission::ParseError;
use armada_mission::catalogue::{ParamType, catalogue};
use armada_mission::fsa::{Fsa, MISSION_VERSION, Mission, Params};
use armada_mission::suggest::did_you_mean;
use armada_mission::validate::{Diagnostic, Place, PlacePart, Severity, validate_mission};
use armada_mission::value::fmt_number;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::fmt;

/// The version of the case document this build reads and writes.
pub const CASE_VERSION: u32 = 1;

/// How much the operator's rating moves a case's score: a case rated all bad scores
/// `1 - RATING_WEIGHT` of its similarity, one rated all good its whole similarity.
pub const RATING_WEIGHT: f64 = 0.2;

/// What a case is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CaseKind {
    /// The FSA for one task of a pre-mission plan (intercept, track, EOD ...).
    Task,
    /// The runtime-CNP bidder FSA: waits for auctions, bids, runs what it wins.
    RuntimeBidder,
    /// The runtime-CNP leader FSA of a mission type: watches and injects tasks.
    RuntimeLeader,
}

impl CaseKind {
    /// All kinds, in order.
    pub const ALL: [CaseKind; 3] = [CaseKind::Task, CaseKind::RuntimeBidder, CaseKind::RuntimeLeader];

    /// The name files and the command line use: `task`, `runtime-bidder`, `runtime-leader`.
    pub fn name(self) -> &'static str {
        match self {
            CaseKind::Task => "task",
            CaseKind::RuntimeBidder => "runtime-bidder",
            CaseKind::RuntimeLeader => "runtime-leader",
        }
    }

    /// The kind of a name (`bidder` and `leader` are accepted for the runtime kinds).
    pub fn from_name(name: &str) -> Option<CaseKind> {
        match name {
            "task" => Some(CaseKind::Task),
            "runtime-bidder" | "bidder" => Some(CaseKind::RuntimeBidder),
            "runtime-leader" | "leader" => Some(CaseKind::RuntimeLeader),
            _ => None,
        }
    }
}

impl fmt::Display for CaseKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The value of an index feature.
#[derive(Debug, Clone, PartialEq)]
pub enum IndexValue {
    /// Matches any value (written `"*"`).
    Any,
    /// A symbol: an option, a task type, a mission type. Compared for equality.
    Symbol(String),
    /// A number. Compared by distance.
    Number(f64),
}

impl IndexValue {
    /// A symbol value (compared for equality, case and all).
    pub fn symbol(s: impl Into<String>) -> IndexValue {
        IndexValue::Symbol(s.into())
    }

    /// Reads a value written on a command line or in a `.cbl` file: `*` is any, a number is a
    /// number, anything else a symbol.
    pub fn parse(text: &str) -> IndexValue {
        let t = text.trim();
        if t == "*" {
            return IndexValue::Any;
        }
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() => IndexValue::Number(x),
            _ => IndexValue::Symbol(t.to_string()),
        }
    }

    /// The symbol, if it is one.
    pub fn as_symbol(&self) -> Option<&str> {
        match self {
            IndexValue::Symbol(s) => Some(s),
            _ => None,
        }
    }
}

impl fmt::Display for IndexValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IndexValue::Any => f.write_str("*"),
            IndexValue::Symbol(s) => f.write_str(s),
            IndexValue::Number(x) => f.write_str(&fmt_number(*x)),
        }
    }
}

impl Serialize for IndexValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            IndexValue::Any => s.serialize_str("*"),
            IndexValue::Symbol(v) => s.serialize_str(v),
            IndexValue::Number(x) if x.fract() == 0.0 && x.abs() < 1e15 => s.serialize_i64(*x as i64),
            IndexValue::Number(x) => s.serialize_f64(*x),
        }
    }
}

impl<'de> Deserialize<'de> for IndexValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = IndexValue;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a symbol (text), a number, true or false, or \"*\" for any value")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<IndexValue, E> {
                Ok(if v == "*" { IndexValue::Any } else { IndexValue::Symbol(v.to_string()) })
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<IndexValue, E> {
                // The vocabulary's sensor toggles are True/False options.
                Ok(IndexValue::Symbol(if v { "True" } else { "False" }.to_string()))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<IndexValue, E> {
                Ok(IndexValue::Number(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<IndexValue, E> {
                Ok(IndexValue::Number(v as f64))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<IndexValue, E> {
                Ok(IndexValue::Number(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// The operator's feedback on a case: how often it was marked good and bad.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rating {
    /// Times marked good.
    pub good: u32,
    /// Times marked bad.
    pub bad: u32,
}

impl Rating {
    /// The rating from 0 (all bad) to 1 (all good); an unrated case is 0.5. It is the
    /// Laplace estimate `(good + 1) / (good + bad + 2)`, so one vote moves a new case a little
    /// and many votes move it far.
    pub fn value(self) -> f64 {
        (f64::from(self.good) + 1.0) / (f64::from(self.good) + f64::from(self.bad) + 2.0)
    }

    /// The factor the rating puts on a case's similarity: from `1 - RATING_WEIGHT` to 1.
    pub fn factor(self) -> f64 {
        1.0 - RATING_WEIGHT + RATING_WEIGHT * self.value()
    }

    /// The rating after one more verdict.
    pub fn with(self, verdict: Verdict) -> Rating {
        match verdict {
            Verdict::Good => Rating { good: self.good.saturating_add(1), bad: self.bad },
            Verdict::Bad => Rating { good: self.good, bad: self.bad.saturating_add(1) },
        }
    }
}

impl fmt::Display for Rating {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.2} ({} good, {} bad)", self.value(), self.good, self.bad)
    }
}

/// The operator's verdict on a retrieved case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// It served well.
    Good,
    /// It did not.
    Bad,
}

impl Verdict {
    /// `good` or `bad`.
    pub fn from_name(name: &str) -> Option<Verdict> {
        match name {
            "good" => Some(Verdict::Good),
            "bad" => Some(Verdict::Bad),
            _ => None,
        }
    }
}

/// What adaptation puts into a slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlotKind {
    /// The task's map location (a point parameter: GoTo's or AtGoal's Goal_Location, a
    /// Loiter's Center).
    TaskLocation,
    /// The robot's deployment point (a point parameter).
    Deployment,
    /// The task's via points (a points parameter: Waypoints).
    Waypoints,
    /// An area (a points parameter: Survey's Area), moved to be centred on the task location.
    TaskArea,
    /// The object class the task is about (an objects parameter: Objects, Targets, Object).
    Target,
}

impl SlotKind {
    /// The name files use.
    pub fn name(self) -> &'static str {
        match self {
            SlotKind::TaskLocation => "task_location",
            SlotKind::Deployment => "deployment",
            SlotKind::Waypoints => "waypoints",
            SlotKind::TaskArea => "task_area",
            SlotKind::Target => "target",
        }
    }

    fn fits(self, ty: &ParamType) -> bool {
        matches!(
            (self, ty),
            (SlotKind::TaskLocation | SlotKind::Deployment, ParamType::Point)
                | (SlotKind::Waypoints | SlotKind::TaskArea, ParamType::Points)
                | (SlotKind::Target, ParamType::Objects)
        )
    }

    fn expects(self) -> &'static str {
        match self {
            SlotKind::TaskLocation | SlotKind::Deployment => "a point parameter",
            SlotKind::Waypoints | SlotKind::TaskArea => "a points parameter",
            SlotKind::Target => "an objects parameter",
        }
    }
}

/// A parameter of the template that adaptation fills in.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Slot {
    /// What adaptation puts there.
    pub fill: SlotKind,
    /// The robot whose FSA holds it (default: the first robot's), unless `sub_fsa` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The sub-FSA that holds it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sub_fsa: Option<String>,
    /// The state whose behaviour takes the parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<String>,
    /// The transition whose trigger takes it: its place in the FSA's list, from 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transition: Option<usize>,
    /// The parameter's name.
    pub param: String,
}

/// Which FSA of a mission.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FsaRef {
    /// The FSA of the robot at this position of the mission's list.
    Robot(usize),
    /// The sub-FSA of this name.
    Sub(String),
}

/// An element of an FSA that takes parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementRef {
    /// The state at this position of the FSA's list.
    State(usize),
    /// The transition at this position of the FSA's list.
    Transition(usize),
}

/// Where a slot is in a mission: the FSA that holds it and the element whose parameter it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlotPlace {
    /// The robot FSA or sub-FSA.
    pub fsa: FsaRef,
    /// The state or transition of that FSA.
    pub element: ElementRef,
}

/// Why a slot names nothing a mission can fill: what it names that is missing or wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SlotError {
    /// Both `robot` and `sub_fsa` are given.
    #[error("names both a robot and a sub-FSA; give one")]
    RobotAndSubFsa,
    /// The sub-FSA named is not in the mission.
    #[error("names the sub-FSA \"{name}\", which the mission does not define{suggestion}")]
    NoSuchSubFsa {
        /// The sub-FSA named.
        name: String,
        /// `; did you mean "X"?`, or empty when no name is close.
        suggestion: String,
    },
    /// The robot named is not in the mission.
    #[error("names the robot \"{robot}\", which the mission does not have{suggestion}")]
    NoSuchRobot {
        /// The robot id as the slot gives it.
        robot: String,
        /// `; did you mean "X"?`, or empty when no id is close.
        suggestion: String,
    },
    /// Neither FSA is named and the mission has no robot whose FSA is the default.
    #[error("names no sub-FSA, and the mission has no robot")]
    NoRobot,
    /// Both `state` and `transition` are given.
    #[error("names both a state and a transition; give one")]
    StateAndTransition,
    /// Neither `state` nor `transition` is given.
    #[error("names neither a state nor a transition")]
    NoElement,
    /// The state named is not in the FSA.
    #[error("names the state \"{state}\", which the FSA does not have{suggestion}")]
    NoSuchState {
        /// The state id as the slot gives it.
        state: String,
        /// `; did you mean "X"?`, or empty when no id is close.
        suggestion: String,
    },
    /// The transition number is 0 or past the FSA's last transition.
    #[error("names transition {number}, but the FSA's transitions are numbered 1 to {count}")]
    NoSuchTransition {
        /// The number given (from 1).
        number: usize,
        /// How many transitions the FSA has.
        count: usize,
    },
    /// The element's primitive takes no parameter of that name.
    #[error("names the parameter \"{param}\", which {element} does not take")]
    UnknownParam {
        /// The parameter's name as the slot gives it.
        param: String,
        /// The element in words: `the state "Go" (GoTo)` or `transition 2 ("Go" -AtGoal-> "Done")`.
        element: String,
    },
    /// The parameter's type cannot hold what the slot puts there.
    #[error("a {} slot needs {}, found \"{param}\", a {found} parameter", .fill.name(), .fill.expects())]
    WrongType {
        /// The slot's kind.
        fill: SlotKind,
        /// The parameter's name as the slot gives it.
        param: String,
        /// The parameter's type, by the catalogue's name (`number`, `point` ...).
        found: String,
    },
    /// The template leaves the parameter out, so it has no example value.
    #[error("the parameter \"{param}\" of {element} must be given in the template, with an example value")]
    NoExample {
        /// The parameter's name as the slot gives it.
        param: String,
        /// The element in words, as for [`SlotError::UnknownParam`].
        element: String,
    },
}

impl Slot {
    /// Finds the FSA and element the slot names in a mission, or says what is missing.
    pub fn resolve(&self, mission: &Mission) -> Result<SlotPlace, SlotError> {
        let (fsa_ref, fsa) = self.resolve_fsa(mission)?;
        let element = self.resolve_element(fsa)?;
        let (prim, params) = element_params(fsa, element);
        match prim.and_then(|p| p.param(&self.param)) {
            None => Err(SlotError::UnknownParam {
                param: self.param.clone(),
                element: element_name(fsa, element),
            }),
            Some(spec) if !self.fill.fits(&spec.ty) => Err(SlotError::WrongType {
                fill: self.fill,
                param: self.param.clone(),
                found: spec.ty.name().to_string(),
            }),
            Some(_) if !params.contains_key(&self.param) => {
                Err(SlotError::NoExample { param: self.param.clone(), element: element_name(fsa, element) })
            }
            Some(_) => Ok(SlotPlace { fsa: fsa_ref, element }),
        }
    }

    /// The FSA the slot names: its sub-FSA, its robot's, or the first robot's.
    fn resolve_fsa<'m>(&self, mission: &'m Mission) -> Result<(FsaRef, &'m Fsa), SlotError> {
        match (&self.sub_fsa, &self.robot) {
            (Some(_), Some(_)) => Err(SlotError::RobotAndSubFsa),
            (Some(name), None) => match mission.sub_fsas.get(name) {
                Some(f) => Ok((FsaRef::Sub(name.clone()), f)),
                None => Err(SlotError::NoSuchSubFsa {
                    name: name.clone(),
                    suggestion: did_you_mean(name, mission.sub_fsas.keys().map(String::as_str)),
                }),
            },
            (None, Some(id)) => match mission.robots.iter().position(|r| &r.id == id) {
                Some(i) => Ok((FsaRef::Robot(i), &mission.robots[i].fsa)),
                None => Err(SlotError::NoSuchRobot {
                    robot: id.clone(),
                    suggestion: did_you_mean(id, mission.robots.iter().map(|r| r.id.as_str())),
                }),
            },
            (None, None) => match mission.robots.first() {
                Some(r) => Ok((FsaRef::Robot(0), &r.fsa)),
                None => Err(SlotError::NoRobot),
            },
        }
    }

    /// The state or transition of `fsa` the slot names.
    fn resolve_element(&self, fsa: &Fsa) -> Result<ElementRef, SlotError> {
        match (&self.state, self.transition) {
            (Some(_), Some(_)) => Err(SlotError::StateAndTransition),
            (None, None) => Err(SlotError::NoElement),
            (Some(id), None) => match fsa.states.iter().position(|s| &s.id == id) {
                Some(i) => Ok(ElementRef::State(i)),
                None => Err(SlotError::NoSuchState {
                    state: id.clone(),
                    suggestion: did_you_mean(id, fsa.states.iter().map(|s| s.id.as_str())),
                }),
            },
            (None, Some(n)) if n == 0 || n > fsa.transitions.len() => {
                Err(SlotError::NoSuchTransition { number: n, count: fsa.transitions.len() })
            }
            (None, Some(n)) => Ok(ElementRef::Transition(n - 1)),
        }
    }
}

fn element_params(fsa: &Fsa, element: ElementRef) -> (Option<&'static armada_mission::Primitive>, &Params) {
    let cat = catalogue();
    match element {
        ElementRef::State(i) => (cat.behavior(&fsa.states[i].behavior), &fsa.states[i].params),
        ElementRef::Transition(i) => (cat.trigger(&fsa.transitions[i].trigger), &fsa.transitions[i].params),
    }
}

fn element_name(fsa: &Fsa, element: ElementRef) -> String {
    match element {
        ElementRef::State(i) => format!("the state \"{}\" ({})", fsa.states[i].id, fsa.states[i].behavior),
        ElementRef::Transition(i) => {
            let t = &fsa.transitions[i];
            format!("transition {} (\"{}\" -{}-> \"{}\")", i + 1, t.from, t.trigger, t.to)
        }
    }
}

/// A case of the library.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Unique in the library: letters, digits, `.`, `_` and `-`, starting with a letter or
    /// digit, at most 64 characters.
    pub id: String,
    /// What it does, in a line.
    pub name: String,
    /// What it is for: a task, or the runtime bidder or leader role.
    pub kind: CaseKind,
    /// The features it is found by.
    pub index: BTreeMap<String, IndexValue>,
    /// Weights of features for this case, where they differ from
    /// [`features::default_weight`]; each from 0 to 1.
    pub weights: BTreeMap<String, f64>,
    /// The parameters adaptation fills in.
    pub slots: Vec<Slot>,
    /// The mission template: robot FSAs (ids are examples, replaced by the robots adapted for), sub-FSAs
    /// and globals, with an example value in every slot.
    pub mission: Mission,
    /// Who made it (a person, `armada`, or the program that saved it: `armada serve`).
    pub author: String,
    /// Anything the author wants a user to know.
    pub notes: String,
    /// The operator's good and bad verdicts, which move its score.
    pub rating: Rating,
    /// When it entered the library.
    pub created: Timestamp,
    /// When it last changed (its rating included).
    pub updated: Timestamp,
}

/// The case document's shape.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseDoc {
    #[serde(default = "case_doc_kind")]
    kind: String,
    #[serde(default = "case_doc_version")]
    version: u32,
    id: String,
    name: String,
    case_kind: CaseKind,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    author: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    notes: String,
    #[serde(default)]
    good: u32,
    #[serde(default)]
    bad: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    created: Option<Timestamp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    updated: Option<Timestamp>,
    #[serde(default)]
    index: BTreeMap<String, IndexValue>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    weights: BTreeMap<String, f64>,
    #[serde(default, rename = "slot", skip_serializing_if = "Vec::is_empty")]
    slots: Vec<Slot>,
    mission: Mission,
}

fn case_doc_kind() -> String {
    "case".to_string()
}

fn case_doc_version() -> u32 {
    CASE_VERSION
}

impl Case {
    /// Reads a case from its TOML document. Checks the shape only; [`Case::validate`] checks
    /// the meaning. Times the file does not give are `now`.
    pub fn from_toml(text: &str, now: Timestamp) -> Result<Case, ParseError> {
        let doc: CaseDoc = toml::from_str(text).map_err(|e| ParseError::from_toml(text, &e))?;
        Case::from_doc(doc, now)
    }

    /// Reads a case from its JSON document.
    pub fn from_json(text: &str, now: Timestamp) -> Result<Case, ParseError> {
        let doc: CaseDoc = serde_json::from_str(text).map_err(|e| ParseError::from_json(&e))?;
        Case::from_doc(doc, now)
    }

    fn from_doc(doc: CaseDoc, now: Timestamp) -> Result<Case, ParseError> {
        if doc.kind != "case" {
            return Err(ParseError::new(
                1,
                1,
                format!("expected kind = \"case\", found kind = {:?}", doc.kind),
            ));
        }
        if doc.version != CASE_VERSION {
            return Err(ParseError::new(
                1,
                1,
                format!(
                    "this armada reads case documents of version {CASE_VERSION}, found version {}",
                    doc.version
                ),
            ));
        }
        if doc.mission.kind != "mission" || doc.mission.version != MISSION_VERSION {
            return Err(ParseError::new(
                1,
                1,
                format!(
                    "expected the case's [mission] to be a mission document of version {MISSION_VERSION}, found kind {:?} version {}",
                    doc.mission.kind, doc.mission.version
                ),
            ));
        }
        let created = doc.created.unwrap_or(now);
        Ok(Case {
            id: doc.id,
            name: doc.name,
            kind: doc.case_kind,
            index: doc.index,
            weights: doc.weights,
            slots: doc.slots,
            mission: doc.mission,
            author: doc.author,
            notes: doc.notes,
            rating: Rating { good: doc.good, bad: doc.bad },
            created,
            updated: doc.updated.unwrap_or(created),
        })
    }

    fn to_doc(&self) -> CaseDoc {
        CaseDoc {
            kind: case_doc_kind(),
            version: CASE_VERSION,
            id: self.id.clone(),
            name: self.name.clone(),
            case_kind: self.kind,
            author: self.author.clone(),
            notes: self.notes.clone(),
            good: self.rating.good,
            bad: self.rating.bad,
            created: Some(self.created),
            updated: Some(self.updated),
            index: self.index.clone(),
            weights: self.weights.clone(),
            slots: self.slots.clone(),
            mission: self.mission.clone(),
        }
    }

    /// The case as its TOML document.
    pub fn to_toml(&self) -> String {
        // A case holds strings, numbers, booleans, lists and string-keyed maps only, all of
        // which TOML holds; serialisation cannot fail.
        #[allow(clippy::expect_used)]
        toml::to_string(&self.to_doc()).expect("a case is always representable in TOML")
    }

    /// The case as pretty JSON, the same shape as the TOML document.
    pub fn to_json(&self) -> String {
        // As for TOML; non-finite numbers (which validation refuses) become null.
        #[allow(clippy::expect_used)]
        serde_json::to_string_pretty(&self.to_doc()).expect("a case is always representable in JSON")
    }

    /// The case's JSON value.
    pub fn to_json_value(&self) -> serde_json::Value {
        serde_json::to_value(self.to_doc()).unwrap_or(serde_json::Value::Null)
    }

    /// The weight of a feature in this case.
    pub fn weight(&self, feature: &str) -> f64 {
        self.weights.get(feature).copied().unwrap_or_else(|| features::default_weight(feature))
    }

    /// The value that names what the case is for: its task type, or for a runtime case its
    /// mission type.
    pub fn key(&self) -> Option<&IndexValue> {
        match self.kind {
            CaseKind::Task => self.index.get(features::TASK),
            _ => self.index.get(features::MISSION).or_else(|| self.index.get(features::TASK)),
        }
    }

    /// Checks the case: its id and name, its index and weights, its slots, and its mission
    /// (every diagnostic of [`validate_mission`]). Every problem at once, each with its place.
    pub fn validate(&self) -> Vec<Diagnostic> {
        let mut out = Vec::new();
        let mut push = |severity: Severity, place: Place, message: String| {
            out.push(Diagnostic { severity, place, message });
        };
        let field = |name: &str| Place(vec![PlacePart::Field { name: name.to_string() }]);
        if let Err(e) = check_id(&self.id) {
            push(Severity::Error, field("id"), e.to_string());
        }
        if self.name.trim().is_empty() {
            push(Severity::Error, field("name"), "the case has no name".into());
        }
        for (name, value) in &self.index {
            let at = Place(vec![PlacePart::Feature { name: name.clone() }]);
            if name.trim().is_empty() {
                push(Severity::Error, at.clone(), "a feature has an empty name".into());
            }
            match value {
                IndexValue::Number(x) if !x.is_finite() => {
                    push(Severity::Error, at, "expected a finite number, found one that is not".into());
                }
                IndexValue::Symbol(s) => {
                    if let Some(options) = features::known_symbols(name) {
                        if !options.contains(&s.as_str()) {
                            push(
                                Severity::Warning,
                                at,
                                format!(
                                    "expected one of {}, found {s:?}{}",
                                    options.join(", "),
                                    did_you_mean(s, options.iter().copied())
                                ),
                            );
                        }
                    }
                }
                _ => {}
            }
        }
        for (name, w) in &self.weights {
            if !(w.is_finite() && (0.0..=1.0).contains(w)) {
                push(
                    Severity::Error,
                    Place(vec![PlacePart::Field { name: format!("weights.{name}") }]),
                    format!("expected a weight from 0 to 1, found {}", fmt_number(*w)),
                );
            }
        }
        match self.kind {
            CaseKind::Task if !self.index.contains_key(features::TASK) => push(
                Severity::Warning,
                field("index"),
                format!(
                    "a task case should name its task type (index {} = \"InterceptTask\" ...)",
                    features::TASK
                ),
            ),
            CaseKind::RuntimeLeader if !self.index.contains_key(features::MISSION) => push(
                Severity::Warning,
                field("index"),
                format!(
                    "a leader case should name its mission type (index {} = \"NMC\" ...)",
                    features::MISSION
                ),
            ),
            _ => {}
        }
        if let Some(IndexValue::Number(n)) = self.index.get(features::NUMBER_OF_ROBOTS) {
            let robots = self.mission.robots.len() as f64;
            if *n != robots && !self.mission.robots.is_empty() {
                push(
                    Severity::Warning,
                    Place(vec![PlacePart::Feature { name: features::NUMBER_OF_ROBOTS.into() }]),
                    format!(
                        "the index says {} robots, but the mission has {}",
                        fmt_number(*n),
                        self.mission.robots.len()
                    ),
                );
            }
        }
        for (i, slot) in self.slots.iter().enumerate() {
            if let Err(e) = slot.resolve(&self.mission) {
                push(Severity::Error, field(&format!("slot {}", i + 1)), e.to_string());
            }
        }
        out.extend(validate_mission(&self.mission).into_iter().map(|mut d| {
            d.place.0.insert(0, PlacePart::Field { name: "mission".into() });
            d
        }));
        out
    }
}

/// A case id that breaks the rule of [`check_id`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "expected an id of letters, digits, '.', '_' and '-' starting with a letter or digit, at most 64 characters, found {id:?}"
)]
pub struct IdError {
    /// The id as given.
    pub id: String,
}

/// Checks a case id: letters, digits, `.`, `_` and `-`, from a letter or digit, at most 64.
pub fn check_id(id: &str) -> Result<(), IdError> {
    let ok_first = id.chars().next().is_some_and(|c| c.is_ascii_alphanumeric());
    let ok_rest = id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
    if ok_first && ok_rest && id.len() <= 64 { Ok(()) } else { Err(IdError { id: id.to_string() }) }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"
kind = "case"
id = "goto-demo"
name = "Go to the task and stop"
case_kind = "task"

[index]
Task = "SteerpointTask"
ENVIRONMENT = "*"
NumberOfRobots = 1
EO_IR = true

[[slot]]
fill = "task_location"
state = "Go"
param = "Goal_Location"

[[slot]]
fill = "task_location"
transition = 2
param = "Goal_Location"

[mission]
name = "goto-demo"

[[mission.robot]]
id = "robot1"

[mission.robot.fsa]
start = "Start"

[[mission.robot.fsa.state]]
id = "Start"
behavior = "Stop"

[[mission.robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [100.0, 100.0] }

[[mission.robot.fsa.state]]
id = "Done"
behavior = "Stop"

[[mission.robot.fsa.transition]]
from = "Start"
to = "Go"
trigger = "Immediate"

[[mission.robot.fsa.transition]]
from = "Go"
to = "Done"
trigger = "AtGoal"
params = { Goal_Location = [100.0, 100.0] }
"#;

    #[test]
    fn a_case_reads_validates_and_round_trips() {
        let case = Case::from_toml(SAMPLE, Timestamp(100)).unwrap();
        assert_eq!(case.index["EO_IR"], IndexValue::symbol("True"));
        assert_eq!(case.index["ENVIRONMENT"], IndexValue::Any);
        assert_eq!(case.index["NumberOfRobots"], IndexValue::Number(1.0));
        assert_eq!(case.created, Timestamp(100));
        assert_eq!(case.validate(), vec![]);
        assert_eq!(Case::from_toml(&case.to_toml(), Timestamp(5)).unwrap(), case);
        assert_eq!(Case::from_json(&case.to_json(), Timestamp(5)).unwrap(), case);
    }

    #[test]
    fn bad_slots_and_weights_are_named() {
        let mut case = Case::from_toml(SAMPLE, Timestamp(0)).unwrap();
        case.slots[0].param = "Goal_Tolerance".into();
        case.slots[1].transition = Some(7);
        case.slots.push(Slot {
            fill: SlotKind::Target,
            robot: None,
            sub_fsa: None,
            state: Some("Og".into()),
            transition: None,
            param: "Objects".into(),
        });
        case.weights.insert("Task".into(), 1.5);
        case.index.insert("ENVIRONMENT".into(), IndexValue::symbol("SURFCE"));
        let msgs: Vec<String> = case.validate().iter().map(|d| d.to_string()).collect();
        assert_eq!(
            msgs,
            [
                "warning: feature \"ENVIRONMENT\": expected one of AIR, SURFACE, UNDERWATER, GROUND, found \"SURFCE\"; did you mean \"SURFACE\"?",
                "error: field \"weights.Task\": expected a weight from 0 to 1, found 1.5",
                "error: field \"slot 1\": a task_location slot needs a point parameter, found \"Goal_Tolerance\", a number parameter",
                "error: field \"slot 2\": names transition 7, but the FSA's transitions are numbered 1 to 2",
                "error: field \"slot 3\": names the state \"Og\", which the FSA does not have; did you mean \"Go\"?",
            ]
        );
    }

    #[test]
    fn unknown_fields_and_other_documents_are_refused() {
        let err = Case::from_toml(&SAMPLE.replace("case_kind", "case_knd"), Timestamp(0)).unwrap_err();
        assert!(err.message.contains("unknown field `case_knd`"), "{}", err.message);
        let err = Case::from_toml(&SAMPLE.replace("kind = \"case\"", "kind = \"mission\""), Timestamp(0))
            .unwrap_err();
        assert_eq!(err.message, "expected kind = \"case\", found kind = \"mission\"");
    }

    #[test]
    fn ratings_move_with_verdicts() {
        let r = Rating::default();
        assert_eq!(r.value(), 0.5);
        let good = r.with(Verdict::Good);
        assert!((good.value() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(good.with(Verdict::Bad).value(), 0.5);
        assert_eq!(r.factor(), 0.9);
        assert_eq!(good.to_string(), "0.67 (1 good, 0 bad)");
    }

    #[test]
    fn ids_are_checked() {
        assert!(check_id("intercept-surface.v2_1").is_ok());
        for bad in ["", "-x", "a b", "a/b", &"x".repeat(65)] {
            assert!(check_id(bad).is_err(), "{bad}");
        }
    }
}
