//! What opening the SQLite library costs: the seeded library and one of 10,000 generated cases,
//! each opened several times, the median printed (with the cost of SQLite's `quick_check` on the
//! same file beside it). Ignored by default; a measurement, not a check (no timing is asserted):
//!
//! ```sh
//! cargo test -p armada-cbr --test open_cost -- --ignored --nocapture
//! ```

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout)] // a measurement, run by hand

mod common;

use armada_cbr::store::sqlite::SqliteStore;
use armada_cbr::synthetic::{case, library};
use armada_cbr::{CaseStore, Timestamp};
use common::TempDir;
use std::path::Path;
use std::time::{Duration, Instant};

const REPS: usize = 7;

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times[times.len() / 2]
}

fn measure(label: &str, path: &Path) {
    let open = median(
        (0..REPS)
            .map(|_| {
                let t = Instant::now();
                let s = SqliteStore::open_with(path, Timestamp(0), true).unwrap();
                let d = t.elapsed();
                assert!(!s.is_empty());
                d
            })
            .collect(),
    );
    let check = median(
        (0..REPS)
            .map(|_| {
                let conn = rusqlite::Connection::open(path).unwrap();
                let t = Instant::now();
                let r: String = conn.query_row("PRAGMA quick_check", [], |r| r.get(0)).unwrap();
                let d = t.elapsed();
                assert_eq!(r, "ok");
                d
            })
            .collect(),
    );
    let size = std::fs::metadata(path).unwrap().len();
    println!(
        "{label}: {:.1} MB; open (median of {REPS}) {:.2} ms; quick_check alone {:.2} ms",
        size as f64 / 1e6,
        open.as_secs_f64() * 1e3,
        check.as_secs_f64() * 1e3
    );
}

#[test]
#[ignore = "a measurement, run by hand"]
fn the_cost_of_opening_a_library() {
    let dir = TempDir::new("open-cost");
    let seeded = dir.join("seeded.db");
    drop(SqliteStore::open_with(&seeded, Timestamp(0), true).unwrap());
    measure("seeded library", &seeded);
    let big = dir.join("big.db");
    {
        let mut s = SqliteStore::open_with(&big, Timestamp(0), true).unwrap();
        let (entries, _) = library(10_000, 0x00A2_3ADA);
        s.insert_all(entries.iter().map(case).collect()).unwrap();
    }
    measure("seeded + 10,000 generated cases", &big);
}
