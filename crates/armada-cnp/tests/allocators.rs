//! The pre-mission allocators: both one-to-one; every winner meets every hard constraint;
//! `optimal` allocates at least as many tasks as `cnp`, and where both allocate as many its
//! total is at least `cnp`'s; `optimal` equals a brute-force optimum on small instances; `cnp`
//! follows the paper's order and tie rule exactly.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cnp::{
    Allocation, Allocator, BidMatrix, Environment, Requirements, RobotProfile, SensorSet, TaskId, TaskSpec,
    UnassignedReason, allocate_matrix, allocate_request,
};
use armada_mission::{Feature, FeatureValue, Request, Robot, Sensor, Task, Team, VehicleType};
use proptest::prelude::*;

fn matrix() -> impl Strategy<Value = BidMatrix> {
    (0usize..7, 0usize..7).prop_flat_map(|(n, m)| {
        // Few distinct values make ties; zeros are refusals.
        let cell =
            prop_oneof![3 => Just(0.0), 2 => Just(0.5), 2 => Just(0.25), 3 => 0.01..=1.0f64, 1 => Just(1.0)];
        proptest::collection::vec(cell, n * m).prop_map(move |bids| BidMatrix::new(n, m, bids).unwrap())
    })
}

/// The paper's sequential auction, written plainly: each task in order goes to the free robot
/// with the highest bid above 0, ties to the lower column.
fn paper_cnp(m: &BidMatrix) -> Vec<Option<usize>> {
    let mut taken = vec![false; m.robots()];
    (0..m.tasks())
        .map(|t| {
            let mut best: Option<(usize, f64)> = None;
            for (r, &b) in m.row(t).iter().enumerate() {
                if !taken[r] && b > 0.0 && best.is_none_or(|(_, v)| b > v) {
                    best = Some((r, b));
                }
            }
            if let Some((r, _)) = best {
                taken[r] = true;
            }
            best.map(|(r, _)| r)
        })
        .collect()
}

/// The best (count, total) over every one-to-one assignment.
fn brute_force(m: &BidMatrix) -> (usize, f64) {
    fn go(m: &BidMatrix, t: usize, used: &mut [bool], count: usize, total: f64, best: &mut (usize, f64)) {
        if t == m.tasks() {
            if count > best.0 || (count == best.0 && total > best.1) {
                *best = (count, total);
            }
            return;
        }
        go(m, t + 1, used, count, total, best);
        for r in 0..m.robots() {
            let b = m.get(t, r);
            if !used[r] && b > 0.0 {
                used[r] = true;
                go(m, t + 1, used, count + 1, total + b, best);
                used[r] = false;
            }
        }
    }
    let mut best = (0, 0.0);
    go(m, 0, &mut vec![false; m.robots()], 0, 0.0, &mut best);
    best
}

