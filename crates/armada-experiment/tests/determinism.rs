//! Determinism across thread counts: each experiment run on a rayon pool of one thread and on
//! a pool of two gives the same CSV of every run, byte for byte (allocation-quality's
//! wall-clock columns aside), and the same tables.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_experiment::report::Table;
use armada_experiment::{allocation, goms, runtime_vs_lesioned as rvl};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

/// The CSV without the columns whose name ends in `_ms` (timings).
fn without_timings(t: &Table) -> String {
    let keep: Vec<usize> = (0..t.header.len()).filter(|&i| !t.header[i].ends_with("_ms")).collect();
    let mut out = Table::new(t.title.clone(), &[]);
    out.header = keep.iter().map(|&i| t.header[i].clone()).collect();
    for r in &t.rows {
        out.push(keep.iter().map(|&i| r[i].clone()).collect());
    }
    out.to_csv()
}

#[test]
fn runtime_vs_lesioned_gives_the_same_csv_on_one_thread_and_two() {
    let config = rvl::Config {
        scenarios: vec!["nmc".into(), "intercept".into(), "track".into()],
        runs: 12,
        fault_rates: vec![0.0, 0.003],
        seed: 42,
    };
    let (_, one) = pool(1).install(|| rvl::run(&config, &|| {})).unwrap();
    let (_, two) = pool(2).install(|| rvl::run(&config, &|| {})).unwrap();
    let csv = one.runs.to_csv();
    assert_eq!(csv, two.runs.to_csv());
    assert_eq!(one.to_markdown(), two.to_markdown());
    // 3 scenarios x (2 fault rates + the leader lost) x 2 designs x 12 trials.
    assert_eq!(csv.lines().count(), 1 + 3 * 3 * 2 * 12);
    assert_eq!(config.total_runs(), 3 * 3 * 2 * 12, "what the progress bar and the wall-time line count");
    // Another seed, other runs.
    let (_, other) =
        pool(2).install(|| rvl::run(&rvl::Config { seed: 43, ..config.clone() }, &|| {})).unwrap();
    assert_ne!(csv, other.runs.to_csv());
}

#[test]
fn allocation_quality_gives_the_same_csv_on_one_thread_and_two() {
    let config = allocation::Config { instances: 6, sizes: vec![4, 16, 32], seed: 9 };
    let (_, one) = pool(1).install(|| allocation::run(&config, &|| {})).unwrap();
    let (_, two) = pool(2).install(|| allocation::run(&config, &|| {})).unwrap();
    assert_eq!(without_timings(&one.runs), without_timings(&two.runs));
    assert!(without_timings(&one.runs).lines().next().unwrap().contains("cnp_total"));
    assert!(!without_timings(&one.runs).contains("_ms"));
}

#[test]
fn goms_is_the_same_on_one_thread_and_two() {
    let (_, one) = pool(1).install(goms::run).unwrap();
    let (_, two) = pool(2).install(goms::run).unwrap();
    assert_eq!(one.runs.to_csv(), two.runs.to_csv());
}
