//! Inputs past armada's bounds get a clear error and exit status 2, never a panic, an abort
//! or a run that never ends: bindings nested 2,000 deep in a CDL file, a scenario whose step is
//! 1e-300 s, a file it names that is not UTF-8, a robot id longer than the network carries, a 100,000 x 2 bid matrix for the optimal allocator, a ring of 3,000 sub-FSAs, names tens of thousands of characters long in the tables armada prints, a task name of 3.9 MB, JSON and TOML nested 100,000 deep, a line of 100,000 characters in an error.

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
    let scenario = std::fs::read_to_string(dir.join("tiny.toml")).unwrap();
    for (line, expected) in [
        ("dt = 1e300", "expected dt from above 0 to 10 seconds, found 1e300"),
        ("dt = 0.5\nfault_rate = 2.0", "expected fault_rate from 0 to 1 per robot per second, found 2"),
        ("dt = 0.5\nfault_rate = -1e-9", "expected fault_rate from 0 to 1 per robot per second, found -1e-9"),
    ] {
        std::fs::write(dir.join("bad.toml"), scenario.replace("dt = 1e-300", line)).unwrap();
        for command in ["validate", "simulate"] {
            let out = armada(&dir, &[command, "bad.toml"]);
            assert_eq!(refused(&out), format!("armada: bad.toml: {expected}\n"), "{command} {line}");
        }
    }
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

#[test]
fn a_task_name_megabytes_long_is_planned_without_a_search_for_what_it_meant() {
    // 3.9 MB: the did-you-mean once built a table of every pair of characters (19 s, 1 GB per
    // plan); a task name outside the vocabulary is a warning, and the plan is made.
    let dir = scratch("huge-name");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let huge = "x".repeat(3_900_000);
    let request = std::fs::read_to_string(root.join("examples/fig8.toml")).unwrap();
    let request = request.replacen("name = \"InterceptTask\"", &format!("name = \"{huge}\""), 1);
    std::fs::write(dir.join("request.toml"), request).unwrap();
    let team = root.join("examples/team.toml").display().to_string();
    let started = std::time::Instant::now();
    for command in
        [&["validate", "request.toml"][..], &["plan", "request.toml", "--team", &team, "-o", "plan.json"]]
    {
        let out = armada(&dir, command);
        let e = stderr(&out);
        assert!(out.status.success(), "{}", &e[..e.len().min(300)]);
        let said = format!("{}{e}", String::from_utf8_lossy(&out.stdout));
        assert!(said.contains("warning: task 2"), "{}", &said[..said.len().min(300)]);
        assert!(!said.contains("did you mean"), "{}", &said[..said.len().min(300)]);
    }
    assert!(dir.join("plan.json").exists());
    eprintln!("validate and plan of a 3.9 MB task name: {:.2} s", started.elapsed().as_secs_f64());
}

#[test]
fn json_and_toml_nested_deeply_are_refused_at_their_place() {
    let dir = scratch("nesting");
    let n = 100_000;
    let json = format!("{{\"kind\":\"mission\",\"x\":{}{}}}", "[".repeat(n), "]".repeat(n));
    std::fs::write(dir.join("deep.json"), json).unwrap();
    std::fs::write(
        dir.join("deep.toml"),
        format!("kind = \"mission\"\nx = {}{}\n", "[".repeat(n), "]".repeat(n)),
    )
    .unwrap();
    std::fs::write(
        dir.join("tables.toml"),
        format!("kind = \"mission\"\nx = {}1{}\n", "{a=".repeat(n), "}".repeat(n)),
    )
    .unwrap();
    for (file, expected) in [
        ("deep.json", "armada: deep.json:1:149: recursion limit exceeded\n"),
        ("deep.toml", "armada: deep.toml:2:85: cannot recurse further; max recursion depth met\n"),
        ("tables.toml", "armada: tables.toml:2:245: cannot recurse further; max recursion depth met\n"),
    ] {
        assert_eq!(refused(&armada(&dir, &["validate", file])), expected, "{file}");
    }
}

#[test]
fn a_line_of_a_hundred_thousand_characters_is_named_not_echoed() {
    let dir = scratch("echo");
    std::fs::write(dir.join("brackets.feature.data"), "[".repeat(100_000)).unwrap();
    assert_eq!(
        refused(&armada(&dir, &["validate", "brackets.feature.data"])),
        format!(
            "armada: brackets.feature.data:1:1: expected a line kind (overlay, cnp, global-feature, task, coordinate, geo-coordinate, via-point, feature, task-constraints, robot-constraints), found `{}... (99940 more characters)`\n",
            "[".repeat(60)
        )
    );
    std::fs::write(dir.join("bids.csv"), format!("0.5,{}\n", "9".repeat(200_000))).unwrap();
    assert_eq!(
        refused(&armada(&dir, &["allocate", "--bids", "bids.csv"])),
        format!(
            "armada: bids.csv:1:5: expected a bid from 0 to 1, found {}... (199940 more characters)\n",
            "9".repeat(60)
        )
    );
}