fn check_one_to_one(m: &BidMatrix, a: &Allocation) -> Result<(), TestCaseError> {
    let mut robots = std::collections::BTreeSet::new();
    let mut tasks = std::collections::BTreeSet::new();
    for x in &a.assignments {
        prop_assert!(robots.insert(x.robot), "robot {} twice", x.robot);
        prop_assert!(tasks.insert(x.task), "task {} twice", x.task);
        prop_assert!(x.bid.value > 0.0 && x.bid.value == m.get(x.task, x.robot));
    }
    for u in &a.unassigned {
        prop_assert!(tasks.insert(u.task), "task {} both assigned and not", u.task);
    }
    prop_assert_eq!(tasks.len(), m.tasks(), "every task is assigned or unassigned with a reason");
    let total: f64 = a.assignments.iter().map(|x| x.bid.value).sum();
    prop_assert!((total - a.total).abs() < 1e-12);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn both_allocators_are_one_to_one_and_optimal_dominates_cnp(m in matrix()) {
        let cnp = allocate_matrix(&m, Allocator::Cnp);
        let opt = allocate_matrix(&m, Allocator::Optimal);
        check_one_to_one(&m, &cnp)?;
        check_one_to_one(&m, &opt)?;
        prop_assert!(opt.assignments.len() >= cnp.assignments.len());
        if opt.assignments.len() == cnp.assignments.len() {
            prop_assert!(opt.total >= cnp.total - 1e-9, "optimal {} < cnp {}", opt.total, cnp.total);
        }
    }

    #[test]
    fn optimal_equals_the_brute_force_optimum(m in matrix()) {
        let opt = allocate_matrix(&m, Allocator::Optimal);
        let (count, total) = brute_force(&m);
        prop_assert_eq!(opt.assignments.len(), count);
        prop_assert!((opt.total - total).abs() < 1e-9, "optimal {} vs brute force {}", opt.total, total);
    }

    #[test]
    fn cnp_follows_the_papers_order_and_tie_rule(m in matrix()) {
        let cnp = allocate_matrix(&m, Allocator::Cnp);
        let expected = paper_cnp(&m);
        let got: Vec<Option<usize>> = (0..m.tasks()).map(|t| cnp.robot_of(t)).collect();
        prop_assert_eq!(got, expected);
        for u in &cnp.unassigned {
            let no_bids = matches!(u.reason, UnassignedReason::NoBids { .. });
            prop_assert!(no_bids, "task {} unassigned with bids", u.task);
        }
    }
}

// --- over a team --------------------------------------------------------------------------------

fn toggle(id: u32, name: &str, options: &[&str], selected: usize) -> Feature {
    Feature {
        id,
        name: name.into(),
        value: FeatureValue::Toggle { options: options.iter().map(|s| s.to_string()).collect(), selected },
    }
}

const ENVS: [&str; 4] = ["AIR", "SURFACE", "UNDERWATER", "GROUND"];

fn request_task(id: u32, at: [f64; 2], env: Option<usize>, stealthy: bool, sensors: &[Sensor]) -> Task {
    let mut cs = Vec::new();
    if let Some(e) = env {
        cs.push(toggle(0, "ENVIRONMENT", &ENVS, e));
    }
    cs.push(toggle(1, "MISSION_STEALTHINESS", &["STEALTHY", "NOT_STEALTHY"], if stealthy { 0 } else { 1 }));
    for s in sensors {
        cs.push(toggle(3, s.name(), &["True", "False"], 0));
    }
    Task {
        id,
        name: "InterceptTask".into(),
        location: Some(at),
        geo: None,
        via: vec![],
        features: vec![],
        constraints: Some(cs),
    }
}

fn team_strategy() -> impl Strategy<Value = Team> {
    proptest::collection::vec(
        (
            0usize..4,
            (0.0..1000.0f64, 0.0..1000.0f64),
            proptest::collection::vec(0usize..9, 0..3),
            any::<bool>(),
            0.0..=1.0f64,
        ),
        0..6,
    )
    .prop_map(|rs| Team {
        robots: rs
            .into_iter()
            .enumerate()
            .map(|(k, (v, (x, y), sensors, stealthy, fuel))| {
                let mut sensors: Vec<Sensor> = sensors.into_iter().map(|s| Sensor::ALL[s]).collect();
                sensors.sort();
                sensors.dedup();
                Robot {
                    sensors,
                    stealthy,
                    fuel,
                    // Ids out of file order, so the tie rule (by id) is exercised.
                    ..Robot::new(format!("r{}", (k * 7) % 10), VehicleType::ALL[v], [x, y])
                }
            })
            .collect(),
    })
    .prop_filter("unique ids", |t| {
        let mut ids: Vec<&str> = t.robots.iter().map(|r| r.id.as_str()).collect();
        ids.sort();
        ids.windows(2).all(|w| w[0] != w[1])
    })
}

