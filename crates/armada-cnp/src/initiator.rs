//! The initiator's side of the Contract Net: one [`Initiator`] per task, from its first call
//! for proposals to its end, done or failed with a reason.
//!
//! Semantics (DESIGN.md, "Contract Net semantics"):
//! - each round sends a CFP whose reply-by is `now + bid_window`; a proposal that arrives after
//!   it is rejected as late; silence counts as refusal; the round closes early once every
//!   addressed participant has answered;
//! - the highest bid wins, ties going to the lower [`AgentId`]; the other bidders get
//!   reject-proposal; a proposal whose own reply-by has passed is not awarded;
//! - the award is binding: the contractor ends it with inform (done or result) or failure;
//!   either side may cancel;
//! - a contractor that reneges (failure with the constraints needed to continue) is excluded
//!   and the task re-auctioned with those constraints; so is one that cancels, or one silent
//!   past its progress deadline (presumed lost); the deadline is the award's reply-by, renewed
//!   by each progress report;
//! - a round with no proposal is retried while some robot was silent and rounds remain;
//! - the task ends failed, with every robot's reason, when no robot will take it, when no robot
//!   is left to ask, when cancelled, or when its rounds run out; never dropped;
//! - iterated contract net (FIPA SC00030): with `hold_award`, a closed round waits for
//!   [`Initiator::award`] or [`Initiator::revise`], which sends a revised CFP to a subset of the
//!   bidders.
//!
//! Nothing that arrives after a round or the task has ended changes its outcome: a message of
//! an ended round is ignored (a proposal is answered with reject-proposal).

use crate::bid::Bid;
use crate::message::{
    AgentId, Body, ConversationId, FailureContent, Message, MessageId, Receivers, RejectReason, Report,
};
use crate::queue::Queue;
use crate::task::{Constraint, Refusal, Requirements, TaskSpec};
use crate::time::{Duration, Instant};
use serde::Serialize;
use std::fmt;
use std::sync::Arc;

/// How an initiator runs its auctions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InitiatorConfig {
    /// How long a CFP waits for answers: its reply-by is the send time plus this.
    pub bid_window: Duration,
    /// How long a contractor may go without a progress report before it is presumed lost;
    /// none means an award holds until the contractor ends it (pre-mission allocation).
    pub progress_timeout: Option<Duration>,
    /// How many rounds (CFPs) the task may take in all, re-auctions and retries included.
    pub max_rounds: u32,
    /// Whether a closed round waits for [`Initiator::award`] or [`Initiator::revise`]
    /// (iterated contract net) instead of awarding at once.
    pub hold_award: bool,
}

impl Default for InitiatorConfig {
    /// A 2 s auction window (MissionLab's), a 10 s progress deadline, 5 rounds, award at once.
    fn default() -> Self {
        InitiatorConfig {
            bid_window: Duration::from_secs(2),
            progress_timeout: Some(Duration::from_secs(10)),
            max_rounds: 5,
            hold_award: false,
        }
    }
}

impl InitiatorConfig {
    /// The pre-mission configuration: one round, and an award that holds until the mission
    /// runs (no progress deadline).
    pub fn premission() -> InitiatorConfig {
        InitiatorConfig { progress_timeout: None, max_rounds: 1, ..InitiatorConfig::default() }
    }
}

/// How an addressed robot answered a round.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Answer {
    /// It bid (and was not awarded: its bid lapsed, or the round failed otherwise).
    Proposed(Bid),
    /// It refused, naming the constraints it fails.
    Refused(Refusal),
    /// It said nothing by the reply-by (counts as a refusal).
    Silent,
    /// It did not understand the CFP.
    NotUnderstood,
}

