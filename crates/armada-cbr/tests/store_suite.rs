//! One suite of store behaviour, run against both stores (in memory and SQLite), and what only
//! the SQLite store promises: it persists, it seeds a new file once, and it refuses files that
//! are not its own or are newer, leaving them untouched.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod common;

use armada_cbr::case::{CaseKind, IndexValue, Rating, Verdict};
use armada_cbr::store::sqlite::{SCHEMA_VERSION, SqliteStore};
use armada_cbr::{CaseStore, MemoryStore, Query, StoreError, Timestamp, builtin};
use common::{TempDir, goto_case, sym};

/// The behaviour every store must have. `fresh` makes an empty store.
fn suite<S: CaseStore>(name: &str, mut fresh: impl FnMut() -> S) {
    // Insert, get, list.
    let mut s = fresh();
    assert!(s.is_empty(), "{name}");
    let a = goto_case("a-intercept", &[("Task", sym("InterceptTask")), ("ENVIRONMENT", sym("SURFACE"))]);
    let b = goto_case("b-track", &[("Task", sym("TrackTask"))]);
    s.insert(a.clone()).unwrap();
    s.insert(b.clone()).unwrap();
    assert_eq!(s.get("a-intercept").unwrap(), a, "{name}: a case comes back as it went in");
    let ids: Vec<String> = s.list().unwrap().into_iter().map(|c| c.id).collect();
    assert_eq!(ids, ["a-intercept", "b-track"], "{name}");
    assert_eq!(s.list().unwrap()[0].key.as_deref(), Some("InterceptTask"), "{name}");

    // A duplicate id is refused and changes nothing.
    let err = s.insert(goto_case("a-intercept", &[])).unwrap_err();
    assert_eq!(
        err.to_string(),
        "a case \"a-intercept\" is already in the library; remove it first, or give the new case another id",
        "{name}"
    );
    assert_eq!(s.get("a-intercept").unwrap(), a, "{name}");

    // An invalid case is refused with its diagnostics.
    let mut bad = goto_case("c-bad", &[]);
    bad.mission.robots[0].fsa.states[1].behavior = "GoTooo".into();
    let err = s.insert(bad).unwrap_err();
    assert!(matches!(err, StoreError::Invalid { .. }), "{name}: {err}");
    assert!(
        err.to_string().contains("unknown behaviour \"GoTooo\"; did you mean \"GoTo\"?"),
        "{name}: {err}"
    );
    assert_eq!(s.len(), 2, "{name}");

    // A batch goes in whole or not at all.
    let batch = vec![goto_case("d-one", &[]), goto_case("b-track", &[])];
    assert!(matches!(s.insert_all(batch).unwrap_err(), StoreError::Duplicate { .. }), "{name}");
    assert!(s.get("d-one").is_err(), "{name}: nothing of a refused batch stays");
    s.insert_all(vec![goto_case("d-one", &[]), goto_case("e-two", &[])]).unwrap();
    assert_eq!(s.len(), 4, "{name}");

    // Retrieval sees what is in the store, and agrees with the scan.
    let q = Query::new(Some(CaseKind::Task))
        .with("Task", sym("InterceptTask"))
        .with("ENVIRONMENT", sym("SURFACE"));
    let found = s.retrieve(&q, 3);
    assert_eq!(found[0].case_id, "a-intercept", "{name}");
    assert_eq!(found, s.index().retrieve_by_scan(&q, 3), "{name}");
    let (best, case) = s.best(&q).unwrap().unwrap();
    assert_eq!((best.case_id.as_str(), case.id.as_str()), ("a-intercept", "a-intercept"), "{name}");

    // Rating moves the case's rating and its score.
    let before = s.retrieve(&q, 1)[0].score;
    assert_eq!(
        s.rate("a-intercept", Verdict::Good, Timestamp(2000)).unwrap(),
        Rating { good: 1, bad: 0 },
        "{name}"
    );
    assert_eq!(
        s.rate("a-intercept", Verdict::Good, Timestamp(2001)).unwrap(),
        Rating { good: 2, bad: 0 },
        "{name}"
    );
    let after = s.retrieve(&q, 1)[0].score;
    assert!(after > before, "{name}: a good verdict raises the score ({before} -> {after})");
    let rated = s.get("a-intercept").unwrap();
    assert_eq!((rated.rating, rated.updated), (Rating { good: 2, bad: 0 }, Timestamp(2001)), "{name}");
    s.rate("b-track", Verdict::Bad, Timestamp(2002)).unwrap();
    assert_eq!(s.get("b-track").unwrap().rating, Rating { good: 0, bad: 1 }, "{name}");

    // Unknown ids are named, with a suggestion.
    let err = s.rate("a-intercpt", Verdict::Bad, Timestamp(0)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "no case \"a-intercpt\" in the library; did you mean \"a-intercept\"?",
        "{name}"
    );
    assert!(matches!(s.get("zzz"), Err(StoreError::NotFound { .. })), "{name}");

    // Remove gives the case back and takes it out of retrieval.
    assert_eq!(s.remove("a-intercept").unwrap().id, "a-intercept", "{name}");
    assert!(s.retrieve(&q, 10).iter().all(|m| m.case_id != "a-intercept"), "{name}");
    assert!(matches!(s.remove("a-intercept"), Err(StoreError::NotFound { .. })), "{name}");
    assert_eq!(s.len(), 3, "{name}");
}

