//! Simulator throughput: robot-steps per second at 10, 100 and 1,000 robots, each running a
//! search-and-neutralise FSA (wander with sonar, close on a mine, neutralise it, broadcast a
//! notice; keep clear of teammates as MissionLab's NMC mission does) on an open sea whose size
//! grows with the team (constant density), the radio losing 5% of messages.
//!
//! Run: `cargo bench -p armada-sim --bench steps` (add `-- --quick` for a short run).

// A benchmark prints its figures, and stops loudly if its fixed inputs were wrong.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

use armada_mission::fsa::Mission;
use armada_mission::team::{Robot, Sensor, Team, VehicleType};
use armada_sim::map::Map;
use armada_sim::scenario::{CommsSpec, MineSpec, Scenario};
use armada_sim::world::World;
use std::time::Instant;

const MISSION: &str = r#"
kind = "mission"
name = "bench"
[[robot]]
id = "ROBOT"
[robot.fsa]
start = "Sweep"
[[robot.fsa.state]]
id = "Sweep"
behavior = "Wander"
params = { wander_gain = 1.0, wander_persistence = 20.0 }
[[robot.fsa.state]]
id = "Close"
behavior = "MoveToward"
params = { Objects = "Mines" }
[[robot.fsa.state]]
id = "Work"
behavior = "Neutralize"
params = { Objects = "Mines", duration = 5.0 }
[[robot.fsa.state]]
id = "Tell"
behavior = "NotifyRobots"
params = { notify_message = "Mine cleared." }
[[robot.fsa.state]]
id = "Spread"
behavior = "MoveAway"
params = { Objects = "Friendly_Robots", avoid_objects_sphere = 60.0, avoid_objects_safety_margin = 10.0 }
[[robot.fsa.transition]]
from = "Sweep"
to = "Close"
trigger = "Detect"
params = { Objects = "Mines" }
[[robot.fsa.transition]]
from = "Sweep"
to = "Spread"
trigger = "Near"
params = { Objects = "Friendly_Robots", Distance = 30.0 }
[[robot.fsa.transition]]
from = "Spread"
to = "Sweep"
trigger = "AwayFrom"
params = { Objects = "Friendly_Robots", Distance = 40.0 }
[[robot.fsa.transition]]
from = "Close"
to = "Work"
trigger = "Near"
params = { Objects = "Mines", Distance = 8.0 }
[[robot.fsa.transition]]
from = "Close"
to = "Sweep"
trigger = "NotDetected"
params = { Objects = "Mines" }
[[robot.fsa.transition]]
from = "Work"
to = "Tell"
trigger = "Wait"
params = { Delay = 6.0 }
[[robot.fsa.transition]]
from = "Tell"
to = "Sweep"
trigger = "MessageSent"
"#;

fn scenario(n: usize) -> Scenario {
    // About 100 x 100 of sea per robot, and a mine for every two robots.
    let side = (n as f64).sqrt() * 100.0 + 200.0;
    let template = Mission::from_toml(MISSION).unwrap();
    let mut mission = Mission::new("bench");
    let mut team = Team::default();
    let mut mines = Vec::new();
    let mut h: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..n {
        let id = format!("r{i}");
        let mut r = Robot::new(
            &id,
            VehicleType::Usv,
            [100.0 + next() * (side - 200.0), 100.0 + next() * (side - 200.0)],
        );
        r.sensors = vec![Sensor::Sonar, Sensor::Radar];
        r.comms_range = Some(250.0);
        team.robots.push(r);
        let mut rm = template.robots[0].clone();
        rm.id = id;
        mission.robots.push(rm);
    }
    for i in 0..n / 2 {
        mines.push(MineSpec { id: format!("m{i}"), position: [next() * side, next() * side] });
    }
    Scenario {
        name: format!("bench-{n}"),
        map: Map::open("bench", side, side),
        mines,
        team,
        mission,
        lesion: false,
        vessels: vec![],
        objects: vec![],
        tasks: vec![],
        faults: vec![],
        fault_rate: 0.0,
        comms: CommsSpec { loss: 0.05, latency: 0.5 },
        time_limit: 1e9,
        dt: 0.5,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    // `--only N` measures one team size (for profiling).
    let only: Option<usize> =
        args.iter().position(|a| a == "--only").and_then(|i| args.get(i + 1)).and_then(|n| n.parse().ok());
    println!(
        "robots  runs x steps  robot-steps/s  (one core; {} mode)",
        if quick { "quick" } else { "full" }
    );
    let mut rates = Vec::new();
    for n in [10usize, 100, 1000].into_iter().filter(|n| only.is_none_or(|o| o == *n)) {
        // Every size runs the same stretch of simulated time (the same phases of the mission:
        // mines found and cleared early, wandering after), repeated on fresh worlds until the
        // robot-steps reach the target.
        let steps = if quick { 400 } else { 2000 };
        let target = if quick { 400_000 } else { 4_000_000 };
        let runs = (target / (n * steps)).max(1);
        let mut trace = Vec::new();
        let mut secs = 0.0;
        for run in 0..runs {
            let mut world = World::new(scenario(n), run as u64 + 1).unwrap();
            let start = Instant::now();
            for _ in 0..steps {
                world.step(&mut trace, false);
                trace.clear();
            }
            secs += start.elapsed().as_secs_f64();
        }
        let rate = (runs * steps * n) as f64 / secs;
        rates.push((n, rate));
        println!("{n:>6}  {runs:>4} x {steps:<5}  {rate:>13.0}");
    }
    let per = |n: usize| rates.iter().find(|(m, _)| *m == n).map(|(_, r)| *r).unwrap_or(0.0);
    println!(
        "growth: the rate at 1,000 robots is {:.2} of the rate at 100 (1.00 = linear cost)",
        per(1000) / per(100)
    );
}
