//! The example scenarios: each rehearses as its snapshot of metrics says, deterministically,
//! with every robot on terrain its vehicle can be on.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_mission::team::VehicleType;
use armada_sim::world::World;
use armada_sim::{Metrics, run};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

mod support;
use support::load;

/// The metrics, with times and distances rounded so a snapshot reads easily.
fn rounded(m: &Metrics) -> serde_json::Value {
    fn round(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(n) if n.is_f64() => {
                let x = n.as_f64().unwrap();
                *v = serde_json::json!((x * 100.0).round() / 100.0);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(round),
            serde_json::Value::Object(o) => o.values_mut().for_each(round),
            _ => {}
        }
    }
    let mut v = serde_json::to_value(m).unwrap();
    round(&mut v);
    v
}

#[test]
fn sea_mines_clears_all_nine_mines() {
    let (m, _) = run(load("sea-mines"), 1, false, None).unwrap();
    assert!(m.success && m.tasks_done == 9, "{:#?}", m.tasks);
    insta::assert_snapshot!("sea_mines", serde_json::to_string_pretty(&rounded(&m)).unwrap());
}

#[test]
fn without_reallocation_a_lost_drive_loses_its_mines() {
    let (m, _) = run(load("sea-mines-faults"), 1, false, None).unwrap();
    assert!(!m.success);
    assert_eq!((m.tasks_done, m.tasks_failed), (6, 3));
    insta::assert_snapshot!("sea_mines_faults", serde_json::to_string_pretty(&rounded(&m)).unwrap());
}

#[test]
fn the_patrol_boat_intercepts_the_departing_vessel() {
    let (m, _) = run(load("intercept"), 1, false, None).unwrap();
    assert!(m.success);
    insta::assert_snapshot!("intercept", serde_json::to_string_pretty(&rounded(&m)).unwrap());
}

#[test]
fn the_drone_tracks_the_patrolling_vessel() {
    let (m, _) = run(load("track"), 1, false, None).unwrap();
    assert!(m.success);
    insta::assert_snapshot!("track", serde_json::to_string_pretty(&rounded(&m)).unwrap());
}

#[test]
fn the_ground_robot_disposes_of_the_explosive() {
    let (m, _) = run(load("eod"), 1, false, None).unwrap();
    assert!(m.success);
    insta::assert_snapshot!("eod", serde_json::to_string_pretty(&rounded(&m)).unwrap());
}

fn trace_hash(name: &str, seed: u64) -> u64 {
    let (m, trace) = run(load(name), seed, true, None).unwrap();
    let mut h = DefaultHasher::new();
    serde_json::to_string(&m).unwrap().hash(&mut h);
    for r in &trace {
        serde_json::to_string(r).unwrap().hash(&mut h);
    }
    h.finish()
}

#[test]
fn the_same_seed_gives_the_same_trace_byte_for_byte() {
    for name in ["sea-mines", "intercept", "track"] {
        assert_eq!(trace_hash(name, 7), trace_hash(name, 7), "{name}");
    }
}

#[test]
fn random_faults_follow_the_seed() {
    let mut s = load("sea-mines");
    s.fault_rate = 0.002;
    let outcome = |seed| serde_json::to_string(&run(s.clone(), seed, false, None).unwrap().0).unwrap();
    assert_eq!(outcome(3), outcome(3));
    assert_ne!(outcome(3), outcome(4));
}

/// No robot ever stands where its vehicle cannot be: surface and underwater robots stay off
/// land, ground robots off water.
#[test]
fn robots_keep_to_their_terrain() {
    for name in ["sea-mines", "intercept", "eod", "track"] {
        let mut world = World::new(load(name), 1).unwrap();
        let mut trace = Vec::new();
        while !world.is_over() {
            world.step(&mut trace, false);
            for r in &world.robots {
                let land = world.scenario.map.is_land(r.position);
                match r.vehicle {
                    VehicleType::Usv | VehicleType::Uuv => {
                        assert!(!land, "{name}: {} on land at {:?}", r.id, r.position)
                    }
                    VehicleType::Ugv => assert!(land, "{name}: {} in water at {:?}", r.id, r.position),
                    VehicleType::Uav => {}
                }
                assert!(world.scenario.map.contains(r.position), "{name}: {} off the map", r.id);
            }
        }
    }
}

/// A surface robot sent straight across land goes round it or stops at the coast; it never
/// crosses.
#[test]
fn a_goal_across_land_does_not_take_a_boat_over_it() {
    let mut s = load("sea-mines");
    // Send usv2 to the far side of the big western land box.
    s.mission = armada_mission::fsa::Mission::from_toml(
        r#"
kind = "mission"
name = "across"
[[robot]]
id = "usv2"
[robot.fsa]
start = "Go"
[[robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [100.0, 450.0] }
[[robot.fsa.state]]
id = "There"
behavior = "Stop"
[[robot.fsa.transition]]
from = "Go"
to = "There"
trigger = "AtGoal"
params = { Goal_Location = [100.0, 450.0] }
"#,
    )
    .unwrap();
    let mut world = World::new(s, 1).unwrap();
    let mut trace = Vec::new();
    for _ in 0..2000 {
        world.step(&mut trace, false);
        assert!(!world.scenario.map.is_land(world.robots[0].position), "{:?}", world.robots[0].position);
    }
}
