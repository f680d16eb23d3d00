//! The one encoding of a [`Message`], versioned: a compact binary form and JSON.
//!
//! Binary (version 2): the version byte, the performative's code, then the envelope
//! (sender; the receivers, counted; the conversation's initiator, task and round; a flags byte
//! saying which of reply-with, in-reply-to and reply-by follow) and the content. Whole numbers
//! are LEB128 varints written in their shortest form, reals are IEEE-754 doubles little-endian,
//! text is a counted UTF-8 string. The decoder accepts only what the encoder writes: shortest
//! varints, known codes, zero unused flag bits, finite reals, sound content (a bid in (0, 1],
//! a refusal that names a constraint) and no trailing bytes; so `encode(decode(b)) == b`
//! whenever `decode(b)` succeeds. A count is checked against the bytes left before anything is
//! allocated for it.
//!
//! JSON: `{"version": 2, "sender": ..., "receivers": [...], "conversation": {...}, ...,
//! "body": {"performative": "propose", "content": {...}}}`, checked as soundly.

use crate::bid::{Bid, BidTerms, Terms};
use crate::id::{AgentId, TaskId};
use crate::message::{
    Body, ConversationId, FailureContent, Message, MessageId, Performative, Receivers, RejectReason, Report,
    Sighting,
};
use crate::task::{ConstraintSet, Environment, Refusal, Requirements, SensorSet, TaskSpec};
use crate::time::Instant;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The version of both encodings.
///
/// Version 2 added the challenge inform, the yielded failure and a renege's sighting of a
/// moving target; robots of one mission must run the same version.
pub const VERSION: u8 = 2;

/// A message could not be decoded: where, and what was wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The input is empty.
    #[error("expected a message, found no bytes")]
    Empty,
    /// The input is of another version.
    #[error("this armada reads CNP messages of version {VERSION}, found version {found}")]
    Version {
        /// The version the first byte (or varint) says; this armada reads only [`VERSION`].
        found: u64,
    },
    /// The input ends early.
    #[error("byte {at}: expected {expected}, found the end of the message")]
    UnexpectedEnd {
        /// The byte offset, from 0, where more was expected (the input's length).
        at: usize,
        /// The part of the message that was to come there: `the sender`, `a receiver` ...
        expected: &'static str,
    },
    /// A value is not one the encoder writes.
    #[error("byte {at}: expected {expected}, found {found}")]
    Invalid {
        /// The byte offset, from 0, where the value starts (0 for a message whose parts are
        /// each sound but which is not as a whole).
        at: usize,
        /// The values the encoder writes there: `a performative code from 0 to 8` ...
        expected: &'static str,
        /// The value read, described: `9`, `bits 0x0`, `a number not in its shortest form` ...
        found: String,
    },
    /// Bytes follow the message.
    #[error("byte {at}: expected the end of the message, found {count} more bytes")]
    Trailing {
        /// The byte offset, from 0, of the first byte past the message.
        at: usize,
        /// How many bytes follow it (at least one).
        count: usize,
    },
    /// The JSON form could not be read.
    #[error("{line}:{column}: {message}")]
    Json {
        /// The line, from 1 (1 for a message unsound as a whole).
        line: usize,
        /// The column, from 1, as serde_json counts it.
        column: usize,
        /// serde_json's message without its place, or what a sound message needs.
        message: String,
    },
}

// --- binary: writing --------------------------------------------------------------------------

/// The message in the binary form.
pub fn encode(msg: &Message) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    encode_into(msg, &mut out);
    out
}

