//! The catalogue of primitives: every behaviour and trigger a mission may use, with typed
//! parameters, and the global parameters of a mission.
//!
//! The catalogue is data (`data/primitives.toml`, compiled in); `armada primitives` prints it.
//! [`check_value`] says whether a value fits a parameter (the catalogue's own defaults are held
//! to it when it loads); validation checks missions against the catalogue with it, CDL import
//! uses the catalogue to type values, and the runtime implements what it lists.

use crate::suggest::{closest, suggestion};
use crate::value::{Value, fmt_number};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The type of a parameter, with the values it allows.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ParamType {
    /// A number within a range.
    Number {
        /// The smallest allowed value.
        min: f64,
        /// The largest allowed value.
        max: f64,
    },
    /// A whole number within a range.
    Integer {
        /// The smallest allowed value.
        min: i64,
        /// The largest allowed value.
        max: i64,
    },
    /// `true` or `false`.
    Bool,
    /// Any text, unchecked (a message to send, a task's name).
    Text,
    /// One of a fixed set of words.
    Choice {
        /// The words allowed, compared exactly (case included), in the data file's order.
        options: Vec<String>,
    },
    /// One or more object classes, written `Mines | Friendly_Robots` or as a list.
    Objects,
    /// A map location `[x, y]`.
    Point,
    /// A list of map locations.
    Points,
    /// A list of polygons, each a list of at least three map locations.
    Polygons,
    /// CNP task constraints: `NAME:TYPE:VALUE` items separated by commas.
    Constraints,
}

impl ParamType {
    /// Describes the values allowed, for messages: "a number in 0..=10", "one of A, B".
    pub fn expectation(&self, unit: Option<&str>) -> String {
        let unit = match unit {
            Some(u) if !matches!(u, "gain" | "fraction" | "map") => format!(" {u}"),
            _ => String::new(),
        };
        match self {
            ParamType::Number { min, max } => {
                format!("a number from {} to {}{unit}", fmt_number(*min), fmt_number(*max))
            }
            ParamType::Integer { min, max } => format!("a whole number from {min} to {max}"),
            ParamType::Bool => "true or false".to_string(),
            ParamType::Text => "text".to_string(),
            ParamType::Choice { options } => format!("one of {}", options.join(", ")),
            ParamType::Objects => {
                "object classes such as \"Mines\" or \"Mines | Friendly_Robots\"".to_string()
            }
            ParamType::Point => "a map point [x, y]".to_string(),
            ParamType::Points => "a list of map points [[x, y], ...]".to_string(),
            ParamType::Polygons => {
                "a list of polygons, each of at least three points [[[x, y], ...], ...]".to_string()
            }
            ParamType::Constraints => {
                "task constraints \"NAME:TYPE:VALUE,...\" (TYPE a digit 0-5)".to_string()
            }
        }
    }

    /// A short name of the type, for tables: `number`, `choice` ...
    pub fn name(&self) -> &'static str {
        match self {
            ParamType::Number { .. } => "number",
            ParamType::Integer { .. } => "integer",
            ParamType::Bool => "bool",
            ParamType::Text => "text",
            ParamType::Choice { .. } => "choice",
            ParamType::Objects => "objects",
            ParamType::Point => "point",
            ParamType::Points => "points",
            ParamType::Polygons => "polygons",
            ParamType::Constraints => "constraints",
        }
    }
}

/// One parameter of a primitive or global.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamSpec {
    /// The parameter's name as missions write it (MissionLab's `%name` without the `%`).
    pub name: String,
    /// Its type and allowed values.
    #[serde(flatten)]
    pub ty: ParamType,
    /// Its unit (`m`, `s`, `m/s`, `deg`, `gain`, `fraction`, `map` for map coordinates).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// The value used when a mission does not give one; none means it must be given.
    pub default: Option<Value>,
    /// What it means, in a line.
    pub description: String,
}

impl ParamSpec {
    /// Whether a mission must give this parameter.
    pub fn required(&self) -> bool {
        self.default.is_none()
    }
}

