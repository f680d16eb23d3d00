//! Inputs past armada's bounds get a clear error and exit status 2, never a panic, an abort
//! or a run that never ends: bindings nested 2,000 deep in a CDL file, a scenario whose step is
//! 1e-300 s, a file it names that is not UTF-8, a robot id longer than the network carries, a 100,000 x 2 bid matrix for the optimal allocator, a ring of 3,000 sub-FSAs, names tens of thousands of characters long in the tables armada prints.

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

/// The network's envelope carries its sender's id in 255 bytes at most: a longer robot id is
/// refused by every command, not only by `run --processes` (whose world used to drop all
/// such a robot's messages and report a failure with exit status 0).
#[test]
fn a_robot_id_longer_than_the_network_carries_is_refused_by_every_command() {
    let dir = scratch("robot-id");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let long = "a".repeat(300);
    let team = std::fs::read_to_string(root.join("examples/team.toml")).unwrap();
    std::fs::write(dir.join("team.toml"), team.replace("\"usv1\"", &format!("\"{long}\""))).unwrap();
    let plan = std::fs::read_to_string(root.join("examples/scenarios/runtime-intercept.plan.json")).unwrap();
    std::fs::write(dir.join("plan.json"), plan.replace("\"usv1\"", &format!("\"{long}\""))).unwrap();
    let request = root.join("examples/shore-patrol.feature.data");
    let planned = armada(&dir, &["plan", request.to_str().unwrap(), "--team", "team.toml", "-o", "out.json"]);
    let expected =
        "expected a robot id of at most 255 bytes (every network message carries it), found one of 300";
    assert!(refused(&planned).contains(expected), "{}", stderr(&planned));
    assert!(!dir.join("out.json").exists());
    for command in
        [&["validate", "plan.json"][..], &["simulate", "plan.json"], &["run", "--processes", "plan.json"]]
    {
        let out = armada(&dir, command);
        let e = refused(&out);
        assert!(
            e.contains("expected a robot id of at most 255 bytes")
                || e.contains("expected an id of at most 255 bytes"),
            "{command:?}: {e}"
        );
    }
}

/// The optimal allocator on a long thin bid matrix: 100,000 tasks for 2 robots (and the
/// other way round) used to be padded square (80 GB) and abort; the rectangular solver takes
/// the shorter side as rows.
#[test]
fn the_optimal_allocator_takes_a_long_thin_matrix_without_padding_it() {
    let dir = scratch("lap");
    let bid = |k: usize| format!("0.{:03}", 1 + (k * 7919) % 998);
    let tall: String = (0..100_000).map(|t| format!("{},{}\n", bid(2 * t), bid(2 * t + 1))).collect();
    let wide: String = (0..2)
        .map(|t| (0..100_000).map(|r| bid(t * 100_000 + r)).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(dir.join("tall.csv"), tall).unwrap();
    std::fs::write(dir.join("wide.csv"), wide).unwrap();
    let out = armada(&dir, &["allocate", "--bids", "tall.csv", "--allocator", "optimal"]);
    // 99,998 tasks are left without a robot: exit 3, the allocation printed.
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let printed = String::from_utf8(out.stdout).unwrap();
    assert_eq!(printed.lines().filter(|l| l.contains(" -> robot ")).count(), 2);
    assert!(
        printed.contains("(2 of 100000 tasks allocated by optimal)"),
        "{}",
        printed.lines().last().unwrap_or("")
    );
    let out = armada(&dir, &["allocate", "--bids", "wide.csv", "--allocator", "optimal"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let printed = String::from_utf8(out.stdout).unwrap();
    assert!(printed.contains("(2 of 2 tasks allocated by optimal)"), "{printed}");
}

/// 3,000 sub-FSAs each running the next, the last the first: the cycle check is near-linear
/// and tells each member its cycle (it took 100 s: each member searched the whole ring).
#[test]
fn a_ring_of_three_thousand_sub_fsas_is_found_once() {
    let dir = scratch("ring");
    let n = 3000;
    let mut text = String::from(
        "kind = \"mission\"\nname = \"ring\"\n[[robot]]\nid = \"usv1\"\n[robot.fsa]\nstart = \"Start\"\n[[robot.fsa.state]]\nid = \"Start\"\nbehavior = \"StartSubMission\"\nrun = \"S0\"\n",
    );
    for i in 0..n {
        let next = (i + 1) % n;
        text.push_str(&format!(
            "[sub_fsa.S{i}]\nstart = \"A\"\n[[sub_fsa.S{i}.state]]\nid = \"A\"\nbehavior = \"StartSubMission\"\nrun = \"S{next}\"\n"
        ));
    }
    std::fs::write(dir.join("ring.toml"), text).unwrap();
    let started = std::time::Instant::now();
    let out = armada(&dir, &["validate", "ring.toml"]);
    eprintln!("validate of a ring of {n} sub-FSAs: {:.2} s", started.elapsed().as_secs_f64());
    let e = refused(&out);
    assert_eq!(e.matches("runs itself").count(), n, "each member of the ring is told");
    assert!(
        e.contains("error: sub-FSA \"S0\": runs itself: S0 -> S1 -> S2 -> "),
        "{}",
        &e[..e.len().min(2000)]
    );
    assert!(e.contains("-> ... (2969 more) -> S2999 -> S0\n"), "the cycle is shortened");
}

#[test]
fn a_name_longer_than_the_formatters_widest_column_is_printed_whole() {
    let dir = scratch("ids");
    let long = "u".repeat(70_000);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mission = format!(
        "kind = \"mission\"\nname = \"m\"\n[[robot]]\nid = \"usv1\"\n[robot.fsa]\nstart = \"{long}\"\n[[robot.fsa.state]]\nid = \"{long}\"\nbehavior = \"Stop\"\n"
    );
    std::fs::write(dir.join("mission.toml"), mission).unwrap();
    let out = armada(&dir, &["validate", "mission.toml"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8(out.stdout).unwrap().contains(&long), "the state id is printed whole");
    // A task of that name planned and rehearsed: the plan's tables print it whole.
    let request = std::fs::read_to_string(root.join("examples/fig8.toml")).unwrap();
    let request = request.replacen("name = \"InterceptTask\"", &format!("name = \"{long}\""), 1);
    std::fs::write(dir.join("request.toml"), request).unwrap();
    let team = root.join("examples/team.toml").display().to_string();
    let out = armada(&dir, &["plan", "request.toml", "--team", &team, "-o", "plan.json"]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
    assert!(String::from_utf8(out.stdout).unwrap().contains(&long));
    let out = armada(&dir, &["simulate", "plan.json"]);
    assert!(out.status.success(), "{}", stderr(&out));
}
