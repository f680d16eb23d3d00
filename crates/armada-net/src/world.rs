//! The world process (`armada world`): armada-sim's world as the robots' environment on the
//! network. Its robots are remote: each step it publishes every running robot's frame (its
//! perception, and the messages the radio model delivers to it now, by reference), waits for
//! every live robot's report or the step's deadline, and steps: it applies the commands,
//! runs the radio model on the messages the robots sent, keeps the clock, and records the
//! trace and the metrics.
//!
//! The clock is a lockstep: the world publishes step t and steps once every live robot has
//! answered. So a run over the network where no message is lost is the run `armada
//! simulate` gives, step for step. A robot that does not answer by the deadline stands still
//! that step; one whose process leaves the network (its liveliness token goes) is lost until
//! a process for it comes back, when it rejoins where it stopped.

use crate::bus::{Bus, Incoming};
use crate::config::NetConfig;
use crate::error::NetError;
use crate::log::{DropKind, Log};
use crate::mission::{MissionSpec, WORLD};
use crate::wire::{Frame, Kind, Lockstep, Phase, Ref, Status, Uplink};
use armada_cnp::AgentId;
use armada_runtime::{CnpEvent, Event};
use armada_sim::Metrics;
use armada_sim::remote::{MessageRef, Remote, RemoteTick, RemoteView, SentCnp, Tag};
use armada_sim::scenario::Scenario;
use armada_sim::world::{TraceRecord, World};
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

/// How the world runs.
#[derive(Debug, Clone)]
pub struct WorldOptions {
    /// The run's seed: every robot process must be started with the same.
    pub seed: u64,
    /// Whether the trace has every robot's pose at every step.
    pub poses: bool,
    /// How long a step waits for a live robot's answer.
    pub step_timeout: Duration,
    /// How long the world waits for every robot's process before it starts without the
    /// missing ones (they are lost until they join).
    pub start_timeout: Duration,
    /// Mission seconds per wall-clock second, if the run is paced (else as fast as the robots
    /// answer).
    pub pace: Option<f64>,
    /// Stop when standard input ends (a child of `armada run`).
    pub exit_with_stdin: bool,
}

