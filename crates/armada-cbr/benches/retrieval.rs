//! Retrieval benchmark: the decision-tree walk against a linear scan computing the same
//! ranking, over 100,000 generated cases, and the time to open an SQLite store of that size.
//!
//! Run: `cargo bench -p armada-cbr --bench retrieval` (add `-- --cases N --queries Q` to change
//! the sizes). It prints figures; it asserts only that the tree and the scan give the same
//! answer for every query.

#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)] // a benchmark prints its figures

use armada_cbr::case::{Case, CaseKind, IndexValue, Rating};
use armada_cbr::store::sqlite::SqliteStore;
use armada_cbr::{CaseIndex, CaseStore, IndexEntry, Query, Timestamp};
use armada_mission::fsa::{Editor, Fsa, Mission, Params, RobotMission, State, Transition};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// SplitMix64: a small deterministic generator, so every run benchmarks the same library.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[self.below(items.len() as u64) as usize]
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }
}

const TASKS: &[&str] = &[
    "InterceptTask",
    "TrackTask",
    "ObserveTask",
    "InspectTask",
    "EODTask",
    "MineTask",
    "MineOceanTask",
    "MADTask",
    "SARTask",
    "EOIRTask",
    "BiohazardTask",
    "CommunicationsTask",
    "HostageTask",
    "LoiterTask",
    "NavalReconTask",
    "SearchAndRescueTask",
    "SearchUAVTask",
    "SearchUUVTask",
    "SentryTask",
    "ShoreProtectionTask",
    "SteerpointTask",
    "WaypointsTask",
    "WeaponReleaseTask",
];
const ENVIRONMENTS: &[&str] = &["AIR", "SURFACE", "UNDERWATER", "GROUND"];
const STEALTH: &[&str] = &["STEALTHY", "NOT_STEALTHY"];
const SENSORS: &[&str] = &["EO_IR", "EO_ESM", "SAR", "MAD", "SONAR", "RADAR", "CAMERA"];
const MISSIONS: &[&str] = &["NMC", "VESSEL_INTERCEPTION", "TARGET_TRACKING", "CARGO_INSPECTION"];

fn sym(s: &str) -> IndexValue {
    IndexValue::symbol(s)
}

/// One generated case's index entry.
fn entry(rng: &mut Rng, i: usize) -> IndexEntry {
    let mut index = BTreeMap::new();
    let kind = match rng.below(100) {
        0 => CaseKind::RuntimeLeader,
        1 => CaseKind::RuntimeBidder,
        _ => CaseKind::Task,
    };
    if kind == CaseKind::Task {
        index.insert("Task".to_string(), sym(rng.pick(TASKS)));
    } else {
        index.insert("MISSION".to_string(), sym(rng.pick(MISSIONS)));
    }
    let env = if rng.chance(10) { IndexValue::Any } else { sym(rng.pick(ENVIRONMENTS)) };
    index.insert("ENVIRONMENT".to_string(), env);
    if rng.chance(80) {
        let stealth = if rng.chance(10) { IndexValue::Any } else { sym(rng.pick(STEALTH)) };
        index.insert("MISSION_STEALTHINESS".to_string(), stealth);
    }
    index.insert("NumberOfRobots".to_string(), IndexValue::Number((1 + rng.below(8)) as f64));
    for s in SENSORS {
        if rng.chance(40) {
            index.insert(s.to_string(), sym(if rng.chance(50) { "True" } else { "False" }));
        }
    }
    if rng.chance(5) {
        index.insert("Localization".to_string(), sym(if rng.chance(50) { "UseMaps" } else { "GPS" }));
    }
    let mut weights = BTreeMap::new();
    if rng.chance(3) {
        weights.insert("ENVIRONMENT".to_string(), rng.below(101) as f64 / 100.0);
    }
    let rating = Rating { good: rng.below(6) as u32, bad: rng.below(4) as u32 };
    IndexEntry {
        id: format!("gen-{i:06}"),
        name: format!("generated case {i}"),
        kind,
        index,
        weights,
        rating,
    }
}

/// One generated query: usually a task query asking most features; some ask a task type no
/// case has, so the walk must backtrack.
fn query(rng: &mut Rng) -> Query {
    let mut q = if rng.chance(5) {
        Query::new(Some(CaseKind::RuntimeLeader)).with("MISSION", sym(rng.pick(MISSIONS)))
    } else {
        let task = if rng.chance(10) { "UnheardOfTask" } else { rng.pick(TASKS) };
        Query::new(Some(CaseKind::Task)).with("Task", sym(task))
    };
    q = q.with("ENVIRONMENT", sym(rng.pick(ENVIRONMENTS)));
    if rng.chance(70) {
        q = q.with("MISSION_STEALTHINESS", sym(rng.pick(STEALTH)));
    }
    q = q.with("NumberOfRobots", IndexValue::Number((1 + rng.below(10)) as f64));
    for s in SENSORS {
        if rng.chance(30) {
            q = q.with(*s, sym(if rng.chance(50) { "True" } else { "False" }));
        }
    }
    q
}

