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

use crate::bid::{Bidder, RobotProfile, TableBidder};
use crate::id::{AgentId, TaskId};
use crate::initiator::{Initiator, InitiatorConfig, InitiatorEvent, Outcome};
use crate::message::{ConversationId, Message, Report};
use crate::participant::{Participant, ParticipantConfig, ParticipantEvent};
use crate::task::{Requirements, TaskSpec};
use crate::time::{Duration, Instant};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

/// A range of durations the harness draws from, uniformly, both ends included (`least` equal
/// to `most` gives that duration every time; `most` below `least` gives `least`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DurationRange {
    /// The shortest duration drawn.
    pub least: Duration,
    /// The longest duration drawn.
    pub most: Duration,
}

impl DurationRange {
    /// From `least` to `most`.
    pub fn new(least: Duration, most: Duration) -> DurationRange {
        DurationRange { least, most }
    }
}

/// How one direction of a link between two agents behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkConfig {
    /// The delay of a message; each copy of each message draws its own, so messages reorder.
    pub latency: DurationRange,
    /// The probability that a message is lost.
    pub loss: f64,
    /// The probability that a message arrives twice (the copy with its own delay).
    pub duplicate: f64,
}

impl Default for LinkConfig {
    /// 10 to 50 ms, no loss, no duplicates.
    fn default() -> Self {
        LinkConfig { latency: DurationRange::new(Duration(10), Duration(50)), loss: 0.0, duplicate: 0.0 }
    }
}

/// How contractors behave when the harness drives them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkModel {
    /// The time a task takes, drawn for each award.
    pub duration: DurationRange,
    /// The probability that a contractor reneges partway instead of completing.
    pub renege: f64,
    /// What a reneging contractor says a robot needs to continue.
    pub needs: Requirements,
}

impl Default for WorkModel {
    /// 1 to 5 s of work, no reneging.
    fn default() -> Self {
        WorkModel {
            duration: DurationRange::new(Duration(1000), Duration(5000)),
            renege: 0.0,
            needs: Requirements::default(),
        }
    }
}

/// Something the harness does at a set time ([`Sim::schedule`]). Robots are named by their
/// [`AgentId`], the order [`Sim::add_robot`] added them in; an action on a crashed robot, or on
/// a conversation it no longer holds, does nothing.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// A message arrives at an agent (the leader or a robot), which handles it at once.
    Deliver {
        /// The leader's id or a robot's; a crashed robot drops the message.
        to: AgentId,
        /// As it was sent: the harness never alters a message in flight.
        msg: Message,
    },
    /// A contractor reports its task done (inform done).
    Complete {
        /// The robot holding the contract.
        agent: AgentId,
        /// The contract's conversation, as its award event named it.
        conversation: ConversationId,
    },
    /// A contractor reneges (failure, with what a successor needs).
    Renege {
        /// The robot holding the contract.
        agent: AgentId,
        /// The contract's conversation, as its award event named it.
        conversation: ConversationId,
        /// The constraints it says a robot needs to continue; the re-auction is tightened by them.
        needs: Requirements,
    },
    /// A robot cancels its bid or contract.
    Withdraw {
        /// The bidder or contractor.
        agent: AgentId,
        /// The bid's or contract's conversation.
        conversation: ConversationId,
    },
    /// The initiator of a task cancels it.
    CancelTask(TaskId),
    /// A task's initiator sends its first CFP.
    StartTask(TaskId),
    /// A participant crashes: its state is gone and messages to it are dropped.
    Crash(AgentId),
    /// A crashed participant restarts, fresh, in its next incarnation.
    Restart(AgentId),
}

