//! What is auctioned: a task as the Contract Net sees it, its hard constraints, and the reasons
//! a robot gives when it refuses one.
//!
//! A [`TaskSpec`] is made from a request's [`armada_mission::Task`] (its `task-constraints`
//! block gives the [`Requirements`]) or built directly (the runtime leader's injected tasks).
//! A [`Refusal`] names every hard constraint the robot fails, as a [`ConstraintSet`].

use crate::id::{AgentId, TaskId};
use armada_mission::{FeatureValue, Point, Sensor, Task, VehicleType};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Where a task is done (the ENVIRONMENT constraint).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Environment {
    /// In the air: needs a UAV.
    Air,
    /// On the water's surface: any vehicle but a UGV.
    Surface,
    /// Under water: needs a UUV.
    Underwater,
    /// On the ground: needs a UGV or a UAV.
    Ground,
}

impl Environment {
    /// All environments, in the vocabulary's option order.
    pub const ALL: [Environment; 4] =
        [Environment::Air, Environment::Surface, Environment::Underwater, Environment::Ground];

    /// The option label: `AIR` ...
    pub fn name(self) -> &'static str {
        match self {
            Environment::Air => "AIR",
            Environment::Surface => "SURFACE",
            Environment::Underwater => "UNDERWATER",
            Environment::Ground => "GROUND",
        }
    }

    /// The environment of an option label.
    pub fn from_name(name: &str) -> Option<Environment> {
        Environment::ALL.into_iter().find(|e| e.name() == name)
    }

    /// Whether a vehicle of this type can work here, as MissionLab's CNP matches them.
    pub fn admits(self, vehicle: VehicleType) -> bool {
        match self {
            Environment::Air => vehicle == VehicleType::Uav,
            Environment::Underwater => vehicle == VehicleType::Uuv,
            Environment::Surface => vehicle != VehicleType::Ugv,
            Environment::Ground => matches!(vehicle, VehicleType::Ugv | VehicleType::Uav),
        }
    }

    /// The vehicle types that can work here.
    pub fn vehicles(self) -> Vec<VehicleType> {
        VehicleType::ALL.into_iter().filter(|v| self.admits(*v)).collect()
    }
}

impl fmt::Display for Environment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of sensors, as bits (in the order of [`Sensor::ALL`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct SensorSet(u16);

impl SensorSet {
    /// The bits every valid set stays within.
    pub const MASK: u16 = (1 << Sensor::ALL.len()) - 1;

    /// The set of no sensor: a task that needs none, a robot that carries none.
    pub const EMPTY: SensorSet = SensorSet(0);

    fn bit(s: Sensor) -> u16 {
        let i = Sensor::ALL.iter().position(|x| *x == s).unwrap_or(0);
        1 << i
    }

    /// The set of these sensors.
    pub fn of(sensors: &[Sensor]) -> SensorSet {
        SensorSet(sensors.iter().fold(0, |acc, s| acc | SensorSet::bit(*s)))
    }

    /// The set of these bits, if they are all sensors.
    pub fn from_bits(bits: u16) -> Option<SensorSet> {
        (bits & !SensorSet::MASK == 0).then_some(SensorSet(bits))
    }

    /// The bits, bit `i` for `Sensor::ALL[i]`: the codec's encoding of the set.
    pub fn bits(self) -> u16 {
        self.0
    }

    /// Adds a sensor.
    pub fn insert(&mut self, s: Sensor) {
        self.0 |= SensorSet::bit(s);
    }

    /// Whether it holds that sensor.
    pub fn contains(self, s: Sensor) -> bool {
        self.0 & SensorSet::bit(s) != 0
    }

    /// Whether it holds no sensor.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    fn is_none(&self) -> bool {
        self.0 == 0
    }

    /// The sensors of `self` that `other` lacks.
    pub fn missing_from(self, other: SensorSet) -> SensorSet {
        SensorSet(self.0 & !other.0)
    }

    /// Both sets together.
    pub fn union(self, other: SensorSet) -> SensorSet {
        SensorSet(self.0 | other.0)
    }

    /// The sensors, in [`Sensor::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = Sensor> {
        Sensor::ALL.into_iter().filter(move |s| self.contains(*s))
    }
}

