//! What goes on the wire: one envelope for every message (its kind, its sender's robot id,
//! the sender's life and the message's number in it, the payload, and with a mission key an
//! HMAC-SHA256 tag), and the payloads: Contract Net messages in armada-cnp's versioned binary
//! encoding, the rest as JSON.
//!
//! The envelope, version 1, little-endian:
//!
//! ```text
//! "ARMN" | version u8 = 1 | kind u8 | flags u8 (bit 0: tagged) | sender length u8 | sender (UTF-8)
//!        | life u64 | number u64 | payload length u32 | payload | tag [32] (when tagged)
//! ```
//!
//! The tag is HMAC-SHA256 under the mission key over the key expression the message is
//! published on and every byte before the tag, so a message moved to another key, altered, or
//! made without the key fails. The life (the sender process's start time in nanoseconds) and
//! the number are the replay counter: see [`crate::auth::ReplayGuard`].

use crate::auth::MissionKey;
use crate::log::DropKind;
use armada_runtime::Event;
/// The runtime's types a frame and a report carry (for drivers written against this crate).
pub use armada_runtime::world::{Action, Command, Perception};
use serde::{Deserialize, Serialize};

/// The envelope's first bytes.
pub const MAGIC: [u8; 4] = *b"ARMN";
/// The envelope's version.
pub const VERSION: u8 = 1;
const TAG_LEN: usize = 32;

/// What a message carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// A Contract Net message (armada-cnp's binary encoding).
    Cnp = 1,
    /// A robot's broadcast notice ([`armada_runtime::Notice`], JSON).
    Notice = 2,
    /// A tick's perception for a robot ([`Frame`], JSON).
    Frame = 3,
    /// A robot's answer to a frame, or its readiness ([`Uplink`], JSON).
    Uplink = 4,
    /// A robot's pose and state ([`Telemetry`], JSON).
    Telemetry = 5,
    /// The world's state ([`Status`], JSON).
    Status = 6,
    /// A benchmark's probe (opaque).
    Probe = 7,
}

impl Kind {
    fn from_u8(b: u8) -> Option<Kind> {
        Some(match b {
            1 => Kind::Cnp,
            2 => Kind::Notice,
            3 => Kind::Frame,
            4 => Kind::Uplink,
            5 => Kind::Telemetry,
            6 => Kind::Status,
            7 => Kind::Probe,
            _ => return None,
        })
    }
}

/// One message as sent.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Envelope {
    /// What it carries.
    pub kind: Kind,
    /// Its sender's robot id (`world` for the world).
    pub sender: String,
    /// The sender's life (see [`Stamp::life`]).
    pub life: u64,
    /// Its number in that life, from 1.
    pub seq: u64,
    /// What [`Envelope::kind`] says it carries, encoded; at most 4 GiB.
    pub payload: Vec<u8>,
}

/// Why bytes are not a message this process takes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// Too short, or a length that runs past the end.
    #[error("truncated: {0}")]
    Truncated(&'static str),
    /// Not an armada envelope.
    #[error("not an armada message (expected the bytes ARMN first)")]
    Magic,
    /// A version this process does not speak.
    #[error("expected envelope version {VERSION}, found {0}")]
    Version(u8),
    /// A kind byte this version does not know (a newer sender's, or garbage).
    #[error("expected a message kind 1 to 7, found {0}")]
    Kind(u8),
    /// The sender is not UTF-8.
    #[error("the sender's id is not UTF-8")]
    Sender,
    /// Bytes after the message.
    #[error("{0} bytes after the message")]
    Trailing(usize),
    /// No tag, and the mission has a key.
    #[error("not authenticated (the mission has a key, the message has no tag)")]
    Untagged,
    /// A tag that does not hold.
    #[error("its tag does not hold (made without the mission key, or altered)")]
    BadTag,
}

impl WireError {
    /// How the log groups a message dropped for this error.
    pub fn drop_kind(&self) -> DropKind {
        match self {
            WireError::Version(_) => DropKind::Version,
            WireError::Untagged => DropKind::Untagged,
            WireError::BadTag => DropKind::BadTag,
            WireError::Truncated(_)
            | WireError::Magic
            | WireError::Kind(_)
            | WireError::Sender
            | WireError::Trailing(_) => DropKind::NotArmada,
        }
    }
}

