//! The runtime's boundary with the world: what a robot perceives, what it commands, and the
//! messages it sends and receives. The simulator implements these traits for simulated
//! robots; a networked robot process implements them over its drivers and radio.

use crate::geom::Vec2;
use serde::{Deserialize, Serialize};

/// An object a sensor sees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Seen {
    /// Its class as missions name classes: `Mine`, `Enemy`, `Friendly_Robot`, `Vessel` ...
    /// (matched without regard to case or a plural ending, so `Mines` matches `Mine`).
    pub class: String,
    /// The world's id of it.
    pub id: String,
    /// Where it is.
    pub position: Vec2,
    /// How it moves (map units per second).
    pub velocity: Vec2,
}

/// Something the robot's self-monitoring reports wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Fault {
    /// The drive has stopped.
    Drive,
    /// A sensor has failed.
    Sensor(String),
    /// The radio has failed.
    Radio,
    /// Fuel is leaking.
    FuelLeak,
}

/// What a robot knows of itself and its surroundings at one tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Perception {
    /// The tick's length in seconds.
    pub dt: f64,
    /// Where the robot is.
    pub position: Vec2,
    /// Its heading in compass degrees.
    pub heading: f64,
    /// Its top speed now (its vehicle's, capped by the mission's MaxVelocity).
    pub max_speed: f64,
    /// Fuel left, as a fraction of a full tank.
    pub fuel: f64,
    /// The objects its sensors see, nearest first.
    pub objects: Vec<Seen>,
    /// Obstacles close by (land, other robots), as points with a radius.
    pub obstacles: Vec<(Vec2, f64)>,
    /// What it holds, if anything.
    pub holding: Option<Seen>,
    /// The results of object tests it asked for: object id and whether it came out positive.
    pub test_results: Vec<(String, bool)>,
    /// What its self-monitoring reports.
    pub faults: Vec<Fault>,
}

impl Perception {
    /// The nearest object of a class set (`Mines | Friendly_Robots`).
    pub fn nearest(&self, classes: &ClassSet) -> Option<&Seen> {
        self.objects.iter().filter(|o| classes.matches(&o.class)).min_by(|a, b| {
            let (da, db) = (a.position.dist(self.position), b.position.dist(self.position));
            da.total_cmp(&db).then_with(|| a.id.cmp(&b.id))
        })
    }
}

/// A set of object classes as a mission names them: `Mines | Friendly_Robots`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClassSet(Vec<String>);

/// A class name reduced to compare: lower case, singular (`Enemies` and `enemy` are one).
pub fn class_key(name: &str) -> String {
    let l = name.trim().to_ascii_lowercase();
    if let Some(stem) = l.strip_suffix("ies") {
        format!("{stem}y")
    } else if let Some(stem) = l.strip_suffix('s').filter(|s| !s.ends_with('s')) {
        stem.to_string()
    } else {
        l
    }
}

impl ClassSet {
    /// Parses `A | B | C`.
    pub fn parse(text: &str) -> ClassSet {
        ClassSet(text.split('|').map(class_key).filter(|s| !s.is_empty()).collect())
    }

    /// From a list of class names.
    pub fn of(names: &[&str]) -> ClassSet {
        ClassSet(names.iter().map(|n| class_key(n)).collect())
    }

    /// Whether a class is in the set.
    pub fn matches(&self, class: &str) -> bool {
        let k = class_key(class);
        self.0.contains(&k)
    }
}

/// Something a robot does beyond moving.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Action {
    /// Pick up the object.
    PickUp {
        /// Its id.
        object: String,
    },
    /// Release what it holds.
    Drop,
    /// Put the held explosive in the disposal container.
    PutInEod,
    /// Neutralise the object (a mine); it takes `duration` seconds of staying by it.
    Neutralize {
        /// Its id.
        object: String,
        /// How long it takes.
        duration: f64,
    },
    /// Test the object; the result comes back in [`Perception::test_results`].
    Test {
        /// Its id.
        object: String,
        /// Which test.
        test: String,
    },
    /// Raise an alert to the operator.
    Alert {
        /// Its subject.
        subject: String,
        /// Its text.
        message: String,
    },
    /// Send a message to the operator's console.
    NotifyOperator {
        /// The text.
        message: String,
    },
    /// End this robot's mission.
    TerminateRobot,
    /// End the whole mission.
    TerminateMission,
}

/// What the robot does this tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// The velocity to move at, map units per second (already within the top speed).
    pub velocity: Vec2,
    /// Actions to take.
    pub actions: Vec<Action>,
}

/// A message between robots that is not part of a Contract Net conversation: a broadcast
/// notification (MissionLab's NotifyRobots), with the location of an object where it gives one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Notice {
    /// The sender's robot id.
    pub from: String,
    /// The text.
    pub text: String,
    /// An object's class and location, for NotifyRobots_ObjectLocation.
    pub object: Option<(String, Vec2)>,
}

/// The robot's body: perception in, commands out.
pub trait Body {
    /// What the robot perceives now.
    fn perceive(&mut self) -> Perception;
    /// Carries out a command.
    fn act(&mut self, command: &Command);
}

/// The robot's radio: messages out and in.
pub trait Comms {
    /// Sends a notice to every robot in range.
    fn broadcast(&mut self, notice: Notice);
    /// The notices that have arrived since the last call.
    fn receive(&mut self) -> Vec<Notice>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_match_singular_and_plural_in_any_case() {
        let set = ClassSet::parse("Mines | Friendly_Robots");
        assert!(set.matches("Mine"));
        assert!(set.matches("friendly_robot"));
        assert!(!set.matches("Enemy"));
        assert!(ClassSet::parse("Enemies").matches("Enemy"));
        assert_eq!(class_key("Chemical_Agent"), "chemical_agent");
        assert_eq!(class_key("Glass"), "glass", "a double s is no plural");
    }
}
