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
//! - a running contract may be challenged ([`Initiator::challenge`]: a robot became free, a
//!   new asset in the paper's words): a CFP of a new round goes to the robots named, and the
//!   best proposal is sent to the contractor (inform, challenge); the contractor yields the
//!   task (failure, yielded: the challenger is awarded it at once, the yielder not excluded)
//!   or keeps it (progress, quoting the challenge); a challenge that fails does not use up a
//!   round;
//! - a renege may say where the moving target was (a sighting): the next round's CFP has it;
//! - iterated contract net (FIPA SC00030): with `hold_award`, a closed round waits for
//!   [`Initiator::award`] or [`Initiator::revise`], which sends a revised CFP to a subset of the
//!   bidders.
//!
//! Nothing that arrives after a round or the task has ended changes its outcome: a message of
//! an ended round is ignored (a proposal is answered with reject-proposal).

use crate::bid::Bid;
use crate::id::AgentId;
use crate::message::{
    Body, ConversationId, FailureContent, Message, MessageId, Receivers, RejectReason, Report,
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

/// Why a round ended without the task done, so that another round follows. The contractor
/// named is the robot that held the award in that round; those that renege or are lost are
/// excluded from the later rounds, those that yield or lapse are not.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RoundEnd {
    /// The contractor reneged, with the constraints needed to continue.
    Reneged {
        /// The robot that reneged.
        contractor: AgentId,
        /// What a robot needs to continue: the next round's CFP is tightened by it.
        needs: Requirements,
        /// The contractor's own words, for the operator.
        reason: String,
    },
    /// The contractor was silent past its progress deadline: presumed lost.
    Lost {
        /// The robot presumed lost.
        contractor: AgentId,
    },
    /// The award reached the contractor after its proposal had lapsed (or it did not
    /// understand it).
    Lapsed {
        /// The robot that answered the award with failure (lapsed).
        contractor: AgentId,
    },
    /// The contractor yielded the task to a better placed robot it was told of.
    Yielded {
        /// The robot that gave the task up.
        contractor: AgentId,
        /// The contractor's own words, naming the two bids.
        reason: String,
    },
    /// The contractor cancelled the contract.
    Withdrew {
        /// The robot that cancelled.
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

/// Why a task failed. Rounds are counted from 0, as the conversation ids number them.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// No robot bid above 0: every addressed robot's answer in the last round, and the
    /// requirements it was asked under.
    NoBids {
        /// The last round, the one nobody bid in.
        round: u32,
        /// Each addressed robot's answer, in id order.
        answers: Vec<(AgentId, Answer)>,
        /// The task's requirements in that round.
        requirements: Requirements,
    },
    /// No robot was left to ask: all were excluded (or none were given).
    NoRobots {
        /// The round that found nobody to ask.
        round: u32,
        /// The robots excluded (reneged on the task or lost doing it), in ascending order.
        excluded: Vec<AgentId>,
    },
    /// The initiator cancelled the task.
    Cancelled {
        /// The round open when it was cancelled.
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
            RoundEnd::Yielded { contractor, reason } => write!(f, "{contractor} yielded the task ({reason})"),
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
        /// The robot that did it.
        contractor: AgentId,
        /// Its inform: done, or a result.
        report: Report,
        /// The round it was awarded in.
        round: u32,
    },
    /// It failed, with the reason.
    Failed(Failure),
}

/// A robot's live proposal in a round.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentBid {
    /// The robot that proposed.
    pub agent: AgentId,
    /// The bid it proposed, with its terms.
    pub bid: Bid,
}

