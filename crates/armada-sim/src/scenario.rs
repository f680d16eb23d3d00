//! Scenarios: what a rehearsal runs. A map, a team, the mission the team runs, the vessels,
//! mines and objects in the world, the tasks that count as the mission's success, faults,
//! the radio's quality, the time limit.
//!
//! A scenario file names its map (a built-in one, or a MissionLab overlay with land boxes),
//! its team file and its mission file by path; the caller reads those files (this crate does
//! no IO) through the loader it passes to [`ScenarioFile::resolve`]. [`synthetic`] generates the
//! benchmark's sweep scenario of any team size.

use crate::map::{Land, Map, parse_land_boxes, parse_overlay};
use armada_mission::document::{self, Document};
use armada_mission::error::ParseError;
use armada_mission::fsa::Mission;
use armada_mission::team::Team;
use armada_runtime::Vec2;
use serde::{Deserialize, Serialize};

mod check;
pub mod synthetic;

pub use check::{MAX_STEPS, ScenarioProblem};

/// The version of the scenario document.
pub const SCENARIO_VERSION: u32 = 1;

/// A mine in the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MineSpec {
    /// Unique among the scenario's mines; tasks name the mine by it.
    pub id: String,
    /// In map coordinates.
    pub position: [f64; 2],
}

/// A built-in map file: a map and the mines on it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    name: String,
    width: f64,
    height: f64,
    #[serde(default)]
    land: Vec<Land>,
    #[serde(default)]
    place: Vec<crate::map::Place>,
    #[serde(default)]
    mine: Vec<MineSpec>,
}

/// The built-in maps, by name.
pub const BUILTIN_MAPS: [&str; 2] = ["sea-mines", "shore"];

/// A built-in map and its mines.
pub fn builtin_map(name: &str) -> Option<(Map, Vec<MineSpec>)> {
    let text = match name {
        "sea-mines" => include_str!("../data/maps/sea-mines.toml"),
        "shore" => include_str!("../data/maps/shore.toml"),
        _ => return None,
    };
    // The built-in maps are compiled in and checked by the test `builtin_maps_load`.
    #[allow(clippy::expect_used)]
    let f: MapFile = toml::from_str(text).expect("built-in map is valid");
    let map = Map {
        name: f.name,
        width: f.width,
        height: f.height,
        origin: Vec2::ZERO,
        places: f.place,
        objects: vec![],
        land: f.land,
    };
    Some((map, f.mine))
}

/// Where a scenario's map comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MapRef {
    /// A built-in map by name (`sea-mines`, `shore`).
    Builtin(String),
    /// A MissionLab overlay and, optionally, its land boxes, by path.
    Overlay {
        /// The `.ovl` file.
        overlay: String,
        /// A file of land boxes (`x1 y1 x2 y2` per box).
        #[serde(default)]
        land: Option<String>,
    },
}

/// A vessel and its route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselSpec {
    /// Unique among the scenario's vessels; tasks name the vessel by it.
    pub id: String,
    /// Its class as missions name it (`Enemy` for a hostile vessel, `Vessel` otherwise).
    #[serde(default = "enemy")]
    pub class: String,
    /// The points it sails through; it starts at the first.
    pub route: Vec<[f64; 2]>,
    /// Its speed, map units per second.
    pub speed: f64,
    /// World seconds before it sets off (it lies at the route's first point until then).
    #[serde(default)]
    pub depart: f64,
    /// Whether it starts the route again at its end.
    #[serde(default, rename = "loop")]
    pub looping: bool,
}

fn enemy() -> String {
    "Enemy".into()
}

/// An object on land or on deck: an explosive to dispose of, a container to inspect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Unique among the scenario's objects; tasks name the object by it.
    pub id: String,
    /// Its class as missions name it (`Explosive`, `Chemical_Agent`, `Container` ...).
    pub class: String,
    /// In map coordinates.
    pub position: [f64; 2],
    /// What a TestObject on it finds.
    #[serde(default)]
    pub tests_positive: bool,
}

