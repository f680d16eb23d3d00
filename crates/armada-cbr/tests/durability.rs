//! Durability: a process killed with SIGKILL in the middle of a bulk import loses no case whose
//! insert had returned, and leaves a sound database.
//!
//! The test re-runs its own binary as the child: with `ARMADA_CBR_IMPORT_CHILD` set, the test
//! inserts cases one by one and prints each id once its insert has returned; the parent kills
//! it after a while, reopens the store, and checks.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod common;

use armada_cbr::store::sqlite::SqliteStore;
use armada_cbr::{CaseStore, Timestamp};
use common::{TempDir, goto_case, sym};
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

const CHILD_ENV: &str = "ARMADA_CBR_IMPORT_CHILD";
const TEST_NAME: &str = "a_killed_bulk_import_keeps_every_insert_that_returned";

fn child(path: &str) {
    let mut store = SqliteStore::open_with(path, Timestamp(1), true).unwrap();
    let mut out = std::io::stdout().lock();
    for i in 0..100_000 {
        let id = format!("bulk-{i:06}");
        let case = goto_case(
            &id,
            &[
                ("Task", sym("SteerpointTask")),
                ("NumberOfRobots", armada_cbr::IndexValue::Number(f64::from(i % 7))),
            ],
        );
        store.insert(case).unwrap();
        writeln!(out, "inserted {id}").unwrap();
        out.flush().unwrap();
    }
}

#[test]
fn a_killed_bulk_import_keeps_every_insert_that_returned() {
    if let Ok(path) = std::env::var(CHILD_ENV) {
        child(&path);
        return;
    }
    let dir = TempDir::new("durability");
    let path = dir.join("cases.db");
    let mut proc = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", TEST_NAME, "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, &path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = proc.stdout.take().unwrap();
    let mut returned = Vec::new();
    for line in BufReader::new(stdout).lines() {
        let line = line.unwrap();
        if let Some(id) = line.strip_prefix("inserted ") {
            returned.push(id.to_string());
            if returned.len() == 150 {
                // SIGKILL, mid-import: the child is inserting the next case right now.
                proc.kill().unwrap();
                break;
            }
        }
    }
    let status = proc.wait().unwrap();
    assert!(!status.success(), "the child was killed, not finished");
    assert_eq!(returned.len(), 150, "the child got far enough to be killed mid-import");
    let store = SqliteStore::open_with(&path, Timestamp(2), true).unwrap();
    assert_eq!(store.integrity_check().unwrap(), "ok");
    for id in &returned {
        assert!(store.index().contains(id), "{id} was inserted before the kill and must be there");
        assert_eq!(store.get(id).unwrap().id, *id);
    }
    // Nothing half-written: every bulk case there reads whole.
    let bulk: Vec<String> =
        store.index().ids().filter(|i| i.starts_with("bulk-")).map(str::to_string).collect();
    assert!(bulk.len() >= returned.len());
    for id in &bulk {
        store.get(id).unwrap();
    }
}
