//! A deterministic multi-party harness: initiators and participants over a simulated network,
//! in virtual time, as quinn-proto's test `Pair` does for two endpoints but for many.
//!
//! [`Sim`] holds one leader agent with an [`Initiator`] per task and a [`Participant`] per
//! robot. Each link has a latency range (a message's delay is drawn from it, so messages
//! reorder), a loss and a duplication probability; partitions cut links for a while; a
//! participant can crash (its state is gone and messages to it are dropped) and restart
//! (fresh, with the same bidder). Contractors work for a drawn time and then complete, or
//! renege, as the [`WorkModel`] says, unless the test drives them itself.
//!
//! At each instant, due timers fire before the messages that arrive then. After every step the
//! invariants are checked: no task has two contractors, no robot holds more tasks than its
//! capacity, and an ended task's outcome never changes. Everything is drawn from one seeded
//! ChaCha generator: the same seed gives the same run.
//!
//! [`run_ops`] drives a small fixed scenario by a byte string of operations (deliver, drop,
//! duplicate, advance time, crash, restart, complete, renege, cancel, challenge): the fuzz
//! target and a property test use it.

use crate::bid::{Bidder, RobotProfile};
use crate::id::{AgentId, TaskId};
use crate::initiator::{Initiator, InitiatorConfig, InitiatorEvent, Outcome};
use crate::message::Message;
use crate::participant::{Participant, ParticipantConfig, ParticipantEvent};
use crate::task::{Requirements, TaskSpec};
use crate::time::{Duration, Instant};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

/// How one direction of a link between two agents behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkConfig {
    /// The least and greatest delay of a message (drawn uniformly between).
    pub latency: (Duration, Duration),
    /// The probability that a message is lost.
    pub loss: f64,
    /// The probability that a message arrives twice (the copy with its own delay).
    pub duplicate: f64,
}

impl Default for LinkConfig {
    /// 10 to 50 ms, no loss, no duplicates.
    fn default() -> Self {
        LinkConfig { latency: (Duration(10), Duration(50)), loss: 0.0, duplicate: 0.0 }
    }
}

/// How contractors behave when the harness drives them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkModel {
    /// The least and greatest time a task takes.
    pub duration: (Duration, Duration),
    /// The probability that a contractor reneges partway instead of completing.
    pub renege: f64,
    /// What a reneging contractor says a robot needs to continue.
    pub needs: Requirements,
}

impl Default for WorkModel {
    /// 1 to 5 s of work, no reneging.
    fn default() -> Self {
        WorkModel { duration: (Duration(1000), Duration(5000)), renege: 0.0, needs: Requirements::default() }
    }
}

/// Something the harness does at a set time.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// A message arrives at an agent.
    Deliver {
        /// The receiver.
        to: AgentId,
        /// The message.
        msg: Message,
    },
    /// The contractor completes its task.
    Complete {
        /// The robot.
        agent: AgentId,
        /// The conversation.
        conversation: crate::message::ConversationId,
    },
    /// The contractor reneges.
    Renege {
        /// The robot.
        agent: AgentId,
        /// The conversation.
        conversation: crate::message::ConversationId,
        /// What a robot needs to continue.
        needs: Requirements,
    },
    /// The contractor cancels.
    Withdraw {
        /// The robot.
        agent: AgentId,
        /// The conversation.
        conversation: crate::message::ConversationId,
    },
    /// The initiator of a task cancels it.
    CancelTask(TaskId),
    /// A task's initiator sends its first CFP.
    StartTask(TaskId),
    /// A participant crashes.
    Crash(AgentId),
    /// A crashed participant restarts, fresh.
    Restart(AgentId),
}