impl Serialize for SensorSet {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl<'de> Deserialize<'de> for SensorSet {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let list = Vec::<Sensor>::deserialize(d)?;
        Ok(SensorSet::of(&list))
    }
}

/// A task's hard constraints: what a robot must meet to bid at all.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Requirements {
    /// Where the task is done (ENVIRONMENT); none means anywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<Environment>,
    /// Whether it must be done unseen (MISSION_STEALTHINESS = STEALTHY).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stealthy: bool,
    /// The sensors it needs.
    #[serde(default, skip_serializing_if = "SensorSet::is_none")]
    pub sensors: SensorSet,
    /// When it happens, `[from, to]` in mission seconds (MISSION_OCCURANCE_TIME): the robot
    /// must be available for all of it and arrive before it ends.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<[f64; 2]>,
    /// The least top speed it needs, in map units per second.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_speed: Option<f64>,
    /// The range a robot must still have when it reaches the task, in map units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_range: Option<f64>,
}

impl Requirements {
    /// These requirements tightened by `more` (a renege's "constraints needed to continue"):
    /// an environment or window in `more` replaces this one, sensors and stealth add up, and
    /// the larger least speed and range hold.
    pub fn tightened(&self, more: &Requirements) -> Requirements {
        let max = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, None) => x,
            (None, y) => y,
        };
        Requirements {
            environment: more.environment.or(self.environment),
            stealthy: self.stealthy || more.stealthy,
            sensors: self.sensors.union(more.sensors),
            window: more.window.or(self.window),
            min_speed: max(self.min_speed, more.min_speed),
            min_range: max(self.min_range, more.min_range),
        }
    }

    /// Whether every number in them is sound (finite, not negative, a window in order).
    pub fn is_sound(&self) -> bool {
        let ok = |v: Option<f64>| v.is_none_or(|x| x.is_finite() && x >= 0.0);
        let window_ok = self.window.is_none_or(|[a, b]| a.is_finite() && b.is_finite() && a >= 0.0 && a <= b);
        ok(self.min_speed) && ok(self.min_range) && window_ok
    }

    /// The constraints stated, for messages: `ENVIRONMENT AIR, SONAR`.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(e) = self.environment {
            parts.push(format!("ENVIRONMENT {e}"));
        }
        if self.stealthy {
            parts.push("STEALTHY".to_string());
        }
        parts.extend(self.sensors.iter().map(|s| s.name().to_string()));
        if let Some([a, b]) = self.window {
            parts.push(format!("MISSION_OCCURANCE_TIME {a}-{b}"));
        }
        if let Some(s) = self.min_speed {
            parts.push(format!("speed at least {s}"));
        }
        if let Some(r) = self.min_range {
            parts.push(format!("range at least {r} left at the task"));
        }
        if parts.is_empty() { "no constraints".to_string() } else { parts.join(", ") }
    }
}

/// A task as the Contract Net auctions it: what the CFP describes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The request's task id (or the bid matrix's row); conversations and plans name it so.
    pub id: TaskId,
    /// Its type (`InterceptTask`).
    pub name: String,
    /// Where it is (for a moving target: where the target is when the CFP is sent); none
    /// means it has no place, and distance does not grade the bids.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub location: Option<Point>,
    /// A moving target's velocity in map units per second; bids then use the time to intercept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Point>,
    /// What a robot must meet to bid at all; a renege's needs tighten them for the next round.
    #[serde(default)]
    pub requirements: Requirements,
    /// Robots that may not take it (robots that reneged on it, or were lost doing it), in
    /// ascending order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub excluded: Vec<AgentId>,
}

