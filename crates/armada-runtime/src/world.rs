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
    /// The world's id of the object, the same at every tick: what PickUp, Neutralize and Test
    /// name.
    pub id: Arc<str>,
    /// Where it is, a map point.
    pub position: Vec2,
    /// How it moves (map units per second).
    pub velocity: Vec2,
}

/// Something the robot's self-monitoring reports wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Fault {
    /// The drive has stopped.
    Drive,
    /// A sensor has failed: its name as team files write it (`SONAR`).
    Sensor(String),
    /// The radio has failed.
    Radio,
    /// Fuel is leaking.
    FuelLeak,
}

/// What a robot knows of itself and its surroundings at one tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Perception {
    /// The tick's length in seconds: how far ahead the behaviours look not to overshoot.
    pub dt: f64,
    /// Where the robot is, a map point.
    pub position: Vec2,
    /// Its heading in compass degrees (0 north, 90 east).
    pub heading: f64,
    /// Its top speed now (its vehicle's, capped by the mission's MaxVelocity).
    pub max_speed: f64,
    /// Fuel left, as a fraction of a full tank.
    pub fuel: f64,
    /// The objects its sensors see, nearest first.
    pub objects: Vec<Seen>,
    /// Obstacles close by (land, other robots), each a centre (a map point) and a radius (map
    /// units).
    pub obstacles: Vec<(Vec2, f64)>,
    /// The object it carries since a PickUp, if any.
    pub holding: Option<Seen>,
    /// The results of object tests it asked for: object id and whether it came out positive.
    pub test_results: Vec<(String, bool)>,
    /// What its self-monitoring reports wrong; empty for a sound robot.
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
        // The last two classes met. While `objects` is borrowed every class text in it is
        // alive, so one address is one text: the memo cannot mistake one class for another.
        let mut memo = [ClassMatch { text: std::ptr::null(), len: 0, matched: false }; 2];
        objects.iter().filter(move |o| {
            let (text, len) = (o.class.as_ptr(), o.class.len());
            if let Some(m) = memo.iter().find(|m| m.text == text && m.len == len) {
                return m.matched;
            }
            let matched = self.matches(&o.class);
            memo[1] = memo[0];
            memo[0] = ClassMatch { text, len, matched };
            matched
        })
    }
}

/// Whether a class text, known by its address and length, is in a set.
#[derive(Debug, Clone, Copy)]
struct ClassMatch {
    text: *const u8,
    len: usize,
    matched: bool,
}

/// Something a robot does beyond moving.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Action {
    /// Pick up the object.
    PickUp {
        /// The object's world id ([`Seen::id`]).
        object: String,
    },
    /// Release what it holds.
    Drop,
    /// Put the held explosive in the disposal container.
    PutInEod,
    /// Neutralise the object (a mine); it takes `duration` seconds of staying by it.
    Neutralize {
        /// The object's world id ([`Seen::id`]).
        object: String,
        /// Seconds the robot must stay by it; 0 for at once (TerminateObject).
        duration: f64,
    },
    /// Test the object; the result comes back in [`Perception::test_results`].
    Test {
        /// The object's world id ([`Seen::id`]).
        object: String,
        /// The test's name as the state's `test` parameter gives it (`radiation`).
        test: String,
    },
    /// Raise an alert to the operator.
    Alert {
        /// The state's `alert_subject`.
        subject: String,
        /// The state's `alert_message`.
        message: String,
    },
    /// Send a message to the operator's console.
    NotifyOperator {
        /// The state's `notify_message`.
        message: String,
    },
    /// End this robot's mission: it stops, and its executor with it.
    TerminateRobot,
    /// End the whole team's mission: the world ends the run (and this robot's executor stops).
    TerminateMission,
}

/// What the robot does this tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// The velocity to move at, map units per second (already within the top speed).
    pub velocity: Vec2,
    /// Actions to take this tick, in the order the behaviour gave them.
    pub actions: Vec<Action>,
}