/// What counts as a task of the mission done.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskGoal {
    /// The mine is neutralised.
    Neutralize {
        /// The mine's id.
        mine: String,
    },
    /// Some robot comes within `distance` of the vessel (which then stops).
    Intercept {
        /// The vessel's id.
        vessel: String,
        /// Map units (default 25).
        #[serde(default = "intercept_distance")]
        distance: f64,
    },
    /// Some robot stays within `distance` of the vessel for `duration` seconds on end.
    Track {
        /// The vessel's id.
        vessel: String,
        /// Map units (default 150).
        #[serde(default = "track_distance")]
        distance: f64,
        /// For how long.
        duration: f64,
    },
    /// Some robot (or the named one) reaches the point.
    Reach {
        /// In map coordinates.
        point: [f64; 2],
        /// How close counts.
        #[serde(default = "reach_radius")]
        radius: f64,
        /// The robot that must reach it, if one must.
        #[serde(default)]
        robot: Option<String>,
    },
    /// The object is picked up and put in the disposal container.
    Dispose {
        /// The object's id.
        object: String,
    },
    /// Some robot comes within `distance` of the object or vessel and stays there for
    /// `duration` seconds.
    Inspect {
        /// The object's or vessel's id.
        target: String,
        /// Map units (default 20).
        #[serde(default = "inspect_distance")]
        distance: f64,
        /// For how long.
        #[serde(default = "inspect_duration")]
        duration: f64,
    },
}

fn intercept_distance() -> f64 {
    25.0
}
fn track_distance() -> f64 {
    150.0
}
fn reach_radius() -> f64 {
    10.0
}
fn inspect_distance() -> f64 {
    15.0
}
fn inspect_duration() -> f64 {
    10.0
}

/// A task of the scenario. (Unknown fields are refused by the goal, which receives every field
/// but `id`: serde's `flatten` and `deny_unknown_fields` cannot both sit on this struct.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskSpec {
    /// Unique among the scenario's tasks; the metrics and the trace name the task by it.
    pub id: String,
    /// The robot that must do it, if only one counts (a plan's rehearsal: the robot the plan
    /// gave it to); any robot, if none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub by: Option<String>,
    /// What counts as it done (`kind = "neutralize"` and the goal's fields).
    #[serde(flatten)]
    pub goal: TaskGoal,
}

/// A fault that strikes a robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// The robot's id.
    pub robot: String,
    /// World seconds.
    pub at: f64,
    /// What: `drive` (it stops), `radio` (it goes silent), `fuel_leak` (it loses fuel fast),
    /// `sensor:NAME` (it loses that sensor), or `killed` (it is lost at once, its liveliness
    /// gone: a lost runtime leader is succeeded).
    pub kind: String,
}

/// The radio's quality.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommsSpec {
    /// The chance a message is lost, 0 to 1.
    #[serde(default)]
    pub loss: f64,
    /// How long a message takes, in seconds.
    #[serde(default)]
    pub latency: f64,
}

impl Default for CommsSpec {
    fn default() -> Self {
        CommsSpec { loss: 0.0, latency: 0.0 }
    }
}