/// Why a round ended without the task done, so that another round follows.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RoundEnd {
    /// The contractor reneged, with the constraints needed to continue.
    Reneged {
        /// Who reneged.
        contractor: AgentId,
        /// What a robot needs to continue.
        needs: Requirements,
        /// Why.
        reason: String,
    },
    /// The contractor was silent past its progress deadline: presumed lost.
    Lost {
        /// Who.
        contractor: AgentId,
    },
    /// The award reached the contractor after its proposal had lapsed (or it did not
    /// understand it).
    Lapsed {
        /// Who.
        contractor: AgentId,
    },
    /// The contractor cancelled.
    Withdrew {
        /// Who.
        contractor: AgentId,
    },
    /// No proposal came, and some robots were silent: the round is retried.
    Unanswered {
        /// The robots that were silent.
        silent: Vec<AgentId>,
    },
    /// The initiator sent a revised CFP (iterated contract net).
    Revised {
        /// The bidders the revised CFP goes to.
        subset: Vec<AgentId>,
    },
}

/// Why a task failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// No robot bid above 0: every addressed robot's answer in the last round, and the
    /// requirements it was asked under.
    NoBids {
        /// The round.
        round: u32,
        /// Each addressed robot's answer, in id order.
        answers: Vec<(AgentId, Answer)>,
        /// The task's requirements in that round.
        requirements: Requirements,
    },
    /// No robot was left to ask: all were excluded (or none were given).
    NoRobots {
        /// The round.
        round: u32,
        /// The robots excluded.
        excluded: Vec<AgentId>,
    },
    /// The initiator cancelled the task.
    Cancelled {
        /// The round.
        round: u32,
    },
    /// The rounds ran out; the last one ended this way.
    OutOfRounds {
        /// How many rounds were used.
        rounds: u32,
        /// How the last one ended.
        last: RoundEnd,
    },
}

impl fmt::Display for RoundEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = |ids: &[AgentId]| ids.iter().map(|a| a.0.to_string()).collect::<Vec<_>>().join(", ");
        match self {
            RoundEnd::Reneged { contractor, reason, .. } => write!(f, "{contractor} reneged ({reason})"),
            RoundEnd::Lost { contractor } => write!(f, "{contractor} went silent past its progress deadline"),
            RoundEnd::Lapsed { contractor } => {
                write!(f, "the award reached {contractor} after its proposal lapsed")
            }
            RoundEnd::Withdrew { contractor } => write!(f, "{contractor} cancelled"),
            RoundEnd::Unanswered { silent } => {
                write!(f, "no proposal came; agents {} were silent", list(silent))
            }
            RoundEnd::Revised { subset } => write!(f, "a revised call went to agents {}", list(subset)),
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::NoBids { answers, .. } => {
                let refused = answers.iter().filter(|(_, a)| matches!(a, Answer::Refused(_))).count();
                let silent = answers.iter().filter(|(_, a)| matches!(a, Answer::Silent)).count();
                write!(f, "no robot bid above 0 ({refused} refused, {silent} silent of {})", answers.len())
            }
            Failure::NoRobots { excluded, .. } => {
                write!(f, "no robot left to ask ({} excluded)", excluded.len())
            }
            Failure::Cancelled { .. } => f.write_str("cancelled by the initiator"),
            Failure::OutOfRounds { rounds, last } => {
                write!(f, "gave up after {rounds} rounds; in the last, {last}")
            }
        }
    }
}

/// How a task ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The contractor reported it done.
    Done {
        /// The contractor.
        contractor: AgentId,
        /// Its report (done or a result).
        report: Report,
        /// The round it was awarded in.
        round: u32,
    },
    /// It failed, with the reason.
    Failed(Failure),
}