/// One thing that happened, for tests to read.
#[derive(Debug, Clone, PartialEq)]
pub enum Trace {
    /// A message was sent; `lost` receivers will not get it.
    Sent {
        /// When.
        at: Instant,
        /// The message.
        msg: Message,
        /// The receivers it was lost to (by loss, partition or a crashed receiver).
        lost: Vec<AgentId>,
    },
    /// A message reached an agent.
    Delivered {
        /// When.
        at: Instant,
        /// The receiver.
        to: AgentId,
        /// The message.
        msg: Message,
    },
    /// An initiator's event.
    Initiator {
        /// When.
        at: Instant,
        /// The task.
        task: TaskId,
        /// The event.
        event: InitiatorEvent,
    },
    /// A participant's event.
    Participant {
        /// When.
        at: Instant,
        /// The robot.
        agent: AgentId,
        /// The event.
        event: ParticipantEvent,
    },
    /// A participant crashed.
    Crashed {
        /// When.
        at: Instant,
        /// Who.
        agent: AgentId,
    },
    /// A participant restarted.
    Restarted {
        /// When.
        at: Instant,
        /// Who.
        agent: AgentId,
    },
}

struct Robot<B: Bidder> {
    machine: Option<Participant<B>>,
    bidder: B,
    config: ParticipantConfig,
}

#[derive(Debug, Clone, Copy)]
struct Partition {
    from: Instant,
    until: Instant,
}

/// The multi-party harness.
pub struct Sim<B: Bidder + Clone = RobotProfile> {
    now: Instant,
    rng: ChaCha8Rng,
    leader: AgentId,
    default_link: LinkConfig,
    links: BTreeMap<(AgentId, AgentId), LinkConfig>,
    partitions: Vec<(BTreeSet<AgentId>, BTreeSet<AgentId>, Partition)>,
    queue: BinaryHeap<Reverse<(Instant, u64)>>,
    actions: BTreeMap<u64, Action>,
    seq: u64,
    initiators: BTreeMap<TaskId, Initiator>,
    robots: Vec<Robot<B>>,
    /// How contractors behave; none means the test drives them with [`Sim::schedule`].
    pub work: Option<WorkModel>,
    /// Everything that happened, in order.
    pub trace: Vec<Trace>,
    /// Every message delivered, with its receiver (for replays).
    pub delivered: Vec<(AgentId, Message)>,
    /// The invariants broken, if any (a correct run leaves it empty).
    pub violations: Vec<String>,
    ended: BTreeMap<TaskId, Outcome>,
    /// Messages sent, and lost, in all.
    pub counts: (u64, u64),
    /// Whether the leader challenges every running contract with a robot that has just
    /// completed a task (as the runtime leader does).
    pub challenge_when_free: bool,
}

impl<B: Bidder + Clone> Sim<B> {
    /// A harness drawing from `seed`, with the leader (every task's initiator) `leader`.
    pub fn new(seed: u64, leader: AgentId, link: LinkConfig) -> Sim<B> {
        Sim {
            now: Instant::ZERO,
            rng: ChaCha8Rng::seed_from_u64(seed),
            leader,
            default_link: link,
            links: BTreeMap::new(),
            partitions: Vec::new(),
            queue: BinaryHeap::new(),
            actions: BTreeMap::new(),
            seq: 0,
            initiators: BTreeMap::new(),
            robots: Vec::new(),
            work: Some(WorkModel::default()),
            trace: Vec::new(),
            delivered: Vec::new(),
            violations: Vec::new(),
            ended: BTreeMap::new(),
            counts: (0, 0),
            challenge_when_free: false,
        }
    }

    /// The virtual time.
    pub fn now(&self) -> Instant {
        self.now
    }

    /// Adds a robot: agent `k` for the `k`-th added (the leader's id must be outside these).
    pub fn add_robot(&mut self, bidder: B, config: ParticipantConfig) -> AgentId {
        let id = AgentId(self.robots.len() as u32);
        let machine = Some(Participant::new(id, bidder.clone(), config));
        self.robots.push(Robot { machine, bidder, config });
        id
    }

