//! The `armada` binary run on files: the good paths of validate, import, export and
//! primitives, with exact output, and snapshots of the outputs people read.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// Runs armada in the workspace root, with `stdin` as its input.
fn armada(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

fn ok(args: &[&str], stdin: &str) -> String {
    let out = armada(args, stdin);
    assert!(out.status.success(), "armada {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn fails(args: &[&str], stdin: &str) -> (i32, String) {
    let out = armada(args, stdin);
    assert!(out.stdout.is_empty() || !out.status.success());
    (out.status.code().unwrap(), String::from_utf8(out.stderr).unwrap())
}

const BIDDER: &str = "../shared/missionlab/sample-type-I-bidder.cdl";

#[test]
fn validate_prints_the_fig8_request() {
    assert_eq!(
        ok(&["validate", "examples/fig8.feature.data"], ""),
        "examples/fig8.feature.data: a mission request (MissionLab .feature.data)
  overlay: shore_ovl
  allocation: pre-mission (CNP_MODE_PREMISSION)
  globals:
    NumberOfRobots = 41
    MaxVelocity = 5
    Aggressiveness = 0.25
  1 task:
    task 2 InterceptTask at (410.88, 254.08)
      features: ENVIRONMENT = AIR, MISSION_STEALTHINESS = NOT_STEALTHY
      constraints: ENVIRONMENT = AIR, MISSION_STEALTHINESS = NOT_STEALTHY
examples/fig8.feature.data: valid
"
    );
}

#[test]
fn the_toml_example_is_the_figure_in_armadas_form() {
    let from_figure = ok(&["export", "examples/fig8.feature.data", "--format", "toml"], "");
    let example = std::fs::read_to_string(root().join("examples/fig8.toml")).unwrap();
    let without_comments: String =
        example.lines().filter(|l| !l.starts_with('#')).map(|l| format!("{l}\n")).collect();
    assert_eq!(from_figure, without_comments);
    let back = ok(&["export", "examples/fig8.toml", "--format", "feature-data"], "");
    let figure = std::fs::read_to_string(root().join("examples/fig8.feature.data")).unwrap();
    let canonical = figure
        .replace("PERMISSION", "PREMISSION")
        .replace("\"MISSION_\nSTEALTHINESS\"", "\"MISSION_STEALTHINESS\"");
    assert_eq!(back, canonical);
}

#[test]
fn validate_summarises_the_example_team() {
    let out = ok(&["validate", "examples/team.toml"], "");
    assert!(out.starts_with("examples/team.toml: a team of 8 robots (TOML)\n"), "{out}");
    assert!(
        out.contains("  uuv1  UUV at (620, 100), speed 2.5, fuel 100%, stealthy, sensors SONAR MAD\n"),
        "{out}"
    );
    assert!(out.ends_with("examples/team.toml: valid\n"));
}

#[test]
fn validate_reads_a_scenario_as_simulate_does() {
    assert_eq!(
        ok(&["validate", "examples/scenarios/runtime-nmc.toml"], ""),
        "examples/scenarios/runtime-nmc.toml: a scenario (TOML): runtime-nmc\n  map: 900 x 750 m\n  5 robots, 9 tasks, 0 vessels, 9 mines\n  time limit 3600 s, step 0.5 s\nexamples/scenarios/runtime-nmc.toml: valid\n"
    );
}

#[test]
fn the_imported_bidder_draws_five_states_and_seven_transitions() {
    let mission = ok(&["import", BIDDER], "");
    let dot = ok(&["export", "-", "--format", "dot"], &mission);
    let states = dot.lines().filter(|l| l.contains(" [label=<") && !l.contains("->")).count();
    let transitions = dot.lines().filter(|l| l.contains(" -> ")).count();
    assert_eq!((states, transitions), (5, 7));
    insta::assert_snapshot!("bidder_dot", dot);
}

#[test]
fn the_imported_bidder_as_toml() {
    insta::assert_snapshot!("bidder_toml", ok(&["import", BIDDER], ""));
}

#[test]
fn scxml_export_is_well_formed_and_nests_sub_fsas() {
    let mission = ok(&["import", BIDDER], "");
    let scxml = ok(&["export", "-", "--format", "scxml"], &mission);
    let doc = roxmltree::Document::parse(&scxml).unwrap();
    let states = doc.descendants().filter(|n| n.has_tag_name("state")).count();
    assert_eq!(states, 1 + 5, "one state for the robot, five for its FSA");
    insta::assert_snapshot!("bidder_scxml", scxml);
    // The won-task dispatcher, a bare FSA, exports as a region of its own.
    let sub = ok(&["import", "../shared/missionlab/subfsa_run_won_task.cdl"], "");
    let scxml = ok(&["export", "-", "--format", "scxml"], &sub);
    let doc = roxmltree::Document::parse(&scxml).unwrap();
    assert_eq!(doc.descendants().filter(|n| n.has_tag_name("transition")).count(), 20);
}

#[test]
fn dot_output_renders_with_graphviz() {
    let have_dot = Command::new("dot").arg("-V").stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    if !have_dot {
        assert!(std::env::var_os("CI").is_none(), "CI must install graphviz (.ci/run does)");
        eprintln!("skipped: graphviz `dot` is not installed");
        return;
    }
    for cdl in ["sample-type-I-nmc.cdl", "subfsa_run_won_task.cdl", "sample_intercept.cdl"] {
        let mission = ok(&["import", &format!("../shared/missionlab/{cdl}")], "");
        let dot = ok(&["export", "-", "--format", "dot"], &mission);
        let mut child = Command::new("dot")
            .arg("-Tsvg")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(dot.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success() && out.stderr.is_empty(),
            "{cdl}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn missions_convert_between_toml_and_json_unchanged() {
    let toml = ok(&["import", "../shared/missionlab/sample-type-I-nmc.cdl"], "");
    let json = ok(&["export", "-", "--format", "json"], &toml);
    assert_eq!(ok(&["export", "-", "--format", "toml"], &json), toml);
}

#[test]
fn output_files_are_written_whole_and_bad_input_leaves_them_alone() {
    let dir = std::env::temp_dir().join(format!("armada-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("bidder.json");
    let out_s = out.to_str().unwrap();
    ok(&["import", BIDDER, "-o", out_s], "");
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.starts_with("{\n  \"kind\": \"mission\""), "-o with .json writes JSON");
    let (code, err) = fails(&["import", "-", "-o", out_s], "bindArch AuRA.naval\n");
    assert_eq!((code, err.as_str()), (2, "armada: <stdin>:1:20: expected `;`, found end of file\n"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), written, "the file a user saved is untouched");
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(leftovers.len(), 1, "no temporary files left: {leftovers:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_name_the_file_and_exit_2() {
    assert_eq!(
        fails(&["validate", "nope.toml"], ""),
        (2, "armada: nope.toml: cannot read: no such file\n".into())
    );
    assert_eq!(
        fails(&["export", "examples/team.toml", "--format", "dot"], ""),
        (2, "armada: examples/team.toml: a team cannot be exported as DOT: DOT draws missions\n".into())
    );
    assert_eq!(
        fails(&["export", "examples/fig8.toml", "--format", "scxml"], ""),
        (2, "armada: examples/fig8.toml: a mission request cannot be exported as SCXML: SCXML holds missions\n".into())
    );
    let (code, err) = fails(&["validate"], "");
    assert_eq!(code, 2);
    assert!(err.contains("required"), "{err}");
}

#[test]
fn validate_json_lists_diagnostics() {
    let bad = "kind = \"mission\"\nname = \"m\"\n[[robot]]\nid = \"r\"\n[robot.fsa]\nstart = \"S\"\n[[robot.fsa.state]]\nid = \"S\"\nbehavior = \"GoTo\"\n";
    let out = armada(&["validate", "--json", "-"], bad);
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["valid"], false);
    assert_eq!(v["kind"], "mission");
    let messages: Vec<&str> =
        v["diagnostics"].as_array().unwrap().iter().map(|d| d["message"].as_str().unwrap()).collect();
    assert_eq!(
        messages,
        [
            "missing parameter \"Goal_Location\": GoTo needs a map point [x, y]",
            "has no way out, and its behaviour GoTo does not end a mission (only Stop, Terminate, TerminateMission do)"
        ]
    );
    assert_eq!(v["diagnostics"][0]["place"][0], serde_json::json!({"part": "robot", "id": "r"}));
}

#[test]
fn primitives_lists_the_catalogue() {
    let text = ok(&["primitives"], "");
    assert!(text.starts_with("Behaviours ("));
    assert!(text.contains("  CNP_ExecuteWonTask: Execute the task this robot won at auction"));
    let json: serde_json::Value = serde_json::from_str(&ok(&["primitives", "--json"], "")).unwrap();
    let triggers: Vec<&str> =
        json["triggers"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert!(triggers.contains(&"CNP_TaskRenegingNotified"));
    let near = json["triggers"].as_array().unwrap().iter().find(|t| t["name"] == "Near").unwrap();
    assert_eq!(
        near["params"][1],
        serde_json::json!({"name": "Distance", "type": "number", "min": 0.0, "max": 100000.0, "unit": "m", "default": 10.0, "description": "the distance that decides the trigger"})
    );
}