/// What an initiator tells its application.
#[derive(Debug, Clone, PartialEq)]
pub enum InitiatorEvent {
    /// A round closed with these proposals, best first (only with `hold_award`): call
    /// [`Initiator::award`] or [`Initiator::revise`].
    Proposals {
        /// The round.
        round: u32,
        /// The proposals, best first.
        proposals: Vec<(AgentId, Bid)>,
    },
    /// The task was awarded.
    Awarded {
        /// The round.
        round: u32,
        /// The contractor.
        contractor: AgentId,
        /// Its bid.
        bid: Bid,
    },
    /// A new round begins after the last one ended this way.
    Reauction {
        /// The new round.
        round: u32,
        /// How the last ended.
        after: RoundEnd,
    },
    /// The task ended.
    Ended(Outcome),
}

/// A call the machine's state does not allow.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InitiatorError {
    /// `award` or `revise` outside a held round.
    #[error("no round is waiting for a decision")]
    NotDeciding,
    /// `revise` with no bidder of the round in the subset.
    #[error("the revised CFP must go to at least one bidder of the round")]
    EmptySubset,
    /// The task has ended already, or not started.
    #[error("the task has {0}")]
    Inactive(&'static str),
}

/// An addressed robot's answer so far (small: one per addressed robot).
#[derive(Debug, Clone, Copy)]
enum Slot {
    Pending,
    /// Its proposal is `proposals[k]`.
    Proposed(u32),
    Refused(Refusal),
    NotUnderstood,
}

#[derive(Debug, Clone, Copy)]
struct Proposal {
    index: u32,
    bid: Bid,
    reply_by: Option<Instant>,
    id: Option<MessageId>,
}

#[derive(Debug)]
struct Round {
    round: u32,
    reply_by: Instant,
    addressed: Arc<[AgentId]>,
    slots: Vec<Slot>,
    /// The proposals in the order they came; withdrawn or lapsed ones have their slot reset.
    proposals: Vec<Proposal>,
    answered: usize,
    next_answer: usize,
}

impl Round {
    /// The live proposals: (agent, bid, the proposal).
    fn live(&self) -> impl Iterator<Item = (AgentId, &Proposal)> + '_ {
        self.proposals.iter().enumerate().filter_map(|(k, p)| match self.slots[p.index as usize] {
            Slot::Proposed(j) if j as usize == k => Some((self.addressed[p.index as usize], p)),
            _ => None,
        })
    }

    fn index(&mut self, agent: AgentId) -> Option<usize> {
        // Answers tend to come in the order the CFP listed its receivers: try the place after
        // the last answer first.
        let i = self.next_answer;
        if self.addressed.get(i) == Some(&agent) {
            self.next_answer = i + 1;
            return Some(i);
        }
        let i = self.addressed.binary_search(&agent).ok()?;
        self.next_answer = i + 1;
        Some(i)
    }
}

#[derive(Debug)]
enum State {
    Idle,
    Bidding(Round),
    Deciding(Round),
    Awarded { round: u32, contractor: AgentId, deadline: Option<Instant> },
    Ended,
}

/// One task's auctions, as a sans-IO state machine.
///
/// Call order: [`Initiator::new`], then [`Initiator::start`]; then, as things happen,
/// [`Initiator::handle_message`] for each message addressed to it and
/// [`Initiator::handle_timeout`] once the time [`Initiator::poll_timeout`] gave has come;
/// after each of these calls (and after `start`, `award`, `revise`, `cancel`) drain
/// [`Initiator::poll_transmit`] (send each message to its receivers) and
/// [`Initiator::poll_event`], then ask [`Initiator::poll_timeout`] again. Times given must
/// not go backwards.
#[derive(Debug)]
pub struct Initiator {
    me: AgentId,
    task: Arc<TaskSpec>,
    participants: Vec<AgentId>,
    config: InitiatorConfig,
    state: State,
    next_round: u32,
    next_id: u64,
    outbox: Queue<Message>,
    events: Queue<InitiatorEvent>,
    outcome: Option<Outcome>,
}

