//! One robot's process (`armada agent`, and `armada lead` for the leader): its FSA on
//! armada-runtime, its Contract Net role on the network.
//!
//! Each frame on its perception key is one tick: the executor perceives what the frame gives
//! (keeping what its FSA's interest asks for), takes the messages due, and commands; the
//! process publishes the messages the tick sent (Contract Net messages to their receivers'
//! inboxes, or to `cfp` when they go to several robots; notices to `notice`), then its report
//! on its command key, then its telemetry.
//!
//! Which messages are due: a lockstep world's frame lists them (the world runs its radio
//! model on references, so a message it says is delivered is waited for, up to
//! `deliver_timeout`, and one it does not list is not handed over); a frame without that list
//! (a robot's own drivers) hands over every message that has arrived.
//!
//! What it takes: frames from the world (or its own drivers, `ID@drivers`); a bidder takes
//! Contract Net messages only from the plan's leader, the leader only from the team's robots;
//! every Contract Net message must name its envelope's sender as its sender. The rest is
//! dropped and logged. The leader watches its contractors' liveliness: one whose process
//! leaves the network is taken to have reneged, and its task is auctioned again. Every robot
//! watches the leader's: when it goes, the first live robot of the plan's successors leads
//! (the same rule in every process, `CnpSetup::leader_after`), its executor takes over the
//! leader's FSA and the others hand it their contracts and take messages from it from then on.

use crate::bus::{Bus, Incoming, Received};
use crate::config::NetConfig;
use crate::error::NetError;
use crate::log::{DropKind, Log};
use crate::mission::{MissionSpec, WORLD};
use crate::wire::{Frame, Kind, Phase, Ref, Report, SentCnp, Status, Telemetry, Uplink};
use armada_cnp::{
    AgentId, Body as CnpBody, ConversationId, FailureContent, Message, Receivers, Report as CnpReport,
    Requirements, codec,
};
use armada_runtime::world::{Mailbox, Notice};
use armada_runtime::{CnpSetup, Executor, cnp_role};
use armada_sim::remote::ViewBody;
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

/// How a robot process runs.
#[derive(Debug, Clone)]
pub struct AgentOptions {
    /// The robot's id in the plan: a robot that runs an FSA.
    pub robot: String,
    /// The run's seed (the world's must be the same).
    pub seed: u64,
    /// How long a frame waits for a message its world says is delivered.
    pub deliver_timeout: Duration,
    /// How long the process waits for a world that left before the mission was over.
    pub world_grace: Duration,
    /// Stop when standard input ends (a child of `armada run`).
    pub exit_with_stdin: bool,
}

impl AgentOptions {
    /// The defaults for robot `robot`: seed 1, a 2 s delivery wait, 10 s of grace.
    pub fn new(robot: &str) -> AgentOptions {
        AgentOptions {
            robot: robot.to_string(),
            seed: 1,
            deliver_timeout: Duration::from_secs(2),
            world_grace: Duration::from_secs(10),
            exit_with_stdin: false,
        }
    }
}

/// How a robot process ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AgentEnd {
    /// The world said the mission is over (with its summary).
    Over(String),
    /// A signal (or the end of standard input) stopped it.
    Stopped(String),
    /// The world left and did not come back.
    WorldGone,
}

/// How much a message may lag before its buffer slot is freed (a message the world's radio
/// model dropped is never asked for).
const KEEP: Duration = Duration::from_secs(30);
/// How often readiness is repeated until the first frame.
const READY_EVERY: Duration = Duration::from_millis(500);

