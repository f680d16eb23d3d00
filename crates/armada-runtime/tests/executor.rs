//! The executor on its own: each behaviour and trigger, sub-FSAs, determinism, and a real
//! MissionLab mission run end to end, on a point-mass body stepped in fixed time.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_mission::cdl;
use armada_mission::fsa::Mission;
use armada_runtime::world::{Action, Body, Command, Comms, Fault, Interest, Notice, Perception, Seen};
use armada_runtime::{Event, Executor, RuntimeError, Vec2};

/// A point-mass robot and the objects around it.
struct TestWorld {
    pos: Vec2,
    heading: f64,
    speed: f64,
    fuel: f64,
    stuck: bool,
    faults: Vec<Fault>,
    objects: Vec<Seen>,
    obstacles: Vec<(Vec2, f64)>,
    sense_range: f64,
    dt: f64,
    last: Command,
    actions: Vec<Action>,
}

impl TestWorld {
    fn at(x: f64, y: f64) -> Self {
        TestWorld {
            pos: Vec2::new(x, y),
            heading: 0.0,
            speed: 5.0,
            fuel: 1.0,
            stuck: false,
            faults: vec![],
            objects: vec![],
            obstacles: vec![],
            sense_range: 1e9,
            dt: 0.1,
            last: Command::default(),
            actions: vec![],
        }
    }

    fn object(mut self, class: &str, id: &str, x: f64, y: f64, vx: f64, vy: f64) -> Self {
        self.objects.push(Seen {
            class: class.into(),
            id: id.into(),
            position: Vec2::new(x, y),
            velocity: Vec2::new(vx, vy),
        });
        self
    }
}

impl Body for TestWorld {
    fn perceive(&mut self, _interest: &Interest, into: &mut Perception) {
        let mut objects: Vec<Seen> =
            self.objects.iter().filter(|o| o.position.dist(self.pos) <= self.sense_range).cloned().collect();
        objects.sort_by(|a, b| a.position.dist(self.pos).total_cmp(&b.position.dist(self.pos)));
        *into = Perception {
            dt: self.dt,
            position: self.pos,
            heading: self.heading,
            max_speed: self.speed,
            fuel: self.fuel,
            objects,
            obstacles: self.obstacles.clone(),
            holding: None,
            test_results: vec![],
            faults: self.faults.clone(),
        };
    }

    fn act(&mut self, command: &Command) {
        assert!(command.velocity.len() <= self.speed + 1e-9, "never faster than the top speed");
        if !self.stuck {
            self.pos += command.velocity * self.dt;
        }
        if command.velocity.len() > 1e-9 {
            self.heading = command.velocity.heading();
        }
        for o in &mut self.objects {
            o.position += o.velocity * self.dt;
        }
        self.actions.extend(command.actions.iter().cloned());
        self.last = command.clone();
    }
}

#[derive(Default)]
struct Radio {
    inbox: Vec<Notice>,
    sent: Vec<Notice>,
}

impl Comms for Radio {
    fn broadcast(&mut self, notice: Notice) {
        self.sent.push(notice);
    }
    fn receive(&mut self) -> Vec<Notice> {
        std::mem::take(&mut self.inbox)
    }
    fn send_cnp(&mut self, _: armada_cnp::Message) {}
    fn receive_cnp(&mut self) -> Vec<armada_cnp::Message> {
        Vec::new()
    }
}