/// A value that does not fit its parameter's type: what the parameter takes and what was
/// there, with the likely intended word when the value is a near miss of one of its choices.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expected {expected}, found {found}{}", suggestion(.did_you_mean.as_deref()))]
pub struct ValueError {
    /// The values the parameter allows, as [`ParamType::expectation`] writes them.
    pub expected: String,
    /// The value given, described for a person: `text "high"`, `12`, `the item "X"` ...
    pub found: String,
    /// The choice a misspelt word most likely meant; none when no choice is close.
    pub did_you_mean: Option<String>,
}

/// Describes a found value for a message: `text "high"`, `12`, `a list [1, 2, 3]`.
fn found(v: &Value) -> String {
    match v {
        Value::Text(s) => format!("text {s:?}"),
        Value::List(_) => format!("a list {v}"),
        Value::Bool(b) => format!("{b}"),
        other => other.to_string(),
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn points_ok(v: &Value) -> bool {
    matches!(v, Value::List(items) if items.iter().all(|p| p.as_point().is_some()))
}

/// Checks one value against its parameter's type: `Err` says what was expected and found.
pub fn check_value(spec: &ParamSpec, value: &Value) -> Result<(), ValueError> {
    let refuse = |found: String| {
        Err(ValueError { expected: spec.ty.expectation(spec.unit.as_deref()), found, did_you_mean: None })
    };
    let mismatch = || refuse(found(value));
    if !value.is_finite() {
        return refuse("a number that is not finite".to_string());
    }
    match &spec.ty {
        ParamType::Number { min, max } => match value.as_f64() {
            Some(x) if x >= *min && x <= *max => Ok(()),
            Some(x) => refuse(fmt_number(x)),
            None => mismatch(),
        },
        ParamType::Integer { min, max } => match value {
            Value::Int(i) if i >= min && i <= max => Ok(()),
            Value::Float(f) if f.fract() == 0.0 && *f >= *min as f64 && *f <= *max as f64 => Ok(()),
            _ => mismatch(),
        },
        ParamType::Bool => match value {
            Value::Bool(_) => Ok(()),
            _ => mismatch(),
        },
        ParamType::Text => match value {
            Value::Text(_) => Ok(()),
            _ => mismatch(),
        },
        ParamType::Choice { options } => match value {
            Value::Text(s) if options.iter().any(|o| o == s) => Ok(()),
            Value::Text(s) => Err(ValueError {
                expected: spec.ty.expectation(spec.unit.as_deref()),
                found: format!("{s:?}"),
                did_you_mean: closest(s, options.iter().map(String::as_str)).map(str::to_string),
            }),
            _ => mismatch(),
        },
        ParamType::Objects => {
            let ok = match value {
                Value::Text(s) => s.split('|').all(|c| is_identifier(c.trim())),
                Value::List(items) => {
                    !items.is_empty() && items.iter().all(|i| matches!(i, Value::Text(s) if is_identifier(s)))
                }
                _ => false,
            };
            if ok { Ok(()) } else { mismatch() }
        }
        ParamType::Point => {
            if value.as_point().is_some() {
                Ok(())
            } else {
                mismatch()
            }
        }
        ParamType::Points => {
            if points_ok(value) {
                Ok(())
            } else {
                mismatch()
            }
        }
        ParamType::Polygons => match value {
            Value::List(polys)
                if polys.iter().all(|p| points_ok(p) && matches!(p, Value::List(pts) if pts.len() >= 3)) =>
            {
                Ok(())
            }
            _ => mismatch(),
        },
        ParamType::Constraints => match value {
            Value::Text(s) if s.is_empty() => Ok(()),
            Value::Text(s) => {
                for item in s.split(',') {
                    let parts: Vec<&str> = item.split(':').collect();
                    let ok = parts.len() == 3
                        && is_identifier(parts[0])
                        && matches!(parts[1], "0" | "1" | "2" | "3" | "4" | "5")
                        && !parts[2].is_empty();
                    if !ok {
                        return refuse(format!("the item {item:?}"));
                    }
                }
                Ok(())
            }
            _ => mismatch(),
        },
    }
}

/// Whether a primitive is a behaviour (a state) or a trigger (a transition).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PrimitiveKind {
    /// Runs while the robot is in the state.
    Behavior,
    /// Decides whether a transition fires.
    Trigger,
}

/// Where a primitive comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Origin {
    /// MissionLab's naval library, as its CDL files use it.
    #[default]
    MissionLab,
    /// armada's own addition.
    Armada,
}

