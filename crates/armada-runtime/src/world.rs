//! The runtime's boundary with the world: what a robot perceives, what it commands, and the
//! messages it sends and receives. The simulator implements these traits for simulated
//! robots; a networked robot process implements them over its drivers and radio.

use crate::geom::Vec2;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// An object a sensor sees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Seen {
    /// Its class as missions name classes: `Mine`, `Enemy`, `Friendly_Robot`, `Vessel` ...
    /// (matched without regard to case or a plural ending, so `Mines` matches `Mine`).
    pub class: Arc<str>,
    /// The world's id of it.
    pub id: Arc<str>,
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
        classes.select(&self.objects).min_by(|a, b| {
            let (da, db) = (a.position.dist(self.position), b.position.dist(self.position));
            da.total_cmp(&db).then_with(|| a.id.cmp(&b.id))
        })
    }
}

/// A set of object classes as a mission names them: `Mines | Friendly_Robots`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ClassSet(Vec<String>);

/// A class name reduced to compare: lower case, singular (`Enemies` and `enemy` are one;
/// `People` is `person`).
pub fn class_key(name: &str) -> String {
    let name = name.trim();
    if name.eq_ignore_ascii_case("people") {
        return "person".into();
    }
    let (stem, y) = singular(name);
    let mut k = stem.to_ascii_lowercase();
    if y {
        k.push('y');
    }
    k
}

/// A name's singular stem, and whether a `y` ends it (`Enemies` -> `Enem` + y).
fn singular(n: &str) -> (&str, bool) {
    let ends = |suffix: &str| {
        n.len() > suffix.len()
            && n.is_char_boundary(n.len() - suffix.len())
            && n[n.len() - suffix.len()..].eq_ignore_ascii_case(suffix)
    };
    if ends("ies") {
        (&n[..n.len() - 3], true)
    } else if ends("s") && !ends("ss") {
        (&n[..n.len() - 1], false)
    } else {
        (n, false)
    }
}

/// Whether a class name reduces to `key` (a [`class_key`]), without allocating. (This runs
/// for every object a robot sees at every tick, so it rules out lengths first.)
pub fn class_is(name: &str, key: &str) -> bool {
    if key == "person" && name.eq_ignore_ascii_case("people") {
        return true;
    }
    let (n, k) = (name.len(), key.len());
    if n != k && n != k + 1 && n != k + 2 {
        return false;
    }
    let (stem, y) = singular(name);
    let len = stem.len() + usize::from(y);
    len == key.len()
        && key.as_bytes()[..stem.len()].eq_ignore_ascii_case(stem.as_bytes())
        && (!y || key.as_bytes()[stem.len()] == b'y')
}

impl ClassSet {
    /// Parses `A | B | C`.
    pub fn parse(text: &str) -> ClassSet {
        ClassSet(text.split('|').map(class_key).filter(|s| !s.is_empty()).collect())
    }

    /// From a list of class names.
    pub fn of(names: &[&str]) -> ClassSet {
        ClassSet(names.iter().map(|n| class_key(n)).filter(|s| !s.is_empty()).collect())
    }

    /// Whether a class is in the set.
    pub fn matches(&self, class: &str) -> bool {
        self.0.iter().any(|k| class_is(class, k))
    }

    /// The objects whose class is in the set. Objects of one class share its text (one `Arc`),
    /// so each class is matched once and the answer kept for the objects after it: the
    /// matching ran for every object a robot sees at every tick.
    pub fn select<'s, 'a>(&'s self, objects: &'a [Seen]) -> impl Iterator<Item = &'a Seen> + use<'s, 'a> {
        // (the class text's address and length, whether it matched) for the last two classes.
        // While `objects` is borrowed every class text in it is alive, so one address is one
        // text: the memo cannot mistake one class for another.
        let mut memo: [(*const u8, usize, bool); 2] = [(std::ptr::null(), 0, false); 2];
        objects.iter().filter(move |o| {
            let key = (o.class.as_ptr(), o.class.len());
            if let Some(m) = memo.iter().find(|m| (m.0, m.1) == key) {
                return m.2;
            }
            let yes = self.matches(&o.class);
            memo[1] = memo[0];
            memo[0] = (key.0, key.1, yes);
            yes
        })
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

/// What the robot's mission can use from its sensors now: object classes, each with the
/// farthest distance at which it matters (infinite: as far as the sensors reach). A body may
/// leave out of a perception everything else; the executor never looks at it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Interest(Vec<(String, f64)>);

impl Interest {
    /// Empties it, keeping its memory.
    pub fn rebuild(mut old: Interest) -> Interest {
        old.0.clear();
        old
    }

