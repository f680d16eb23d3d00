//! How long planning the shore patrol (examples/shore-patrol.feature.data, the example team)
//! takes three ways, measured in one run on one machine: `POST /api/plan` to the real server
//! over loopback (what the wizard's "Plan" waits for), the planner called in process on the
//! same SQLite library (the floor: what the server adds is the difference), and the command
//! line `armada plan` as a new process each time (what an operator waited for before the
//! server: process start, opening the library, planning, printing).
//!
//! Run: `cargo build --release -p armada && cargo bench -p armada-server --bench plan_latency`.
//! The CLI is looked for at `$ARMADA_BIN`, else `$CARGO_TARGET_DIR/release/armada`, else
//! `target/release/armada`; without it that row is left out. Figures are medians over the
//! rounds, printed with their ratio to the in-process floor.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout, missing_docs)] // a benchmark

#[path = "../tests/support/mod.rs"]
mod support;

use armada_cbr::store::sqlite::SqliteStore;
use armada_mission::request::feature_data;
use armada_mission::team::Team;
use armada_planner::{Options, plan_premission};
use serde_json::json;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use support::{Server, example};

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

fn cli() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("ARMADA_BIN") {
        return Some(PathBuf::from(p)).filter(|p| p.exists());
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    Some(target.join("release/armada")).filter(|p| p.exists())
}

fn main() {
    let rounds = 40;
    let text = example("shore-patrol.feature.data");
    let team_text = example("team.toml");
    let server = Server::start();
    let body = json!({ "request": text });

    // In process: the planner on the same library file the server opened.
    let request = feature_data::parse(&text).unwrap();
    let team = Team::from_toml(&team_text).unwrap();
    let store = SqliteStore::open(server.dir.0.join("cases.db")).unwrap();
    let mut floor = Vec::new();
    for i in 0..rounds + 5 {
        let t = Instant::now();
        let plan = plan_premission(&request, &team, &store, &Options::default()).unwrap();
        let d = t.elapsed();
        assert_eq!(plan.assignments.len(), 7);
        if i >= 5 {
            floor.push(d);
        }
    }

    // Over HTTP: one connection per request, as the support client does.
    let mut http = Vec::new();
    let mut bytes = 0;
    for i in 0..rounds + 5 {
        let t = Instant::now();
        let r = server.post("/api/plan", &body);
        let d = t.elapsed();
        assert_eq!(r.status, 200, "{}", r.text());
        bytes = r.body.len();
        if i >= 5 {
            http.push(d);
        }
    }

    // The command line, a process per plan.
    let mut cli_times = Vec::new();
    let bin = cli();
    if let Some(bin) = &bin {
        let dir = support::TempDir::new("bench-cli");
        let db = dir.0.join("cases.db");
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        for i in 0..(rounds / 2) + 2 {
            let t = Instant::now();
            let out = std::process::Command::new(bin)
                .current_dir(&root)
                .args([
                    "plan",
                    "examples/shore-patrol.feature.data",
                    "--team",
                    "examples/team.toml",
                    "--json",
                    "--db",
                ])
                .arg(&db)
                .output()
                .unwrap();
            let d = t.elapsed();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            // The first run creates and seeds the library; the rest open it, as an operator's do.
            if i >= 2 {
                cli_times.push(d);
            }
        }
    }

    let f = median(floor);
    println!("planning the shore patrol (7 tasks, 8 robots), median of {rounds} rounds:");
    println!("  planner in process (the floor)      {:8.2} ms   1.00x", ms(f));
    let h = median(http);
    println!(
        "  POST /api/plan over loopback         {:8.2} ms  {:5.2}x   ({bytes} bytes of plan)",
        ms(h),
        ms(h) / ms(f)
    );
    match bin {
        Some(bin) => {
            let c = median(cli_times);
            println!(
                "  armada plan, a process each time     {:8.2} ms  {:5.2}x   ({})",
                ms(c),
                ms(c) / ms(f),
                bin.display()
            );
            println!("  the server answers in {:.2} of the time the command line takes", ms(h) / ms(c));
        }
        None => {
            println!("  armada plan: no release binary (cargo build --release -p armada, or set ARMADA_BIN)")
        }
    }
}
