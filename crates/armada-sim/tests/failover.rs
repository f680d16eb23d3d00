//! Leader failover in the runtime design (issue 24): the leader of the runtime nmc mission is
//! killed mid-run; the first live robot of the plan's `successors` takes over the leader's FSA,
//! the contractors hand it their contracts, and the mission is finished; the lesioned baseline,
//! and a plan that names no successor, lose it. Same seed, same run.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_runtime::{CnpEvent, Event};
use armada_sim::run;
use armada_sim::scenario::{FaultSpec, Scenario};
use armada_sim::world::TraceRecord;

mod support;
use support::{load, run_checked};

/// The runtime nmc mission with its leader killed at `at` seconds.
fn leader_killed(at: f64) -> Scenario {
    let mut s = load("runtime-nmc");
    s.faults.push(FaultSpec { robot: "c2".into(), at, kind: "killed".into() });
    s
}

/// The Contract Net events of the failover in a trace, each with its robot.
fn failover_events(trace: &[TraceRecord]) -> Vec<(String, CnpEvent)> {
    trace
        .iter()
        .filter_map(|r| match r {
            TraceRecord::Robot { robot, event: Event::Cnp(c), .. } => match c {
                CnpEvent::TookOver { .. } | CnpEvent::Adopted { .. } | CnpEvent::HandedOver { .. } => {
                    Some((robot.clone(), c.clone()))
                }
                _ => None,
            },
            _ => None,
        })
        .collect()
}

#[test]
fn a_successor_finishes_the_mission_of_a_leader_killed_mid_task() {
    // At 230 s eod3 is neutralising the sixth mine for c2.
    let (m, trace) = run(leader_killed(230.0), 1, false, None).unwrap();
    assert!(m.success, "{:#?}", m.tasks);
    assert_eq!(m.robots_lost, 1);
    let events = failover_events(&trace);
    assert_eq!(
        events,
        vec![
            ("eod1".to_string(), CnpEvent::TookOver { after: "c2".into() }),
            ("eod3".to_string(), CnpEvent::HandedOver { task: 6, to: "eod1".into() }),
            (
                "eod1".to_string(),
                CnpEvent::Adopted { task: 6, name: "EODTask".into(), robot: Some("eod3".into()) }
            ),
        ],
        "the first successor, eod1, takes over and adopts eod3's contract"
    );
    let six = m.auctions.iter().find(|a| a.task == 6).unwrap();
    assert!(six.done && six.detail == "eod3", "{six:?}");
    // The tasks the successor injects itself are numbered in its own range.
    let own: Vec<u32> = m.auctions.iter().map(|a| a.task).filter(|t| *t > 6).collect();
    assert!(
        !own.is_empty() && own.iter().all(|t| *t > armada_runtime::cnp_role::SUCCESSOR_TASK_IDS),
        "{own:?}"
    );
    assert!(m.auctions.iter().all(|a| a.done), "{:#?}", m.auctions);
}

#[test]
fn a_successor_holding_a_task_auctions_it_again_as_the_leader() {
    // At 100 s eod1, the first successor, holds the third mine's task.
    let (m, trace) = run(leader_killed(100.0), 1, false, None).unwrap();
    assert!(m.success, "{:#?}", m.tasks);
    let events = failover_events(&trace);
    assert!(
        events.contains(&("eod1".into(), CnpEvent::Adopted { task: 3, name: "EODTask".into(), robot: None })),
        "{events:?}"
    );
    let three = m.auctions.iter().find(|a| a.task == 3).unwrap();
    assert_eq!(three.contractors, ["eod1", "eod3"]);
    assert!(three.done, "{three:?}");
}

#[test]
fn without_failover_the_mission_of_a_killed_leader_fails() {
    let (lesioned, trace) = run(Scenario { lesion: true, ..leader_killed(230.0) }, 1, false, None).unwrap();
    assert!(!lesioned.success, "the baseline has no failover");
    assert!(failover_events(&trace).is_empty());
    let mut unnamed = leader_killed(230.0);
    unnamed.mission.successors.clear();
    let (m, _) = run(unnamed, 1, false, None).unwrap();
    assert!(!m.success, "a plan that names no successor has none");
}

#[test]
fn a_failover_run_is_the_same_for_the_same_seed() {
    let a = run(leader_killed(230.0), 3, true, None).unwrap();
    let b = run(leader_killed(230.0), 3, true, None).unwrap();
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
}

#[test]
fn leaders_killed_at_any_time_keep_one_contractor_per_task_and_end_every_auction() {
    // The leader, then the first successor, killed at times across the mission, on a lossy
    // radio: never two contractors; every auction ends with a reason.
    let mut succeeded = 0;
    for seed in 0..24u64 {
        let mut s = leader_killed(20.0 + seed as f64 * 15.0);
        s.comms.loss = (seed % 3) as f64 * 0.1;
        if seed % 4 == 3 {
            s.faults.push(FaultSpec {
                robot: "eod1".into(),
                at: 40.0 + seed as f64 * 15.0,
                kind: "killed".into(),
            });
        }
        let m = run_checked(s, seed);
        for a in &m.auctions {
            assert!(!a.detail.is_empty(), "seed {seed}: auction {} ends without a reason", a.task);
        }
        succeeded += usize::from(m.success);
    }
    assert!(succeeded >= 12, "the successors finish most missions: {succeeded} of 24");
}
