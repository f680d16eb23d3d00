//! `armada assemble` end to end: the example team serves every mission type, the runtime
//! scenarios' plans are what assemble writes, bad arguments get their message and exit 2,
//! and `simulate --lesion` runs the lesioned baseline.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-assemble-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn armada(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(args)
        .arg("--db")
        .arg(dir.join("cases.db"))
        .current_dir(root())
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

#[test]
fn the_example_team_serves_every_mission_type() {
    let dir = scratch("types");
    let mut heads = String::new();
    for t in ["nmc", "intercept", "track", "inspect"] {
        let out = armada(&dir, &["assemble", "--mission-type", t, "--team", "examples/team.toml"]);
        assert!(out.status.success(), "{t}: {}", text(&out.stderr));
        let stdout = text(&out.stdout);
        // The head: the design, the leader added, and where each FSA came from.
        for line in stdout.lines().filter(|l| !l.starts_with("  ") || l.starts_with("  warning")) {
            if !line.is_empty() {
                heads.push_str(line);
                heads.push('\n');
            }
        }
        heads.push('\n');
    }
    insta::assert_snapshot!("assemble_every_type", heads);
}

#[test]
fn the_runtime_scenarios_plans_are_what_assemble_writes() {
    let dir = scratch("scenarios");
    for t in ["nmc", "intercept", "track"] {
        let team = format!("examples/scenarios/runtime-{t}.team.toml");
        let out_path = dir.join(format!("{t}.json"));
        let out = armada(
            &dir,
            &["assemble", "--mission-type", t, "--team", &team, "-o", out_path.to_str().unwrap()],
        );
        assert!(out.status.success(), "{t}: {}", text(&out.stderr));
        let written = std::fs::read_to_string(&out_path).unwrap();
        let checked_in =
            std::fs::read_to_string(root().join(format!("examples/scenarios/runtime-{t}.plan.json")))
                .unwrap();
        assert!(
            written == checked_in,
            "examples/scenarios/runtime-{t}.plan.json is stale: rerun armada assemble --mission-type {t} --team {team} -o it"
        );
    }
}

