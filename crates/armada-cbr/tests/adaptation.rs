//! Adaptation: the task's location, deployment points, target and globals go where the case's
//! slots say; a single-robot case is duplicated for more robots and a larger case trimmed; every
//! change is recorded; every adapted mission still validates clean.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cbr::adapt::{AdaptError, adapt_runtime};
use armada_cbr::{Adaptation, CaseStore, MemoryStore, Query, RobotSlot, Timestamp, adapt};
use armada_mission::fsa::Mission;
use armada_mission::validate_mission;
use armada_mission::value::Value;

fn store() -> MemoryStore {
    MemoryStore::with_builtin(Timestamp(0)).unwrap()
}

fn changes(a: &armada_cbr::Adapted) -> Vec<String> {
    a.changes.iter().map(|c| c.to_string()).collect()
}

fn param<'a>(m: &'a Mission, robot: usize, state: &str, name: &str) -> &'a Value {
    let s = m.robots[robot].fsa.state(state).unwrap_or_else(|| panic!("no state {state}"));
    &s.params[name]
}

fn assert_clean(m: &Mission) {
    let d = validate_mission(m);
    assert!(d.is_empty(), "{d:#?}");
}

#[test]
fn the_tasks_location_and_globals_go_into_the_case_and_every_change_is_recorded() {
    let case = store().get("intercept-air").unwrap();
    let a = Adaptation {
        task_location: Some([410.88, 254.08]),
        max_velocity: Some(10.0),
        aggressiveness: Some(1.0),
        robots: vec![RobotSlot::new("uav1")],
        ..Adaptation::default()
    };
    let out = adapt(&case, &a).unwrap();
    assert_clean(&out.mission);
    let m = &out.mission;
    assert_eq!(m.robots[0].id, "uav1");
    assert_eq!(param(m, 0, "Approach", "Goal_Location"), &Value::point([410.88, 254.08]));
    assert_eq!(m.robots[0].fsa.transitions[2].params["Goal_Location"], Value::point([410.88, 254.08]));
    // MaxVelocity 10 against the case's 5: the cap, and the other speeds doubled.
    assert_eq!(m.robots[0].actuator["max_vel"], Value::Float(10.0));
    assert_eq!(m.robots[0].actuator["base_vel"], Value::Float(5.0));
    assert_eq!(m.robots[0].actuator["cautious_vel"], Value::Float(1.0));
    // Aggressiveness 1 against the default 0.5: goal gains doubled, caution halved.
    assert_eq!(param(m, 0, "Intercept", "intercept_gain"), &Value::Float(3.0));
    assert_eq!(param(m, 0, "Intercept", "avoid_obstacle_gain"), &Value::Float(0.1));
    assert_eq!(param(m, 0, "Shadow", "stand_off"), &Value::Float(40.0));
    insta::assert_snapshot!("intercept_air_adapted_changes", changes(&out).join("\n"));
}

#[test]
fn a_fig8_request_adapts_its_retrieved_case() {
    let text = "overlay shore_ovl\ncnp CNP_MODE_PERMISSION\n\
        global-feature 1 5.00 1 2 \"MaxVelocity\"\noption 0 \"N/A\"\n\
        global-feature 2 0.25 1 1 \"Aggressiveness\"\noption 0 \"N/A\"\n\
        task 2 \"InterceptTask\"\ncoordinate 410.88 254.08\n\
        feature 0 1.00 4 0 \"ENVIRONMENT\"\noption 0 \"AIR\"\noption 1 \"SURFACE\"\noption 2 \"UNDERWATER\"\noption 3 \"GROUND\"\n";
    let request = armada_mission::request::feature_data::parse(text).unwrap();
    let task = &request.tasks[0];
    let s = store();
    let (found, case) = s.best(&Query::for_task(task, 1)).unwrap().unwrap();
    assert_eq!(found.case_id, "intercept-surface");
    let out = adapt(&case, &Adaptation::for_task(&request, task, vec![RobotSlot::new("usv1")])).unwrap();
    assert_clean(&out.mission);
    assert_eq!(param(&out.mission, 0, "Approach", "Goal_Location"), &Value::point([410.88, 254.08]));
    // Aggressiveness 0.25 against 0.5: the intercept gain halves, obstacle avoidance doubles.
    assert_eq!(param(&out.mission, 0, "Intercept", "intercept_gain"), &Value::Float(0.5));
    assert_eq!(param(&out.mission, 0, "Intercept", "avoid_obstacle_gain"), &Value::Float(1.0));
    assert_eq!(out.mission.globals["Aggressiveness"], Value::Float(0.25));
    assert_eq!(out.mission.globals["MaxVelocity"], Value::Float(5.0));
}

