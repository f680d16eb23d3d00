//! The participant's side of the Contract Net: one [`Participant`] per robot, answering every
//! initiator's calls for proposals and holding the contracts it wins.
//!
//! Semantics (DESIGN.md, "Contract Net semantics"):
//! - a CFP is answered with a bid or a refusal that names the constraints failed; a robot
//!   excluded from the task, or holding as many tasks and open bids as its capacity (one),
//!   refuses and says so; a CFP whose reply-by has passed is not answered;
//! - a proposal's reply-by is the CFP's plus `award_grace`; a proposal neither accepted nor
//!   rejected by then is taken as rejected, and an award that comes later is answered with
//!   failure (lapsed);
//! - an award whose reply-by is set is held until that deadline only; the contractor sends a
//!   progress report every `progress_interval`, and each renewal (accept-proposal again, with
//!   a later reply-by) extends it; past the deadline the contract has expired: stop working;
//! - the contractor ends the contract with [`Participant::complete`] (inform done or result),
//!   [`Participant::renege`] (failure with the constraints needed to continue) or
//!   [`Participant::cancel`]; the initiator may cancel it;
//! - an award must quote the proposal it accepts (in-reply-to); message ids carry the
//!   participant's incarnation, so a robot that restarted does not take an award meant for a
//!   bid of its earlier life (it answers failure, lapsed, and the task is re-auctioned);
//! - a conversation this side ended is remembered (the last 64): a late or duplicated award
//!   for it gets the final message again, not "lapsed";
//! - a CFP for a later round of a task it holds means the initiator has moved on: the
//!   contract is dropped (the application hands a participant only the messages that name it
//!   a receiver: a challenge's CFP goes to robots other than the contractor);
//! - a challenge (inform, another robot's bid for the task held) is weighed against the
//!   participant's own bid now: with `yield_margin` set and the other bid at least that many
//!   times its own (or the task no longer one it would bid on), it yields the task (failure,
//!   yielded); otherwise it keeps it (progress, quoting the challenge).

use crate::bid::{Bid, Bidder};
use crate::id::AgentId;
use crate::message::{
    Body, ConversationId, FailureContent, Message, MessageId, Receivers, RejectReason, Report, Sighting,
};
use crate::queue::Queue;
use crate::task::{Constraint, Refusal, Requirements, TaskSpec};
use crate::time::{Duration, Instant};
use std::collections::VecDeque;
use std::sync::Arc;

/// How many progress intervals a contract handed to a successor initiator
/// ([`Participant::transfer`]) holds before the successor's first renewal must have come.
const TRANSFER_LEASE: u64 = 5;

/// How many ended conversations a participant remembers (to answer late awards).
const FINISHED_MEMORY: usize = 64;

/// How a participant takes part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParticipantConfig {
    /// How many tasks and open bids it may hold at once.
    pub capacity: usize,
    /// How long past a CFP's reply-by it waits for accept-proposal or reject-proposal.
    pub award_grace: Duration,
    /// How often a contractor with a progress deadline reports progress.
    pub progress_interval: Duration,
    /// Which life of the robot this is: a participant that restarts (its state lost) must
    /// take a new one (a boot counter), so that an award meant for a proposal of its earlier
    /// life, still in flight, is not taken for one of its own. Message ids carry it.
    pub incarnation: u32,
    /// How much better, in percent of its own bid, a challenger's bid must be for this
    /// participant to yield a task it holds (150: half as good again); none: it never yields.
    pub yield_margin: Option<u32>,
}

impl Default for ParticipantConfig {
    /// One task at a time, 2 s of grace, a progress report every 2 s, the first life, never
    /// yielding.
    fn default() -> Self {
        ParticipantConfig {
            capacity: 1,
            award_grace: Duration::from_secs(2),
            progress_interval: Duration::from_secs(2),
            incarnation: 0,
            yield_margin: None,
        }
    }
}

/// Why a bid was lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LostReason {
    /// The initiator rejected it.
    Rejected(RejectReason),
    /// No answer came by its reply-by.
    Lapsed,
}

/// What a participant tells its application. Each names the conversation (the task's
/// auction round) of the bid or contract it is about: the one to pass to
/// [`Participant::complete`], [`Participant::renege`] or [`Participant::cancel`].
#[derive(Debug, Clone, PartialEq)]
pub enum ParticipantEvent {
    /// It won a task: start work.
    Awarded {
        /// The contract's conversation.
        conversation: ConversationId,
        /// The task as the award restated it (the initiator may have tightened it since the CFP).
        task: Arc<TaskSpec>,
    },
    /// A bid was lost.
    Lost {
        /// The bid's conversation.
        conversation: ConversationId,
        /// Rejected by the initiator (and why), or lapsed unanswered.
        reason: LostReason,
    },
    /// The initiator cancelled a bid or a contract (or moved on to a later round): stop.
    Cancelled {
        /// The bid's or contract's conversation.
        conversation: ConversationId,
    },
    /// A contract's progress deadline passed without renewal: the initiator presumes this
    /// robot lost and re-auctions the task. Stop working on it.
    Expired {
        /// The contract's conversation.
        conversation: ConversationId,
    },
    /// It yielded a contract to a much better placed robot: stop working on it.
    Yielded {
        /// The contract's conversation.
        conversation: ConversationId,
        /// What its failure (yielded) said: the two bids, or the constraint it no longer meets.
        reason: String,
    },
}