    /// Adds a class set, wanted within `radius`.
    pub fn add(&mut self, classes: &ClassSet, radius: f64) {
        for k in &classes.0 {
            match self.0.iter_mut().find(|(c, _)| c == k) {
                Some((_, r)) => *r = r.max(radius),
                None => self.0.push((k.clone(), radius)),
            }
        }
    }

    /// Adds everything another interest wants.
    pub fn merge(&mut self, other: &Interest) {
        for (k, r) in &other.0 {
            match self.0.iter_mut().find(|(c, _)| c == k) {
                Some((_, mine)) => *mine = mine.max(*r),
                None => self.0.push((k.clone(), *r)),
            }
        }
    }

    /// How far out a class matters, if it matters at all.
    pub fn radius(&self, class: &str) -> Option<f64> {
        self.0.iter().filter(|(k, _)| class_is(class, k)).map(|(_, r)| *r).reduce(f64::max)
    }

    /// An interest in every class, as far as the sensors reach (for bodies and tests that
    /// want to report everything).
    pub fn everything() -> Interest {
        Interest(vec![("*".into(), f64::INFINITY)])
    }

    /// Whether it wants everything.
    pub fn is_everything(&self) -> bool {
        self.0.iter().any(|(k, _)| k == "*")
    }

    /// How far out a class matters, where `everything()` matters everywhere.
    pub fn reach(&self, class: &str) -> Option<f64> {
        if self.is_everything() { Some(f64::INFINITY) } else { self.radius(class) }
    }
}

/// The robot's body: perception in, commands out.
pub trait Body {
    /// Fills `into` with what the robot perceives now (clearing what it held), at least the
    /// object classes `interest` names within their distances.
    fn perceive(&mut self, interest: &Interest, into: &mut Perception);
    /// Carries out a command.
    fn act(&mut self, command: &Command);
}

/// The robot's radio: messages out and in.
pub trait Comms {
    /// Sends a notice to every robot in range.
    fn broadcast(&mut self, notice: Notice);
    /// The notices that have arrived since the last call.
    fn receive(&mut self) -> Vec<Notice>;
    /// Sends a Contract Net message to its receivers (those in range get it).
    fn send_cnp(&mut self, message: armada_cnp::Message);
    /// The Contract Net messages that have arrived for this robot since the last call.
    fn receive_cnp(&mut self) -> Vec<armada_cnp::Message>;
}

/// A radio for one tick as plain buffers: what arrived, handed over as the tick asks for it,
/// and what the tick sent, for the body's owner (a world, a robot process) to carry.
#[derive(Debug, Default)]
pub struct Mailbox {
    /// The notices that arrived.
    pub inbox: Vec<Notice>,
    /// The notices sent.
    pub outbox: Vec<Notice>,
    /// The Contract Net messages that arrived.
    pub cnp_inbox: Vec<armada_cnp::Message>,
    /// The Contract Net messages sent.
    pub cnp_outbox: Vec<armada_cnp::Message>,
}

impl Comms for Mailbox {
    fn broadcast(&mut self, notice: Notice) {
        self.outbox.push(notice);
    }
    fn receive(&mut self) -> Vec<Notice> {
        std::mem::take(&mut self.inbox)
    }
    fn send_cnp(&mut self, message: armada_cnp::Message) {
        self.cnp_outbox.push(message);
    }
    fn receive_cnp(&mut self) -> Vec<armada_cnp::Message> {
        std::mem::take(&mut self.cnp_inbox)
    }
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
        assert!(class_is("ENEMIES", "enemy") && class_is("Mine", "mine") && !class_is("Mines", "min"));
        assert!(!class_is("s", "") && class_is("Sonar_Buoys", "sonar_buoy"));
        assert!(ClassSet::parse("People").matches("Person") && ClassSet::parse("Person").matches("People"));
    }
}
