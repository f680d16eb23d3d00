//! Case retrieval figures: the decision-tree walk against a linear scan computing the same
//! ranking over 10^3, 10^4 and 10^5 generated cases (the same answer is required of every
//! query), and the time to open an SQLite store of the largest size.

use crate::report::{Figure, Goal};
use crate::timing::{once, percentile_us};
use anyhow::{Context, bail};
use armada_cbr::store::sqlite::SqliteStore;
use armada_cbr::synthetic::{case, library, query};
use armada_cbr::{CaseIndex, CaseStore, Query, Timestamp};
use std::time::Duration;

const SECTION: &str = "case retrieval: the decision tree against a linear scan (same ranking)";
const TOP: usize = 5;
/// Each query is timed this many times, tree and scan alike, and the best kept: on a shared
/// machine a single timing is often a preemption, not the query.
const REPS: usize = 3;

fn best_of<R>(reps: usize, mut f: impl FnMut() -> R) -> (Duration, R) {
    let (mut best, mut out) = once(&mut f);
    for _ in 1..reps {
        let (d, r) = once(&mut f);
        if d < best {
            (best, out) = (d, r);
        }
    }
    (best, out)
}

/// The sizes of one run.
pub struct Plan {
    pub sizes: Vec<usize>,
    pub queries: usize,
    /// Whether to time opening an SQLite store of the largest size.
    pub store: bool,
}

impl Plan {
    pub fn new(quick: bool) -> Plan {
        if quick {
            Plan { sizes: vec![1_000, 10_000, 100_000], queries: 100, store: false }
        } else {
            Plan { sizes: vec![1_000, 10_000, 100_000], queries: 300, store: true }
        }
    }
}

pub fn run(plan: &Plan) -> anyhow::Result<Vec<Figure>> {
    let mut out = Vec::new();
    for &n in &plan.sizes {
        out.extend(tree_against_scan(n, plan.queries)?);
    }
    if plan.store {
        if let Some(&n) = plan.sizes.iter().max() {
            out.push(open_store(n)?);
        }
    }
    Ok(out)
}

fn tree_against_scan(n: usize, n_queries: usize) -> anyhow::Result<Vec<Figure>> {
    let (entries, mut rng) = library(n, 0x00A2_3ADA);
    let mut index = CaseIndex::new();
    for e in entries {
        index.insert(e).context("a generated case entered the index twice")?;
    }
    let (build, ()) = once(|| index.build());
    let queries: Vec<Query> = (0..n_queries).map(|_| query(&mut rng)).collect();
    let (mut tree, mut scan) = (Vec::with_capacity(n_queries), Vec::with_capacity(n_queries));
    for q in &queries {
        let (t, by_tree) = best_of(REPS, || index.retrieve(q, TOP));
        let (s, by_scan) = best_of(REPS, || index.retrieve_by_scan(q, TOP));
        if by_tree != by_scan {
            bail!("the tree and the scan disagree on {} over {n} cases", q.describe());
        }
        tree.push(t);
        scan.push(s);
    }
    let total = |v: &[Duration]| v.iter().sum::<Duration>().as_secs_f64() * 1e6 / v.len().max(1) as f64;
    let (tree_mean, scan_mean) = (total(&tree), total(&scan));
    tree.sort();
    scan.sort();
    let agree = format!(
        "each query best of {REPS}; all {n_queries} rankings equal to the scan's; tree built in {:.0} ms",
        build.as_secs_f64() * 1e3
    );
    let goal = |f: Figure| if n == 100_000 { f.goal(Goal::at_least(50.0)) } else { f };
    Ok(vec![
        goal(
            Figure::new(SECTION, format!("p50 per query, {n} cases"), n, "µs")
                .measured(percentile_us(&tree, 0.5), "linear scan p50", Some(percentile_us(&scan, 0.5)))
                .inverted(),
        )
        .note(agree),
        goal(
            Figure::new(SECTION, format!("p99 per query, {n} cases"), n, "µs")
                .measured(percentile_us(&tree, 0.99), "linear scan p99", Some(percentile_us(&scan, 0.99)))
                .inverted(),
        ),
        Figure::new(SECTION, format!("mean per query, {n} cases"), n, "µs")
            .measured(tree_mean, "linear scan mean", Some(scan_mean))
            .inverted(),
    ])
}

fn open_store(n: usize) -> anyhow::Result<Figure> {
    let dir = std::env::temp_dir().join(format!("armada-bench-store-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join("cases.db");
    let result = (|| {
        let (entries, _) = library(n, 0x00A2_3ADA);
        let (fill, written) = once(|| -> anyhow::Result<()> {
            let mut store = SqliteStore::open_with(&path, Timestamp(0), false)?;
            store.insert_all(entries.iter().map(case).collect())?;
            Ok(())
        });
        written?;
        let (open, store) = once(|| SqliteStore::open_with(&path, Timestamp(0), false));
        let store = store?;
        let (build, ()) = once(|| store.index().build());
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        Ok(Figure::new(SECTION, format!("open a store of {n} cases (one size)"), n, "ms")
            .measured(
                open.as_secs_f64() * 1e3,
                "writing them in one transaction",
                Some(fill.as_secs_f64() * 1e3),
            )
            .note(format!(
                "{:.1} MB; the decision tree then built in {:.0} ms more",
                size as f64 / 1e6,
                build.as_secs_f64() * 1e3
            )))
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_libraries_measure_and_agree() {
        let figs = tree_against_scan(500, 20).unwrap();
        assert_eq!(figs.len(), 3);
        assert!(figs.iter().all(|f| f.ratio.is_some() && f.goal.is_none()));
        assert!(open_store(200).unwrap().value >= 0.0);
    }
}