/// Appends the message's binary form to `out`.
pub fn encode_into(msg: &Message, out: &mut Vec<u8>) {
    let mut w = Writer { out };
    w.byte(VERSION);
    w.byte(perf_code(msg.performative()));
    w.varint(u64::from(msg.sender.0));
    let receivers = msg.receivers.as_slice();
    w.varint(receivers.len() as u64);
    for r in receivers {
        w.varint(u64::from(r.0));
    }
    w.varint(u64::from(msg.conversation.initiator.0));
    w.varint(u64::from(msg.conversation.task.0));
    w.varint(u64::from(msg.conversation.round));
    let flags = u8::from(msg.reply_with.is_some())
        | u8::from(msg.in_reply_to.is_some()) << 1
        | u8::from(msg.reply_by.is_some()) << 2;
    w.byte(flags);
    if let Some(MessageId(id)) = msg.reply_with {
        w.varint(id.get());
    }
    if let Some(MessageId(id)) = msg.in_reply_to {
        w.varint(id.get());
    }
    if let Some(Instant(t)) = msg.reply_by {
        w.varint(t);
    }
    match &msg.body {
        Body::Cfp(task) | Body::AcceptProposal(task) => w.task(task),
        Body::Propose(bid) => w.bid(bid),
        Body::Refuse(r) => w.varint(u64::from(r.unmet.bits())),
        Body::RejectProposal(reason) => w.byte(reject_code(*reason)),
        Body::Inform(report) => match report {
            Report::Done => w.byte(0),
            Report::Result(text) => {
                w.byte(1);
                w.string(text);
            }
            Report::Progress => w.byte(2),
            Report::Challenge(bid) => {
                w.byte(3);
                w.bid(bid);
            }
            Report::Holding(task) => {
                w.byte(4);
                w.task(task);
            }
        },
        Body::Failure(f) => match f.as_ref() {
            FailureContent::Renege { needs, reason, target } => {
                // Kind 2 is a renege that says where the moving target was.
                w.byte(if target.is_some() { 2 } else { 0 });
                w.requirements(needs);
                w.string(reason);
                if let Some(t) = target {
                    w.point(t.location);
                    w.point(t.velocity);
                }
            }
            FailureContent::Lapsed => w.byte(1),
            FailureContent::Yielded { reason } => {
                w.byte(3);
                w.string(reason);
            }
        },
        Body::Cancel => {}
        Body::NotUnderstood(text) => w.string(text),
    }
}

struct Writer<'a> {
    out: &'a mut Vec<u8>,
}

impl Writer<'_> {
    fn byte(&mut self, b: u8) {
        self.out.push(b);
    }

    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.out.push((v as u8 & 0x7f) | 0x80);
            v >>= 7;
        }
        self.out.push(v as u8);
    }

    fn real(&mut self, x: f64) {
        self.out.extend_from_slice(&x.to_le_bytes());
    }

    fn string(&mut self, s: &str) {
        self.varint(s.len() as u64);
        self.out.extend_from_slice(s.as_bytes());
    }

    fn point(&mut self, p: [f64; 2]) {
        self.real(p[0]);
        self.real(p[1]);
    }

    fn requirements(&mut self, r: &Requirements) {
        let flags = u8::from(r.environment.is_some())
            | u8::from(r.stealthy) << 1
            | u8::from(r.window.is_some()) << 2
            | u8::from(r.min_speed.is_some()) << 3
            | u8::from(r.min_range.is_some()) << 4;
        self.byte(flags);
        self.varint(u64::from(r.sensors.bits()));
        if let Some(e) = r.environment {
            self.byte(env_code(e));
        }
        if let Some(wnd) = r.window {
            self.point(wnd);
        }
        if let Some(s) = r.min_speed {
            self.real(s);
        }
        if let Some(m) = r.min_range {
            self.real(m);
        }
    }

    fn task(&mut self, t: &TaskSpec) {
        self.varint(u64::from(t.id.0));
        self.string(&t.name);
        self.byte(u8::from(t.location.is_some()) | u8::from(t.velocity.is_some()) << 1);
        if let Some(p) = t.location {
            self.point(p);
        }
        if let Some(v) = t.velocity {
            self.point(v);
        }
        self.requirements(&t.requirements);
        self.varint(t.excluded.len() as u64);
        for a in &t.excluded {
            self.varint(u64::from(a.0));
        }
    }

    fn bid(&mut self, b: &Bid) {
        self.real(b.value);
        match &b.terms {
            Terms::External => self.byte(0),
            Terms::Computed(t) => {
                self.byte(1);
                self.real(t.distance);
                self.real(t.time);
                self.byte(u8::from(t.intercept));
                self.real(t.fuel_on_arrival);
                self.real(t.time_score);
                self.real(t.time_weight);
            }
        }
    }
}