    /// Adds a task, auctioned to every robot added so far, starting at `start`.
    pub fn add_task(&mut self, task: TaskSpec, config: InitiatorConfig, start: Instant) -> TaskId {
        let id = task.id;
        let agents = (0..self.robots.len()).map(|k| AgentId(k as u32));
        self.initiators.insert(id, Initiator::new(self.leader, task, agents, config));
        self.schedule(start, Action::StartTask(id));
        id
    }

    /// Sets the link from `from` to `to`.
    pub fn set_link(&mut self, from: AgentId, to: AgentId, link: LinkConfig) {
        self.links.insert((from, to), link);
    }

    /// Cuts every link between `a` and `b` (both ways) from `from` until `until`.
    pub fn partition(&mut self, a: &[AgentId], b: &[AgentId], from: Instant, until: Instant) {
        self.partitions.push((
            a.iter().copied().collect(),
            b.iter().copied().collect(),
            Partition { from, until },
        ));
    }

    /// Does `action` at `at`.
    pub fn schedule(&mut self, at: Instant, action: Action) {
        self.seq += 1;
        self.queue.push(Reverse((at, self.seq)));
        self.actions.insert(self.seq, action);
    }

    /// A task's initiator.
    pub fn initiator(&self, task: TaskId) -> Option<&Initiator> {
        self.initiators.get(&task)
    }

    /// Mutable access to a task's initiator (then call [`Sim::flush_leader`]).
    pub fn initiator_mut(&mut self, task: TaskId) -> Option<&mut Initiator> {
        self.initiators.get_mut(&task)
    }

    /// A robot's participant, unless it is crashed.
    pub fn participant(&self, agent: AgentId) -> Option<&Participant<B>> {
        self.robots.get(agent.0 as usize).and_then(|r| r.machine.as_ref())
    }

    /// Calls `f` on a robot's participant (unless it is crashed) at the current time, then
    /// sends what it sent and records what it said.
    pub fn act<R>(&mut self, agent: AgentId, f: impl FnOnce(&mut Participant<B>, Instant) -> R) -> Option<R> {
        let now = self.now;
        let m = self.robots.get_mut(agent.0 as usize)?.machine.as_mut()?;
        let r = f(m, now);
        self.flush_robot(agent);
        Some(r)
    }

    /// The robots holding a contract for `task` now.
    pub fn contractors(&self, task: TaskId) -> Vec<AgentId> {
        let now = self.now;
        self.robots
            .iter()
            .filter_map(|r| r.machine.as_ref())
            .filter(|p| p.contracts(now).any(|(c, _)| c.task == task))
            .map(|p| p.id())
            .collect()
    }

    /// Whether every task has ended.
    pub fn all_ended(&self) -> bool {
        self.initiators.values().all(Initiator::is_ended)
    }

    /// The next instant something happens, if anything will.
    pub fn next_time(&self) -> Option<Instant> {
        let q = self.queue.peek().map(|Reverse((t, _))| *t);
        let i = self.initiators.values().filter_map(Initiator::poll_timeout).min();
        let p = self.robots.iter().filter_map(|r| r.machine.as_ref()).filter_map(|m| m.poll_timeout()).min();
        [q, i, p].into_iter().flatten().min()
    }

    /// Runs to the next instant something happens and does all that is due then. False if
    /// nothing is left to happen.
    pub fn step(&mut self) -> bool {
        let Some(t) = self.next_time() else { return false };
        self.now = self.now.max(t);
        let now = self.now;
        let due: Vec<TaskId> = self
            .initiators
            .iter()
            .filter(|(_, i)| i.poll_timeout().is_some_and(|x| x <= now))
            .map(|(k, _)| *k)
            .collect();
        for task in due {
            if let Some(i) = self.initiators.get_mut(&task) {
                i.handle_timeout(now);
            }
            self.flush_leader();
        }
        for k in 0..self.robots.len() {
            let due =
                self.robots[k].machine.as_ref().and_then(|m| m.poll_timeout()).is_some_and(|x| x <= now);
            if due {
                if let Some(m) = self.robots[k].machine.as_mut() {
                    m.handle_timeout(now);
                }
                self.flush_robot(AgentId(k as u32));
            }
        }
        while let Some(Reverse((at, seq))) = self.queue.peek().copied() {
            if at > now {
                break;
            }
            self.queue.pop();
            if let Some(action) = self.actions.remove(&seq) {
                self.apply(action);
            }
        }
        self.check();
        true
    }

