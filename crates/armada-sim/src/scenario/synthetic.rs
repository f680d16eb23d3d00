//! A synthetic rehearsal for benchmarks: `n` surface robots each running a
//! search-and-neutralise FSA (wander with sonar, close on a mine, neutralise it, broadcast a
//! notice; keep clear of teammates as MissionLab's NMC mission does) on an open sea whose size
//! grows with the team (constant density: about 100 x 100 per robot, a mine for every two),
//! the radio losing 5% of messages. The same scenario for the same `n`.

use crate::map::Map;
use crate::scenario::{CommsSpec, MineSpec, Scenario};
use armada_mission::fsa::Mission;
use armada_mission::team::{Robot, Sensor, Team, VehicleType};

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

/// The sweep scenario for a team of `n` robots.
pub fn sweep(n: usize) -> Scenario {
    // About 100 x 100 of sea per robot, and a mine for every two robots.
    let side = (n as f64).sqrt() * 100.0 + 200.0;
    let template = match Mission::from_toml(MISSION) {
        Ok(m) => m,
        // A fixed text, checked by this module's test.
        Err(e) => unreachable!("the sweep mission parses: {e}"),
    };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;

    #[test]
    fn the_sweep_runs_and_is_the_same_for_the_same_size() {
        let s = sweep(10);
        assert_eq!(s.team.robots.len(), 10);
        assert_eq!(s.mines.len(), 5);
        assert_eq!(format!("{s:?}"), format!("{:?}", sweep(10)));
        let mut world = World::new(s, 1).unwrap();
        let mut trace = Vec::new();
        for _ in 0..20 {
            world.step(&mut trace, false);
        }
        assert!(!trace.is_empty());
    }
}