impl Initiator {
    /// An initiator `me` for `task`, which may address `participants`.
    pub fn new(
        me: AgentId,
        task: TaskSpec,
        participants: impl IntoIterator<Item = AgentId>,
        config: InitiatorConfig,
    ) -> Initiator {
        let mut participants: Vec<AgentId> = participants.into_iter().collect();
        participants.sort_unstable();
        participants.dedup();
        Initiator {
            me,
            task: Arc::new(task),
            participants,
            config,
            state: State::Idle,
            next_round: 0,
            next_id: 1,
            outbox: Queue::new(),
            events: Queue::new(),
            outcome: None,
        }
    }

    /// An initiator whose first round was decided before the mission: the pre-mission
    /// allocation of the hybrid design. Instead of [`Initiator::start`], it sends the award to
    /// `contractor` at once (round 0, quoting no proposal: the plan stands for it; the
    /// contractor takes it after [`Participant::expect_award`](crate::Participant::expect_award))
    /// and from then on watches the contract as any award, re-auctioning the task if the
    /// contractor reneges or falls silent.
    pub fn awarded(
        me: AgentId,
        task: TaskSpec,
        participants: impl IntoIterator<Item = AgentId>,
        config: InitiatorConfig,
        contractor: AgentId,
        bid: Bid,
        now: Instant,
    ) -> Initiator {
        let mut i = Initiator::new(me, task, participants, config);
        i.next_round = 1;
        let deadline = i.config.progress_timeout.map(|t| now + t);
        i.send(0, Receivers::One(contractor), None, deadline, Body::AcceptProposal(i.task.clone()));
        i.state = State::Awarded { round: 0, contractor, deadline };
        i.events.push(InitiatorEvent::Awarded { round: 0, contractor, bid });
        i
    }

    /// Sends the first CFP.
    pub fn start(&mut self, now: Instant) {
        if matches!(self.state, State::Idle) {
            self.begin_round(now, None);
        }
    }

    /// The task as it is now auctioned (with any tightened requirements and exclusions).
    pub fn task(&self) -> &TaskSpec {
        &self.task
    }

    /// The current contractor, if the task is awarded.
    pub fn contractor(&self) -> Option<AgentId> {
        match self.state {
            State::Awarded { contractor, .. } => Some(contractor),
            _ => None,
        }
    }

    /// The current round, if one is under way or awarded.
    pub fn round(&self) -> Option<u32> {
        match &self.state {
            State::Bidding(r) | State::Deciding(r) => Some(r.round),
            State::Awarded { round, .. } => Some(*round),
            State::Idle | State::Ended => None,
        }
    }

    /// How the task ended, once it has.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// Whether the task has ended.
    pub fn is_ended(&self) -> bool {
        matches!(self.state, State::Ended)
    }

    /// The next message to send.
    pub fn poll_transmit(&mut self) -> Option<Message> {
        self.outbox.pop()
    }

    /// The next event for the application.
    pub fn poll_event(&mut self) -> Option<InitiatorEvent> {
        self.events.pop()
    }

    /// When [`Initiator::handle_timeout`] must next be called, if ever.
    pub fn poll_timeout(&self) -> Option<Instant> {
        match &self.state {
            // The reply-by is the last instant an answer is on time.
            State::Bidding(r) => Some(r.reply_by + Duration(1)),
            State::Awarded { deadline, .. } => *deadline,
            _ => None,
        }
    }

    /// Acts on the time: closes a round whose reply-by has passed, presumes lost a contractor
    /// past its progress deadline.
    pub fn handle_timeout(&mut self, now: Instant) {
        match &self.state {
            State::Bidding(r) if now > r.reply_by => self.close(now),
            State::Awarded { contractor, deadline: Some(d), .. } if now >= *d => {
                let contractor = *contractor;
                self.reauction(now, RoundEnd::Lost { contractor }, Some(contractor), None);
            }
            _ => {}
        }
    }