impl TaskSpec {
    /// A task of that id and type with no place and no constraints.
    pub fn new(id: TaskId, name: impl Into<String>) -> TaskSpec {
        TaskSpec {
            id,
            name: name.into(),
            location: None,
            velocity: None,
            requirements: Requirements::default(),
            excluded: Vec::new(),
        }
    }

    /// The same task placed at `at`.
    pub fn at(mut self, at: Point) -> TaskSpec {
        self.location = Some(at);
        self
    }

    /// The same task with these requirements.
    pub fn requiring(mut self, r: Requirements) -> TaskSpec {
        self.requirements = r;
        self
    }

    /// Whether a robot is excluded.
    pub fn excludes(&self, agent: AgentId) -> bool {
        self.excluded.binary_search(&agent).is_ok()
    }

    /// Excludes a robot (keeping the list in order).
    pub fn exclude(&mut self, agent: AgentId) {
        if let Err(i) = self.excluded.binary_search(&agent) {
            self.excluded.insert(i, agent);
        }
    }

    /// Whether every number in it is sound and the exclusions are in strict order.
    pub fn is_sound(&self) -> bool {
        let finite = |p: Option<Point>| p.is_none_or(|[x, y]| x.is_finite() && y.is_finite());
        finite(self.location)
            && finite(self.velocity)
            && self.requirements.is_sound()
            && self.excluded.windows(2).all(|w| w[0] < w[1])
    }

    /// The CNP view of a request's task: its id, type, place and its `task-constraints`.
    /// Constraints armada's bids do not grade (names outside ENVIRONMENT,
    /// MISSION_STEALTHINESS, MISSION_OCCURANCE_TIME and the sensors) are left out; request
    /// validation warns about unknown ones.
    pub fn from_task(task: &Task) -> Result<TaskSpec, SpecError> {
        let mut r = Requirements::default();
        for c in task.constraints.iter().flatten() {
            let err = |message: String| SpecError {
                task: task.id,
                task_name: task.name.clone(),
                feature: c.name.clone(),
                message,
            };
            let toggle = |expected: &[&str]| -> Result<&str, SpecError> {
                match &c.value {
                    FeatureValue::Toggle { .. } => c
                        .value
                        .chosen()
                        .ok_or_else(|| err(format!("selects an option it does not have ({})", c.value))),
                    other => Err(err(format!(
                        "expected a toggle of {}, found a {} value",
                        expected.join(" or "),
                        other.option_type().name()
                    ))),
                }
            };
            match c.name.as_str() {
                "ENVIRONMENT" => {
                    let names: Vec<&str> = Environment::ALL.iter().map(|e| e.name()).collect();
                    let chosen = toggle(&names)?;
                    r.environment = Some(Environment::from_name(chosen).ok_or_else(|| {
                        err(format!("expected one of {}, found \"{chosen}\"", names.join(", ")))
                    })?);
                }
                "MISSION_STEALTHINESS" => match toggle(&["STEALTHY", "NOT_STEALTHY"])? {
                    "STEALTHY" => r.stealthy = true,
                    "NOT_STEALTHY" => {}
                    other => {
                        return Err(err(format!("expected STEALTHY or NOT_STEALTHY, found \"{other}\"")));
                    }
                },
                "MISSION_OCCURANCE_TIME" => {
                    let text = match &c.value {
                        FeatureValue::Strings { values, selected } => values.get(*selected).cloned(),
                        FeatureValue::Toggle { .. } => c.value.chosen().map(str::to_string),
                        _ => None,
                    };
                    let text =
                        text.ok_or_else(|| err("expected a time window \"FROM-TO\" in seconds".into()))?;
                    r.window = Some(parse_window(&text).ok_or_else(|| {
                        err(format!(
                            "expected a time window \"FROM-TO\" in seconds with FROM <= TO, found \"{text}\""
                        ))
                    })?);
                }
                name => {
                    if let Some(sensor) = Sensor::from_name(name) {
                        match toggle(&["True", "False"])? {
                            "True" => r.sensors.insert(sensor),
                            "False" => {}
                            other => return Err(err(format!("expected True or False, found \"{other}\""))),
                        }
                    }
                }
            }
        }
        let location = task.location.filter(|[x, y]| x.is_finite() && y.is_finite());
        Ok(TaskSpec {
            id: TaskId(task.id),
            name: task.name.clone(),
            location,
            velocity: None,
            requirements: r,
            excluded: Vec::new(),
        })
    }
}

