//! Network figures: one Contract Net auction round (the CFP, every bid, the award) over zenoh
//! on loopback, with 10, 25 and 50 bidders each a process of its own, against a raw zenoh
//! request/reply round trip between two processes and a raw zenoh fan-out to the same bidders,
//! measured in the same run beside the rounds.
//!
//! The leader is this process: an armada-cnp initiator on an armada-net bus (envelopes tagged
//! with a mission key, as a mission runs). Each bidder is this binary started again with
//! `--child bidder PORT ID`: an armada-cnp participant on its own bus. A round is timed from
//! the CFP's publication to the award's, the round closing as soon as every addressed bidder
//! has answered; the winner then reports the task done, and the next round starts once the
//! leader has that report.

use crate::report::{Figure, Goal};
use crate::timing::percentile_us;
use anyhow::{Context, bail};
use armada_cnp::{
    AgentId, Bid, Bidder, Body, Initiator, InitiatorConfig, InitiatorEvent, Instant as CnpInstant, Message,
    Participant, ParticipantConfig, ParticipantEvent, Refusal, Report, TaskId, TaskSpec, codec,
};
use armada_net::bus::{Bus, Incoming};
use armada_net::supervise::{Children, free_port};
use armada_net::wire::Kind;
use armada_net::{Log, NetConfig, Part, probe};
use std::collections::BTreeSet;
use std::time::{Duration, Instant};

const SECTION: &str = "network: an auction round over zenoh on loopback, a process per bidder";
const MISSION: &str = "bench";
const KEY: &str = "the benchmark's mission key, long enough";

/// One size of the network section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Bidder processes, each with agent id 1..=bidders.
    pub bidders: u32,
    /// Timed auction rounds (a tenth as many more warm up first).
    pub rounds: usize,
}

/// The sizes of one run, fewest bidders first (bidders are started once and kept).
pub struct Plan {
    pub sizes: Vec<Size>,
}

impl Plan {
    /// The full run, or the quick one (a tenth of the rounds).
    pub fn new(quick: bool) -> Plan {
        let full = [(10, 2000), (25, 1000), (50, 500)];
        let sizes = full
            .into_iter()
            .map(|(bidders, rounds)| Size { bidders, rounds: if quick { rounds / 10 } else { rounds } })
            .collect();
        Plan { sizes }
    }
}

fn echo_key() -> String {
    format!("armada/{MISSION}/bench/echo")
}

fn fan_out_key() -> String {
    format!("armada/{MISSION}/bench/fanout")
}

fn config(part: Part, port: u16) -> anyhow::Result<NetConfig> {
    let mut c = NetConfig::defaults(part);
    c.mission = MISSION.into();
    match part {
        Part::World => c.listen = vec![format!("tcp/127.0.0.1:{port}")],
        _ => {
            c.listen = vec!["tcp/127.0.0.1:0".into()];
            c.connect = vec![format!("tcp/127.0.0.1:{port}")];
        }
    }
    c.key = Some(armada_net::auth::MissionKey::new(KEY)?);
    Ok(c)
}

/// Bids a value of its own for each task, the same in every run.
struct Fixed(u32);

impl Bidder for Fixed {
    fn bid(&mut self, task: &TaskSpec, _now: CnpInstant) -> Result<Bid, Refusal> {
        let v = 0.1 + f64::from((self.0 * 37 + task.id.0 * 11) % 89) / 100.0;
        match Bid::external(v) {
            Some(b) => Ok(b),
            // v is within 0.1..=0.98, a sound bid.
            None => unreachable!("a bid of {v} is sound"),
        }
    }
}

fn millis(start: Instant) -> CnpInstant {
    CnpInstant(start.elapsed().as_millis() as u64)
}

/// A child process's part: `bidder PORT ID` or `echo PORT`. It runs until its standard input
/// closes (the parent stopping it).
pub fn child(args: &[String]) -> anyhow::Result<()> {
    let role = args.first().map(String::as_str);
    let port: u16 = args.get(1).and_then(|p| p.parse().ok()).context("--child: expected ROLE PORT [ID]")?;
    match role {
        Some("bidder") => {
            let id: u32 =
                args.get(2).and_then(|p| p.parse().ok()).context("--child bidder: expected an ID")?;
            bidder(port, id)
        }
        Some("echo") => echo(port),
        other => bail!("--child: expected bidder or echo, found {other:?}"),
    }
}