impl Default for WorldOptions {
    /// Seed 1, no poses, 5 s per step, 60 s to start, unpaced.
    fn default() -> Self {
        WorldOptions {
            seed: 1,
            poses: false,
            step_timeout: Duration::from_secs(5),
            start_timeout: Duration::from_secs(60),
            pace: None,
            exit_with_stdin: false,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone)]
pub struct WorldEnd {
    /// Its metrics, as `simulate` reports them.
    pub metrics: Metrics,
    /// Its trace, with robots' poses only when [`WorldOptions::poses`] was set.
    pub trace: Vec<TraceRecord>,
    /// Why it was stopped before the end, if it was.
    pub stopped: Option<String>,
}

/// Runs a scenario with its robots on the network.
pub fn run_world(
    scenario: Scenario,
    opts: &WorldOptions,
    net: &NetConfig,
    log: Log,
) -> Result<WorldEnd, NetError> {
    let spec = MissionSpec::new(scenario.mission.clone(), scenario.team.clone(), scenario.lesion)?;
    let digest = spec.digest();
    let mut world = World::new(scenario, opts.seed).map_err(|e| NetError::Robot(e.to_string()))?;
    let robots = world.make_remote();
    let mut bus = Bus::open(net, WORLD, log)?;
    bus.allow_senders(spec.known());
    let keys = bus.keys().clone();
    bus.subscribe(&keys.commands())?;
    bus.watch_alive()?;
    bus.announce()?;
    bus.stop_on_signals()?;
    if opts.exit_with_stdin {
        bus.stop_on_stdin_eof();
    }
    bus.log().info(&format!(
        "mission {} ({}), seed {}: waiting for {} robot process(es): {}",
        net.mission,
        if bus.authenticated() { "authenticated" } else { "NOT authenticated: no mission key" },
        opts.seed,
        robots.len(),
        robots.join(", ")
    ));
    let agents: BTreeMap<u32, String> =
        spec.setup().map(|s| s.agents.iter().map(|(r, a)| (a.0, r.clone())).collect()).unwrap_or_default();
    let mut ex = Exchanger {
        bus,
        opts,
        digest,
        robots: robots.clone(),
        alive: BTreeSet::new(),
        ready: BTreeSet::new(),
        changes: Vec::new(),
        stop: None,
        step: 0,
        agents,
    };
    let mut trace = Vec::new();
    // Waiting for every robot's process.
    let start = Instant::now();
    let mut status_at = None::<Instant>;
    while ex.stop.is_none() && !robots.iter().all(|r| ex.ready.contains(r)) {
        if start.elapsed() >= opts.start_timeout {
            let missing: Vec<&String> = robots.iter().filter(|r| !ex.ready.contains(*r)).collect();
            ex.bus.log().warn(&format!(
                "starting without {} robot process(es) after {:.0} s: {}",
                missing.len(),
                opts.start_timeout.as_secs_f64(),
                missing.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
            ));
            break;
        }
        if status_at.is_none_or(|t| t.elapsed() >= Duration::from_millis(500)) {
            status_at = Some(Instant::now());
            ex.status(Phase::Waiting, 0.0, "waiting for the robot processes")?;
        }
        ex.poll(Instant::now() + Duration::from_millis(100));
    }
    for r in &robots {
        if !ex.alive.contains(r) {
            world.set_absent(r, "its process never joined", &mut trace);
        } else if !ex.ready.contains(r) {
            world.set_absent(r, "its process was not ready (another seed or mission)", &mut trace);
        }
    }
    ex.changes.clear();
    if ex.stop.is_none() {
        if robots.iter().all(|r| ex.ready.contains(r)) {
            ex.bus.log().info("every robot process is ready: stepping");
        } else {
            ex.bus.log().warn("stepping without the robots above: they are lost until their processes join");
        }
    }
    ex.status(Phase::Running, 0.0, "running")?;
    let wall0 = Instant::now();
    let mut status_at = Instant::now();
    while ex.stop.is_none() && !world.is_over() {
        world.step_remote(&mut trace, opts.poses, &mut ex);
        ex.apply_changes(&mut world, &mut trace);
        if let Some(pace) = opts.pace.filter(|p| *p > 0.0) {
            let target = wall0 + Duration::from_secs_f64(world.time / pace);
            while ex.stop.is_none() && Instant::now() < target {
                ex.poll(target);
            }
            ex.apply_changes(&mut world, &mut trace);
        }
        if status_at.elapsed() >= Duration::from_secs(1) {
            status_at = Instant::now();
            ex.status(Phase::Running, world.time, "running")?;
        }
    }
    let metrics = world.finish();
    let verdict = if metrics.success { "success" } else { "failure" };
    let summary = match &ex.stop {
        Some(why) => format!("{why} at {:.1} s", metrics.time),
        None => format!(
            "{verdict} after {:.1} s: {} of {} tasks done",
            metrics.time, metrics.tasks_done, metrics.tasks_total
        ),
    };
    ex.bus.log().info(&format!("over: {summary}"));
    ex.status(Phase::Over, metrics.time, &summary)?;
    // Give the robot processes a moment to hear it and leave.
    let until = Instant::now() + Duration::from_secs(3);
    while Instant::now() < until && robots.iter().any(|r| ex.alive.contains(r)) {
        ex.poll(until);
    }
    let stopped = ex.stop.take();
    ex.bus.close();
    Ok(WorldEnd { metrics, trace, stopped })
}

/// A robot process's liveliness token appeared (`up`) or went.
struct AliveChange {
    robot: String,
    up: bool,
}

/// A robot's answer to the current step.
struct Answer {
    robot: String,
    report: Box<crate::wire::Report>,
}

/// A step's frame for one robot, encoded once and sent again until it answers.
struct EncodedFrame {
    robot: String,
    bytes: Vec<u8>,
}

struct Exchanger<'o> {
    bus: Bus,
    opts: &'o WorldOptions,
    digest: String,
    robots: Vec<String>,
    alive: BTreeSet<String>,
    ready: BTreeSet<String>,
    /// Liveliness changes not yet applied to the world, in order.
    changes: Vec<AliveChange>,
    stop: Option<String>,
    step: u64,
    agents: BTreeMap<u32, String>,
}

