//! A robot's part in the runtime Contract Net: the bidder (one armada-cnp participant machine,
//! bidding with the robot's live state) and the leader (one initiator machine per task it
//! injects). The executor feeds them the messages and the time, drains what they send, and
//! answers the CNP triggers from their state; the CNP behaviours act on them.
//!
//! Reallocation works both ways, as the paper has it: a contractor that cannot go on reneges
//! (saying where a moving target was last seen, dead-reckoned to the renege), and the leader,
//! when a robot becomes free, challenges every running contract with it: a contractor whose own
//! bid is much worse ([`YIELD_MARGIN`]) yields the task to it.
//!
//! The paper's lesioned baseline (reneging and reallocation switched off) is a setting here:
//! a lesioned bidder never reneges (it stops work on a fault and keeps its contract) nor
//! yields, and a lesioned leader never re-auctions (one round, no progress deadline) nor
//! challenges.

use crate::geom::Vec2;
use crate::world::{Comms, Fault, Perception};
use armada_cnp::bid::Bidder;
use armada_cnp::initiator::RoundEnd;
use armada_cnp::{
    AgentId, Body, Constraint, ConversationId, Environment, Initiator, InitiatorConfig, InitiatorEvent,
    Instant, Message, Outcome, Participant, ParticipantConfig, ParticipantEvent, Refusal, Report,
    Requirements, RobotProfile, TaskId, TaskSpec,
};
use armada_mission::fsa::Mission;
use armada_mission::team::{Sensor, Team};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// How much better, in percent of a contractor's own bid now, a free robot's bid must be for
/// the contractor to yield its task: a "much better robot", in the issue's words. Bids mix
/// the time to arrive and the fuel left on arrival, so half as good again is a robot
/// markedly closer, not one a few metres nearer.
pub const YIELD_MARGIN: u32 = 150;

/// How a mission's robots take part in its Contract Net.
#[derive(Debug, Clone)]
pub struct CnpSetup {
    /// Every robot's agent id: the robots ordered by id, so that a tie goes to the lower id.
    pub agents: BTreeMap<String, AgentId>,
    /// Each robot's profile as the team file gives it (its bids start from it).
    pub profiles: BTreeMap<String, RobotProfile>,
    /// The paper's lesioned baseline: no reneging, yielding, re-auctioning or challenges.
    pub lesion: bool,
    /// How the leader runs its auctions (one round and no progress deadline when lesioned).
    pub initiator: InitiatorConfig,
    /// How the bidders take part (no yielding when lesioned).
    pub participant: ParticipantConfig,
    /// The pre-mission awards a hybrid plan hands over, by contractor (its leader's
    /// CNP_InjectTask states name them).
    pub preawards: BTreeMap<String, Vec<Preaward>>,
    /// The leader at the start: the first robot (in the mission's order) whose own FSA injects
    /// tasks (CNP_InjectTask); the robot whose loss starts the failover.
    pub leader: Option<String>,
    /// Leader failover: the mission's `successors` that are agents, in order (the first alive
    /// takes over the leader's FSA when the leader is lost). Empty when lesioned: the baseline
    /// has no failover.
    pub successors: Vec<String>,
}

/// How many task ids each successor has for the tasks it injects itself: successor k (from 1,
/// its place in [`CnpSetup::successors`]) numbers them from `k * SUCCESSOR_TASK_IDS + 1`, so
/// they never meet the ids of the tasks it adopts from the leader it succeeds.
pub const SUCCESSOR_TASK_IDS: u32 = 10_000;

/// A task a hybrid plan awarded before the mission: the contractor expects its leader's award
/// in this conversation and stands by this bid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preaward {
    /// Round 0 of the task's conversation with its leader.
    pub conversation: ConversationId,
    /// The bid the plan awarded the task on.
    pub bid: armada_cnp::Bid,
}

/// The bid of an award made outside an auction: `value` if it is a bid's (in (0, 1]), else 1.
pub fn outside_bid(value: f64) -> Option<armada_cnp::Bid> {
    armada_cnp::Bid::external(value).or_else(|| armada_cnp::Bid::external(1.0))
}

impl CnpSetup {
    /// The setup of a mission over a team: the agents are the team's robots and the
    /// mission's, by id.
    pub fn new(mission: &Mission, team: &Team, lesion: bool) -> CnpSetup {
        let mut ids: Vec<&str> = team.robots.iter().map(|r| r.id.as_str()).collect();
        ids.extend(mission.robots.iter().map(|r| r.id.as_str()));
        ids.sort_unstable();
        ids.dedup();
        let agents = ids.iter().enumerate().map(|(k, id)| (id.to_string(), AgentId(k as u32))).collect();
        let profiles = team.robots.iter().map(|r| (r.id.clone(), RobotProfile::of(r))).collect();
        let initiator = if lesion {
            InitiatorConfig { progress_timeout: None, max_rounds: 1, ..InitiatorConfig::default() }
        } else {
            InitiatorConfig::default()
        };
        let agents: BTreeMap<String, AgentId> = agents;
        let preawards = preawards(mission, &agents);
        let participant = ParticipantConfig {
            yield_margin: (!lesion).then_some(YIELD_MARGIN),
            ..ParticipantConfig::default()
        };
        let leader = mission
            .robots
            .iter()
            .find(|r| r.fsa.states.iter().any(|s| s.behavior == "CNP_InjectTask"))
            .map(|r| r.id.clone());
        let successors = if lesion {
            Vec::new()
        } else {
            mission.successors.iter().filter(|s| agents.contains_key(*s)).cloned().collect()
        };
        CnpSetup { agents, profiles, lesion, initiator, participant, preawards, leader, successors }
    }

    /// Who leads once the robots `gone` are lost: the first robot of
    /// [`CnpSetup::successors`] not among them (the leader itself, if it is not gone). The same
    /// rule on the same ids gives every robot the same answer.
    pub fn leader_after(&self, gone: &[String]) -> Option<&str> {
        let alive = |id: &&String| !gone.contains(id);
        match self.leader.as_ref().filter(alive) {
            Some(l) => Some(l.as_str()),
            None => self.successors.iter().find(alive).map(String::as_str),
        }
    }

    /// The robot id of an agent id, if it is one of the setup's agents.
    pub fn robot_of(&self, agent: AgentId) -> Option<&str> {
        self.agents.iter().find(|(_, a)| **a == agent).map(|(r, _)| r.as_str())
    }
}

/// The pre-mission awards of a hybrid plan's leaders, by contractor: every CNP_InjectTask state
/// with a numeric `task_id` and an `awarded_to`.
fn preawards(mission: &Mission, agents: &BTreeMap<String, AgentId>) -> BTreeMap<String, Vec<Preaward>> {
    let mut preawards: BTreeMap<String, Vec<Preaward>> = BTreeMap::new();
    for r in &mission.robots {
        let Some(&leader) = agents.get(&r.id) else { continue };
        for s in r.fsa.states.iter().filter(|s| s.behavior == "CNP_InjectTask") {
            let text = |k: &str| s.params.get(k).and_then(|v| v.as_str()).unwrap_or("").to_string();
            let to = text("awarded_to");
            let Ok(id) = text("task_id").trim().parse::<u32>() else { continue };
            if to.is_empty() {
                continue;
            }
            let value = s.params.get("awarded_bid").and_then(|v| v.as_f64()).unwrap_or(1.0);
            let Some(bid) = outside_bid(value) else { continue };
            let conversation = ConversationId { initiator: leader, task: TaskId(id), round: 0 };
            preawards.entry(to).or_default().push(Preaward { conversation, bid });
        }
    }
    preawards
}

/// The protocol clock from the mission clock (seconds).
pub fn instant(now: f64) -> Instant {
    Instant((now.max(0.0) * 1000.0).round() as u64)
}

