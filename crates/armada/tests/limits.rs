//! Inputs past armada's bounds get a clear error and exit status 2, never a panic, an abort
//! or a run that never ends: bindings nested 2,000 deep in a CDL file, a scenario whose step is
//! 1e-300 s, a file it names that is not UTF-8, ids tens of thousands of characters long in the tables armada prints.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-limits-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn armada(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(args)
        .current_dir(dir)
        .env("ARMADA_DB", dir.join("cases.db"))
        .output()
        .unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn refused(out: &Output) -> String {
    let e = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{e}");
    assert!(!e.contains("panicked") && !e.contains("overflow"), "{e}");
    e
}

#[test]
fn a_cdl_file_nested_two_thousand_deep_is_refused_at_its_line() {
    let dir = scratch("cdl");
    let mut text = String::from("instBP $M from movement(\n");
    for i in 0..2_000 {
        text.push_str(&format!("a{i} = B{i}:DRIVE_W_SPIN(\n"));
    }
    text.push_str(&")".repeat(2_001));
    text.push_str(";\n");
    std::fs::write(dir.join("deep.cdl"), &text).unwrap();
    for command in ["import", "validate"] {
        let out = armada(&dir, &[command, "deep.cdl"]);
        assert_eq!(
            refused(&out),
            "armada: deep.cdl:66:7: expected bindings nested at most 64 deep, found one nested deeper\n",
            "{command}"
        );
    }
}

#[test]
fn a_scenario_whose_step_is_tiny_is_refused_not_run_for_ever() {
    let dir = scratch("dt");
    std::fs::write(
        dir.join("team.toml"),
        "[[robot]]\nid = \"usv1\"\nvehicle = \"USV\"\nposition = [100.0, 100.0]\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("mission.toml"),
        "kind = \"mission\"\nname = \"m\"\n[[robot]]\nid = \"usv1\"\n[robot.fsa]\nstart = \"S\"\n[[robot.fsa.state]]\nid = \"S\"\nbehavior = \"Stop\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("tiny.toml"),
        "kind = \"scenario\"\nversion = 1\nname = \"tiny\"\nmap = \"sea-mines\"\nteam = \"team.toml\"\nmission = \"mission.toml\"\ntime_limit = 60.0\ndt = 1e-300\n",
    )
    .unwrap();
    let out = armada(&dir, &["simulate", "tiny.toml"]);
    assert_eq!(
        refused(&out),
        "armada: tiny.toml: expected at most 345600 steps (time_limit / dt), found 60 s / 1e-300 s: give a larger dt or a shorter time_limit\n"
    );
}

#[test]
fn a_file_a_scenario_names_that_is_not_utf8_is_refused_at_its_line_and_column() {
    let dir = scratch("utf8");
    std::fs::write(
        dir.join("team.toml"),
        b"[[robot]]\nid = \"usv1\"\n# caf\xe9\nvehicle = \"USV\"\nposition = [100.0, 100.0]\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("mission.toml"),
        "kind = \"mission\"\nname = \"m\"\n[[robot]]\nid = \"usv1\"\n[robot.fsa]\nstart = \"S\"\n[[robot.fsa.state]]\nid = \"S\"\nbehavior = \"Stop\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "kind = \"scenario\"\nversion = 1\nname = \"s\"\nmap = \"sea-mines\"\nteam = \"team.toml\"\nmission = \"mission.toml\"\ntime_limit = 60.0\n",
    )
    .unwrap();
    let out = armada(&dir, &["simulate", "s.toml"]);
    assert_eq!(
        refused(&out),
        "armada: team.toml:3:6: expected UTF-8 text, found the byte 0xe9, which is not\n"
    );
}

#[test]
fn an_id_longer_than_the_formatters_widest_column_is_printed_whole() {
    let dir = scratch("ids");
    let long = "u".repeat(70_000);
    let team = format!("[[robot]]\nid = \"{long}\"\nvehicle = \"USV\"\nposition = [100.0, 100.0]\n");
    std::fs::write(dir.join("team.toml"), &team).unwrap();
    let out = armada(&dir, &["validate", "team.toml"]);
    let e = stderr(&out);
    assert!(out.status.success(), "{e}");
    let printed = String::from_utf8(out.stdout).unwrap();
    assert!(printed.contains(&long), "the id is printed whole");
    let request = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/fig8.feature.data");
    let request = request.display().to_string();
    let out = armada(&dir, &["plan", &request, "--team", "team.toml", "-o", "plan.json"]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
    assert!(String::from_utf8(out.stdout).unwrap().contains(&long));
    let out = armada(&dir, &["simulate", "plan.json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8(out.stdout).unwrap().contains(&long));
}