/// A behaviour or trigger, as `data/primitives.toml` describes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Primitive {
    /// Its name as missions write it.
    pub name: String,
    /// Whether states run it or transitions fire on it.
    pub kind: PrimitiveKind,
    /// What it does, in a line.
    pub description: String,
    /// Whether MissionLab's missions use it or armada added it (`armada primitives` says).
    pub origin: Origin,
    /// A behaviour a state may end on: a state running it needs no way out.
    pub terminal: bool,
    /// A behaviour that runs a sub-FSA (a behavioural assemblage).
    pub assemblage: bool,
    /// Its parameters, in the order missions usually give them.
    pub params: Vec<ParamSpec>,
}

impl Primitive {
    /// The parameter of that name.
    pub fn param(&self, name: &str) -> Option<&ParamSpec> {
        self.params.iter().find(|p| p.name == name)
    }
}

/// Every primitive and global parameter armada knows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Catalogue {
    /// The behaviours, by name order of the data file.
    pub behaviors: Vec<Primitive>,
    /// The triggers, in the data file's order.
    pub triggers: Vec<Primitive>,
    /// The mission's global parameters.
    pub globals: Vec<ParamSpec>,
    /// The settings of the drive a robot's FSA is bound to.
    pub actuator: Vec<ParamSpec>,
}

impl Catalogue {
    /// The behaviour of that name.
    pub fn behavior(&self, name: &str) -> Option<&Primitive> {
        self.behaviors.iter().find(|p| p.name == name)
    }

    /// The trigger of that name.
    pub fn trigger(&self, name: &str) -> Option<&Primitive> {
        self.triggers.iter().find(|p| p.name == name)
    }

    /// The global parameter of that name.
    pub fn global(&self, name: &str) -> Option<&ParamSpec> {
        self.globals.iter().find(|p| p.name == name)
    }

    /// The actuator setting of that name.
    pub fn actuator_setting(&self, name: &str) -> Option<&ParamSpec> {
        self.actuator.iter().find(|p| p.name == name)
    }

    /// The primitive of that kind and name.
    pub fn primitive(&self, kind: PrimitiveKind, name: &str) -> Option<&Primitive> {
        match kind {
            PrimitiveKind::Behavior => self.behavior(name),
            PrimitiveKind::Trigger => self.trigger(name),
        }
    }

    /// The names of the primitives of a kind, in catalogue order.
    pub fn names(&self, kind: PrimitiveKind) -> impl Iterator<Item = &str> {
        let list = match kind {
            PrimitiveKind::Behavior => &self.behaviors,
            PrimitiveKind::Trigger => &self.triggers,
        };
        list.iter().map(|p| p.name.as_str())
    }
}

/// The built-in catalogue (`data/primitives.toml`), loaded once on first use.
pub fn catalogue() -> &'static Catalogue {
    static CATALOGUE: OnceLock<Catalogue> = OnceLock::new();
    CATALOGUE.get_or_init(|| {
        // The data file is compiled in and checked by the test `builtin_catalogue_loads`, so
        // this cannot fail in a built binary.
        #[allow(clippy::expect_used)]
        load(include_str!("../data/primitives.toml")).expect("built-in primitives.toml is valid")
    })
}