/// Something that happened in the robot's Contract Net, for traces and metrics. A leader numbers
/// its tasks from 1 (a pre-mission task keeps its hybrid plan's id); rounds count a task's calls
/// for proposals from 0; places are map points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cnp", rename_all = "snake_case")]
pub enum CnpEvent {
    /// The leader put a task up for auction.
    Injected {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// The task type, as the CNP_InjectTask state names it (`InterceptTask`).
        name: String,
        /// Where the task is: its constraints' place, else the saved target's, else the
        /// leader's own.
        at: Option<[f64; 2]>,
    },
    /// The leader awarded a task.
    Awarded {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// The round that was won.
        round: u32,
        /// The contractor's robot id.
        robot: String,
        /// The winning bid, in (0, 1].
        bid: f64,
    },
    /// The leader auctions a task again after its contract ended without it done.
    Reallocated {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// The round of the new call for proposals.
        round: u32,
        /// How the last contract ended, naming its contractor (`usv2 reneged: its drive
        /// failed`).
        after: String,
        /// Where the task is auctioned now (a moving target's place as its last contractor
        /// saw it, when it said).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<[f64; 2]>,
    },
    /// A task ended: done, or failed with the reason.
    Ended {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// The task type, as injected.
        name: String,
        /// Whether its contractor reported it done.
        done: bool,
        /// The contractor's robot id when done, else why the task failed.
        detail: String,
    },
    /// This robot answered a call for proposals: its bid, or why it refused.
    Bid {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// The round of the call answered.
        round: u32,
        /// The bid, in (0, 1], if it bid.
        #[serde(skip_serializing_if = "Option::is_none")]
        bid: Option<f64>,
        /// The constraints it fails, if it refused.
        #[serde(skip_serializing_if = "Option::is_none")]
        refused: Option<String>,
    },
    /// This robot won a task.
    Won {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// The task type, which picks the won-task sub-FSA's `Run_NAME` branch.
        name: String,
    },
    /// This robot reneged on a task.
    Reneged {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// What it lost (`lost its SONAR, its drive failed`), as its leader was told.
        reason: String,
    },
    /// This robot took over the leader's FSA and auctions: the leader it succeeds was lost.
    TookOver {
        /// The robot it succeeds.
        after: String,
    },
    /// The leader that took over watches a task of the one it succeeds: its contractor goes on
    /// with it, or (the successor's own contract, which it gives up to lead) it is auctioned
    /// again.
    Adopted {
        /// The task's id, as the lost leader numbered it.
        task: u32,
        /// The task type.
        name: String,
        /// The contractor that goes on with it; none when it is auctioned again.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        robot: Option<String>,
    },
    /// This robot told the leader that took over that it holds a task of the lost one.
    HandedOver {
        /// The task's id, as the lost leader numbered it.
        task: u32,
        /// The new leader.
        to: String,
    },
    /// This robot yielded a task to a much better placed one.
    Yielded {
        /// The task's id, as its leader numbered it.
        task: u32,
        /// The two bids, as the participant machine words them.
        reason: String,
    },
}

/// A bidder that bids with the robot's state as it is now. A robot with a fault bids on
/// nothing: it could not be trusted to finish (its FSA would renege on the fault at once).
#[derive(Debug, Clone)]
struct Live {
    profile: RobotProfile,
    faulty: bool,
}

impl Bidder for Live {
    fn bid(&mut self, task: &TaskSpec, now: Instant) -> Result<armada_cnp::Bid, Refusal> {
        if self.faulty {
            return Err(Refusal::because(Constraint::Availability));
        }
        self.profile.evaluate(task, now)
    }
}

/// The Contract Net triggers, answered by [`Role::holds`]. A bidder answers those about its
/// auction and contract; a leader those about the latest task it injected (of `task_name`, with
/// `cnp_task = CHECK_SPECIFIC_CNP_TASK`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CnpTrigger {
    /// CNP_AuctionReady: the bidder has bid, or the auction is decided.
    AuctionReady,
    /// CNP_IsAuctionEnded: the bidder's auction is decided; the leader's task has ended.
    IsAuctionEnded,
    /// CNP_IsAuctionFailed: the leader's task failed (once per failure).
    IsAuctionFailed,
    /// CNP_WonTask: the bidder won the auction (taking the result).
    WonTask,
    /// CNP_WonTaskIs: the contract the bidder holds is for a task of type `task_name`.
    WonTaskIs,
    /// CNP_LostTask: the bidder lost the auction (taking the result).
    LostTask,
    /// CNP_TaskChanged: the bidder's contract ended without its doing (cancelled, expired,
    /// yielded).
    TaskChanged,
    /// CNP_TaskCompletionNotified: the bidder reported its task done; the leader's task ended.
    TaskCompletionNotified,
    /// CNP_TaskRenegingNotified: the bidder's contract ended otherwise (reneged, cancelled,
    /// expired, yielded).
    TaskRenegingNotified,
}

/// What a CNP trigger that holds takes with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Consume {
    /// Nothing: the news stays for the next trigger that reads it.
    Nothing,
    /// The auction's result (won or lost).
    Result,
    /// The news that the won task was completed.
    Completed,
    /// The news that the won task ended otherwise (reneged, cancelled, presumed lost).
    Ended,
    /// The news that the leader's task `n` (its index) failed.
    Failed(usize),
}

/// How the auction a bidder bid in was decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum AuctionResult {
    Won,
    /// Another robot won, or the auction was cancelled or expired before an award.
    Lost,
}

/// A contract a bidder holds.
#[derive(Debug, Clone)]
struct Contract {
    conversation: ConversationId,
    task: Arc<TaskSpec>,
}

/// A target's place and motion as seen at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TargetFix {
    position: Vec2,
    /// Map units per second.
    velocity: Vec2,
    /// When the fix was taken, mission seconds.
    at: f64,
}

impl TargetFix {
    /// Where the target is at `now` (mission seconds) if it kept its motion (where it was, for a
    /// time before the fix).
    fn dead_reckoned(&self, now: f64) -> Vec2 {
        self.position + self.velocity * (now - self.at).max(0.0)
    }
}

/// The bidder's side: one participant machine bidding with the robot's live state, and the
/// news of its auction and contract that the CNP triggers read.
pub struct BidderRole {
    part: Participant<Live>,
    lesion: bool,
    /// A proposal sent and not yet answered.
    pending: bool,
    /// The auction's result, not yet taken by a transition.
    result: Option<AuctionResult>,
    contract: Option<Contract>,
    /// News for the triggers, each set by the protocol and cleared by the transition that
    /// takes it: the contract was completed; it ended otherwise; it changed under the robot.
    completed: bool,
    ended: bool,
    changed: bool,
    /// The contract's moving target as last seen (or as CNP_SaveDynConstraints_Track saved it).
    saved: Option<TargetFix>,
    /// The world id of the object last taken for the target.
    target_id: Option<Arc<str>>,
    /// When the contract held was won (mission seconds).
    awarded_at: f64,
    /// The mission time of the last update.
    clock: f64,
}

impl BidderRole {
    /// Keeps the sighting of the moving target of the contract held: the object last
    /// followed (by its world id) if it is in view, else the one nearest to where the last
    /// sighting (or the task's place) puts it now, within [`TARGET_GATE`].
    fn follow_target(&mut self, p: &Perception, now: f64) {
        let Some(contract) = &self.contract else { return };
        let (Some(v), Some(at)) = (contract.task.velocity, contract.task.location) else { return };
        let last = self.saved.unwrap_or(TargetFix {
            position: Vec2::from_point(at),
            velocity: Vec2::from_point(v),
            at: self.awarded_at,
        });
        let predicted = last.dead_reckoned(now);
        let candidates = || p.objects.iter().filter(|o| !crate::world::class_is(&o.class, "friendly_robot"));
        let same = self.target_id.as_ref().and_then(|id| candidates().find(|o| &o.id == id));
        let target = same.or_else(|| {
            candidates().filter(|o| o.position.dist(predicted) <= TARGET_GATE).min_by(|a, b| {
                a.position
                    .dist(predicted)
                    .total_cmp(&b.position.dist(predicted))
                    .then_with(|| a.id.cmp(&b.id))
            })
        });
        if let Some(o) = target {
            self.saved = Some(TargetFix { position: o.position, velocity: o.velocity, at: now });
            self.target_id = Some(o.id.clone());
        }
    }

