//! Properties of the protocol over thousands of seeded runs through the harness, with 0-50%
//! loss, duplication, reordering, crashes and restarts, and over random operation sequences:
//! at no instant does a task have two contractors (nor a robot two tasks); every task ends,
//! done or failed with a reason; nothing that arrives after a conversation has ended changes
//! its outcome; with challenges of running contracts as well.
//!
//! `ARMADA_CNP_CASES=N` sets the number of cases of each property (default 3000 and 2000).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cnp::harness::{Action, DurationRange, LinkConfig, Sim, WorkModel, run_ops};
use armada_cnp::initiator::Answer;
use armada_cnp::{
    AgentId, Duration, Failure, InitiatorConfig, Instant, Outcome, ParticipantConfig, Requirements,
    TableBidder, TaskId, TaskSpec,
};
use proptest::prelude::*;

fn cases(default: u32) -> u32 {
    std::env::var("ARMADA_CNP_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

const LEADER: AgentId = AgentId(500);

#[derive(Debug, Clone)]
struct Scenario {
    seed: u64,
    loss: f64,
    duplicate: f64,
    max_latency: u64,
    bids: Vec<Vec<f64>>, // robots x tasks
    crashes: Vec<(usize, u64, Option<u64>)>,
    renege: f64,
    /// The leader challenges running contracts with each robot that becomes free, and
    /// contractors yield to a bid a fifth better.
    challenge: bool,
}

fn scenario() -> impl Strategy<Value = Scenario> {
    (1usize..5, 2usize..6).prop_flat_map(|(tasks, robots)| {
        (
            any::<u64>(),
            0.0..0.5f64,
            0.0..0.5f64,
            0u64..1500,
            proptest::collection::vec(proptest::collection::vec(0.0..1.0f64, tasks), robots),
            proptest::collection::vec((0..robots, 0u64..30_000, proptest::option::of(0u64..15_000)), 0..3),
            0.0..0.4f64,
            any::<bool>(),
        )
            .prop_map(|(seed, loss, duplicate, max_latency, bids, crashes, renege, challenge)| {
                Scenario {
                    seed,
                    loss,
                    duplicate,
                    max_latency,
                    bids: bids
                        .into_iter()
                        .map(|r| r.into_iter().map(|b| if b < 0.2 { 0.0 } else { b }).collect())
                        .collect(),
                    crashes,
                    renege,
                    challenge,
                }
            })
    })
}

fn run(s: &Scenario) -> Sim<TableBidder> {
    let link = LinkConfig {
        latency: DurationRange::new(Duration(0), Duration(s.max_latency)),
        loss: s.loss,
        duplicate: s.duplicate,
    };
    let mut sim: Sim<TableBidder> = Sim::new(s.seed, LEADER, link);
    sim.challenge_when_free = s.challenge;
    sim.work = Some(WorkModel {
        duration: DurationRange::new(Duration(500), Duration(8000)),
        renege: s.renege,
        needs: Requirements { min_speed: Some(1.0), ..Default::default() },
    });
    let pconfig = ParticipantConfig {
        capacity: 1,
        award_grace: Duration(2000),
        progress_interval: Duration(1500),
        incarnation: 0,
        yield_margin: s.challenge.then_some(120),
    };
    for b in &s.bids {
        sim.add_robot(TableBidder { bids: b.clone() }, pconfig);
    }
    let config = InitiatorConfig {
        bid_window: Duration(2000),
        progress_timeout: Some(Duration(6000)),
        max_rounds: 6,
        hold_award: false,
    };
    for t in 0..s.bids[0].len() {
        sim.add_task(TaskSpec::new(TaskId(t as u32), "task"), config, Instant(t as u64 * 300));
    }
    for &(robot, at, back) in &s.crashes {
        sim.schedule(Instant(at), Action::Crash(AgentId(robot as u32)));
        if let Some(after) = back {
            sim.schedule(Instant(at + after), Action::Restart(AgentId(robot as u32)));
        }
    }
    sim
}

fn has_reason(o: &Outcome) -> bool {
    match o {
        Outcome::Done { .. } => true,
        // "No robot bid above 0" names every robot asked, none of them with a live bid.
        Outcome::Failed(Failure::NoBids { answers, .. }) => {
            !answers.is_empty() && answers.iter().all(|(_, a)| !matches!(a, Answer::Proposed(_)))
        }
        Outcome::Failed(_) => true,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(3000), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn lossy_runs_keep_every_invariant(s in scenario()) {
        let mut sim = run(&s);
        let ended = sim.run(Instant(4 * 3600 * 1000));
        prop_assert!(ended, "a task never ended: {:?}", s);
        prop_assert!(sim.violations.is_empty(), "{:?}", sim.violations);
        let tasks = s.bids[0].len() as u32;
        let before: Vec<Outcome> = (0..tasks)
            .map(|t| sim.initiator(TaskId(t)).and_then(|i| i.outcome().cloned()).expect("ended"))
            .collect();
        for o in &before {
            prop_assert!(has_reason(o), "{o:?}");
        }
        sim.replay_all();
        prop_assert!(sim.violations.is_empty(), "after the replay: {:?}", sim.violations);
        let after: Vec<Outcome> = (0..tasks)
            .map(|t| sim.initiator(TaskId(t)).and_then(|i| i.outcome().cloned()).expect("ended"))
            .collect();
        prop_assert_eq!(before, after);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(2000), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_operation_sequences_keep_every_invariant(ops in proptest::collection::vec(any::<u8>(), 0..400)) {
        if let Err(e) = run_ops(&ops) {
            return Err(TestCaseError::fail(e.to_string()));
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let s = Scenario {
        seed: 42,
        loss: 0.3,
        duplicate: 0.2,
        max_latency: 900,
        bids: vec![vec![0.5, 0.9], vec![0.7, 0.0], vec![0.3, 0.3]],
        crashes: vec![(0, 2500, Some(4000))],
        renege: 0.3,
        challenge: true,
    };
    let mut a = run(&s);
    let mut b = run(&s);
    a.run(Instant(3_600_000));
    b.run(Instant(3_600_000));
    assert_eq!(a.trace, b.trace);
    assert!(a.counts.lost > 0, "the run lost messages");
}

#[test]
fn challenged_runs_yield_and_keep_every_invariant() {
    // The property above draws challenges in half its runs; this sweep shows that they do
    // move tasks (so that property is not vacuous) and keep the invariants.
    let mut yields = 0;
    for seed in 0..300u64 {
        let bid = |k: u64| ((seed * 7919 + k * 104_729) % 97) as f64 / 100.0 + 0.02;
        let s = Scenario {
            seed,
            loss: (seed % 4) as f64 * 0.05,
            duplicate: 0.05,
            max_latency: 300,
            bids: (0..4).map(|r| (0..3).map(|t| bid(r * 3 + t)).collect()).collect(),
            crashes: vec![],
            renege: 0.1,
            challenge: true,
        };
        let mut sim = run(&s);
        assert!(sim.run(Instant(4 * 3600 * 1000)), "seed {seed}: a task never ended");
        assert!(sim.violations.is_empty(), "seed {seed}: {:?}", sim.violations);
        yields += sim
            .trace
            .iter()
            .filter(|t| {
                matches!(
                    t,
                    armada_cnp::harness::Trace::Participant {
                        event: armada_cnp::ParticipantEvent::Yielded { .. },
                        ..
                    }
                )
            })
            .count();
    }
    assert!(yields > 20, "only {yields} yields in 300 runs");
}