/// A message between robots that is not part of a Contract Net conversation: a broadcast
/// notification (MissionLab's NotifyRobots), with the location of an object where it gives one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Notice {
    /// The sender's robot id.
    pub from: String,
    /// The message: the state's `notify_message`, `ObjectLocation` when it carries an object,
    /// or (posted by a robot to itself) a task run's `NAME completed.` or `NAME reneged.`.
    pub text: String,
    /// An object's class and location, for NotifyRobots_ObjectLocation.
    pub object: Option<(String, Vec2)>,
}

/// What the robot's mission can use from its sensors now: object classes, each with the
/// farthest distance at which it matters (infinite: as far as the sensors reach). A body may
/// leave out of a perception everything else; the executor never looks at it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Interest(Vec<ClassReach>);

/// One class an interest wants, and how far out.
#[derive(Debug, Clone, PartialEq)]
struct ClassReach {
    /// A [`class_key`], or `*` for every class.
    class: String,
    /// Map units; infinite for as far as the sensors reach.
    radius: f64,
}

impl Interest {
    /// Empties it, keeping its memory (to build this tick's interest in last tick's buffer).
    pub fn rebuild(mut old: Interest) -> Interest {
        old.0.clear();
        old
    }

    /// Adds a class set, wanted within `radius`.
    pub fn add(&mut self, classes: &ClassSet, radius: f64) {
        for k in &classes.0 {
            self.want(k, radius);
        }
    }

    /// Adds everything another interest wants, each class as far out as the farther of the
    /// two wants it.
    pub fn merge(&mut self, other: &Interest) {
        for w in &other.0 {
            self.want(&w.class, w.radius);
        }
    }

    /// Wants class key `class` at least `radius` out.
    fn want(&mut self, class: &str, radius: f64) {
        match self.0.iter_mut().find(|w| w.class == class) {
            Some(w) => w.radius = w.radius.max(radius),
            None => self.0.push(ClassReach { class: class.to_string(), radius }),
        }
    }

    /// How far out a class matters, if it matters at all.
    pub fn radius(&self, class: &str) -> Option<f64> {
        self.0.iter().filter(|w| class_is(class, &w.class)).map(|w| w.radius).reduce(f64::max)
    }

    /// An interest in every class, as far as the sensors reach (for bodies and tests that
    /// want to report everything).
    pub fn everything() -> Interest {
        Interest(vec![ClassReach { class: "*".into(), radius: f64::INFINITY }])
    }

    /// Whether it wants every class as far as the sensors reach ([`Interest::everything`]).
    pub fn is_everything(&self) -> bool {
        self.0.iter().any(|w| w.class == "*")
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
    /// Carries out the tick's command: moves at its velocity for the tick, takes its actions.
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
    /// The robots whose liveliness has gone since the last call, by id: the network's news
    /// (a robot destroyed, its process killed), which reaches every robot running, not the
    /// radio's. The runtime leader's loss starts the failover. None by default.
    fn lost_robots(&mut self) -> Vec<String> {
        Vec::new()
    }
}

/// A radio for one tick as plain buffers: what arrived, handed over as the tick asks for it,
/// and what the tick sent, for the body's owner (a world, a robot process) to carry.
#[derive(Debug, Default)]
pub struct Mailbox {
    /// The notices that arrived for the tick, emptied when the executor receives them.
    pub inbox: Vec<Notice>,
    /// The notices the tick broadcast, for the owner to deliver to the robots in range.
    pub outbox: Vec<Notice>,
    /// The Contract Net messages that arrived for the tick, emptied when the executor receives
    /// them.
    pub cnp_inbox: Vec<armada_cnp::Message>,
    /// The Contract Net messages the tick sent, for the owner to deliver to their receivers.
    pub cnp_outbox: Vec<armada_cnp::Message>,
    /// The robots whose liveliness went since the last tick (see [`Comms::lost_robots`]),
    /// emptied when the executor takes them.
    pub lost: Vec<String>,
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
    fn lost_robots(&mut self) -> Vec<String> {
        std::mem::take(&mut self.lost)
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