    /// Brings the bid's profile up to date with the robot's state: where it is, the range its
    /// fuel gives, its top speed, and no sensor its faults say it lost.
    fn update_profile(&mut self, p: &Perception) {
        let live = self.part.bidder_mut();
        live.faulty = !p.faults.is_empty();
        let prof = &mut live.profile;
        prof.position = p.position.point();
        prof.range = p.fuel * prof.full_range;
        prof.speed = p.max_speed;
        for f in &p.faults {
            if let Fault::Sensor(name) = f {
                if let Some(s) = Sensor::from_name(name) {
                    let mut set = armada_cnp::SensorSet::default();
                    for other in prof.sensors.iter().filter(|x| *x != s) {
                        set.insert(other);
                    }
                    prof.sensors = set;
                }
            }
        }
    }

    /// Sends the participant's messages and takes in its events.
    fn flush(&mut self, comms: &mut dyn Comms, events: &mut Vec<CnpEvent>) {
        while let Some(m) = self.part.poll_transmit() {
            self.note_sent(&m, events);
            comms.send_cnp(m);
        }
        while let Some(e) = self.part.poll_event() {
            self.take_event(e, events);
        }
    }

    /// A bid or refusal going out, for the trace.
    fn note_sent(&mut self, m: &Message, events: &mut Vec<CnpEvent>) {
        let (task, round) = (m.conversation.task.0, m.conversation.round);
        match &m.body {
            Body::Propose(bid) => {
                self.pending = true;
                events.push(CnpEvent::Bid { task, round, bid: Some(bid.value), refused: None });
            }
            Body::Refuse(r) => {
                events.push(CnpEvent::Bid { task, round, bid: None, refused: Some(r.unmet.to_string()) });
            }
            _ => {}
        }
    }

    /// What the participant machine tells, as news for the triggers.
    fn take_event(&mut self, e: ParticipantEvent, events: &mut Vec<CnpEvent>) {
        match e {
            ParticipantEvent::Awarded { conversation, task } => {
                self.pending = false;
                self.result = Some(AuctionResult::Won);
                events.push(CnpEvent::Won { task: task.id.0, name: task.name.clone() });
                self.contract = Some(Contract { conversation, task });
                // A new contract: any earlier sighting was of another target.
                (self.saved, self.target_id, self.awarded_at) = (None, None, self.clock);
            }
            ParticipantEvent::Lost { .. } => self.lose_auction(),
            ParticipantEvent::Yielded { conversation, reason } => {
                if self.end_contract(conversation) {
                    events.push(CnpEvent::Yielded { task: conversation.task.0, reason });
                }
            }
            ParticipantEvent::Cancelled { conversation } | ParticipantEvent::Expired { conversation } => {
                if !self.end_contract(conversation) {
                    self.lose_auction();
                }
            }
        }
    }

    /// The auction bid in was lost, unless its result (a win) has not been taken yet.
    fn lose_auction(&mut self) {
        self.pending = false;
        if self.result.is_none() {
            self.result = Some(AuctionResult::Lost);
        }
    }

    /// Ends the contract of `conversation` without its doing, if that is the one held.
    fn end_contract(&mut self, conversation: ConversationId) -> bool {
        if self.contract.as_ref().is_none_or(|c| c.conversation != conversation) {
            return false;
        }
        self.contract = None;
        self.ended = true;
        self.changed = true;
        true
    }

    fn holds(&self, trigger: CnpTrigger, task_name: &str) -> Option<Consume> {
        match trigger {
            CnpTrigger::AuctionReady => (self.pending || self.result.is_some()).then_some(Consume::Nothing),
            CnpTrigger::IsAuctionEnded => self.result.is_some().then_some(Consume::Nothing),
            CnpTrigger::WonTask => (self.result == Some(AuctionResult::Won)).then_some(Consume::Result),
            CnpTrigger::LostTask => (self.result == Some(AuctionResult::Lost)).then_some(Consume::Result),
            CnpTrigger::WonTaskIs => {
                self.contract.as_ref().filter(|c| c.task.name == task_name).map(|_| Consume::Nothing)
            }
            CnpTrigger::TaskCompletionNotified => self.completed.then_some(Consume::Completed),
            CnpTrigger::TaskRenegingNotified => self.ended.then_some(Consume::Ended),
            CnpTrigger::TaskChanged => self.changed.then_some(Consume::Nothing),
            CnpTrigger::IsAuctionFailed => None,
        }
    }

    /// Fails the contract held with what a successor needs and, for a moving target, where it
    /// was last seen (dead-reckoned to `now`).
    fn renege(&mut self, now: Instant, cause: RenegeCause, events: &mut Vec<CnpEvent>) {
        let Some(Contract { conversation, task }) = self.contract.take() else { return };
        let sighting = match (task.velocity, self.saved) {
            (Some(_), Some(fix)) => {
                let here = fix.dead_reckoned(now.as_secs_f64());
                Some(armada_cnp::Sighting { location: here.point(), velocity: fix.velocity.point() })
            }
            _ => None,
        };
        let RenegeCause { needs, reason } = cause;
        // Only fails if the contract is not held, and it was.
        let _ = match sighting {
            Some(s) => self.part.renege_tracking(now, conversation, needs, reason.clone(), s),
            None => self.part.renege(now, conversation, needs, reason.clone()),
        };
        events.push(CnpEvent::Reneged { task: task.id.0, reason });
    }
}

impl BidderRole {
    /// Hands the contract held with the lost leader `from` to its successor `to` (see
    /// [`Participant::transfer`]).
    fn transfer(
        &mut self,
        setup: &CnpSetup,
        now: Instant,
        from: AgentId,
        to: AgentId,
        events: &mut Vec<CnpEvent>,
    ) {
        for (old, new) in self.part.transfer(now, from, to) {
            if let Some(c) = self.contract.as_mut().filter(|c| c.conversation == old) {
                c.conversation = new;
            }
            let to = setup.robot_of(to).unwrap_or("?").to_string();
            events.push(CnpEvent::HandedOver { task: old.task.0, to });
        }
    }
}

/// How far from where a moving target should be an object may be and still be taken for it
/// (map units).
const TARGET_GATE: f64 = 300.0;

/// One task the leader injected.
struct Injected {
    init: Initiator,
    /// The task type, as injected.
    name: String,
    /// How the task ended, once it has.
    outcome: Option<Outcome>,
    /// Whether a CNP_IsAuctionFailed transition has taken its failure.
    failure_seen: bool,
    /// For a task taken over from a lost leader: whether a CNP_InjectTask of this leader's
    /// FSA has claimed it yet (see [`LeaderRole::claim_adopted`]).
    adopted: Option<bool>,
}

impl Injected {
    /// A task taken over from a lost leader, not yet claimed by this leader's FSA.
    fn adopted(init: Initiator, name: &str) -> Injected {
        Injected { init, name: name.to_string(), outcome: None, failure_seen: false, adopted: Some(false) }
    }
}

/// How close (map units) a task injected by a leader that took over must be to a task it
/// adopted, of the same type and at rest, to be that task rather than a new one.
const SAME_PLACE: f64 = 1.0;