/// One thing that happened, for tests to read, in the order it happened. Every `at` is the
/// harness's virtual time then; robots are named by their [`AgentId`].
#[derive(Debug, Clone, PartialEq)]
pub enum Trace {
    /// A message was sent; `lost` receivers will not get it.
    Sent {
        /// When it was sent.
        at: Instant,
        /// As sent, with all its receivers.
        msg: Message,
        /// The receivers it was lost to (by loss, partition or a crashed receiver).
        lost: Vec<AgentId>,
    },
    /// A message reached an agent (a copy of a duplicated one is traced again).
    Delivered {
        /// When it arrived.
        at: Instant,
        /// The agent that handled it.
        to: AgentId,
        /// As it arrived.
        msg: Message,
    },
    /// An initiator's event.
    Initiator {
        /// When the initiator gave it.
        at: Instant,
        /// The task whose initiator it is.
        task: TaskId,
        /// As the initiator gave it.
        event: InitiatorEvent,
    },
    /// A participant's event.
    Participant {
        /// When the participant gave it.
        at: Instant,
        /// The robot whose participant it is.
        agent: AgentId,
        /// As the participant gave it.
        event: ParticipantEvent,
    },
    /// A participant crashed (traced only if it was running).
    Crashed {
        /// When it crashed.
        at: Instant,
        /// The robot that crashed.
        agent: AgentId,
    },
    /// A crashed participant restarted (traced only if it was crashed).
    Restarted {
        /// When it restarted.
        at: Instant,
        /// The robot that restarted.
        agent: AgentId,
    },
}

struct Robot<B: Bidder> {
    machine: Option<Participant<B>>,
    bidder: B,
    config: ParticipantConfig,
}

/// Every link between two sides is cut from `from` until (not including) `until`.
#[derive(Debug, Clone)]
struct Partition {
    side_a: BTreeSet<AgentId>,
    side_b: BTreeSet<AgentId>,
    from: Instant,
    until: Instant,
}

impl Partition {
    /// Whether it cuts the link from `from` to `to` at `now` (a partition cuts both ways).
    fn cuts(&self, now: Instant, from: AgentId, to: AgentId) -> bool {
        let (a, b) = (&self.side_a, &self.side_b);
        now >= self.from
            && now < self.until
            && ((a.contains(&from) && b.contains(&to)) || (b.contains(&from) && a.contains(&to)))
    }
}

/// How many messages the harness has sent, counting one per receiver, and lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MessageCounts {
    /// Messages sent, one per receiver (a CFP to three robots counts three).
    pub sent: u64,
    /// Of those, the ones lost: to the link's loss, a partition or a crashed receiver.
    pub lost: u64,
}