    /// Takes a message addressed to this initiator.
    pub fn handle_message(&mut self, now: Instant, msg: &Message) {
        if msg.conversation.initiator != self.me || msg.conversation.task != self.task.id {
            return;
        }
        let from = msg.sender;
        let round = msg.conversation.round;
        match &msg.body {
            Body::Propose(bid) => self.on_propose(now, msg, *bid),
            Body::Refuse(refusal) => self.on_answer(now, from, round, Slot::Refused(*refusal)),
            Body::NotUnderstood(_) => {
                if self.is_contractor(from, round) {
                    self.reauction(now, RoundEnd::Lapsed { contractor: from }, None, None);
                } else {
                    self.on_answer(now, from, round, Slot::NotUnderstood);
                }
            }
            Body::Inform(report) => {
                if !self.is_contractor(from, round) {
                    return;
                }
                match report {
                    Report::Progress => {
                        if matches!(self.state, State::Awarded { deadline: Some(d), .. } if now >= d) {
                            // Too late: the contractor is presumed lost, whatever it says now.
                            self.handle_timeout(now);
                            return;
                        }
                        if let Some(t) = self.config.progress_timeout {
                            let deadline = now + t;
                            if let State::Awarded { deadline: d, .. } = &mut self.state {
                                *d = Some(deadline);
                            }
                            let accept =
                                self.reply(msg, Body::AcceptProposal(self.task.clone()), Some(deadline));
                            self.outbox.push(accept);
                        }
                    }
                    Report::Done | Report::Result(_) => {
                        self.end(Outcome::Done { contractor: from, report: report.clone(), round });
                    }
                }
            }
            Body::Failure(content) => {
                if !self.is_contractor(from, round) {
                    return;
                }
                match content.as_ref() {
                    FailureContent::Renege { needs, reason } => {
                        let after =
                            RoundEnd::Reneged { contractor: from, needs: *needs, reason: reason.clone() };
                        self.reauction(now, after, Some(from), Some(*needs));
                    }
                    FailureContent::Lapsed => {
                        self.reauction(now, RoundEnd::Lapsed { contractor: from }, None, None);
                    }
                }
            }
            Body::Cancel => {
                if self.is_contractor(from, round) {
                    self.reauction(now, RoundEnd::Withdrew { contractor: from }, Some(from), None);
                } else {
                    let declined = Slot::Refused(Refusal::because(Constraint::Declined));
                    self.withdraw_bid(now, from, round, declined);
                }
            }
            Body::Cfp(_) | Body::AcceptProposal(_) | Body::RejectProposal(_) => {
                let text = format!("an initiator does not take {}", msg.performative());
                let nu = self.reply(msg, Body::NotUnderstood(text), None);
                self.outbox.push(nu);
            }
        }
    }

    /// Awards a held round to its best bid.
    pub fn award(&mut self, now: Instant) -> Result<(), InitiatorError> {
        match std::mem::replace(&mut self.state, State::Ended) {
            State::Deciding(r) => {
                self.award_best(now, r);
                Ok(())
            }
            other => {
                self.state = other;
                Err(InitiatorError::NotDeciding)
            }
        }
    }

    /// Iterated contract net: rejects the held round's proposals and sends a revised CFP,
    /// with the requirements tightened by `needs` if given, to those of `subset` that bid.
    pub fn revise(
        &mut self,
        now: Instant,
        subset: &[AgentId],
        needs: Option<Requirements>,
    ) -> Result<(), InitiatorError> {
        let State::Deciding(r) = &self.state else { return Err(InitiatorError::NotDeciding) };
        let bidders: Vec<AgentId> = r.live().map(|(a, _)| a).collect();
        let mut chosen: Vec<AgentId> = subset.iter().copied().filter(|a| bidders.contains(a)).collect();
        chosen.sort_unstable();
        chosen.dedup();
        if chosen.is_empty() {
            return Err(InitiatorError::EmptySubset);
        }
        let round = r.round;
        self.send_reject(round, bidders, RejectReason::Revised);
        self.reauction_to(now, RoundEnd::Revised { subset: chosen.clone() }, None, needs, Some(chosen));
        Ok(())
    }

