//! The team: the robots available to a mission, their vehicles, sensors and state.
//!
//! The team file is TOML with one `[[robot]]` table per robot (its format is stable: tests
//! outside the project use it). Unknown fields are errors, so a typo cannot pass.

use crate::error::ParseError;
use crate::suggest::did_you_mean;
use crate::value::{Point, fmt_number};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fmt;
use toml::Spanned;

/// The kind of vehicle a robot is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum VehicleType {
    /// Unmanned aerial vehicle.
    #[serde(rename = "UAV")]
    Uav,
    /// Unmanned surface vehicle.
    #[serde(rename = "USV")]
    Usv,
    /// Unmanned underwater vehicle.
    #[serde(rename = "UUV")]
    Uuv,
    /// Unmanned ground vehicle.
    #[serde(rename = "UGV")]
    Ugv,
}

impl VehicleType {
    /// All vehicle types, in the order MissionLab lists them.
    pub const ALL: [VehicleType; 4] =
        [VehicleType::Uav, VehicleType::Usv, VehicleType::Uuv, VehicleType::Ugv];

    /// The name as files write it: `UAV` ...
    pub fn name(self) -> &'static str {
        match self {
            VehicleType::Uav => "UAV",
            VehicleType::Usv => "USV",
            VehicleType::Uuv => "UUV",
            VehicleType::Ugv => "UGV",
        }
    }

    /// The vehicle type of that name.
    pub fn from_name(name: &str) -> Option<VehicleType> {
        VehicleType::ALL.into_iter().find(|v| v.name() == name)
    }

    /// The speed a vehicle of this type has when the team file gives none, in map units per
    /// second (MissionLab's vehicle constants).
    pub fn default_max_speed(self) -> f64 {
        match self {
            VehicleType::Uuv => 2.5,
            VehicleType::Ugv => 10.0,
            VehicleType::Usv => 20.0,
            VehicleType::Uav => 20.0,
        }
    }

    /// How far a full tank takes a vehicle of this type, over 1000 (MissionLab's fuel
    /// efficiency: the range on a full tank is efficiency x 1000 map units).
    pub fn default_fuel_efficiency(self) -> f64 {
        match self {
            VehicleType::Uuv => 90.0,
            VehicleType::Ugv => 576.0,
            VehicleType::Usv => 1152.0,
            VehicleType::Uav => 144.0,
        }
    }
}

impl fmt::Display for VehicleType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A sensor a robot may carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Sensor {
    /// Electro-optical / infrared camera.
    #[serde(rename = "EO_IR")]
    EoIr,
    /// Electronic support measures (passive radio-emission detection).
    #[serde(rename = "EO_ESM")]
    EoEsm,
    /// Synthetic aperture radar.
    #[serde(rename = "SAR")]
    Sar,
    /// Magnetic anomaly detector.
    #[serde(rename = "MAD")]
    Mad,
    /// Sonar (finds mines and submerged objects).
    #[serde(rename = "SONAR")]
    Sonar,
    /// Radar (sees vessels on the surface).
    #[serde(rename = "RADAR")]
    Radar,
    /// A visible-light camera (sees mines, vessels and objects in daylight range).
    #[serde(rename = "CAMERA")]
    Camera,
    /// Laser ranging (sees mines and objects at short range).
    #[serde(rename = "LIDAR")]
    Lidar,
    /// Automatic identification system receiver (vessels' own position reports).
    #[serde(rename = "AIS")]
    Ais,
}

impl Sensor {
    /// All sensors, in the vocabulary's order: the bit order of a CNP sensor set.
    pub const ALL: [Sensor; 9] = [
        Sensor::EoIr,
        Sensor::EoEsm,
        Sensor::Sar,
        Sensor::Mad,
        Sensor::Sonar,
        Sensor::Radar,
        Sensor::Camera,
        Sensor::Lidar,
        Sensor::Ais,
    ];