#[test]
fn the_memory_store_passes_the_suite() {
    suite("memory", MemoryStore::new);
}

#[test]
fn the_sqlite_store_passes_the_suite() {
    let dir = TempDir::new("suite");
    let mut n = 0;
    suite("sqlite", || {
        n += 1;
        SqliteStore::open_with(dir.join(&format!("suite-{n}.db")), Timestamp(1), false).unwrap()
    });
}

#[test]
fn both_stores_seeded_with_the_builtin_library_answer_alike() {
    let dir = TempDir::new("alike");
    let memory = MemoryStore::with_builtin(Timestamp(5)).unwrap();
    let sqlite = SqliteStore::open_with(dir.join("cases.db"), Timestamp(5), true).unwrap();
    assert_eq!(memory.list().unwrap(), sqlite.list().unwrap());
    for q in [
        Query::new(Some(CaseKind::Task)).with("Task", sym("InterceptTask")).with("ENVIRONMENT", sym("AIR")),
        Query::runtime_leader("NMC"),
        Query::new(None).with("ENVIRONMENT", sym("UNDERWATER")),
    ] {
        assert_eq!(memory.retrieve(&q, 5), sqlite.retrieve(&q, 5));
    }
    for c in memory.list().unwrap() {
        assert_eq!(memory.get(&c.id).unwrap(), sqlite.get(&c.id).unwrap(), "{}", c.id);
    }
}

#[test]
fn the_sqlite_store_keeps_its_writes_across_reopening() {
    let dir = TempDir::new("reopen");
    let path = dir.join("cases.db");
    {
        let mut s = SqliteStore::open_with(&path, Timestamp(10), true).unwrap();
        assert_eq!(s.len(), builtin::files().len(), "a new library is seeded with the built-in cases");
        s.remove("steerpoint").unwrap();
        s.rate("track", Verdict::Good, Timestamp(11)).unwrap();
        s.insert(goto_case("mine", &[("Task", sym("SteerpointTask"))])).unwrap();
    }
    let s = SqliteStore::open_with(&path, Timestamp(20), true).unwrap();
    assert_eq!(s.schema_version().unwrap(), SCHEMA_VERSION);
    assert!(s.get("steerpoint").is_err(), "a removed built-in case is not seeded again");
    assert_eq!(s.get("track").unwrap().rating, Rating { good: 1, bad: 0 });
    assert_eq!(s.get("track").unwrap().created, Timestamp(10));
    assert_eq!(s.feedback("track").unwrap(), [(Verdict::Good, Timestamp(11))]);
    assert_eq!(s.get("mine").unwrap().index["Task"], IndexValue::symbol("SteerpointTask"));
    assert_eq!(s.len(), builtin::files().len());
    assert_eq!(s.integrity_check().unwrap(), "ok");
}

fn assert_refused_untouched(path: &std::path::Path, expected: &str) {
    let before = std::fs::read(path).unwrap();
    let err = SqliteStore::open_with(path, Timestamp(0), true).unwrap_err();
    assert!(matches!(err, StoreError::Refused { .. }), "{err}");
    assert_eq!(err.to_string(), format!("{}: {expected}", path.display()));
    assert_eq!(std::fs::read(path).unwrap(), before, "the refused file is byte for byte as it was");
}

