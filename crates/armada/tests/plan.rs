//! `armada plan` end to end: the examples plan (their tables as snapshots), the failures give
//! their advice word for word with exit status 3, the plan document round-trips and is the
//! editable mission that later commands take, and the example plans rehearse to success.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// A fresh directory for a test's case library and outputs.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-plan-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn armada(dir: &Path, args: &[&str]) -> Output {
    let db = dir.join("cases.db");
    Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(args)
        .arg("--db")
        .arg(&db)
        .current_dir(root())
        .output()
        .unwrap()
}

fn plain(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armada")).args(args).current_dir(dir).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

#[test]
fn the_fig8_request_plans_with_the_example_team() {
    let dir = scratch("fig8");
    let out = armada(&dir, &["plan", "examples/fig8.feature.data", "--team", "examples/team.toml"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    insta::assert_snapshot!("fig8_plan", text(&out.stdout));
}

#[test]
fn the_shore_patrol_request_plans_every_task() {
    let dir = scratch("shore");
    let out = armada(&dir, &["plan", "examples/shore-patrol.feature.data", "--team", "examples/team.toml"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    insta::assert_snapshot!("shore_patrol_plan", text(&out.stdout));
}

#[test]
fn the_json_plan_has_the_keys_outside_tests_read() {
    let dir = scratch("json");
    let out = armada(
        &dir,
        &["plan", "examples/shore-patrol.feature.data", "--team", "examples/team.toml", "--json"],
    );
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "ok");
    assert_eq!(v["failures"], serde_json::json!([]));
    let a = &v["assignments"][0];
    for key in ["task_id", "task", "robot", "bid", "case_id"] {
        assert!(!a[key].is_null(), "assignment has {key}: {a}");
    }
    assert_eq!(
        (a["task_id"].as_u64(), a["task"].as_str(), a["robot"].as_str()),
        (Some(1), Some("InterceptTask"), Some("usv1"))
    );
    let robots = v["robots"].as_object().unwrap();
    assert_eq!(robots.len(), 7, "one FSA per robot with a task");
    assert!(robots["usv1"]["state"].as_array().unwrap().len() > 2);
}

/// A failure: exit 3, the plan on stdout, the reason and the fixes on stderr, word for word.
fn failure(name: &str, request: &str, team: &str) -> String {
    let dir = scratch(name);
    let data = root().join("crates/armada/tests/data/plan");
    let out = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["plan", request, "--team", team, "--db"])
        .arg(dir.join("cases.db"))
        .current_dir(&data)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{name}: {}", text(&out.stderr));
    text(&out.stderr)
}

#[test]
fn no_robot_for_the_environment() {
    assert_eq!(
        failure("air", "air.toml", "boats.team.toml"),
        "armada: air.toml: task 1 ObserveTask: no robot bid above 0: no robot meets ENVIRONMENT (vehicle type); fix: relax ENVIRONMENT: usv1, usv2 would qualify; or add a UAV within range of the task\n\
         armada: air.toml: no plan: 1 of 1 tasks have no robot\n"
    );
}

#[test]
fn stealth_required_and_no_stealthy_robot() {
    assert_eq!(
        failure("stealth", "stealth.toml", "boats.team.toml"),
        "armada: stealth.toml: task 1 TrackTask: no robot bid above 0: no robot meets MISSION_STEALTHINESS (not stealthy); fix: relax MISSION_STEALTHINESS: usv1, usv2 would qualify; or add a stealthy UAV, USV or UUV within range of the task\n\
         armada: stealth.toml: no plan: 1 of 1 tasks have no robot\n"
    );
}

#[test]
fn a_required_sensor_nobody_carries() {
    assert_eq!(
        failure("sensor", "sensor.toml", "boats.team.toml"),
        "armada: sensor.toml: task 1 MineOceanTask: no robot bid above 0: no robot meets SONAR (sensor missing); fix: relax SONAR: usv1, usv2 would qualify; or add a UAV, USV or UUV with SONAR within range of the task\n\
         armada: sensor.toml: no plan: 1 of 1 tasks have no robot\n"
    );
}

#[test]
fn more_tasks_than_robots_names_the_tasks_left() {
    let dir = scratch("three-out");
    let data = root().join("crates/armada/tests/data/plan");
    let out = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["plan", "three-tasks.toml", "--team", "boats.team.toml", "--db"])
        .arg(dir.join("cases.db"))
        .current_dir(&data)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(
        text(&out.stderr),
        "armada: three-tasks.toml: task 3 InterceptTask: no robot bid above 0: the 2 robots that qualify hold earlier tasks (the request has 3 tasks for 2 robots, and a robot holds one task); fix: usv1 qualifies but holds task 1 (InspectTask): free it or add a robot like it; or usv2 qualifies but holds task 2 (InspectTask): free it or add a robot like it; or add robots, or remove tasks: each robot does one task\n\
         armada: three-tasks.toml: no plan: 1 of 3 tasks have no robot\n"
    );
    assert!(
        text(&out.stdout)
            .contains("  warning: more tasks (3) than robots (2): left without a robot: 3 InterceptTask\n")
    );
}

#[test]
fn an_empty_team() {
    assert_eq!(
        failure("empty", "air.toml", "empty.team.toml"),
        "armada: air.toml: task 1 ObserveTask: no robot bid above 0: the team has no robots; fix: add a UAV within range of the task\n\
         armada: air.toml: no plan: 1 of 1 tasks have no robot\n"
    );
}

#[test]
fn a_feature_the_vocabulary_does_not_know_is_bad_input() {
    let dir = scratch("unknown");
    let data = root().join("crates/armada/tests/data/plan");
    let out = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["plan", "unknown-feature.feature.data", "--team", "boats.team.toml", "--db"])
        .arg(dir.join("cases.db"))
        .current_dir(&data)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let error = "error: task 1 \"InspectTask\", feature \"COLOUR\": armada's vocabulary has no such feature, so the planner cannot use it; use a feature of the vocabulary or remove it";
    assert_eq!(
        text(&out.stderr),
        format!("armada: unknown-feature.feature.data: the request is not valid: {error}\n")
    );
    // validate refuses it with the same words.
    let out = plain(&data, &["validate", "unknown-feature.feature.data"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).starts_with(&format!("armada: unknown-feature.feature.data: {error}\n")));
}

/// `validate` and `plan` decide alike (one function, `armada_planner::check_request`): a
/// MaxVelocity off the catalogue's range and a constraint option the Contract Net cannot read
/// are refused by both, with the same error.
#[test]
fn validate_refuses_what_plan_refuses() {
    let dir = scratch("agree");
    let fig8 = std::fs::read_to_string(root().join("examples/fig8.toml")).unwrap();
    let slow = fig8.replace("MaxVelocity = 5", "MaxVelocity = -5");
    let cut = fig8.find("[task.constraints]").unwrap();
    let (head, tail) = fig8.split_at(cut);
    let stealth = format!("{head}{}", tail.replacen("\"NOT_STEALTHY\"", "\"NO_STEALTHY\"", 1));
    let fd = std::fs::read_to_string(root().join("examples/fig8.feature.data")).unwrap();
    let fd_stealth = fd.replace("\"NOT_STEALTHY\"", "\"NO_STEALTHY\"");
    let cases = [
        (
            "slow.toml",
            slow,
            "error: feature \"MaxVelocity\": expected a number from 0.1 to 100 m/s, found -5",
        ),
        ("stealth.toml", stealth, ""),
        (
            "stealth.feature.data",
            fd_stealth,
            "error: task 2 \"InterceptTask\", field \"constraints\", feature \"MISSION_STEALTHINESS\": expected STEALTHY or NOT_STEALTHY, found \"NO_STEALTHY\"",
        ),
    ];
    let team = root().join("examples/team.toml");
    for (name, body, error) in cases {
        assert_ne!(body, fig8, "{name} is changed");
        std::fs::write(dir.join(name), body).unwrap();
        let validate = plain(&dir, &["validate", name]);
        let plan = plain(
            &dir,
            &["plan", name, "--team", team.to_str().unwrap(), "-o", "plan.json", "--db", "cases.db"],
        );
        assert_eq!(validate.status.code(), Some(2), "{name}: {}", text(&validate.stderr));
        assert_eq!(plan.status.code(), Some(2), "{name}: {}", text(&plan.stderr));
        assert!(!dir.join("plan.json").exists(), "{name}: no plan written");
        if !error.is_empty() {
            assert!(
                text(&validate.stderr).contains(&format!("armada: {name}: {error}\n")),
                "{}",
                text(&validate.stderr)
            );
            assert!(text(&plan.stderr).contains(error), "{}", text(&plan.stderr));
        }
    }
}

#[test]
fn the_optimal_allocator_recovers_what_the_auction_gives_up() {
    let dir = scratch("greedy");
    let data = "crates/armada/tests/data/plan/greedy-order.feature.data";
    let cnp = armada(&dir, &["plan", data, "--team", "examples/team.toml", "--json"]);
    assert_eq!(cnp.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&cnp.stdout).unwrap();
    assert_eq!(v["status"], "failed");
    assert_eq!(v["failures"][0]["task_id"], 7);
    let optimal =
        armada(&dir, &["plan", data, "--team", "examples/team.toml", "--json", "--allocator", "optimal"]);
    assert!(optimal.status.success());
    let v: serde_json::Value = serde_json::from_slice(&optimal.stdout).unwrap();
    assert_eq!(v["assignments"].as_array().unwrap().len(), 7);
}

/// The plan document is the editable mission: export it as TOML, edit an FSA, validate it,
/// and the later commands take the edited plan.
#[test]
fn a_plan_round_trips_and_its_edited_toml_is_taken_by_later_commands() {
    let dir = scratch("edit");
    let json = dir.join("plan.json");
    let out = armada(
        &dir,
        &["plan", "examples/fig8.feature.data", "--team", "examples/team.toml", "-o", json.to_str().unwrap()],
    );
    assert!(out.status.success());
    let v = plain(&dir, &["validate", "plan.json"]);
    assert!(v.status.success(), "{}", text(&v.stderr));
    assert!(text(&v.stdout).ends_with("plan.json: valid\n"), "{}", text(&v.stdout));
    let t = plain(&dir, &["export", "plan.json", "--format", "toml", "-o", "plan.toml"]);
    assert!(t.status.success(), "{}", text(&t.stderr));
    let toml = std::fs::read_to_string(dir.join("plan.toml")).unwrap();
    // JSON -> TOML -> JSON gives the same plan.
    let back = plain(&dir, &["export", "plan.toml", "--format", "json"]);
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&back.stdout).unwrap(),
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&json).unwrap()).unwrap()
    );
    // An edit that breaks the FSA is caught.
    std::fs::write(dir.join("broken.toml"), toml.replacen("behavior = \"GoTo\"", "behavior = \"GoTO\"", 1))
        .unwrap();
    let b = plain(&dir, &["validate", "broken.toml"]);
    assert_eq!(b.status.code(), Some(2));
    assert!(
        text(&b.stderr).contains("unknown behaviour \"GoTO\"; did you mean \"GoTo\"?"),
        "{}",
        text(&b.stderr)
    );
    // A sound edit is taken: the edited plan rehearses.
    std::fs::write(
        dir.join("edited.toml"),
        toml.replacen("behavior = \"GoTo\"", "behavior = \"GoTo\"\n# edited by hand", 1),
    )
    .unwrap();
    assert!(plain(&dir, &["validate", "edited.toml"]).status.success());
    let s = plain(&dir, &["simulate", "edited.toml", "--json"]);
    assert!(s.status.success(), "{}", text(&s.stderr));
    let m: serde_json::Value = serde_json::from_slice(&s.stdout).unwrap();
    assert_eq!(m["success"], true);
    let dot = plain(&dir, &["export", "edited.toml", "--format", "dot"]);
    assert!(text(&dot.stdout).starts_with("digraph \"plan for shore_ovl\""));
}