/// Runs robot `opts.robot` of `spec` until the mission is over or it is stopped.
pub fn run_agent(
    spec: &MissionSpec,
    opts: &AgentOptions,
    net: &NetConfig,
    log: Log,
) -> Result<AgentEnd, NetError> {
    let robots = spec.robots();
    if !robots.contains(&opts.robot) {
        let known = robots.join(", ");
        return Err(NetError::Robot(format!(
            "robot \"{}\": expected a robot of the plan that runs an FSA ({known}), found \"{}\"",
            opts.robot, opts.robot
        )));
    }
    let mut bus = Bus::open(net, &opts.robot, log)?;
    let mut senders = spec.known();
    senders.push(WORLD.into());
    senders.push(format!("{}@drivers", opts.robot));
    bus.allow_senders(senders);
    let incarnation = ((bus.life() / 100_000_000) % u64::from(u32::MAX)) as u32;
    let exec = armada_sim::remote::executor(
        &spec.mission,
        &spec.team,
        spec.lesion,
        opts.seed,
        &opts.robot,
        incarnation,
    )
    .map_err(|e| NetError::Robot(e.to_string()))?;
    let setup = spec.setup();
    let me_agent = setup.as_ref().and_then(|s| s.agents.get(&opts.robot).copied());
    let leader = spec.leader();
    let is_leader = leader.as_deref() == Some(opts.robot.as_str());
    let keys = bus.keys().clone();
    bus.subscribe(&keys.perception(&opts.robot))?;
    bus.subscribe(&keys.inbox(&opts.robot))?;
    bus.subscribe(&keys.cfp())?;
    bus.subscribe(&keys.notice())?;
    bus.subscribe(&keys.status())?;
    bus.watch_alive()?;
    bus.announce()?;
    bus.stop_on_signals()?;
    if opts.exit_with_stdin {
        bus.stop_on_stdin_eof();
    }
    let role = if is_leader { "the leader" } else { "a robot" };
    bus.log().info(&format!(
        "{role} of mission {} on the network (messages {}), waiting for the world",
        net.mission,
        if bus.authenticated() {
            "authenticated with the mission key"
        } else {
            "NOT authenticated: no mission key"
        }
    ));
    let mut agent = Agent {
        opts,
        digest: spec.digest(),
        robots,
        bus,
        exec,
        setup,
        me_agent,
        leader,
        is_leader,
        cnp: BTreeMap::new(),
        notices: BTreeMap::new(),
        arrivals: Vec::new(),
        pending: None,
        last: None,
        injected: Vec::new(),
        held: BTreeMap::new(),
        alive: BTreeSet::new(),
        gone: Vec::new(),
        lost_news: Vec::new(),
        world_gone_since: None,
        framed: false,
        ready_at: None,
        end: None,
        last_gc: Instant::now(),
    };
    let end = agent.run();
    let Agent { bus, .. } = agent;
    bus.close();
    end
}

/// A message that has arrived and waits to be handed to the FSA.
struct Arrived<M> {
    /// When it arrived (a message older than [`KEEP`] is dropped).
    at: Instant,
    message: M,
}

impl<M> Arrived<M> {
    fn now(message: M) -> Arrived<M> {
        Arrived { at: Instant::now(), message }
    }
}

/// A frame waiting for the messages its world says are delivered.
struct Pending {
    frame: Frame,
    /// When it came: it waits at most `deliver_timeout` from then.
    since: Instant,
}

/// The last frame answered and the answer, sent again if the frame comes again.
struct Answered {
    step: u64,
    /// The encoded [`Uplink::Tick`].
    answer: Vec<u8>,
}

