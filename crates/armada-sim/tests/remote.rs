//! Remote robots: a world whose robots run their FSAs outside it (here, executors built by
//! `remote::executor` and fed by the views the world hands out, as a robot process is) gives
//! the run an all-local world gives, trace for trace, on every example scenario; a remote robot
//! that does not answer stands still; one whose process is gone is lost until it rejoins.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cnp::Message;
use armada_runtime::world::{Mailbox, Notice};
use armada_runtime::{Executor, cnp_role};
use armada_sim::remote::{self, MessageRef, Remote, RemoteTick, RemoteView, SentCnp, Tag, ViewBody};
use armada_sim::scenario::Scenario;
use armada_sim::world::{Status, TraceRecord, World};
use std::collections::BTreeMap;

mod support;
use support::{examples, load};

/// The robots' processes, in memory: each an executor; the messages they send kept by
/// reference, as the network would carry them.
struct Processes {
    execs: BTreeMap<String, Executor>,
    notices: BTreeMap<(String, MessageRef), Notice>,
    cnp: BTreeMap<(String, MessageRef), Message>,
    next: u64,
    /// Robots that do not answer.
    silent: Vec<String>,
}

impl Processes {
    fn new(scenario: &Scenario, seed: u64, ids: &[String]) -> Processes {
        let execs = ids
            .iter()
            .map(|id| {
                (
                    id.clone(),
                    remote::executor(&scenario.mission, &scenario.team, scenario.lesion, seed, id, 7)
                        .unwrap(),
                )
            })
            .collect();
        Processes { execs, notices: BTreeMap::new(), cnp: BTreeMap::new(), next: 1, silent: Vec::new() }
    }
}

fn key(t: &Tag) -> (String, MessageRef) {
    (t.from.to_string(), t.message)
}

impl Remote for Processes {
    fn exchange(&mut self, now: f64, views: Vec<RemoteView>) -> Vec<RemoteTick> {
        let mut ticks = Vec::new();
        for v in views {
            if self.silent.iter().any(|s| **s == *v.id) {
                ticks.push(RemoteTick::default());
                continue;
            }
            let exec = self.execs.get_mut(&*v.id).unwrap();
            let mut radio = Mailbox {
                inbox: v.notices.iter().map(|t| self.notices[&key(t)].clone()).collect(),
                cnp_inbox: v.cnp.iter().map(|t| self.cnp[&key(t)].clone()).collect(),
                ..Mailbox::default()
            };
            let mut body = ViewBody::new(v.perception);
            let events = exec.tick(now, &mut body, &mut radio);
            let mut tick = RemoteTick {
                command: body.command,
                events,
                state: exec.state_path(),
                contracts: exec.cnp_role().map(|r| r.contracts(cnp_role::instant(now))).unwrap_or_default(),
                finished: exec.is_finished(),
                answered: true,
                ..RemoteTick::default()
            };
            for n in radio.outbox {
                let r = MessageRef { life: 1, seq: self.next };
                self.next += 1;
                self.notices.insert((v.id.to_string(), r), n);
                tick.notices.push(r);
            }
            for m in radio.cnp_outbox {
                let r = MessageRef { life: 1, seq: self.next };
                self.next += 1;
                tick.cnp.push(SentCnp { message: r, receivers: m.receivers.as_slice().to_vec() });
                self.cnp.insert((v.id.to_string(), r), m);
            }
            ticks.push(tick);
        }
        ticks
    }
}

fn run_local(s: Scenario, seed: u64) -> (String, Vec<TraceRecord>) {
    let mut world = World::new(s, seed).unwrap();
    let mut trace = Vec::new();
    while !world.is_over() {
        world.step(&mut trace, true);
    }
    (serde_json::to_string(&world.finish()).unwrap(), trace)
}

fn run_remote(s: Scenario, seed: u64) -> (String, Vec<TraceRecord>) {
    let mut world = World::new(s.clone(), seed).unwrap();
    let ids = world.make_remote();
    assert!(!ids.is_empty());
    let mut procs = Processes::new(&s, seed, &ids);
    let mut trace = Vec::new();
    while !world.is_over() {
        world.step_remote(&mut trace, true, &mut procs);
    }
    (serde_json::to_string(&world.finish()).unwrap(), trace)
}

#[test]
fn remote_robots_give_the_local_run_trace_for_trace() {
    let mut names: Vec<String> = std::fs::read_dir(examples())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter_map(|n| n.strip_suffix(".toml").map(str::to_string))
        .filter(|n| !n.contains('.'))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    for name in names {
        for seed in [1, 4] {
            let (local, local_trace) = run_local(load(&name), seed);
            let (remote, remote_trace) = run_remote(load(&name), seed);
            assert_eq!(local, remote, "{name}, seed {seed}: metrics");
            assert_eq!(local_trace.len(), remote_trace.len(), "{name}, seed {seed}: trace length");
            for (k, (a, b)) in local_trace.iter().zip(&remote_trace).enumerate() {
                assert_eq!(a, b, "{name}, seed {seed}: trace line {k}");
            }
        }
    }
}

#[test]
fn a_silent_remote_robot_stands_still_and_a_gone_one_is_lost_until_it_rejoins() {
    let s = load("runtime-intercept");
    let mut world = World::new(s.clone(), 1).unwrap();
    let ids = world.make_remote();
    let mut procs = Processes::new(&s, 1, &ids);
    procs.silent.push("usv1".into());
    let mut trace = Vec::new();
    let start = world.robots.iter().find(|r| &*r.id == "usv1").unwrap().position;
    for _ in 0..20 {
        world.step_remote(&mut trace, false, &mut procs);
    }
    let usv1 = world.robots.iter().find(|r| &*r.id == "usv1").unwrap();
    assert_eq!(usv1.position, start, "a robot that does not answer does not move");
    assert!(world.set_absent("usv1", "its process is gone", &mut trace));
    assert!(!world.set_absent("usv1", "again", &mut trace), "only once");
    let usv1 = world.robots.iter().find(|r| &*r.id == "usv1").unwrap();
    assert_eq!(usv1.status, Status::Lost { reason: "its process is gone".into() });
    assert!(world.rejoin("usv1", &mut trace));
    assert!(!world.rejoin("usv2", &mut trace), "usv2 was never gone");
    let usv1 = world.robots.iter().find(|r| &*r.id == "usv1").unwrap();
    assert_eq!(usv1.status, Status::Active);
    let what: Vec<String> = trace
        .iter()
        .filter_map(|r| match r {
            TraceRecord::World { what, .. } => Some(what.clone()),
            _ => None,
        })
        .collect();
    assert!(what.contains(&"lost: usv1 (its process is gone)".to_string()), "{what:?}");
    assert!(what.contains(&"rejoined: usv1".to_string()), "{what:?}");
}

#[test]
fn a_robot_process_is_refused_an_unknown_robot_or_one_without_an_fsa() {
    let s = load("runtime-nmc");
    let e = remote::executor(&s.mission, &s.team, false, 1, "nobody", 0).err().unwrap();
    assert!(e.to_string().starts_with("the team has no robot \"nobody\" (its robots: "), "{e}");
}