fn perf_code(p: Performative) -> u8 {
    Performative::ALL.iter().position(|x| *x == p).unwrap_or(0) as u8
}

const REJECT_REASONS: [RejectReason; 5] = [
    RejectReason::Outbid,
    RejectReason::Late,
    RejectReason::NotAddressed,
    RejectReason::Revised,
    RejectReason::Closed,
];

fn reject_code(r: RejectReason) -> u8 {
    REJECT_REASONS.iter().position(|x| *x == r).unwrap_or(0) as u8
}

fn env_code(e: Environment) -> u8 {
    Environment::ALL.iter().position(|x| *x == e).unwrap_or(0) as u8
}

// --- binary: reading --------------------------------------------------------------------------

/// The message of a binary form.
pub fn decode(bytes: &[u8]) -> Result<Message, DecodeError> {
    if bytes.is_empty() {
        return Err(DecodeError::Empty);
    }
    let mut r = Reader { bytes, at: 0 };
    r.version()?;
    let perf = r.performative()?;
    let sender = AgentId(r.u32("the sender")?);
    let receivers = r.receivers()?;
    let conversation = r.conversation()?;
    let flags = r.flags("the envelope flags", 0b111)?;
    let reply_with = if flags & 1 != 0 { Some(r.message_id("reply-with")?) } else { None };
    let in_reply_to = if flags & 2 != 0 { Some(r.message_id("in-reply-to")?) } else { None };
    let reply_by = if flags & 4 != 0 { Some(Instant(r.varint("reply-by")?)) } else { None };
    let body = r.body(perf)?;
    if r.at < bytes.len() {
        return Err(DecodeError::Trailing { at: r.at, count: bytes.len() - r.at });
    }
    let msg = Message { sender, receivers, conversation, reply_with, in_reply_to, reply_by, body };
    if !msg.is_sound() {
        // Every part is checked as it is read; this is the last line of defence.
        return Err(DecodeError::Invalid {
            at: 0,
            expected: "a sound message",
            found: "an unsound one".into(),
        });
    }
    Ok(msg)
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    /// The version, which must be this armada's.
    fn version(&mut self) -> Result<(), DecodeError> {
        let version = self.varint("the version")?;
        if version != u64::from(VERSION) {
            return Err(DecodeError::Version { found: version });
        }
        Ok(())
    }

    fn performative(&mut self) -> Result<Performative, DecodeError> {
        let at = self.at;
        let code = self.byte("a performative")?;
        Performative::ALL.get(code as usize).copied().ok_or_else(|| DecodeError::Invalid {
            at,
            expected: "a performative code from 0 to 8",
            found: code.to_string(),
        })
    }

    /// The receivers, counted; at least one.
    fn receivers(&mut self) -> Result<Receivers, DecodeError> {
        let count_at = self.at;
        let count = self.count("the number of receivers")?;
        if count == 0 {
            return Err(DecodeError::Invalid {
                at: count_at,
                expected: "at least one receiver",
                found: "0".into(),
            });
        }
        let mut receivers = Vec::with_capacity(count);
        for _ in 0..count {
            receivers.push(AgentId(self.u32("a receiver")?));
        }
        Ok(Receivers::of(receivers))
    }

    fn conversation(&mut self) -> Result<ConversationId, DecodeError> {
        Ok(ConversationId {
            initiator: AgentId(self.u32("the conversation's initiator")?),
            task: TaskId(self.u32("the conversation's task")?),
            round: self.u32("the conversation's round")?,
        })
    }

    /// The content the performative carries.
    fn body(&mut self, perf: Performative) -> Result<Body, DecodeError> {
        Ok(match perf {
            Performative::Cfp => Body::Cfp(Arc::new(self.task()?)),
            Performative::AcceptProposal => Body::AcceptProposal(Arc::new(self.task()?)),
            Performative::Propose => Body::Propose(self.bid()?),
            Performative::Refuse => Body::Refuse(self.refusal()?),
            Performative::RejectProposal => Body::RejectProposal(self.reject_reason()?),
            Performative::Inform => Body::Inform(self.report()?),
            Performative::Failure => Body::Failure(Box::new(self.failure()?)),
            Performative::Cancel => Body::Cancel,
            Performative::NotUnderstood => Body::NotUnderstood(self.string("the reason")?),
        })
    }

    fn refusal(&mut self) -> Result<Refusal, DecodeError> {
        let at = self.at;
        let bits = self.varint("the constraints refused")?;
        let unmet = u32::try_from(bits)
            .ok()
            .and_then(ConstraintSet::from_bits)
            .filter(|s| !s.is_empty())
            .ok_or_else(|| DecodeError::Invalid {
                at,
                expected: "a non-empty set of known constraints",
                found: format!("bits {bits:#x}"),
            })?;
        Ok(Refusal { unmet })
    }

    fn reject_reason(&mut self) -> Result<RejectReason, DecodeError> {
        let at = self.at;
        let c = self.byte("a rejection reason")?;
        REJECT_REASONS.get(c as usize).copied().ok_or_else(|| DecodeError::Invalid {
            at,
            expected: "a rejection reason code from 0 to 4",
            found: c.to_string(),
        })
    }

    fn report(&mut self) -> Result<Report, DecodeError> {
        let at = self.at;
        match self.byte("an inform kind")? {
            0 => Ok(Report::Done),
            1 => Ok(Report::Result(self.string("the result")?)),
            2 => Ok(Report::Progress),
            3 => Ok(Report::Challenge(self.bid()?)),
            4 => Ok(Report::Holding(Arc::new(self.task()?))),
            c => Err(DecodeError::Invalid {
                at,
                expected: "an inform kind 0 (done), 1 (result), 2 (progress), 3 (challenge) or 4 (holding)",
                found: c.to_string(),
            }),
        }
    }

    fn failure(&mut self) -> Result<FailureContent, DecodeError> {
        let at = self.at;
        match self.byte("a failure kind")? {
            kind @ (0 | 2) => {
                let needs = self.requirements()?;
                let reason = self.string("the renege's reason")?;
                let target = if kind == 2 {
                    let location = self.point("the target's location")?;
                    let velocity = self.point("the target's velocity")?;
                    Some(Sighting { location, velocity })
                } else {
                    None
                };
                Ok(FailureContent::Renege { needs, reason, target })
            }
            1 => Ok(FailureContent::Lapsed),
            3 => Ok(FailureContent::Yielded { reason: self.string("the reason")? }),
            c => Err(DecodeError::Invalid {
                at,
                expected: "a failure kind 0 (renege), 1 (lapsed), 2 (renege with the target) or 3 (yielded)",
                found: c.to_string(),
            }),
        }
    }

    fn left(&self) -> usize {
        self.bytes.len() - self.at
    }

    fn byte(&mut self, expected: &'static str) -> Result<u8, DecodeError> {
        let b = *self.bytes.get(self.at).ok_or(DecodeError::UnexpectedEnd { at: self.at, expected })?;
        self.at += 1;
        Ok(b)
    }

    fn flags(&mut self, expected: &'static str, allowed: u8) -> Result<u8, DecodeError> {
        let at = self.at;
        let f = self.byte(expected)?;
        if f & !allowed != 0 {
            return Err(DecodeError::Invalid { at, expected, found: format!("unknown flag bits {f:#04x}") });
        }
        Ok(f)
    }

    fn boolean(&mut self, expected: &'static str) -> Result<bool, DecodeError> {
        let at = self.at;
        match self.byte(expected)? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(DecodeError::Invalid { at, expected, found: format!("byte {b} (not 0 or 1)") }),
        }
    }

    fn varint(&mut self, expected: &'static str) -> Result<u64, DecodeError> {
        let start = self.at;
        let mut v: u64 = 0;
        for i in 0..10 {
            let b = self.byte(expected)?;
            let part = u64::from(b & 0x7f);
            if i == 9 && part > 1 {
                return Err(DecodeError::Invalid {
                    at: start,
                    expected,
                    found: "a number over 64 bits".into(),
                });
            }
            v |= part << (7 * i);
            if b & 0x80 == 0 {
                if b == 0 && i > 0 {
                    return Err(DecodeError::Invalid {
                        at: start,
                        expected,
                        found: "a number not in its shortest form".into(),
                    });
                }
                return Ok(v);
            }
        }
        Err(DecodeError::Invalid { at: start, expected, found: "a number over 64 bits".into() })
    }

    fn u32(&mut self, expected: &'static str) -> Result<u32, DecodeError> {
        let at = self.at;
        let v = self.varint(expected)?;
        u32::try_from(v).map_err(|_| DecodeError::Invalid {
            at,
            expected,
            found: format!("{v} (over 32 bits)"),
        })
    }

    fn message_id(&mut self, expected: &'static str) -> Result<MessageId, DecodeError> {
        let at = self.at;
        let v = self.varint(expected)?;
        MessageId::new(v).ok_or(DecodeError::Invalid {
            at,
            expected,
            found: "0 (message ids start at 1)".into(),
        })
    }

    /// A count of things of at least one byte each: no more than the bytes left.
    fn count(&mut self, expected: &'static str) -> Result<usize, DecodeError> {
        let at = self.at;
        let v = self.varint(expected)?;
        match usize::try_from(v) {
            Ok(n) if n <= self.left() => Ok(n),
            _ => Err(DecodeError::Invalid {
                at,
                expected,
                found: format!("{v}, more than the {} bytes left", self.left()),
            }),
        }
    }

    fn real(&mut self, expected: &'static str) -> Result<f64, DecodeError> {
        let at = self.at;
        let end = at + 8;
        let raw = self.bytes.get(at..end).ok_or(DecodeError::UnexpectedEnd { at, expected })?;
        let mut buf = [0u8; 8];
        buf.copy_from_slice(raw);
        let x = f64::from_le_bytes(buf);
        if !x.is_finite() {
            return Err(DecodeError::Invalid { at, expected, found: format!("{x} (not a finite number)") });
        }
        self.at = end;
        Ok(x)
    }

    fn point(&mut self, expected: &'static str) -> Result<[f64; 2], DecodeError> {
        Ok([self.real(expected)?, self.real(expected)?])
    }

    fn string(&mut self, expected: &'static str) -> Result<String, DecodeError> {
        let n = self.count(expected)?;
        let at = self.at;
        let raw = &self.bytes[at..at + n];
        let s = std::str::from_utf8(raw).map_err(|e| DecodeError::Invalid {
            at: at + e.valid_up_to(),
            expected,
            found: "bytes that are not UTF-8".into(),
        })?;
        self.at += n;
        Ok(s.to_string())
    }

    fn requirements(&mut self) -> Result<Requirements, DecodeError> {
        let flags = self.flags("the requirements' flags", 0b1_1111)?;
        let at = self.at;
        let bits = self.varint("the required sensors")?;
        let sensors = u16::try_from(bits).ok().and_then(SensorSet::from_bits).ok_or_else(|| {
            DecodeError::Invalid { at, expected: "a set of known sensors", found: format!("bits {bits:#x}") }
        })?;
        let environment = if flags & 1 != 0 {
            let at = self.at;
            let c = self.byte("an environment")?;
            Some(*Environment::ALL.get(c as usize).ok_or_else(|| DecodeError::Invalid {
                at,
                expected: "an environment code from 0 to 3",
                found: c.to_string(),
            })?)
        } else {
            None
        };
        let window = if flags & 4 != 0 {
            let at = self.at;
            let w = self.point("a time window")?;
            if !(w[0] >= 0.0 && w[0] <= w[1]) {
                return Err(DecodeError::Invalid {
                    at,
                    expected: "a time window with 0 <= from <= to",
                    found: format!("[{}, {}]", w[0], w[1]),
                });
            }
            Some(w)
        } else {
            None
        };
        let min_speed = if flags & 8 != 0 { Some(self.non_negative("a least speed")?) } else { None };
        let min_range = if flags & 16 != 0 { Some(self.non_negative("a least range")?) } else { None };
        Ok(Requirements { environment, stealthy: flags & 2 != 0, sensors, window, min_speed, min_range })
    }

    fn non_negative(&mut self, expected: &'static str) -> Result<f64, DecodeError> {
        let at = self.at;
        let x = self.real(expected)?;
        if x < 0.0 {
            return Err(DecodeError::Invalid { at, expected, found: format!("{x} (below 0)") });
        }
        Ok(x)
    }

    fn task(&mut self) -> Result<TaskSpec, DecodeError> {
        let id = TaskId(self.u32("the task's id")?);
        let name = self.string("the task's type")?;
        let flags = self.flags("the task's flags", 0b11)?;
        let location = if flags & 1 != 0 { Some(self.point("the task's location")?) } else { None };
        let velocity = if flags & 2 != 0 { Some(self.point("the target's velocity")?) } else { None };
        let requirements = self.requirements()?;
        let n = self.count("the number of excluded robots")?;
        let mut excluded: Vec<AgentId> = Vec::with_capacity(n);
        for _ in 0..n {
            let at = self.at;
            let a = AgentId(self.u32("an excluded robot")?);
            if excluded.last().is_some_and(|last| *last >= a) {
                return Err(DecodeError::Invalid {
                    at,
                    expected: "excluded robots in ascending order",
                    found: format!("{} after {}", a.0, excluded.last().map_or(0, |l| l.0)),
                });
            }
            excluded.push(a);
        }
        Ok(TaskSpec { id, name, location, velocity, requirements, excluded })
    }

    fn bid(&mut self) -> Result<Bid, DecodeError> {
        let at = self.at;
        let value = self.real("a bid")?;
        if !(value > 0.0 && value <= 1.0) {
            return Err(DecodeError::Invalid { at, expected: "a bid in (0, 1]", found: value.to_string() });
        }
        let at = self.at;
        let terms = match self.byte("the bid's terms")? {
            0 => Terms::External,
            1 => Terms::Computed(BidTerms {
                distance: self.real("the distance")?,
                time: self.real("the time")?,
                intercept: self.boolean("whether it intercepts")?,
                fuel_on_arrival: self.real("the fuel on arrival")?,
                time_score: self.real("the time term")?,
                time_weight: self.real("the time weight")?,
            }),
            c => {
                return Err(DecodeError::Invalid {
                    at,
                    expected: "terms 0 (external) or 1 (computed)",
                    found: c.to_string(),
                });
            }
        };
        Ok(Bid { value, terms })
    }
}