struct Agent<'o> {
    opts: &'o AgentOptions,
    digest: String,
    robots: Vec<String>,
    bus: Bus,
    exec: Executor,
    setup: Option<CnpSetup>,
    me_agent: Option<AgentId>,
    leader: Option<String>,
    is_leader: bool,
    /// Contract Net messages and notices arrived and not yet handed over.
    cnp: BTreeMap<Ref, Arrived<Message>>,
    notices: BTreeMap<Ref, Arrived<Notice>>,
    /// The order they arrived in (for frames without a lockstep list).
    arrivals: Vec<(Kind, Ref)>,
    pending: Option<Pending>,
    last: Option<Answered>,
    /// Messages the leader tells itself (a contractor that left is taken to have reneged).
    injected: Vec<Message>,
    /// The leader's contracts, by contractor.
    held: BTreeMap<String, BTreeSet<ConversationId>>,
    alive: BTreeSet<String>,
    /// The robots of the plan whose processes left the network, sorted: the leader failover's
    /// rule reads them.
    gone: Vec<String>,
    /// Those not yet told to the executor (its next tick's [`Mailbox::lost`]).
    lost_news: Vec<String>,
    world_gone_since: Option<Instant>,
    framed: bool,
    ready_at: Option<Instant>,
    end: Option<AgentEnd>,
    last_gc: Instant,
}

/// Who this robot is in the plan's Contract Net, for [`screen_cnp`].
struct Me<'a> {
    /// The plan's Contract Net; none when its mission has none.
    setup: Option<&'a CnpSetup>,
    /// This robot's agent id in it.
    agent: Option<AgentId>,
    /// The leader's robot id.
    leader: Option<&'a str>,
    /// Whether this robot is the leader (it takes messages from every robot of the plan).
    is_leader: bool,
}

/// What becomes of a Contract Net message that came from robot `from`.
#[derive(Debug)]
enum Screened {
    /// Taken, to hand to the FSA.
    Take(Message),
    /// Sound, but addressed to other robots (a call for proposals on `cfp` this robot is not
    /// called in): passed over without a word.
    NotForMe,
    /// Dropped, and why (for the log).
    Drop(String),
}

/// The checks a Contract Net message passes before an agent takes it, in order: this robot
/// takes part in a Contract Net; the payload decodes; its envelope's sender is a robot of the
/// plan's Contract Net and the message names that robot's agent as its sender; it is
/// addressed to this robot; and a bidder takes it only from the plan's leader.
fn screen_cnp(me: &Me<'_>, from: &str, payload: &[u8]) -> Screened {
    let (Some(setup), Some(my_agent)) = (me.setup, me.agent) else {
        return Screened::Drop("this robot takes no part in a Contract Net".into());
    };
    let m = match codec::decode(payload) {
        Ok(m) => m,
        Err(e) => return Screened::Drop(format!("not a Contract Net message: {e}")),
    };
    let Some(&agent) = setup.agents.get(from) else {
        return Screened::Drop("not a robot of the plan's Contract Net".into());
    };
    if m.sender != agent {
        let named = setup.robot_of(m.sender).unwrap_or("no robot");
        return Screened::Drop(format!(
            "its {} names {} ({named}) as its sender, not {from}",
            m.performative(),
            m.sender
        ));
    }
    if !m.receivers.contains(my_agent) {
        return Screened::NotForMe;
    }
    if !me.is_leader && me.leader != Some(from) {
        let leader = me.leader.unwrap_or("none");
        return Screened::Drop(format!(
            "a bidder takes Contract Net messages only from the plan's leader (\"{leader}\"), and this {} is not from it",
            m.performative()
        ));
    }
    Screened::Take(m)
}