/// The leader's side: one initiator machine per task injected.
pub struct LeaderRole {
    me: AgentId,
    /// Every other robot of the team, each sent every call for proposals.
    participants: Vec<AgentId>,
    config: InitiatorConfig,
    /// The tasks injected, in order.
    tasks: Vec<Injected>,
    /// The id the next task auctioned gets (above every pre-mission task's).
    next_id: u32,
    /// Whether running contracts are challenged when a robot becomes free (not lesioned).
    challenges: bool,
    /// Robots that completed a task since the last tick: they challenge the running
    /// contracts on the next.
    freed: Vec<AgentId>,
    /// The target as last saved (CNP_SaveTargetLocation), for the next task injected.
    saved: Option<TargetFix>,
    /// Tasks of a lost leader taken over since the last flush, for the events.
    adoptions: Vec<Adoption>,
    /// The robot this leader took over from, until the flush tells it.
    took_over: Option<String>,
}

/// A task of a lost leader that a leader which took over now watches.
struct Adoption {
    task: u32,
    name: String,
    /// Its contractor, which goes on with it; none when it is auctioned again.
    contractor: Option<AgentId>,
}

impl LeaderRole {
    /// Watches a task of the lost leader that `contractor` says it holds, from `round` of the
    /// lost leader's auction; one it watches already hears of it as progress.
    fn adopt(&mut self, now: Instant, m: &Message, task: &TaskSpec) {
        if m.conversation.initiator != self.me || self.tasks.iter().any(|t| t.init.task().id == task.id) {
            return;
        }
        let participants = self.participants.iter().copied();
        let init = Initiator::adopted(
            self.me,
            task.clone(),
            participants,
            self.config,
            m.sender,
            m.conversation.round,
            now,
        );
        self.adoptions.push(Adoption {
            task: task.id.0,
            name: task.name.clone(),
            contractor: Some(m.sender),
        });
        self.next_id = self.next_id.max(task.id.0.saturating_add(1));
        // In front: the FSA's triggers watch the latest task it injected, not these.
        self.tasks.insert(0, Injected::adopted(init, &task.name));
    }

    /// Auctions again, as this leader's, a task of the lost leader that no contractor goes on
    /// with (the successor's own contract, given up to lead).
    fn reauction_adopted(&mut self, now: Instant, task: &TaskSpec) {
        let mut init = Initiator::new(self.me, task.clone(), self.participants.iter().copied(), self.config);
        init.start(now);
        self.adoptions.push(Adoption { task: task.id.0, name: task.name.clone(), contractor: None });
        self.tasks.insert(0, Injected::adopted(init, &task.name));
    }

    /// The adopted task a CNP_InjectTask of `name` at `at` is, if one is: the first not yet
    /// claimed and not ended of that type, at the same place ([`SAME_PLACE`]) or moving (a
    /// moving target's place has changed since). It is claimed, and moved last, for the FSA's
    /// triggers.
    fn claim_adopted(&mut self, name: &str, at: Vec2) -> bool {
        let found = self.tasks.iter().position(|t| {
            let spec = t.init.task();
            let here = spec.location.is_some_and(|p| Vec2::from_point(p).dist(at) <= SAME_PLACE);
            t.adopted == Some(false)
                && t.outcome.is_none()
                && t.name == name
                && (here || spec.velocity.is_some())
        });
        let Some(i) = found else { return false };
        let mut t = self.tasks.remove(i);
        t.adopted = Some(true);
        self.tasks.push(t);
        true
    }

    /// Hands each running task's initiator the messages of its conversation and the time, and
    /// has robots freed since the last tick challenge the running contracts.
    fn handle(&mut self, now: Instant, inbox: &[Message]) {
        for m in inbox {
            if let Body::Inform(Report::Holding(task)) = &m.body {
                self.adopt(now, m, task);
            }
            for t in self.tasks.iter_mut().filter(|t| t.outcome.is_none()) {
                if m.conversation.task == t.init.task().id {
                    t.init.handle_message(now, m);
                }
            }
        }
        for t in self.tasks.iter_mut().filter(|t| t.outcome.is_none()) {
            if t.init.poll_timeout().is_some_and(|d| d <= now) {
                t.init.handle_timeout(now);
            }
        }
        let freed = std::mem::take(&mut self.freed);
        if self.challenges && !freed.is_empty() {
            for t in self.tasks.iter_mut().filter(|t| t.outcome.is_none() && t.init.contractor().is_some()) {
                // A challenge already under way, or no freed robot that may take the task:
                // nothing to do.
                let _ = t.init.challenge(now, freed.iter().copied());
            }
        }
    }

    /// Sends the initiators' messages and takes in their events.
    fn flush(&mut self, setup: &CnpSetup, comms: &mut dyn Comms, events: &mut Vec<CnpEvent>) {
        let name = |a: AgentId| setup.robot_of(a).unwrap_or("?").to_string();
        if let Some(after) = self.took_over.take() {
            events.push(CnpEvent::TookOver { after });
        }
        for a in self.adoptions.drain(..) {
            events.push(CnpEvent::Adopted { task: a.task, name: a.name, robot: a.contractor.map(name) });
        }
        for t in &mut self.tasks {
            while let Some(m) = t.init.poll_transmit() {
                comms.send_cnp(m);
            }
            let id = t.init.task().id.0;
            while let Some(e) = t.init.poll_event() {
                match e {
                    InitiatorEvent::Awarded { round, contractor, bid } => {
                        events.push(CnpEvent::Awarded {
                            task: id,
                            round,
                            robot: name(contractor),
                            bid: bid.value,
                        });
                    }
                    InitiatorEvent::Reauction { round, after } => {
                        if let Some(after) = reauction_reason(&after, &name) {
                            let at = t.init.task().location;
                            events.push(CnpEvent::Reallocated { task: id, round, after, at });
                        }
                    }
                    InitiatorEvent::Ended(outcome) => {
                        let (done, detail) = match &outcome {
                            Outcome::Done { contractor, .. } => {
                                self.freed.push(*contractor);
                                (true, name(*contractor))
                            }
                            Outcome::Failed(f) => (false, f.to_string()),
                        };
                        events.push(CnpEvent::Ended { task: id, name: t.name.clone(), done, detail });
                        t.outcome = Some(outcome);
                    }
                    InitiatorEvent::Proposals { .. } => {}
                }
            }
        }
    }

    /// The latest task injected that a trigger watches: any, or one of `task_name` when it asks
    /// for a specific one.
    fn holds(&self, trigger: CnpTrigger, task_name: &str, specific: bool) -> Option<Consume> {
        let latest = self
            .tasks
            .iter()
            .enumerate()
            .rev()
            .find(|(_, t)| !specific || task_name.is_empty() || t.name == task_name);
        match trigger {
            CnpTrigger::TaskCompletionNotified | CnpTrigger::IsAuctionEnded => {
                latest.filter(|(_, t)| t.outcome.is_some()).map(|_| Consume::Nothing)
            }
            CnpTrigger::IsAuctionFailed => latest
                .filter(|(_, t)| matches!(t.outcome, Some(Outcome::Failed(_))) && !t.failure_seen)
                .map(|(i, _)| Consume::Failed(i)),
            _ => None,
        }
    }