    /// Runs until `until` (or until nothing is left to happen).
    pub fn run_until(&mut self, until: Instant) {
        while self.next_time().is_some_and(|t| t <= until) {
            self.step();
        }
        self.now = self.now.max(until);
    }

    /// Runs until nothing is left to happen or `limit` is reached; true if every task ended.
    pub fn run(&mut self, limit: Instant) -> bool {
        while self.next_time().is_some_and(|t| t <= limit) {
            self.step();
        }
        self.all_ended()
    }

    /// Delivers every message delivered so far once more, in a drawn order, after the run
    /// (the most delayed duplicates a network could make), then runs on. The outcomes must
    /// not change: [`Sim::violations`] says if one did.
    pub fn replay_all(&mut self) {
        let mut all = self.delivered.clone();
        // A Fisher-Yates shuffle from the seeded generator.
        for i in (1..all.len()).rev() {
            let j = (self.rng.next_u64() % (i as u64 + 1)) as usize;
            all.swap(i, j);
        }
        let base = self.now + Duration(1);
        for (k, (to, msg)) in all.into_iter().enumerate() {
            self.schedule(base + Duration(k as u64 % 97), Action::Deliver { to, msg });
        }
        let limit = self.now + Duration::from_secs(3600);
        self.run(limit);
    }

    /// Drains the leader's initiators: messages out, events recorded.
    pub fn flush_leader(&mut self) {
        let tasks: Vec<TaskId> = self.initiators.keys().copied().collect();
        let mut freed = Vec::new();
        for &task in &tasks {
            while let Some(i) = self.initiators.get_mut(&task) {
                if let Some(m) = i.poll_transmit() {
                    self.send(self.leader, m);
                } else if let Some(e) = i.poll_event() {
                    if let InitiatorEvent::Ended(Outcome::Done { contractor, .. }) = &e {
                        freed.push(*contractor);
                    }
                    self.trace.push(Trace::Initiator { at: self.now, task, event: e });
                } else {
                    break;
                }
            }
        }
        if self.challenge_when_free && !freed.is_empty() {
            let now = self.now;
            for task in tasks {
                if let Some(i) = self.initiators.get_mut(&task) {
                    let _ = i.challenge(now, freed.iter().copied());
                }
            }
            self.flush_leader();
        }
    }

    fn flush_robot(&mut self, agent: AgentId) {
        loop {
            let Some(m) = self.robots.get_mut(agent.0 as usize).and_then(|r| r.machine.as_mut()) else {
                return;
            };
            if let Some(msg) = m.poll_transmit() {
                self.send(agent, msg);
                continue;
            }
            let Some(e) = m.poll_event() else { return };
            if let (ParticipantEvent::Awarded { conversation, .. }, Some(w)) = (&e, self.work) {
                let (lo, hi) = w.duration;
                let took = Duration(self.draw(lo.0, hi.0));
                let action = if self.unit() < w.renege {
                    let part = Duration(self.draw(0, took.0));
                    (part, Action::Renege { agent, conversation: *conversation, needs: w.needs })
                } else {
                    (took, Action::Complete { agent, conversation: *conversation })
                };
                self.schedule(self.now + action.0, action.1);
            }
            self.trace.push(Trace::Participant { at: self.now, agent, event: e });
        }
    }

    fn link(&self, from: AgentId, to: AgentId) -> LinkConfig {
        self.links.get(&(from, to)).copied().unwrap_or(self.default_link)
    }