    /// Cancels the task: whoever is bidding or holds it is told, and it ends failed.
    pub fn cancel(&mut self, _now: Instant) -> Result<(), InitiatorError> {
        let round = self.round().unwrap_or(0);
        match std::mem::replace(&mut self.state, State::Ended) {
            State::Ended => return Err(InitiatorError::Inactive("ended")),
            State::Idle => {}
            State::Bidding(r) | State::Deciding(r) => {
                self.send(r.round, Receivers::Many(r.addressed.clone()), None, None, Body::Cancel);
            }
            State::Awarded { round, contractor, .. } => {
                self.send(round, Receivers::One(contractor), None, None, Body::Cancel);
            }
        }
        self.end(Outcome::Failed(Failure::Cancelled { round }));
        Ok(())
    }

    // --- inside --------------------------------------------------------------------------------

    fn is_contractor(&self, agent: AgentId, round: u32) -> bool {
        matches!(self.state, State::Awarded { round: r, contractor, .. } if r == round && contractor == agent)
    }

    fn on_propose(&mut self, now: Instant, msg: &Message, bid: Bid) {
        let from = msg.sender;
        let round = msg.conversation.round;
        let reason = match &mut self.state {
            State::Bidding(r) if r.round == round => match r.index(from) {
                None => Some(RejectReason::NotAddressed),
                Some(_) if now > r.reply_by => Some(RejectReason::Late),
                Some(i) => {
                    if matches!(r.slots[i], Slot::Pending) {
                        r.slots[i] = Slot::Proposed(r.proposals.len() as u32);
                        r.proposals.push(Proposal {
                            index: i as u32,
                            bid,
                            reply_by: msg.reply_by,
                            id: msg.reply_with,
                        });
                        r.answered += 1;
                        if r.answered == r.slots.len() {
                            self.close(now);
                        }
                    }
                    None
                }
            },
            // A duplicate of the winning proposal changes nothing.
            State::Awarded { round: r, contractor, .. } if *r == round && *contractor == from => None,
            // A duplicate of a proposal held for the decision changes nothing; any other is late.
            State::Deciding(r) if r.round == round => match r.addressed.binary_search(&from) {
                Ok(i) if matches!(r.slots[i], Slot::Proposed(_)) => None,
                _ => Some(RejectReason::Late),
            },
            State::Ended => Some(RejectReason::Closed),
            _ => Some(RejectReason::Late),
        };
        if let Some(reason) = reason {
            let rej = self.reply(msg, Body::RejectProposal(reason), None);
            self.outbox.push(rej);
        }
    }

    fn on_answer(&mut self, now: Instant, from: AgentId, round: u32, slot: Slot) {
        if let State::Bidding(r) = &mut self.state {
            if r.round == round && now <= r.reply_by {
                if let Some(i) = r.index(from) {
                    if matches!(r.slots[i], Slot::Pending) {
                        r.slots[i] = slot;
                        r.answered += 1;
                        if r.answered == r.slots.len() {
                            self.close(now);
                        }
                    }
                }
            }
        }
    }

    fn withdraw_bid(&mut self, now: Instant, from: AgentId, round: u32, slot: Slot) {
        if let State::Bidding(r) = &mut self.state {
            if r.round == round {
                if let Some(i) = r.index(from) {
                    match r.slots[i] {
                        Slot::Pending => self.on_answer(now, from, round, slot),
                        Slot::Proposed(_) => r.slots[i] = slot,
                        _ => {}
                    }
                }
            }
        }
    }

    fn next_message_id(&mut self) -> MessageId {
        // Counted from 1; 2^64 messages will not be sent.
        let id = MessageId::new(self.next_id).unwrap_or(MessageId(std::num::NonZeroU64::MIN));
        self.next_id += 1;
        id
    }