/// What an initiator tells its application. Rounds are counted from 0, as the conversation ids
/// number them.
#[derive(Debug, Clone, PartialEq)]
pub enum InitiatorEvent {
    /// A round closed with these proposals, best first (only with `hold_award`): call
    /// [`Initiator::award`] or [`Initiator::revise`].
    Proposals {
        /// The round that closed.
        round: u32,
        /// The proposals, best first: the highest bid, ties to the lower id.
        proposals: Vec<AgentBid>,
    },
    /// The task was awarded.
    Awarded {
        /// The round it was awarded in.
        round: u32,
        /// The robot awarded the task: the best bid (ties to the lower id), or the one named.
        contractor: AgentId,
        /// The bid it won with.
        bid: Bid,
    },
    /// A new round begins after the last one ended this way.
    Reauction {
        /// The new round's number.
        round: u32,
        /// How the round before it ended.
        after: RoundEnd,
    },
    /// The task ended, done or failed; nothing more comes from this initiator.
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
    /// `challenge` when the task has no contractor.
    #[error("the task is not awarded")]
    NotAwarded,
    /// `challenge` while a challenge is under way.
    #[error("a challenge of the contract is under way")]
    Challenging,
    /// `challenge` with no robot to ask (all excluded, or only the contractor named).
    #[error("no robot to challenge the contractor")]
    NoChallengers,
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
    /// The live proposals (neither withdrawn nor lapsed), each with its robot, in the order they came.
    fn live(&self) -> impl Iterator<Item = (AgentId, &Proposal)> + '_ {
        self.proposals.iter().enumerate().filter_map(|(k, p)| match self.slots[p.index as usize] {
            Slot::Proposed(j) if j as usize == k => Some((self.addressed[p.index as usize], p)),
            _ => None,
        })
    }

    /// Records a proposal of this round: whether it was the last answer awaited, or why it
    /// is rejected.
    fn propose(&mut self, now: Instant, msg: &Message, bid: Bid) -> Result<bool, RejectReason> {
        let i = self.index(msg.sender).ok_or(RejectReason::NotAddressed)?;
        if now > self.reply_by {
            return Err(RejectReason::Late);
        }
        if !matches!(self.slots[i], Slot::Pending) {
            return Ok(false);
        }
        self.slots[i] = Slot::Proposed(self.proposals.len() as u32);
        self.proposals.push(Proposal { index: i as u32, bid, reply_by: msg.reply_by, id: msg.reply_with });
        self.answered += 1;
        Ok(self.answered == self.slots.len())
    }

    /// Records an answer other than a proposal: whether it was the last awaited.
    fn answer(&mut self, now: Instant, from: AgentId, slot: Slot) -> bool {
        if now > self.reply_by {
            return false;
        }
        let Some(i) = self.index(from) else { return false };
        if !matches!(self.slots[i], Slot::Pending) {
            return false;
        }
        self.slots[i] = slot;
        self.answered += 1;
        self.answered == self.slots.len()
    }

    /// A bidder withdraws (cancels): its proposal no longer counts, or its silence becomes
    /// this answer. Whether it was the last answer awaited.
    fn withdraw(&mut self, now: Instant, from: AgentId, slot: Slot) -> bool {
        let Some(i) = self.addressed.binary_search(&from).ok() else { return false };
        match self.slots[i] {
            Slot::Pending => self.answer(now, from, slot),
            Slot::Proposed(_) => {
                self.slots[i] = slot;
                false
            }
            _ => false,
        }
    }

    /// The best live proposal: the highest bid, ties to the lower id.
    fn best(&self) -> Option<(AgentId, Proposal)> {
        let mut best: Option<(AgentId, Proposal)> = None;
        for (agent, p) in self.live() {
            let better = match &best {
                None => true,
                Some((a, q)) => p.bid.value > q.bid.value || (p.bid.value == q.bid.value && agent < *a),
            };
            if better {
                best = Some((agent, *p));
            }
        }
        best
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
    Awarded { round: u32, contractor: AgentId, deadline: Option<Instant>, challenge: Option<Box<Challenge>> },
    Ended,
}

/// A challenge to a running contract.
#[derive(Debug)]
enum Challenge {
    /// Its CFP is out.
    Bidding(Round),
    /// Its best proposal went to the contractor (in message `asked`): it yields or keeps.
    Offered { round: Round, challenger: AgentId, proposal: Proposal, asked: Option<MessageId> },
}