    fn cut(&self, from: AgentId, to: AgentId) -> bool {
        self.partitions.iter().any(|(a, b, p)| {
            self.now >= p.from
                && self.now < p.until
                && ((a.contains(&from) && b.contains(&to)) || (b.contains(&from) && a.contains(&to)))
        })
    }

    fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn draw(&mut self, lo: u64, hi: u64) -> u64 {
        if hi <= lo { lo } else { lo + self.rng.next_u64() % (hi - lo + 1) }
    }

    fn send(&mut self, from: AgentId, msg: Message) {
        let mut lost = Vec::new();
        for &to in msg.receivers.as_slice() {
            self.counts.0 += 1;
            let link = self.link(from, to);
            if self.cut(from, to) || self.unit() < link.loss {
                self.counts.1 += 1;
                lost.push(to);
                continue;
            }
            let copies = if self.unit() < link.duplicate { 2 } else { 1 };
            for _ in 0..copies {
                let delay = self.draw(link.latency.0.0, link.latency.1.0);
                self.schedule(self.now + Duration(delay), Action::Deliver { to, msg: msg.clone() });
            }
        }
        self.trace.push(Trace::Sent { at: self.now, msg, lost });
    }

    fn apply(&mut self, action: Action) {
        let now = self.now;
        match action {
            Action::Deliver { to, msg } => {
                if to == self.leader {
                    self.delivered.push((to, msg.clone()));
                    self.trace.push(Trace::Delivered { at: now, to, msg: msg.clone() });
                    if let Some(i) = self.initiators.get_mut(&msg.conversation.task) {
                        i.handle_message(now, &msg);
                    }
                    self.flush_leader();
                } else if let Some(m) = self.robots.get_mut(to.0 as usize).and_then(|r| r.machine.as_mut()) {
                    m.handle_message(now, &msg);
                    self.delivered.push((to, msg.clone()));
                    self.trace.push(Trace::Delivered { at: now, to, msg });
                    self.flush_robot(to);
                }
            }
            Action::Complete { agent, conversation } => {
                if let Some(m) = self.robots.get_mut(agent.0 as usize).and_then(|r| r.machine.as_mut()) {
                    let _ = m.complete(now, conversation, crate::message::Report::Done);
                    self.flush_robot(agent);
                }
            }
            Action::Renege { agent, conversation, needs } => {
                if let Some(m) = self.robots.get_mut(agent.0 as usize).and_then(|r| r.machine.as_mut()) {
                    let _ = m.renege(now, conversation, needs, "cannot go on");
                    self.flush_robot(agent);
                }
            }
            Action::Withdraw { agent, conversation } => {
                if let Some(m) = self.robots.get_mut(agent.0 as usize).and_then(|r| r.machine.as_mut()) {
                    let _ = m.cancel(now, conversation);
                    self.flush_robot(agent);
                }
            }
            Action::CancelTask(task) => {
                if let Some(i) = self.initiators.get_mut(&task) {
                    let _ = i.cancel(now);
                }
                self.flush_leader();
            }
            Action::StartTask(task) => {
                if let Some(i) = self.initiators.get_mut(&task) {
                    i.start(now);
                }
                self.flush_leader();
            }
            Action::Crash(agent) => {
                if let Some(r) = self.robots.get_mut(agent.0 as usize) {
                    if r.machine.take().is_some() {
                        self.trace.push(Trace::Crashed { at: now, agent });
                    }
                }
            }
            Action::Restart(agent) => {
                if let Some(r) = self.robots.get_mut(agent.0 as usize) {
                    if r.machine.is_none() {
                        // A new life: its message ids cannot be taken for the old one's.
                        r.config.incarnation += 1;
                        r.machine = Some(Participant::new(agent, r.bidder.clone(), r.config));
                        self.trace.push(Trace::Restarted { at: now, agent });
                    }
                }
            }
        }
    }