/// The multi-party harness: one leader initiating every task, robots added one by one, and
/// the links, partitions and actions between them, run in virtual time from one seed. See the
/// module doc for the order things happen in at an instant and the invariants checked.
pub struct Sim<B: Bidder + Clone = RobotProfile> {
    now: Instant,
    rng: ChaCha8Rng,
    leader: AgentId,
    default_link: LinkConfig,
    links: BTreeMap<(AgentId, AgentId), LinkConfig>,
    partitions: Vec<Partition>,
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
    pub counts: MessageCounts,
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
            counts: MessageCounts::default(),
            challenge_when_free: false,
        }
    }

    /// The virtual time: it starts at [`Instant::ZERO`] and moves only as [`Sim::step`] and
    /// [`Sim::run_until`] reach the next thing due.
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
        self.partitions.push(Partition {
            side_a: a.iter().copied().collect(),
            side_b: b.iter().copied().collect(),
            from,
            until,
        });
    }

    /// Does `action` at `at`.
    pub fn schedule(&mut self, at: Instant, action: Action) {
        self.seq += 1;
        self.queue.push(Reverse((at, self.seq)));
        self.actions.insert(self.seq, action);
    }

    /// The initiator of a task added with [`Sim::add_task`] (none for a task never added).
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
                let took = self.draw_in(w.duration);
                // A reneging contractor gives up partway through the time it would have taken.
                if self.unit() < w.renege {
                    let part = Duration(self.draw(0, took.0));
                    let action = Action::Renege { agent, conversation: *conversation, needs: w.needs };
                    self.schedule(self.now + part, action);
                } else {
                    self.schedule(self.now + took, Action::Complete { agent, conversation: *conversation });
                }
            }
            self.trace.push(Trace::Participant { at: self.now, agent, event: e });
        }
    }

    fn link(&self, from: AgentId, to: AgentId) -> LinkConfig {
        self.links.get(&(from, to)).copied().unwrap_or(self.default_link)
    }

    fn cut(&self, from: AgentId, to: AgentId) -> bool {
        self.partitions.iter().any(|p| p.cuts(self.now, from, to))
    }

    fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn draw(&mut self, lo: u64, hi: u64) -> u64 {
        if hi <= lo { lo } else { lo + self.rng.next_u64() % (hi - lo + 1) }
    }

    fn draw_in(&mut self, range: DurationRange) -> Duration {
        Duration(self.draw(range.least.0, range.most.0))
    }

    fn send(&mut self, from: AgentId, msg: Message) {
        let mut lost = Vec::new();
        for &to in msg.receivers.as_slice() {
            self.counts.sent += 1;
            let link = self.link(from, to);
            if self.cut(from, to) || self.unit() < link.loss {
                self.counts.lost += 1;
                lost.push(to);
                continue;
            }
            let copies = if self.unit() < link.duplicate { 2 } else { 1 };
            for _ in 0..copies {
                let delay = self.draw_in(link.latency);
                self.schedule(self.now + delay, Action::Deliver { to, msg: msg.clone() });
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
                    let _ = m.complete(now, conversation, Report::Done);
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
pub fn run_ops(ops: &[u8]) -> Result<(), OpsViolation> {
    // The first two bytes, if any, pick the timings, the rounds and the bids.
    let (setup, variant, ops) = match ops {
        [a, b, rest @ ..] => (*a, *b, rest),
        _ => (0, 0, ops),
    };
    let mut run = OpsRun::new(setup, variant);
    run.start();
    for pair in ops.chunks(2) {
        run.apply(pair[0], pair.get(1).copied().unwrap_or(0));
        run.drain();
        run.check()?;
    }
    run.run_out()?;
    if let Some(task) = run.inits.iter().position(|i| !i.is_ended()) {
        return Err(OpsViolation::NeverEnded { task });
    }
    run.replay_late()
}

/// The first invariant a [`run_ops`] scenario broke. Its two tasks are 0 and 1 (ids and
/// indices alike), its robots agents 0 to 2; `at` is the virtual time the check saw it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OpsViolation {
    /// More than one robot held a contract for a task at once.
    #[error("{at}: {task} has {holders} contractors")]
    SharedTask {
        /// When the check saw it.
        at: Instant,
        /// The task held twice over.
        task: TaskId,
        /// How many robots held it (two or more).
        holders: usize,
    },
    /// A robot of capacity one held two contracts at once.
    #[error("{at}: {agent} holds two tasks")]
    TwoTasks {
        /// When the check saw it.
        at: Instant,
        /// The robot over its capacity.
        agent: AgentId,
    },
    /// An ended task's outcome became another.
    #[error("task {task} changed its outcome")]
    OutcomeChanged {
        /// The task, 0 or 1.
        task: usize,
    },
    /// An ended task's initiator no longer gave an outcome.
    #[error("task {task} lost its outcome")]
    OutcomeLost {
        /// The task, 0 or 1.
        task: usize,
    },
    /// A task had not ended once every message was delivered and time had run on.
    #[error("task {task} never ended")]
    NeverEnded {
        /// The task, 0 or 1.
        task: usize,
    },
}

/// The leader's id in [`run_ops`]'s scenario (the robots are agents 0 to 2).
const OPS_LEADER: AgentId = AgentId(100);

/// [`run_ops`]'s scenario as it runs: the machines, the messages in flight, and what the
/// checks remember.
struct OpsRun {
    now: Instant,
    inits: Vec<Initiator>,
    /// Each robot's participant; none while it is crashed.
    robots: Vec<Option<Participant<TableBidder>>>,
    /// Each robot's bids, one per task, for its restarts.
    table: [Vec<f64>; 3],
    /// How many times each robot has restarted (its incarnation).
    lives: [u32; 3],
    pconfig: ParticipantConfig,
    agents: Vec<AgentId>,
    /// Messages sent and not yet delivered or dropped, each with its receiver.
    flight: Vec<(AgentId, Message)>,
    /// Every message ever sent, with its receiver, for the late replay.
    all_sent: Vec<(AgentId, Message)>,
    /// Each task's outcome once it ended.
    ended: Vec<Option<Outcome>>,
    /// Every award a robot took, in order.
    awards: Vec<(AgentId, ConversationId)>,
}

impl OpsRun {
    /// The scenario `setup` and `variant` pick: the timings, the rounds and the bid table.
    fn new(setup: u8, variant: u8) -> OpsRun {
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
        let robots = table
            .iter()
            .enumerate()
            .map(|(k, b)| Some(Participant::new(AgentId(k as u32), TableBidder { bids: b.clone() }, pconfig)))
            .collect();
        let agents: Vec<AgentId> = (0..3).map(AgentId).collect();
        let inits = (0..2)
            .map(|t| {
                Initiator::new(OPS_LEADER, TaskSpec::new(TaskId(t), "t"), agents.iter().copied(), config)
            })
            .collect();
        OpsRun {
            now: Instant::ZERO,
            inits,
            robots,
            table,
            lives: [0; 3],
            pconfig,
            agents,
            flight: Vec::new(),
            all_sent: Vec::new(),
            ended: vec![None, None],
            awards: Vec::new(),
        }
    }

    /// Every initiator sends its first CFP.
    fn start(&mut self) {
        for i in &mut self.inits {
            i.start(self.now);
        }
        self.drain();
    }

    /// What every machine sent, each with its receiver, recording the awards robots took
    /// (initiators' events are read and dropped).
    fn collect(&mut self) -> Vec<(AgentId, Message)> {
        let mut sent = Vec::new();
        for i in self.inits.iter_mut() {
            while let Some(m) = i.poll_transmit() {
                sent.extend(m.receivers.as_slice().iter().map(|&to| (to, m.clone())));
            }
            while i.poll_event().is_some() {}
        }
        for p in self.robots.iter_mut().flatten() {
            while let Some(m) = p.poll_transmit() {
                sent.extend(m.receivers.as_slice().iter().map(|&to| (to, m.clone())));
            }
            while let Some(e) = p.poll_event() {
                if let ParticipantEvent::Awarded { conversation, .. } = e {
                    self.awards.push((p.id(), conversation));
                }
            }
        }
        sent
    }

    /// Puts what the machines sent in flight (and in the record of all sent).
    fn drain(&mut self) {
        let sent = self.collect();
        self.all_sent.extend(sent.iter().cloned());
        self.flight.extend(sent);
    }

    /// Hands a message to its receiver, unless that is a crashed robot or a task that is not.
    fn deliver(&mut self, to: AgentId, m: &Message) {
        if to == OPS_LEADER {
            if let Some(i) = self.inits.get_mut(m.conversation.task.0 as usize) {
                i.handle_message(self.now, m);
            }
        } else if let Some(Some(p)) = self.robots.get_mut(to.0 as usize) {
            p.handle_message(self.now, m);
        }
    }

    /// Fires every machine's timer that is due.
    fn fire_due_timers(&mut self) {
        let now = self.now;
        for i in &mut self.inits {
            if i.poll_timeout().is_some_and(|t| t <= now) {
                i.handle_timeout(now);
            }
        }
        for p in self.robots.iter_mut().flatten() {
            if p.poll_timeout().is_some_and(|t| t <= now) {
                p.handle_timeout(now);
            }
        }
    }

    /// Does one operation: `op % 10` picks it, `arg` picks what it acts on.
    fn apply(&mut self, op: u8, arg: u8) {
        let pick = |len: usize| (arg as usize) % len.max(1);
        let now = self.now;
        match op % 10 {
            0..=2 if !self.flight.is_empty() => {
                let (to, m) = self.flight.remove(pick(self.flight.len()));
                self.deliver(to, &m);
            }
            3 if !self.flight.is_empty() => {
                self.flight.remove(pick(self.flight.len()));
            }
            4 if !self.flight.is_empty() => {
                let k = pick(self.flight.len());
                let copy = self.flight[k].clone();
                self.flight.push(copy);
            }
            5 => {
                self.now = now + Duration(u64::from(arg) * 50);
                self.fire_due_timers();
            }
            6 => self.crash_or_restart(pick(3)),
            7 | 8 if !self.awards.is_empty() => {
                let (agent, conv) = self.awards[pick(self.awards.len())];
                if let Some(Some(p)) = self.robots.get_mut(agent.0 as usize) {
                    let _ = if op % 10 == 7 {
                        p.complete(now, conv, Report::Done)
                    } else {
                        p.renege(now, conv, Requirements::default(), "fuzz")
                    };
                }
            }
            9 => {
                if arg % 4 == 0 {
                    let _ = self.inits[pick(2)].cancel(now);
                } else if arg % 8 == 5 {
                    // (A code that the inputs kept as regressions do not use: they replay as
                    // they did before challenges existed.)
                    let _ = self.inits[(arg as usize / 8) % 2].challenge(now, self.agents.iter().copied());
                } else if !self.awards.is_empty() {
                    let (agent, conv) = self.awards[pick(self.awards.len())];
                    if let Some(Some(p)) = self.robots.get_mut(agent.0 as usize) {
                        let _ = p.cancel(now, conv);
                    }
                }
            }
            _ => {}
        }
    }

    /// Crashes robot `k` if it runs; restarts it, in a new life, if it is crashed.
    fn crash_or_restart(&mut self, k: usize) {
        self.robots[k] = match self.robots[k].take() {
            Some(_) => None,
            None => {
                self.lives[k] += 1;
                let config = ParticipantConfig { incarnation: self.lives[k], ..self.pconfig };
                Some(Participant::new(AgentId(k as u32), TableBidder { bids: self.table[k].clone() }, config))
            }
        };
    }

    /// No task has two contractors, no robot two tasks, no ended task a new outcome.
    fn check(&mut self) -> Result<(), OpsViolation> {
        let now = self.now;
        for t in 0..2u32 {
            let task = TaskId(t);
            let holders = self
                .robots
                .iter()
                .flatten()
                .filter(|p| p.contracts(now).any(|(c, _)| c.task == task))
                .count();
            if holders > 1 {
                return Err(OpsViolation::SharedTask { at: now, task, holders });
            }
        }
        for p in self.robots.iter().flatten() {
            if p.contracts(now).count() > 1 {
                return Err(OpsViolation::TwoTasks { at: now, agent: p.id() });
            }
        }
        for (task, i) in self.inits.iter().enumerate() {
            match (&self.ended[task], i.outcome()) {
                (Some(a), Some(b)) if a != b => return Err(OpsViolation::OutcomeChanged { task }),
                (Some(_), None) => return Err(OpsViolation::OutcomeLost { task }),
                (None, Some(b)) => self.ended[task] = Some(b.clone()),
                _ => {}
            }
        }
        Ok(())
    }

    /// Lets the scenario run out: delivers everything in order, completes what is held and
    /// lets time pass, until every task has ended or nothing is left to happen.
    fn run_out(&mut self) -> Result<(), OpsViolation> {
        for _ in 0..200 {
            while !self.flight.is_empty() {
                let (to, m) = self.flight.remove(0);
                self.deliver(to, &m);
                self.drain();
                self.check()?;
            }
            if self.inits.iter().all(Initiator::is_ended) {
                break;
            }
            for (agent, conv) in self.awards.clone() {
                if let Some(Some(p)) = self.robots.get_mut(agent.0 as usize) {
                    let _ = p.complete(self.now, conv, Report::Done);
                }
            }
            self.drain();
            if !self.flight.is_empty() {
                continue;
            }
            let next = self
                .inits
                .iter()
                .filter_map(Initiator::poll_timeout)
                .chain(self.robots.iter().flatten().filter_map(|p| p.poll_timeout()))
                .min();
            let Some(t) = next else { break };
            self.now = self.now.max(t);
            self.fire_due_timers();
            self.drain();
            self.check()?;
        }
        Ok(())
    }

    /// Delivers everything ever sent once more, late (what the machines answer is dropped):
    /// no outcome may change.
    fn replay_late(&mut self) -> Result<(), OpsViolation> {
        self.now = self.now + Duration(100_000);
        for (to, m) in self.all_sent.clone() {
            self.deliver(to, &m);
            self.collect();
            self.check()?;
        }
        Ok(())
    }
}
