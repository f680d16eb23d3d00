//! The world's phases one at a time, on small worlds built here: the radio's range, latency and
//! order; faults; motion against land, the map's edge and an empty tank; work that keeps a
//! robot still; the tasks' goals and who gets the credit.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use super::radio::InFlight;
use super::*;
use crate::map::{Land, Map};
use crate::remote::Carried;
use crate::scenario::{CommsSpec, FaultSpec, MineSpec, TaskGoal, TaskSpec, VesselSpec};
use armada_mission::fsa::Mission;
use armada_mission::team::Team;
use armada_runtime::world::{Action, Command, Fault, Notice};

/// A robot's FSA that stands by for ever (a state with no way out would end it).
fn standing_by(id: &str) -> String {
    format!(
        "[[robot]]\nid = \"{id}\"\n[robot.fsa]\nstart = \"Idle\"\n[[robot.fsa.state]]\nid = \"Idle\"\nbehavior = \"Stop\"\n\
         [[robot.fsa.transition]]\nfrom = \"Idle\"\nto = \"Idle\"\ntrigger = \"Never\"\n"
    )
}

/// A world on an open 1,000 x 1,000 sea with the team `team` (a team file's TOML), every robot
/// standing by.
fn world_of(team: &str, edit: impl FnOnce(&mut Scenario)) -> World {
    let team = Team::from_toml(team).unwrap();
    let mut mission = String::from("kind = \"mission\"\nname = \"test\"\n");
    for r in &team.robots {
        mission.push_str(&standing_by(&r.id));
    }
    let mut scenario = Scenario {
        name: "test".into(),
        map: Map::open("test", 1000.0, 1000.0),
        mines: Vec::new(),
        team,
        mission: Mission::from_toml(&mission).unwrap(),
        lesion: false,
        vessels: Vec::new(),
        objects: Vec::new(),
        tasks: Vec::new(),
        faults: Vec::new(),
        fault_rate: 0.0,
        comms: CommsSpec::default(),
        time_limit: 100.0,
        dt: 0.5,
    };
    edit(&mut scenario);
    World::new(scenario, 7).unwrap()
}

const TWO_BOATS: &str = "[[robot]]\nid = \"a\"\nvehicle = \"USV\"\nposition = [100.0, 100.0]\nmax_speed = 10.0\ncomms_range = 200.0\n\
    [[robot]]\nid = \"b\"\nvehicle = \"USV\"\nposition = [250.0, 100.0]\nmax_speed = 10.0\nsensors = [\"SONAR\"]\n";

fn notice(text: &str) -> Carried<Notice> {
    Carried::Here(Notice { from: "a".into(), text: text.into(), object: None })
}

/// Vessel "v", moored at `at`.
fn moored_vessel(at: [f64; 2]) -> VesselSpec {
    VesselSpec {
        id: "v".into(),
        class: "Enemy_Vessel".into(),
        route: vec![at],
        speed: 0.0,
        depart: 0.0,
        looping: false,
    }
}

/// A task "t" to track vessel "v" from within 50 for 10 s, by `by` if given.
fn track_task(by: Option<&str>) -> TaskSpec {
    let goal = TaskGoal::Track { vessel: "v".into(), distance: 50.0, duration: 10.0 };
    TaskSpec { id: "t".into(), goal, by: by.map(String::from) }
}

fn go(velocity: Vec2) -> Command {
    Command { velocity, actions: Vec::new() }
}

#[test]
fn messages_in_flight_arrive_in_the_order_sent_once_due() {
    let mut q: InFlight<u32> = InFlight::default();
    q.push(2.0, 0, Carried::Here(1));
    q.push(1.0, 1, Carried::Here(2));
    q.push(2.0, 2, Carried::Here(3));
    let mut got = Vec::new();
    q.deliver_due(1.0, |to, m| got.push((to, matches!(m, Carried::Here(2)))));
    assert_eq!(got, vec![(1, true)]);
    assert_eq!(q.len(), 2);
    let mut order = Vec::new();
    q.deliver_due(2.0, |to, _| order.push(to));
    assert_eq!(order, vec![0, 2]);
    assert_eq!(q.len(), 0);
}

#[test]
fn a_notice_reaches_a_robot_in_radio_range_after_the_latency() {
    let mut w = world_of(TWO_BOATS, |s| s.comms.latency = 1.0);
    w.index_robots();
    w.send(0, notice("hello"));
    assert_eq!(w.radio.sent, 1);
    w.deliver_due();
    assert!(w.robots[1].inbox.is_empty(), "delivered before its latency");
    w.time = 1.0;
    w.deliver_due();
    assert_eq!(w.robots[1].inbox.len(), 1);
    assert_eq!(w.robots[1].inbox[0].text, "hello");
}