/// Encodes a message published on `key_expr`, tagged when there is a key.
pub fn encode(env: &Envelope, key_expr: &str, key: Option<&MissionKey>) -> Vec<u8> {
    let sender = env.sender.as_bytes();
    // Teams refuse longer ids (armada_mission::team::MAX_ROBOT_ID_BYTES); the cut keeps the
    // length byte true for any other sender.
    let sender = &sender[..sender.len().min(armada_mission::team::MAX_ROBOT_ID_BYTES)];
    let mut out = Vec::with_capacity(4 + 4 + sender.len() + 20 + env.payload.len() + TAG_LEN);
    out.extend_from_slice(&MAGIC);
    out.push(VERSION);
    out.push(env.kind as u8);
    out.push(u8::from(key.is_some()));
    out.push(sender.len() as u8);
    out.extend_from_slice(sender);
    out.extend_from_slice(&env.life.to_le_bytes());
    out.extend_from_slice(&env.seq.to_le_bytes());
    out.extend_from_slice(&(env.payload.len() as u32).to_le_bytes());
    out.extend_from_slice(&env.payload);
    if let Some(k) = key {
        let tag = k.tag(key_expr, &out);
        out.extend_from_slice(&tag);
    }
    out
}

/// Decodes a message that arrived on `key_expr`. With a key, a message without a tag or with
/// a tag that does not hold is refused; without one, a tag is not checked.
pub fn decode(bytes: &[u8], key_expr: &str, key: Option<&MissionKey>) -> Result<Envelope, WireError> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(4, "the header")? != MAGIC {
        return Err(WireError::Magic);
    }
    let version = r.u8("the version")?;
    if version != VERSION {
        return Err(WireError::Version(version));
    }
    let kind = r.u8("the kind")?;
    let kind = Kind::from_u8(kind).ok_or(WireError::Kind(kind))?;
    let tagged = r.u8("the flags")? & 1 == 1;
    let n = r.u8("the sender's length")? as usize;
    let sender = std::str::from_utf8(r.take(n, "the sender")?).map_err(|_| WireError::Sender)?.to_string();
    let life = u64::from_le_bytes(r.array("the life")?);
    let seq = u64::from_le_bytes(r.array("the number")?);
    let len = u32::from_le_bytes(r.array("the payload's length")?) as usize;
    let payload = r.take(len, "the payload")?.to_vec();
    let body_end = r.at;
    if tagged {
        let tag = r.take(TAG_LEN, "the tag")?;
        if let Some(k) = key {
            if !k.verify(key_expr, &bytes[..body_end], tag) {
                return Err(WireError::BadTag);
            }
        }
    } else if key.is_some() {
        return Err(WireError::Untagged);
    }
    if r.at != bytes.len() {
        return Err(WireError::Trailing(bytes.len() - r.at));
    }
    Ok(Envelope { kind, sender, life, seq, payload })
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], WireError> {
        let end =
            self.at.checked_add(n).filter(|e| *e <= self.bytes.len()).ok_or(WireError::Truncated(what))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self, what: &'static str) -> Result<u8, WireError> {
        Ok(self.take(1, what)?[0])
    }
    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], WireError> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
}

/// A message's stamp: its sender's life and its number in that life (the sender is known
/// from where the stamp is). On the wire, the pair `[life, number]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(from = "(u64, u64)", into = "(u64, u64)")]
pub struct Stamp {
    /// The sender process's start, nanoseconds since 1970 (a restart has a later one).
    pub life: u64,
    /// The message's number in that life, from 1.
    pub seq: u64,
}

impl From<(u64, u64)> for Stamp {
    fn from((life, seq): (u64, u64)) -> Stamp {
        Stamp { life, seq }
    }
}

impl From<Stamp> for (u64, u64) {
    fn from(s: Stamp) -> (u64, u64) {
        (s.life, s.seq)
    }
}

/// A Contract Net message a robot sent in a tick. On the wire, the pair
/// `[[life, number], [agent ids]]`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "(Stamp, Vec<u32>)", into = "(Stamp, Vec<u32>)")]
pub struct SentCnp {
    /// The message's stamp.
    pub stamp: Stamp,
    /// Its receivers' Contract Net agent ids, in the message's order.
    pub receivers: Vec<u32>,
}