fn mission(fsa_toml: &str) -> Mission {
    let text = format!("kind = \"mission\"\nname = \"t\"\n\n[[robot]]\nid = \"r\"\n\n{fsa_toml}");
    Mission::from_toml(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Runs until the robot finishes or `until` seconds pass; returns the entered states in order.
fn run(exec: &mut Executor, world: &mut TestWorld, radio: &mut Radio, until: f64) -> (Vec<String>, f64) {
    let mut entered = Vec::new();
    let mut t = 0.0;
    while t <= until && !exec.is_finished() {
        for e in exec.tick(t, world, radio) {
            if let Event::Entered { state, .. } = e {
                entered.push(state);
            }
        }
        t += world.dt;
    }
    (entered, t)
}

const GOTO: &str = r#"
[robot.fsa]
start = "Start"
[[robot.fsa.state]]
id = "Start"
behavior = "Stop"
[[robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [30.0, 40.0], Goal_Tolerance = 1.0 }
[[robot.fsa.state]]
id = "Done"
behavior = "Stop"
[[robot.fsa.transition]]
from = "Start"
to = "Go"
trigger = "Immediate"
[[robot.fsa.transition]]
from = "Go"
to = "Done"
trigger = "AtGoal"
params = { Goal_Location = [30.0, 40.0], Goal_Tolerance = 1.0 }
"#;

#[test]
fn goto_reaches_the_goal_at_top_speed_and_at_goal_fires() {
    let mut exec = Executor::new(&mission(GOTO), "r", 1).unwrap();
    let (mut world, mut radio) = (TestWorld::at(0.0, 0.0), Radio::default());
    let (entered, t) = run(&mut exec, &mut world, &mut radio, 100.0);
    assert_eq!(entered, ["Start", "Go", "Done"]);
    assert!(world.pos.dist(Vec2::new(30.0, 40.0)) <= 1.0);
    // 50 units at 5 per second: 10 seconds, less the 1-unit tolerance.
    assert!((9.5..10.5).contains(&t), "{t}");
    assert!(exec.is_finished());
}

#[test]
fn max_velocity_caps_the_speed() {
    let mut m = mission(GOTO);
    m.globals.insert("MaxVelocity".into(), armada_mission::Value::Float(2.0));
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let (mut world, mut radio) = (TestWorld::at(0.0, 0.0), Radio::default());
    exec.tick(0.0, &mut world, &mut radio);
    assert!((world.last.velocity.len() - 2.0).abs() < 1e-9, "{:?}", world.last.velocity);
}

#[test]
fn obstacles_push_the_robot_aside() {
    let mut exec = Executor::new(&mission(GOTO), "r", 1).unwrap();
    let (mut world, mut radio) = (TestWorld::at(0.0, 0.0), Radio::default());
    // An obstacle on the straight line, just ahead: the robot must not go through it.
    world.obstacles.push((Vec2::new(3.0, 4.0), 0.5));
    let mut closest = f64::INFINITY;
    let mut t = 0.0;
    while t < 30.0 && !exec.is_finished() {
        exec.tick(t, &mut world, &mut radio);
        closest = closest.min(world.pos.dist(Vec2::new(3.0, 4.0)) - 0.5);
        t += 0.1;
    }
    assert!(closest > 0.0, "the robot entered the obstacle: {closest}");
}

fn one_step(state: &str, trigger: &str, trigger_params: &str) -> Mission {
    mission(&format!(
        r#"
[robot.fsa]
start = "A"
[[robot.fsa.state]]
id = "A"
{state}
[[robot.fsa.state]]
id = "B"
behavior = "Stop"
[[robot.fsa.transition]]
from = "A"
to = "B"
trigger = "{trigger}"
params = {{ {trigger_params} }}
"#
    ))
}

/// The time at which the robot leaves state A for B.
fn leaves_at(m: &Mission, world: &mut TestWorld, radio: &mut Radio, until: f64) -> Option<f64> {
    let mut exec = Executor::new(m, "r", 7).unwrap();
    let mut t = 0.0;
    while t <= until {
        for e in exec.tick(t, world, radio) {
            if matches!(&e, Event::Entered { state, .. } if state == "B") {
                return Some(t);
            }
        }
        t += world.dt;
    }
    None
}

#[test]
fn wait_holds_after_its_delay() {
    let m = one_step("behavior = \"Stop\"", "Wait", "Delay = 2.0");
    let t = leaves_at(&m, &mut TestWorld::at(0.0, 0.0), &mut Radio::default(), 10.0).unwrap();
    assert!((t - 2.0).abs() < 1e-6, "{t}");
}

#[test]
fn never_never_holds() {
    let m = one_step("behavior = \"Stop\"", "Never", "");
    assert_eq!(leaves_at(&m, &mut TestWorld::at(0.0, 0.0), &mut Radio::default(), 5.0), None);
}

#[test]
fn move_toward_a_mine_until_near() {
    let m = one_step(
        "behavior = \"MoveToward\"\nparams = { Objects = \"Mines\" }",
        "Near",
        "Objects = \"Mines\", Distance = 20.0",
    );
    let mut world = TestWorld::at(0.0, 0.0).object("Mine", "m1", 100.0, 0.0, 0.0, 0.0);
    let t = leaves_at(&m, &mut world, &mut Radio::default(), 60.0).unwrap();
    assert!((15.5..16.5).contains(&t), "80 units at 5 per second: {t}");
}

#[test]
fn detect_and_not_detected_follow_the_sensor() {
    let m =
        one_step("behavior = \"LookFor\"\nparams = { Objects = \"Mines\" }", "Detect", "Objects = \"Mines\"");
    let mut world = TestWorld::at(0.0, 0.0).object("Mine", "m1", 50.0, 0.0, 0.0, 0.0);
    world.sense_range = 10.0;
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 5.0), None, "out of sensor range");
    world.sense_range = 60.0;
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 5.0), Some(0.0));
    let m = one_step("behavior = \"Stop\"", "NotDetected", "Objects = \"Mines\"");
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 5.0), None);
}