/// `"100-250"` as `[100, 250]`.
fn parse_window(text: &str) -> Option<[f64; 2]> {
    let (a, b) = text.trim().split_once('-')?;
    let a: f64 = a.trim().parse().ok()?;
    let b: f64 = b.trim().parse().ok()?;
    (a.is_finite() && b.is_finite() && a >= 0.0 && a <= b).then_some([a, b])
}

/// A request's task cannot be auctioned as written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("task {task} (\"{task_name}\"): constraint {feature}: {message}")]
pub struct SpecError {
    /// The task's id in the request.
    pub task: u32,
    /// The task's type as the request names it (`InterceptTask`).
    pub task_name: String,
    /// The name of the `task-constraint` at fault (`ENVIRONMENT`, `SONAR` ...).
    pub feature: String,
    /// What was expected and what was found.
    pub message: String,
}

/// A reason a robot cannot bid on a task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Constraint {
    /// Its vehicle cannot work in the task's ENVIRONMENT.
    Environment,
    /// The task must be stealthy and the robot is not.
    Stealth,
    /// It lacks a required sensor.
    Sensor(Sensor),
    /// It is not available for the whole of the task's time window (MISSION_OCCURANCE_TIME).
    Availability,
    /// It cannot reach the task before its time window ends.
    Arrival,
    /// It has not the fuel to reach the task (with the range the task asks to be left).
    Range,
    /// It is slower than the task needs.
    Speed,
    /// It cannot catch the moving target.
    Intercept,
    /// It reneged on the task or was lost doing it.
    Excluded,
    /// It already holds as many tasks as it can (a robot holds one at a time).
    Busy,
    /// It declined: its own bid was 0 (a bid matrix's refusal, which gives no reason).
    Declined,
}

impl Constraint {
    fn index(self) -> u32 {
        match self {
            Constraint::Environment => 0,
            Constraint::Stealth => 1,
            Constraint::Sensor(s) => 2 + Sensor::ALL.iter().position(|x| *x == s).unwrap_or(0) as u32,
            Constraint::Availability => 11,
            Constraint::Arrival => 12,
            Constraint::Range => 13,
            Constraint::Speed => 14,
            Constraint::Intercept => 15,
            Constraint::Excluded => 16,
            Constraint::Busy => 17,
            Constraint::Declined => 18,
        }
    }

    fn from_index(i: u32) -> Option<Constraint> {
        Some(match i {
            0 => Constraint::Environment,
            1 => Constraint::Stealth,
            2..=10 => Constraint::Sensor(Sensor::ALL[(i - 2) as usize]),
            11 => Constraint::Availability,
            12 => Constraint::Arrival,
            13 => Constraint::Range,
            14 => Constraint::Speed,
            15 => Constraint::Intercept,
            16 => Constraint::Excluded,
            17 => Constraint::Busy,
            18 => Constraint::Declined,
            _ => return None,
        })
    }

    /// Whether it is one of the task's hard constraints (not the robot's standing: excluded
    /// busy or declined).
    pub fn is_task_constraint(self) -> bool {
        !matches!(self, Constraint::Excluded | Constraint::Busy | Constraint::Declined)
    }

