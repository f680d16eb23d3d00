//! Behaviour that must not change by accident: every example scenario's report, JSON metrics
//! and trace, the example plans and their rehearsals and repairs, the assembled runtime plans,
//! and the runs of `armada experiment runtime-vs-lesioned`, each reduced to a SHA-256 digest
//! and compared with `data/behaviour.digests`.
//!
//! A change meant to alter behaviour re-blesses the file and says why in its commit:
//! `ARMADA_BLESS=1 cargo test -p armada --test behaviour` (add `--release -- --include-ignored`
//! for the full 6,000-run experiment, which the plain test leaves to a release build).
//! `ARMADA_BIN=PATH` runs another build of armada against the same file (an older commit's,
//! to bless the digests it gave).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn digests_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/behaviour.digests")
}

fn hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// A scratch directory for one test, with its own case library.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("armada-behaviour-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn path(&self, name: &str) -> String {
        self.0.join(name).display().to_string()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs armada in the workspace root; the digest of its exit status, stdout and stderr (with
/// the scratch directory's name taken out), and of each file it was to write.
fn run(scratch: &Scratch, args: &[&str], files: &[&str], out: &mut BTreeMap<String, String>, name: &str) {
    let bin = std::env::var("ARMADA_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_armada").to_string());
    let output = Command::new(bin)
        .args(args)
        .current_dir(root())
        .env("ARMADA_DB", scratch.path("cases.db"))
        .output()
        .unwrap();
    let scrub = |b: &[u8]| String::from_utf8_lossy(b).replace(&scratch.0.display().to_string(), "SCRATCH");
    let text = format!(
        "exit {:?}\n--- stdout\n{}--- stderr\n{}",
        output.status.code(),
        scrub(&output.stdout),
        scrub(&output.stderr)
    );
    out.insert(format!("{name} output"), hex(text.as_bytes()));
    for f in files {
        let bytes = std::fs::read(scratch.path(f)).unwrap_or_default();
        out.insert(format!("{name} {f}"), hex(&bytes));
    }
}

/// The example scenarios (`kind = "scenario"` files under examples/scenarios/).
fn scenarios() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("examples/scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "toml")
                && std::fs::read_to_string(p).unwrap().contains("kind = \"scenario\"")
        })
        .map(|p| format!("examples/scenarios/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    v.sort();
    v
}

/// Compares what was computed with the file's lines whose names start with `prefix` (or
/// rewrites them, blessing).
fn check(prefix: &str, computed: BTreeMap<String, String>) {
    let path = digests_file();
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let mut known: BTreeMap<String, String> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| l.rsplit_once(' ').map(|(k, v)| (k.to_string(), v.to_string())))
        .collect();
    if std::env::var_os("ARMADA_BLESS").is_some() {
        known.retain(|k, _| !k.starts_with(prefix));
        known.extend(computed);
        let mut out = String::from(
            "# Digests of armada's behaviour (crates/armada/tests/behaviour.rs): NAME SHA256.\n",
        );
        for (k, v) in known {
            out.push_str(&format!("{k} {v}\n"));
        }
        std::fs::write(&path, out).unwrap();
        return;
    }
    let mut differ = Vec::new();
    for (k, v) in &computed {
        match known.get(k) {
            Some(w) if w == v => {}
            Some(_) => differ.push(format!("changed: {k}")),
            None => differ.push(format!("new: {k}")),
        }
    }
    for k in known.keys().filter(|k| k.starts_with(prefix) && !computed.contains_key(*k)) {
        differ.push(format!("gone: {k}"));
    }
    assert!(differ.is_empty(), "behaviour differs from {}:\n{}", path.display(), differ.join("\n"));
}

#[test]
fn every_example_scenario_rehearses_as_before() {
    let scratch = Scratch::new("scenarios");
    let mut out = BTreeMap::new();
    for s in scenarios() {
        let name = format!("scenario {s}");
        run(&scratch, &["simulate", &s], &[], &mut out, &name);
        let trace = scratch.path("trace.jsonl");
        run(
            &scratch,
            &["simulate", &s, "--json", "--trace", &trace],
            &["trace.jsonl"],
            &mut out,
            &format!("{name} --json"),
        );
        if s.contains("runtime-") {
            run(
                &scratch,
                &["simulate", &s, "--json", "--lesion", "--trace", &trace],
                &["trace.jsonl"],
                &mut out,
                &format!("{name} --lesion"),
            );
        }
    }
    check("scenario ", out);
}

