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
/// the contractor to yield its task: a "much better robot", in the words. Bids mix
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
    /// Reneging and reallocation switched off.
    pub lesion: bool,
    /// How the leader runs its auctions.
    pub initiator: InitiatorConfig,
    /// How the bidders take part.
    pub participant: ParticipantConfig,
    /// The pre-mission awards a hybrid plan hands over, by contractor: the conversation and
    /// the bid it stands by (its leader's CNP_InjectTask states name them).
    pub preawards: BTreeMap<String, Vec<(ConversationId, armada_cnp::Bid)>>,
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
        let mut preawards: BTreeMap<String, Vec<(ConversationId, armada_cnp::Bid)>> = BTreeMap::new();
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
                let Some(bid) = armada_cnp::Bid::external(value).or_else(|| armada_cnp::Bid::external(1.0))
                else {
                    continue;
                };
                let conversation = ConversationId { initiator: leader, task: TaskId(id), round: 0 };
                preawards.entry(to).or_default().push((conversation, bid));
            }
        }
        let participant = ParticipantConfig {
            yield_margin: (!lesion).then_some(YIELD_MARGIN),
            ..ParticipantConfig::default()
        };
        CnpSetup { agents, profiles, lesion, initiator, participant, preawards }
    }

    /// The robot of an agent id.
    pub fn robot_of(&self, agent: AgentId) -> Option<&str> {
        self.agents.iter().find(|(_, a)| **a == agent).map(|(r, _)| r.as_str())
    }
}

/// The protocol clock from the mission clock (seconds).
pub fn instant(now: f64) -> Instant {
    Instant((now.max(0.0) * 1000.0).round() as u64)
}

/// Something that happened in the robot's Contract Net, for traces and metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cnp", rename_all = "snake_case")]
pub enum CnpEvent {
    /// The leader put a task up for auction.
    Injected {
        /// The task's id.
        task: u32,
        /// Its type.
        name: String,
        /// Where it is.
        at: Option<[f64; 2]>,
    },
    /// The leader awarded a task.
    Awarded {
        /// The task.
        task: u32,
        /// The round.
        round: u32,
        /// The contractor.
        robot: String,
        /// Its bid.
        bid: f64,
    },
    /// The leader auctions a task again after its contract ended without it done.
    Reallocated {
        /// The task.
        task: u32,
        /// The new round.
        round: u32,
        /// Why.
        after: String,
        /// Where the task is auctioned now (a moving target's place as its last contractor
        /// saw it, when it said).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<[f64; 2]>,
    },
    /// A task ended: done, or failed with the reason.
    Ended {
        /// The task.
        task: u32,
        /// Its type.
        name: String,
        /// Whether it was done.
        done: bool,
        /// By whom, or why not.
        detail: String,
    },
    /// This robot answered a call for proposals: its bid, or why it refused.
    Bid {
        /// The task.
        task: u32,
        /// The round.
        round: u32,
        /// The bid, if it bid.
        #[serde(skip_serializing_if = "Option::is_none")]
        bid: Option<f64>,
        /// The constraints it fails, if it refused.
        #[serde(skip_serializing_if = "Option::is_none")]
        refused: Option<String>,
    },
    /// This robot won a task.
    Won {
        /// The task.
        task: u32,
        /// Its type.
        name: String,
    },
    /// This robot reneged on a task.
    Reneged {
        /// The task.
        task: u32,
        /// Why.
        reason: String,
    },
    /// This robot yielded a task to a much better placed one.
    Yielded {
        /// The task.
        task: u32,
        /// Why: the two bids.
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

/// What a CNP trigger that holds takes with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Consume {
    /// The auction's result (won or lost).
    Result,
    /// The news that the won task was completed.
    Completed,
    /// The news that the won task ended otherwise (reneged, cancelled, presumed lost).
    Ended,
    /// The news that the leader's task `n` (its index) failed.
    Failed(usize),
}

/// The bidder's side.
pub struct BidderRole {
    part: Participant<Live>,
    lesion: bool,
    /// A proposal sent and not yet answered.
    pending: bool,
    /// The auction's result, not yet taken by a transition: won (true) or lost.
    result: Option<bool>,
    /// The contract held.
    contract: Option<(ConversationId, Arc<TaskSpec>)>,
    completed: bool,
    ended: bool,
    changed: bool,
    /// The tracked target as last seen (for CNP_SaveDynConstraints_Track): where, how it
    /// moves, and when (mission seconds).
    pub saved: Option<(Vec2, Vec2, f64)>,
    /// The world id of the object the sighting is of.
    saved_id: Option<Arc<str>>,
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
        let Some((_, task)) = &self.contract else { return };
        let (Some(v), Some(at)) = (task.velocity, task.location) else { return };
        let predicted = match self.saved {
            Some((pos, vel, seen)) => pos + vel * (now - seen).max(0.0),
            None => Vec2::from_point(at) + Vec2::from_point(v) * (now - self.awarded_at).max(0.0),
        };
        let candidates = || p.objects.iter().filter(|o| !crate::world::class_is(&o.class, "friendly_robot"));
        let same = self.saved_id.as_ref().and_then(|id| candidates().find(|o| &o.id == id));
        let target = same.or_else(|| {
            candidates().filter(|o| o.position.dist(predicted) <= TARGET_GATE).min_by(|a, b| {
                a.position
                    .dist(predicted)
                    .total_cmp(&b.position.dist(predicted))
                    .then_with(|| a.id.cmp(&b.id))
            })
        });
        if let Some(o) = target {
            self.saved = Some((o.position, o.velocity, now));
            self.saved_id = Some(o.id.clone());
        }
    }
}