impl Agent<'_> {
    fn run(&mut self) -> Result<AgentEnd, NetError> {
        loop {
            let mut deadline = Instant::now() + Duration::from_millis(250);
            if let Some(p) = &self.pending {
                deadline = deadline.min(p.since + self.opts.deliver_timeout);
            }
            match self.bus.next(deadline) {
                Some(Incoming::Message(r)) => self.on_message(r)?,
                Some(Incoming::Alive { id, up }) => self.on_alive(id, up),
                Some(Incoming::Stop(why)) => return Ok(AgentEnd::Stopped(why)),
                None => {}
            }
            if let Some(end) = self.end.take() {
                return Ok(end);
            }
            self.try_tick()?;
            self.maybe_ready()?;
            if self.world_gone_since.is_some_and(|t| t.elapsed() >= self.opts.world_grace) {
                return Ok(AgentEnd::WorldGone);
            }
            if self.last_gc.elapsed() >= Duration::from_secs(5) {
                self.last_gc = Instant::now();
                self.cnp.retain(|_, a| a.at.elapsed() < KEEP);
                self.notices.retain(|_, a| a.at.elapsed() < KEEP);
                let (cnp, notices) = (&self.cnp, &self.notices);
                self.arrivals.retain(|(k, r)| match k {
                    Kind::Cnp => cnp.contains_key(r),
                    _ => notices.contains_key(r),
                });
            }
        }
    }

    fn check_run(&self, seed: u64, digest: &str) -> Result<(), NetError> {
        if seed != self.opts.seed || digest != self.digest {
            return Err(NetError::Mismatch(format!(
                "the world runs seed {seed} on mission digest {digest}; this process was started with seed {} on digest {}: start every process of a mission on the same plan, --seed and --lesion",
                self.opts.seed, self.digest
            )));
        }
        Ok(())
    }

    fn on_message(&mut self, r: Received) -> Result<(), NetError> {
        let keys = self.bus.keys().clone();
        let me = self.opts.robot.as_str();
        let from = r.env.sender.clone();
        let at = Ref { from: from.clone(), life: r.env.life, seq: r.env.seq };
        match r.env.kind {
            Kind::Frame if r.key == keys.perception(me) => {
                if from != WORLD && from != format!("{me}@drivers") {
                    self.drop_msg(&r.key, &from, "frames come from the world or this robot's drivers");
                    return Ok(());
                }
                let frame: Frame = match serde_json::from_slice(&r.env.payload) {
                    Ok(f) => f,
                    Err(e) => {
                        self.drop_msg(&r.key, &from, &format!("not a frame: {e}"));
                        return Ok(());
                    }
                };
                if let Some(l) = &frame.lockstep {
                    self.check_run(l.seed, &l.digest)?;
                }
                self.framed = true;
                match &self.last {
                    Some(last) if frame.step == last.step => {
                        // The world did not get the answer: send it again.
                        let answer = last.answer.clone();
                        self.bus.publish(&keys.command(me), Kind::Uplink, answer)?;
                    }
                    Some(last) if frame.step < last.step => {}
                    _ => {
                        if self.pending.as_ref().is_none_or(|p| frame.step > p.frame.step) {
                            self.pending = Some(Pending { frame, since: Instant::now() });
                        }
                    }
                }
            }
            Kind::Cnp if r.key == keys.inbox(me) || r.key == keys.cfp() => self.on_cnp(&r, at),
            Kind::Notice if r.key == keys.notice() => {
                match serde_json::from_slice::<Notice>(&r.env.payload) {
                    Ok(n) => {
                        self.notices.insert(at.clone(), Arrived::now(n));
                        self.arrivals.push((Kind::Notice, at));
                    }
                    Err(e) => self.drop_msg(&r.key, &from, &format!("not a notice: {e}")),
                }
            }
            Kind::Status if r.key == keys.status() && from == WORLD => {
                match serde_json::from_slice::<Status>(&r.env.payload) {
                    Ok(s) => {
                        self.check_run(s.seed, &s.digest)?;
                        if s.phase == Phase::Over {
                            self.end = Some(AgentEnd::Over(s.summary));
                        }
                    }
                    Err(e) => self.drop_msg(&r.key, &from, &format!("not a status: {e}")),
                }
            }
            _ => self.drop_msg(&r.key, &from, "not a message this key carries from that sender"),
        }
        Ok(())
    }

    fn drop_msg(&self, key: &str, from: &str, why: &str) {
        self.bus.log().dropped(DropKind::NotTaken, from, || {
            format!("dropped a message on {key} from \"{from}\": {why}")
        });
    }

    fn on_cnp(&mut self, r: &Received, at: Ref) {
        let from = r.env.sender.as_str();
        let me = Me {
            setup: self.setup.as_ref(),
            agent: self.me_agent,
            leader: self.leader.as_deref(),
            is_leader: self.is_leader,
        };
        let m = match screen_cnp(&me, from, &r.env.payload) {
            Screened::Take(m) => m,
            Screened::NotForMe => return,
            Screened::Drop(why) => {
                self.drop_msg(&r.key, from, &why);
                return;
            }
        };
        if self.is_leader {
            let ends = matches!(
                &m.body,
                CnpBody::Inform(CnpReport::Done | CnpReport::Result(_))
                    | CnpBody::Failure(_)
                    | CnpBody::Cancel
            );
            if ends {
                if let Some(h) = self.held.get_mut(from) {
                    h.remove(&m.conversation);
                }
            }
        }
        self.cnp.insert(at.clone(), Arrived::now(m));
        self.arrivals.push((Kind::Cnp, at));
    }

    fn on_alive(&mut self, id: String, up: bool) {
        if id == WORLD {
            self.world_gone_since = if up { None } else { Some(Instant::now()) };
            if !up {
                self.bus.log().warn("the world left the network");
            }
        }
        if up {
            self.alive.insert(id);
            return;
        }
        self.alive.remove(&id);
        self.fail_over(&id);
        if !self.is_leader {
            return;
        }
        let (Some(setup), Some(me)) = (&self.setup, self.me_agent) else { return };
        let Some(&agent) = setup.agents.get(&id) else { return };
        for conversation in self.held.remove(&id).unwrap_or_default() {
            self.bus.log().warn(&format!(
                "{id} left the network holding task {}: taken to have reneged, the task is auctioned again",
                conversation.task.0
            ));
            self.injected.push(Message {
                sender: agent,
                receivers: Receivers::One(me),
                conversation,
                reply_with: None,
                in_reply_to: None,
                reply_by: None,
                body: CnpBody::Failure(Box::new(FailureContent::Renege {
                    needs: Requirements::default(),
                    reason: "its process left the network".into(),
                    target: None,
                })),
            });
        }
    }

    /// A robot of the plan left the network: its executor is told at its next tick, and if it
    /// led, who leads now (this robot, perhaps) is worked out by the rule every process uses.
    fn fail_over(&mut self, id: &str) {
        let Some(setup) = &self.setup else { return };
        if !setup.agents.contains_key(id) || self.gone.iter().any(|g| g == id) {
            return;
        }
        self.gone.push(id.to_string());
        self.gone.sort();
        self.lost_news.push(id.to_string());
        let next = setup.leader_after(&self.gone).map(String::from);
        if next == self.leader {
            return;
        }
        let was = self.leader.clone().unwrap_or_default();
        self.leader = next.clone();
        self.is_leader = next.as_deref() == Some(self.opts.robot.as_str());
        let now = match &next {
            Some(n) if self.is_leader => format!("this robot ({n}) takes over as the leader"),
            Some(n) => format!("{n} takes over as the leader"),
            None => "no successor is left to lead".to_string(),
        };
        self.bus.log().warn(&format!("the leader {was} left the network: {now}"));
    }

    fn maybe_ready(&mut self) -> Result<(), NetError> {
        if self.framed || self.ready_at.is_some_and(|t| t.elapsed() < READY_EVERY) {
            return Ok(());
        }
        let everyone = self.alive.contains(WORLD)
            && self.robots.iter().all(|r| *r == self.opts.robot || self.alive.contains(r));
        if !everyone {
            return Ok(());
        }
        self.ready_at = Some(Instant::now());
        let up = Uplink::Ready { seed: self.opts.seed, digest: self.digest.clone() };
        let payload = serde_json::to_vec(&up).map_err(|e| NetError::Internal(e.to_string()))?;
        let key = self.bus.keys().command(&self.opts.robot);
        self.bus.publish(&key, Kind::Uplink, payload)?;
        Ok(())
    }

    fn try_tick(&mut self) -> Result<(), NetError> {
        let Some(Pending { frame, since }) = &self.pending else { return Ok(()) };
        if let Some(l) = &frame.lockstep {
            let missing: Vec<&Ref> = l
                .notices
                .iter()
                .filter(|r| !self.notices.contains_key(*r))
                .chain(l.cnp.iter().filter(|r| !self.cnp.contains_key(*r)))
                .collect();
            if !missing.is_empty() {
                if since.elapsed() < self.opts.deliver_timeout {
                    return Ok(());
                }
                let list: Vec<String> = missing.iter().map(|r| format!("{} #{}", r.from, r.seq)).collect();
                self.bus.log().warn(&format!(
                    "step {}: {} message(s) the world delivered never arrived ({}): taken as lost",
                    frame.step,
                    missing.len(),
                    list.join(", ")
                ));
            }
        }
        let Some(Pending { frame, .. }) = self.pending.take() else { return Ok(()) };
        self.tick(frame)
    }

    fn tick(&mut self, frame: Frame) -> Result<(), NetError> {
        let (notices, mut cnp_in): (Vec<Notice>, Vec<Message>) = match &frame.lockstep {
            Some(l) => (
                l.notices.iter().filter_map(|r| self.notices.remove(r).map(|a| a.message)).collect(),
                l.cnp.iter().filter_map(|r| self.cnp.remove(r).map(|a| a.message)).collect(),
            ),
            None => {
                let mut n = Vec::new();
                let mut c = Vec::new();
                for (kind, r) in std::mem::take(&mut self.arrivals) {
                    match kind {
                        Kind::Cnp => c.extend(self.cnp.remove(&r).map(|a| a.message)),
                        _ => n.extend(self.notices.remove(&r).map(|a| a.message)),
                    }
                }
                (n, c)
            }
        };
        cnp_in.append(&mut self.injected);
        let lost = std::mem::take(&mut self.lost_news);
        let mut radio = Mailbox { inbox: notices, cnp_inbox: cnp_in, lost, ..Mailbox::default() };
        let Frame { step, t, perception, .. } = frame;
        let mut body = ViewBody::new(perception);
        let events = self.exec.tick(t, &mut body, &mut radio);
        let keys = self.bus.keys().clone();
        let mut report = Report {
            step,
            command: std::mem::take(&mut body.command),
            events,
            notices: Vec::new(),
            cnp: Vec::new(),
            state: self.exec.state_path(),
            contracts: self.exec.cnp_role().map(|r| r.contracts(cnp_role::instant(t))).unwrap_or_default(),
            finished: self.exec.is_finished(),
        };
        for n in radio.outbox {
            let payload = serde_json::to_vec(&n).map_err(|e| NetError::Internal(e.to_string()))?;
            report.notices.push(self.bus.publish(&keys.notice(), Kind::Notice, payload)?);
        }
        for m in radio.cnp_outbox {
            let receivers: Vec<AgentId> = m.receivers.as_slice().to_vec();
            let key = match receivers.as_slice() {
                [one] => match self.setup.as_ref().and_then(|s| s.robot_of(*one)) {
                    Some(robot) => {
                        if self.is_leader {
                            let robot = robot.to_string();
                            match &m.body {
                                CnpBody::AcceptProposal(_) => {
                                    self.held.entry(robot).or_default().insert(m.conversation);
                                }
                                CnpBody::Cancel | CnpBody::RejectProposal(_) => {
                                    if let Some(h) = self.held.get_mut(&robot) {
                                        h.remove(&m.conversation);
                                    }
                                }
                                _ => {}
                            }
                        }
                        keys.inbox(robot)
                    }
                    None => {
                        self.bus
                            .log()
                            .warn(&format!("not sent: {m}: agent {} is no robot of the plan", one.0));
                        continue;
                    }
                },
                _ => keys.cfp(),
            };
            let stamp = self.bus.publish(&key, Kind::Cnp, codec::encode(&m))?;
            report.cnp.push(SentCnp { stamp, receivers: receivers.iter().map(|a| a.0).collect() });
        }
        let answer = serde_json::to_vec(&Uplink::Tick(report.clone()))
            .map_err(|e| NetError::Internal(e.to_string()))?;
        self.bus.publish(&keys.command(&self.opts.robot), Kind::Uplink, answer.clone())?;
        self.last = Some(Answered { step, answer });
        let p = &body.perception;
        let telemetry = Telemetry {
            t,
            position: [p.position.x, p.position.y],
            heading: p.heading,
            fuel: p.fuel,
            state: report.state,
            contracts: report.contracts,
        };
        let payload = serde_json::to_vec(&telemetry).map_err(|e| NetError::Internal(e.to_string()))?;
        self.bus.publish(&keys.telemetry(&self.opts.robot), Kind::Telemetry, payload)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use armada_cnp::TaskId;

    fn cancel(sender: AgentId, to: AgentId) -> Vec<u8> {
        codec::encode(&Message {
            sender,
            receivers: Receivers::One(to),
            conversation: ConversationId { initiator: sender, task: TaskId(1), round: 0 },
            reply_with: None,
            in_reply_to: None,
            reply_by: None,
            body: CnpBody::Cancel,
        })
    }

    /// Screens as `robot` of the interception plan (leader c2) a message from `from`.
    fn screened(robot: &str, from: &str, payload: &[u8]) -> Screened {
        let spec = crate::mission::tests::intercept();
        let setup = spec.setup().unwrap();
        let me = Me {
            setup: Some(&setup),
            agent: setup.agents.get(robot).copied(),
            leader: Some("c2"),
            is_leader: robot == "c2",
        };
        screen_cnp(&me, from, payload)
    }

    fn agent(robot: &str) -> AgentId {
        crate::mission::tests::intercept().setup().unwrap().agents[robot]
    }

    fn dropped(s: Screened) -> String {
        match s {
            Screened::Drop(why) => why,
            other => panic!("taken: {other:?}"),
        }
    }

    #[test]
    fn a_bidder_takes_its_leaders_messages_and_the_leader_its_bidders() {
        assert!(matches!(screened("usv1", "c2", &cancel(agent("c2"), agent("usv1"))), Screened::Take(_)));
        assert!(matches!(screened("c2", "usv2", &cancel(agent("usv2"), agent("c2"))), Screened::Take(_)));
    }

    #[test]
    fn a_bidder_drops_a_teammates_message_naming_the_leader() {
        let why = dropped(screened("usv1", "usv2", &cancel(agent("usv2"), agent("usv1"))));
        assert_eq!(
            why,
            "a bidder takes Contract Net messages only from the plan's leader (\"c2\"), and this cancel is not from it"
        );
    }

    #[test]
    fn a_message_whose_sender_is_not_its_envelopes_is_dropped() {
        let why = dropped(screened("usv1", "usv2", &cancel(agent("c2"), agent("usv1"))));
        assert_eq!(why, format!("its cancel names {} (c2) as its sender, not usv2", agent("c2")));
    }

    #[test]
    fn strangers_garbage_and_other_robots_messages_are_not_taken() {
        let to_me = cancel(agent("c2"), agent("usv1"));
        assert_eq!(dropped(screened("usv1", "stranger", &to_me)), "not a robot of the plan's Contract Net");
        assert!(dropped(screened("usv1", "c2", b"not cnp")).starts_with("not a Contract Net message: "));
        assert!(matches!(screened("usv3", "c2", &to_me), Screened::NotForMe), "addressed to usv1");
        let outside = Me { setup: None, agent: None, leader: None, is_leader: false };
        assert_eq!(dropped(screen_cnp(&outside, "c2", &to_me)), "this robot takes no part in a Contract Net");
    }
}