#[test]
fn the_example_plans_plan_rehearse_and_repair_as_before() {
    let scratch = Scratch::new("plans");
    let mut out = BTreeMap::new();
    let team = "examples/team.toml";
    let plans: [(&str, &[&str]); 6] = [
        ("fig8", &["plan", "examples/fig8.feature.data", "--team", team]),
        ("shore", &["plan", "examples/shore-patrol.feature.data", "--team", team]),
        (
            "shore-optimal",
            &["plan", "examples/shore-patrol.feature.data", "--team", team, "--allocator", "optimal"],
        ),
        ("shore-hybrid", &["plan", "examples/shore-patrol.feature.data", "--team", team, "--hybrid"]),
        (
            "yield",
            &[
                "plan",
                "examples/hybrid-yield/request.toml",
                "--team",
                "examples/hybrid-yield/team.toml",
                "--hybrid",
            ],
        ),
        ("fig8-toml", &["plan", "examples/fig8.toml", "--team", team]),
    ];
    for (name, args) in plans {
        let file = format!("{name}.json");
        let path = scratch.path(&file);
        run(&scratch, args, &[], &mut out, &format!("plan {name} text"));
        let mut json: Vec<&str> = args.to_vec();
        json.push("--json");
        run(&scratch, &json, &[], &mut out, &format!("plan {name} --json"));
        let mut write: Vec<&str> = args.to_vec();
        write.extend(["-o", &path]);
        run(&scratch, &write, &[&file], &mut out, &format!("plan {name} -o"));
        let trace = scratch.path("trace.jsonl");
        run(
            &scratch,
            &["simulate", &path, "--json", "--trace", &trace],
            &["trace.jsonl"],
            &mut out,
            &format!("plan {name} simulate"),
        );
        run(&scratch, &["simulate", &path], &[], &mut out, &format!("plan {name} simulate text"));
    }
    let shore_hybrid = scratch.path("shore-hybrid.json");
    run(
        &scratch,
        &["simulate", &shore_hybrid, "--fault", "uuv1=drive@30", "--json"],
        &[],
        &mut out,
        "plan shore-hybrid simulate fault",
    );
    let fig8 = scratch.path("fig8.json");
    run(&scratch, &["repair", &fig8], &[], &mut out, "plan fig8 repair");
    run(&scratch, &["repair", &fig8, "--json"], &[], &mut out, "plan fig8 repair --json");
    run(&scratch, &["repair", &fig8, "--fault", "uav1=drive@20"], &[], &mut out, "plan fig8 repair fault");
    let fixed = scratch.path("fixed.json");
    run(
        &scratch,
        &["repair", &fig8, "--fault", "uav1=drive@20", "--apply", "1", "-o", &fixed],
        &["fixed.json"],
        &mut out,
        "plan fig8 repair apply",
    );
    run(&scratch, &["repair", &fig8, "--complain", "task:2"], &[], &mut out, "plan fig8 repair complain");
    for kind in ["nmc", "intercept", "track", "inspect"] {
        run(
            &scratch,
            &["assemble", "--mission-type", kind, "--team", team, "--json"],
            &[],
            &mut out,
            &format!("plan assemble {kind}"),
        );
    }
    check("plan ", out);
}

fn experiment(runs: &str, prefix: &str) {
    let scratch = Scratch::new(prefix);
    let dir = scratch.path("rvl");
    let mut out = BTreeMap::new();
    let args = ["experiment", "runtime-vs-lesioned", "--runs", runs, "--out", &dir];
    run(&scratch, &args, &["rvl/runs.csv", "rvl/summary.json", "rvl/table.md"], &mut out, prefix);
    // The progress bar and the run time are not behaviour.
    out.remove(&format!("{prefix} output"));
    check(prefix, out);
}

#[test]
fn fifty_runs_a_condition_of_runtime_vs_lesioned_are_as_before() {
    experiment("50", "experiment 50");
}

/// The whole experiment, 6,000 runs: minutes in a debug build, seconds in release.
#[test]
#[ignore = "6,000 runs: run with --release -- --include-ignored"]
fn the_full_runtime_vs_lesioned_experiment_is_as_before() {
    experiment("250", "experiment 250");
}
