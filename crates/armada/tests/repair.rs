//! `armada repair` end to end, on plans with planted faults (a waypoint on land, a zone
//! crossed, a robot capped too slow to intercept, a fuel shortfall): the top repair of the
//! planted problem fixes it, applying it writes a plan whose rehearsal shows it fixed; a clean
//! plan gets no repair; the report is the same every time.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-repair-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn armada(dir: &Path, args: &[&str], db: bool) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armada"));
    c.args(args).current_dir(root());
    if db {
        c.arg("--db").arg(dir.join("cases.db"));
    }
    c.output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

/// The shore-patrol plan, edited by `plant`, written into the scratch directory.
fn planted(dir: &Path, name: &str, plant: impl FnOnce(&mut Value)) -> PathBuf {
    let plan = dir.join("plan.json");
    if !plan.exists() {
        let out = armada(
            dir,
            &[
                "plan",
                "examples/shore-patrol.feature.data",
                "--team",
                "examples/team.toml",
                "-o",
                plan.to_str().unwrap(),
            ],
            true,
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    plant(&mut v);
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

fn repair(dir: &Path, plan: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["repair", plan.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    let out = armada(dir, &args, true);
    assert!(out.status.success(), "{}", text(&out.stderr));
    serde_json::from_str(&text(&out.stdout)).unwrap()
}

/// The first problem of a kind, and its best repair.
fn top_repair<'a>(report: &'a Value, kind: &str) -> (&'a Value, &'a Value) {
    let problems = report["problems"].as_array().unwrap();
    let k =
        problems.iter().position(|p| p["kind"] == kind).unwrap_or_else(|| panic!("no {kind} in {report:#}"));
    let best = report["repairs"].as_array().unwrap().iter().find(|r| r["problem"] == k).expect("a repair");
    (&problems[k], best)
}

/// Applies repair `n`, rehearses the fixed plan, and gives its metrics.
fn apply_and_rehearse(dir: &Path, plan: &Path, n: u64) -> Value {
    let fixed = dir.join(format!("fixed-{n}.json"));
    let report = repair(dir, plan, &["--apply", &n.to_string(), "-o", fixed.to_str().unwrap()]);
    assert_eq!(report["applied"]["number"], n);
    let out = armada(dir, &["simulate", fixed.to_str().unwrap(), "--json"], false);
    assert!(out.status.success(), "{}", text(&out.stderr));
    serde_json::from_str(&text(&out.stdout)).unwrap()
}

fn state_mut<'a>(plan: &'a mut Value, robot: &str, state: &str) -> &'a mut Value {
    plan["robots"][robot]["state"].as_array_mut().unwrap().iter_mut().find(|s| s["id"] == state).unwrap()
}

#[test]
fn a_clean_plan_gets_no_repair_and_the_report_is_deterministic() {
    let dir = scratch("clean");
    let plan = planted(&dir, "clean", |_| {});
    let a = repair(&dir, &plan, &[]);
    assert_eq!(a["problems"], json!([]));
    assert_eq!(a["repairs"], json!([]));
    let out = armada(&dir, &["repair", plan.to_str().unwrap()], true);
    assert!(text(&out.stdout).ends_with("nothing to repair\n"), "{}", text(&out.stdout));
    let faulty = planted(&dir, "faulty", |p| {
        let s = state_mut(p, "usv2", "Approach");
        s["params"]["Goal_Location"] = json!([700.0, 300.0]);
    });
    assert_eq!(repair(&dir, &faulty, &[]), repair(&dir, &faulty, &[]));
}

#[test]
fn a_waypoint_on_land_is_moved_to_the_water() {
    let dir = scratch("land");
    let plan = planted(&dir, "land", |p| {
        // usv2's approach to its inspection, planted on the shore.
        let s = state_mut(p, "usv2", "Approach");
        s["params"]["Goal_Location"] = json!([700.0, 300.0]);
        for t in p["robots"]["usv2"]["transition"].as_array_mut().unwrap() {
            if t["from"] == "Approach" && t["trigger"] == "AtGoal" {
                t["params"]["Goal_Location"] = json!([700.0, 300.0]);
            }
        }
    });
    let report = repair(&dir, &plan, &[]);
    let (problem, best) = top_repair(&report, "waypoint_on_land");
    assert_eq!(problem["robot"], "usv2");
    assert_eq!(best["edit"], "move_point");
    assert_eq!(best["fixed"], true, "{best:#}");
    let after = apply_and_rehearse(&dir, &plan, best["number"].as_u64().unwrap());
    assert_eq!(after["success"], true, "{after:#}");
}

#[test]
fn a_no_fly_zone_crossed_gets_a_way_round() {
    let dir = scratch("zone");
    let plan = planted(&dir, "zone", |p| {
        // A no-fly zone across uav1's way from (100, 100) to its SAR task at (150, 700).
        let zone = json!({
            "id": 90, "name": "NoFlyZone",
            "value": { "type": "polygons", "selected": 0,
                       "polygons": [[[40.0, 300.0], [260.0, 300.0], [260.0, 420.0], [40.0, 420.0]]] }
        });
        p["request"]["globals"].as_array_mut().unwrap().push(zone);
    });
    let report = repair(&dir, &plan, &[]);
    let (problem, best) = top_repair(&report, "zone_entered");
    assert_eq!((problem["robot"].clone(), problem["zone"].clone()), (json!("uav1"), json!("no_fly")));
    assert_eq!(best["edit"], "add_waypoint", "{best:#}");
    assert_eq!(best["fixed"], true, "{best:#}");
    apply_and_rehearse(&dir, &plan, best["number"].as_u64().unwrap());
}

#[test]
fn a_robot_capped_too_slow_to_intercept_gets_its_speed_back() {
    let dir = scratch("slow");
    let plan = planted(&dir, "slow", |p| {
        // Every robot capped at 1 m/s, in a mission of five minutes.
        p["globals"]["MaxVelocity"] = json!(1.0);
        p["globals"]["MissionTime"] = json!(300.0);
    });
    let report = repair(&dir, &plan, &[]);
    let (problem, best) = top_repair(&report, "task_not_done");
    assert_eq!(problem["task_id"], 1, "the interception: {report:#}");
    assert_eq!(best["edit"], "set_global");
    assert_eq!(best["name"], "MaxVelocity");
    assert_eq!(best["fixed"], true);
    let after = apply_and_rehearse(&dir, &plan, best["number"].as_u64().unwrap());
    let task1 = after["tasks"].as_array().unwrap().iter().find(|t| t["id"] == "task-1").unwrap();
    assert_eq!(task1["status"], "done");
}

#[test]
fn a_fuel_shortfall_goes_to_a_robot_with_the_fuel() {
    let dir = scratch("fuel");
    let plan = planted(&dir, "fuel", |p| {
        let uuv1 = p["team"]["robot"].as_array_mut().unwrap().iter_mut().find(|r| r["id"] == "uuv1").unwrap();
        uuv1["fuel"] = json!(0.002); // 180 map units of range, for 220 to go
    });
    let report = repair(&dir, &plan, &[]);
    let (problem, best) = top_repair(&report, "out_of_fuel");
    assert_eq!(problem["robot"], "uuv1", "{report:#}");
    assert_eq!(best["fixed"], true);
    // Among the repairs that fix it: the idle uuv2, with a full enough tank, takes the task.
    let k = report["problems"].as_array().unwrap().iter().position(|p| p["kind"] == "out_of_fuel").unwrap();
    let swap =
        report["repairs"].as_array().unwrap().iter().find(|r| r["problem"] == k && r["edit"] == "swap_robot");
    let swap = swap.expect("a swap is proposed");
    assert_eq!((swap["to"].clone(), swap["fixed"].clone()), (json!("uuv2"), json!(true)));
    assert!(swap["reason"].as_str().unwrap().starts_with("uuv2 bids 0."), "the bid is shown: {swap:#}");
    let after = apply_and_rehearse(&dir, &plan, best["number"].as_u64().unwrap());
    assert_eq!(after["success"], true, "{after:#}");
}

#[test]
fn complaints_and_bad_arguments() {
    let dir = scratch("complain");
    let plan = planted(&dir, "complain", |_| {});
    let report = repair(&dir, &plan, &["--complain", "task:6"]);
    let (problem, _) = top_repair(&report, "complaint");
    assert_eq!(problem["message"], "the operator says: task 6 went wrong");
    let out = armada(&dir, &["repair", plan.to_str().unwrap(), "--complain", "speed:usv1"], true);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).starts_with("armada: --complain: expected a complaint (task:N, robot:ID"),
        "{}",
        text(&out.stderr)
    );
    let out = armada(&dir, &["repair", plan.to_str().unwrap(), "--complain", "task:9"], true);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        text(&out.stderr),
        "armada: --complain task:9: the plan gives no robot task 9 (its tasks: 1, 2, 3, 4, 5, 6, 7)\n"
    );
    let out = armada(&dir, &["repair", plan.to_str().unwrap(), "--apply", "1"], true);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(text(&out.stderr), "armada: --apply: there is no repair to make, found 1\n");
}