    fn conversation(&self, round: u32) -> ConversationId {
        ConversationId { initiator: self.me, task: self.task.id, round }
    }

    fn send(
        &mut self,
        round: u32,
        receivers: Receivers,
        in_reply_to: Option<MessageId>,
        reply_by: Option<Instant>,
        body: Body,
    ) {
        let reply_with = Some(self.next_message_id());
        self.outbox.push(Message {
            sender: self.me,
            receivers,
            conversation: self.conversation(round),
            reply_with,
            in_reply_to,
            reply_by,
            body,
        });
    }

    fn reply(&mut self, to: &Message, body: Body, reply_by: Option<Instant>) -> Message {
        Message {
            sender: self.me,
            receivers: Receivers::One(to.sender),
            conversation: to.conversation,
            reply_with: Some(self.next_message_id()),
            in_reply_to: to.reply_with,
            reply_by,
            body,
        }
    }

    fn send_reject(&mut self, round: u32, mut to: Vec<AgentId>, reason: RejectReason) {
        if to.is_empty() {
            return;
        }
        to.sort_unstable();
        self.send(round, Receivers::of(to), None, None, Body::RejectProposal(reason));
    }

    fn begin_round(&mut self, now: Instant, only: Option<Vec<AgentId>>) {
        let round = self.next_round;
        self.next_round += 1;
        let addressed: Vec<AgentId> = match only {
            Some(list) => list.into_iter().filter(|a| !self.task.excludes(*a)).collect(),
            None => self.participants.iter().copied().filter(|a| !self.task.excludes(*a)).collect(),
        };
        if addressed.is_empty() {
            let excluded = self.task.excluded.clone();
            self.state = State::Ended;
            self.end(Outcome::Failed(Failure::NoRobots { round, excluded }));
            return;
        }
        let reply_by = now + self.config.bid_window;
        let addressed: Arc<[AgentId]> = addressed.into();
        let receivers = match *addressed {
            [one] => Receivers::One(one),
            _ => Receivers::Many(addressed.clone()),
        };
        self.send(round, receivers, None, Some(reply_by), Body::Cfp(self.task.clone()));
        let slots = vec![Slot::Pending; addressed.len()];
        self.state = State::Bidding(Round {
            round,
            reply_by,
            addressed,
            slots,
            proposals: Vec::new(),
            answered: 0,
            next_answer: 0,
        });
    }

    fn close(&mut self, now: Instant) {
        let State::Bidding(mut r) = std::mem::replace(&mut self.state, State::Ended) else { return };
        lapse(&mut r, now);
        if r.live().next().is_none() {
            self.no_bids(now, r);
            return;
        }
        if self.config.hold_award {
            let mut proposals: Vec<(AgentId, Bid)> = r.live().map(|(a, p)| (a, p.bid)).collect();
            proposals.sort_by(|a, b| b.1.value.total_cmp(&a.1.value).then(a.0.cmp(&b.0)));
            self.events.push(InitiatorEvent::Proposals { round: r.round, proposals });
            self.state = State::Deciding(r);
            return;
        }
        self.award_best(now, r);
    }

    /// A round closed without a proposal: retried if some robot was silent and rounds
    /// remain, else the task fails with every answer.
    fn no_bids(&mut self, now: Instant, r: Round) {
        let silent: Vec<AgentId> = r
            .addressed
            .iter()
            .zip(&r.slots)
            .filter(|(_, s)| matches!(s, Slot::Pending))
            .map(|(a, _)| *a)
            .collect();
        if !silent.is_empty() && self.next_round < self.config.max_rounds {
            self.events.push(InitiatorEvent::Reauction {
                round: self.next_round,
                after: RoundEnd::Unanswered { silent },
            });
            self.begin_round(now, None);
            return;
        }
        let answers = r
            .addressed
            .iter()
            .zip(&r.slots)
            .map(|(a, s)| {
                let ans = match s {
                    Slot::Pending => Answer::Silent,
                    Slot::Proposed(k) => Answer::Proposed(r.proposals[*k as usize].bid),
                    Slot::Refused(x) => Answer::Refused(*x),
                    Slot::NotUnderstood => Answer::NotUnderstood,
                };
                (*a, ans)
            })
            .collect();
        let requirements = self.task.requirements;
        self.end(Outcome::Failed(Failure::NoBids { round: r.round, answers, requirements }));
    }