fn bidder(port: u16, id: u32) -> anyhow::Result<()> {
    let me = format!("bidder{id}");
    let mut bus = Bus::open(&config(Part::Robot, port)?, &me, Log::quiet(me.clone()))?;
    let keys = bus.keys().clone();
    bus.subscribe(&keys.cfp())?;
    bus.subscribe(&keys.inbox(&me))?;
    // The raw fan-out's other end: every bidder answers at once, with no armada envelope.
    let _answerer = probe::answer(&bus, &fan_out_key(), false)?;
    bus.announce()?;
    bus.stop_on_stdin_eof();
    let start = Instant::now();
    let mut part = Participant::new(AgentId(id), Fixed(id), ParticipantConfig::default());
    let leader_inbox = keys.inbox("leader");
    loop {
        match bus.next(Instant::now() + Duration::from_secs(1)) {
            Some(Incoming::Stop(_)) => break,
            Some(Incoming::Message(r)) if r.env.kind == Kind::Cnp => {
                let Ok(m) = codec::decode(&r.env.payload) else { continue };
                if !m.receivers.contains(AgentId(id)) {
                    continue;
                }
                let now = millis(start);
                part.handle_message(now, &m);
                while let Some(e) = part.poll_event() {
                    if let ParticipantEvent::Awarded { conversation, .. } = e {
                        let _ = part.complete(now, conversation, Report::Done);
                    }
                }
                while let Some(out) = part.poll_transmit() {
                    bus.publish(&leader_inbox, Kind::Cnp, codec::encode(&out))?;
                }
            }
            _ => {}
        }
    }
    bus.close();
    Ok(())
}

fn echo(port: u16) -> anyhow::Result<()> {
    let mut bus = Bus::open(&config(Part::Robot, port)?, "echo", Log::quiet("echo"))?;
    let _answerer = probe::answer(&bus, &echo_key(), true)?;
    bus.announce()?;
    let (tx, rx) = std::sync::mpsc::channel();
    armada_net::bus::stop_on_stdin_eof(tx);
    let _ = rx.recv();
    bus.close();
    Ok(())
}

/// Waits until the processes `ids` are alive on the network (`alive`: those seen so far).
fn wait_alive(bus: &mut Bus, alive: &mut BTreeSet<String>, ids: &BTreeSet<String>) -> anyhow::Result<()> {
    let until = Instant::now() + Duration::from_secs(60);
    while !ids.is_subset(alive) {
        if Instant::now() > until {
            bail!("bidders not up after 60 s: {} of {}", ids.intersection(alive).count(), ids.len());
        }
        if let Some(Incoming::Alive { id, up: true }) = bus.next(Instant::now() + Duration::from_millis(100))
        {
            alive.insert(id);
        }
    }
    Ok(())
}

/// `n` timings of `one` after a tenth as many for warming up; `one` gives none while its peer
/// is not reachable yet, and is retried.
fn timings(
    n: usize,
    what: &str,
    mut one: impl FnMut() -> anyhow::Result<Option<Duration>>,
) -> anyhow::Result<Vec<Duration>> {
    let mut out = Vec::with_capacity(n);
    let mut warm = 0;
    let until = Instant::now() + Duration::from_secs(120);
    while out.len() < n {
        if Instant::now() > until {
            bail!("{what}: {} of {n} answered in 120 s", out.len());
        }
        match one()? {
            None => std::thread::sleep(Duration::from_millis(10)),
            Some(_) if warm < n / 10 => warm += 1,
            Some(d) => out.push(d),
        }
    }
    Ok(out)
}