impl From<(Stamp, Vec<u32>)> for SentCnp {
    fn from((stamp, receivers): (Stamp, Vec<u32>)) -> SentCnp {
        SentCnp { stamp, receivers }
    }
}

impl From<SentCnp> for (Stamp, Vec<u32>) {
    fn from(s: SentCnp) -> (Stamp, Vec<u32>) {
        (s.stamp, s.receivers)
    }
}

/// A message by reference: its sender, the sender's life, its number.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Ref {
    /// The sender's robot id.
    pub from: String,
    /// The sender's life (see [`Stamp::life`]).
    pub life: u64,
    /// The message's number in that life.
    pub seq: u64,
}

/// One tick for one robot: what the world (or the robot's own drivers) gives its FSA.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// The tick's number (increasing; a frame number seen again is a resend).
    pub step: u64,
    /// The mission time, seconds.
    pub t: f64,
    /// What the robot perceives (everything its sensors reach: the robot keeps what its
    /// FSA's interest asks for).
    pub perception: Perception,
    /// From a lockstep world: which messages to hand the FSA now. Without it (a robot's own
    /// drivers), the FSA gets every message that has arrived.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lockstep: Option<Lockstep>,
}

/// What a lockstep world adds to a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lockstep {
    /// The run's seed.
    pub seed: u64,
    /// The mission's digest ([`crate::MissionSpec::digest`]): a robot on another plan stops.
    pub digest: String,
    /// The notices to hand over now, in order.
    pub notices: Vec<Ref>,
    /// The Contract Net messages to hand over now, in order.
    pub cnp: Vec<Ref>,
}

/// What a robot sends back on its command key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Uplink {
    /// The robot process is up and reaches every other process of the mission.
    Ready {
        /// The seed it runs (the world must run the same).
        seed: u64,
        /// Its mission's digest ([`crate::MissionSpec::digest`]).
        digest: String,
    },
    /// Its answer to a frame.
    Tick(Report),
}

/// A robot's answer to a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The number of the frame it answers ([`Frame::step`]).
    pub step: u64,
    /// The command: the velocity to move at and the actions to take.
    pub command: Command,
    /// What its FSA did this tick, in order.
    pub events: Vec<Event>,
    /// The notices it broadcast this tick, in order.
    pub notices: Vec<Stamp>,
    /// The Contract Net messages it sent this tick, in order.
    pub cnp: Vec<SentCnp>,
    /// Its states, outermost first.
    pub state: Vec<String>,
    /// The tasks whose contracts it holds, by the leader's task ids.
    pub contracts: Vec<u32>,
    /// Whether its FSA has reached its end.
    pub finished: bool,
}

/// A robot's telemetry, each tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// The mission time of the tick, seconds.
    pub t: f64,
    /// Where it is, map units.
    pub position: [f64; 2],
    /// Its heading in compass degrees.
    pub heading: f64,
    /// Fuel left, as a fraction of a full tank.
    pub fuel: f64,
    /// Its states, outermost first.
    pub state: Vec<String>,
    /// The tasks whose contracts it holds, by the leader's task ids.
    pub contracts: Vec<u32>,
}

/// Where a run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Waiting for the robot processes.
    Waiting,
    /// Stepping: every robot process ready, or the start's wait over.
    Running,
    /// Over: robot processes may stop.
    Over,
}