#[test]
fn a_single_robot_case_is_duplicated_with_suffixed_states() {
    let case = store().get("intercept-surface").unwrap();
    let a = Adaptation {
        task_location: Some([50.0, 60.0]),
        robots: vec![RobotSlot::new("usv1"), RobotSlot::new("usv2"), RobotSlot::new("usv3")],
        ..Adaptation::default()
    };
    let out = adapt(&case, &a).unwrap();
    assert_clean(&out.mission);
    let m = &out.mission;
    assert_eq!(m.robots.iter().map(|r| r.id.as_str()).collect::<Vec<_>>(), ["usv1", "usv2", "usv3"]);
    for (i, r) in m.robots.iter().enumerate() {
        let suffix = format!("_{}", i + 1);
        assert_eq!(r.fsa.start, format!("Start{suffix}"));
        assert!(r.fsa.states.iter().all(|s| s.id.ends_with(&suffix)), "{suffix}");
        assert!(r.fsa.transitions.iter().all(|t| t.from.ends_with(&suffix) && t.to.ends_with(&suffix)));
        let approach = r.fsa.state(&format!("Approach{suffix}")).unwrap();
        assert_eq!(
            approach.params["Goal_Location"],
            Value::point([50.0, 60.0]),
            "every copy gets the location"
        );
    }
    assert_eq!(m.globals["NumberOfRobots"], Value::Int(3));
    let c = changes(&out);
    assert_eq!(
        c[..3],
        [
            "robot \"usv1\": robot FSA \"robot1\" -> copy 1, states suffixed _1 (the case has 1 robot FSA, the task 3 robots: duplicated)",
            "robot \"usv2\": robot FSA \"robot1\" -> copy 2, states suffixed _2 (the case has 1 robot FSA, the task 3 robots: duplicated)",
            "robot \"usv3\": robot FSA \"robot1\" -> copy 3, states suffixed _3 (the case has 1 robot FSA, the task 3 robots: duplicated)",
        ]
    );
}

#[test]
fn a_case_with_more_robots_than_needed_is_trimmed() {
    let single = store().get("track").unwrap();
    let robots: Vec<RobotSlot> = ["a", "b", "c"].into_iter().map(RobotSlot::new).collect();
    let mut three = single.clone();
    three.mission = adapt(&single, &Adaptation { robots, ..Adaptation::default() }).unwrap().mission;
    three.slots.clear();
    let out = adapt(
        &three,
        &Adaptation { robots: vec![RobotSlot::new("x"), RobotSlot::new("y")], ..Adaptation::default() },
    )
    .unwrap();
    assert_clean(&out.mission);
    assert_eq!(out.mission.robots.iter().map(|r| r.id.as_str()).collect::<Vec<_>>(), ["x", "y"]);
    assert_eq!(out.mission.robots[1].fsa.start, "Start_2", "the second robot runs the case's second FSA");
    assert_eq!(
        changes(&out),
        [
            "robot \"x\": robot \"a\" -> robot \"x\" (the robot given)",
            "robot \"y\": robot \"b\" -> robot \"y\" (the robot given)",
            "robot \"c\": robot FSA \"c\" dropped (the case has 3 robot FSAs, the task 2 robots: trimmed)",
            "global \"NumberOfRobots\": 3 -> 2 (the robots of the adapted mission)",
        ]
    );
}

#[test]
fn the_target_and_the_area_follow_the_task() {
    let s = store();
    let case = s.get("mineocean-underwater").unwrap();
    let a = Adaptation {
        task_location: Some([500.0, 300.0]),
        target: Some("Sea_Mines".into()),
        ..Adaptation::default()
    };
    let out = adapt(&case, &a).unwrap();
    assert_clean(&out.mission);
    let m = &out.mission;
    let area = param(m, 0, "Sweep", "Area");
    let corners: Vec<[f64; 2]> = match area {
        Value::List(v) => v.iter().map(|p| p.as_point().unwrap()).collect(),
        other => panic!("{other}"),
    };
    assert_eq!(
        corners,
        [[400.0, 200.0], [600.0, 200.0], [600.0, 400.0], [400.0, 400.0]],
        "the same square, moved"
    );
    assert_eq!(param(m, 0, "Close", "Objects"), &Value::Text("Sea_Mines".into()));
    assert!(
        m.robots[0]
            .fsa
            .transitions
            .iter()
            .filter(|t| t.trigger == "Detect")
            .all(|t| t.params["Objects"] == Value::Text("Sea_Mines".into()))
    );
    assert!(
        changes(&out).iter().any(|c| c.contains("\"Area\"") && c.contains("centred on the task's location"))
    );
}

#[test]
fn waypoints_go_to_the_path_and_missing_values_are_noted() {
    let case = store().get("waypoints").unwrap();
    let a = Adaptation {
        task_location: Some([10.0, 10.0]),
        waypoints: vec![[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]],
        ..Adaptation::default()
    };
    let out = adapt(&case, &a).unwrap();
    assert_clean(&out.mission);
    assert_eq!(
        param(&out.mission, 0, "Path", "Waypoints"),
        &Value::List(vec![Value::point([1.0, 2.0]), Value::point([3.0, 4.0]), Value::point([5.0, 6.0])])
    );
    let eod = store().get("eod-ground").unwrap();
    let out =
        adapt(&eod, &Adaptation { task_location: Some([10.0, 10.0]), ..Adaptation::default() }).unwrap();
    assert_eq!(
        out.notes,
        [
            "robot \"robot1\", state \"Carry\" (GoTo), parameter \"Goal_Location\": no deployment given; the case's [0, 0] is kept",
            "robot \"robot1\", transition 7 (\"Carry\" -AtGoal-> \"Dispose\"), parameter \"Goal_Location\": no deployment given; the case's [0, 0] is kept",
        ]
    );
}