// --- The data file's shape -----------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCatalogue {
    param: BTreeMap<String, RawParam>,
    behavior: Vec<RawPrimitive>,
    trigger: Vec<RawPrimitive>,
    global: Vec<RawNamedParam>,
    actuator: Vec<RawNamedParam>,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct RawParam {
    #[serde(rename = "type")]
    ty: String,
    unit: Option<String>,
    min: Option<toml::Value>,
    max: Option<toml::Value>,
    options: Option<Vec<String>>,
    default: Option<Value>,
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNamedParam {
    name: String,
    #[serde(flatten)]
    param: RawParamFlat,
}

// `flatten` cannot be combined with `deny_unknown_fields` on the inner type; the outer one
// holds the check.
#[derive(Deserialize)]
struct RawParamFlat {
    #[serde(rename = "type")]
    ty: String,
    unit: Option<String>,
    min: Option<toml::Value>,
    max: Option<toml::Value>,
    options: Option<Vec<String>>,
    default: Option<Value>,
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPrimitive {
    name: String,
    description: String,
    #[serde(default)]
    origin: Origin,
    #[serde(default)]
    terminal: bool,
    #[serde(default)]
    assemblage: bool,
    params: Vec<String>,
    #[serde(default)]
    defaults: BTreeMap<String, Value>,
}

/// Why catalogue data cannot be loaded: a fault in `data/primitives.toml` (caught by its unit
/// test) or in a catalogue a test writes. Each names the primitive or parameter at fault: a
/// parameter by its `[param.NAME]` table's name, or a global's or actuator setting's `name`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CatalogueError {
    /// The text is not TOML of the catalogue's shape.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// Two behaviours, or two triggers, share a name.
    #[error("{primitive} is listed twice")]
    ListedTwice {
        /// The name given twice.
        primitive: String,
    },
    /// A primitive takes a parameter no `[param.NAME]` table defines.
    #[error("{primitive}: no param {param}")]
    UnknownParam {
        /// The primitive whose `params` list names it.
        primitive: String,
        /// The parameter's name as the list writes it.
        param: String,
    },
    /// A primitive's `defaults` gives a value for a parameter outside its `params` list.
    #[error("{primitive}: default for {param}, which it does not take")]
    DefaultNotTaken {
        /// The primitive whose `defaults` table holds it.
        primitive: String,
        /// The parameter it does not take.
        param: String,
    },
    /// One of a primitive's parameters is unsound (the source says how).
    #[error("{primitive}: {source}")]
    InPrimitive {
        /// The primitive taking the parameter.
        primitive: String,
        /// What is wrong with the parameter: one of the variants below.
        source: Box<CatalogueError>,
    },
    /// A number parameter's `min` or `max` is missing or not a number.
    #[error("{param}.{bound}: expected a number")]
    BoundNotNumber {
        /// The parameter, of type `number`: both bounds are needed.
        param: String,
        /// `min` or `max`.
        bound: &'static str,
    },
    /// An integer parameter's `min` or `max` is missing or not a whole number.
    #[error("{param}.{bound}: expected a whole number")]
    BoundNotWhole {
        /// The parameter, of type `integer`: both bounds are needed.
        param: String,
        /// `min` or `max`.
        bound: &'static str,
    },
    /// A choice parameter lists no `options`.
    #[error("{param}: a choice needs options")]
    ChoiceWithoutOptions {
        /// The parameter, of type `choice`.
        param: String,
    },
    /// A parameter's `type` is none of the [`ParamType`] names.
    #[error("{param}: unknown type {ty}")]
    UnknownType {
        /// The parameter whose table gives the type.
        param: String,
        /// Its `type` as written.
        ty: String,
    },
    /// A parameter's default does not fit its own type.
    #[error("{param}: default {default}: {source}")]
    BadDefault {
        /// The parameter whose default it is (the primitive's own override included).
        param: String,
        /// The default as the data writes it.
        default: Value,
        /// How it misses the type.
        source: Box<ValueError>,
    },
}

/// A `min` or `max` bound of a number parameter.
fn number(v: &Option<toml::Value>, param: &str, bound: &'static str) -> Result<f64, CatalogueError> {
    match v {
        Some(toml::Value::Float(f)) => Ok(*f),
        Some(toml::Value::Integer(i)) => Ok(*i as f64),
        _ => Err(CatalogueError::BoundNotNumber { param: param.to_string(), bound }),
    }
}

/// A `min` or `max` bound of an integer parameter.
fn integer(v: &Option<toml::Value>, param: &str, bound: &'static str) -> Result<i64, CatalogueError> {
    match v {
        Some(toml::Value::Integer(i)) => Ok(*i),
        _ => Err(CatalogueError::BoundNotWhole { param: param.to_string(), bound }),
    }
}

fn resolve(name: &str, raw: RawParam) -> Result<ParamSpec, CatalogueError> {
    let ty = match raw.ty.as_str() {
        "number" => {
            ParamType::Number { min: number(&raw.min, name, "min")?, max: number(&raw.max, name, "max")? }
        }
        "integer" => {
            ParamType::Integer { min: integer(&raw.min, name, "min")?, max: integer(&raw.max, name, "max")? }
        }
        "bool" => ParamType::Bool,
        "text" => ParamType::Text,
        "choice" => ParamType::Choice {
            options: raw
                .options
                .clone()
                .ok_or_else(|| CatalogueError::ChoiceWithoutOptions { param: name.to_string() })?,
        },
        "objects" => ParamType::Objects,
        "point" => ParamType::Point,
        "points" => ParamType::Points,
        "polygons" => ParamType::Polygons,
        "constraints" => ParamType::Constraints,
        other => return Err(CatalogueError::UnknownType { param: name.to_string(), ty: other.to_string() }),
    };
    let spec = ParamSpec {
        name: name.to_string(),
        ty,
        unit: raw.unit,
        default: raw.default,
        description: raw.description,
    };
    if let Some(d) = &spec.default {
        if let Err(source) = check_value(&spec, d) {
            let source = Box::new(source);
            return Err(CatalogueError::BadDefault { param: name.to_string(), default: d.clone(), source });
        }
    }
    Ok(spec)
}

fn flat(raw: RawParamFlat) -> RawParam {
    RawParam {
        ty: raw.ty,
        unit: raw.unit,
        min: raw.min,
        max: raw.max,
        options: raw.options,
        default: raw.default,
        description: raw.description,
    }
}

/// Loads a catalogue from its TOML data, checking that every reference and default is sound.
pub fn load(text: &str) -> Result<Catalogue, CatalogueError> {
    let raw: RawCatalogue = toml::from_str(text)?;
    let primitives = |list: Vec<RawPrimitive>, kind: PrimitiveKind| {
        let mut out: Vec<Primitive> = Vec::new();
        for p in list {
            if out.iter().any(|q| q.name == p.name) {
                return Err(CatalogueError::ListedTwice { primitive: p.name });
            }
            let mut params = Vec::new();
            for pname in &p.params {
                let mut rp = raw.param.get(pname).cloned().ok_or_else(|| CatalogueError::UnknownParam {
                    primitive: p.name.clone(),
                    param: pname.clone(),
                })?;
                if let Some(d) = p.defaults.get(pname) {
                    rp.default = Some(d.clone());
                }
                params.push(resolve(pname, rp).map_err(|e| CatalogueError::InPrimitive {
                    primitive: p.name.clone(),
                    source: Box::new(e),
                })?);
            }
            if let Some(extra) = p.defaults.keys().find(|k| !p.params.contains(k)) {
                return Err(CatalogueError::DefaultNotTaken {
                    primitive: p.name.clone(),
                    param: extra.clone(),
                });
            }
            out.push(Primitive {
                name: p.name,
                kind,
                description: p.description,
                origin: p.origin,
                terminal: p.terminal,
                assemblage: p.assemblage,
                params,
            });
        }
        Ok(out)
    };
    let behaviors = primitives(raw.behavior, PrimitiveKind::Behavior)?;
    let triggers = primitives(raw.trigger, PrimitiveKind::Trigger)?;
    let named = |list: Vec<RawNamedParam>| {
        list.into_iter().map(|g| resolve(&g.name, flat(g.param))).collect::<Result<Vec<_>, _>>()
    };
    Ok(Catalogue { behaviors, triggers, globals: named(raw.global)?, actuator: named(raw.actuator)? })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_catalogue_loads() {
        let text = include_str!("../data/primitives.toml");
        load(text).unwrap();
    }

    /// Every behaviour and trigger that ../shared/missionlab/README.md names is in the catalogue.
    #[test]
    fn catalogue_has_every_missionlab_primitive() {
        let c = catalogue();
        let behaviours = "GoTo, MoveForward, MoveAhead, MoveAway, MoveToward, Follow, StayWith, \
            Intercept, DropObject, PickUp, PutInEOD, Alert, Notify, NotifyRobots, Stop, Telop, \
            Terminate, TerminateMission, Wander, Localize, LookFor, TestObject, AboutFace, \
            StartSubMission, Run_EODTask, Run_InspectTask, Run_InterceptTask, Run_ObserveTask, \
            Run_TrackTask, CNP_ExecuteWonTask, CNP_BidOnTask, CNP_InjectTask";
        for name in behaviours.split(", ") {
            assert!(c.behavior(name.trim()).is_some(), "behaviour {name} missing");
        }
        let triggers = "Immediate, AtGoal, Detect, NotDetected, Near, AwayFrom, Wait, \
            MessageSent, Alerted, Notified, TaskExited, TestPositive, TestNegative, MovedDistance, \
            Never, Holding, NotHolding, TrackTarget, TargetUntrackable, SubMissionReady, \
            NoProgress, CNP_AuctionReady, CNP_IsAuctionEnded, CNP_IsAuctionFailed, CNP_WonTask, \
            CNP_WonTaskIs, CNP_LostTask, CNP_TaskChanged, CNP_TaskCompletionNotified, \
            CNP_TaskRenegingNotified";
        for name in triggers.split(", ") {
            assert!(c.trigger(name.trim()).is_some(), "trigger {name} missing");
        }
    }

    #[test]
    fn overridden_defaults_apply_to_one_primitive_only() {
        let c = catalogue();
        let intercept = c.behavior("Intercept").unwrap();
        assert_eq!(intercept.param("avoid_obstacle_gain").unwrap().default, Some(Value::Float(0.5)));
        let toward = c.behavior("MoveToward").unwrap();
        assert_eq!(toward.param("avoid_obstacle_gain").unwrap().default, Some(Value::Float(1.0)));
    }

    #[test]
    fn location_parameters_must_be_given() {
        let c = catalogue();
        assert!(c.behavior("GoTo").unwrap().param("Goal_Location").unwrap().required());
        assert!(!c.behavior("GoTo").unwrap().param("Goal_Tolerance").unwrap().required());
    }

    #[test]
    fn bad_catalogues_are_refused_with_the_reason() {
        let base = "trigger = []\nglobal = []\nactuator = []\n\
                    [param.x]\ntype = \"number\"\nmin = 0\nmax = 1\ndefault = 2\ndescription = \"\"\n\
                    [[behavior]]\nname = \"B\"\ndescription = \"\"\nparams = [\"x\"]\n";
        let err = load(base).unwrap_err().to_string();
        assert_eq!(err, "B: x: default 2: expected a number from 0 to 1, found 2");
        let missing = base.replace("params = [\"x\"]", "params = [\"y\"]");
        assert_eq!(load(&missing).unwrap_err().to_string(), "B: no param y");
    }

    #[test]
    fn values_are_checked_by_type() {
        let c = catalogue();
        let spec =
            |prim: &str, p: &str| c.behavior(prim).or(c.trigger(prim)).unwrap().param(p).unwrap().clone();
        let objects = spec("MoveAway", "Objects");
        assert!(check_value(&objects, &Value::Text("Mines | Friendly_Robots".into())).is_ok());
        assert!(check_value(&objects, &Value::Text("Mines, Robots".into())).is_err());
        let choice = spec("Alert", "sends_email");
        assert_eq!(
            check_value(&choice, &Value::Text("NO_Emial".into())).unwrap_err().to_string(),
            "expected one of NO_Email, Email, found \"NO_Emial\"; did you mean \"NO_Email\"?"
        );
        let constraints = spec("CNP_InjectTask", "task_constraints");
        assert!(
            check_value(&constraints, &Value::Text("ENVIRONMENT:0:SURFACE,TARGET_LOCATION_X:2:*".into()))
                .is_ok()
        );
        assert!(check_value(&constraints, &Value::Text("ENVIRONMENT=SURFACE".into())).is_err());
        let delay = spec("Wait", "Delay");
        assert!(check_value(&delay, &Value::Int(15)).is_ok());
        assert!(check_value(&delay, &Value::Float(f64::NAN)).is_err());
    }

    #[test]
    fn terminal_behaviours_are_the_stopping_ones() {
        let c = catalogue();
        let terminal: Vec<_> = c.behaviors.iter().filter(|b| b.terminal).map(|b| &b.name).collect();
        assert_eq!(terminal, ["Stop", "Terminate", "TerminateMission"]);
    }
}