/// One auction round with bidders 1..=n: the time from CFP to award.
fn round(bus: &mut Bus, start: Instant, n: u32, task: u32) -> anyhow::Result<Duration> {
    let keys = bus.keys().clone();
    let config = InitiatorConfig {
        bid_window: armada_cnp::Duration::from_secs(2),
        progress_timeout: None,
        max_rounds: 1,
        hold_award: false,
    };
    let spec = TaskSpec::new(TaskId(task), "InterceptTask");
    let mut init = Initiator::new(AgentId(0), spec, (1..=n).map(AgentId), config);
    let send = |bus: &mut Bus, m: Message| -> anyhow::Result<()> {
        let key = match m.receivers.as_slice() {
            [one] => keys.inbox(&format!("bidder{}", one.0)),
            _ => keys.cfp(),
        };
        bus.publish(&key, Kind::Cnp, codec::encode(&m))?;
        Ok(())
    };
    let t0 = Instant::now();
    init.start(millis(start));
    while let Some(m) = init.poll_transmit() {
        send(bus, m)?;
    }
    let mut awarded = None;
    let until = Instant::now() + Duration::from_secs(10);
    loop {
        if Instant::now() > until {
            bail!("auction round {task} did not end in 10 s");
        }
        match bus.next(Instant::now() + Duration::from_millis(50)) {
            Some(Incoming::Message(r)) if r.env.kind == Kind::Cnp => {
                let Ok(m) = codec::decode(&r.env.payload) else { continue };
                init.handle_message(millis(start), &m);
            }
            _ => init.handle_timeout(millis(start)),
        }
        let (mut ended, mut award_now) = (false, false);
        while let Some(e) = init.poll_event() {
            match e {
                InitiatorEvent::Awarded { .. } => award_now = true,
                InitiatorEvent::Ended(_) => ended = true,
                _ => {}
            }
        }
        while let Some(m) = init.poll_transmit() {
            let is_award = matches!(m.body, Body::AcceptProposal(_));
            send(bus, m)?;
            if is_award && awarded.is_none() {
                awarded = Some(t0.elapsed());
            }
        }
        if award_now && awarded.is_none() {
            awarded = Some(t0.elapsed());
        }
        if ended {
            return awarded.with_context(|| format!("auction round {task} ended without an award"));
        }
    }
}

pub fn run(plan: &Plan) -> anyhow::Result<Vec<Figure>> {
    let exe = std::env::current_exe().context("cannot find this program to start its bidders")?;
    let port = free_port()?;
    let mut bus = Bus::open(&config(Part::World, port)?, "leader", Log::quiet("leader"))?;
    let keys = bus.keys().clone();
    bus.subscribe(&keys.inbox("leader"))?;
    bus.watch_alive()?;
    bus.announce()?;
    let mut children = Children::new(Log::new("armada-bench"));
    let result = measure(plan, &exe, port, &mut bus, &mut children);
    children.stop_all(Duration::from_secs(5));
    bus.close();
    result
}

