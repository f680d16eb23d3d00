//! `armada experiment` end to end: the runtime-vs-lesioned harness writes its table, runs,
//! summary and charts, the same files for the same seed; a flag an experiment does not take is
//! refused.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-experiment-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn armada(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armada")).args(args).output().unwrap()
}

fn small_run(out: &Path) -> serde_json::Value {
    let o = armada(&[
        "experiment",
        "runtime-vs-lesioned",
        "--scenario",
        "intercept",
        "--runs",
        "4",
        "--fault-rate",
        "0.01",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn the_runtime_and_lesioned_runs_are_written_and_repeat_for_a_seed() {
    let (a, b) = (scratch("a"), scratch("b"));
    let v = small_run(&a);
    assert_eq!(v["experiment"], "runtime-vs-lesioned");
    let designs: Vec<&str> =
        v["conditions"].as_array().unwrap().iter().map(|c| c["design"].as_str().unwrap()).collect();
    // The fault rate's two designs, then the leader-lost condition's.
    assert_eq!(designs, ["runtime", "lesioned", "runtime", "lesioned"]);
    let scenarios: Vec<&str> =
        v["conditions"].as_array().unwrap().iter().map(|c| c["scenario"].as_str().unwrap()).collect();
    assert_eq!(scenarios, ["intercept", "intercept", "intercept-leader-lost", "intercept-leader-lost"]);
    for f in ["table.md", "runs.csv", "summary.json", "success-intercept.svg"] {
        assert!(a.join(f).exists(), "{f} is written");
    }
    let runs = std::fs::read_to_string(a.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 16, "a header and 2 conditions x 2 designs x 4 trials");
    small_run(&b);
    assert_eq!(runs, std::fs::read_to_string(b.join("runs.csv")).unwrap(), "same seed, same runs");
}

#[test]
fn a_flag_the_experiment_does_not_take_is_refused() {
    let o = armada(&["experiment", "goms", "--runs", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr), "armada: --runs: the goms experiment does not take it\n");
}
