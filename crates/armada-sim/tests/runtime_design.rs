//! The runtime design rehearsed (the paper's IV-B): the leader auctions tasks as the mission
//! finds them, contractors renege on faults and the leader re-auctions, the lesioned baseline
//! loses what reallocation saves, and over a seeded sweep with faults and message loss no task
//! ever has two contractors at once and every auction ends done or failed with a reason.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_runtime::{CnpEvent, Event};
use armada_sim::world::TraceRecord;
use armada_sim::{Metrics, run};

mod support;
use support::{load, run_checked};

/// Each auction in a line: what a person checks first.
fn auctions(m: &Metrics) -> String {
    m.auctions
        .iter()
        .map(|a| {
            format!(
                "{} {} at {:?}: {} {} (contractors {})",
                a.task,
                a.name,
                a.at.map(|p| [p[0].round(), p[1].round()]),
                if a.done { "done by" } else { "failed:" },
                a.detail,
                a.contractors.join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn summary(m: &Metrics) -> String {
    format!(
        "success {}; tasks {} done, {} failed; reallocations {}; messages {} sent, {} lost\n{}",
        m.success,
        m.tasks_done,
        m.tasks_failed,
        m.reallocations,
        m.messages_sent,
        m.messages_lost,
        auctions(m)
    )
}

#[test]
fn the_leader_auctions_a_neutralisation_for_each_mine_the_survey_finds() {
    let (m, _) = run(load("runtime-nmc"), 1, false, None).unwrap();
    assert!(m.success, "{}", summary(&m));
    assert_eq!(m.tasks_done, 9);
    assert_eq!(m.reallocations, 0);
    assert!(m.auctions.iter().all(|a| a.done && a.name == "EODTask"), "{}", summary(&m));
    insta::assert_snapshot!("runtime_nmc", summary(&m));
}

#[test]
fn a_robot_that_fails_mid_task_reneges_and_another_finishes_it() {
    let (m, trace) = run(load("runtime-nmc-faults"), 1, true, None).unwrap();
    assert!(m.success, "{}", summary(&m));
    assert_eq!(m.reallocations, 1);
    let saved = m.auctions.iter().find(|a| a.contractors.len() == 2).expect("an auction re-awarded");
    assert_eq!(saved.contractors[0], "eod1", "eod1's drive fails");
    assert!(saved.done && saved.detail != "eod1");
    let reneged = trace.iter().any(|r| {
        matches!(r, TraceRecord::Robot { robot, event: Event::Cnp(CnpEvent::Reneged { reason, .. }), .. }
            if robot == "eod1" && reason == "its drive failed")
    });
    assert!(reneged, "eod1 reneges, saying why");
    insta::assert_snapshot!("runtime_nmc_faults", summary(&m));
}

#[test]
fn the_lesioned_run_loses_the_task_the_runtime_run_saves() {
    for name in ["runtime-nmc-faults", "runtime-intercept-faults", "runtime-track-faults"] {
        let (runtime, _) = run(load(name), 1, false, None).unwrap();
        let mut lesioned = load(name);
        lesioned.lesion = true;
        let (lesioned, _) = run(lesioned, 1, false, None).unwrap();
        assert!(runtime.success, "{name}: {}", summary(&runtime));
        assert!(!lesioned.success, "{name}: {}", summary(&lesioned));
        assert!(runtime.reallocations >= 1 && lesioned.reallocations == 0, "{name}");
        let lost = &lesioned.auctions[lesioned.auctions.len() - 1];
        assert!(
            !lost.done && lost.detail.starts_with("not reported done: the time limit"),
            "{name}: {}",
            summary(&lesioned)
        );
    }
    let mut s = load("runtime-nmc-faults");
    s.lesion = true;
    insta::assert_snapshot!("runtime_nmc_lesioned", summary(&run(s, 1, false, None).unwrap().0));
}

#[test]
fn the_interception_goes_to_a_boat_in_reach_and_the_one_beyond_never_bids() {
    let (m, trace) = run(load("runtime-intercept"), 1, false, None).unwrap();
    assert!(m.success, "{}", summary(&m));
    let bidders = |robot: &str| {
        trace
            .iter()
            .filter(|r| {
                matches!(r, TraceRecord::Robot { robot: who, event: Event::Cnp(CnpEvent::Bid { .. }), .. } if who == robot)
            })
            .count()
    };
    assert!(bidders("usv1") > 0 && bidders("usv2") > 0);
    assert_eq!(bidders("usv3"), 0, "usv3 waits beyond the leader's radio");
    insta::assert_snapshot!("runtime_intercept", summary(&m));
}

#[test]
fn a_track_the_tracker_gives_up_goes_to_a_robot_with_the_sensor_it_lost() {
    let (m, _) = run(load("runtime-track-faults"), 1, false, None).unwrap();
    assert!(m.success, "{}", summary(&m));
    let track = &m.auctions[0];
    // The second call puts the vessel where usv1 last saw it (near (450, 375)), not where the
    // first did: from there usv2, with a camera too, is a little nearer in time than uav2.
    assert_eq!(track.contractors, ["usv1", "usv2"], "{}", summary(&m));
    insta::assert_snapshot!("runtime_track_faults", summary(&m));
}

#[test]
fn with_thirty_percent_message_loss_every_auction_still_ends_with_a_reason() {
    for name in ["runtime-nmc", "runtime-intercept", "runtime-track"] {
        for seed in 1..=3 {
            let mut s = load(name);
            s.comms.loss = 0.3;
            let (m, _) = run(s, seed, false, None).unwrap();
            assert!(m.messages_lost > 0, "{name} seed {seed}");
            assert!(!m.auctions.is_empty(), "{name} seed {seed}: the leader auctions");
            for a in &m.auctions {
                assert!(!a.detail.is_empty(), "{name} seed {seed}: auction {} ends without a reason", a.task);
            }
        }
    }
}

#[test]
fn a_seeded_sweep_keeps_one_contractor_per_task_and_ends_every_auction() {
    // 1,000 runs of the interception with random faults and lossy, slow radios.
    let mut reallocated = 0;
    let mut failed = 0;
    for seed in 0..1000u64 {
        let mut s = load("runtime-intercept");
        s.comms.loss = (seed % 5) as f64 * 0.1;
        s.comms.latency = (seed % 3) as f64 * 0.5;
        s.fault_rate = 0.02;
        s.time_limit = 240.0;
        let m = run_checked(s, seed);
        assert!(!m.auctions.is_empty(), "seed {seed}: no auction");
        for a in &m.auctions {
            assert!(!a.detail.is_empty(), "seed {seed}: auction {} ends without a reason", a.task);
        }
        reallocated += m.reallocations;
        failed += m.auctions.iter().filter(|a| !a.done).count();
    }
    // The sweep must exercise what it checks: reallocations and failures both happen.
    assert!(reallocated > 0 && failed > 0, "reallocated {reallocated}, failed {failed}");
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let a = run(load("runtime-nmc-faults"), 7, true, None).unwrap();
    let b = run(load("runtime-nmc-faults"), 7, true, None).unwrap();
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
}

#[test]
fn a_tracker_that_loses_its_target_gives_the_task_up_and_says_why() {
    // The vessel runs off the map, where no robot can follow: the tracker searches for a
    // minute, reneges, and the leader auctions the track again.
    let mut s = load("runtime-track");
    s.vessels[0].route = vec![[200.0, 500.0], [2500.0, 2500.0]];
    s.vessels[0].speed = 10.0;
    s.vessels[0].looping = false;
    let (m, trace) = run(s, 1, false, None).unwrap();
    let reneged: Vec<(String, String)> = trace
        .iter()
        .filter_map(|r| match r {
            TraceRecord::Robot { robot, event: Event::Cnp(CnpEvent::Reneged { reason, .. }), .. } => {
                Some((robot.clone(), reason.clone()))
            }
            _ => None,
        })
        .collect();
    assert_eq!(reneged[0], ("usv1".to_string(), "lost its target for 60 s".to_string()));
    assert_eq!(m.auctions[0].contractors[..2], ["usv1", "uav2"]);
    assert!(m.reallocations >= 1);
    // The track is auctioned again where usv1 last saw the vessel, dead-reckoned along its
    // course to the renege: not where the first call put it.
    let again = trace
        .iter()
        .find_map(|r| match r {
            TraceRecord::Robot { event: Event::Cnp(CnpEvent::Reallocated { at, .. }), .. } => *at,
            _ => None,
        })
        .expect("a reallocation with its place");
    let first = m.auctions[0].at.expect("the first call's place");
    let course = [2300.0 / 3050.0_f64.hypot(0.0), 2000.0 / 3050.0];
    let (dx, dy) = (again[0] - first[0], again[1] - first[1]);
    let along = dx * course[0] + dy * course[1];
    let across = (dx * course[1] - dy * course[0]).abs();
    assert!(along > 500.0, "{first:?} -> {again:?}");
    assert!(across < 0.05 * along, "{first:?} -> {again:?}: off the vessel's course");
}