#[test]
fn a_notice_beyond_the_senders_radio_range_is_not_sent() {
    let mut w = world_of(TWO_BOATS, |_| {});
    w.robots[1].position = Vec2::new(400.0, 100.0); // 300 away; a's radio reaches 200
    w.index_robots();
    w.send(0, notice("hello"));
    w.deliver_due();
    assert_eq!(w.radio.sent, 0);
    assert!(w.robots[1].inbox.is_empty());
}

#[test]
fn a_radio_that_always_loses_counts_every_transmission_lost() {
    let mut w = world_of(TWO_BOATS, |s| s.comms.loss = 1.0);
    w.index_robots();
    w.send(0, notice("hello"));
    w.send(1, notice("again"));
    w.deliver_due();
    assert_eq!((w.radio.sent, w.radio.lost), (2, 2));
    assert!(w.robots[0].inbox.is_empty() && w.robots[1].inbox.is_empty());
}

#[test]
fn a_scheduled_fault_strikes_once_and_a_sensor_fault_takes_the_sensor_out() {
    let mut w = world_of(TWO_BOATS, |s| {
        for at in [0.0, 0.0, 5.0] {
            s.faults.push(FaultSpec { robot: "b".into(), at, kind: "sensor:SONAR".into() });
        }
    });
    let mut trace = Vec::new();
    w.strike_faults(&mut trace);
    assert_eq!(w.robots[1].faults, vec![Fault::Sensor("SONAR".into())]);
    assert!(w.robots[1].sensors.is_empty());
    assert_eq!(trace.len(), 1, "{trace:?}");
    assert_eq!(w.fault_next, 2, "the fault due at 5 s waits");
}

#[test]
fn a_boat_driven_into_land_slides_along_the_free_axis() {
    let mut w = world_of(TWO_BOATS, |s| {
        s.map.land.push(Land::Box { min: Vec2::new(0.0, 105.0), max: Vec2::new(1000.0, 1000.0) });
    });
    // North-east at 10/s for 1 s: north is land, so only the eastward part is taken.
    w.drive(0, Vec2::new(8.0, 6.0), 1.0);
    assert_eq!(w.robots[0].position, Vec2::new(108.0, 100.0));
    assert_eq!(w.robots[0].distance, 8.0);
}

#[test]
fn a_command_faster_than_the_robot_is_capped_at_its_top_speed() {
    let mut w = world_of(TWO_BOATS, |_| {});
    w.drive(0, Vec2::new(40.0, 0.0), 0.5);
    assert_eq!(w.robots[0].position, Vec2::new(105.0, 100.0));
}

#[test]
fn a_robot_whose_drive_failed_does_not_move() {
    let mut w = world_of(TWO_BOATS, |_| {});
    w.robots[0].faults.push(Fault::Drive);
    w.drive(0, Vec2::new(5.0, 0.0), 1.0);
    assert_eq!(w.robots[0].position, Vec2::new(100.0, 100.0));
}

#[test]
fn a_robot_that_runs_dry_is_lost_and_the_trace_says_so() {
    let mut w = world_of(TWO_BOATS, |_| {});
    w.robots[0].fuel = 0.0005;
    w.robots[0].faults.push(Fault::FuelLeak);
    let mut trace = Vec::new();
    w.apply(0, &go(Vec2::ZERO), 0.5, &mut trace);
    assert_eq!(w.robots[0].status, Status::Lost { reason: "out of fuel".into() });
    assert_eq!(w.robots[0].fuel, 0.0);
    assert_eq!(trace, vec![TraceRecord::World { t: 0.0, what: "lost: a (out of fuel)".into() }]);
}

#[test]
fn neutralising_with_a_duration_keeps_the_robot_still_until_the_mine_is_done() {
    let mut w = world_of(TWO_BOATS, |s| s.mines.push(MineSpec { id: "m1".into(), position: [102.0, 100.0] }));
    let mut trace = Vec::new();
    let work = Command {
        velocity: Vec2::ZERO,
        actions: vec![Action::Neutralize { object: "m1".into(), duration: 2.0 }],
    };
    w.apply(0, &work, 0.5, &mut trace);
    assert!(!w.mines[0].neutralized);
    w.apply(0, &go(Vec2::new(5.0, 0.0)), 0.5, &mut trace);
    assert_eq!(w.robots[0].position, Vec2::new(100.0, 100.0), "it moved while at work");
    w.time = 2.0;
    w.apply(0, &go(Vec2::ZERO), 0.5, &mut trace);
    assert!(w.mines[0].neutralized);
    assert_eq!(w.mines[0].neutralized_by, Some(0));
    assert_eq!(trace, vec![TraceRecord::World { t: 2.0, what: "neutralized: m1 by a".into() }]);
}

