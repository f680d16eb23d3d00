//! The messages of the Contract Net, after FIPA ACL (SC00061) and the Contract Net
//! Interaction Protocol (SC00029H).
//!
//! A [`Message`] has FIPA's envelope fields (sender, receivers, conversation-id, reply-with,
//! in-reply-to, reply-by) and a [`Body`]: the performative together with the content it
//! carries, so a `propose` without a bid cannot be written. [`crate::codec`] encodes it.

use crate::bid::Bid;
use crate::id::{AgentId, TaskId};
use crate::task::{Refusal, Requirements, TaskSpec};
use crate::time::Instant;
use armada_mission::Point;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::num::NonZeroU64;
use std::sync::Arc;

/// A message's own id, for reply-with and in-reply-to (unique per sender; never 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct MessageId(pub NonZeroU64);

impl MessageId {
    /// The id of that number, if it is not 0.
    pub fn new(id: u64) -> Option<MessageId> {
        NonZeroU64::new(id).map(MessageId)
    }
}

/// A conversation: one auction round of one task by one initiator. A re-auction, a retry or
/// an iterated CFP is a new round, so a message of an earlier round never counts in a later
/// one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConversationId {
    /// The agent auctioning the task (the planner, or the runtime leader): every reply of
    /// the round goes to it.
    pub initiator: AgentId,
    /// The task auctioned; every round of its auction keeps this id.
    pub task: TaskId,
    /// The round, from 0.
    pub round: u32,
}

impl fmt::Display for ConversationId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}/round {}", self.initiator.0, self.task.0, self.round)
    }
}

/// Who a message is for. A reply goes to one agent; a CFP or the rejections of an auction go
/// to many in one message.
#[derive(Debug, Clone)]
pub enum Receivers {
    /// Just this agent (every reply, an award).
    One(AgentId),
    /// Several agents (never empty).
    Many(Arc<[AgentId]>),
}

impl Receivers {
    /// The receivers of a list: one, or many.
    pub fn of(list: Vec<AgentId>) -> Receivers {
        match list.as_slice() {
            [one] => Receivers::One(*one),
            _ => Receivers::Many(list.into()),
        }
    }

    /// The receivers as a slice.
    #[inline]
    pub fn as_slice(&self) -> &[AgentId] {
        match self {
            Receivers::One(a) => std::slice::from_ref(a),
            Receivers::Many(list) => list,
        }
    }

    /// Whether `agent` is one of them.
    #[inline]
    pub fn contains(&self, agent: AgentId) -> bool {
        self.as_slice().contains(&agent)
    }
}

impl PartialEq for Receivers {
    /// Receivers are equal when they list the same agents in the same order.
    fn eq(&self, other: &Receivers) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl Eq for Receivers {}

impl Serialize for Receivers {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.as_slice())
    }
}

impl<'de> Deserialize<'de> for Receivers {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let list = Vec::<AgentId>::deserialize(d)?;
        if list.is_empty() {
            return Err(serde::de::Error::custom("a message needs at least one receiver"));
        }
        Ok(Receivers::of(list))
    }
}

/// FIPA's communicative acts, as the Contract Net uses them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Performative {
    /// Call for proposals.
    Cfp,
    /// A bid for the task called for.
    Propose,
    /// A refusal to bid, with its reasons.
    Refuse,
    /// The award of the task to the proposal it quotes (or its renewal).
    AcceptProposal,
    /// A bid lost, with why.
    RejectProposal,
    /// Done, a result, or progress.
    Inform,
    /// The contractor cannot finish (a renege), or cannot take the award.
    Failure,
    /// Either side ends the conversation.
    Cancel,
    /// A message the receiver could not use.
    NotUnderstood,
}

impl Performative {
    /// All performatives, in code order.
    pub const ALL: [Performative; 9] = [
        Performative::Cfp,
        Performative::Propose,
        Performative::Refuse,
        Performative::AcceptProposal,
        Performative::RejectProposal,
        Performative::Inform,
        Performative::Failure,
        Performative::Cancel,
        Performative::NotUnderstood,
    ];

    /// FIPA's name: `accept-proposal` ...
    pub fn name(self) -> &'static str {
        match self {
            Performative::Cfp => "cfp",
            Performative::Propose => "propose",
            Performative::Refuse => "refuse",
            Performative::AcceptProposal => "accept-proposal",
            Performative::RejectProposal => "reject-proposal",
            Performative::Inform => "inform",
            Performative::Failure => "failure",
            Performative::Cancel => "cancel",
            Performative::NotUnderstood => "not-understood",
        }
    }
}

impl fmt::Display for Performative {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a proposal was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RejectReason {
    /// Another bid won.
    Outbid,
    /// It came after the CFP's reply-by, or after its round had closed.
    Late,
    /// The sender was not addressed by the CFP.
    NotAddressed,
    /// The initiator is sending a revised CFP (iterated contract net).
    Revised,
    /// The task has ended.
    Closed,
}

/// What an `inform` reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Report {
    /// The task is done.
    Done,
    /// The task is done, with its result.
    Result(String),
    /// The contractor is still at it (asks for the award's deadline to be renewed). Sent in
    /// answer to a [`Report::Challenge`], it says the contractor keeps the task.
    Progress,
    /// From the initiator to its contractor: another robot now bids this for the task the
    /// contractor holds. A contractor much worse placed yields the task
    /// ([`FailureContent::Yielded`]); one that keeps it answers with progress.
    Challenge(Bid),
    /// From a contractor to the initiator that succeeds its gone one (the runtime leader lost):
    /// the contractor holds this task, awarded in this round (the conversation's) by the gone
    /// initiator, and goes on with it. The successor watches the contract from then on
    /// ([`Initiator::adopted`](crate::Initiator::adopted)).
    Holding(Arc<TaskSpec>),
}