/// A scenario file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Always `"scenario"`.
    pub kind: String,
    /// The document version; a newer one than [`SCENARIO_VERSION`] is refused.
    #[serde(default = "scenario_version")]
    pub version: u32,
    /// What reports call the rehearsal.
    pub name: String,
    /// One sentence for a person choosing a scenario.
    #[serde(default)]
    pub description: String,
    /// A built-in map by name, or a MissionLab overlay file.
    pub map: MapRef,
    /// The team file's path, relative to the scenario file, or a list of them whose robots
    /// make the team together.
    pub team: FileList,
    /// The mission file's path (an armada mission or plan, TOML or JSON, or MissionLab CDL),
    /// or a list of them whose robots run together (a runtime design's leader and bidders
    /// with the survey robots that find what the leader auctions).
    pub mission: FileList,
    /// The paper's lesioned baseline: Contract Net reneging and reallocation switched off.
    #[serde(default)]
    pub lesion: bool,
    /// Whether the map's mines are in the world (`true`), or only these.
    #[serde(default)]
    pub mines_from_map: bool,
    /// Mines besides the map's (`[[mine]]` tables).
    #[serde(default)]
    pub mine: Vec<MineSpec>,
    /// `[[vessel]]` tables.
    #[serde(default)]
    pub vessel: Vec<VesselSpec>,
    /// `[[object]]` tables.
    #[serde(default)]
    pub object: Vec<ObjectSpec>,
    /// The tasks that make the mission.
    #[serde(default)]
    pub task: Vec<TaskSpec>,
    /// Faults at given times.
    #[serde(default)]
    pub fault: Vec<FaultSpec>,
    /// Faults drawn at random: the chance per robot per second.
    #[serde(default)]
    pub fault_rate: f64,
    /// The radio's loss and latency (default: lossless and instant).
    #[serde(default)]
    pub comms: CommsSpec,
    /// When the rehearsal stops, in seconds.
    pub time_limit: f64,
    /// The time step, in seconds.
    #[serde(default = "default_dt")]
    pub dt: f64,
}

/// One file or several (a scenario's team or mission).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FileList {
    /// `team = "FILE"`.
    One(String),
    /// Several, their robots merged.
    Many(Vec<String>),
}

impl FileList {
    /// The files, in order.
    pub fn paths(&self) -> Vec<&str> {
        match self {
            FileList::One(p) => vec![p.as_str()],
            FileList::Many(ps) => ps.iter().map(String::as_str).collect(),
        }
    }
}

fn scenario_version() -> u32 {
    SCENARIO_VERSION
}

fn default_dt() -> f64 {
    0.5
}

/// A scenario with its files read: everything a world is built from. (Fields named for what
/// they hold go without a doc of their own.)
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub struct Scenario {
    /// What reports call the rehearsal.
    pub name: String,
    pub map: Map,
    /// The map's mines (if the file takes them) and the file's own.
    pub mines: Vec<MineSpec>,
    /// Every team file's robots, in file order.
    pub team: Team,
    /// Every mission file's FSAs merged.
    pub mission: Mission,
    /// Contract Net reneging and reallocation switched off (the lesioned baseline).
    pub lesion: bool,
    pub vessels: Vec<VesselSpec>,
    pub objects: Vec<ObjectSpec>,
    pub tasks: Vec<TaskSpec>,
    /// Faults at given times, in any order (the world sorts them).
    pub faults: Vec<FaultSpec>,
    /// Random faults per robot per second.
    pub fault_rate: f64,
    pub comms: CommsSpec,
    /// World seconds after which the rehearsal stops.
    pub time_limit: f64,
    /// World seconds per step.
    pub dt: f64,
}

/// Why a scenario cannot be built. `file` is the scenario file's name as the caller shows it;
/// the other fields are what the message names.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[allow(missing_docs)]
pub enum ScenarioError {
    /// A file it names is malformed (`file` is that file).
    #[error("{file}:{error}")]
    Parse {
        /// The malformed file, as the loader shows it.
        file: String,
        /// Its line, column and what was wrong.
        error: ParseError,
    },
    /// A file it names cannot be read (`file` is that file).
    #[error("{file}: cannot read: {reason}")]
    Read {
        /// The path the scenario gives.
        file: String,
        /// What the loader said.
        reason: String,
    },
    /// Its map is neither built in nor an overlay.
    #[error("{file}: expected a built-in map ({}) or {{ overlay = \"FILE.ovl\" }}, found \"{name}\"", BUILTIN_MAPS.join(", "))]
    UnknownMap { file: String, name: String },
    /// A robot is in two of its team files.
    #[error("{file}: {team_file}: robot \"{robot}\" is in an earlier team file too")]
    RobotTwice { file: String, team_file: String, robot: String },
    /// It names no mission file.
    #[error("{file}: expected mission to name a mission or plan file, found an empty list")]
    NoMission { file: String },
    /// A file it names as a mission is another kind of document.
    #[error("{file}: expected {mission_file} to be a mission or a plan, found a {kind}")]
    NotAMission {
        file: String,
        mission_file: String,
        /// What that file is (`team`, `request` ...).
        kind: String,
    },
    /// A mission file does not fit with the ones before it.
    #[error("{file}: {mission_file}: {problem}")]
    Merge { file: String, mission_file: String, problem: MergeProblem },
    /// The parts do not fit together.
    #[error("{file}: {problem}")]
    Invalid { file: String, problem: ScenarioProblem },
}