impl Exchanger<'_> {
    fn status(&mut self, phase: Phase, t: f64, summary: &str) -> Result<(), NetError> {
        let s = Status {
            phase,
            seed: self.opts.seed,
            digest: self.digest.clone(),
            t,
            summary: summary.to_string(),
        };
        let payload = serde_json::to_vec(&s).map_err(|e| NetError::Internal(e.to_string()))?;
        let key = self.bus.keys().status();
        self.bus.publish(&key, Kind::Status, payload)?;
        Ok(())
    }

    /// Handles what arrives by `deadline` other than a step's answers: liveliness,
    /// readiness, stops. Returns an answer to the current step, if one came.
    fn poll(&mut self, deadline: Instant) -> Option<Answer> {
        match self.bus.next(deadline)? {
            Incoming::Stop(why) => {
                self.bus.log().warn(&why);
                self.stop = Some(why);
                None
            }
            Incoming::Alive { id, up } => {
                if self.robots.contains(&id) {
                    if up {
                        self.alive.insert(id.clone());
                    } else {
                        self.alive.remove(&id);
                        self.ready.remove(&id);
                    }
                    self.changes.push(AliveChange { robot: id, up });
                }
                None
            }
            Incoming::Message(r) => {
                let keys = self.bus.keys();
                let robot = keys.robot_of(&r.key, "command")?.to_string();
                if r.env.kind != Kind::Uplink || r.env.sender != robot {
                    self.bus.log().dropped(DropKind::NotTaken, &r.env.sender, || {
                        format!(
                            "dropped a message on {} from \"{}\": only robot {robot} answers on its command key",
                            r.key, r.env.sender
                        )
                    });
                    return None;
                }
                match serde_json::from_slice::<Uplink>(&r.env.payload) {
                    Ok(Uplink::Ready { seed, digest }) => {
                        if seed != self.opts.seed || digest != self.digest {
                            self.bus.log().warn(&format!(
                                "{robot}'s process runs seed {seed} on mission digest {digest}, this world seed {} on {}: it is not taken",
                                self.opts.seed, self.digest
                            ));
                        } else if self.ready.insert(robot.clone()) {
                            self.bus.log().info(&format!("{robot} is ready"));
                        }
                        None
                    }
                    Ok(Uplink::Tick(report)) => Some(Answer { robot, report: Box::new(report) }),
                    Err(e) => {
                        self.bus.log().dropped(DropKind::NotTaken, &robot, || {
                            format!("dropped a message on {} from \"{robot}\": {e}", r.key)
                        });
                        None
                    }
                }
            }
        }
    }

    fn apply_changes(&mut self, world: &mut World, trace: &mut Vec<TraceRecord>) {
        for AliveChange { robot: id, up } in std::mem::take(&mut self.changes) {
            if up {
                if world.rejoin(&id, trace) {
                    self.bus.log().info(&format!("{id} rejoined at {:.1} s", world.time));
                }
            } else if world.set_absent(&id, "its process left the network", trace) {
                self.bus
                    .log()
                    .warn(&format!("{id} left the network at {:.1} s: lost until it rejoins", world.time));
            }
        }
    }

    fn frame(&self, v: &RemoteView, now: f64) -> Result<Vec<u8>, NetError> {
        let refs = |tags: &[Tag]| -> Vec<Ref> {
            tags.iter()
                .map(|t| Ref { from: t.from.to_string(), life: t.message.life, seq: t.message.seq })
                .collect()
        };
        let frame = Frame {
            step: self.step,
            t: now,
            perception: v.perception.clone(),
            lockstep: Some(Lockstep {
                seed: self.opts.seed,
                digest: self.digest.clone(),
                notices: refs(&v.notices),
                cnp: refs(&v.cnp),
            }),
        };
        serde_json::to_vec(&frame).map_err(|e| NetError::Internal(e.to_string()))
    }

    fn log_events(&self, now: f64, robot: &str, events: &[Event]) {
        for e in events {
            let Event::Cnp(c) = e else { continue };
            if let Some(line) = auction_line(robot, c) {
                self.bus.log().info(&format!("t={now:.1} s: {line}"));
            }
        }
    }

    fn publish_frames(&mut self, frames: &[EncodedFrame], only: &BTreeSet<String>) {
        for EncodedFrame { robot: id, bytes } in frames {
            if !only.contains(id) {
                continue;
            }
            let key = self.bus.keys().perception(id);
            if let Err(e) = self.bus.publish(&key, Kind::Frame, bytes.clone()) {
                self.bus.log().warn(&format!("frame for {id} not sent: {e}"));
            }
        }
    }
}

/// The world's log line for a Contract Net event of `robot`'s: an auction's start, award,
/// reallocation and end; none for the rest (bids, wins), which would drown them.
fn auction_line(robot: &str, event: &CnpEvent) -> Option<String> {
    let at =
        |at: &Option<[f64; 2]>| at.map(|p| format!(" at ({:.0}, {:.0})", p[0], p[1])).unwrap_or_default();
    Some(match event {
        CnpEvent::Injected { task, name, at: place } => {
            format!("{robot} put task {task} ({name}{}) up for auction", at(place))
        }
        CnpEvent::Awarded { task, round, robot: to, bid } => {
            format!("task {task} awarded to {to} (round {round}, bid {bid:.3})")
        }
        CnpEvent::Reallocated { task, round, after, at: place } => {
            format!("task {task} auctioned again (round {round}){}: {after}", at(place))
        }
        CnpEvent::Ended { task, name, done: true, detail } => {
            format!("task {task} ({name}) done by {detail}")
        }
        CnpEvent::Ended { task, name, done: false, detail } => {
            format!("task {task} ({name}) failed: {detail}")
        }
        CnpEvent::TookOver { after } => format!("{robot} took over as the leader after {after} was lost"),
        CnpEvent::Adopted { task, name, robot: Some(holder) } => {
            format!("{robot} took over task {task} ({name}), which {holder} goes on with")
        }
        CnpEvent::Adopted { task, name, robot: None } => {
            format!("{robot} auctions again task {task} ({name}), which it held")
        }
        _ => return None,
    })
}