/// The world's state, on the status key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// Where the run stands.
    pub phase: Phase,
    /// Its seed: a robot process started with another one stops.
    pub seed: u64,
    /// Its mission's digest ([`crate::MissionSpec::digest`]).
    pub digest: String,
    /// The mission time, seconds.
    pub t: f64,
    /// A line about it (the outcome, once over).
    pub summary: String,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn env() -> Envelope {
        Envelope { kind: Kind::Cnp, sender: "usv1".into(), life: 7, seq: 42, payload: vec![1, 2, 3] }
    }

    #[test]
    fn envelopes_round_trip_with_and_without_a_key() {
        let k = MissionKey::new("a mission key here").unwrap();
        for key in [None, Some(&k)] {
            let bytes = encode(&env(), "armada/m/cfp", key);
            assert_eq!(decode(&bytes, "armada/m/cfp", key), Ok(env()));
        }
    }

    #[test]
    fn with_a_key_untagged_forged_altered_or_moved_messages_are_refused() {
        let k = MissionKey::new("a mission key here").unwrap();
        let plain = encode(&env(), "armada/m/cfp", None);
        assert_eq!(decode(&plain, "armada/m/cfp", Some(&k)), Err(WireError::Untagged));
        let forged = encode(&env(), "armada/m/cfp", Some(&MissionKey::new("not the mission key").unwrap()));
        assert_eq!(decode(&forged, "armada/m/cfp", Some(&k)), Err(WireError::BadTag));
        let mut altered = encode(&env(), "armada/m/cfp", Some(&k));
        altered[9] ^= 1;
        assert_eq!(decode(&altered, "armada/m/cfp", Some(&k)), Err(WireError::BadTag));
        let good = encode(&env(), "armada/m/cfp", Some(&k));
        assert_eq!(decode(&good, "armada/m/robot/usv2/inbox", Some(&k)), Err(WireError::BadTag));
    }

    #[test]
    fn malformed_bytes_say_what_is_wrong() {
        let bytes = encode(&env(), "k", None);
        assert_eq!(decode(&bytes[..10], "k", None), Err(WireError::Truncated("the sender")));
        assert_eq!(decode(b"XXXX", "k", None), Err(WireError::Magic));
        let mut v = bytes.clone();
        v[4] = 9;
        assert_eq!(decode(&v, "k", None), Err(WireError::Version(9)));
        let mut v = bytes.clone();
        v.push(0);
        assert_eq!(decode(&v, "k", None), Err(WireError::Trailing(1)));
        for n in 0..bytes.len() {
            assert!(decode(&bytes[..n], "k", None).is_err(), "truncated at {n}");
        }
    }

    #[test]
    fn a_report_names_its_messages_as_pairs_of_life_and_number_on_the_wire() {
        let up = Uplink::Tick(Report {
            step: 3,
            command: Command::default(),
            events: Vec::new(),
            notices: vec![Stamp { life: 1, seq: 2 }],
            cnp: vec![SentCnp { stamp: Stamp { life: 1, seq: 3 }, receivers: vec![0, 2] }],
            state: vec!["a".into()],
            contracts: vec![1],
            finished: false,
        });
        let text = serde_json::to_string(&up).unwrap();
        assert_eq!(serde_json::from_str::<Uplink>(&text).unwrap(), up);
        let command = serde_json::to_string(&Command::default()).unwrap();
        assert_eq!(
            text,
            format!(
                "{{\"type\":\"tick\",\"step\":3,\"command\":{command},\"events\":[],\"notices\":[[1,2]],\"cnp\":[[[1,3],[0,2]]],\"state\":[\"a\"],\"contracts\":[1],\"finished\":false}}"
            )
        );
    }

    #[test]
    fn reports_carry_every_event_kind_through_json() {
        use super::Action;
        use armada_runtime::{CnpEvent, Notice};
        let events = vec![
            Event::Action(Action::Drop),
            Event::Action(Action::Neutralize { object: "m1".into(), duration: 3.0 }),
            Event::Broadcast(Notice { from: "a".into(), text: "x".into(), object: None }),
            Event::Cnp(CnpEvent::Bid { task: 1, round: 0, bid: Some(0.5), refused: None }),
            Event::Cnp(CnpEvent::Injected { task: 1, name: "T".into(), at: Some([1.0, 2.0]) }),
            Event::Finished { state: "s".into() },
        ];
        let up = Uplink::Tick(Report {
            step: 3,
            command: Command::default(),
            events,
            notices: vec![Stamp { life: 1, seq: 2 }],
            cnp: vec![SentCnp { stamp: Stamp { life: 1, seq: 3 }, receivers: vec![0, 2] }],
            state: vec!["a".into()],
            contracts: vec![1],
            finished: false,
        });
        let text = serde_json::to_string(&up).unwrap();
        assert_eq!(serde_json::from_str::<Uplink>(&text).unwrap(), up, "{text}");
    }
}