    /// The constraint's name as the request writes it, or a phrase: `ENVIRONMENT`, `SONAR`,
    /// `MISSION_OCCURANCE_TIME` ...
    pub fn name(self) -> &'static str {
        match self {
            Constraint::Environment => "ENVIRONMENT",
            Constraint::Stealth => "MISSION_STEALTHINESS",
            Constraint::Sensor(s) => s.name(),
            Constraint::Availability | Constraint::Arrival => "MISSION_OCCURANCE_TIME",
            Constraint::Range => "range on fuel",
            Constraint::Speed => "speed",
            Constraint::Intercept => "intercept",
            Constraint::Excluded => "excluded",
            Constraint::Busy => "busy",
            Constraint::Declined => "declined",
        }
    }
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Constraint::Environment => "ENVIRONMENT (vehicle type)",
            Constraint::Stealth => "MISSION_STEALTHINESS (not stealthy)",
            Constraint::Sensor(s) => return write!(f, "{} (sensor missing)", s.name()),
            Constraint::Availability => "MISSION_OCCURANCE_TIME (not available then)",
            Constraint::Arrival => "MISSION_OCCURANCE_TIME (cannot arrive in time)",
            Constraint::Range => "range on fuel",
            Constraint::Speed => "speed",
            Constraint::Intercept => "intercept (cannot catch the target)",
            Constraint::Excluded => "excluded (reneged or lost)",
            Constraint::Busy => "busy (holds another task)",
            Constraint::Declined => "declined (bid 0)",
        })
    }
}

/// A set of [`Constraint`]s, as bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct ConstraintSet(u32);

impl ConstraintSet {
    /// The bits every valid set stays within.
    pub const MASK: u32 = (1 << 19) - 1;

    /// The set of no constraint (a refusal never carries it).
    pub const EMPTY: ConstraintSet = ConstraintSet(0);

    /// The set of one constraint.
    pub fn one(c: Constraint) -> ConstraintSet {
        ConstraintSet(1 << c.index())
    }

    /// The set of these bits, if they all name constraints.
    pub fn from_bits(bits: u32) -> Option<ConstraintSet> {
        (bits & !ConstraintSet::MASK == 0).then_some(ConstraintSet(bits))
    }

    /// The bits, one per [`Constraint`] in its fixed order: the codec's and JSON's encoding.
    pub fn bits(self) -> u32 {
        self.0
    }

    /// Adds a constraint.
    pub fn insert(&mut self, c: Constraint) {
        self.0 |= 1 << c.index();
    }

    /// Whether it holds that constraint.
    pub fn contains(self, c: Constraint) -> bool {
        self.0 & (1 << c.index()) != 0
    }

    /// Whether it is empty.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// How many constraints it holds.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// The constraints in both sets.
    pub fn intersection(self, other: ConstraintSet) -> ConstraintSet {
        ConstraintSet(self.0 & other.0)
    }

    /// The constraints in either set.
    pub fn union(self, other: ConstraintSet) -> ConstraintSet {
        ConstraintSet(self.0 | other.0)
    }

    /// The constraints, in a fixed order.
    pub fn iter(self) -> impl Iterator<Item = Constraint> {
        (0..19).filter(move |i| self.0 & (1 << i) != 0).filter_map(Constraint::from_index)
    }
}

impl fmt::Display for ConstraintSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.iter().map(|c| c.to_string()).collect();
        if parts.is_empty() { f.write_str("nothing") } else { f.write_str(&parts.join(", ")) }
    }
}

impl Serialize for ConstraintSet {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(self.0)
    }
}

impl<'de> Deserialize<'de> for ConstraintSet {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let bits = u32::deserialize(d)?;
        ConstraintSet::from_bits(bits).ok_or_else(|| serde::de::Error::custom("unknown constraint bits"))
    }
}

/// Why a robot refuses a CFP: every hard constraint it fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refusal {
    /// The constraints it fails; never empty.
    pub unmet: ConstraintSet,
}

impl Refusal {
    /// A refusal for one reason.
    pub fn because(c: Constraint) -> Refusal {
        Refusal { unmet: ConstraintSet::one(c) }
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "refuses: {}", self.unmet)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armada_mission::Feature;

    fn toggle(id: u32, name: &str, options: &[&str], selected: usize) -> Feature {
        Feature {
            id,
            name: name.into(),
            value: FeatureValue::Toggle {
                options: options.iter().map(|s| s.to_string()).collect(),
                selected,
            },
        }
    }