    /// The name as files write it: `EO_IR` ...
    pub fn name(self) -> &'static str {
        match self {
            Sensor::EoIr => "EO_IR",
            Sensor::EoEsm => "EO_ESM",
            Sensor::Sar => "SAR",
            Sensor::Mad => "MAD",
            Sensor::Sonar => "SONAR",
            Sensor::Radar => "RADAR",
            Sensor::Camera => "CAMERA",
            Sensor::Lidar => "LIDAR",
            Sensor::Ais => "AIS",
        }
    }

    /// The sensor of that name.
    pub fn from_name(name: &str) -> Option<Sensor> {
        Sensor::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl fmt::Display for Sensor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One robot of the team.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robot {
    /// Unique within the team; messages, traces and plans name the robot by it.
    pub id: String,
    /// Where it can go (land, sea surface, under water, air), its default speed and fuel.
    pub vehicle: VehicleType,
    /// Where it is, in map coordinates (the request's frame).
    pub position: Point,
    /// Its top speed in map units per second; none means the vehicle type's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// The sensors it carries.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensors: Vec<Sensor>,
    /// Whether it can work unseen.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stealthy: bool,
    /// The fuel it has, as a fraction of a full tank (0 to 1).
    #[serde(default = "full_tank", skip_serializing_if = "is_full_tank")]
    pub fuel: f64,
    /// Range on a full tank, over 1000 map units; none means the vehicle type's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fuel_efficiency: Option<f64>,
    /// How far its radio reaches, in map units; none means it reaches everyone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comms_range: Option<f64>,
    /// The mission time window `[from, to]` in seconds during which it is available; none
    /// means always.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub available: Option<[f64; 2]>,
    /// What else it carries (`EOD_KIT`, `NEUTRALIZER`, `CARGO_HOOK` ...).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub payloads: Vec<String>,
    /// Whether it leads a runtime-design mission (the command-and-control vehicle that
    /// auctions the tasks); when no robot does, the mission type adds one.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub leader: bool,
}

fn full_tank() -> f64 {
    1.0
}

fn is_full_tank(f: &f64) -> bool {
    *f == 1.0
}

impl Robot {
    /// A robot of that id, vehicle and position, with every optional field at its default.
    pub fn new(id: impl Into<String>, vehicle: VehicleType, position: Point) -> Robot {
        Robot {
            id: id.into(),
            vehicle,
            position,
            max_speed: None,
            sensors: Vec::new(),
            stealthy: false,
            fuel: 1.0,
            fuel_efficiency: None,
            comms_range: None,
            available: None,
            payloads: Vec::new(),
            leader: false,
        }
    }

    /// Its top speed: the team file's, or its vehicle type's.
    pub fn speed(&self) -> f64 {
        self.max_speed.unwrap_or_else(|| self.vehicle.default_max_speed())
    }

    /// The distance it can still go on the fuel it has, in map units.
    pub fn range(&self) -> f64 {
        let eff = self.fuel_efficiency.unwrap_or_else(|| self.vehicle.default_fuel_efficiency());
        eff * 1000.0 * self.fuel
    }

    /// Whether it carries that sensor.
    pub fn has_sensor(&self, s: Sensor) -> bool {
        self.sensors.contains(&s)
    }
}

/// The robots available to a mission.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Team {
    /// The robots, in file order.
    #[serde(default, rename = "robot")]
    pub robots: Vec<Robot>,
}

impl Team {
    /// The robot of that id.
    pub fn robot(&self, id: &str) -> Option<&Robot> {
        self.robots.iter().find(|r| r.id == id)
    }

    /// Reads a team file. Every error names its line and column.
    pub fn from_toml(text: &str) -> Result<Team, ParseError> {
        let raw: RawTeam = toml::from_str(text).map_err(|e| ParseError::from_toml(text, &e))?;
        let mut ids: BTreeSet<String> = BTreeSet::new();
        let mut robots = Vec::with_capacity(raw.robot.len());
        for r in raw.robot {
            robots.push(r.check(text, &mut ids)?);
        }
        Ok(Team { robots })
    }

    /// Reads a team from JSON (the shape of the TOML file). Checks the same rules, naming the
    /// robot at fault.
    pub fn from_json(text: &str) -> Result<Team, ParseError> {
        let team: Team = serde_json::from_str(text).map_err(|e| ParseError::from_json(&e))?;
        team.check().map_err(|m| ParseError::new(1, 1, m))?;
        Ok(team)
    }