    fn check(&mut self) {
        let now = self.now;
        let mut holders: BTreeMap<TaskId, Vec<AgentId>> = BTreeMap::new();
        for r in &self.robots {
            let Some(m) = r.machine.as_ref() else { continue };
            let held: Vec<TaskId> = m.contracts(now).map(|(c, _)| c.task).collect();
            if held.len() > r.config.capacity {
                self.violations.push(format!("{now}: {} holds {} tasks", m.id(), held.len()));
            }
            for t in held {
                holders.entry(t).or_default().push(m.id());
            }
        }
        for (t, who) in holders {
            if who.len() > 1 {
                self.violations.push(format!("{now}: {t} has contractors {who:?}"));
            }
        }
        for (t, i) in &self.initiators {
            match (self.ended.get(t), i.outcome()) {
                (Some(before), Some(o)) if before != o => {
                    self.violations.push(format!("{now}: {t} changed its outcome from {before:?} to {o:?}"));
                }
                (Some(_), None) => self.violations.push(format!("{now}: {t} lost its outcome")),
                (None, Some(o)) => {
                    self.ended.insert(*t, o.clone());
                }
                _ => {}
            }
        }
    }
}

/// Drives a small scenario (one leader, two tasks, three robots, a 2 s auction window; the
/// first two bytes pick the progress deadline, the award grace, the report interval, the
/// number of rounds and one of four bid tables) by a string of operations, two bytes each: an
/// operation code and its argument. Messages are held in flight until an operation delivers, drops or
/// duplicates one; time moves only when an operation says so. Checks after every operation
/// that no task has two contractors, no robot holds two tasks and no ended task changes its
/// outcome, and at the end, once every message is delivered and time has run on, that every
/// task has ended. Returns the first violation.
pub fn run_ops(ops: &[u8]) -> Result<(), String> {
    use crate::bid::TableBidder;
    use crate::message::Report;
    const LEADER: AgentId = AgentId(100);
    // The first two bytes, if any, pick the timings, the rounds and the bids.
    let (setup, variant, ops) = match ops {
        [a, b, rest @ ..] => (*a, *b, rest),
        _ => (0, 0, ops),
    };
    let config = InitiatorConfig {
        bid_window: Duration(2000),
        progress_timeout: Some(Duration([6000, 2000, 3000, 9000][(setup & 3) as usize])),
        max_rounds: 1 + u32::from(variant & 3),
        hold_award: false,
    };
    let pconfig = ParticipantConfig {
        capacity: 1,
        award_grace: Duration([1000, 0, 300, 4000][((setup >> 2) & 3) as usize]),
        progress_interval: Duration([2000, 700, 1500, 5000][((setup >> 4) & 3) as usize]),
        incarnation: 0,
        // Every other setup, contractors yield to a challenger that bids a fifth more.
        yield_margin: (setup & 0x40 != 0).then_some(120),
    };
    let table = match (variant >> 2) & 3 {
        0 => [vec![0.9, 0.4], vec![0.9, 0.0], vec![0.5, 0.7]],
        1 => [vec![0.5, 0.5], vec![0.5, 0.5], vec![0.5, 0.5]],
        2 => [vec![0.0, 0.0], vec![0.0, 0.2], vec![0.3, 0.0]],
        _ => [vec![1.0, 1.0], vec![0.1, 0.9], vec![0.9, 0.1]],
    };
    let mut robots: Vec<Option<Participant<TableBidder>>> = table
        .iter()
        .enumerate()
        .map(|(k, b)| Some(Participant::new(AgentId(k as u32), TableBidder { bids: b.clone() }, pconfig)))
        .collect();
    let mut lives = [0u32; 3];
    let agents: Vec<AgentId> = (0..3).map(AgentId).collect();
    let mut inits: Vec<Initiator> = (0..2)
        .map(|t| Initiator::new(LEADER, TaskSpec::new(TaskId(t), "t"), agents.iter().copied(), config))
        .collect();
    let mut now = Instant::ZERO;
    let mut flight: Vec<(AgentId, Message)> = Vec::new();
    let mut all_sent: Vec<(AgentId, Message)> = Vec::new();
    let mut ended: Vec<Option<Outcome>> = vec![None, None];
    let mut awards: Vec<(AgentId, crate::message::ConversationId)> = Vec::new();

    fn drain(
        inits: &mut [Initiator],
        robots: &mut [Option<Participant<TableBidder>>],
        flight: &mut Vec<(AgentId, Message)>,
        all_sent: &mut Vec<(AgentId, Message)>,
        awards: &mut Vec<(AgentId, crate::message::ConversationId)>,
    ) {
        for i in inits.iter_mut() {
            while let Some(m) = i.poll_transmit() {
                for &to in m.receivers.as_slice() {
                    flight.push((to, m.clone()));
                    all_sent.push((to, m.clone()));
                }
            }
            while i.poll_event().is_some() {}
        }
        for p in robots.iter_mut().flatten() {
            while let Some(m) = p.poll_transmit() {
                for &to in m.receivers.as_slice() {
                    flight.push((to, m.clone()));
                    all_sent.push((to, m.clone()));
                }
            }
            while let Some(e) = p.poll_event() {
                if let ParticipantEvent::Awarded { conversation, .. } = e {
                    awards.push((p.id(), conversation));
                }
            }
        }
    }

    let deliver = |inits: &mut [Initiator],
                   robots: &mut [Option<Participant<TableBidder>>],
                   now: Instant,
                   to: AgentId,
                   m: &Message| {
        if to == LEADER {
            if let Some(i) = inits.get_mut(m.conversation.task.0 as usize) {
                i.handle_message(now, m);
            }
        } else if let Some(Some(p)) = robots.get_mut(to.0 as usize) {
            p.handle_message(now, m);
        }
    };

    let check = |inits: &[Initiator],
                 robots: &[Option<Participant<TableBidder>>],
                 ended: &mut Vec<Option<Outcome>>,
                 now: Instant|
     -> Result<(), String> {
        for t in 0..2u32 {
            let holders = robots
                .iter()
                .flatten()
                .filter(|p| p.contracts(now).any(|(c, _)| c.task == TaskId(t)))
                .count();
            if holders > 1 {
                return Err(format!("{now}: task {t} has {holders} contractors"));
            }
        }
        for p in robots.iter().flatten() {
            if p.contracts(now).count() > 1 {
                return Err(format!("{now}: {} holds two tasks", p.id()));
            }
        }
        for (k, i) in inits.iter().enumerate() {
            match (&ended[k], i.outcome()) {
                (Some(a), Some(b)) if a != b => return Err(format!("task {k} changed its outcome")),
                (Some(_), None) => return Err(format!("task {k} lost its outcome")),
                (None, Some(b)) => ended[k] = Some(b.clone()),
                _ => {}
            }
        }
        Ok(())
    };

    for i in &mut inits {
        i.start(now);
    }
    drain(&mut inits, &mut robots, &mut flight, &mut all_sent, &mut awards);
    for pair in ops.chunks(2) {
        let (op, arg) = (pair[0], pair.get(1).copied().unwrap_or(0));
        let pick = |len: usize| (arg as usize) % len.max(1);
        match op % 10 {
            0..=2 if !flight.is_empty() => {
                let (to, m) = flight.remove(pick(flight.len()));
                deliver(&mut inits, &mut robots, now, to, &m);
            }
            3 if !flight.is_empty() => {
                flight.remove(pick(flight.len()));
            }
            4 if !flight.is_empty() => {
                let k = pick(flight.len());
                let copy = flight[k].clone();
                flight.push(copy);
            }
            5 => {
                now = now + Duration(u64::from(arg) * 50);
                for i in &mut inits {
                    if i.poll_timeout().is_some_and(|t| t <= now) {
                        i.handle_timeout(now);
                    }
                }
                for p in robots.iter_mut().flatten() {
                    if p.poll_timeout().is_some_and(|t| t <= now) {
                        p.handle_timeout(now);
                    }
                }
            }
            6 => {
                let k = pick(3);
                robots[k] = match robots[k].take() {
                    Some(_) => None,
                    None => {
                        lives[k] += 1;
                        let config = ParticipantConfig { incarnation: lives[k], ..pconfig };
                        Some(Participant::new(
                            AgentId(k as u32),
                            TableBidder { bids: table[k].clone() },
                            config,
                        ))
                    }
                };
            }
            7 | 8 if !awards.is_empty() => {
                let (agent, conv) = awards[pick(awards.len())];
                if let Some(Some(p)) = robots.get_mut(agent.0 as usize) {
                    let _ = if op % 10 == 7 {
                        p.complete(now, conv, Report::Done)
                    } else {
                        p.renege(now, conv, Requirements::default(), "fuzz")
                    };
                }
            }
            9 => {
                if arg % 4 == 0 {
                    let _ = inits[pick(2)].cancel(now);
                } else if arg % 8 == 5 {
                    // (A code that the inputs kept as regressions do not use: they replay as
                    // they did before challenges existed.)
                    let _ = inits[(arg as usize / 8) % 2].challenge(now, agents.iter().copied());
                } else if !awards.is_empty() {
                    let (agent, conv) = awards[pick(awards.len())];
                    if let Some(Some(p)) = robots.get_mut(agent.0 as usize) {
                        let _ = p.cancel(now, conv);
                    }
                }
            }
            _ => {}
        }
        drain(&mut inits, &mut robots, &mut flight, &mut all_sent, &mut awards);
        check(&inits, &robots, &mut ended, now)?;
    }
    // Let it run out: deliver everything in order, let time pass, complete what is held.
    for _ in 0..200 {
        while !flight.is_empty() {
            let (to, m) = flight.remove(0);
            deliver(&mut inits, &mut robots, now, to, &m);
            drain(&mut inits, &mut robots, &mut flight, &mut all_sent, &mut awards);
            check(&inits, &robots, &mut ended, now)?;
        }
        if inits.iter().all(Initiator::is_ended) {
            break;
        }
        for (agent, conv) in awards.clone() {
            if let Some(Some(p)) = robots.get_mut(agent.0 as usize) {
                let _ = p.complete(now, conv, Report::Done);
            }
        }
        drain(&mut inits, &mut robots, &mut flight, &mut all_sent, &mut awards);
        if !flight.is_empty() {
            continue;
        }
        let next = inits
            .iter()
            .filter_map(Initiator::poll_timeout)
            .chain(robots.iter().flatten().filter_map(|p| p.poll_timeout()))
            .min();
        let Some(t) = next else { break };
        now = now.max(t);
        for i in &mut inits {
            if i.poll_timeout().is_some_and(|x| x <= now) {
                i.handle_timeout(now);
            }
        }
        for p in robots.iter_mut().flatten() {
            if p.poll_timeout().is_some_and(|x| x <= now) {
                p.handle_timeout(now);
            }
        }
        drain(&mut inits, &mut robots, &mut flight, &mut all_sent, &mut awards);
        check(&inits, &robots, &mut ended, now)?;
    }
    if let Some(k) = inits.iter().position(|i| !i.is_ended()) {
        return Err(format!("task {k} never ended"));
    }
    // Everything ever sent, once more, late: no outcome may change.
    now = now + Duration(100_000);
    for (to, m) in all_sent.clone() {
        deliver(&mut inits, &mut robots, now, to, &m);
        let mut sink = Vec::new();
        drain(&mut inits, &mut robots, &mut sink, &mut Vec::new(), &mut awards);
        check(&inits, &robots, &mut ended, now)?;
    }
    Ok(())
}