/// A call about a contract this participant does not hold (or no longer holds).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no contract is held in conversation {conversation}")]
pub struct NotHeld {
    /// The conversation the call named, in which nothing (or only a bid) is held.
    pub conversation: ConversationId,
}

#[derive(Debug)]
enum Open {
    Proposed {
        deadline: Instant,
        bid: Bid,
        id: MessageId,
        in_reply_to: Option<MessageId>,
    },
    Contracted {
        task: Arc<TaskSpec>,
        lease: Option<Instant>,
        next_report: Option<Instant>,
        accept: Option<MessageId>,
    },
}

#[derive(Debug)]
struct Conversation {
    id: ConversationId,
    open: Open,
}

/// One robot's side of every auction, as a sans-IO state machine.
///
/// Call order: [`Participant::new`]; then, as things happen, [`Participant::handle_message`]
/// for each message addressed to it and [`Participant::handle_timeout`] once the time
/// [`Participant::poll_timeout`] gave has come; the application's own calls
/// ([`Participant::complete`], [`Participant::renege`], [`Participant::cancel`]) may come at any
/// time. After each call drain [`Participant::poll_transmit`] (send each message) and
/// [`Participant::poll_event`], then ask [`Participant::poll_timeout`] again. Times given must
/// not go backwards.
#[derive(Debug)]
pub struct Participant<B: Bidder> {
    me: AgentId,
    bidder: B,
    config: ParticipantConfig,
    open: Vec<Conversation>,
    finished: VecDeque<(ConversationId, Message)>,
    next_id: u64,
    outbox: Queue<Message>,
    events: Queue<ParticipantEvent>,
}

impl<B: Bidder> Participant<B> {
    /// Stands by `bid` for `conversation` until `until`, as if it had proposed it: the award
    /// of the pre-mission allocation (the hybrid design), handed over in the plan, which the
    /// initiator sends with [`Initiator::awarded`](crate::Initiator::awarded). Nothing is sent.
    /// Refused (false) when the conversation is open already or the robot is at capacity.
    pub fn expect_award(&mut self, conversation: ConversationId, bid: Bid, until: Instant) -> bool {
        if self.find(conversation).is_some() || self.open.len() >= self.config.capacity {
            return false;
        }
        let id = self.next_message_id();
        self.open.push(Conversation {
            id: conversation,
            open: Open::Proposed { deadline: until, bid, id, in_reply_to: None },
        });
        true
    }

    /// The participant `me`, bidding with `bidder`.
    pub fn new(me: AgentId, bidder: B, config: ParticipantConfig) -> Participant<B> {
        Participant {
            me,
            bidder,
            config,
            open: Vec::new(),
            finished: VecDeque::new(),
            next_id: 1,
            outbox: Queue::new(),
            events: Queue::new(),
        }
    }

    /// The robot's agent id: the sender of everything it sends.
    pub fn id(&self) -> AgentId {
        self.me
    }

    /// What it bids with (its robot's profile, or a table).
    pub fn bidder(&self) -> &B {
        &self.bidder
    }

    /// Its bidder, to update (a robot's position and fuel change as it works).
    pub fn bidder_mut(&mut self) -> &mut B {
        &mut self.bidder
    }