    /// Puts a task up for auction, or starts a pre-mission one awarded; see [`Role::inject`].
    fn inject(&mut self, now: Instant, inject: &Inject<'_>, here: Vec2, events: &mut Vec<CnpEvent>) {
        let (at, v) = match location(inject.constraints) {
            Some(p) => (p, Vec2::ZERO),
            None => self.saved.map_or((here, Vec2::ZERO), |fix| (fix.position, fix.velocity)),
        };
        // A leader that took over injects again the tasks its FSA meets anew: those it adopted
        // are watched already.
        if inject.awarded_to.is_none() && self.claim_adopted(inject.name, at) {
            return;
        }
        let id = match inject.task_id.trim().parse::<u32>() {
            Ok(n) if inject.awarded_to.is_some() => n,
            _ => self.next_id,
        };
        self.next_id = self.next_id.max(id + 1);
        let id = TaskId(id);
        let mut spec = TaskSpec::new(id, inject.name);
        spec.location = Some(at.point());
        if v.len() > 1e-9 {
            spec.velocity = Some(v.point());
        }
        spec.requirements = requirements(inject.constraints);
        events.push(CnpEvent::Injected { task: id.0, name: inject.name.to_string(), at: spec.location });
        let participants = self.participants.iter().copied();
        let init = match inject.awarded_to {
            Some(Award { contractor, bid }) => {
                Initiator::awarded(self.me, spec, participants, self.config, contractor, bid, now)
            }
            None => {
                let mut init = Initiator::new(self.me, spec, participants, self.config);
                init.start(now);
                init
            }
        };
        self.tasks.push(Injected {
            init,
            name: inject.name.to_string(),
            outcome: None,
            failure_seen: false,
            adopted: None,
        });
    }
}

/// Why a task is auctioned again, naming the contractor it had, for the trace; `None` for a
/// round that ended without a contract (no answer, a revision).
fn reauction_reason(after: &RoundEnd, name: &dyn Fn(AgentId) -> String) -> Option<String> {
    match after {
        RoundEnd::Reneged { contractor, reason, .. } => {
            Some(format!("{} reneged: {reason}", name(*contractor)))
        }
        RoundEnd::Lost { contractor } => {
            Some(format!("{} fell silent and is presumed lost", name(*contractor)))
        }
        RoundEnd::Withdrew { contractor } => Some(format!("{} cancelled", name(*contractor))),
        RoundEnd::Lapsed { contractor } => Some(format!("the award to {} lapsed", name(*contractor))),
        RoundEnd::Yielded { contractor, reason } => {
            Some(format!("{} yielded it to a free robot much better placed: {reason}", name(*contractor)))
        }
        RoundEnd::Unanswered { .. } | RoundEnd::Revised { .. } => None,
    }
}

/// A robot's part in the runtime Contract Net, driven by its executor: the executor calls
/// [`Role::update`], [`Role::handle`] and [`Role::flush`] at the start of each tick, the
/// triggers ask [`Role::holds`], the CNP behaviours act once per state entry, and
/// [`Role::flush`] again at the tick's end sends what they did.
pub enum Role {
    /// It bids on tasks and does those it wins. (Boxed: the participant machine is large, and
    /// a role lives in every robot's executor.)
    Bidder(Box<BidderRole>),
    /// It injects tasks and watches them. (Boxed too: a leader that took over carries its
    /// adoptions, and every bidder's role would otherwise be as large.)
    Leader(Box<LeaderRole>),
}

impl Role {
    /// The bidder role of robot `me`, if the setup has it as an agent with a profile.
    pub fn bidder(setup: &CnpSetup, me: &str) -> Option<Role> {
        let agent = *setup.agents.get(me)?;
        let profile = setup.profiles.get(me)?.clone();
        let mut part = Participant::new(agent, Live { profile, faulty: false }, setup.participant);
        // A hybrid plan's pre-mission award stands until its leader's award comes (or a later
        // round of the task replaces it).
        for award in setup.preawards.get(me).into_iter().flatten() {
            part.expect_award(award.conversation, award.bid, Instant(u64::MAX / 4));
        }
        Some(Role::Bidder(Box::new(BidderRole {
            part,
            lesion: setup.lesion,
            pending: false,
            result: None,
            contract: None,
            completed: false,
            ended: false,
            changed: false,
            saved: None,
            target_id: None,
            awarded_at: 0.0,
            clock: 0.0,
        })))
    }

    /// The leader role of robot `me`, auctioning to every other robot; `None` if the setup has
    /// no such agent.
    pub fn leader(setup: &CnpSetup, me: &str) -> Option<Role> {
        let agent = *setup.agents.get(me)?;
        let participants = setup.agents.values().copied().filter(|a| *a != agent).collect();
        Some(Role::Leader(Box::new(LeaderRole {
            me: agent,
            participants,
            config: setup.initiator,
            tasks: Vec::new(),
            next_id: 1,
            challenges: !setup.lesion,
            freed: Vec::new(),
            saved: None,
            adoptions: Vec::new(),
            took_over: None,
        })))
    }

    /// The failover, for a robot that learns the leader `lost` is gone and who succeeds it:
    /// `me` takes the leader's part, if it is the successor (a bidder gives up its contract,
    /// which it auctions again as the new leader, to the robots not `gone`); a bidder hands the
    /// contract it holds with the lost leader to the successor. Whether `me` took over.
    pub fn fail_over(
        &mut self,
        setup: &CnpSetup,
        now: Instant,
        lost: &str,
        successor: &str,
        gone: &[String],
        events: &mut Vec<CnpEvent>,
    ) -> bool {
        let (Some(&from), Some(&to)) = (setup.agents.get(lost), setup.agents.get(successor)) else {
            return false;
        };
        let me = match self {
            Role::Bidder(b) => b.part.id(),
            Role::Leader(l) => l.me,
        };
        if me != to {
            if let Role::Bidder(b) = self {
                b.transfer(setup, now, from, to, events);
            }
            return false;
        }
        let own = self.won_task().cloned();
        let rank = setup.successors.iter().position(|s| s == successor).map_or(1, |k| k as u32 + 1);
        let Some(Role::Leader(mut leader)) = Role::leader(setup, successor) else { return false };
        leader.participants.retain(|a| setup.robot_of(*a).is_none_or(|r| !gone.iter().any(|g| g == r)));
        leader.next_id = rank.saturating_mul(SUCCESSOR_TASK_IDS).saturating_add(1);
        leader.took_over = Some(lost.to_string());
        if let Some(task) = own {
            leader.reauction_adopted(now, &task);
        }
        *self = Role::Leader(leader);
        true
    }

    /// Brings the bidder's profile up to date with what the robot perceives of itself, and
    /// while it holds a moving target's task, its sighting of the target (`now` in mission
    /// seconds).
    pub fn update(&mut self, p: &Perception, now: f64) {
        if let Role::Bidder(b) = self {
            b.clock = now;
            b.follow_target(p, now);
            b.update_profile(p);
        }
    }

    /// Hands the machines the messages that arrived and the time.
    pub fn handle(&mut self, now: Instant, inbox: &[Message]) {
        match self {
            Role::Bidder(b) => {
                for m in inbox {
                    b.part.handle_message(now, m);
                }
                if b.part.poll_timeout().is_some_and(|t| t <= now) {
                    b.part.handle_timeout(now);
                }
            }
            Role::Leader(l) => l.handle(now, inbox),
        }
    }

    /// Sends what the machines have to send, and takes in what they tell.
    pub fn flush(&mut self, setup: &CnpSetup, comms: &mut dyn Comms, events: &mut Vec<CnpEvent>) {
        match self {
            Role::Bidder(b) => b.flush(comms, events),
            Role::Leader(l) => l.flush(setup, comms, events),
        }
    }

    /// Whether a CNP trigger holds, and what it takes; `task_name` is the trigger's, and
    /// `specific` whether it asks about that task type only.
    pub fn holds(&self, trigger: CnpTrigger, task_name: &str, specific: bool) -> Option<Consume> {
        match self {
            Role::Bidder(b) => b.holds(trigger, task_name),
            Role::Leader(l) => l.holds(trigger, task_name, specific),
        }
    }