#[test]
fn a_failed_plan_is_still_written_for_the_operator_to_inspect() {
    let dir = scratch("failed-out");
    let p = dir.join("p.json");
    let data = root().join("crates/armada/tests/data/plan");
    let out = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["plan", "air.toml", "--team", "boats.team.toml", "-o"])
        .arg(&p)
        .arg("--db")
        .arg(dir.join("cases.db"))
        .current_dir(&data)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    assert_eq!(v["status"], "failed");
    assert_eq!(v["failures"][0]["fixes"][0], "relax ENVIRONMENT: usv1, usv2 would qualify");
}

/// Issue 6's rehearsal: `armada plan ... -o p.json && armada simulate p.json` runs the plan's
/// FSAs on the request's map with the team where the team file puts it; every example plan
/// rehearses to success.
#[test]
fn every_example_plan_rehearses_to_success() {
    for (name, request) in
        [("fig8", "examples/fig8.feature.data"), ("shore", "examples/shore-patrol.feature.data")]
    {
        let dir = scratch(&format!("rehearse-{name}"));
        let p = dir.join("p.json");
        let out = armada(&dir, &["plan", request, "--team", "examples/team.toml", "-o", p.to_str().unwrap()]);
        assert!(out.status.success());
        let s = plain(&dir, &["simulate", "p.json", "--json", "--seed", "3"]);
        assert!(s.status.success(), "{}", text(&s.stderr));
        let m: serde_json::Value = serde_json::from_slice(&s.stdout).unwrap();
        assert_eq!(m["success"], true, "{name}: {m:#}");
        assert_eq!(m["tasks_done"], m["tasks_total"]);
    }
}