#[test]
fn every_bidder_has_the_same_fsa_but_for_its_deployment() {
    let dir = scratch("deploy");
    let out = armada(
        &dir,
        &[
            "assemble",
            "--mission-type",
            "nmc",
            "--team",
            "examples/scenarios/runtime-nmc.team.toml",
            "--deploy",
            "eod2=500,300",
            "--global",
            "MaxVelocity=6",
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let plan: serde_json::Value = serde_json::from_str(&text(&out.stdout)).unwrap();
    assert_eq!(plan["design"], "runtime");
    assert_eq!(plan["mission_type"], "nmc");
    assert_eq!(plan["globals"]["MaxVelocity"], 6.0);
    assert_eq!(plan["provenance"]["c2"]["role"], "leader");
    assert_eq!(plan["provenance"]["eod1"]["case_id"], "runtime-bidder");
    let deploy = |r: &str| plan["robots"][r]["state"][1]["params"]["Goal_Location"].clone();
    assert_eq!(deploy("eod2"), serde_json::json!([500.0, 300.0]));
    assert_eq!(deploy("eod1"), serde_json::json!([600.0, 90.0]));
    let strip = |r: &str| {
        let mut f = plan["robots"][r].clone();
        f["state"][1]["params"] = serde_json::Value::Null;
        f["transition"][1]["params"] = serde_json::Value::Null;
        f
    };
    assert_eq!(strip("eod1"), strip("eod2"));
    assert_eq!(strip("eod1"), strip("eod3"));
    let eod = &plan["sub_fsas"]["task:EODTask"];
    assert_eq!(eod["anchor"], serde_json::json!([-99999.0, -99999.0]));
    assert_eq!(plan["provenance"]["task:EODTask"]["case_id"], "eod-surface");
}

#[test]
fn bad_arguments_say_what_was_expected() {
    let dir = scratch("bad");
    let team = "examples/scenarios/runtime-nmc.team.toml";
    let cases: [(&[&str], &str); 5] = [
        (
            &["--mission-type", "nmcx", "--team", team],
            "armada: examples/scenarios/runtime-nmc.team.toml: expected a mission type (nmc, intercept, track, inspect), found \"nmcx\"\n",
        ),
        (
            &["--mission-type", "nmc", "--team", team, "--deploy", "eod1=5"],
            "armada: --deploy: expected ROBOT=X,Y (such as usv1=600,120), found \"eod1=5\"\n",
        ),
        (
            &["--mission-type", "nmc", "--team", team, "--deploy", "eod9=5,5"],
            "armada: examples/scenarios/runtime-nmc.team.toml: the team has no robot \"eod9\" (it has c2, eod1, eod2, eod3)\n",
        ),
        (
            &["--mission-type", "nmc", "--team", team, "--global", "MaxVelocity=fast"],
            "armada: --global MaxVelocity: expected a number from 0.1 to 100 m/s, found \"fast\"\n",
        ),
        (&["--mission-type", "nmc", "--team", "examples/scenarios/runtime-nmc-survey.mission.toml"], ""),
    ];
    for (args, want) in cases {
        let mut all = vec!["assemble"];
        all.extend_from_slice(args);
        let out = armada(&dir, &all);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out.stderr));
        if !want.is_empty() {
            assert_eq!(text(&out.stderr), want, "{args:?}");
        }
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn a_runtime_plan_rehearses_in_its_mission_types_world_and_the_lesion_is_a_flag() {
    // The example scenario names the plan in the world of its mission type: the same run.
    let simulate = |file: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_armada"))
            .args(["simulate", file, "--json"])
            .current_dir(root())
            .output()
            .unwrap();
        assert!(out.status.success(), "{file}: {}", text(&out.stderr));
        text(&out.stdout)
    };
    assert_eq!(
        simulate("examples/scenarios/runtime-nmc.plan.json"),
        simulate("examples/scenarios/runtime-nmc.toml")
    );
    let run = |extra: &[&str]| {
        let mut args = vec!["simulate", "examples/scenarios/runtime-intercept-faults.toml", "--json"];
        args.extend_from_slice(extra);
        let out =
            Command::new(env!("CARGO_BIN_EXE_armada")).args(&args).current_dir(root()).output().unwrap();
        assert!(out.status.success(), "{}", text(&out.stderr));
        serde_json::from_str::<serde_json::Value>(&text(&out.stdout)).unwrap()
    };
    let (runtime, lesioned) = (run(&[]), run(&["--lesion"]));
    assert_eq!((runtime["success"].clone(), runtime["reallocations"].clone()), (true.into(), 1.into()));
    assert_eq!((lesioned["success"].clone(), lesioned["reallocations"].clone()), (false.into(), 0.into()));
    assert_eq!(runtime["auctions"][0]["contractors"], serde_json::json!(["usv1", "usv2"]));
}

#[test]
fn the_hybrid_plan_recovers_a_pre_mission_task_after_a_fault() {
    let dir = scratch("hybrid");
    let plan = |hybrid: bool| {
        let out_path = dir.join(if hybrid { "hybrid.json" } else { "premission.json" });
        let mut args = vec![
            "plan",
            "examples/shore-patrol.feature.data",
            "--team",
            "examples/team.toml",
            "-o",
            out_path.to_str().unwrap(),
        ];
        if hybrid {
            args.push("--hybrid");
        }
        let out = armada(&dir, &args);
        assert!(out.status.success(), "{}", text(&out.stderr));
        out_path
    };
    let rehearse = |path: &Path| {
        let out = Command::new(env!("CARGO_BIN_EXE_armada"))
            .args(["simulate", path.to_str().unwrap(), "--fault", "uuv1=drive@30", "--json"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", text(&out.stderr));
        serde_json::from_str::<serde_json::Value>(&text(&out.stdout)).unwrap()
    };
    let (hybrid_plan, premission_plan) = (plan(true), plan(false));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&hybrid_plan).unwrap()).unwrap();
    assert_eq!(doc["design"], "hybrid");
    assert_eq!(doc["assignments"][2]["robot"], "uuv1", "the pre-mission allocation stands");
    assert_eq!(doc["robots"]["leader"]["state"][3]["params"]["awarded_to"], "uuv1");
    let task3 = |m: &serde_json::Value| {
        m["tasks"].as_array().unwrap().iter().find(|t| t["id"] == "task-3").cloned().unwrap()
    };
    // uuv1's drive fails on the way to its mine hunt: the pre-mission plan loses the task ...
    let pre = rehearse(&premission_plan);
    assert_eq!(task3(&pre)["status"], "failed");
    // ... the hybrid plan re-auctions it, and the idle uuv2 does it.
    let hyb = rehearse(&hybrid_plan);
    assert_eq!(task3(&hyb)["status"], "done", "{hyb:#}");
    assert_eq!(task3(&hyb)["robot"], "uuv2");
    let auction = hyb["auctions"].as_array().unwrap().iter().find(|a| a["task"] == 3).cloned().unwrap();
    assert_eq!(auction["contractors"], serde_json::json!(["uuv1", "uuv2"]));
    assert!(hyb["reallocations"].as_u64().unwrap() >= 1);
}

#[test]
fn in_the_hybrid_design_a_far_contractor_yields_its_task_to_a_freed_robot_much_better_placed() {
    // examples/hybrid-yield: the fast robot beside both tasks is given the first, the slow one far
    // up the shore the second; the leader (c2) is given none.
    let dir = scratch("yield");
    let plan_path = dir.join("plan.json");
    let out = armada(
        &dir,
        &[
            "plan",
            "examples/hybrid-yield/request.toml",
            "--team",
            "examples/hybrid-yield/team.toml",
            "--hybrid",
            "-o",
            plan_path.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan_path).unwrap()).unwrap();
    let given: Vec<(u64, &str)> = doc["assignments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| (a["task_id"].as_u64().unwrap(), a["robot"].as_str().unwrap()))
        .collect();
    assert_eq!(given, [(1, "ugv-fast"), (2, "ugv-slow")], "the team's leader takes no task");
    let rehearse = |extra: &[&str]| {
        let trace = dir.join(format!("trace{}.jsonl", extra.len()));
        let out = Command::new(env!("CARGO_BIN_EXE_armada"))
            .args(["simulate", plan_path.to_str().unwrap(), "--json", "--trace", trace.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", text(&out.stderr));
        let metrics: serde_json::Value = serde_json::from_str(&text(&out.stdout)).unwrap();
        (metrics, std::fs::read_to_string(trace).unwrap())
    };
    let task2 = |m: &serde_json::Value| {
        m["tasks"].as_array().unwrap().iter().find(|t| t["id"] == "task-2").cloned().unwrap()
    };
    let (hybrid, trace) = rehearse(&[]);
    assert_eq!(task2(&hybrid)["status"], "done");
    assert_eq!(task2(&hybrid)["robot"], "ugv-fast", "{hybrid:#}");
    let auction = hybrid["auctions"].as_array().unwrap().iter().find(|a| a["task"] == 2).cloned().unwrap();
    assert_eq!(auction["contractors"], serde_json::json!(["ugv-slow", "ugv-fast"]));
    assert_eq!(hybrid["reallocations"], 1);
    let why = "ugv-slow yielded it to a free robot much better placed: another robot bids 0.929, 2.0 times its own 0.473";
    assert_eq!(auction["reallocated"], serde_json::json!([why]));
    let shown = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["simulate", plan_path.to_str().unwrap()])
        .output()
        .unwrap();
    let line = format!(
        "done by ugv-fast (held by ugv-slow, then ugv-fast; auctioned again as {why}); injected at 0.5 s"
    );
    assert!(text(&shown.stdout).contains(&line), "{}", text(&shown.stdout));
    let yielded = trace.lines().find(|l| l.contains(r#""cnp":"yielded""#)).expect("a yield in the trace");
    assert!(yielded.contains(r#""robot":"ugv-slow""#) && yielded.contains("times its own"), "{yielded}");
    let again = trace.lines().find(|l| l.contains(r#""cnp":"reallocated""#)).unwrap();
    assert!(again.contains("ugv-slow yielded it to a free robot much better placed"), "{again}");
    // Lesioned, the slow robot keeps the task and finishes it far later.
    let (lesioned, trace) = rehearse(&["--lesion"]);
    assert_eq!(task2(&lesioned)["robot"], "ugv-slow");
    assert!(!trace.contains(r#""cnp":"yielded""#));
    let done_at = |m: &serde_json::Value| task2(m)["at"].as_f64().unwrap();
    assert!(
        done_at(&hybrid) * 4.0 < done_at(&lesioned),
        "{} against {}",
        done_at(&hybrid),
        done_at(&lesioned)
    );
}

#[test]
fn a_fault_flag_names_what_it_expected() {
    let out = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["simulate", "examples/scenarios/intercept.toml", "--fault", "usv1=drive"])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        text(&out.stderr),
        "armada: --fault: expected ROBOT=KIND@SECONDS (such as uuv1=drive@30), found \"usv1=drive\"\n"
    );
}