#[test]
fn move_away_until_away_from() {
    let m = one_step(
        "behavior = \"MoveAway\"\nparams = { Objects = \"Friendly_Robots\", avoid_objects_sphere = 100.0, avoid_objects_safety_margin = 10.0 }",
        "AwayFrom",
        "Objects = \"Friendly_Robots\", Distance = 60.0",
    );
    let mut world = TestWorld::at(0.0, 0.0).object("Friendly_Robot", "usv2", 20.0, 0.0, 0.0, 0.0);
    let t = leaves_at(&m, &mut world, &mut Radio::default(), 60.0).unwrap();
    assert!(world.pos.x < -39.0, "it moved away, west: {:?} at {t}", world.pos);
}

#[test]
fn intercept_meets_a_crossing_vessel() {
    let m = one_step(
        "behavior = \"Intercept\"\nparams = { Objects = \"Enemies\", wander_gain = 0.0 }",
        "Near",
        "Objects = \"Enemies\", Distance = 2.0",
    );
    // The vessel crosses at 3 units/s, 100 north; a pursuer at 5 meets it in 25 s if it aims
    // ahead, and later (or never) if it chases the vessel's current position.
    let mut world = TestWorld::at(0.0, 0.0).object("Enemy", "v1", 0.0, 100.0, 3.0, 0.0);
    let t = leaves_at(&m, &mut world, &mut Radio::default(), 60.0).unwrap();
    assert!((24.0..25.5).contains(&t), "{t}");
}

#[test]
fn follow_keeps_its_stand_off() {
    let m =
        one_step("behavior = \"Follow\"\nparams = { Objects = \"Enemies\", stand_off = 20.0 }", "Never", "");
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let mut world = TestWorld::at(0.0, 0.0).object("Enemy", "v1", 50.0, 0.0, 2.0, 0.0);
    let mut radio = Radio::default();
    for i in 0..600 {
        exec.tick(f64::from(i) * 0.1, &mut world, &mut radio);
    }
    let gap = world.pos.dist(world.objects[0].position);
    assert!((18.0..22.0).contains(&gap), "gap {gap}");
}

#[test]
fn a_survey_sweeps_its_area_and_completes() {
    let m = one_step(
        "behavior = \"Survey\"\nparams = { Area = [[0, 0], [60, 0], [60, 30], [0, 30]], lane_spacing = 20.0 }",
        "SurveyComplete",
        "",
    );
    let mut world = TestWorld::at(0.0, 0.0);
    world.speed = 10.0;
    let t = leaves_at(&m, &mut world, &mut Radio::default(), 100.0).unwrap();
    // Three lanes of 30 plus two crossings of 20 and the approach: about 130 units at 10/s.
    assert!((11.0..16.0).contains(&t), "{t}");
}