/// How a mission file does not fit with the ones before it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MergeProblem {
    /// A robot has an FSA in both.
    #[error("robot \"{0}\" has an FSA in an earlier mission file too")]
    RobotTwice(String),
    /// A sub-FSA of one name differs between them.
    #[error("sub-FSA \"{0}\" differs from the one of that name in an earlier mission file")]
    SubFsaDiffers(String),
}

/// Reads a file a scenario names: given its path relative to the scenario file, the path to
/// show in messages and the file's bytes (the scenario reads them as UTF-8 and says where
/// they are not), or why it cannot be read.
pub type Loader<'a> = dyn FnMut(&str) -> Result<(String, Vec<u8>), String> + 'a;

impl ScenarioFile {
    /// Reads a scenario file.
    pub fn parse(text: &str) -> Result<ScenarioFile, ParseError> {
        let s: ScenarioFile = toml::from_str(text).map_err(|e| ParseError::from_toml(text, &e))?;
        if s.kind != "scenario" {
            return Err(ParseError::new(1, 1, format!("expected kind = \"scenario\", found \"{}\"", s.kind)));
        }
        if s.version != SCENARIO_VERSION {
            return Err(ParseError::new(
                1,
                1,
                format!(
                    "this armada reads scenarios of version {SCENARIO_VERSION}, found version {}",
                    s.version
                ),
            ));
        }
        Ok(s)
    }