    /// Takes what a trigger that fired consumed.
    pub fn consume(&mut self, c: Consume) {
        match (self, c) {
            (Role::Bidder(b), Consume::Result) => b.result = None,
            (Role::Bidder(b), Consume::Completed) => b.completed = false,
            (Role::Bidder(b), Consume::Ended) => {
                b.ended = false;
                b.changed = false;
            }
            (Role::Leader(l), Consume::Failed(i)) => {
                if let Some(t) = l.tasks.get_mut(i) {
                    t.failure_seen = true;
                }
            }
            _ => {}
        }
    }

    /// The tasks whose contracts this robot holds at `now` (a bidder holds one at most).
    pub fn contracts(&self, now: Instant) -> Vec<u32> {
        match self {
            Role::Bidder(b) => b.part.contracts(now).map(|(_, t)| t.id.0).collect(),
            Role::Leader(_) => Vec::new(),
        }
    }

    /// The task of the contract the bidder holds; `None` for a leader.
    pub fn won_task(&self) -> Option<&TaskSpec> {
        match self {
            Role::Bidder(b) => b.contract.as_ref().map(|c| c.task.as_ref()),
            Role::Leader(_) => None,
        }
    }

    /// CNP_NotifyTaskCompleted: inform the initiator the won task is done.
    pub fn complete(&mut self, now: Instant) {
        if let Role::Bidder(b) = self {
            if let Some(contract) = b.contract.take() {
                // Only fails if the contract is not held, and it was.
                let _ = b.part.complete(now, contract.conversation, Report::Done);
                b.completed = true;
            }
        }
    }

    /// CNP_NotifyTaskReneged: fail the contract with what a robot needs to continue, and for
    /// a moving target where it was last seen (dead-reckoned to now). A lesioned bidder
    /// cannot renege: it keeps the contract and stops.
    pub fn renege(&mut self, now: Instant, cause: RenegeCause, events: &mut Vec<CnpEvent>) {
        if let Role::Bidder(b) = self {
            if !b.lesion {
                b.renege(now, cause, events);
            }
            b.ended = true;
        }
    }

    /// CNP_SaveTargetLocation (leader) and CNP_SaveDynConstraints_Track (bidder): remember the
    /// target's place and motion (map units, and per second) at `now` (mission seconds).
    pub fn save_target(&mut self, at: Vec2, velocity: Vec2, now: f64) {
        let fix = Some(TargetFix { position: at, velocity, at: now });
        match self {
            Role::Leader(l) => l.saved = fix,
            Role::Bidder(b) => b.saved = fix,
        }
    }

    /// CNP_InjectTask: put a task up for auction at the place its constraints give
    /// (TARGET_LOCATION_X/Y), else at the saved target, else `here`; or, for a hybrid plan's
    /// pre-mission task, start it awarded to the robot the plan gave it to.
    pub fn inject(&mut self, now: Instant, inject: &Inject<'_>, here: Vec2, events: &mut Vec<CnpEvent>) {
        if let Role::Leader(l) = self {
            l.inject(now, inject, here, events);
        }
    }
}

/// What a CNP_InjectTask state asks for, its text parameters as written.
#[derive(Debug, Clone, Copy)]
pub struct Inject<'a> {
    /// The task type (`task_name`).
    pub name: &'a str,
    /// The task's id (`task_id`), used for a pre-mission task; the leader numbers the others.
    pub task_id: &'a str,
    /// Its constraints, `NAME:TYPE:VALUE,...` (`task_constraints`).
    pub constraints: &'a str,
    /// The contractor the pre-mission allocation gave it to, if any (`awarded_to`).
    pub awarded_to: Option<Award>,
}

/// A pre-mission award a leader hands over as it injects the task.
#[derive(Debug, Clone, Copy)]
pub struct Award {
    /// The contractor's agent id.
    pub contractor: AgentId,
    /// The bid the plan awarded the task on.
    pub bid: armada_cnp::Bid,
}

/// The place TARGET_LOCATION_X and _Y give, when they are numbers (not `*`).
fn location(constraints: &str) -> Option<Vec2> {
    let value = |key: &str| {
        constraints.split(',').find_map(|item| {
            let mut parts = item.split(':');
            (parts.next()? == key).then_some(())?;
            parts.next()?;
            parts.next()?.trim().parse::<f64>().ok().filter(|v| v.is_finite())
        })
    };
    Some(Vec2::new(value("TARGET_LOCATION_X")?, value("TARGET_LOCATION_Y")?))
}

/// A CNP_InjectTask's constraints (`ENVIRONMENT:0:SURFACE,MISSION_STEALTHINESS:0:STEALTHY,
/// SONAR:0:True,TARGET_LOCATION_X:2:*`) as requirements. The location items (`*`, filled in at
/// runtime) and unknown names say nothing the bids check.
pub fn requirements(constraints: &str) -> Requirements {
    let mut r = Requirements::default();
    for item in constraints.split(',') {
        let mut parts = item.split(':');
        let (Some(name), Some(_), Some(value)) = (parts.next(), parts.next(), parts.next()) else { continue };
        match name {
            "ENVIRONMENT" => r.environment = Environment::from_name(value),
            "MISSION_STEALTHINESS" => r.stealthy = value == "STEALTHY",
            _ => {
                if let (Some(s), true) = (Sensor::from_name(name), value.eq_ignore_ascii_case("true")) {
                    r.sensors.insert(s);
                }
            }
        }
    }
    r
}

/// Why a robot with the perception `p` reneges: what a successor needs (what it lost), and the
/// faults in words; the fuel is the reason when `fuel_low`, or when there is no fault.
pub fn renege_needs(p: &Perception, fuel_low: bool) -> RenegeCause {
    let mut r = Requirements::default();
    let mut why = Vec::new();
    for f in &p.faults {
        match f {
            Fault::Sensor(s) => {
                if let Some(sensor) = Sensor::from_name(s) {
                    r.sensors.insert(sensor);
                }
                why.push(format!("lost its {s}"));
            }
            Fault::Drive => {
                r.min_speed = Some(0.1);
                why.push("its drive failed".into());
            }
            Fault::Radio => why.push("its radio failed".into()),
            Fault::FuelLeak => why.push("it is leaking fuel".into()),
        }
    }
    if fuel_low || why.is_empty() {
        why.push(format!("fuel low ({:.0}% of a full tank)", p.fuel * 100.0));
    }
    RenegeCause { needs: r, reason: why.join(", ") }
}

/// Why a contractor gives its task up, as its leader is told.
#[derive(Debug, Clone, PartialEq)]
pub struct RenegeCause {
    /// What a successor must have that the reneger lost (a sensor, a working drive).
    pub needs: Requirements,
    /// What went wrong, in words for the trace (`lost its SONAR, its drive failed`).
    pub reason: String,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

    use super::*;
    use crate::world::{Mailbox, Seen};
    use armada_mission::team::{Robot, VehicleType};

    /// A leader ("boss") and one bidder ("usv1") with a radio each, every message delivered by
    /// the next step.
    struct Net {
        setup: CnpSetup,
        leader: Role,
        bidder: Role,
        leader_radio: Mailbox,
        bidder_radio: Mailbox,
        events: Vec<CnpEvent>,
    }

    const DT: f64 = 0.1;

    fn perception(faults: Vec<Fault>, objects: Vec<Seen>) -> Perception {
        Perception {
            dt: DT,
            position: Vec2::new(100.0, 0.0),
            max_speed: 5.0,
            fuel: 1.0,
            faults,
            objects,
            ..Perception::default()
        }
    }

    impl Net {
        fn new(lesion: bool) -> Net {
            let team = Team {
                robots: vec![
                    Robot::new("boss", VehicleType::Usv, [0.0, 0.0]),
                    Robot::new("usv1", VehicleType::Usv, [100.0, 0.0]),
                ],
            };
            let setup = CnpSetup::new(&Mission::new("t"), &team, lesion);
            let leader = Role::leader(&setup, "boss").unwrap();
            let bidder = Role::bidder(&setup, "usv1").unwrap();
            let (leader_radio, bidder_radio) = (Mailbox::default(), Mailbox::default());
            Net { setup, leader, bidder, leader_radio, bidder_radio, events: Vec::new() }
        }