#[test]
fn loiter_circles_at_its_radius() {
    let m = one_step("behavior = \"Loiter\"\nparams = { Center = [0, 0], radius = 30.0 }", "Never", "");
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let (mut world, mut radio) = (TestWorld::at(30.0, 0.0), Radio::default());
    let mut headings = Vec::new();
    for i in 0..400 {
        exec.tick(f64::from(i) * 0.1, &mut world, &mut radio);
        let r = world.pos.len();
        assert!((27.0..33.0).contains(&r), "radius {r} at step {i}");
        headings.push(world.heading);
    }
    assert!(headings.iter().any(|h| *h < 90.0) && headings.iter().any(|h| *h > 270.0), "it goes round");
}

#[test]
fn no_progress_holds_when_the_robot_is_stuck() {
    let m = one_step(
        "behavior = \"GoTo\"\nparams = { Goal_Location = [100.0, 0.0] }",
        "NoProgress",
        "Distance = 1.0, Delay = 5.0",
    );
    let mut world = TestWorld::at(0.0, 0.0);
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 8.0), None, "moving: no trigger");
    let mut stuck = TestWorld::at(0.0, 0.0);
    stuck.stuck = true;
    let t = leaves_at(&m, &mut stuck, &mut Radio::default(), 8.0).unwrap();
    assert!((t - 5.0).abs() < 0.15, "{t}");
}

#[test]
fn moved_distance_fuel_low_and_faults() {
    let m =
        one_step("behavior = \"MoveAhead\"\nparams = { heading = 90.0 }", "MovedDistance", "Distance = 10.0");
    let mut world = TestWorld::at(0.0, 0.0);
    let t = leaves_at(&m, &mut world, &mut Radio::default(), 10.0).unwrap();
    assert!((1.9..2.1).contains(&t), "{t}");
    assert!(world.pos.x > 9.0 && world.pos.y.abs() < 1e-6, "heading 90 is east: {:?}", world.pos);
    let m = one_step("behavior = \"Stop\"", "FuelLow", "fuel_fraction = 0.25");
    let mut world = TestWorld::at(0.0, 0.0);
    world.fuel = 0.3;
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 1.0), None);
    world.fuel = 0.2;
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 1.0), Some(0.0));
    let m = one_step("behavior = \"Stop\"", "FaultDetected", "");
    let mut world = TestWorld::at(0.0, 0.0);
    world.faults.push(Fault::Sensor("SONAR".into()));
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 1.0), Some(0.0));
}

#[test]
fn notify_robots_broadcasts_once_then_message_sent_fires() {
    let m = one_step(
        "behavior = \"NotifyRobots\"\nparams = { notify_message = \"Enemy stop.\" }",
        "MessageSent",
        "",
    );
    let mut radio = Radio::default();
    let t = leaves_at(&m, &mut TestWorld::at(0.0, 0.0), &mut radio, 5.0).unwrap();
    assert_eq!(t, 0.1, "sent in the first tick, seen in the next");
    assert_eq!(radio.sent.len(), 1);
    assert_eq!(radio.sent[0].text, "Enemy stop.");
}

#[test]
fn alerts_are_raised_once() {
    let m = one_step(
        "behavior = \"Alert\"\nparams = { alert_subject = \"Mine\", alert_message = \"found\" }",
        "Alerted",
        "",
    );
    let mut world = TestWorld::at(0.0, 0.0);
    leaves_at(&m, &mut world, &mut Radio::default(), 5.0).unwrap();
    assert_eq!(world.actions, [Action::Alert { subject: "Mine".into(), message: "found".into() }]);
}

#[test]
fn notified_takes_the_matching_notice_only() {
    let m = one_step("behavior = \"Stop\"", "Notified", "notify_message = \"Intercept.\"");
    let mut radio = Radio::default();
    radio.inbox.push(Notice { from: "leader".into(), text: "Hold.".into(), object: None });
    assert_eq!(leaves_at(&m, &mut TestWorld::at(0.0, 0.0), &mut radio, 1.0), None);
    radio.inbox.push(Notice { from: "leader".into(), text: "Intercept.".into(), object: None });
    assert_eq!(leaves_at(&m, &mut TestWorld::at(0.0, 0.0), &mut radio, 1.0), Some(0.0));
}