    /// Reads the files the scenario names, through `load` (given a path relative to the
    /// scenario file, it returns the path to show in messages and the file's text), and checks
    /// that the parts fit.
    pub fn resolve(self, file: &str, load: &mut Loader<'_>) -> Result<Scenario, ScenarioError> {
        let mut read = |path: &str| -> Result<(String, String), ScenarioError> {
            let (shown, bytes) =
                load(path).map_err(|reason| ScenarioError::Read { file: path.to_string(), reason })?;
            let text = ParseError::utf8(bytes)
                .map_err(|error| ScenarioError::Parse { file: shown.clone(), error })?;
            Ok((shown, text))
        };
        let (map, mut mines) = match &self.map {
            MapRef::Builtin(name) => builtin_map(name)
                .ok_or_else(|| ScenarioError::UnknownMap { file: file.to_string(), name: name.clone() })?,
            MapRef::Overlay { overlay, land } => {
                let (shown, text) = read(overlay)?;
                let mut map = parse_overlay(&shown, &text)
                    .map_err(|error| ScenarioError::Parse { file: shown.clone(), error })?;
                if let Some(land) = land {
                    let (shown, text) = read(land)?;
                    map.land = parse_land_boxes(&text)
                        .map_err(|error| ScenarioError::Parse { file: shown, error })?;
                }
                // An overlay's movable orange objects are mines (as in MissionLab's sea-mines).
                let mines = map
                    .objects
                    .iter()
                    .filter(|o| o.colour == "orange")
                    .enumerate()
                    .map(|(i, o)| MineSpec { id: format!("mine{}", i + 1), position: o.position.point() })
                    .collect();
                (map, mines)
            }
        };
        if !self.mines_from_map {
            mines.clear();
        }
        mines.extend(self.mine.iter().cloned());
        let mut team = Team::default();
        for path in self.team.paths() {
            let (team_file, team_text) = read(path)?;
            let part = Team::from_toml(&team_text)
                .map_err(|error| ScenarioError::Parse { file: team_file.clone(), error })?;
            for r in part.robots {
                if team.robot(&r.id).is_some() {
                    return Err(ScenarioError::RobotTwice {
                        file: file.to_string(),
                        team_file: team_file.clone(),
                        robot: r.id,
                    });
                }
                team.robots.push(r);
            }
        }
        let paths = self.mission.paths();
        if paths.is_empty() {
            return Err(ScenarioError::NoMission { file: file.to_string() });
        }
        let mut mission: Option<Mission> = None;
        for path in paths {
            let (mission_file, mission_text) = read(path)?;
            let format = document::detect_format(&mission_file, &mission_text);
            let stem = std::path::Path::new(&mission_file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let part = match document::parse(format, &stem, &mission_text) {
                Ok(Document::Mission(m)) => m,
                Ok(Document::Plan(p)) => p.mission(),
                Ok(other) => {
                    return Err(ScenarioError::NotAMission {
                        file: file.to_string(),
                        mission_file,
                        kind: other.kind().to_string(),
                    });
                }
                Err(error) => return Err(ScenarioError::Parse { file: mission_file, error }),
            };
            mission = Some(match mission {
                None => part,
                Some(whole) => merge_missions(whole, part).map_err(|problem| ScenarioError::Merge {
                    file: file.to_string(),
                    mission_file,
                    problem,
                })?,
            });
        }
        // Not empty: checked above.
        let mission = mission.unwrap_or_else(|| Mission::new(self.name.clone()));
        let scenario = Scenario {
            name: self.name,
            map,
            mines,
            team,
            mission,
            lesion: self.lesion,
            vessels: self.vessel,
            objects: self.object,
            tasks: self.task,
            faults: self.fault,
            fault_rate: self.fault_rate,
            comms: self.comms,
            time_limit: self.time_limit,
            dt: self.dt,
        };
        scenario.check().map_err(|problem| ScenarioError::Invalid { file: file.to_string(), problem })?;
        Ok(scenario)
    }
}

/// Adds the robots and sub-FSAs of `part` to `whole`: a robot may be in one only, a sub-FSA
/// named in both must be the same; the globals of the first are kept where both set one.
fn merge_missions(mut whole: Mission, part: Mission) -> Result<Mission, MergeProblem> {
    for r in part.robots {
        if whole.robot(&r.id).is_some() {
            return Err(MergeProblem::RobotTwice(r.id));
        }
        whole.robots.push(r);
    }
    for (name, f) in part.sub_fsas {
        match whole.sub_fsas.get(&name) {
            Some(existing) if *existing != f => return Err(MergeProblem::SubFsaDiffers(name)),
            Some(_) => {}
            None => {
                whole.sub_fsas.insert(name, f);
            }
        }
    }
    for (k, v) in part.globals {
        whole.globals.entry(k).or_insert(v);
    }
    for s in part.successors {
        if !whole.successors.contains(&s) {
            whole.successors.push(s);
        }
    }
    Ok(whole)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_maps_load() {
        for name in BUILTIN_MAPS {
            let (map, mines) = builtin_map(name).unwrap();
            assert!(map.width > 0.0 && map.height > 0.0, "{name}");
            for m in &mines {
                assert!(!map.is_land(Vec2::from_point(m.position)), "{name}: {} is on land", m.id);
            }
        }
        let (sea, mines) = builtin_map("sea-mines").unwrap();
        assert_eq!(mines.len(), 9);
        assert_eq!(sea.land.len(), 4);
        let (shore, _) = builtin_map("shore").unwrap();
        assert!(shore.is_land(shore.place("Warehouse").unwrap().position));
        assert!(!shore.is_land(shore.place("Pier").unwrap().position));
        assert!(!shore.is_land(shore.place("EnemyStartPlace").unwrap().position));
    }
}