// --- JSON -------------------------------------------------------------------------------------

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonMessage {
    version: u64,
    sender: AgentId,
    receivers: Receivers,
    conversation: ConversationId,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reply_with: Option<MessageId>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    in_reply_to: Option<MessageId>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reply_by: Option<Instant>,
    body: Body,
}

/// The message as one line of JSON.
pub fn to_json(msg: &Message) -> String {
    let m = msg.clone();
    let j = JsonMessage {
        version: u64::from(VERSION),
        sender: m.sender,
        receivers: m.receivers,
        conversation: m.conversation,
        reply_with: m.reply_with,
        in_reply_to: m.in_reply_to,
        reply_by: m.reply_by,
        body: m.body,
    };
    // Plain data with string keys and finite numbers (sound messages only): cannot fail.
    #[allow(clippy::expect_used)]
    serde_json::to_string(&j).expect("a message is always representable in JSON")
}

/// The message of a JSON form.
pub fn from_json(text: &str) -> Result<Message, DecodeError> {
    let json_err = |e: serde_json::Error| {
        let msg = e.to_string();
        let message = match msg.rfind(" at line ") {
            Some(i) => msg[..i].to_string(),
            None => msg,
        };
        DecodeError::Json { line: e.line().max(1), column: e.column().max(1), message }
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(json_err)?;
    let version = value.get("version").and_then(serde_json::Value::as_u64);
    match version {
        Some(v) if v == u64::from(VERSION) => {}
        Some(v) => return Err(DecodeError::Version { found: v }),
        None => {
            return Err(DecodeError::Json {
                line: 1,
                column: 1,
                message: "expected a \"version\" number".into(),
            });
        }
    }
    let j: JsonMessage = serde_json::from_value(value).map_err(json_err)?;
    let f = j;
    let msg = Message {
        sender: f.sender,
        receivers: f.receivers,
        conversation: f.conversation,
        reply_with: f.reply_with,
        in_reply_to: f.in_reply_to,
        reply_by: f.reply_by,
        body: f.body,
    };
    if !msg.is_sound() {
        return Err(DecodeError::Json {
            line: 1,
            column: 1,
            message: "expected a sound message (a bid in (0, 1], finite numbers, a refusal naming a constraint, excluded robots in order)".into(),
        });
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

    use super::*;

    /// A message from agent 1 to agent 2, conversation 3/4/round 5, with no envelope options.
    fn message(body: Body) -> Message {
        Message {
            sender: AgentId(1),
            receivers: Receivers::One(AgentId(2)),
            conversation: ConversationId { initiator: AgentId(3), task: TaskId(4), round: 5 },
            reply_with: None,
            in_reply_to: None,
            reply_by: None,
            body,
        }
    }

    /// The binary header of [`message`] with `perf`, up to and including the envelope flags.
    fn header(perf: Performative, flags: u8) -> Vec<u8> {
        vec![VERSION, perf_code(perf), 1, 1, 2, 3, 4, 5, flags]
    }

    fn invalid(bytes: &[u8]) -> (usize, &'static str, String) {
        match decode(bytes) {
            Err(DecodeError::Invalid { at, expected, found }) => (at, expected, found),
            other => panic!("expected an invalid value, got {other:?}"),
        }
    }

    #[test]
    fn varints_are_written_in_their_shortest_form_and_read_back() {
        for (v, len) in [(0u64, 1), (127, 1), (128, 2), (16_383, 2), (16_384, 3), (u64::MAX, 10)] {
            let mut out = Vec::new();
            Writer { out: &mut out }.varint(v);
            assert_eq!(out.len(), len, "{v}");
            let mut r = Reader { bytes: &out, at: 0 };
            assert_eq!(r.varint("a number"), Ok(v));
            assert_eq!(r.at, len);
        }
    }

    #[test]
    fn a_varint_not_in_its_shortest_form_is_refused() {
        let mut r = Reader { bytes: &[0x85, 0x00], at: 0 };
        assert_eq!(
            r.varint("the sender"),
            Err(DecodeError::Invalid {
                at: 0,
                expected: "the sender",
                found: "a number not in its shortest form".into()
            })
        );
    }

    #[test]
    fn a_varint_over_64_bits_is_refused() {
        let bytes = [0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x02];
        let mut r = Reader { bytes: &bytes, at: 0 };
        assert!(
            matches!(r.varint("x"), Err(DecodeError::Invalid { at: 0, found, .. }) if found == "a number over 64 bits")
        );
    }

    #[test]
    fn a_truncated_message_is_refused_naming_the_byte() {
        let bytes = encode(&message(Body::Cancel));
        assert_eq!(bytes, header(Performative::Cancel, 0));
        let err = decode(&bytes[..6]).unwrap_err();
        assert_eq!(err, DecodeError::UnexpectedEnd { at: 6, expected: "the conversation's task" });
        assert_eq!(err.to_string(), "byte 6: expected the conversation's task, found the end of the message");
    }

    #[test]
    fn another_version_is_refused_before_anything_else_is_read() {
        assert_eq!(decode(&[VERSION + 1, 0xff]), Err(DecodeError::Version { found: u64::from(VERSION) + 1 }));
        assert_eq!(decode(&[]), Err(DecodeError::Empty));
    }

    #[test]
    fn a_count_past_the_bytes_left_is_refused_before_anything_is_allocated() {
        let bytes = [VERSION, perf_code(Performative::Cancel), 1, 100, 2];
        assert_eq!(invalid(&bytes), (3, "the number of receivers", "100, more than the 1 bytes left".into()));
        let none = [VERSION, perf_code(Performative::Cancel), 1, 0];
        assert_eq!(invalid(&none), (3, "at least one receiver", "0".into()));
    }

    #[test]
    fn unknown_codes_and_flag_bits_are_refused() {
        assert_eq!(invalid(&[VERSION, 9]), (1, "a performative code from 0 to 8", "9".into()));
        let flags = header(Performative::Cancel, 0b1000);
        assert_eq!(invalid(&flags), (8, "the envelope flags", "unknown flag bits 0x08".into()));
        let mut reason = header(Performative::RejectProposal, 0);
        reason.push(5);
        assert_eq!(invalid(&reason), (9, "a rejection reason code from 0 to 4", "5".into()));
    }

    #[test]
    fn text_that_is_not_utf8_is_refused_at_its_first_bad_byte() {
        let mut bytes = header(Performative::NotUnderstood, 0);
        bytes.extend([3, b'a', 0xff, b'b']);
        assert_eq!(invalid(&bytes), (11, "the reason", "bytes that are not UTF-8".into()));
    }

    #[test]
    fn a_real_that_is_not_finite_is_refused() {
        let mut bytes = header(Performative::Propose, 0);
        bytes.extend(f64::NAN.to_le_bytes());
        let (at, expected, found) = invalid(&bytes);
        assert_eq!((at, found.as_str()), (9, "NaN (not a finite number)"));
        assert!(!expected.is_empty());
    }

    #[test]
    fn a_refusal_must_name_a_known_constraint() {
        let mut bytes = header(Performative::Refuse, 0);
        bytes.push(0);
        assert_eq!(invalid(&bytes), (9, "a non-empty set of known constraints", "bits 0x0".into()));
    }

    #[test]
    fn a_time_window_out_of_order_is_refused() {
        let mut bytes = header(Performative::Failure, 0);
        bytes.extend([0, 0b100, 0]); // a renege; its requirements: a window, no sensors
        bytes.extend(5.0f64.to_le_bytes());
        bytes.extend(1.0f64.to_le_bytes());
        assert_eq!(invalid(&bytes), (12, "a time window with 0 <= from <= to", "[5, 1]".into()));
    }

    #[test]
    fn a_renege_with_a_sighting_round_trips_as_failure_kind_two() {
        let target = Sighting { location: [1.0, 2.0], velocity: [-0.5, 0.25] };
        let needs = Requirements { min_speed: Some(3.0), ..Requirements::default() };
        let content = FailureContent::Renege { needs, reason: "lost it".into(), target: Some(target) };
        let m = message(Body::Failure(Box::new(content)));
        let bytes = encode(&m);
        assert_eq!(bytes[9], 2, "the failure kind of a renege that says where the target was");
        assert_eq!(decode(&bytes), Ok(m.clone()));
        assert_eq!(from_json(&to_json(&m)), Ok(m));
    }

    #[test]
    fn envelope_options_follow_in_flag_order() {
        let mut m = message(Body::Cancel);
        m.reply_with = MessageId::new(300);
        m.reply_by = Some(Instant(7));
        let bytes = encode(&m);
        assert_eq!(bytes[8], 0b101, "reply-with and reply-by, not in-reply-to");
        assert_eq!(&bytes[9..], [0xac, 0x02, 7]);
        assert_eq!(decode(&bytes), Ok(m));
    }
}