fn request_strategy() -> impl Strategy<Value = Request> {
    proptest::collection::vec(
        (
            (0.0..1000.0f64, 0.0..1000.0f64),
            proptest::option::of(0usize..4),
            any::<bool>(),
            proptest::collection::vec(0usize..9, 0..2),
        ),
        0..6,
    )
    .prop_map(|ts| Request {
        tasks: ts
            .into_iter()
            .enumerate()
            .map(|(k, ((x, y), env, stealthy, sensors))| {
                let sensors: Vec<Sensor> = sensors.into_iter().map(|s| Sensor::ALL[s]).collect();
                request_task(k as u32 + 1, [x, y], env, stealthy && k % 3 == 0, &sensors)
            })
            .collect(),
        ..Request::default()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 800, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_winner_meets_every_hard_constraint(team in team_strategy(), request in request_strategy()) {
        for allocator in [Allocator::Cnp, Allocator::Optimal] {
            let a = allocate_request(&request, &team, allocator).unwrap();
            let mut robots = std::collections::BTreeSet::new();
            for x in &a.assignments {
                prop_assert!(robots.insert(x.robot.clone()), "{} twice", x.robot);
                let task = request.task(x.task_id).unwrap();
                let spec = TaskSpec::from_task(task).unwrap();
                let robot = &team.robots[x.robot_index];
                prop_assert_eq!(&robot.id, &x.robot);
                let bid = RobotProfile::of(robot).evaluate(&spec, armada_cnp::Instant::ZERO);
                prop_assert_eq!(bid, Ok(x.bid), "{} on task {}", x.robot, x.task_id);
                if let Some(env) = spec.requirements.environment {
                    prop_assert!(env.admits(robot.vehicle));
                }
                prop_assert!(!spec.requirements.stealthy || robot.stealthy);
                for s in spec.requirements.sensors.iter() {
                    prop_assert!(robot.has_sensor(s));
                }
            }
            prop_assert_eq!(a.assignments.len() + a.failures.len(), request.tasks.len());
            for f in &a.failures {
                prop_assert!(!f.reason.is_empty() && !f.fixes.is_empty(), "{f:?}");
            }
        }
        let cnp = allocate_request(&request, &team, Allocator::Cnp).unwrap();
        let opt = allocate_request(&request, &team, Allocator::Optimal).unwrap();
        prop_assert!(opt.assignments.len() >= cnp.assignments.len());
        if opt.assignments.len() == cnp.assignments.len() {
            prop_assert!(opt.total >= cnp.total - 1e-9);
        }
    }
}

fn fig8_team() -> Team {
    Team::from_toml(
        r#"
[[robot]]
id = "uav1"
vehicle = "UAV"
position = [120.0, 80.0]
sensors = ["EO_IR", "SAR"]

[[robot]]
id = "usv1"
vehicle = "USV"
position = [400.0, 250.0]
sensors = ["RADAR"]

[[robot]]
id = "uuv1"
vehicle = "UUV"
position = [300, 410.5]
sensors = ["SONAR"]
stealthy = true
fuel = 0.5
"#,
    )
    .unwrap()
}

#[test]
fn the_fig8_intercept_in_the_air_goes_to_the_uav() {
    let request =
        Request { tasks: vec![request_task(2, [410.88, 254.08], Some(0), false, &[])], ..Request::default() };
    for allocator in [Allocator::Cnp, Allocator::Optimal] {
        let a = allocate_request(&request, &fig8_team(), allocator).unwrap();
        assert_eq!(a.assignments.len(), 1);
        assert_eq!(a.assignments[0].robot, "uav1");
        assert_eq!(a.assignments[0].task_id, 2);
        assert!(a.assignments[0].explanation.starts_with("bid 0."), "{}", a.assignments[0].explanation);
    }
}

#[test]
fn a_task_no_robot_can_take_names_the_unmet_constraints_and_a_fix() {
    // A stealthy underwater task needing SONAR and MAD: uuv1 lacks only MAD.
    let request = Request {
        tasks: vec![request_task(4, [300.0, 400.0], Some(2), true, &[Sensor::Sonar, Sensor::Mad])],
        ..Request::default()
    };
    let a = allocate_request(&request, &fig8_team(), Allocator::Cnp).unwrap();
    assert!(a.assignments.is_empty());
    let f = &a.failures[0];
    assert_eq!(f.task_id, 4);
    assert_eq!(f.reason, "no robot bid above 0: no robot meets MAD (sensor missing)");
    assert_eq!(f.unmet_by_all, vec!["MAD (sensor missing)".to_string()]);
    assert_eq!(
        f.fixes,
        vec![
            "relax MAD: uuv1 would qualify".to_string(),
            "add a stealthy UUV with MAD, SONAR within range of the task".to_string(),
        ]
    );
    assert_eq!(f.refusals[0].robot, "uav1", "refusals in robot id order");
}

#[test]
fn a_task_whose_qualified_robots_hold_earlier_tasks_says_so() {
    let request = Request {
        tasks: vec![
            request_task(1, [100.0, 80.0], Some(0), false, &[]),
            request_task(2, [130.0, 80.0], Some(0), false, &[]),
        ],
        ..Request::default()
    };
    let a = allocate_request(&request, &fig8_team(), Allocator::Cnp).unwrap();
    assert_eq!(a.assignments[0].robot, "uav1");
    let f = &a.failures[0];
    assert_eq!(f.task_id, 2);
    assert_eq!(f.reason, "no robot bid above 0: the one robot that qualifies holds an earlier task");
    assert_eq!(
        f.fixes,
        vec![
            "uav1 qualifies but holds task 1 (InterceptTask): free it or add a robot like it".to_string(),
            "relax ENVIRONMENT: usv1, uuv1 would qualify".to_string(),
        ]
    );
}

#[test]
fn ties_go_to_the_lower_robot_id_not_the_team_order() {
    let team = Team::from_toml(
        "[[robot]]\nid = \"b\"\nvehicle = \"UAV\"\nposition = [0, 0]\n\n[[robot]]\nid = \"a\"\nvehicle = \"UAV\"\nposition = [0, 0]\n",
    )
    .unwrap();
    let request =
        Request { tasks: vec![request_task(1, [10.0, 0.0], Some(0), false, &[])], ..Request::default() };
    let a = allocate_request(&request, &team, Allocator::Cnp).unwrap();
    assert_eq!(a.assignments[0].robot, "a");
    assert_eq!(a.assignments[0].robot_index, 1);
}

#[test]
fn optimal_gives_up_a_greedy_win_to_allocate_more_tasks() {
    // Task 0 prefers robot 0, which is the only robot task 1 can use.
    let m = BidMatrix::from_rows(&[vec![0.9, 0.8], vec![0.5, 0.0]]).unwrap();
    let cnp = allocate_matrix(&m, Allocator::Cnp);
    let opt = allocate_matrix(&m, Allocator::Optimal);
    assert_eq!((cnp.assignments.len(), opt.assignments.len()), (1, 2));
    assert_eq!(cnp.unassigned[0].task, 1);
    assert!((opt.total - 1.3).abs() < 1e-12);
    // More tasks than robots: the rest are outnumbered.
    let m = BidMatrix::from_rows(&[vec![0.9], vec![0.5], vec![0.0]]).unwrap();
    let opt = allocate_matrix(&m, Allocator::Optimal);
    assert_eq!(opt.unassigned[0].reason, UnassignedReason::Outnumbered { bidders: vec![0] });
    assert!(matches!(opt.unassigned[1].reason, UnassignedReason::NoBids { .. }));
}

#[test]
fn specs_from_requests_keep_constraints() {
    let t = request_task(3, [1.0, 2.0], Some(1), true, &[Sensor::Radar]);
    let spec = TaskSpec::from_task(&t).unwrap();
    assert_eq!(spec.id, TaskId(3));
    assert_eq!(
        spec.requirements,
        Requirements {
            environment: Some(Environment::Surface),
            stealthy: true,
            sensors: SensorSet::of(&[Sensor::Radar]),
            ..Default::default()
        }
    );
}