/// A moving target as a contractor last saw it: where it is as of the message, and how it
/// moves (map units per second).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sighting {
    /// Where the target was, in map coordinates, when the message was sent.
    pub location: Point,
    /// How it was moving then, in map units per second (`[0, 0]` for a target at rest).
    pub velocity: Point,
}

impl Sighting {
    /// Whether both are finite.
    pub fn is_sound(&self) -> bool {
        self.location.iter().chain(&self.velocity).all(|v| v.is_finite())
    }
}

/// What a `failure` says.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureContent {
    /// The contractor reneges: it cannot go on, and says what a robot needs to continue.
    Renege {
        /// The constraints needed to continue the task.
        needs: Requirements,
        /// Why, for the operator.
        reason: String,
        /// The moving target as the contractor last saw it, for the next round's CFP.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        target: Option<Sighting>,
    },
    /// The contractor gives the task up to a much better placed robot (it was sent a
    /// [`Report::Challenge`]); unlike a renege it is not excluded from the task.
    Yielded {
        /// Why, for the operator: the two bids.
        reason: String,
    },
    /// The award came after the proposal's reply-by: the bidder had taken it as rejected.
    Lapsed,
}

/// A message's performative with its content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "performative", content = "content", rename_all = "kebab-case")]
pub enum Body {
    /// Call for proposals: the task with its constraints.
    Cfp(Arc<TaskSpec>),
    /// A bid with its terms.
    Propose(Bid),
    /// A refusal with the constraints not met.
    Refuse(Refusal),
    /// The award, restating the task; its reply-by is the contractor's progress deadline.
    AcceptProposal(Arc<TaskSpec>),
    /// A bid lost: outbid, late, not addressed, revised away, or the task closed.
    RejectProposal(RejectReason),
    /// Done, a result, or progress.
    Inform(Report),
    /// A renege, or an award that came too late.
    Failure(Box<FailureContent>),
    /// The end of the conversation by one side.
    Cancel,
    /// The receiver could not use a message; says why.
    NotUnderstood(String),
}

impl Body {
    /// The performative this content goes with: each body is one performative's.
    pub fn performative(&self) -> Performative {
        match self {
            Body::Cfp(_) => Performative::Cfp,
            Body::Propose(_) => Performative::Propose,
            Body::Refuse(_) => Performative::Refuse,
            Body::AcceptProposal(_) => Performative::AcceptProposal,
            Body::RejectProposal(_) => Performative::RejectProposal,
            Body::Inform(_) => Performative::Inform,
            Body::Failure(_) => Performative::Failure,
            Body::Cancel => Performative::Cancel,
            Body::NotUnderstood(_) => Performative::NotUnderstood,
        }
    }
}

/// One FIPA-ACL message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Message {
    /// Who sends it.
    pub sender: AgentId,
    /// Who it is for.
    pub receivers: Receivers,
    /// The conversation (task auction round) it belongs to.
    pub conversation: ConversationId,
    /// The id a reply should quote.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reply_with: Option<MessageId>,
    /// The id of the message this answers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub in_reply_to: Option<MessageId>,
    /// The latest time by which the sender expects the next message.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reply_by: Option<Instant>,
    /// The performative and its content.
    pub body: Body,
}

impl Message {
    /// The performative of its body.
    pub fn performative(&self) -> Performative {
        self.body.performative()
    }

    /// Whether the message is sound: at least one receiver, a bid in (0, 1], finite numbers,
    /// a refusal that names a constraint, a task whose exclusions are in order. Both decoders
    /// accept only sound messages.
    pub fn is_sound(&self) -> bool {
        let receivers = !self.receivers.as_slice().is_empty();
        let body = match &self.body {
            Body::Cfp(t) | Body::AcceptProposal(t) => t.is_sound(),
            Body::Propose(b) => b.is_sound(),
            Body::Refuse(r) => !r.unmet.is_empty(),
            Body::Failure(f) => match f.as_ref() {
                FailureContent::Renege { needs, target, .. } => {
                    needs.is_sound() && target.is_none_or(|t| t.is_sound())
                }
                FailureContent::Yielded { .. } | FailureContent::Lapsed => true,
            },
            Body::Inform(Report::Challenge(b)) => b.is_sound(),
            Body::Inform(Report::Holding(t)) => t.is_sound(),
            _ => true,
        };
        receivers && body
    }
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let to: Vec<String> = self.receivers.as_slice().iter().map(|a| a.0.to_string()).collect();
        write!(f, "{} {} -> [{}] ({})", self.performative(), self.sender.0, to.join(","), self.conversation)
    }
}