    /// The first rule of a team file the team breaks (ids unique and bounded, values in range),
    /// naming the robot; for a team that was not read from its file (a plan's own team).
    pub fn check(&self) -> Result<(), String> {
        let mut ids: BTreeSet<&str> = BTreeSet::new();
        for r in &self.robots {
            if !ids.insert(&r.id) {
                return Err(format!("robot id \"{}\" is used twice", r.id));
            }
            let fields = RobotFields {
                id: &r.id,
                position: r.position,
                max_speed: r.max_speed,
                fuel: r.fuel,
                fuel_efficiency: r.fuel_efficiency,
                comms_range: r.comms_range,
                available: r.available,
                payloads: &r.payloads,
            };
            if let Some((_, msg)) = fields.problem() {
                return Err(format!("robot \"{}\": {msg}", crate::error::excerpt(&r.id)));
            }
        }
        Ok(())
    }

    /// The team file's TOML.
    pub fn to_toml(&self) -> String {
        // Plain data: strings, numbers, booleans and lists. Cannot fail.
        #[allow(clippy::expect_used)]
        toml::to_string(self).expect("a team is always representable in TOML")
    }

    /// The team as pretty JSON.
    pub fn to_json(&self) -> String {
        #[allow(clippy::expect_used)]
        serde_json::to_string_pretty(self).expect("a team is always representable in JSON")
    }
}

// --- The file's shape, with the places of the values the semantic checks look at -----------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTeam {
    #[serde(default)]
    robot: Vec<RawRobot>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    id: Spanned<String>,
    vehicle: Spanned<String>,
    // Read as lists and counted here: toml fills a fixed-size array from a longer list
    // without complaint.
    position: Spanned<Vec<f64>>,
    max_speed: Option<Spanned<f64>>,
    #[serde(default)]
    sensors: Vec<Spanned<String>>,
    #[serde(default)]
    stealthy: bool,
    fuel: Option<Spanned<f64>>,
    fuel_efficiency: Option<Spanned<f64>>,
    comms_range: Option<Spanned<f64>>,
    available: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    payloads: Vec<Spanned<String>>,
    #[serde(default)]
    leader: bool,
}

/// Which field of a robot a problem is in.
#[derive(Clone, Copy)]
enum Field {
    Id,
    Position,
    MaxSpeed,
    Fuel,
    FuelEfficiency,
    CommsRange,
    Available,
    Payload(usize),
}

/// The longest robot id, in bytes of UTF-8: the network's envelope gives its sender's id one
/// length byte (armada-net's `wire`).
pub const MAX_ROBOT_ID_BYTES: usize = 255;

struct RobotFields<'a> {
    id: &'a str,
    position: Point,
    max_speed: Option<f64>,
    fuel: f64,
    fuel_efficiency: Option<f64>,
    comms_range: Option<f64>,
    available: Option<[f64; 2]>,
    payloads: &'a [String],
}

impl RobotFields<'_> {
    /// The first rule the robot breaks, with the field it is in.
    fn problem(&self) -> Option<(Field, String)> {
        if self.id.trim().is_empty() {
            return Some((Field::Id, "expected a robot id, found an empty string".into()));
        }
        if self.id.len() > MAX_ROBOT_ID_BYTES {
            return Some((
                Field::Id,
                format!(
                    "expected a robot id of at most {MAX_ROBOT_ID_BYTES} bytes (every network message carries it), found one of {}",
                    self.id.len()
                ),
            ));
        }
        if !self.position.iter().all(|c| c.is_finite()) {
            return Some((Field::Position, "expected finite map coordinates [x, y]".into()));
        }
        let positive = |v: Option<f64>, what: &str| match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Some(format!("expected {what} above 0, found {}", fmt_number(x)))
            }
            _ => None,
        };
        if let Some(m) = positive(self.max_speed, "a max_speed") {
            return Some((Field::MaxSpeed, m));
        }
        if !(0.0..=1.0).contains(&self.fuel) {
            return Some((
                Field::Fuel,
                format!(
                    "expected fuel as a fraction of a full tank from 0 to 1, found {}",
                    fmt_number(self.fuel)
                ),
            ));
        }
        if let Some(m) = positive(self.fuel_efficiency, "a fuel_efficiency") {
            return Some((Field::FuelEfficiency, m));
        }
        if let Some(m) = positive(self.comms_range, "a comms_range") {
            return Some((Field::CommsRange, m));
        }
        if let Some([from, to]) = self.available {
            if !(from.is_finite() && to.is_finite() && from >= 0.0 && from <= to) {
                return Some((
                    Field::Available,
                    format!(
                        "expected a time window [from, to] with 0 <= from <= to, found [{}, {}]",
                        fmt_number(from),
                        fmt_number(to)
                    ),
                ));
            }
        }
        for (i, p) in self.payloads.iter().enumerate() {
            if p.trim().is_empty() {
                return Some((Field::Payload(i), "expected a payload name, found an empty string".into()));
            }
        }
        None
    }
}