/// How far from where a moving target should be an object may be and still be taken for it
/// (map units).
const TARGET_GATE: f64 = 300.0;

/// One task the leader injected.
struct Injected {
    init: Initiator,
    name: String,
    outcome: Option<Outcome>,
    failure_seen: bool,
}

/// The leader's side.
pub struct LeaderRole {
    me: AgentId,
    participants: Vec<AgentId>,
    config: InitiatorConfig,
    tasks: Vec<Injected>,
    next_id: u32,
    /// Whether running contracts are challenged when a robot becomes free (not lesioned).
    challenges: bool,
    /// Robots that completed a task since the last tick: they challenge the running
    /// contracts on the next.
    freed: Vec<AgentId>,
    /// The target as last saved (CNP_SaveTargetLocation): where, and how it moves.
    pub saved: Option<(Vec2, Vec2)>,
}

/// A robot's part.
pub enum Role {
    /// It bids on tasks and does those it wins. (Boxed: the participant machine is large, and
    /// a role lives in every robot's executor.)
    Bidder(Box<BidderRole>),
    /// It injects tasks and watches them.
    Leader(LeaderRole),
}

impl Role {
    /// The bidder role of robot `me`.
    pub fn bidder(setup: &CnpSetup, me: &str) -> Option<Role> {
        let agent = *setup.agents.get(me)?;
        let profile = setup.profiles.get(me)?.clone();
        let mut part = Participant::new(agent, Live { profile, faulty: false }, setup.participant);
        // A hybrid plan's pre-mission award stands until its leader's award comes (or a later
        // round of the task replaces it).
        for (conversation, bid) in setup.preawards.get(me).into_iter().flatten() {
            part.expect_award(*conversation, *bid, Instant(u64::MAX / 4));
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
            saved_id: None,
            awarded_at: 0.0,
            clock: 0.0,
        })))
    }

    /// The leader role of robot `me`, auctioning to every other robot.
    pub fn leader(setup: &CnpSetup, me: &str) -> Option<Role> {
        let agent = *setup.agents.get(me)?;
        let participants = setup.agents.values().copied().filter(|a| *a != agent).collect();
        Some(Role::Leader(LeaderRole {
            me: agent,
            participants,
            config: setup.initiator,
            tasks: Vec::new(),
            next_id: 1,
            challenges: !setup.lesion,
            freed: Vec::new(),
            saved: None,
        }))
    }

    /// Brings the bidder's profile up to date with what the robot perceives of itself, and
    /// while it holds a moving target's task, its sighting of the target (`now` in mission
    /// seconds).
    pub fn update(&mut self, p: &Perception, now: f64) {
        if let Role::Bidder(b) = self {
            b.clock = now;
            b.follow_target(p, now);
            let live = b.part.bidder_mut();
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
            Role::Leader(l) => {
                for m in inbox {
                    for t in l.tasks.iter_mut().filter(|t| t.outcome.is_none()) {
                        if m.conversation.task == t.init.task().id {
                            t.init.handle_message(now, m);
                        }
                    }
                }
                for t in l.tasks.iter_mut().filter(|t| t.outcome.is_none()) {
                    if t.init.poll_timeout().is_some_and(|d| d <= now) {
                        t.init.handle_timeout(now);
                    }
                }
                let freed = std::mem::take(&mut l.freed);
                if l.challenges && !freed.is_empty() {
                    for t in
                        l.tasks.iter_mut().filter(|t| t.outcome.is_none() && t.init.contractor().is_some())
                    {
                        // A challenge already under way, or no freed robot that may take the
                        // task: nothing to do.
                        let _ = t.init.challenge(now, freed.iter().copied());
                    }
                }
            }
        }
    }

    /// Sends what the machines have to send, and takes in what they tell.
    pub fn flush(&mut self, setup: &CnpSetup, comms: &mut dyn Comms, events: &mut Vec<CnpEvent>) {
        let name = |a: AgentId| setup.robot_of(a).unwrap_or("?").to_string();
        match self {
            Role::Bidder(b) => {
                while let Some(m) = b.part.poll_transmit() {
                    let (task, round) = (m.conversation.task.0, m.conversation.round);
                    match &m.body {
                        Body::Propose(bid) => {
                            b.pending = true;
                            events.push(CnpEvent::Bid { task, round, bid: Some(bid.value), refused: None });
                        }
                        Body::Refuse(r) => {
                            events.push(CnpEvent::Bid {
                                task,
                                round,
                                bid: None,
                                refused: Some(r.unmet.to_string()),
                            });
                        }
                        _ => {}
                    }
                    comms.send_cnp(m);
                }
                while let Some(e) = b.part.poll_event() {
                    match e {
                        ParticipantEvent::Awarded { conversation, task } => {
                            b.pending = false;
                            b.result = Some(true);
                            events.push(CnpEvent::Won { task: task.id.0, name: task.name.clone() });
                            b.contract = Some((conversation, task));
                            // A new contract: any earlier sighting was of another target.
                            (b.saved, b.saved_id, b.awarded_at) = (None, None, b.clock);
                        }
                        ParticipantEvent::Lost { .. } => {
                            b.pending = false;
                            if b.result.is_none() {
                                b.result = Some(false);
                            }
                        }
                        ParticipantEvent::Yielded { conversation, reason } => {
                            if b.contract.as_ref().is_some_and(|(c, _)| *c == conversation) {
                                b.contract = None;
                                b.ended = true;
                                b.changed = true;
                                events.push(CnpEvent::Yielded { task: conversation.task.0, reason });
                            }
                        }
                        ParticipantEvent::Cancelled { conversation }
                        | ParticipantEvent::Expired { conversation } => {
                            if b.contract.as_ref().is_some_and(|(c, _)| *c == conversation) {
                                b.contract = None;
                                b.ended = true;
                                b.changed = true;
                            } else {
                                b.pending = false;
                                if b.result.is_none() {
                                    b.result = Some(false);
                                }
                            }
                        }
                    }
                }
            }
            Role::Leader(l) => {
                for t in &mut l.tasks {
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
                                let after = match &after {
                                    RoundEnd::Reneged { contractor, reason, .. } => {
                                        Some(format!("{} reneged: {reason}", name(*contractor)))
                                    }
                                    RoundEnd::Lost { contractor } => Some(format!(
                                        "{} fell silent and is presumed lost",
                                        name(*contractor)
                                    )),
                                    RoundEnd::Withdrew { contractor } => {
                                        Some(format!("{} cancelled", name(*contractor)))
                                    }
                                    RoundEnd::Lapsed { contractor } => {
                                        Some(format!("the award to {} lapsed", name(*contractor)))
                                    }
                                    RoundEnd::Yielded { contractor, reason } => Some(format!(
                                        "{} yielded it to a free robot much better placed: {reason}",
                                        name(*contractor)
                                    )),
                                    RoundEnd::Unanswered { .. } | RoundEnd::Revised { .. } => None,
                                };
                                if let Some(after) = after {
                                    let at = t.init.task().location;
                                    events.push(CnpEvent::Reallocated { task: id, round, after, at });
                                }
                            }
                            InitiatorEvent::Ended(outcome) => {
                                let (done, detail) = match &outcome {
                                    Outcome::Done { contractor, .. } => {
                                        l.freed.push(*contractor);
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
        }
    }

    /// Whether a CNP trigger holds, and what it takes.
    pub fn holds(&self, trigger: &str, task_name: &str, specific: bool) -> Option<Option<Consume>> {
        match self {
            Role::Bidder(b) => match trigger {
                "CNP_AuctionReady" => (b.pending || b.result.is_some()).then_some(None),
                "CNP_IsAuctionEnded" => b.result.is_some().then_some(None),
                "CNP_WonTask" => (b.result == Some(true)).then_some(Some(Consume::Result)),
                "CNP_LostTask" => (b.result == Some(false)).then_some(Some(Consume::Result)),
                "CNP_WonTaskIs" => b.contract.as_ref().filter(|(_, t)| t.name == task_name).map(|_| None),
                "CNP_TaskCompletionNotified" => b.completed.then_some(Some(Consume::Completed)),
                "CNP_TaskRenegingNotified" => b.ended.then_some(Some(Consume::Ended)),
                "CNP_TaskChanged" => b.changed.then_some(None),
                _ => None,
            },
            Role::Leader(l) => {
                let latest = l
                    .tasks
                    .iter()
                    .enumerate()
                    .rev()
                    .find(|(_, t)| !specific || task_name.is_empty() || t.name == task_name);
                match trigger {
                    "CNP_TaskCompletionNotified" => latest.filter(|(_, t)| t.outcome.is_some()).map(|_| None),
                    "CNP_IsAuctionFailed" => latest
                        .filter(|(_, t)| matches!(t.outcome, Some(Outcome::Failed(_))) && !t.failure_seen)
                        .map(|(i, _)| Some(Consume::Failed(i))),
                    "CNP_IsAuctionEnded" => latest.filter(|(_, t)| t.outcome.is_some()).map(|_| None),
                    _ => None,
                }
            }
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

    /// The contract the bidder holds: its task.
    pub fn won_task(&self) -> Option<&TaskSpec> {
        match self {
            Role::Bidder(b) => b.contract.as_ref().map(|(_, t)| t.as_ref()),
            Role::Leader(_) => None,
        }
    }

    /// CNP_NotifyTaskCompleted: inform the initiator the won task is done.
    pub fn complete(&mut self, now: Instant, events: &mut Vec<CnpEvent>) {
        if let Role::Bidder(b) = self {
            if let Some((conv, _)) = b.contract.take() {
                let _ = b.part.complete(now, conv, Report::Done);
                b.completed = true;
                let _ = events;
            }
        }
    }

    /// CNP_NotifyTaskReneged: fail the contract with what a robot needs to continue, and for
    /// a moving target where it was last seen (dead-reckoned to now). A lesioned bidder
    /// cannot renege: it keeps the contract and stops.
    pub fn renege(&mut self, now: Instant, needs: Requirements, reason: String, events: &mut Vec<CnpEvent>) {
        if let Role::Bidder(b) = self {
            if b.lesion {
                b.ended = true;
                return;
            }
            if let Some((conv, task)) = b.contract.take() {
                let sighting = match (task.velocity, b.saved) {
                    (Some(_), Some((at, v, seen))) => {
                        let here = at + v * (now.as_secs_f64() - seen).max(0.0);
                        Some(armada_cnp::Sighting { location: here.point(), velocity: v.point() })
                    }
                    _ => None,
                };
                let _ = match sighting {
                    Some(s) => b.part.renege_tracking(now, conv, needs, reason.clone(), s),
                    None => b.part.renege(now, conv, needs, reason.clone()),
                };
                events.push(CnpEvent::Reneged { task: task.id.0, reason });
            }
            b.ended = true;
        }
    }

    /// CNP_SaveTargetLocation (leader) and CNP_SaveDynConstraints_Track (bidder): remember the
    /// target's place and motion.
    pub fn save_target(&mut self, at: Vec2, velocity: Vec2, now: f64) {
        match self {
            Role::Leader(l) => l.saved = Some((at, velocity)),
            Role::Bidder(b) => b.saved = Some((at, velocity, now)),
        }
    }

    /// CNP_InjectTask: put a task up for auction at the place its constraints give
    /// (TARGET_LOCATION_X/Y), else at the saved target, else `here`; or, for a hybrid plan's
    /// pre-mission task, start it awarded to the robot the plan gave it to.
    pub fn inject(&mut self, now: Instant, inject: &Inject<'_>, here: Vec2, events: &mut Vec<CnpEvent>) {
        if let Role::Leader(l) = self {
            let id = match inject.task_id.trim().parse::<u32>() {
                Ok(n) if inject.awarded_to.is_some() => n,
                _ => l.next_id,
            };
            l.next_id = l.next_id.max(id + 1);
            let id = TaskId(id);
            let mut spec = TaskSpec::new(id, inject.name);
            let (at, v) = match location(inject.constraints) {
                Some(p) => (p, Vec2::ZERO),
                None => l.saved.unwrap_or((here, Vec2::ZERO)),
            };
            spec.location = Some(at.point());
            if v.len() > 1e-9 {
                spec.velocity = Some(v.point());
            }
            spec.requirements = requirements(inject.constraints);
            events.push(CnpEvent::Injected { task: id.0, name: inject.name.to_string(), at: spec.location });
            let participants = l.participants.iter().copied();
            let init = match inject.awarded_to {
                Some((contractor, bid)) => {
                    Initiator::awarded(l.me, spec, participants, l.config, contractor, bid, now)
                }
                None => {
                    let mut init = Initiator::new(l.me, spec, participants, l.config);
                    init.start(now);
                    init
                }
            };
            l.tasks.push(Injected {
                init,
                name: inject.name.to_string(),
                outcome: None,
                failure_seen: false,
            });
        }
    }
}

/// What a CNP_InjectTask state asks for.
#[derive(Debug, Clone, Copy)]
pub struct Inject<'a> {
    /// The task type.
    pub name: &'a str,
    /// Its id (used for a pre-mission task; others are numbered by the leader).
    pub task_id: &'a str,
    /// Its constraints, `NAME:TYPE:VALUE,...`.
    pub constraints: &'a str,
    /// The contractor the pre-mission allocation gave it to, and its bid.
    pub awarded_to: Option<(AgentId, armada_cnp::Bid)>,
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

/// What a robot that reneges needs a successor to have: what it lost.
pub fn renege_needs(p: &Perception, fuel_low: bool) -> (Requirements, String) {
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
    (r, why.join(", "))
}
