//! The catalogue of primitives: every behaviour and trigger a mission may use, with typed
//! parameters, and the global parameters of a mission.
//!
//! The catalogue is data (`data/primitives.toml`, compiled in); `armada primitives` prints it.
//! Validation checks missions against it, CDL import uses it to type values, and the runtime
//! implements what it lists.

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
    /// Free text.
    Text,
    /// One of a fixed set of words.
    Choice {
        /// The words allowed.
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

/// A behaviour or trigger.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Primitive {
    /// Its name as missions write it.
    pub name: String,
    /// Behaviour or trigger.
    pub kind: PrimitiveKind,
    /// What it does, in a line.
    pub description: String,
    /// MissionLab's or armada's.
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
    /// The triggers.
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

/// The built-in catalogue.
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

fn number(v: &Option<toml::Value>, what: &str) -> Result<f64, String> {
    match v {
        Some(toml::Value::Float(f)) => Ok(*f),
        Some(toml::Value::Integer(i)) => Ok(*i as f64),
        _ => Err(format!("{what}: expected a number")),
    }
}

fn integer(v: &Option<toml::Value>, what: &str) -> Result<i64, String> {
    match v {
        Some(toml::Value::Integer(i)) => Ok(*i),
        _ => Err(format!("{what}: expected a whole number")),
    }
}

fn resolve(name: &str, raw: RawParam) -> Result<ParamSpec, String> {
    let ty = match raw.ty.as_str() {
        "number" => ParamType::Number {
            min: number(&raw.min, &format!("{name}.min"))?,
            max: number(&raw.max, &format!("{name}.max"))?,
        },
        "integer" => ParamType::Integer {
            min: integer(&raw.min, &format!("{name}.min"))?,
            max: integer(&raw.max, &format!("{name}.max"))?,
        },
        "bool" => ParamType::Bool,
        "text" => ParamType::Text,
        "choice" => ParamType::Choice {
            options: raw.options.clone().ok_or(format!("{name}: a choice needs options"))?,
        },
        "objects" => ParamType::Objects,
        "point" => ParamType::Point,
        "points" => ParamType::Points,
        "polygons" => ParamType::Polygons,
        "constraints" => ParamType::Constraints,
        other => return Err(format!("{name}: unknown type {other}")),
    };
    let spec = ParamSpec {
        name: name.to_string(),
        ty,
        unit: raw.unit,
        default: raw.default,
        description: raw.description,
    };
    if let Some(d) = &spec.default {
        if let Err(e) = crate::validate::check_value(&spec, d) {
            return Err(format!("{name}: default {d}: {e}"));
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
pub fn load(text: &str) -> Result<Catalogue, String> {
    let raw: RawCatalogue = toml::from_str(text).map_err(|e| e.to_string())?;
    let primitives = |list: Vec<RawPrimitive>, kind: PrimitiveKind| {
        let mut out: Vec<Primitive> = Vec::new();
        for p in list {
            if out.iter().any(|q| q.name == p.name) {
                return Err(format!("{} is listed twice", p.name));
            }
            let mut params = Vec::new();
            for pname in &p.params {
                let mut rp = raw.param.get(pname).cloned().ok_or(format!("{}: no param {pname}", p.name))?;
                if let Some(d) = p.defaults.get(pname) {
                    rp.default = Some(d.clone());
                }
                params.push(resolve(pname, rp).map_err(|e| format!("{}: {e}", p.name))?);
            }
            if let Some(extra) = p.defaults.keys().find(|k| !p.params.contains(k)) {
                return Err(format!("{}: default for {extra}, which it does not take", p.name));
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
        let err = load(base).unwrap_err();
        assert!(err.contains("B: x: default 2"), "{err}");
        let missing = base.replace("params = [\"x\"]", "params = [\"y\"]");
        assert!(load(&missing).unwrap_err().contains("no param y"));
    }

    #[test]
    fn terminal_behaviours_are_the_stopping_ones() {
        let c = catalogue();
        let terminal: Vec<_> = c.behaviors.iter().filter(|b| b.terminal).map(|b| &b.name).collect();
        assert_eq!(terminal, ["Stop", "Terminate", "TerminateMission"]);
    }
}
