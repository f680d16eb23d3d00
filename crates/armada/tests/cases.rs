//! `armada cases` run as a user runs it, on a case library in a temporary directory: exact
//! output, messages and exit statuses of list, show, add (a case file, or a plan's robot FSA
//! with --from-plan), remove, import (TOML and MissionLab .cbl), export, query and rate, and how
//! the library's path is chosen.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Dir(PathBuf);

impl Dir {
    fn new() -> Dir {
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::SeqCst);
        let d = std::env::temp_dir().join(format!("armada-cli-cases-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }

    fn path(&self, name: &str) -> String {
        self.0.join(name).display().to_string()
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs armada with the environment given (and no ARMADA_DB or XDG_DATA_HOME otherwise):
/// (exit status, stdout, stderr).
fn run(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_armada"));
    cmd.args(args)
        .env_remove("ARMADA_DB")
        .env_remove("XDG_DATA_HOME")
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// Runs `armada cases ARGS --db DB`.
fn cases(db: &str, args: &[&str]) -> (i32, String, String) {
    let mut all = vec!["cases"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--db", db]);
    run(&all, &[])
}

fn builtin_count() -> usize {
    std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases")).unwrap().count()
}

const CBR_DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/missionlab/cbr-demo.cbl");

#[test]
fn a_new_library_is_seeded_with_the_builtin_cases() {
    let d = Dir::new();
    let (code, out, err) = cases(&d.path("cases.db"), &["list"]);
    assert_eq!((code, err.as_str()), (0, ""));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), builtin_count() + 1);
    assert_eq!(
        lines[..3],
        [
            "ID                          KIND            FOR                  RATING  NAME",
            "biohazard                   task            BiohazardTask        0.50    Find and report a biohazard (a chemical agent)",
            "communications              task            CommunicationsTask   0.50    Relay radio traffic from a position",
        ]
    );
    assert!(out.contains("\nleader-nmc                  runtime-leader  NMC                  0.50    Runtime-CNP leader for naval mine countermeasures\n"));
    assert!(out.contains("\nruntime-bidder              runtime-bidder  *                    0.50    "));
}

#[test]
fn query_ranks_the_cases_and_says_what_matched() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let (code, out, err) = cases(
        &db,
        &["query", "Task=InterceptTask", "environment=air", "MISSION_STEALTHINESS=NOT_STEALTHY", "-n", "2"],
    );
    assert_eq!((code, err.as_str()), (0, ""));
    assert_eq!(
        out,
        "query any kind: Task=InterceptTask ENVIRONMENT=AIR MISSION_STEALTHINESS=NOT_STEALTHY\n\
         1. intercept-air  score 0.900  similarity 1.000  rating 0.50 (0 good, 0 bad)  exact branch\n\
         \x20  Intercept a vessel from the air and shadow it (task)\n\
         \x20  matched: Task=InterceptTask, ENVIRONMENT=AIR, MISSION_STEALTHINESS=NOT_STEALTHY\n\
         \x20  unmatched: none\n\
         2. intercept-stealthy  score 0.618  similarity 0.687  rating 0.50 (0 good, 0 bad)  nearest branch at MISSION_STEALTHINESS\n\
         \x20  Intercept a vessel unseen: close from behind, no broadcast (task)\n\
         \x20  matched: Task=InterceptTask, ENVIRONMENT=*\n\
         \x20  unmatched: MISSION_STEALTHINESS (asked NOT_STEALTHY, case STEALTHY)\n"
    );
    let (code, out, _) = cases(&db, &["query", "MISSION=nmc", "--kind", "leader", "-n", "1", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["query"], "runtime-leader: MISSION=NMC");
    assert_eq!(v["matches"][0]["case_id"], "leader-nmc");
    assert_eq!(v["matches"][0]["branch"], "exact");
}

#[test]
fn bad_queries_are_refused_naming_the_problem() {
    let d = Dir::new();
    let db = d.path("cases.db");
    assert_eq!(
        cases(&db, &["query", "ENVIRONMNET=AIR"]),
        (
            2,
            String::new(),
            "armada: unknown feature \"ENVIRONMNET\": neither armada's vocabulary nor any case has it; did you mean \"ENVIRONMENT\"?\n"
                .to_string()
        )
    );
    assert_eq!(
        cases(&db, &["query", "Task"]),
        (2, String::new(), "armada: expected KEY=VALUE, found \"Task\"\n".to_string())
    );
    assert_eq!(
        cases(&db, &["query", "Task=EODTask", "--kind", "boss"]),
        (
            2,
            String::new(),
            "armada: --kind: expected task, runtime-bidder or runtime-leader, found \"boss\"\n".to_string()
        )
    );
}

#[test]
fn rating_moves_a_case_up_the_ranking() {
    let d = Dir::new();
    let db = d.path("cases.db");
    assert_eq!(
        cases(&db, &["rate", "track-stealthy", "good"]),
        (0, "track-stealthy: rating 0.67 (1 good, 0 bad)\n".into(), String::new())
    );
    assert_eq!(
        cases(&db, &["rate", "track-stealthy", "good"]),
        (0, "track-stealthy: rating 0.75 (2 good, 0 bad)\n".into(), String::new())
    );
    let (_, out, _) = cases(&db, &["query", "Task=TrackTask", "-n", "1"]);
    assert!(out.starts_with("query any kind: Task=TrackTask\n1. track-stealthy  score 0.950"), "{out}");
    let (code, out, _) = cases(&db, &["rate", "track", "bad", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!((v["good"].as_u64(), v["bad"].as_u64()), (Some(0), Some(1)));
    let (code, _, err) = cases(&db, &["rate", "track", "meh"]);
    assert_eq!(code, 2);
    assert!(err.contains("invalid value 'meh'"), "{err}");
    assert_eq!(
        cases(&db, &["rate", "trak", "good"]),
        (2, String::new(), "armada: no case \"trak\" in the library; did you mean \"track\"?\n".into())
    );
}

const MY_CASE: &str = r#"kind = "case"
id = "my-steerpoint"
name = "Go to the point, slowly"
case_kind = "task"

[index]
Task = "SteerpointTask"

[[slot]]
fill = "task_location"
state = "Go"
param = "Goal_Location"

[mission]
name = "my-steerpoint"

[[mission.robot]]
id = "robot1"

[mission.robot.fsa]
start = "Start"

[[mission.robot.fsa.state]]
id = "Start"
behavior = "Stop"

[[mission.robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [1.0, 2.0] }

[[mission.robot.fsa.state]]
id = "Done"
behavior = "Stop"

[[mission.robot.fsa.transition]]
from = "Start"
to = "Go"
trigger = "Immediate"

[[mission.robot.fsa.transition]]
from = "Go"
to = "Done"
trigger = "AtGoal"
params = { Goal_Location = [1.0, 2.0] }
"#;

#[test]
fn add_show_remove_a_case() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let file = d.path("my.toml");
    std::fs::write(&file, MY_CASE).unwrap();
    assert_eq!(
        cases(&db, &["add", &file]),
        (0, "added my-steerpoint: Go to the point, slowly\n".into(), String::new())
    );
    let (code, out, _) = cases(&db, &["show", "my-steerpoint"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("kind = \"case\"\nversion = 1\nid = \"my-steerpoint\"\n"), "{out}");
    let (code, out, _) = cases(&db, &["show", "my-steerpoint", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["index"]["Task"], "SteerpointTask");
    assert_eq!(
        cases(&db, &["add", &file]),
        (
            2,
            String::new(),
            "armada: a case \"my-steerpoint\" is already in the library; remove it first, or give the new case another id\n"
                .into()
        )
    );
    assert_eq!(
        cases(&db, &["remove", "my-steerpoint"]),
        (0, "removed my-steerpoint: Go to the point, slowly\n".into(), String::new())
    );
    assert_eq!(
        cases(&db, &["show", "my-steerpoint"]),
        (
            2,
            String::new(),
            "armada: no case \"my-steerpoint\" in the library; did you mean \"steerpoint\"?\n".into()
        )
    );
}

#[test]
fn a_broken_case_file_is_refused_with_its_place() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let file = d.path("bad.toml");
    std::fs::write(&file, MY_CASE.replace("case_kind = \"task\"", "case_kind = \"tusk\"")).unwrap();
    let (code, out, err) = cases(&db, &["add", &file]);
    assert_eq!((code, out.as_str()), (2, ""));
    assert!(
        err.starts_with(&format!(
            "armada: {file}:4:13: expected one of `task`, `runtime-bidder`, `runtime-leader`, found `tusk`"
        )),
        "{err}"
    );
    std::fs::write(&file, MY_CASE.replace("behavior = \"GoTo\"", "behavior = \"GoTooo\"")).unwrap();
    assert_eq!(
        cases(&db, &["add", &file]),
        (
            2,
            String::new(),
            format!(
                "armada: {file}: case \"my-steerpoint\": error: field \"slot 1\": names the parameter \"Goal_Location\", which the state \"Go\" (GoTooo) does not take\n\
                 armada: {file}: case \"my-steerpoint\": error: field \"mission\", robot \"robot1\", state \"Go\" (GoTooo): unknown behaviour \"GoTooo\"; did you mean \"GoTo\"?\n"
            )
        )
    );
}

#[test]
fn missionlabs_case_library_imports_and_answers() {
    let d = Dir::new();
    let db = d.path("cases.db");
    assert_eq!(
        cases(&db, &["import", CBR_DEMO]),
        (
            0,
            format!(
                "imported 4 cases from {CBR_DEMO}:\n\
                 \x20 cbr-demo-inspecttask: InspectTask (cbr-demo.cbl plan 0)\n\
                 \x20 cbr-demo-intercepttask: InterceptTask (cbr-demo.cbl plan 1)\n\
                 \x20 cbr-demo-observetask: ObserveTask (cbr-demo.cbl plan 2)\n\
                 \x20 cbr-demo-eodtask: EODTask (cbr-demo.cbl plan 3)\n"
            ),
            String::new()
        )
    );
    let (_, out, _) = cases(
        &db,
        &["query", "Task=ObserveTask", "ENVIRONMENT=UNDERWATER", "Localization=UseMaps", "-n", "1"],
    );
    assert!(out.contains("1. cbr-demo-observetask  score 0.900  similarity 1.000"), "{out}");
    // Importing again is refused whole: nothing is added twice.
    let (code, _, err) = cases(&db, &["import", CBR_DEMO]);
    assert_eq!(
        (code, err.as_str()),
        (
            2,
            "armada: a case \"cbr-demo-inspecttask\" is already in the library; remove it first, or give the new case another id\n"
        )
    );
    let (_, out, _) = cases(&db, &["list"]);
    assert_eq!(out.lines().count(), builtin_count() + 5);
}

#[test]
fn export_writes_every_case_and_they_import_back() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let out_dir = d.path("exported");
    assert_eq!(
        cases(&db, &["export", &out_dir]),
        (0, format!("exported {} cases to {out_dir}\n", builtin_count()), String::new())
    );
    let mut names: Vec<String> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), builtin_count());
    assert!(names.contains(&"runtime-bidder.toml".to_string()));
    let other = d.path("other.db");
    assert_eq!(cases(&other, &["remove", "loiter"]).0, 0);
    let file = format!("{out_dir}/loiter.toml");
    assert_eq!(
        cases(&other, &["import", &file]),
        (
            0,
            format!("imported 1 case from {file}:\n  loiter: Loiter over a point until told to leave\n"),
            String::new()
        )
    );
}

#[test]
fn a_file_that_is_not_a_case_library_is_refused_and_left_alone() {
    let d = Dir::new();
    let notes = d.path("notes.txt");
    std::fs::write(&notes, "shopping: eggs, milk\n").unwrap();
    assert_eq!(
        cases(&notes, &["list"]),
        (
            2,
            String::new(),
            format!(
                "armada: {notes}: is not an armada case library: it is not an SQLite database at all (give --db a new path, or the path of an armada case library)\n"
            )
        )
    );
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "shopping: eggs, milk\n");
}

#[test]
fn the_library_path_comes_from_db_then_armada_db_then_xdg_data_home() {
    let d = Dir::new();
    let xdg = d.path("xdg");
    let env_db = d.path("env.db");
    let flag_db = d.path("flag.db");
    let count = |out: &str| out.lines().count();
    // XDG_DATA_HOME alone.
    let (code, out, _) = run(&["cases", "list"], &[("XDG_DATA_HOME", &xdg)]);
    assert_eq!((code, count(&out)), (0, builtin_count() + 1));
    assert!(Path::new(&xdg).join("armada/cases.db").exists());
    // ARMADA_DB wins over XDG_DATA_HOME.
    let (code, _, _) =
        run(&["cases", "remove", "loiter"], &[("XDG_DATA_HOME", &xdg), ("ARMADA_DB", &env_db)]);
    assert_eq!(code, 0);
    let (_, out, _) = run(&["cases", "list"], &[("ARMADA_DB", &env_db)]);
    assert_eq!(count(&out), builtin_count());
    let (_, out, _) = run(&["cases", "list"], &[("XDG_DATA_HOME", &xdg)]);
    assert_eq!(count(&out), builtin_count() + 1, "the XDG library still has loiter");
    // --db wins over both.
    let (_, out, _) =
        run(&["cases", "list", "--db", &flag_db], &[("ARMADA_DB", &env_db), ("XDG_DATA_HOME", &xdg)]);
    assert_eq!(count(&out), builtin_count() + 1);
    assert!(Path::new(&flag_db).exists());
}

const FIG8: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/fig8.feature.data");
const TEAM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/team.toml");

/// The fig8 plan (uav1 intercepts, from case intercept-air), planned on the library `db`, edited
/// by `edit` and written as `name` into the directory.
fn fig8_plan(d: &Dir, db: &str, name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let plan = d.path("fig8.json");
    if !Path::new(&plan).exists() {
        let (code, _, err) = run(&["plan", FIG8, "--team", TEAM, "-o", &plan, "--db", db], &[]);
        assert_eq!((code, err.as_str()), (0, ""));
    }
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    edit(&mut v);
    let path = d.path(name);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

#[test]
fn a_plans_fsa_is_added_as_a_case_and_retrieved_like_any() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let plan = fig8_plan(&d, &db, "plan.json", |_| {});
    assert_eq!(
        cases(&db, &["add", "--from-plan", &plan, "--robot", "uav1"]),
        (0, "added intercept-air-uav1: uav1's FSA from plan \"plan for shore_ovl\"\n".into(), String::new())
    );
    let (code, out, _) = cases(&db, &["show", "intercept-air-uav1", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["case_kind"], "task");
    assert_eq!(v["author"], "armada cases add");
    assert_eq!(v["index"]["Task"], "InterceptTask");
    assert_eq!(v["index"]["ENVIRONMENT"], "AIR");
    assert_eq!(
        v["notes"],
        "Saved from plan \"plan for shore_ovl\", robot uav1, adapted from case intercept-air, by armada cases add."
    );
    assert_eq!(v["mission"]["robot"][0]["id"], "uav1");
    assert!(!v["slot"].as_array().unwrap().is_empty(), "intercept-air's slots fit: {v}");
    // Retrieved as the planner would retrieve it.
    let (code, out, _) = cases(&db, &["query", "Task=InterceptTask", "ENVIRONMENT=AIR", "-n", "2"]);
    assert_eq!(code, 0);
    assert_eq!(
        out.lines().filter(|l| l.starts_with(|c: char| c.is_ascii_digit())).collect::<Vec<_>>(),
        [
            "1. intercept-air  score 0.900  similarity 1.000  rating 0.50 (0 good, 0 bad)  exact branch",
            "2. intercept-air-uav1  score 0.900  similarity 1.000  rating 0.50 (0 good, 0 bad)  exact branch",
        ]
    );
    // Every option of the server's save, and the JSON answer.
    let (code, out, err) = cases(
        &db,
        &[
            "add",
            "--from-plan",
            &plan,
            "--robot",
            "uav1",
            "--id",
            "intercept-fig8",
            "--name",
            "Intercept off the shore, from the air",
            "--notes",
            "Flown in the fig8 rehearsal.",
            "--json",
        ],
    );
    assert_eq!((code, err.as_str()), (0, ""));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v, serde_json::json!({ "added": ["intercept-fig8"], "diagnostics": [] }));
    let (_, out, _) = cases(&db, &["show", "intercept-fig8", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["name"], "Intercept off the shore, from the air");
    assert_eq!(
        v["notes"],
        "Flown in the fig8 rehearsal.\nSaved from plan \"plan for shore_ovl\", robot uav1, adapted from case intercept-air, by armada cases add."
    );
    // The same id twice is refused.
    assert_eq!(
        cases(&db, &["add", "--from-plan", &plan, "--robot", "uav1"]),
        (
            2,
            String::new(),
            "armada: a case \"intercept-air-uav1\" is already in the library; remove it first, or give the new case another id\n"
                .into()
        )
    );
}

#[test]
fn a_plan_naming_no_such_robot_is_refused_with_the_robots_it_has() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let plan = fig8_plan(&d, &db, "plan.json", |_| {});
    assert_eq!(
        cases(&db, &["add", "--from-plan", &plan, "--robot", "boat"]),
        (
            2,
            String::new(),
            format!(
                "armada: {plan}: --robot: expected a robot with an FSA in the plan (uav1), found \"boat\"\n"
            )
        )
    );
    // usv1 is in the team but idle: the plan has no FSA for it.
    let (code, _, err) = cases(&db, &["add", "--from-plan", &plan, "--robot", "usv1"]);
    assert_eq!(code, 2);
    assert!(err.contains("found \"usv1\"; did you mean \"uav1\"?"), "{err}");
    let (_, out, _) = cases(&db, &["list"]);
    assert_eq!(out.lines().count(), builtin_count() + 1, "nothing added");
}

#[test]
fn a_plan_with_validation_errors_is_refused() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let plan =
        fig8_plan(&d, &db, "bad.json", |v| v["robots"]["uav1"]["state"][1]["behavior"] = "GoToo".into());
    assert_eq!(
        cases(&db, &["add", "--from-plan", &plan, "--robot", "uav1"]),
        (
            2,
            String::new(),
            format!(
                "armada: {plan}: error: robot \"uav1\", state \"Approach\" (GoToo): unknown behaviour \"GoToo\"; did you mean \"GoTo\"?\n\
                 armada: {plan}: not valid: 1 error; a case is saved only from a valid plan\n"
            )
        )
    );
    let (_, out, _) = cases(&db, &["list"]);
    assert_eq!(out.lines().count(), builtin_count() + 1, "nothing added");
}

#[test]
fn a_case_with_a_warning_is_added_and_the_warning_said_on_stderr() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let plan = fig8_plan(&d, &db, "spare.json", |v| {
        v["robots"]["uav1"]["state"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({ "id": "Spare", "behavior": "Stop" }));
    });
    let (code, out, err) =
        cases(&db, &["add", "--from-plan", &plan, "--robot", "uav1", "--id", "spare", "--json"]);
    assert_eq!(
        (code, err),
        (
            0,
            format!(
                "armada: {plan}: case \"spare\": warning: field \"mission\", robot \"uav1\", state \"Spare\" (Stop): cannot be reached from the start state \"Start\"\n"
            )
        )
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["added"], serde_json::json!(["spare"]));
    assert_eq!(v["diagnostics"][0]["severity"], "warning");
    assert_eq!(cases(&db, &["show", "spare"]).0, 0);
}

#[test]
fn from_plan_options_go_with_from_plan_only() {
    let d = Dir::new();
    let db = d.path("cases.db");
    let plan = fig8_plan(&d, &db, "plan.json", |_| {});
    let (code, _, err) = cases(&db, &["add", "--from-plan", &plan]);
    assert_eq!(code, 2);
    assert!(err.contains("--robot <R>"), "{err}");
    let (code, _, err) = cases(&db, &["add", &plan, "--robot", "uav1"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot be used with") && err.contains("--robot <R>"), "{err}");
    assert_eq!(
        cases(&db, &["add", "--from-plan", &plan, "--robot", "uav1", "--id", "no spaces"]),
        (
            2,
            String::new(),
            "armada: --id: expected an id of letters, digits, '.', '_' and '-' starting with a letter or digit, at most 64 characters, found \"no spaces\"\n"
                .into()
        )
    );
}