#[test]
fn an_intercept_is_done_by_the_robot_within_reach_and_the_vessel_stops() {
    let mut w = world_of(TWO_BOATS, |s| {
        s.vessels.push(VesselSpec {
            id: "v".into(),
            class: "Enemy_Vessel".into(),
            route: vec![[260.0, 100.0], [900.0, 100.0]],
            speed: 5.0,
            depart: 0.0,
            looping: false,
        });
        s.tasks.push(TaskSpec {
            id: "t".into(),
            goal: TaskGoal::Intercept { vessel: "v".into(), distance: 20.0 },
            by: None,
        });
    });
    let mut trace = Vec::new();
    w.check_tasks(&mut trace);
    assert_eq!(w.tasks[0].status, TaskStatus::Done { at: 0.0, robot: "b".into() });
    assert!(w.vessels[0].stopped);
}

#[test]
fn a_task_for_a_named_robot_is_not_done_by_another() {
    let mut w = world_of(TWO_BOATS, |s| {
        let goal = TaskGoal::Reach { point: [100.0, 100.0], radius: 5.0, robot: None };
        s.tasks.push(TaskSpec { id: "t".into(), goal, by: Some("b".into()) });
    });
    let mut trace = Vec::new();
    w.check_tasks(&mut trace);
    assert_eq!(w.tasks[0].status, TaskStatus::Open);
    w.robots[1].position = Vec2::new(101.0, 100.0);
    w.check_tasks(&mut trace);
    assert_eq!(w.tasks[0].status, TaskStatus::Done { at: 0.0, robot: "b".into() });
}

#[test]
fn the_robot_keeping_watch_keeps_the_credit_while_it_stays_close() {
    let mut w = world_of(TWO_BOATS, |s| {
        s.vessels.push(moored_vessel([240.0, 100.0]));
        s.tasks.push(track_task(None));
    });
    let mut trace = Vec::new();
    // b (second in the team) starts the watch; a then comes as close, but b keeps it.
    w.check_tasks(&mut trace);
    w.robots[0].position = Vec2::new(230.0, 100.0);
    for t in [5.0, 10.0] {
        w.time = t;
        w.check_tasks(&mut trace);
    }
    assert_eq!(w.tasks[0].status, TaskStatus::Done { at: 10.0, robot: "b".into() });
}

#[test]
fn a_watch_broken_off_starts_again() {
    let mut w = world_of(TWO_BOATS, |s| {
        s.vessels.push(moored_vessel([240.0, 100.0]));
        s.tasks.push(track_task(Some("b")));
    });
    let mut trace = Vec::new();
    w.check_tasks(&mut trace);
    w.time = 6.0;
    w.robots[1].position = Vec2::new(500.0, 100.0);
    w.check_tasks(&mut trace);
    w.robots[1].position = Vec2::new(250.0, 100.0);
    for t in [7.0, 12.0, 16.0] {
        w.time = t;
        w.check_tasks(&mut trace);
    }
    assert_eq!(w.tasks[0].status, TaskStatus::Open, "the watch began again at 7 s");
    w.time = 17.0;
    w.check_tasks(&mut trace);
    assert_eq!(w.tasks[0].status, TaskStatus::Done { at: 17.0, robot: "b".into() });
}

#[test]
fn a_leader_hears_of_the_mines_its_teammates_in_radio_reach_find() {
    let team = format!(
        "{TWO_BOATS}[[robot]]\nid = \"c2\"\nvehicle = \"UAV\"\nposition = [200.0, 150.0]\nleader = true\n"
    );
    let mut w = world_of(&team, |s| {
        s.mines.push(MineSpec { id: "near-b".into(), position: [260.0, 100.0] });
        s.mines.push(MineSpec { id: "far".into(), position: [900.0, 900.0] });
    });
    w.gather_reports();
    assert_eq!(w.robots[2].reported_mines, vec![0]);
    w.mines[0].neutralized = true;
    w.gather_reports();
    assert!(w.robots[2].reported_mines.is_empty(), "a neutralised mine leaves the picture");
}

#[test]
fn a_run_is_the_same_for_the_same_seed() {
    let make = || {
        world_of(TWO_BOATS, |s| {
            s.fault_rate = 0.05;
            s.comms.loss = 0.3;
        })
    };
    let run = |mut w: World| {
        let mut trace = Vec::new();
        while !w.is_over() {
            w.step(&mut trace, true);
        }
        (w.finish(), trace)
    };
    assert_eq!(run(make()), run(make()));
}