        fn inject(&mut self, t: f64, constraints: &str) {
            let inject = Inject { name: "InterceptTask", task_id: "", constraints, awarded_to: None };
            self.leader.inject(instant(t), &inject, Vec2::ZERO, &mut self.events);
        }

        /// Steps from `from` to `to` seconds, the bidder perceiving `p`.
        fn run(&mut self, from: f64, to: f64, p: &Perception) {
            let mut t = from;
            while t <= to + 1e-9 {
                let for_bidder = std::mem::take(&mut self.leader_radio.cnp_outbox);
                let for_leader = std::mem::take(&mut self.bidder_radio.cnp_outbox);
                self.bidder.update(p, t);
                self.bidder.handle(instant(t), &for_bidder);
                self.bidder.flush(&self.setup, &mut self.bidder_radio, &mut self.events);
                self.leader.handle(instant(t), &for_leader);
                self.leader.flush(&self.setup, &mut self.leader_radio, &mut self.events);
                t += DT;
            }
        }

        /// The leader's task 1 auctioned and won by the bidder, by 3 s.
        fn won(lesion: bool) -> Net {
            let mut net = Net::new(lesion);
            net.inject(0.0, "TARGET_LOCATION_X:2:200,TARGET_LOCATION_Y:2:0");
            net.run(0.0, 3.0, &perception(vec![], vec![]));
            assert_eq!(net.bidder.won_task().map(|t| t.id), Some(TaskId(1)), "{:?}", net.events);
            net
        }
    }

    #[test]
    fn a_bidder_wins_the_task_nobody_bids_better_on() {
        let mut net = Net::won(false);
        assert!(net.events.contains(&CnpEvent::Injected {
            task: 1,
            name: "InterceptTask".into(),
            at: Some([200.0, 0.0])
        }));
        assert!(net.events.iter().any(|e| matches!(e, CnpEvent::Bid { task: 1, bid: Some(_), .. })));
        assert!(
            net.events
                .iter()
                .any(|e| matches!(e, CnpEvent::Awarded { task: 1, robot, .. } if robot == "usv1"))
        );
        assert!(net.events.contains(&CnpEvent::Won { task: 1, name: "InterceptTask".into() }));
        let b = &net.bidder;
        assert_eq!(b.holds(CnpTrigger::WonTask, "", false), Some(Consume::Result));
        assert_eq!(b.holds(CnpTrigger::LostTask, "", false), None);
        assert_eq!(b.holds(CnpTrigger::WonTaskIs, "InterceptTask", false), Some(Consume::Nothing));
        assert_eq!(b.holds(CnpTrigger::WonTaskIs, "EODTask", false), None);
        assert_eq!(b.contracts(instant(3.0)), [1]);
        net.bidder.consume(Consume::Result);
        assert_eq!(net.bidder.holds(CnpTrigger::WonTask, "", false), None, "the result is taken");
        assert_eq!(net.bidder.holds(CnpTrigger::AuctionReady, "", false), None);
    }

    #[test]
    fn a_bidder_reneges_when_its_drive_fails() {
        let mut net = Net::won(false);
        let broken = perception(vec![Fault::Drive], vec![]);
        let cause = renege_needs(&broken, false);
        assert_eq!(cause.needs.min_speed, Some(0.1), "a successor must be able to move");
        assert_eq!(cause.reason, "its drive failed");
        net.bidder.renege(instant(3.5), cause, &mut net.events);
        assert!(net.events.contains(&CnpEvent::Reneged { task: 1, reason: "its drive failed".into() }));
        assert_eq!(net.bidder.won_task(), None);
        assert_eq!(net.bidder.holds(CnpTrigger::TaskRenegingNotified, "", false), Some(Consume::Ended));
        net.run(3.6, 6.0, &broken);
        assert!(net.events.iter().any(|e| matches!(e,
            CnpEvent::Reallocated { task: 1, round: 1, after, .. } if after == "usv1 reneged: its drive failed")));
        assert!(
            net.events.iter().any(|e| matches!(e,
                CnpEvent::Ended { task: 1, done: false, detail, .. } if detail.contains("1 excluded"))),
            "the reneger is not asked again, and there is nobody else: {:?}",
            net.events
        );
    }

    #[test]
    fn a_robot_with_a_fault_bids_on_nothing() {
        let mut net = Net::new(false);
        net.inject(0.0, "TARGET_LOCATION_X:2:200,TARGET_LOCATION_Y:2:0");
        net.run(0.0, 0.5, &perception(vec![Fault::Sensor("SONAR".into())], vec![]));
        assert!(
            net.events
                .iter()
                .any(|e| matches!(e, CnpEvent::Bid { task: 1, bid: None, refused: Some(_), .. }))
        );
        assert_eq!(net.bidder.holds(CnpTrigger::AuctionReady, "", false), None, "no proposal pending");
    }

    #[test]
    fn a_lesioned_bidder_keeps_its_contract_when_it_cannot_go_on() {
        let mut net = Net::won(true);
        let before = net.events.len();
        net.bidder.renege(
            instant(3.5),
            renege_needs(&perception(vec![Fault::Drive], vec![]), false),
            &mut net.events,
        );
        assert_eq!(net.events.len(), before, "no renege goes out");
        assert_eq!(net.bidder.won_task().map(|t| t.id), Some(TaskId(1)));
        assert_eq!(net.bidder.holds(CnpTrigger::TaskRenegingNotified, "", false), Some(Consume::Ended));
    }

    #[test]
    fn a_task_done_ends_the_leaders_auction_naming_its_contractor() {
        let mut net = Net::won(false);
        net.bidder.complete(instant(3.5));
        assert_eq!(net.bidder.holds(CnpTrigger::TaskCompletionNotified, "", false), Some(Consume::Completed));
        net.run(3.6, 4.0, &perception(vec![], vec![]));
        assert!(net.events.contains(&CnpEvent::Ended {
            task: 1,
            name: "InterceptTask".into(),
            done: true,
            detail: "usv1".into()
        }));
        let l = &net.leader;
        assert_eq!(l.holds(CnpTrigger::TaskCompletionNotified, "", false), Some(Consume::Nothing));
        assert_eq!(l.holds(CnpTrigger::TaskCompletionNotified, "EODTask", true), None, "not that type");
        assert_eq!(l.holds(CnpTrigger::IsAuctionFailed, "", false), None);
    }

    #[test]
    fn an_auction_nobody_can_take_fails_once_for_the_leaders_trigger() {
        let mut net = Net::new(true);
        net.inject(0.0, "SONAR:0:True,TARGET_LOCATION_X:2:200,TARGET_LOCATION_Y:2:0");
        net.run(0.0, 4.0, &perception(vec![], vec![]));
        assert!(net.events.iter().any(|e| matches!(e, CnpEvent::Bid { refused: Some(_), .. })), "no sonar");
        assert!(net.events.iter().any(|e| matches!(e, CnpEvent::Ended { task: 1, done: false, .. })));
        assert_eq!(net.leader.holds(CnpTrigger::IsAuctionFailed, "", false), Some(Consume::Failed(0)));
        net.leader.consume(Consume::Failed(0));
        assert_eq!(net.leader.holds(CnpTrigger::IsAuctionFailed, "", false), None, "seen once");
        assert_eq!(net.leader.holds(CnpTrigger::IsAuctionEnded, "", false), Some(Consume::Nothing));
    }