#[test]
fn a_sub_fsa_runs_inside_its_state_and_task_exited_fires_at_its_end() {
    let m = mission(
        r#"
[robot.fsa]
start = "Work"
[[robot.fsa.state]]
id = "Work"
behavior = "StartSubMission"
run = "errand"
[[robot.fsa.state]]
id = "Home"
behavior = "Stop"
[[robot.fsa.transition]]
from = "Work"
to = "Home"
trigger = "TaskExited"

[sub_fsa.errand]
start = "Go"
[[sub_fsa.errand.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [10.0, 0.0] }
[[sub_fsa.errand.state]]
id = "There"
behavior = "Stop"
[[sub_fsa.errand.transition]]
from = "Go"
to = "There"
trigger = "AtGoal"
params = { Goal_Location = [10.0, 0.0] }
"#,
    );
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let (mut world, mut radio) = (TestWorld::at(0.0, 0.0), Radio::default());
    exec.tick(0.0, &mut world, &mut radio);
    assert_eq!(exec.state_path(), ["Work", "Go"]);
    let (entered, _) = run(&mut exec, &mut world, &mut radio, 10.0);
    assert_eq!(entered, ["There", "Home"]);
    assert_eq!(exec.state_path(), ["Home"]);
    assert!(exec.is_finished());
}

#[test]
fn an_immediate_loop_is_stopped_within_the_tick() {
    let m = mission(
        r#"
[robot.fsa]
start = "A"
[[robot.fsa.state]]
id = "A"
behavior = "Wander"
[[robot.fsa.state]]
id = "B"
behavior = "Wander"
[[robot.fsa.transition]]
from = "A"
to = "B"
trigger = "Immediate"
[[robot.fsa.transition]]
from = "B"
to = "A"
trigger = "Immediate"
"#,
    );
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let events = exec.tick(0.0, &mut TestWorld::at(0.0, 0.0), &mut Radio::default());
    assert!(events.iter().any(|e| matches!(e, Event::HopLimit { .. })));
}

#[test]
fn wander_is_deterministic_for_a_seed() {
    let m = one_step("behavior = \"Wander\"\nparams = { wander_persistence = 1.0 }", "Never", "");
    let path = |seed: u64| {
        let mut exec = Executor::new(&m, "r", seed).unwrap();
        let (mut world, mut radio) = (TestWorld::at(0.0, 0.0), Radio::default());
        (0..200)
            .map(|i| {
                exec.tick(f64::from(i) * 0.1, &mut world, &mut radio);
                world.pos
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(path(3), path(3));
    assert_ne!(path(3), path(4));
}

#[test]
fn missions_it_cannot_run_are_refused_with_the_reason() {
    let bidder =
        cdl::import("bidder", include_str!("../../../../shared/missionlab/sample-type-I-bidder.cdl"))
            .unwrap();
    let err = Executor::new(&bidder, "sample-type-I-bidderRobot1", 1).err().unwrap();
    assert_eq!(
        err.to_string(),
        "robot \"sample-type-I-bidderRobot1\", state \"State2\": CNP_BidOnTask takes part in a Contract Net auction, which needs the runtime design's CNP role"
    );
    assert_eq!(
        Executor::new(&bidder, "nobody", 1).err().unwrap(),
        RuntimeError::UnknownRobot("nobody".into())
    );
    let broken = one_step("behavior = \"Fly\"", "Never", "");
    assert!(matches!(Executor::new(&broken, "r", 1), Err(RuntimeError::Invalid(_))));
}

/// MissionLab's own single-robot intercept mission: wait for "Intercept.", intercept the enemy
/// until within 25, tell the others "Enemy stop.", stop.
#[test]
fn the_missionlab_intercept_mission_runs_end_to_end() {
    let m =
        cdl::import("intercept", include_str!("../../../../shared/missionlab/sample_intercept.cdl")).unwrap();
    let robot = m.robots[0].id.clone();
    let mut exec = Executor::new(&m, &robot, 1).unwrap();
    let mut world = TestWorld::at(0.0, 0.0).object("Enemy", "v1", 200.0, 300.0, -2.0, 0.0);
    let mut radio = Radio::default();
    let (entered, _) = run(&mut exec, &mut world, &mut radio, 5.0);
    assert_eq!(entered, ["Start", "State1"], "waits for the order");
    radio.inbox.push(Notice { from: "leader".into(), text: "Intercept.".into(), object: None });
    let (entered, t) = run(&mut exec, &mut world, &mut radio, 400.0);
    assert_eq!(entered, ["State2", "State3", "State4"]);
    assert!(world.pos.dist(world.objects[0].position) <= 25.0 + 1.0);
    assert_eq!(radio.sent.iter().map(|n| n.text.as_str()).collect::<Vec<_>>(), ["Enemy stop."]);
    assert!(t < 400.0 && exec.is_finished());
}

#[test]
fn an_interrupted_survey_resumes_where_it_left_off() {
    // Every 5 s the sweep is interrupted for 1 s. Started over on each return, a sweep that
    // takes 13 s would never finish; resumed, it finishes in about 13 s plus the pauses.
    let m = mission(
        r#"
[robot.fsa]
start = "Sweep"
[[robot.fsa.state]]
id = "Sweep"
behavior = "Survey"
params = { Area = [[0, 0], [60, 0], [60, 30], [0, 30]], lane_spacing = 20.0 }
[[robot.fsa.state]]
id = "Pause"
behavior = "Stop"
[[robot.fsa.state]]
id = "Done"
behavior = "Stop"
[[robot.fsa.transition]]
from = "Sweep"
to = "Done"
trigger = "SurveyComplete"
[[robot.fsa.transition]]
from = "Sweep"
to = "Pause"
trigger = "Wait"
params = { Delay = 5.0 }
[[robot.fsa.transition]]
from = "Pause"
to = "Sweep"
trigger = "Wait"
params = { Delay = 1.0 }
"#,
    );
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let (mut world, mut radio) = (TestWorld::at(0.0, 0.0), Radio::default());
    world.speed = 10.0;
    let (entered, t) = run(&mut exec, &mut world, &mut radio, 60.0);
    assert_eq!(entered.last().map(String::as_str), Some("Done"), "{entered:?}");
    assert!(t < 20.0, "{t}");
}

#[test]
fn follow_waypoints_visits_them_in_order_and_path_complete_fires() {
    let m = one_step(
        "behavior = \"FollowWaypoints\"\nparams = { Waypoints = [[10, 0], [10, 10], [0, 10]], Goal_Tolerance = 1.0 }",
        "PathComplete",
        "",
    );
    let mut world = TestWorld::at(0.0, 0.0);
    let t = leaves_at(&m, &mut world, &mut Radio::default(), 20.0).unwrap();
    assert!(world.pos.dist(Vec2::new(0.0, 10.0)) <= 1.0, "{:?}", world.pos);
    assert!((5.5..6.5).contains(&t), "three legs of 10 at 5 per second: {t}");
}

#[test]
fn terminate_ends_the_robot_and_terminate_mission_says_so() {
    for (behavior, action) in
        [("Terminate", Action::TerminateRobot), ("TerminateMission", Action::TerminateMission)]
    {
        let m = one_step(&format!("behavior = \"{behavior}\""), "Never", "");
        let mut exec = Executor::new(&m, "r", 1).unwrap();
        let mut world = TestWorld::at(0.0, 0.0);
        let events = exec.tick(0.0, &mut world, &mut Radio::default());
        assert!(exec.is_finished(), "{behavior}");
        assert_eq!(world.actions, [action]);
        assert!(events.iter().any(|e| matches!(e, Event::Finished { state } if state == "A")));
    }
}

#[test]
fn test_object_asks_the_world_and_the_answer_picks_the_transition() {
    let m = mission(
        r#"
[robot.fsa]
start = "Test"
[[robot.fsa.state]]
id = "Test"
behavior = "TestObject"
params = { Objects = "Containers", test = "radiation" }
[[robot.fsa.state]]
id = "Hot"
behavior = "Stop"
[[robot.fsa.state]]
id = "Clean"
behavior = "Stop"
[[robot.fsa.transition]]
from = "Test"
to = "Hot"
trigger = "TestPositive"
[[robot.fsa.transition]]
from = "Test"
to = "Clean"
trigger = "TestNegative"
"#,
    );
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let mut world = TestWorld::at(0.0, 0.0).object("Container", "c1", 3.0, 0.0, 0.0, 0.0);
    let mut radio = Radio::default();
    exec.tick(0.0, &mut world, &mut radio);
    assert_eq!(world.actions, [Action::Test { object: "c1".into(), test: "radiation".into() }]);
    // The world answers: negative.
    struct Answering<'a>(&'a mut TestWorld, bool);
    impl Body for Answering<'_> {
        fn perceive(&mut self, i: &Interest, into: &mut Perception) {
            self.0.perceive(i, into);
            into.test_results = vec![("c1".into(), self.1)];
        }
        fn act(&mut self, c: &Command) {
            self.0.act(c);
        }
    }
    let events = exec.tick(0.1, &mut Answering(&mut world, false), &mut radio);
    assert!(events.iter().any(|e| matches!(e, Event::Entered { state, .. } if state == "Clean")));
}

#[test]
fn about_face_turns_back_and_move_forward_keeps_the_heading() {
    let m = one_step("behavior = \"AboutFace\"", "MovedDistance", "Distance = 1.0");
    let mut world = TestWorld::at(0.0, 0.0);
    world.heading = 90.0;
    leaves_at(&m, &mut world, &mut Radio::default(), 10.0).unwrap();
    assert!(world.pos.x < -0.9, "heading east, it turned west: {:?}", world.pos);
    let m = one_step("behavior = \"MoveForward\"", "MovedDistance", "Distance = 10.0");
    let mut world = TestWorld::at(0.0, 0.0);
    world.heading = 180.0;
    leaves_at(&m, &mut world, &mut Radio::default(), 10.0).unwrap();
    assert!(world.pos.y < -9.0 && world.pos.x.abs() < 1e-6, "south: {:?}", world.pos);
}

#[test]
fn stay_with_escorts_close_and_track_target_holds_while_seen() {
    let m = one_step("behavior = \"StayWith\"\nparams = { Objects = \"Vessels\" }", "Never", "");
    let mut exec = Executor::new(&m, "r", 1).unwrap();
    let mut world = TestWorld::at(0.0, 0.0).object("Vessel", "v", 30.0, 0.0, 0.0, 1.5);
    let mut radio = Radio::default();
    for i in 0..400 {
        exec.tick(f64::from(i) * 0.1, &mut world, &mut radio);
    }
    let gap = world.pos.dist(world.objects[0].position);
    assert!((3.0..7.0).contains(&gap), "an escort keeps close (stand-off 5): {gap}");
    let m = one_step("behavior = \"Stop\"", "TrackTarget", "Objects = \"Vessels\"");
    let mut world = TestWorld::at(0.0, 0.0).object("Vessel", "v", 30.0, 0.0, 0.0, 0.0);
    assert_eq!(leaves_at(&m, &mut world, &mut Radio::default(), 1.0), Some(0.0));
}

#[test]
fn notify_tells_the_operator_and_drop_releases() {
    let m =
        one_step("behavior = \"Notify\"\nparams = { notify_message = \"On station.\" }", "MessageSent", "");
    let mut world = TestWorld::at(0.0, 0.0);
    leaves_at(&m, &mut world, &mut Radio::default(), 1.0).unwrap();
    assert_eq!(world.actions, [Action::NotifyOperator { message: "On station.".into() }]);
    let m =
        one_step("behavior = \"DropObject\"\nparams = { Objects = \"Explosive\" }", "Wait", "Delay = 0.5");
    let mut world = TestWorld::at(0.0, 0.0);
    leaves_at(&m, &mut world, &mut Radio::default(), 1.0).unwrap();
    assert_eq!(world.actions, [Action::Drop]);
}