    /// The contracts it holds at `now` (those whose deadline has not passed).
    pub fn contracts(&self, now: Instant) -> impl Iterator<Item = (ConversationId, &Arc<TaskSpec>)> + '_ {
        self.open.iter().filter_map(move |c| match &c.open {
            Open::Contracted { task, lease, .. } if lease.is_none_or(|d| now < d) => Some((c.id, task)),
            _ => None,
        })
    }

    /// The next message to send.
    pub fn poll_transmit(&mut self) -> Option<Message> {
        self.outbox.pop()
    }

    /// The next event for the application.
    pub fn poll_event(&mut self) -> Option<ParticipantEvent> {
        self.events.pop()
    }

    /// When [`Participant::handle_timeout`] must next be called, if ever.
    pub fn poll_timeout(&self) -> Option<Instant> {
        self.open
            .iter()
            .filter_map(|c| match &c.open {
                Open::Proposed { deadline, .. } => Some(*deadline + Duration(1)),
                Open::Contracted { lease, next_report, .. } => match (lease, next_report) {
                    (Some(l), Some(r)) => Some((*l).min(*r)),
                    (l, r) => l.or(*r),
                },
            })
            .min()
    }

    /// Acts on the time: lapses unanswered bids, expires contracts past their deadline, sends
    /// progress reports that are due.
    pub fn handle_timeout(&mut self, now: Instant) {
        let mut i = 0;
        while i < self.open.len() {
            let id = self.open[i].id;
            match &mut self.open[i].open {
                Open::Proposed { deadline, .. } if now > *deadline => {
                    self.open.remove(i);
                    self.events.push(ParticipantEvent::Lost { conversation: id, reason: LostReason::Lapsed });
                    continue;
                }
                Open::Contracted { lease: Some(d), .. } if now >= *d => {
                    self.open.remove(i);
                    self.events.push(ParticipantEvent::Expired { conversation: id });
                    continue;
                }
                Open::Contracted { lease, next_report: Some(r), accept, .. } if now >= *r => {
                    let next = now + self.config.progress_interval;
                    *r = next;
                    if lease.is_some_and(|d| next >= d) {
                        // No report can be answered before the deadline: the last one is this.
                        *r = lease.unwrap_or(next);
                    }
                    let in_reply_to = *accept;
                    let reply_with = Some(self.next_message_id());
                    self.outbox.push(Message {
                        sender: self.me,
                        receivers: Receivers::One(id.initiator),
                        conversation: id,
                        reply_with,
                        in_reply_to,
                        reply_by: None,
                        body: Body::Inform(Report::Progress),
                    });
                }
                _ => {}
            }
            i += 1;
        }
    }

    /// Takes a message addressed to this participant.
    pub fn handle_message(&mut self, now: Instant, msg: &Message) {
        match &msg.body {
            Body::Cfp(task) => self.on_cfp(now, msg, task),
            Body::AcceptProposal(task) => self.on_accept(now, msg, task),
            Body::RejectProposal(reason) => {
                if let Some(i) = self.find(msg.conversation) {
                    if matches!(self.open[i].open, Open::Proposed { .. }) {
                        self.open.remove(i);
                        self.events.push(ParticipantEvent::Lost {
                            conversation: msg.conversation,
                            reason: LostReason::Rejected(*reason),
                        });
                    }
                }
            }
            Body::Cancel => {
                if let Some(i) = self.find(msg.conversation) {
                    self.open.remove(i);
                    self.events.push(ParticipantEvent::Cancelled { conversation: msg.conversation });
                }
            }
            Body::NotUnderstood(_) => {}
            Body::Inform(Report::Challenge(offer)) => self.on_challenge(now, msg, *offer),
            Body::Propose(_) | Body::Refuse(_) | Body::Inform(_) | Body::Failure(_) => {
                let text = format!("a participant does not take {}", msg.performative());
                self.reply(msg, Body::NotUnderstood(text), None);
            }
        }
    }

    /// Ends a contract with inform: done, or a result.
    pub fn complete(
        &mut self,
        now: Instant,
        conversation: ConversationId,
        report: Report,
    ) -> Result<(), NotHeld> {
        self.end_contract(now, conversation, Body::Inform(report))
    }

    /// Reneges on a contract: failure, with the constraints a robot needs to continue.
    pub fn renege(
        &mut self,
        now: Instant,
        conversation: ConversationId,
        needs: Requirements,
        reason: impl Into<String>,
    ) -> Result<(), NotHeld> {
        let body =
            Body::Failure(Box::new(FailureContent::Renege { needs, reason: reason.into(), target: None }));
        self.end_contract(now, conversation, body)
    }

    /// Reneges on a contract to follow a moving target, saying where the target was last
    /// seen so that the next round's CFP has it.
    pub fn renege_tracking(
        &mut self,
        now: Instant,
        conversation: ConversationId,
        needs: Requirements,
        reason: impl Into<String>,
        target: Sighting,
    ) -> Result<(), NotHeld> {
        let content = FailureContent::Renege { needs, reason: reason.into(), target: Some(target) };
        self.end_contract(now, conversation, Body::Failure(Box::new(content)))
    }

    /// Hands the contracts held with initiator `from`, which is gone (the runtime leader lost),
    /// to its successor `to`: each is held on in the conversation of the same task and round with
    /// `to`, which an inform (holding, with the task) tells, and whose renewals extend the lease
    /// from then on (a lease restarts from `now` for [`TRANSFER_LEASE`] progress intervals: the
    /// gone initiator can renew it no more). Open bids with `from` are left to lapse. Returns the conversations moved, old
    /// and new, in the order held; nothing is told as an event.
    pub fn transfer(
        &mut self,
        now: Instant,
        from: AgentId,
        to: AgentId,
    ) -> Vec<(ConversationId, ConversationId)> {
        let mut moved = Vec::new();
        for i in 0..self.open.len() {
            let old = self.open[i].id;
            if old.initiator != from {
                continue;
            }
            let Open::Contracted { task, lease, next_report, .. } = &mut self.open[i].open else { continue };
            if lease.is_some_and(|d| now >= d) {
                continue;
            }
            let new = ConversationId { initiator: to, ..old };
            if let Some(l) = lease.as_mut() {
                *l = now + Duration(self.config.progress_interval.0.saturating_mul(TRANSFER_LEASE));
            }
            if next_report.is_some() {
                *next_report = Some(now + self.config.progress_interval);
            }
            let task = task.clone();
            self.open[i].id = new;
            self.send_to(new, None, Body::Inform(Report::Holding(task)));
            moved.push((old, new));
        }
        moved
    }

    /// Cancels a contract or an open bid.
    pub fn cancel(&mut self, _now: Instant, conversation: ConversationId) -> Result<(), NotHeld> {
        let i = self.find(conversation).ok_or(NotHeld { conversation })?;
        self.open.remove(i);
        let last = self.send_to(conversation, None, Body::Cancel);
        self.remember(conversation, last);
        Ok(())
    }

    // --- inside --------------------------------------------------------------------------------

    fn find(&self, id: ConversationId) -> Option<usize> {
        self.open.iter().position(|c| c.id == id)
    }

    fn next_message_id(&mut self) -> MessageId {
        // The incarnation above, a count from 1 below: never 0, never an id of another life.
        let raw = (u64::from(self.config.incarnation) << 32) | (self.next_id & 0xffff_ffff);
        let id = MessageId::new(raw).unwrap_or(MessageId(std::num::NonZeroU64::MIN));
        self.next_id = if self.next_id >= 0xffff_ffff { 1 } else { self.next_id + 1 };
        id
    }

    fn send_to(
        &mut self,
        conversation: ConversationId,
        in_reply_to: Option<MessageId>,
        body: Body,
    ) -> Message {
        let reply_with = Some(self.next_message_id());
        let m = Message {
            sender: self.me,
            receivers: Receivers::One(conversation.initiator),
            conversation,
            reply_with,
            in_reply_to,
            reply_by: None,
            body,
        };
        self.outbox.push(m.clone());
        m
    }

    /// Remembers how a conversation was ended by this side, to say it again to a late or
    /// duplicated award (which would otherwise get "lapsed" and undo a task done).
    fn remember(&mut self, conversation: ConversationId, last: Message) {
        if self.finished.len() == FINISHED_MEMORY {
            self.finished.pop_front();
        }
        self.finished.push_back((conversation, last));
    }

    fn reply(&mut self, to: &Message, body: Body, reply_by: Option<Instant>) -> MessageId {
        let id = self.next_message_id();
        self.outbox.push(Message {
            sender: self.me,
            receivers: Receivers::One(to.sender),
            conversation: to.conversation,
            reply_with: Some(id),
            in_reply_to: to.reply_with,
            reply_by,
            body,
        });
        id
    }

    fn end_contract(
        &mut self,
        now: Instant,
        conversation: ConversationId,
        body: Body,
    ) -> Result<(), NotHeld> {
        let i = self
            .find(conversation)
            .filter(|i| {
                matches!(&self.open[*i].open, Open::Contracted { lease, .. } if lease.is_none_or(|d| now < d))
            })
            .ok_or(NotHeld { conversation })?;
        let c = self.open.remove(i);
        let accept = match c.open {
            Open::Contracted { accept, .. } => accept,
            Open::Proposed { .. } => None,
        };
        let last = self.send_to(conversation, accept, body);
        self.remember(conversation, last);
        Ok(())
    }

    fn on_challenge(&mut self, now: Instant, msg: &Message, offer: Bid) {
        let conv = msg.conversation;
        let Some(i) = self.find(conv) else { return };
        let Open::Contracted { task, lease, .. } = &self.open[i].open else { return };
        if lease.is_some_and(|l| now >= l) {
            return;
        }
        let task = task.clone();
        let reason = match (self.config.yield_margin, self.bidder.bid(&task, now)) {
            (None, _) => None,
            (Some(margin), Ok(own)) => (offer.value * 100.0 >= own.value * f64::from(margin)).then(|| {
                format!(
                    "another robot bids {:.3}, {:.1} times its own {:.3}",
                    offer.value,
                    offer.value / own.value,
                    own.value
                )
            }),
            (Some(_), Err(refusal)) => {
                Some(format!("another robot bids {:.3}; it no longer meets {}", offer.value, refusal.unmet))
            }
        };
        match reason {
            Some(reason) => {
                self.open.remove(i);
                let body = Body::Failure(Box::new(FailureContent::Yielded { reason: reason.clone() }));
                let last = self.send_to(conv, msg.reply_with, body);
                self.remember(conv, last);
                self.events.push(ParticipantEvent::Yielded { conversation: conv, reason });
            }
            None => {
                self.send_to(conv, msg.reply_with, Body::Inform(Report::Progress));
            }
        }
    }

    fn on_cfp(&mut self, now: Instant, msg: &Message, task: &Arc<TaskSpec>) {
        let conv = msg.conversation;
        if self.finished.iter().any(|(c, _)| *c == conv) {
            return;
        }
        if let Some(i) = self.find(conv) {
            // A duplicate CFP: the proposal may have been lost, so send it again.
            if let Open::Proposed { deadline, bid, id, in_reply_to } = self.open[i].open {
                self.outbox.push(Message {
                    sender: self.me,
                    receivers: Receivers::One(conv.initiator),
                    conversation: conv,
                    reply_with: Some(id),
                    in_reply_to,
                    reply_by: Some(deadline),
                    body: Body::Propose(bid),
                });
            }
            return;
        }
        if msg.reply_by.is_some_and(|t| now > t) {
            return;
        }
        // An open conversation of an earlier round of the same task: the initiator moved on.
        if let Some(i) = self.open.iter().position(|c| {
            c.id.initiator == conv.initiator && c.id.task == conv.task && c.id.round < conv.round
        }) {
            let old = self.open.remove(i);
            let event = match old.open {
                Open::Proposed { .. } => ParticipantEvent::Lost {
                    conversation: old.id,
                    reason: LostReason::Rejected(RejectReason::Revised),
                },
                Open::Contracted { .. } => ParticipantEvent::Cancelled { conversation: old.id },
            };
            self.events.push(event);
        }
        if task.excludes(self.me) {
            self.reply(msg, Body::Refuse(Refusal::because(Constraint::Excluded)), None);
            return;
        }
        if self.open.len() >= self.config.capacity {
            self.reply(msg, Body::Refuse(Refusal::because(Constraint::Busy)), None);
            return;
        }
        match self.bidder.bid(task, now) {
            Ok(bid) => {
                let deadline = msg.reply_by.unwrap_or(now) + self.config.award_grace;
                let id = self.reply(msg, Body::Propose(bid), Some(deadline));
                self.open.push(Conversation {
                    id: conv,
                    open: Open::Proposed { deadline, bid, id, in_reply_to: msg.reply_with },
                });
            }
            Err(refusal) => {
                self.reply(msg, Body::Refuse(refusal), None);
            }
        }
    }

    fn on_accept(&mut self, now: Instant, msg: &Message, task: &Arc<TaskSpec>) {
        let conv = msg.conversation;
        let Some(i) = self.find(conv) else {
            if let Some((_, last)) = self.finished.iter().find(|(c, _)| *c == conv) {
                // This side ended the contract already: say how again.
                self.outbox.push(last.clone());
            } else {
                // The bid was taken as rejected (or the contract expired): say so.
                self.reply(msg, Body::Failure(Box::new(FailureContent::Lapsed)), None);
            }
            return;
        };
        let lease_live = msg.reply_by.is_none_or(|d| now < d);
        match &mut self.open[i].open {
            Open::Proposed { deadline, id, .. } => {
                // An award quotes the proposal it accepts; one quoting another (of an earlier
                // life of this robot) is not for this bid.
                let ours = msg.in_reply_to.is_none_or(|q| q == *id);
                if now > *deadline || !lease_live || !ours {
                    self.open.remove(i);
                    self.events
                        .push(ParticipantEvent::Lost { conversation: conv, reason: LostReason::Lapsed });
                    self.reply(msg, Body::Failure(Box::new(FailureContent::Lapsed)), None);
                    return;
                }
                let next_report = msg.reply_by.map(|_| now + self.config.progress_interval);
                self.open[i].open = Open::Contracted {
                    task: task.clone(),
                    lease: msg.reply_by,
                    next_report,
                    accept: msg.reply_with,
                };
                self.events.push(ParticipantEvent::Awarded { conversation: conv, task: task.clone() });
            }
            Open::Contracted { lease, .. } => {
                if lease.is_some_and(|l| now >= l) {
                    // An award that has expired stays expired, whatever comes late.
                    self.open.remove(i);
                    self.events.push(ParticipantEvent::Expired { conversation: conv });
                    self.reply(msg, Body::Failure(Box::new(FailureContent::Lapsed)), None);
                    return;
                }
                // A renewal (or a duplicate award): the later deadline holds.
                if let (Some(l), Some(new)) = (lease.as_mut(), msg.reply_by) {
                    if new > *l {
                        *l = new;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

    use super::*;
    use crate::bid::{RobotProfile, TableBidder};
    use crate::id::TaskId;
    use crate::task::SensorSet;
    use armada_mission::{Robot, Sensor, VehicleType};

    const LEADER: AgentId = AgentId(100);
    const ME: AgentId = AgentId(3);

    fn conversation(task: u32, round: u32) -> ConversationId {
        ConversationId { initiator: LEADER, task: TaskId(task), round }
    }

    /// The leader's CFP for `task`, answerable until `reply_by`.
    fn cfp(task: TaskSpec, round: u32, reply_by: u64) -> Message {
        Message {
            sender: LEADER,
            receivers: Receivers::One(ME),
            conversation: conversation(task.id.0, round),
            reply_with: MessageId::new(10 + u64::from(round)),
            in_reply_to: None,
            reply_by: Some(Instant(reply_by)),
            body: Body::Cfp(Arc::new(task)),
        }
    }

    /// The leader's award of the proposal `proposal`, held until `reply_by` if given.
    fn accept(proposal: &Message, reply_by: Option<u64>) -> Message {
        assert!(matches!(proposal.body, Body::Propose(_)), "not a proposal: {proposal:?}");
        let task = Arc::new(TaskSpec::new(proposal.conversation.task, "t"));
        Message {
            sender: LEADER,
            receivers: Receivers::One(ME),
            conversation: proposal.conversation,
            reply_with: MessageId::new(50),
            in_reply_to: proposal.reply_with,
            reply_by: reply_by.map(Instant),
            body: Body::AcceptProposal(task),
        }
    }

    /// A participant bidding `bid` on every task id below 4.
    fn bidding(bid: f64, config: ParticipantConfig) -> Participant<TableBidder> {
        Participant::new(ME, TableBidder { bids: vec![bid; 4] }, config)
    }

    fn sent<B: Bidder>(p: &mut Participant<B>) -> Vec<Message> {
        std::iter::from_fn(|| p.poll_transmit()).collect()
    }

    fn events<B: Bidder>(p: &mut Participant<B>) -> Vec<ParticipantEvent> {
        std::iter::from_fn(|| p.poll_event()).collect()
    }

    /// Bids on task 0 at time 0 and takes the award: the contract's conversation.
    fn contracted(p: &mut Participant<TableBidder>, lease: Option<u64>) -> ConversationId {
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000));
        let proposal = sent(p).pop().expect("a proposal");
        p.handle_message(Instant(500), &accept(&proposal, lease));
        sent(p);
        events(p);
        proposal.conversation
    }

    #[test]
    fn a_participant_refuses_a_cfp_it_cannot_meet() {
        let robot = Robot::new("usv1", VehicleType::Usv, [0.0, 0.0]);
        let mut p = Participant::new(ME, RobotProfile::of(&robot), ParticipantConfig::default());
        let mut task = TaskSpec::new(TaskId(2), "EODTask").at([10.0, 0.0]);
        task.requirements.sensors = SensorSet::of(&[Sensor::Sonar]);
        p.handle_message(Instant(0), &cfp(task, 0, 1000));
        let out = sent(&mut p);
        assert_eq!(out.len(), 1);
        let Body::Refuse(refusal) = out[0].body else { panic!("expected a refusal: {:?}", out[0]) };
        assert!(refusal.unmet.contains(Constraint::Sensor(Sensor::Sonar)), "{refusal}");
        assert_eq!(out[0].in_reply_to, MessageId::new(10), "a refusal quotes the CFP");
        assert_eq!(p.poll_timeout(), None, "a refusal leaves nothing open");
    }

    #[test]
    fn a_proposal_stands_until_the_cfps_reply_by_and_the_award_grace() {
        let config = ParticipantConfig { award_grace: Duration(300), ..ParticipantConfig::default() };
        let mut p = bidding(0.75, config);
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(1), "t"), 0, 1000));
        let out = sent(&mut p);
        let Body::Propose(bid) = out[0].body else { panic!("expected a proposal: {:?}", out[0]) };
        assert_eq!(bid.value, 0.75);
        assert_eq!(out[0].reply_by, Some(Instant(1300)));
        assert_eq!(p.poll_timeout(), Some(Instant(1301)));
    }

    #[test]
    fn a_participant_at_capacity_refuses_as_busy_and_an_excluded_one_as_excluded() {
        let mut p = bidding(0.5, ParticipantConfig::default());
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000));
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(1), "t"), 0, 1000));
        let mut excluded = TaskSpec::new(TaskId(2), "t");
        excluded.exclude(ME);
        p.handle_message(Instant(0), &cfp(excluded, 0, 1000));
        let bodies: Vec<Body> = sent(&mut p).into_iter().map(|m| m.body).collect();
        assert!(matches!(bodies[0], Body::Propose(_)));
        assert_eq!(bodies[1], Body::Refuse(Refusal::because(Constraint::Busy)));
        assert_eq!(bodies[2], Body::Refuse(Refusal::because(Constraint::Excluded)));
    }

    #[test]
    fn a_cfp_past_its_reply_by_is_not_answered() {
        let mut p = bidding(0.5, ParticipantConfig::default());
        p.handle_message(Instant(1001), &cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000));
        assert!(sent(&mut p).is_empty());
        assert!(events(&mut p).is_empty());
    }

    #[test]
    fn a_duplicated_cfp_gets_the_same_proposal_again() {
        let mut p = bidding(0.5, ParticipantConfig::default());
        let call = cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000);
        p.handle_message(Instant(0), &call);
        p.handle_message(Instant(10), &call);
        let out = sent(&mut p);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0], out[1], "the proposal is sent again as it was, id and all");
    }

    #[test]
    fn an_unanswered_proposal_lapses_and_a_late_award_is_answered_lapsed() {
        let config = ParticipantConfig { award_grace: Duration(300), ..ParticipantConfig::default() };
        let mut p = bidding(0.5, config);
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000));
        let proposal = sent(&mut p).pop().unwrap();
        p.handle_timeout(Instant(1301));
        assert_eq!(
            events(&mut p),
            vec![ParticipantEvent::Lost { conversation: proposal.conversation, reason: LostReason::Lapsed }]
        );
        p.handle_message(Instant(1400), &accept(&proposal, None));
        let out = sent(&mut p);
        assert_eq!(out[0].body, Body::Failure(Box::new(FailureContent::Lapsed)));
        assert_eq!(p.contracts(Instant(1400)).count(), 0);
    }

    #[test]
    fn an_award_quoting_a_proposal_of_an_earlier_life_is_not_taken() {
        let mut p = bidding(0.5, ParticipantConfig::default());
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000));
        let proposal = sent(&mut p).pop().unwrap();
        let mut award = accept(&proposal, None);
        award.in_reply_to = MessageId::new(u64::MAX);
        p.handle_message(Instant(500), &award);
        assert_eq!(sent(&mut p)[0].body, Body::Failure(Box::new(FailureContent::Lapsed)));
        assert!(matches!(events(&mut p)[..], [ParticipantEvent::Lost { reason: LostReason::Lapsed, .. }]));
    }

    #[test]
    fn a_contractor_reports_progress_and_its_contract_expires_without_renewal() {
        let config = ParticipantConfig { progress_interval: Duration(1000), ..ParticipantConfig::default() };
        let mut p = bidding(0.5, config);
        let conv = contracted(&mut p, Some(3000));
        assert_eq!(p.contracts(Instant(600)).map(|(c, _)| c).collect::<Vec<_>>(), vec![conv]);
        assert_eq!(p.poll_timeout(), Some(Instant(1500)));
        p.handle_timeout(Instant(1500));
        assert_eq!(sent(&mut p)[0].body, Body::Inform(Report::Progress));
        p.handle_timeout(Instant(3000));
        assert_eq!(events(&mut p), vec![ParticipantEvent::Expired { conversation: conv }]);
        assert_eq!(p.contracts(Instant(3000)).count(), 0);
    }

    #[test]
    fn a_contract_handed_to_a_successor_is_renewed_and_completed_with_it() {
        use crate::initiator::{Initiator, InitiatorConfig};
        const SUCCESSOR: AgentId = AgentId(101);
        let config = ParticipantConfig { progress_interval: Duration(1000), ..ParticipantConfig::default() };
        let mut p = bidding(0.5, config);
        let conv = contracted(&mut p, Some(3000));
        assert!(p.transfer(Instant(2000), AgentId(7), SUCCESSOR).is_empty(), "not that initiator's");
        let moved = p.transfer(Instant(2000), LEADER, SUCCESSOR);
        let new = ConversationId { initiator: SUCCESSOR, ..conv };
        assert_eq!(moved, vec![(conv, new)]);
        let told = sent(&mut p);
        assert_eq!(told.len(), 1);
        assert_eq!((told[0].conversation, told[0].receivers.as_slice()), (new, &[SUCCESSOR][..]));
        let Body::Inform(Report::Holding(task)) = &told[0].body else { panic!("{:?}", told[0]) };
        assert!(events(&mut p).is_empty(), "the contract goes on");
        // Past the gone leader's lease: the transfer's holds.
        assert_eq!(p.contracts(Instant(6000)).map(|(c, _)| c).collect::<Vec<_>>(), vec![new]);
        let icfg = InitiatorConfig { progress_timeout: Some(Duration(10_000)), ..InitiatorConfig::default() };
        let mut i = Initiator::adopted(SUCCESSOR, (**task).clone(), [ME], icfg, ME, new.round, Instant(2100));
        let renewal = i.poll_transmit().expect("a renewal");
        assert!(i.poll_event().is_none(), "the award was the gone leader's");
        assert_eq!((i.contractor(), renewal.conversation), (Some(ME), new));
        p.handle_message(Instant(2200), &renewal);
        assert_eq!(p.contracts(Instant(11_000)).count(), 1, "renewed until 12.1 s");
        p.complete(Instant(11_000), new, Report::Done).unwrap();
        i.handle_message(Instant(11_100), &sent(&mut p).pop().unwrap());
        assert!(matches!(i.poll_event(), Some(crate::InitiatorEvent::Ended(crate::Outcome::Done { .. }))));
    }

    #[test]
    fn a_duplicated_award_after_completion_gets_the_completion_again() {
        let mut p = bidding(0.5, ParticipantConfig::default());
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000));
        let proposal = sent(&mut p).pop().unwrap();
        let award = accept(&proposal, None);
        p.handle_message(Instant(500), &award);
        p.complete(Instant(900), proposal.conversation, Report::Done).unwrap();
        let done = sent(&mut p).pop().unwrap();
        assert_eq!(done.body, Body::Inform(Report::Done));
        assert_eq!(done.in_reply_to, award.reply_with, "the completion quotes the award");
        p.handle_message(Instant(950), &award);
        assert_eq!(sent(&mut p), vec![done], "not \"lapsed\", which would undo a task done");
    }

    #[test]
    fn ending_a_contract_not_held_is_refused() {
        let mut p = bidding(0.5, ParticipantConfig::default());
        let conv = conversation(0, 0);
        assert_eq!(p.complete(Instant(0), conv, Report::Done), Err(NotHeld { conversation: conv }));
        assert_eq!(
            p.renege(Instant(0), conv, Requirements::default(), "x"),
            Err(NotHeld { conversation: conv })
        );
        assert!(sent(&mut p).is_empty());
    }

    /// The leader's challenge of `conv`: another robot bids `offer`.
    fn challenge(conv: ConversationId, offer: f64) -> Message {
        Message {
            sender: LEADER,
            receivers: Receivers::One(ME),
            conversation: conv,
            reply_with: MessageId::new(77),
            in_reply_to: None,
            reply_by: None,
            body: Body::Inform(Report::Challenge(Bid::external(offer).unwrap())),
        }
    }

    #[test]
    fn a_contractor_yields_only_to_a_bid_past_its_margin() {
        let config = ParticipantConfig { yield_margin: Some(150), ..ParticipantConfig::default() };
        let mut p = bidding(0.4, config);
        let conv = contracted(&mut p, None);
        p.handle_message(Instant(600), &challenge(conv, 0.5));
        let kept = sent(&mut p);
        assert_eq!(kept[0].body, Body::Inform(Report::Progress), "0.5 is not 150% of 0.4");
        assert_eq!(kept[0].in_reply_to, MessageId::new(77), "the answer quotes the challenge");
        assert_eq!(p.contracts(Instant(600)).count(), 1);
        p.handle_message(Instant(700), &challenge(conv, 0.6));
        assert!(
            matches!(&sent(&mut p)[0].body, Body::Failure(f) if matches!(**f, FailureContent::Yielded { .. }))
        );
        assert!(
            matches!(&events(&mut p)[..], [ParticipantEvent::Yielded { conversation, .. }] if *conversation == conv)
        );
        assert_eq!(p.contracts(Instant(700)).count(), 0);
    }

    #[test]
    fn without_a_margin_a_contractor_never_yields() {
        let mut p = bidding(0.1, ParticipantConfig::default());
        let conv = contracted(&mut p, None);
        p.handle_message(Instant(600), &challenge(conv, 1.0));
        assert_eq!(sent(&mut p)[0].body, Body::Inform(Report::Progress));
        assert_eq!(p.contracts(Instant(600)).count(), 1);
    }

    #[test]
    fn a_cfp_of_a_later_round_drops_the_contract_of_an_earlier_one() {
        let mut p = bidding(0.5, ParticipantConfig::default());
        let conv = contracted(&mut p, None);
        p.handle_message(Instant(800), &cfp(TaskSpec::new(TaskId(0), "t"), 1, 2000));
        assert_eq!(events(&mut p), vec![ParticipantEvent::Cancelled { conversation: conv }]);
        assert!(matches!(sent(&mut p)[..], [Message { body: Body::Propose(_), .. }]), "it bids afresh");
    }

    #[test]
    fn message_ids_carry_the_incarnation() {
        let config = ParticipantConfig { incarnation: 2, ..ParticipantConfig::default() };
        let mut p = bidding(0.5, config);
        p.handle_message(Instant(0), &cfp(TaskSpec::new(TaskId(0), "t"), 0, 1000));
        let id = sent(&mut p)[0].reply_with.unwrap();
        assert_eq!(id.0.get() >> 32, 2);
    }
}