impl Challenge {
    /// When it must be acted on: its round's close, or the offered proposal's lapse.
    fn timer(&self) -> Instant {
        match self {
            Challenge::Bidding(r) => r.reply_by + Duration(1),
            Challenge::Offered { round, proposal, .. } => {
                proposal.reply_by.unwrap_or(round.reply_by) + Duration(1)
            }
        }
    }
}

/// Which round an answer completed (the last awaited of it came), if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Completed {
    /// None: answers are still awaited, or the answer counted in no open round.
    Nothing,
    /// The task's auction round.
    Auction,
    /// A challenge's round, of the running contract.
    Challenge,
}

impl Completed {
    /// The auction round if `last` (the answer was its last awaited).
    fn auction_if(last: bool) -> Completed {
        if last { Completed::Auction } else { Completed::Nothing }
    }

    /// The challenge's round if `last` (the answer was its last awaited).
    fn challenge_if(last: bool) -> Completed {
        if last { Completed::Challenge } else { Completed::Nothing }
    }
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
    /// Challenge rounds that did not change the contractor: they do not count against
    /// `max_rounds`.
    spare_rounds: u32,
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
            spare_rounds: 0,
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
        i.state = State::Awarded { round: 0, contractor, deadline, challenge: None };
        i.events.push(InitiatorEvent::Awarded { round: 0, contractor, bid });
        i
    }

    /// An initiator that takes over a contract another initiator made, now gone (the runtime
    /// leader lost and succeeded): `contractor` says it holds `task` from `round` of the gone
    /// initiator's auction ([`Report::Holding`]), and from now on the contract is watched as
    /// any award, in the conversation of the same task and round with `me`. It sends the
    /// contractor a renewal at once (accept-proposal, its reply-by the progress deadline, quoting
    /// nothing) and tells no event: the award was the gone initiator's. Instead of
    /// [`Initiator::start`].
    pub fn adopted(
        me: AgentId,
        task: TaskSpec,
        participants: impl IntoIterator<Item = AgentId>,
        config: InitiatorConfig,
        contractor: AgentId,
        round: u32,
        now: Instant,
    ) -> Initiator {
        let mut i = Initiator::new(me, task, participants, config);
        i.next_round = round.saturating_add(1);
        let deadline = i.config.progress_timeout.map(|t| now + t);
        i.send(round, Receivers::One(contractor), None, deadline, Body::AcceptProposal(i.task.clone()));
        i.state = State::Awarded { round, contractor, deadline, challenge: None };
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
            State::Awarded { deadline, challenge, .. } => {
                let timer = challenge.as_ref().map(|c| c.timer());
                match (*deadline, timer) {
                    (Some(d), Some(t)) => Some(d.min(t)),
                    (d, t) => d.or(t),
                }
            }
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
            State::Awarded { challenge: Some(c), .. } if now >= c.timer() => match c.as_ref() {
                Challenge::Bidding(_) => self.close_challenge(now),
                // The contractor did not answer while the offer held: it keeps the task.
                Challenge::Offered { .. } => self.drop_challenge(RejectReason::Outbid),
            },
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
                    Report::Challenge(_) => {
                        let text = "an initiator does not take a challenge".to_string();
                        let nu = self.reply(msg, Body::NotUnderstood(text), None);
                        self.outbox.push(nu);
                    }
                    // A contractor that tells again what it holds is at work on it.
                    Report::Progress | Report::Holding(_) => {
                        // Progress quoting the challenge: the contractor keeps the task.
                        if let State::Awarded { challenge: Some(c), .. } = &self.state {
                            if let Challenge::Offered { asked: Some(q), .. } = c.as_ref() {
                                if msg.in_reply_to == Some(*q) {
                                    self.drop_challenge(RejectReason::Outbid);
                                }
                            }
                        }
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
                    FailureContent::Renege { needs, reason, target } => {
                        if let Some(seen) = target {
                            let task = Arc::make_mut(&mut self.task);
                            task.location = Some(seen.location);
                            let moving = seen.velocity[0].hypot(seen.velocity[1]) > 1e-9;
                            task.velocity = moving.then_some(seen.velocity);
                        }
                        let after =
                            RoundEnd::Reneged { contractor: from, needs: *needs, reason: reason.clone() };
                        self.reauction(now, after, Some(from), Some(*needs));
                    }
                    FailureContent::Yielded { reason } => self.on_yield(now, from, reason.clone()),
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
            State::Awarded { round, contractor, challenge, .. } => {
                self.send(round, Receivers::One(contractor), None, None, Body::Cancel);
                if let Some(c) = challenge {
                    self.reject_challenge(*c, RejectReason::Closed);
                }
            }
        }
        self.end(Outcome::Failed(Failure::Cancelled { round }));
        Ok(())
    }

    /// Challenges the running contract: a CFP of a new round goes to those of `candidates`
    /// that may take the task (not excluded, not the contractor), e.g. a robot that has just
    /// become free. When the round closes, its best proposal is sent to the contractor, which
    /// yields the task to it if it is much better placed (see
    /// [`ParticipantConfig::yield_margin`](crate::ParticipantConfig::yield_margin)) or keeps
    /// it. A challenge that changes nothing does not count against `max_rounds`.
    pub fn challenge(
        &mut self,
        now: Instant,
        candidates: impl IntoIterator<Item = AgentId>,
    ) -> Result<(), InitiatorError> {
        let State::Awarded { contractor, challenge, .. } = &self.state else {
            return Err(InitiatorError::NotAwarded);
        };
        if challenge.is_some() {
            return Err(InitiatorError::Challenging);
        }
        let contractor = *contractor;
        let mut addressed: Vec<AgentId> = candidates
            .into_iter()
            .filter(|a| *a != contractor && *a != self.me && !self.task.excludes(*a))
            .filter(|a| self.participants.binary_search(a).is_ok())
            .collect();
        addressed.sort_unstable();
        addressed.dedup();
        if addressed.is_empty() {
            return Err(InitiatorError::NoChallengers);
        }
        let round = self.next_round;
        self.next_round += 1;
        let r = self.open_round(now, round, addressed);
        if let State::Awarded { challenge, .. } = &mut self.state {
            *challenge = Some(Box::new(Challenge::Bidding(r)));
        }
        Ok(())
    }

    // --- inside --------------------------------------------------------------------------------

    fn is_contractor(&self, agent: AgentId, round: u32) -> bool {
        matches!(self.state, State::Awarded { round: r, contractor, .. } if r == round && contractor == agent)
    }

    fn on_propose(&mut self, now: Instant, msg: &Message, bid: Bid) {
        let from = msg.sender;
        let round = msg.conversation.round;
        let mut complete = Completed::Nothing;
        let reason = match &mut self.state {
            State::Bidding(r) if r.round == round => match r.propose(now, msg, bid) {
                Ok(last) => {
                    complete = Completed::auction_if(last);
                    None
                }
                Err(e) => Some(e),
            },
            // A duplicate of the winning proposal changes nothing.
            State::Awarded { round: r, contractor, .. } if *r == round && *contractor == from => None,
            State::Awarded { challenge: Some(c), .. } => match c.as_mut() {
                Challenge::Bidding(r) if r.round == round => match r.propose(now, msg, bid) {
                    Ok(last) => {
                        complete = Completed::challenge_if(last);
                        None
                    }
                    Err(e) => Some(e),
                },
                Challenge::Offered { round: r, challenger, .. }
                    if r.round == round && *challenger == from =>
                {
                    None
                }
                _ => Some(RejectReason::Late),
            },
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
        self.close_completed(now, complete);
    }

    fn on_answer(&mut self, now: Instant, from: AgentId, round: u32, slot: Slot) {
        let complete = match &mut self.state {
            State::Bidding(r) if r.round == round => Completed::auction_if(r.answer(now, from, slot)),
            State::Awarded { challenge: Some(c), .. } => match c.as_mut() {
                Challenge::Bidding(r) if r.round == round => {
                    Completed::challenge_if(r.answer(now, from, slot))
                }
                _ => Completed::Nothing,
            },
            _ => Completed::Nothing,
        };
        self.close_completed(now, complete);
    }

    fn withdraw_bid(&mut self, now: Instant, from: AgentId, round: u32, slot: Slot) {
        let mut challenger_left = false;
        let complete = match &mut self.state {
            State::Bidding(r) if r.round == round => Completed::auction_if(r.withdraw(now, from, slot)),
            State::Awarded { challenge: Some(c), .. } => match c.as_mut() {
                Challenge::Bidding(r) if r.round == round => {
                    Completed::challenge_if(r.withdraw(now, from, slot))
                }
                Challenge::Offered { round: r, challenger, .. } => {
                    challenger_left = r.round == round && *challenger == from;
                    Completed::Nothing
                }
                _ => Completed::Nothing,
            },
            _ => Completed::Nothing,
        };
        if challenger_left {
            // The challenger withdrew: the contractor keeps the task (its answer, if it yields
            // after all, re-auctions it).
            if let State::Awarded { challenge, .. } = &mut self.state {
                *challenge = None;
            }
            self.spare_rounds += 1;
        }
        self.close_completed(now, complete);
    }

    /// Closes the round an answer completed, if it completed one.
    fn close_completed(&mut self, now: Instant, complete: Completed) {
        match complete {
            Completed::Auction => self.close(now),
            Completed::Challenge => self.close_challenge(now),
            Completed::Nothing => {}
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
        let r = self.open_round(now, round, addressed);
        self.state = State::Bidding(r);
    }

    /// Sends round `round`'s CFP to `addressed` (in id order, not empty).
    fn open_round(&mut self, now: Instant, round: u32, addressed: Vec<AgentId>) -> Round {
        let reply_by = now + self.config.bid_window;
        let addressed: Arc<[AgentId]> = addressed.into();
        let receivers = match *addressed {
            [one] => Receivers::One(one),
            _ => Receivers::Many(addressed.clone()),
        };
        self.send(round, receivers, None, Some(reply_by), Body::Cfp(self.task.clone()));
        let slots = vec![Slot::Pending; addressed.len()];
        Round { round, reply_by, addressed, slots, proposals: Vec::new(), answered: 0, next_answer: 0 }
    }

    /// Rounds used so far, failed challenges not counted.
    fn rounds_used(&self) -> u32 {
        self.next_round - self.spare_rounds
    }

    /// A challenge's round closed: its best proposal goes to the contractor, or, with none,
    /// the challenge ends.
    fn close_challenge(&mut self, now: Instant) {
        let State::Awarded { round: contract, contractor, challenge, .. } = &mut self.state else { return };
        let (contract, contractor) = (*contract, *contractor);
        let Some(c) = challenge.take() else { return };
        let Challenge::Bidding(mut r) = *c else {
            *challenge = Some(c);
            return;
        };
        lapse(&mut r, now);
        let Some((challenger, proposal)) = r.best() else {
            self.spare_rounds += 1;
            return;
        };
        let losers: Vec<AgentId> = r.live().map(|(a, _)| a).filter(|a| *a != challenger).collect();
        self.send_reject(r.round, losers, RejectReason::Outbid);
        let asked = Some(self.next_message_id());
        self.outbox.push(Message {
            sender: self.me,
            receivers: Receivers::One(contractor),
            conversation: self.conversation(contract),
            reply_with: asked,
            in_reply_to: None,
            reply_by: proposal.reply_by,
            body: Body::Inform(Report::Challenge(proposal.bid)),
        });
        if let State::Awarded { challenge, .. } = &mut self.state {
            *challenge = Some(Box::new(Challenge::Offered { round: r, challenger, proposal, asked }));
        }
    }

    /// Ends a challenge under way, rejecting its live proposals with `reason`.
    fn drop_challenge(&mut self, reason: RejectReason) {
        let c = match &mut self.state {
            State::Awarded { challenge, .. } => challenge.take(),
            _ => None,
        };
        if let Some(c) = c {
            self.spare_rounds += 1;
            self.reject_challenge(*c, reason);
        }
    }

    fn reject_challenge(&mut self, c: Challenge, reason: RejectReason) {
        match c {
            Challenge::Bidding(r) => {
                let live: Vec<AgentId> = r.live().map(|(a, _)| a).collect();
                self.send_reject(r.round, live, reason);
            }
            Challenge::Offered { round, challenger, .. } => {
                self.send_reject(round.round, vec![challenger], reason)
            }
        }
    }

    /// The contractor yielded: the challenger it was offered takes the task if its proposal
    /// still holds; otherwise the task is auctioned again (the yielder not excluded).
    fn on_yield(&mut self, now: Instant, from: AgentId, reason: String) {
        let after = RoundEnd::Yielded { contractor: from, reason };
        let challenge = match &mut self.state {
            State::Awarded { challenge, .. } => challenge.take(),
            _ => None,
        };
        match challenge.map(|c| *c) {
            Some(Challenge::Offered { round, challenger, proposal, .. })
                if proposal.reply_by.is_none_or(|t| now <= t) =>
            {
                self.events.push(InitiatorEvent::Reauction { round: round.round, after });
                let deadline = self.config.progress_timeout.map(|t| now + t);
                let task = self.task.clone();
                self.send(
                    round.round,
                    Receivers::One(challenger),
                    proposal.id,
                    deadline,
                    Body::AcceptProposal(task),
                );
                self.state =
                    State::Awarded { round: round.round, contractor: challenger, deadline, challenge: None };
                self.events.push(InitiatorEvent::Awarded {
                    round: round.round,
                    contractor: challenger,
                    bid: proposal.bid,
                });
            }
            other => {
                if let Some(c) = other {
                    self.spare_rounds += 1;
                    self.reject_challenge(c, RejectReason::Revised);
                }
                self.reauction(now, after, None, None);
            }
        }
    }

    fn close(&mut self, now: Instant) {
        let State::Bidding(mut r) = std::mem::replace(&mut self.state, State::Ended) else { return };
        lapse(&mut r, now);
        if r.live().next().is_none() {
            self.no_bids(now, r);
            return;
        }
        if self.config.hold_award {
            let mut proposals: Vec<AgentBid> =
                r.live().map(|(agent, p)| AgentBid { agent, bid: p.bid }).collect();
            proposals.sort_by(|a, b| b.bid.value.total_cmp(&a.bid.value).then(a.agent.cmp(&b.agent)));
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
        if !silent.is_empty() && self.rounds_used() < self.config.max_rounds {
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
        let Some((contractor, Proposal { bid, id, .. })) = r.best() else {
            self.no_bids(now, r);
            return;
        };
        let losers: Vec<AgentId> = r.live().map(|(a, _)| a).filter(|a| *a != contractor).collect();
        let deadline = self.config.progress_timeout.map(|t| now + t);
        self.send(r.round, Receivers::One(contractor), id, deadline, Body::AcceptProposal(self.task.clone()));
        self.send_reject(r.round, losers, RejectReason::Outbid);
        self.state = State::Awarded { round: r.round, contractor, deadline, challenge: None };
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
        self.drop_challenge(RejectReason::Revised);
        if exclude.is_some() || needs.is_some() {
            let task = Arc::make_mut(&mut self.task);
            if let Some(a) = exclude {
                task.exclude(a);
            }
            if let Some(n) = needs {
                task.requirements = task.requirements.tightened(&n);
            }
        }
        if self.rounds_used() >= self.config.max_rounds {
            self.state = State::Ended;
            self.end(Outcome::Failed(Failure::OutOfRounds { rounds: self.rounds_used(), last: after }));
            return;
        }
        self.events.push(InitiatorEvent::Reauction { round: self.next_round, after });
        self.begin_round(now, only);
    }

    fn end(&mut self, outcome: Outcome) {
        self.drop_challenge(RejectReason::Closed);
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