    fn award_best(&mut self, now: Instant, mut r: Round) {
        lapse(&mut r, now);
        // Highest bid; ties to the lower id.
        let mut best: Option<(AgentId, Proposal)> = None;
        for (agent, p) in r.live() {
            let better = match &best {
                None => true,
                Some((a, q)) => p.bid.value > q.bid.value || (p.bid.value == q.bid.value && agent < *a),
            };
            if better {
                best = Some((agent, *p));
            }
        }
        let Some((contractor, Proposal { bid, id, .. })) = best else {
            self.no_bids(now, r);
            return;
        };
        let losers: Vec<AgentId> = r.live().map(|(a, _)| a).filter(|a| *a != contractor).collect();
        let deadline = self.config.progress_timeout.map(|t| now + t);
        self.send(r.round, Receivers::One(contractor), id, deadline, Body::AcceptProposal(self.task.clone()));
        self.send_reject(r.round, losers, RejectReason::Outbid);
        self.state = State::Awarded { round: r.round, contractor, deadline };
        self.events.push(InitiatorEvent::Awarded { round: r.round, contractor, bid });
    }

    fn reauction(
        &mut self,
        now: Instant,
        after: RoundEnd,
        exclude: Option<AgentId>,
        needs: Option<Requirements>,
    ) {
        self.reauction_to(now, after, exclude, needs, None);
    }

    fn reauction_to(
        &mut self,
        now: Instant,
        after: RoundEnd,
        exclude: Option<AgentId>,
        needs: Option<Requirements>,
        only: Option<Vec<AgentId>>,
    ) {
        if exclude.is_some() || needs.is_some() {
            let task = Arc::make_mut(&mut self.task);
            if let Some(a) = exclude {
                task.exclude(a);
            }
            if let Some(n) = needs {
                task.requirements = task.requirements.tightened(&n);
            }
        }
        if self.next_round >= self.config.max_rounds {
            self.state = State::Ended;
            self.end(Outcome::Failed(Failure::OutOfRounds { rounds: self.next_round, last: after }));
            return;
        }
        self.events.push(InitiatorEvent::Reauction { round: self.next_round, after });
        self.begin_round(now, only);
    }

    fn end(&mut self, outcome: Outcome) {
        self.state = State::Ended;
        self.events.push(InitiatorEvent::Ended(outcome.clone()));
        self.outcome = Some(outcome);
    }
}

/// A proposal whose own reply-by has passed has been taken as rejected by its bidder: it
/// counts as silence.
fn lapse(r: &mut Round, now: Instant) {
    for (k, p) in r.proposals.iter().enumerate() {
        if p.reply_by.is_some_and(|t| now > t) {
            let slot = &mut r.slots[p.index as usize];
            if matches!(slot, Slot::Proposed(j) if *j as usize == k) {
                *slot = Slot::Pending;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_reads_as_a_sentence_not_a_debug_dump() {
        let f = Failure::OutOfRounds {
            rounds: 3,
            last: RoundEnd::Reneged {
                contractor: AgentId(4),
                needs: Requirements::default(),
                reason: "out of fuel".into(),
            },
        };
        assert_eq!(f.to_string(), "gave up after 3 rounds; in the last, agent 4 reneged (out of fuel)");
        let silent = RoundEnd::Unanswered { silent: vec![AgentId(1), AgentId(2)] };
        assert_eq!(silent.to_string(), "no proposal came; agents 1, 2 were silent");
    }
}