impl Remote for Exchanger<'_> {
    fn exchange(&mut self, now: f64, views: Vec<RemoteView>) -> Vec<RemoteTick> {
        self.step += 1;
        let step = self.step;
        let mut frames = Vec::with_capacity(views.len());
        for v in &views {
            match self.frame(v, now) {
                Ok(bytes) => frames.push(EncodedFrame { robot: v.id.to_string(), bytes }),
                Err(e) => self.bus.log().warn(&format!("frame for {} not made: {e}", v.id)),
            }
        }
        let index: BTreeMap<String, usize> =
            views.iter().enumerate().map(|(i, v)| (v.id.to_string(), i)).collect();
        let mut waiting: BTreeSet<String> =
            views.iter().map(|v| v.id.to_string()).filter(|id| self.alive.contains(id)).collect();
        let all: BTreeSet<String> = waiting.clone();
        self.publish_frames(&frames, &all);
        let mut ticks = vec![RemoteTick::default(); views.len()];
        let deadline = Instant::now() + self.opts.step_timeout;
        let mut resend = Instant::now() + Duration::from_millis(200);
        while !waiting.is_empty() && self.stop.is_none() {
            let now_wall = Instant::now();
            if now_wall >= deadline {
                let late: Vec<&str> = waiting.iter().map(|s| s.as_str()).collect();
                self.bus.log().warn(&format!(
                    "step {step} (t={now:.1} s): no answer from {} within {:.1} s: standing still this step",
                    late.join(", "),
                    self.opts.step_timeout.as_secs_f64()
                ));
                break;
            }
            if now_wall >= resend {
                resend = now_wall + Duration::from_millis(200);
                let again = waiting.clone();
                self.publish_frames(&frames, &again);
            }
            let Some(Answer { robot, report }) = self.poll(deadline.min(resend)) else {
                // Robots that left need no answer.
                let alive = &self.alive;
                waiting.retain(|r| alive.contains(r));
                continue;
            };
            if report.step != step || !waiting.contains(&robot) {
                continue;
            }
            waiting.remove(&robot);
            let Some(&i) = index.get(&robot) else { continue };
            let r = *report;
            self.log_events(now, &robot, &r.events);
            let agents = &self.agents;
            ticks[i] = RemoteTick {
                command: r.command,
                events: r.events,
                notices: r.notices.iter().map(|s| MessageRef { life: s.life, seq: s.seq }).collect(),
                cnp: r
                    .cnp
                    .iter()
                    .map(|sent| {
                        let to =
                            sent.receivers.iter().filter(|a| agents.contains_key(a)).map(|&a| AgentId(a));
                        SentCnp {
                            message: MessageRef { life: sent.stamp.life, seq: sent.stamp.seq },
                            receivers: to.collect(),
                        }
                    })
                    .collect(),
                state: r.state,
                contracts: r.contracts,
                finished: r.finished,
                answered: true,
            };
        }
        ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_log_follows_each_auction_from_injection_to_its_end() {
        let line = |e: CnpEvent| auction_line("c2", &e);
        assert_eq!(
            line(CnpEvent::Injected { task: 1, name: "InterceptTask".into(), at: Some([120.4, 80.6]) })
                .unwrap(),
            "c2 put task 1 (InterceptTask at (120, 81)) up for auction"
        );
        assert_eq!(
            line(CnpEvent::Awarded { task: 1, round: 0, robot: "usv2".into(), bid: 0.81234 }).unwrap(),
            "task 1 awarded to usv2 (round 0, bid 0.812)"
        );
        assert_eq!(
            line(CnpEvent::Reallocated { task: 1, round: 1, after: "usv2 reneged".into(), at: None })
                .unwrap(),
            "task 1 auctioned again (round 1): usv2 reneged"
        );
        let ended =
            |done| CnpEvent::Ended { task: 1, name: "InterceptTask".into(), done, detail: "usv3".into() };
        assert_eq!(line(ended(true)).unwrap(), "task 1 (InterceptTask) done by usv3");
        assert_eq!(line(ended(false)).unwrap(), "task 1 (InterceptTask) failed: usv3");
        assert_eq!(line(CnpEvent::Bid { task: 1, round: 0, bid: Some(0.5), refused: None }), None);
    }
}