fn measure(
    plan: &Plan,
    exe: &std::path::Path,
    port: u16,
    bus: &mut Bus,
    children: &mut Children,
) -> anyhow::Result<Vec<Figure>> {
    let child_args = |what: &str, id: u32| -> Vec<String> {
        vec!["--child".into(), what.into(), port.to_string(), id.to_string()]
    };
    children.spawn("echo", exe, &child_args("echo", 0), &[], None)?;
    let mut alive = BTreeSet::new();
    wait_alive(bus, &mut alive, &BTreeSet::from(["echo".to_string()]))?;
    let start = Instant::now();
    let (mut task, mut spawned) = (0u32, 0u32);
    let mut out = Vec::new();
    for &Size { bidders: n, rounds } in &plan.sizes {
        for id in spawned + 1..=n {
            children.spawn(&format!("bidder{id}"), exe, &child_args("bidder", id), &[], None)?;
        }
        spawned = spawned.max(n);
        let ids: BTreeSet<String> = (1..=n).map(|i| format!("bidder{i}")).collect();
        wait_alive(bus, &mut alive, &ids)?;
        // Let the mesh settle, and warm up.
        std::thread::sleep(Duration::from_millis(500));
        for _ in 0..rounds / 10 + 5 {
            task += 1;
            round(bus, start, n, task)?;
        }
        // The peers, measured beside the rounds with the same processes running.
        let payload = [7u8; 64];
        let mut rtt =
            timings(rounds, "the raw round trip", || Ok(probe::round_trip(bus, &echo_key(), &payload)?))?;
        let mut fan = timings(rounds / 2, "the raw fan-out", || {
            Ok(probe::fan_out(bus, &fan_out_key(), n as usize, Duration::from_secs(2))?)
        })?;
        let mut times = Vec::with_capacity(rounds);
        for _ in 0..rounds {
            task += 1;
            times.push(round(bus, start, n, task)?);
        }
        rtt.extend(timings(rounds, "the raw round trip", || {
            Ok(probe::round_trip(bus, &echo_key(), &payload)?)
        })?);
        fan.extend(timings(rounds / 2, "the raw fan-out", || {
            Ok(probe::fan_out(bus, &fan_out_key(), n as usize, Duration::from_secs(2))?)
        })?);
        for v in [&mut times, &mut rtt, &mut fan] {
            v.sort();
        }
        let n_us = n as usize;
        for (q, label) in [(0.5, "p50"), (0.99, "p99")] {
            let goal = |f: Figure| if n == 10 && q == 0.5 { f.goal(Goal::at_most(3.0)) } else { f };
            out.push(goal(
                Figure::new(SECTION, format!("round {label}, {n} bidders"), n_us, "µs")
                    .measured(
                        percentile_us(&times, q),
                        format!("raw zenoh round trip {label}"),
                        Some(percentile_us(&rtt, q)),
                    )
                    .note(format!("{rounds} rounds, each closed once all {n} bidders answered")),
            ));
            out.push(
                Figure::new(SECTION, format!("round {label} against the fan-out, {n} bidders"), n_us, "µs")
                    .measured(
                        percentile_us(&times, q),
                        format!("raw zenoh fan-out to {n} {label}"),
                        Some(percentile_us(&fan, q)),
                    ),
            );
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quick_plan_times_a_tenth_of_the_rounds() {
        let rounds = |quick| Plan::new(quick).sizes.iter().map(|s| (s.bidders, s.rounds)).collect::<Vec<_>>();
        assert_eq!(rounds(false), [(10, 2000), (25, 1000), (50, 500)]);
        assert_eq!(rounds(true), [(10, 200), (25, 100), (50, 50)]);
    }

    #[test]
    fn a_fixed_bidder_bids_its_own_sound_value_every_time() {
        let task = TaskSpec::new(TaskId(5), "InterceptTask");
        let bid = |id| Fixed(id).bid(&task, CnpInstant(0)).unwrap().value;
        assert_eq!(bid(3), bid(3));
        assert_ne!(bid(3), bid(4), "bidders differ, so a round has one winner");
        for id in 1..=50 {
            assert!((0.1..=0.98).contains(&bid(id)), "bidder {id}: {}", bid(id));
        }
    }

    #[test]
    fn a_child_with_bad_arguments_says_what_it_expected() {
        let err = |args: &[&str]| {
            let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
            child(&args).unwrap_err().to_string()
        };
        assert_eq!(err(&["bidder"]), "--child: expected ROLE PORT [ID]");
        assert_eq!(err(&["bidder", "7447"]), "--child bidder: expected an ID");
        assert_eq!(err(&["judge", "7447"]), "--child: expected bidder or echo, found Some(\"judge\")");
    }

    #[test]
    fn the_leader_listens_on_the_port_and_the_children_connect_to_it() {
        let world = config(Part::World, 7100).unwrap();
        assert_eq!(world.listen, ["tcp/127.0.0.1:7100"]);
        let robot = config(Part::Robot, 7100).unwrap();
        assert_eq!(robot.connect, ["tcp/127.0.0.1:7100"]);
        assert_eq!(robot.listen, ["tcp/127.0.0.1:0"]);
        assert!(world.key.is_some() && robot.key.is_some(), "the envelopes are tagged, as a mission's are");
        assert_eq!(robot.mission, MISSION);
    }
}