fn goto_mission(id: &str) -> Mission {
    let goal = armada_mission::Value::point([100.0, 100.0]);
    let state = |id: &str, behavior: &str, params: Params| State {
        id: id.into(),
        behavior: behavior.into(),
        params,
        run: None,
        editor: Editor::default(),
    };
    let mut m = Mission::new(id);
    m.robots.push(RobotMission {
        id: "robot1".into(),
        actuator: Params::new(),
        editor: Editor::default(),
        fsa: Fsa {
            name: None,
            start: "Start".into(),
            editor: Editor::default(),
            anchor: None,
            states: vec![
                state("Start", "Stop", Params::new()),
                state("Go", "GoTo", [("Goal_Location".to_string(), goal.clone())].into()),
                state("Done", "Stop", Params::new()),
            ],
            transitions: vec![
                Transition {
                    from: "Start".into(),
                    to: "Go".into(),
                    trigger: "Immediate".into(),
                    params: Params::new(),
                    editor: Editor::default(),
                },
                Transition {
                    from: "Go".into(),
                    to: "Done".into(),
                    trigger: "AtGoal".into(),
                    params: [("Goal_Location".to_string(), goal)].into(),
                    editor: Editor::default(),
                },
            ],
        },
    });
    m
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn us(d: Duration) -> String {
    format!("{:.1} µs", d.as_secs_f64() * 1e6)
}

fn ms(d: Duration) -> String {
    format!("{:.0} ms", d.as_secs_f64() * 1e3)
}

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let n_cases = arg("--cases", 100_000);
    let n_queries = arg("--queries", 500);
    let top = arg("--top", 5);
    println!("armada-cbr retrieval benchmark: {n_cases} generated cases, {n_queries} queries, top {top}");

    let mut rng = Rng(0x00A2_3ADA);
    let entries: Vec<IndexEntry> = (0..n_cases).map(|i| entry(&mut rng, i)).collect();
    let mut index = CaseIndex::new();
    for e in &entries {
        index.insert(e.clone()).unwrap();
    }
    let t = Instant::now();
    index.build();
    let build = t.elapsed();
    let (nodes, leaves) = index.tree_size();
    println!("decision tree: built in {}, {nodes} nodes, {leaves} leaves", ms(build));

    let queries: Vec<Query> = (0..n_queries).map(|_| query(&mut rng)).collect();
    let (mut tree_times, mut scan_times) = (Vec::new(), Vec::new());
    let mut visited = 0usize;
    for q in &queries {
        let t = Instant::now();
        let by_tree = index.retrieve(q, top);
        tree_times.push(t.elapsed());
        let t = Instant::now();
        let by_scan = index.retrieve_by_scan(q, top);
        scan_times.push(t.elapsed());
        assert_eq!(by_tree, by_scan, "the tree and the scan disagree on {}", q.describe());
        visited += index.nodes_visited(q, top);
    }
    if std::env::var("BENCH_SLOWEST").is_ok() {
        let mut order: Vec<usize> = (0..queries.len()).collect();
        order.sort_by_key(|i| std::cmp::Reverse(tree_times[*i]));
        for i in order.iter().take(12) {
            let q = &queries[*i];
            let top1 = index.retrieve(q, top);
            println!(
                "slow: {} visited {} {}  best {:.3} worst {:.3}",
                us(tree_times[*i]),
                index.nodes_visited(q, top),
                q.describe(),
                top1.first().map_or(0.0, |m| m.score),
                top1.last().map_or(0.0, |m| m.score)
            );
        }
    }
    let total = |v: &[Duration]| v.iter().sum::<Duration>();
    let (tree_total, scan_total) = (total(&tree_times), total(&scan_times));
    tree_times.sort();
    scan_times.sort();
    println!("all {n_queries} rankings equal to the linear scan's");
    println!(
        "tree walk:   p50 {}  p99 {}  ({} nodes visited per query on average)",
        us(percentile(&tree_times, 0.5)),
        us(percentile(&tree_times, 0.99)),
        visited / n_queries.max(1)
    );
    println!(
        "linear scan: p50 {}  p99 {}",
        us(percentile(&scan_times, 0.5)),
        us(percentile(&scan_times, 0.99))
    );
    let ratio = |a: Duration, b: Duration| a.as_secs_f64() / b.as_secs_f64().max(1e-12);
    println!(
        "speed-up over the scan: {:.0}x at p50, {:.0}x at p99, {:.0}x in total (goal: at least 50x)",
        ratio(percentile(&scan_times, 0.5), percentile(&tree_times, 0.5)),
        ratio(percentile(&scan_times, 0.99), percentile(&tree_times, 0.99)),
        ratio(scan_total, tree_total)
    );

    // The SQLite store of the same size.
    let dir = std::env::temp_dir().join(format!("armada-cbr-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cases.db");
    let t = Instant::now();
    {
        let mut store = SqliteStore::open_with(&path, Timestamp(0), false).unwrap();
        let cases: Vec<Case> = entries
            .iter()
            .map(|e| Case {
                id: e.id.clone(),
                name: e.name.clone(),
                kind: e.kind,
                index: e.index.clone(),
                weights: e.weights.clone(),
                slots: Vec::new(),
                mission: goto_mission(&e.id),
                author: "bench".into(),
                notes: String::new(),
                rating: e.rating,
                created: Timestamp(0),
                updated: Timestamp(0),
            })
            .collect();
        store.insert_all(cases).unwrap();
    }
    let fill = t.elapsed();
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let t = Instant::now();
    let store = SqliteStore::open_with(&path, Timestamp(0), false).unwrap();
    let open = t.elapsed();
    let t = Instant::now();
    store.index().build();
    let first_build = t.elapsed();
    assert_eq!(store.len(), n_cases);
    assert_eq!(store.retrieve(&queries[0], top), index.retrieve(&queries[0], top));
    println!(
        "sqlite store: {n_cases} cases written in one transaction in {} ({:.1} MB); opened (index loaded) in {}; tree built in {} more",
        ms(fill),
        size as f64 / 1e6,
        ms(open),
        ms(first_build)
    );
    drop(store);
    let _ = std::fs::remove_dir_all(&dir);
}