#[test]
fn a_file_that_is_not_a_database_is_refused_and_untouched() {
    let dir = TempDir::new("notdb");
    let text = dir.join("notes.db");
    std::fs::write(&text, "these are my notes, not a database\n".repeat(20)).unwrap();
    assert_refused_untouched(
        &text,
        "is not an armada case library: it is not an SQLite database at all (give --db a new path, or the path of an armada case library)",
    );
    // A file that starts like SQLite but is not one: its header is garbled.
    let fake = dir.join("fake.db");
    let mut bytes = b"SQLite format 3\0".to_vec();
    bytes.extend((0..4096u32).map(|i| (i * 7 % 251) as u8));
    std::fs::write(&fake, &bytes).unwrap();
    let before = std::fs::read(&fake).unwrap();
    let err = SqliteStore::open_with(&fake, Timestamp(0), true).unwrap_err();
    assert!(matches!(err, StoreError::Damaged { .. }), "{err}");
    assert!(
        err.to_string().starts_with(&format!(
            "{}: the case library is damaged: its header (the first 100 bytes) is garbled: the page size reads 7,",
            fake.display()
        )),
        "{err}"
    );
    assert_eq!(std::fs::read(&fake).unwrap(), before);
}

#[test]
fn another_programs_database_is_refused_and_untouched() {
    let dir = TempDir::new("foreign");
    let path = dir.join("other.db");
    {
        let conn = rusqlite::Connection::open(&path).unwrap();
        conn.execute_batch("CREATE TABLE invoices (id INTEGER PRIMARY KEY, total REAL); INSERT INTO invoices VALUES (1, 9.5);")
            .unwrap();
    }
    assert_refused_untouched(
        &path,
        "is an SQLite database but not an armada case library (it has the tables invoices); give --db a new path, or the path of an armada case library",
    );
    let other_app = dir.join("app.db");
    {
        let conn = rusqlite::Connection::open(&other_app).unwrap();
        conn.pragma_update(None, "application_id", 0x1234_5678).unwrap();
        conn.execute_batch("CREATE TABLE t (x);").unwrap();
    }
    assert_refused_untouched(
        &other_app,
        "is an SQLite database of another program (application id 0x12345678), not an armada case library",
    );
}

#[test]
fn a_library_from_a_newer_armada_is_refused_and_untouched() {
    let dir = TempDir::new("newer");
    let path = dir.join("cases.db");
    drop(SqliteStore::open_with(&path, Timestamp(0), true).unwrap());
    {
        let conn = rusqlite::Connection::open(&path).unwrap();
        conn.execute("INSERT INTO schema_version (version, applied) VALUES (?1, 0)", [SCHEMA_VERSION + 7])
            .unwrap();
    }
    // The last connection has closed: the WAL is checkpointed into the file and removed.
    assert!(!dir.join("cases.db-wal").exists());
    assert_refused_untouched(
        &path,
        &format!(
            "was written by a newer armada: its case library schema is version {}, and this armada reads versions up to {SCHEMA_VERSION}; upgrade armada to open it",
            SCHEMA_VERSION + 7
        ),
    );
}

#[test]
fn an_sqlite_file_without_tables_is_not_seeded_over() {
    let dir = TempDir::new("notables");
    let path = dir.join("blank.db");
    {
        let conn = rusqlite::Connection::open(&path).unwrap();
        conn.pragma_update(None, "user_version", 7).unwrap();
    }
    assert!(std::fs::metadata(&path).unwrap().len() > 0);
    assert_refused_untouched(
        &path,
        "is an SQLite database but not an armada case library (it has no tables; armada makes a new library only in a missing or empty file); give --db a new path, or the path of an armada case library",
    );
}

#[test]
fn an_empty_file_becomes_a_new_library() {
    let dir = TempDir::new("empty");
    let path = dir.join("cases.db");
    std::fs::write(&path, b"").unwrap();
    let s = SqliteStore::open_with(&path, Timestamp(0), true).unwrap();
    assert_eq!(s.len(), builtin::files().len());
}