    fn task(constraints: Vec<Feature>) -> Task {
        Task {
            id: 2,
            name: "InterceptTask".into(),
            location: Some([410.88, 254.08]),
            geo: None,
            via: vec![],
            features: vec![],
            constraints: Some(constraints),
        }
    }

    #[test]
    fn environment_matches_vehicles_as_missionlab_does() {
        use VehicleType::*;
        assert_eq!(Environment::Air.vehicles(), vec![Uav]);
        assert_eq!(Environment::Underwater.vehicles(), vec![Uuv]);
        assert_eq!(Environment::Surface.vehicles(), vec![Uav, Usv, Uuv]);
        assert_eq!(Environment::Ground.vehicles(), vec![Uav, Ugv]);
    }

    #[test]
    fn fig8_constraints_become_requirements() {
        let t = task(vec![
            toggle(0, "ENVIRONMENT", &["AIR", "SURFACE", "UNDERWATER", "GROUND"], 0),
            toggle(1, "MISSION_STEALTHINESS", &["STEALTHY", "NOT_STEALTHY"], 1),
            toggle(3, "EO_IR", &["True", "False"], 0),
            toggle(7, "SONAR", &["True", "False"], 1),
            Feature {
                id: 2,
                name: "MISSION_OCCURANCE_TIME".into(),
                value: FeatureValue::Strings { values: vec!["10-300".into()], selected: 0 },
            },
        ]);
        let spec = TaskSpec::from_task(&t).unwrap();
        assert_eq!(spec.id, TaskId(2));
        assert_eq!(spec.location, Some([410.88, 254.08]));
        let r = spec.requirements;
        assert_eq!(r.environment, Some(Environment::Air));
        assert!(!r.stealthy);
        assert_eq!(r.sensors, SensorSet::of(&[Sensor::EoIr]));
        assert_eq!(r.window, Some([10.0, 300.0]));
    }

    #[test]
    fn a_bad_constraint_value_names_the_task_and_constraint() {
        let t = task(vec![toggle(0, "ENVIRONMENT", &["AIR", "SPACE"], 1)]);
        assert_eq!(
            TaskSpec::from_task(&t).unwrap_err().to_string(),
            "task 2 (\"InterceptTask\"): constraint ENVIRONMENT: expected one of AIR, SURFACE, UNDERWATER, GROUND, found \"SPACE\""
        );
        let t = task(vec![Feature {
            id: 2,
            name: "MISSION_OCCURANCE_TIME".into(),
            value: FeatureValue::Strings { values: vec!["300-10".into()], selected: 0 },
        }]);
        assert!(TaskSpec::from_task(&t).unwrap_err().to_string().contains("FROM <= TO, found \"300-10\""));
    }

    #[test]
    fn a_renege_tightens_the_requirements() {
        let base = Requirements {
            environment: Some(Environment::Surface),
            min_speed: Some(3.0),
            ..Default::default()
        };
        let more = Requirements {
            sensors: SensorSet::of(&[Sensor::Sonar]),
            min_speed: Some(2.0),
            min_range: Some(50.0),
            ..Default::default()
        };
        let t = base.tightened(&more);
        assert_eq!(t.environment, Some(Environment::Surface));
        assert_eq!(t.min_speed, Some(3.0));
        assert_eq!(t.min_range, Some(50.0));
        assert!(t.sensors.contains(Sensor::Sonar));
    }

    #[test]
    fn constraint_sets_round_trip_through_bits() {
        let mut s = ConstraintSet::EMPTY;
        for c in [Constraint::Busy, Constraint::Sensor(Sensor::Ais), Constraint::Environment] {
            s.insert(c);
        }
        assert_eq!(ConstraintSet::from_bits(s.bits()), Some(s));
        assert_eq!(
            s.iter().collect::<Vec<_>>(),
            vec![Constraint::Environment, Constraint::Sensor(Sensor::Ais), Constraint::Busy]
        );
        assert_eq!(ConstraintSet::from_bits(1 << 19), None);
    }
}