    #[test]
    fn a_contractor_reneges_saying_where_its_moving_target_is_now() {
        let mut net = Net::new(false);
        // No place in the constraints: the task is where the leader saw the target.
        net.leader.save_target(Vec2::new(200.0, 0.0), Vec2::new(1.0, 0.0), 0.0);
        net.inject(0.0, "");
        net.run(0.0, 3.0, &perception(vec![], vec![]));
        assert_eq!(net.bidder.won_task().and_then(|t| t.velocity), Some([1.0, 0.0]));
        let enemy = Seen {
            class: "Enemy".into(),
            id: "v1".into(),
            position: Vec2::new(205.0, 0.0),
            velocity: Vec2::new(1.0, 0.0),
        };
        net.run(3.1, 3.1, &perception(vec![], vec![enemy]));
        // Out of sight since 3.1 s: at 10.1 s, dead-reckoned 7 s on.
        net.bidder.renege(
            instant(10.1),
            renege_needs(&perception(vec![Fault::Radio], vec![]), false),
            &mut net.events,
        );
        net.run(10.2, 10.3, &perception(vec![], vec![]));
        let at = net.events.iter().find_map(|e| match e {
            CnpEvent::Reallocated { at, .. } => *at,
            _ => None,
        });
        let at = at.unwrap();
        assert!((at[0] - 212.0).abs() < 1e-6 && at[1].abs() < 1e-9, "{at:?}");
    }

    #[test]
    fn a_hybrid_plans_leader_hands_its_contractors_their_awards() {
        let text = r#"
kind = "mission"
name = "t"

[[robot]]
id = "boss"
[robot.fsa]
start = "A"
[[robot.fsa.state]]
id = "A"
behavior = "CNP_InjectTask"
params = { task_name = "EODTask", task_id = "3", awarded_to = "usv1", awarded_bid = 0.8 }
[[robot.fsa.state]]
id = "B"
behavior = "CNP_InjectTask"
params = { task_name = "EODTask", task_id = "4" }
"#;
        let mission = Mission::from_toml(text).unwrap();
        let setup = CnpSetup::new(&mission, &Team::default(), false);
        let boss = setup.agents["boss"];
        assert_eq!(
            setup.preawards["usv1"],
            [Preaward {
                conversation: ConversationId { initiator: boss, task: TaskId(3), round: 0 },
                bid: outside_bid(0.8).unwrap()
            }]
        );
        assert_eq!(setup.preawards.len(), 1, "task 4 is auctioned, not handed over");
        assert_eq!(outside_bid(0.0), outside_bid(1.0), "a value no bid has stands as 1");
    }

    #[test]
    fn inject_constraints_give_requirements_and_a_place_only_in_numbers() {
        let r = requirements(
            "ENVIRONMENT:0:SURFACE,MISSION_STEALTHINESS:0:STEALTHY,SONAR:0:True,TARGET_LOCATION_X:2:*",
        );
        assert_eq!(r.environment, Environment::from_name("SURFACE"));
        assert!(r.stealthy && r.sensors.contains(Sensor::from_name("SONAR").unwrap()));
        assert_eq!(location("TARGET_LOCATION_X:2:*,TARGET_LOCATION_Y:2:*"), None);
        assert_eq!(location("TARGET_LOCATION_X:2:10,TARGET_LOCATION_Y:2:-5"), Some(Vec2::new(10.0, -5.0)));
    }

    #[test]
    fn the_first_successor_alive_leads_and_the_lesioned_baseline_names_none() {
        let text = r#"
kind = "mission"
name = "t"
successors = ["usv2", "usv1", "nobody"]

[[robot]]
id = "boss"
[robot.fsa]
start = "A"
[[robot.fsa.state]]
id = "A"
behavior = "CNP_InjectTask"
params = { task_name = "EODTask" }
"#;
        let mission = Mission::from_toml(text).unwrap();
        let team = Team {
            robots: ["boss", "usv1", "usv2"].map(|id| Robot::new(id, VehicleType::Usv, [0.0, 0.0])).to_vec(),
        };
        let setup = CnpSetup::new(&mission, &team, false);
        assert_eq!(setup.leader.as_deref(), Some("boss"));
        assert_eq!(setup.successors, ["usv2", "usv1"], "in the plan's order; only robots of the team");
        let gone = |ids: &[&str]| ids.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(setup.leader_after(&gone(&[])), Some("boss"));
        assert_eq!(setup.leader_after(&gone(&["usv2"])), Some("boss"), "a successor lost leads nothing");
        assert_eq!(setup.leader_after(&gone(&["boss"])), Some("usv2"));
        assert_eq!(setup.leader_after(&gone(&["boss", "usv2"])), Some("usv1"));
        assert_eq!(setup.leader_after(&gone(&["boss", "usv1", "usv2"])), None);
        assert!(CnpSetup::new(&mission, &team, true).successors.is_empty(), "no failover when lesioned");
    }

    #[test]
    fn a_contractor_hands_its_task_to_the_successor_which_watches_it_to_the_end() {
        let mut net = Net::won(false);
        let setup = CnpSetup { successors: vec!["heir".into()], ..net.setup.clone() };
        let heir_agent = AgentId(9);
        let mut setup = setup;
        setup.agents.insert("heir".into(), heir_agent);
        let mut heir = Role::leader(&setup, "heir").unwrap();
        let (mut events, now) = (Vec::new(), instant(4.0));
        assert!(!net.bidder.fail_over(&setup, now, "boss", "heir", &["boss".into()], &mut events));
        assert_eq!(events, [CnpEvent::HandedOver { task: 1, to: "heir".into() }]);
        let told = std::mem::take(&mut net.bidder_radio.cnp_outbox);
        let mut radio = Mailbox::default();
        net.bidder.flush(&setup, &mut radio, &mut events);
        let told: Vec<Message> = told.into_iter().chain(radio.cnp_outbox).collect();
        assert!(told.iter().any(|m| matches!(m.body, Body::Inform(Report::Holding(_)))), "{told:?}");
        heir.handle(instant(4.1), &told);
        let mut heir_radio = Mailbox::default();
        heir.flush(&setup, &mut heir_radio, &mut events);
        assert!(events.contains(&CnpEvent::Adopted {
            task: 1,
            name: "InterceptTask".into(),
            robot: Some("usv1".into())
        }));
        // Its FSA's CNP_InjectTask of the same task at the same place is that task, not a new one.
        let inject = Inject {
            name: "InterceptTask",
            task_id: "",
            constraints: "TARGET_LOCATION_X:2:200,TARGET_LOCATION_Y:2:0",
            awarded_to: None,
        };
        let before = events.len();
        heir.inject(instant(4.2), &inject, Vec2::ZERO, &mut events);
        assert_eq!(events.len(), before, "no task injected: {:?}", &events[before..]);
        // The successor's renewal reaches the contractor, which completes the task with it.
        net.bidder.handle(instant(4.2), &heir_radio.cnp_outbox);
        net.bidder.complete(instant(5.0));
        let mut done = Mailbox::default();
        net.bidder.flush(&setup, &mut done, &mut events);
        heir.handle(instant(5.1), &done.cnp_outbox);
        heir.flush(&setup, &mut heir_radio, &mut events);
        assert!(events.contains(&CnpEvent::Ended {
            task: 1,
            name: "InterceptTask".into(),
            done: true,
            detail: "usv1".into()
        }));
        assert_eq!(
            heir.holds(CnpTrigger::TaskCompletionNotified, "InterceptTask", true),
            Some(Consume::Nothing)
        );
        // A task done is not claimed again: the next at that place is a new one.
        heir.inject(instant(6.0), &inject, Vec2::ZERO, &mut events);
        assert!(events.iter().any(|e| matches!(e, CnpEvent::Injected { task: 2, .. })), "{events:?}");
    }

    #[test]
    fn the_protocol_clock_counts_milliseconds_from_zero() {
        assert_eq!(instant(2.5), Instant(2500));
        assert_eq!(instant(-1.0), Instant(0), "no time before the mission");
    }
}