impl RawRobot {
    fn check(self, text: &str, ids: &mut BTreeSet<String>) -> Result<Robot, ParseError> {
        let at = |span: std::ops::Range<usize>, msg: String| ParseError::at_offset(text, span.start, msg);
        let vehicle = VehicleType::from_name(self.vehicle.get_ref()).ok_or_else(|| {
            let v = self.vehicle.get_ref();
            at(
                self.vehicle.span(),
                format!(
                    "expected a vehicle type UAV, USV, UUV or UGV, found \"{v}\"{}",
                    did_you_mean(v, VehicleType::ALL.iter().map(|t| t.name()))
                ),
            )
        })?;
        let mut sensors = Vec::new();
        for s in &self.sensors {
            let name = s.get_ref();
            let sensor = Sensor::from_name(name).ok_or_else(|| {
                let known: Vec<&str> = Sensor::ALL.iter().map(|s| s.name()).collect();
                at(
                    s.span(),
                    format!(
                        "expected a sensor ({}), found \"{name}\"{}",
                        known.join(", "),
                        did_you_mean(name, known.iter().copied())
                    ),
                )
            })?;
            if sensors.contains(&sensor) {
                return Err(at(s.span(), format!("sensor {name} is listed twice")));
            }
            sensors.push(sensor);
        }
        let pair = |v: &Spanned<Vec<f64>>, what: &str| match v.get_ref().as_slice() {
            [a, b] => Ok([*a, *b]),
            other => Err(at(v.span(), format!("expected {what}, found a list of {} numbers", other.len()))),
        };
        let position = pair(&self.position, "a position [x, y]")?;
        let available = match &self.available {
            Some(a) => Some(pair(a, "a time window [from, to]")?),
            None => None,
        };
        let payloads: Vec<String> = self.payloads.iter().map(|p| p.get_ref().clone()).collect();
        let fields = RobotFields {
            id: self.id.get_ref(),
            position,
            max_speed: self.max_speed.as_ref().map(|s| *s.get_ref()),
            fuel: self.fuel.as_ref().map_or(1.0, |s| *s.get_ref()),
            fuel_efficiency: self.fuel_efficiency.as_ref().map(|s| *s.get_ref()),
            comms_range: self.comms_range.as_ref().map(|s| *s.get_ref()),
            available,
            payloads: &payloads,
        };
        if let Some((field, msg)) = fields.problem() {
            let span = match field {
                Field::Id => self.id.span(),
                Field::Position => self.position.span(),
                Field::MaxSpeed => self.max_speed.as_ref().map_or(0..0, |s| s.span()),
                Field::Fuel => self.fuel.as_ref().map_or(0..0, |s| s.span()),
                Field::FuelEfficiency => self.fuel_efficiency.as_ref().map_or(0..0, |s| s.span()),
                Field::CommsRange => self.comms_range.as_ref().map_or(0..0, |s| s.span()),
                Field::Available => self.available.as_ref().map_or(0..0, |s| s.span()),
                Field::Payload(i) => self.payloads[i].span(),
            };
            return Err(at(span, format!("robot \"{}\": {msg}", crate::error::excerpt(self.id.get_ref()))));
        }
        if !ids.insert(self.id.get_ref().clone()) {
            return Err(at(
                self.id.span(),
                format!("robot id \"{}\" is used twice; ids must be unique", self.id.get_ref()),
            ));
        }
        let (max_speed, fuel, fuel_efficiency, comms_range, available) =
            (fields.max_speed, fields.fuel, fields.fuel_efficiency, fields.comms_range, fields.available);
        Ok(Robot {
            id: self.id.into_inner(),
            vehicle,
            position,
            max_speed,
            sensors,
            stealthy: self.stealthy,
            fuel,
            fuel_efficiency,
            comms_range,
            available,
            payloads,
            leader: self.leader,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEAM: &str = r#"
[[robot]]
id = "uav1"
vehicle = "UAV"
position = [120.0, 80.0]
max_speed = 20.0
sensors = ["EO_IR", "SAR"]
stealthy = false
fuel = 1.0

[[robot]]
id = "uuv1"
vehicle = "UUV"
position = [300, 410.5]
sensors = ["SONAR"]
stealthy = true
fuel = 0.5
"#;

    #[test]
    fn the_design_team_file_reads() {
        let team = Team::from_toml(TEAM).unwrap();
        assert_eq!(team.robots.len(), 2);
        let uuv = team.robot("uuv1").unwrap();
        assert_eq!(uuv.vehicle, VehicleType::Uuv);
        assert_eq!(uuv.position, [300.0, 410.5]);
        assert_eq!(uuv.speed(), 2.5, "default speed of a UUV");
        assert_eq!(uuv.range(), 45_000.0, "90 x 1000 x half a tank");
        assert!(uuv.stealthy && uuv.has_sensor(Sensor::Sonar));
    }

    #[test]
    fn a_team_round_trips_through_toml_and_json() {
        let team = Team::from_toml(TEAM).unwrap();
        assert_eq!(Team::from_toml(&team.to_toml()).unwrap(), team);
        assert_eq!(Team::from_json(&team.to_json()).unwrap(), team);
    }

    fn err(text: &str) -> String {
        Team::from_toml(text).unwrap_err().to_string()
    }

    #[test]
    fn errors_name_line_column_and_what_was_wrong() {
        assert_eq!(
            err("[[robot]]\nid = \"a\"\nvehicle = \"UAV\"\nposition = [0, 0]\nmax_sped = 3\n"),
            "5:1: unknown field `max_sped`, expected one of `id`, `vehicle`, `position`, `max_speed`, `sensors`, `stealthy`, `fuel`, `fuel_efficiency`, `comms_range`, `available`, `payloads`, `leader`"
        );
        assert_eq!(
            err("[[robot]]\nid = \"a\"\nvehicle = \"UVA\"\nposition = [0, 0]\n"),
            "3:11: expected a vehicle type UAV, USV, UUV or UGV, found \"UVA\"; did you mean \"UAV\"?"
        );
        assert_eq!(
            err("[[robot]]\nid = \"a\"\nvehicle = \"UAV\"\nposition = [0, 0]\nfuel = 1.5\n"),
            "5:8: robot \"a\": expected fuel as a fraction of a full tank from 0 to 1, found 1.5"
        );
        assert_eq!(
            err("[[robot]]\nid = \"a\"\nvehicle = \"UAV\"\nposition = [0, 0]\nsensors = [\"SONR\"]\n"),
            "5:12: expected a sensor (EO_IR, EO_ESM, SAR, MAD, SONAR, RADAR, CAMERA, LIDAR, AIS), found \"SONR\"; did you mean \"SONAR\"?"
        );
        let dup = "[[robot]]\nid = \"a\"\nvehicle = \"UAV\"\nposition = [0, 0]\n\
                   [[robot]]\nid = \"a\"\nvehicle = \"USV\"\nposition = [1, 1]\n";
        assert_eq!(err(dup), "6:6: robot id \"a\" is used twice; ids must be unique");
    }

    #[test]
    fn a_missing_field_is_named() {
        let e = err("[[robot]]\nid = \"a\"\nposition = [0, 0]\n");
        assert_eq!(e, "1:1: expected the field `vehicle` in this table, found none");
    }

    #[test]
    fn positions_need_two_coordinates() {
        let e = err("[[robot]]\nid = \"a\"\nvehicle = \"UAV\"\nposition = [0, 0, 3]\n");
        assert_eq!(e, "4:12: expected a position [x, y], found a list of 3 numbers");
        let json = r#"{"robot": [{"id": "a", "vehicle": "UAV", "position": [0, 0, 3]}]}"#;
        assert!(Team::from_json(json).is_err());
    }
}