#[test]
fn a_runtime_mission_has_identical_bidders_but_for_deployment() {
    let s = store();
    let (_, leader) = s.best(&Query::runtime_leader("nmc")).unwrap().unwrap();
    let (_, bidder) = s.best(&Query::runtime_bidder("nmc")).unwrap().unwrap();
    assert_eq!((leader.id.as_str(), bidder.id.as_str()), ("leader-nmc", "runtime-bidder"));
    let a = Adaptation {
        max_velocity: Some(4.0),
        robots: vec![
            RobotSlot::at("lead", [450.0, 300.0]),
            RobotSlot::at("uuv1", [100.0, 100.0]),
            RobotSlot::at("uuv2", [800.0, 500.0]),
        ],
        ..Adaptation::default()
    };
    let out = adapt_runtime(&leader, &bidder, &a).unwrap();
    assert_clean(&out.mission);
    let m = &out.mission;
    assert_eq!(m.robots.iter().map(|r| r.id.as_str()).collect::<Vec<_>>(), ["lead", "uuv1", "uuv2"]);
    assert_eq!(m.sub_fsas.keys().collect::<Vec<_>>(), ["CNP_ExecuteWonTask"]);
    assert_eq!(m.globals["NumberOfRobots"], Value::Int(3));
    assert_eq!(param(m, 0, "Deploy", "Goal_Location"), &Value::point([450.0, 300.0]));
    assert_eq!(param(m, 1, "Deploy", "Goal_Location"), &Value::point([100.0, 100.0]));
    assert_eq!(param(m, 2, "Deploy", "Goal_Location"), &Value::point([800.0, 500.0]));
    // Take the deployment point out, and the bidders' FSAs are the same.
    let strip = |i: usize| {
        let mut f = m.robots[i].fsa.clone();
        for s in &mut f.states {
            s.params.remove("Goal_Location");
        }
        for t in &mut f.transitions {
            t.params.remove("Goal_Location");
        }
        (f, m.robots[i].actuator.clone())
    };
    assert_eq!(strip(1), strip(2));
    assert_eq!(m.robots[1].actuator["max_vel"], Value::Float(4.0));
}

#[test]
fn bad_adaptations_are_refused_naming_the_value() {
    let case = store().get("steerpoint").unwrap();
    let err = |a: Adaptation| adapt(&case, &a).unwrap_err().to_string();
    assert_eq!(
        err(Adaptation { max_velocity: Some(500.0), ..Adaptation::default() }),
        "MaxVelocity: expected a number from 0.1 to 100 m/s, found 500"
    );
    assert_eq!(
        err(Adaptation { robots: vec![RobotSlot::new("a"), RobotSlot::new("a")], ..Adaptation::default() }),
        "robots: the robot id \"a\" is given twice"
    );
    assert_eq!(
        err(Adaptation { task_location: Some([f64::NAN, 1.0]), ..Adaptation::default() }),
        "task_location: expected a point of finite numbers"
    );
    assert_eq!(
        err(Adaptation { target: Some("two words".into()), ..Adaptation::default() }),
        "target: expected object classes such as \"Mines\" or \"Mines | Friendly_Robots\", found text \"two words\""
    );
    let mut broken = case.clone();
    broken.slots[0].state = Some("Nowhere".into());
    assert!(matches!(adapt(&broken, &Adaptation::default()), Err(AdaptError::BadCase { .. })));
}

#[test]
fn every_builtin_case_adapts_to_two_robots_and_stays_valid() {
    let s = store();
    for summary in s.list().unwrap() {
        let case = s.get(&summary.id).unwrap();
        let a = Adaptation {
            task_location: Some([321.0, 123.0]),
            waypoints: vec![[1.0, 1.0], [2.0, 2.0]],
            target: Some("Targets".into()),
            max_velocity: Some(20.0),
            aggressiveness: Some(0.9),
            robots: vec![RobotSlot::at("r1", [5.0, 5.0]), RobotSlot::at("r2", [6.0, 6.0])],
            ..Adaptation::default()
        };
        let out = adapt(&case, &a).unwrap_or_else(|e| panic!("{}: {e}", summary.id));
        let d = validate_mission(&out.mission);
        assert!(d.is_empty(), "{}: {d:#?}", summary.id);
        assert!(out.notes.is_empty(), "{}: {:?}", summary.id, out.notes);
        // Adaptation is a function: the same input gives the same output.
        assert_eq!(adapt(&case, &a).unwrap(), out);
    }
}
