//! The SQLite case store: the library in one database file (SQLite bundled into the binary).
//!
//! - **Recognised before it is touched.** A file that is not an SQLite database, an SQLite
//!   database of another program (another `application_id`, or tables that are not armada's),
//!   or a library written by a newer armada (a schema version above [`SCHEMA_VERSION`]) is
//!   refused with a message saying which, and is left byte for byte as it was: the first 100
//!   bytes are read as plain file bytes, then only reads run until the file is known to be an
//!   armada library this build can open.
//! - **Checked when opened.** A library whose header is garbled, whose file is shorter than its
//!   header says, or in which SQLite's `quick_check` finds faults is refused as damaged
//!   ([`StoreError::Damaged`], naming the faults and `armada cases salvage`), for every use, reads
//!   and writes alike, and left as it was ([`super::damage`] reads the header; [`super::salvage`]
//!   copies what can be read into a new library).
//! - **Schema.** The `schema_version` table records each migration applied; [`MIGRATIONS`]
//!   take an older library up to [`SCHEMA_VERSION`], all in one transaction.
//! - **Durable writes.** WAL journal with `synchronous = FULL`: a write that returned has
//!   reached the disk. Every write is one transaction, so a crash leaves each write whole or
//!   absent.
//! - **Seeded only where nothing was.** Only a missing or empty file becomes a new library (an
//!   SQLite file without tables is refused like any other that is not armada's); it gets the
//!   built-in cases in the transaction that creates it, made under a rollback journal before
//!   the switch to WAL, so a crash part way leaves the file empty again.
//!
//! Only index data (ids, kinds, features, weights, ratings) is loaded on open; a case's
//! document is read when asked for.

use super::damage::{
    Header, HeaderProblem, SqliteHeader, quick_check_problem, quick_check_stopped, read_header,
};
use super::{CaseStore, CaseSummary, StoreError, check_batch, check_insertable, not_found};
use crate::case::{Case, CaseKind, Rating, Verdict};
use crate::index::{CaseIndex, IndexEntry, ValueRef};
use crate::time::Timestamp;
use rusqlite::{Connection, ErrorCode, OpenFlags, OptionalExtension, TransactionBehavior, params};
use serde::de::{Deserialize, Deserializer, MapAccess, Visitor};
use std::borrow::Cow;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The `application_id` of an armada case library ("ARMC").
pub const APPLICATION_ID: i32 = 0x4152_4d43;

/// The schema version this build writes.
pub const SCHEMA_VERSION: i64 = 3;

/// The migrations: the SQL that takes a library from version `i` to `i + 1`.
pub const MIGRATIONS: &[&str] = &[
    // 1: the cases.
    "CREATE TABLE schema_version (
         version INTEGER PRIMARY KEY,
         applied INTEGER NOT NULL
     );
     CREATE TABLE cases (
         id TEXT NOT NULL UNIQUE,
         name TEXT NOT NULL,
         kind TEXT NOT NULL,
         key TEXT,
         index_json TEXT NOT NULL,
         weights_json TEXT NOT NULL,
         doc TEXT NOT NULL,
         good INTEGER NOT NULL DEFAULT 0,
         bad INTEGER NOT NULL DEFAULT 0,
         created INTEGER NOT NULL,
         updated INTEGER NOT NULL
     );",
    // 2: the operator's verdicts, one row each, for the record.
    "CREATE TABLE feedback (
         seq INTEGER PRIMARY KEY,
         case_id TEXT NOT NULL,
         verdict TEXT NOT NULL CHECK (verdict IN ('good', 'bad')),
         at INTEGER NOT NULL
     );
     CREATE INDEX feedback_case ON feedback (case_id);",
    // 3: what opening a library reads (every case's index data, in id order) in an index of its
    // own, so that the open reads it alone and not the case documents stored beside it. SQLite
    // keeps it in step with the table in every write's transaction: it is never stale.
    "CREATE INDEX cases_index_data ON cases (id, name, kind, index_json, weights_json, good, bad);",
];

/// How long a write waits for another process's write to finish.
const BUSY_TIMEOUT: Duration = Duration::from_secs(10);

/// The case store in an SQLite file.
#[derive(Debug)]
pub struct SqliteStore {
    conn: Connection,
    path: PathBuf,
    index: CaseIndex,
}

/// The system clock, as a [`Timestamp`]: this edge's one reading of the time.
pub fn system_now() -> Timestamp {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_secs()).unwrap_or(i64::MAX));
    Timestamp(secs)
}

fn db_err(path: &Path, e: impl std::fmt::Display) -> StoreError {
    StoreError::Database { path: path.display().to_string(), message: e.to_string() }
}

fn refused(path: &Path, message: impl Into<String>) -> StoreError {
    StoreError::Refused { path: path.display().to_string(), message: message.into() }
}

pub(super) fn damaged(path: &Path, problem: impl Into<String>) -> StoreError {
    StoreError::Damaged { path: path.display().to_string(), problem: problem.into() }
}

/// SQLite's error as a refusal where it says the file is damaged or not a database; else a
/// database failure.
fn read_err(path: &Path, e: rusqlite::Error) -> StoreError {
    match e.sqlite_error_code() {
        Some(ErrorCode::DatabaseCorrupt) => damaged(path, format!("SQLite cannot read it: {e}")),
        Some(ErrorCode::NotADatabase) => {
            refused(path, "is not an armada case library: SQLite cannot read it as a database")
        }
        _ => db_err(path, e),
    }
}

/// The header's verdict on a file, as a store error.
fn header_err(path: &Path, e: HeaderProblem) -> StoreError {
    match e {
        HeaderProblem::Damaged(problem) => damaged(path, problem),
        other => refused(path, other.to_string()),
    }
}

/// A verdict as the feedback table (and its rating column) names it.
fn verdict_name(verdict: Verdict) -> &'static str {
    match verdict {
        Verdict::Good => "good",
        Verdict::Bad => "bad",
    }
}

fn kind_of(name: &str) -> Option<CaseKind> {
    CaseKind::from_name(name)
}

impl SqliteStore {
    /// Opens the library at `path`, creating it (with the built-in cases) if there is none.
    pub fn open(path: impl AsRef<Path>) -> Result<SqliteStore, StoreError> {
        SqliteStore::open_with(path, system_now(), true)
    }

    /// Opens the library at `path`; a new one is created `now`, seeded with the built-in
    /// cases if `seed`.
    ///
    /// Only a missing or empty file becomes a new library. Any other file is checked before
    /// anything is written to it (its header, then what it is, then SQLite's `quick_check`)
    /// and refused, untouched, if it is not a sound armada library this build can open.
    pub fn open_with(path: impl AsRef<Path>, now: Timestamp, seed: bool) -> Result<SqliteStore, StoreError> {
        let path = path.as_ref().to_path_buf();
        let header = read_header(&path).map_err(|e| header_err(&path, e))?;
        if let Header::Sqlite(SqliteHeader { application_id: app, .. }) = header {
            if app != 0 && app != APPLICATION_ID {
                return Err(refused(
                    &path,
                    format!(
                        "is an SQLite database of another program (application id {app:#010x}), not an armada case library"
                    ),
                ));
            }
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| db_err(&path, format!("cannot create its directory: {e}")))?;
        }
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE
            | OpenFlags::SQLITE_OPEN_CREATE
            | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = Connection::open_with_flags(&path, flags).map_err(|e| db_err(&path, e))?;
        conn.busy_timeout(BUSY_TIMEOUT).map_err(|e| db_err(&path, e))?;
        let version = inspect(&conn, &path, header == Header::New)?;
        if version > 0 {
            quick_check(&conn, &path)?;
        }
        let mut store = SqliteStore { conn, path, index: CaseIndex::new() };
        // From here on the file is known to be a sound library of ours (or new): writes may begin.
        store.conn.pragma_update(None, "synchronous", "FULL").map_err(|e| db_err(&store.path, e))?;
        if version < SCHEMA_VERSION {
            // A new library is made in one transaction under a rollback journal, before WAL: a
            // crash part way leaves the file empty again (the journal undoes it), never a
            // half-made database that the next open would have to refuse.
            store.migrate(now, seed)?;
        }
        store.conn.pragma_update(None, "journal_mode", "WAL").map_err(|e| read_err(&store.path, e))?;
        store.load_index()?;
        Ok(store)
    }

    /// The library's database file, as it was opened (not made absolute).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The library's schema version.
    pub fn schema_version(&self) -> Result<i64, StoreError> {
        self.conn
            .query_row("SELECT max(version) FROM schema_version", [], |r| r.get::<_, Option<i64>>(0))
            .map(|v| v.unwrap_or(0))
            .map_err(|e| self.err(e))
    }

    /// SQLite's `PRAGMA integrity_check`: `"ok"` when the file is sound.
    pub fn integrity_check(&self) -> Result<String, StoreError> {
        let mut stmt = self.conn.prepare("PRAGMA integrity_check").map_err(|e| self.err(e))?;
        let rows: Result<Vec<String>, _> =
            stmt.query_map([], |r| r.get(0)).map_err(|e| self.err(e))?.collect();
        Ok(rows.map_err(|e| self.err(e))?.join("\n"))
    }

    /// The verdicts recorded for a case, oldest first.
    pub fn feedback(&self, id: &str) -> Result<Vec<(Verdict, Timestamp)>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT verdict, at FROM feedback WHERE case_id = ?1 ORDER BY seq")
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map([id], |r| Ok((r.get::<_, String>(0)?, r.get::<_, i64>(1)?)))
            .map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        for row in rows {
            let (v, at) = row.map_err(|e| self.err(e))?;
            let verdict = Verdict::from_name(&v)
                .ok_or_else(|| self.err(format!("a verdict {v:?} in the feedback table")))?;
            out.push((verdict, Timestamp(at)));
        }
        Ok(out)
    }

    /// Records verdicts (case id, verdict, when) in one transaction, as they were recorded
    /// elsewhere: salvage copies a damaged library's history with it. The ratings are not
    /// moved (a case's rating is copied with the case).
    pub(super) fn insert_feedback(
        &mut self,
        rows: &[(String, Verdict, Timestamp)],
    ) -> Result<(), StoreError> {
        let path = self.path.clone();
        let tx = self.conn.transaction().map_err(|e| db_err(&path, e))?;
        for (id, verdict, at) in rows {
            tx.execute(
                "INSERT INTO feedback (case_id, verdict, at) VALUES (?1, ?2, ?3)",
                params![id, verdict_name(*verdict), at.0],
            )
            .map_err(|e| db_err(&path, e))?;
        }
        tx.commit().map_err(|e| db_err(&path, e))
    }

    fn err(&self, e: impl std::fmt::Display) -> StoreError {
        db_err(&self.path, e)
    }

    fn migrate(&mut self, now: Timestamp, seed: bool) -> Result<(), StoreError> {
        let path = self.path.clone();
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| db_err(&path, e))?;
        // Another process may have made or migrated the library since it was inspected.
        let has_versions = tx
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'schema_version'",
                [],
                |r| r.get::<_, i64>(0),
            )
            .map_err(|e| read_err(&path, e))?;
        let from = if has_versions == 0 {
            0
        } else {
            tx.query_row("SELECT max(version) FROM schema_version", [], |r| r.get::<_, Option<i64>>(0))
                .map_err(|e| read_err(&path, e))?
                .unwrap_or(0)
        };
        if from >= SCHEMA_VERSION {
            return Ok(());
        }
        if from == 0 {
            tx.pragma_update(None, "application_id", APPLICATION_ID).map_err(|e| db_err(&path, e))?;
        }
        for v in from..SCHEMA_VERSION {
            tx.execute_batch(MIGRATIONS[v as usize])
                .map_err(|e| db_err(&path, format!("migration to schema version {}: {e}", v + 1)))?;
            tx.execute(
                "INSERT INTO schema_version (version, applied) VALUES (?1, ?2)",
                params![v + 1, now.0],
            )
            .map_err(|e| db_err(&path, e))?;
        }
        if from == 0 && seed {
            let cases = crate::builtin::cases(now).map_err(|e| db_err(&path, e))?;
            for c in &cases {
                check_insertable(c)?;
                insert_row(&tx, c).map_err(|e| map_insert_err(&path, &c.id, e))?;
            }
        }
        tx.commit().map_err(|e| db_err(&path, e))
    }

    fn load_index(&mut self) -> Result<(), StoreError> {
        let mut index = CaseIndex::new();
        {
            let mut stmt = self
                .conn
                .prepare(
                    "SELECT id, name, kind, index_json, weights_json, good, bad \
                     FROM cases INDEXED BY cases_index_data ORDER BY id",
                )
                .map_err(|e| read_err(&self.path, e))?;
            let mut rows = stmt.query([]).map_err(|e| read_err(&self.path, e))?;
            while let Some(row) = rows.next().map_err(|e| read_err(&self.path, e))? {
                load_entry(&mut index, row).map_err(|e| match e {
                    // A row quick_check passed but whose content does not read: damage too.
                    LoadError::Row(message) => damaged(&self.path, message),
                    LoadError::Index(e) => StoreError::Index(e),
                })?;
            }
        }
        self.index = index;
        Ok(())
    }
}

/// Reads what the open file is, with reads only: its schema version (0 for a new library), or
/// why it is refused. `empty` says the file was missing or empty before SQLite opened it: only
/// then may a database without tables become a new library.
fn inspect(conn: &Connection, path: &Path, empty: bool) -> Result<i64, StoreError> {
    let not_db = |e: rusqlite::Error| read_err(path, e);
    let app: i32 = conn.query_row("PRAGMA application_id", [], |r| r.get(0)).map_err(not_db)?;
    let mut stmt = conn
        .prepare(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name",
        )
        .map_err(not_db)?;
    let tables: Vec<String> =
        stmt.query_map([], |r| r.get(0)).map_err(not_db)?.collect::<Result<_, _>>().map_err(not_db)?;
    if app != APPLICATION_ID {
        if tables.is_empty() && empty {
            return Ok(0);
        }
        let has = if tables.is_empty() {
            "it has no tables; armada makes a new library only in a missing or empty file".to_string()
        } else {
            format!("it has the tables {}", tables.join(", "))
        };
        return Err(refused(
            path,
            format!(
                "is an SQLite database but not an armada case library ({has}); \
                 give --db a new path, or the path of an armada case library"
            ),
        ));
    }
    if !tables.iter().any(|t| t == "schema_version") {
        return Err(refused(
            path,
            "is marked as an armada case library but has no schema_version table: it is damaged",
        ));
    }
    let version: i64 = conn
        .query_row("SELECT max(version) FROM schema_version", [], |r| r.get::<_, Option<i64>>(0))
        .map_err(not_db)?
        .unwrap_or(0);
    if version > SCHEMA_VERSION {
        return Err(refused(
            path,
            format!(
                "was written by a newer armada: its case library schema is version {version}, \
                 and this armada reads versions up to {SCHEMA_VERSION}; upgrade armada to open it"
            ),
        ));
    }
    Ok(version)
}

/// SQLite's `quick_check` on an open library: a damaged one is refused, naming the first faults.
/// It reads every page of the file once (it skips only the checks that indexes match their
/// tables), so it costs about a tenth of loading the index; see `tests/open_cost.rs`.
fn quick_check(conn: &Connection, path: &Path) -> Result<(), StoreError> {
    let rows = |sql: &str| -> rusqlite::Result<Vec<String>> {
        conn.prepare(sql)?.query_map([], |r| r.get(0))?.collect()
    };
    match rows("PRAGMA quick_check(4)") {
        Ok(found) => match quick_check_problem(&found) {
            None => Ok(()),
            Some(problem) => Err(damaged(path, problem)),
        },
        Err(e) if e.sqlite_error_code() == Some(ErrorCode::DatabaseCorrupt) => {
            // Some faults stop quick_check rather than being listed: find the tables it stops
            // in (or lists faults in) when run on each alone.
            let tables = rows("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY rowid")
                .map_err(|e| read_err(path, e))?;
            let damaged_tables: Vec<String> = tables
                .into_iter()
                .filter(|t| {
                    let one = rows(&format!("PRAGMA quick_check(\"{}\")", t.replace('"', "\"\"")));
                    !matches!(one.as_deref(), Ok([ok]) if ok == "ok")
                })
                .collect();
            Err(damaged(path, quick_check_stopped(&e.to_string(), &damaged_tables)))
        }
        Err(e) => Err(read_err(path, e)),
    }
}

/// Why a row of the cases table did not load.
enum LoadError {
    /// The row does not read: what is wrong, naming the case.
    Row(String),
    /// The index refused it.
    Index(crate::index::IndexError),
}

/// Adds a row of the cases table (id, name, kind, index_json, weights_json, good, bad) to the
/// index. The JSON columns are read in place (their text borrowed, not copied, where it has no
/// escapes) and given to the index in name order, a name given twice taking its last value:
/// the entry `IndexEntry` maps read from the same text would give.
fn load_entry(index: &mut CaseIndex, row: &rusqlite::Row<'_>) -> Result<(), LoadError> {
    let text = |i: usize| -> Result<&str, LoadError> {
        row.get_ref(i)
            .and_then(|v| v.as_str().map_err(rusqlite::Error::from))
            .map_err(|e| LoadError::Row(e.to_string()))
    };
    let id: String = row.get(0).map_err(|e| LoadError::Row(e.to_string()))?;
    let name: String = row.get(1).map_err(|e| LoadError::Row(e.to_string()))?;
    let kind_name = text(2)?;
    let kind = kind_of(kind_name)
        .ok_or_else(|| LoadError::Row(format!("case \"{id}\" has an unknown kind {kind_name:?}")))?;
    let raw_index: RawMap<'_, RawValue<'_>> = serde_json::from_str(text(3)?)
        .map_err(|e| LoadError::Row(format!("case \"{id}\": its index does not read: {e}")))?;
    let raw_weights: RawMap<'_, f64> = serde_json::from_str(text(4)?)
        .map_err(|e| LoadError::Row(format!("case \"{id}\": its weights do not read: {e}")))?;
    let rating = Rating {
        good: row.get(5).map_err(|e| LoadError::Row(e.to_string()))?,
        bad: row.get(6).map_err(|e| LoadError::Row(e.to_string()))?,
    };
    let (raw_index, raw_weights) = (raw_index.by_name(), raw_weights.by_name());
    let features: Vec<(&str, ValueRef<'_>)> = raw_index
        .iter()
        .map(|(k, v)| {
            let v = match v {
                RawValue::Any => ValueRef::Any,
                RawValue::Symbol(s) => ValueRef::Symbol(s),
                RawValue::Number(x) => ValueRef::Number(*x),
            };
            (k.as_ref(), v)
        })
        .collect();
    let weights: Vec<(&str, f64)> = raw_weights.iter().map(|(k, w)| (k.as_ref(), *w)).collect();
    index.insert_parts(id, name, kind, &features, &weights, rating).map_err(LoadError::Index)
}

/// A JSON object of the cases table, its entries in the text's order, names borrowed where
/// they can be.
struct RawMap<'a, V>(Vec<(Cow<'a, str>, V)>);

impl<'a, V> RawMap<'a, V> {
    /// The entries as a map holds them: in name order, a name given twice keeping its last
    /// value.
    fn by_name(mut self) -> Vec<(Cow<'a, str>, V)> {
        if !self.0.is_sorted_by(|a, b| a.0 < b.0) {
            // Last first, then a stable sort: the first of each name is the one to keep.
            self.0.reverse();
            self.0.sort_by(|a, b| a.0.cmp(&b.0));
            self.0.dedup_by(|later, kept| later.0 == kept.0);
        }
        self.0
    }
}

/// A value of `index_json`, read as [`IndexValue`] reads it.
enum RawValue<'a> {
    Any,
    Symbol(Cow<'a, str>),
    Number(f64),
}

/// A JSON object's name, borrowed where the text allows.
struct RawName<'a>(Cow<'a, str>);

impl<'de> Deserialize<'de> for RawName<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawName<'de>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a string")
            }
            fn visit_borrowed_str<E: serde::de::Error>(self, v: &'de str) -> Result<RawName<'de>, E> {
                Ok(RawName(Cow::Borrowed(v)))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RawName<'de>, E> {
                Ok(RawName(Cow::Owned(v.to_string())))
            }
        }
        d.deserialize_str(V)
    }
}

impl<'de> Deserialize<'de> for RawValue<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawValue<'de>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                // As IndexValue's, so a damaged row is reported the same way.
                f.write_str("a symbol (text), a number, true or false, or \"*\" for any value")
            }
            fn visit_borrowed_str<E: serde::de::Error>(self, v: &'de str) -> Result<RawValue<'de>, E> {
                Ok(if v == "*" { RawValue::Any } else { RawValue::Symbol(Cow::Borrowed(v)) })
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RawValue<'de>, E> {
                Ok(if v == "*" { RawValue::Any } else { RawValue::Symbol(Cow::Owned(v.to_string())) })
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<RawValue<'de>, E> {
                Ok(RawValue::Symbol(Cow::Borrowed(if v { "True" } else { "False" })))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<RawValue<'de>, E> {
                Ok(RawValue::Number(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<RawValue<'de>, E> {
                Ok(RawValue::Number(v as f64))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<RawValue<'de>, E> {
                Ok(RawValue::Number(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for RawMap<'de, T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = RawMap<'de, T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a map")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawMap<'de, T>, A::Error> {
                let mut out = Vec::with_capacity(map.size_hint().unwrap_or(0));
                while let Some((k, v)) = map.next_entry::<RawName<'de>, T>()? {
                    out.push((k.0, v));
                }
                Ok(RawMap(out))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

fn insert_row(conn: &Connection, c: &Case) -> rusqlite::Result<()> {
    let index_json = serde_json::to_string(&c.index).unwrap_or_else(|_| "{}".into());
    let weights_json = serde_json::to_string(&c.weights).unwrap_or_else(|_| "{}".into());
    conn.execute(
        "INSERT INTO cases (id, name, kind, key, index_json, weights_json, doc, good, bad, created, updated)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
        params![
            c.id,
            c.name,
            c.kind.name(),
            c.key().map(|k| k.to_string()),
            index_json,
            weights_json,
            c.to_toml(),
            c.rating.good,
            c.rating.bad,
            c.created.0,
            c.updated.0
        ],
    )?;
    Ok(())
}

fn map_insert_err(path: &Path, id: &str, e: rusqlite::Error) -> StoreError {
    match e.sqlite_error_code() {
        Some(ErrorCode::ConstraintViolation) => StoreError::Duplicate { id: id.to_string() },
        _ => db_err(path, e),
    }
}

impl CaseStore for SqliteStore {
    fn index(&self) -> &CaseIndex {
        &self.index
    }

    fn get(&self, id: &str) -> Result<Case, StoreError> {
        let row = self
            .conn
            .query_row("SELECT doc, good, bad, created, updated FROM cases WHERE id = ?1", [id], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, u32>(1)?,
                    r.get::<_, u32>(2)?,
                    r.get::<_, i64>(3)?,
                    r.get::<_, i64>(4)?,
                ))
            })
            .optional()
            .map_err(|e| read_err(&self.path, e))?;
        let Some((doc, good, bad, created, updated)) = row else { return Err(not_found(&self.index, id)) };
        let mut case = Case::from_toml(&doc, Timestamp(created))
            .map_err(|e| damaged(&self.path, format!("case \"{id}\" in the library does not read: {e}")))?;
        case.rating = Rating { good, bad };
        case.created = Timestamp(created);
        case.updated = Timestamp(updated);
        Ok(case)
    }

    fn list(&self) -> Result<Vec<CaseSummary>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT id, name, kind, key, good, bad, updated FROM cases ORDER BY id")
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, Option<String>>(3)?,
                    r.get::<_, u32>(4)?,
                    r.get::<_, u32>(5)?,
                    r.get::<_, i64>(6)?,
                ))
            })
            .map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        for row in rows {
            let (id, name, kind, key, good, bad, updated) = row.map_err(|e| self.err(e))?;
            let kind = kind_of(&kind)
                .ok_or_else(|| self.err(format!("case \"{id}\" has an unknown kind {kind:?}")))?;
            out.push(CaseSummary {
                id,
                name,
                kind,
                key,
                rating: Rating { good, bad },
                updated: Timestamp(updated),
            });
        }
        Ok(out)
    }

    fn insert(&mut self, case: Case) -> Result<(), StoreError> {
        self.insert_all(vec![case])
    }

    fn insert_all(&mut self, cases: Vec<Case>) -> Result<(), StoreError> {
        check_batch(&self.index, &cases)?;
        let path = self.path.clone();
        let tx = self.conn.transaction().map_err(|e| db_err(&path, e))?;
        for c in &cases {
            insert_row(&tx, c).map_err(|e| map_insert_err(&path, &c.id, e))?;
        }
        tx.commit().map_err(|e| db_err(&path, e))?;
        for c in &cases {
            self.index.insert(IndexEntry::from(c))?;
        }
        Ok(())
    }

    fn remove(&mut self, id: &str) -> Result<Case, StoreError> {
        let case = self.get(id)?;
        let path = self.path.clone();
        let tx = self.conn.transaction().map_err(|e| db_err(&path, e))?;
        let n = tx.execute("DELETE FROM cases WHERE id = ?1", [id]).map_err(|e| db_err(&path, e))?;
        tx.commit().map_err(|e| db_err(&path, e))?;
        self.index.remove(id);
        if n == 0 {
            return Err(not_found(&self.index, id));
        }
        Ok(case)
    }

    fn rate(&mut self, id: &str, verdict: Verdict, now: Timestamp) -> Result<Rating, StoreError> {
        let path = self.path.clone();
        let column = verdict_name(verdict);
        let tx = self.conn.transaction().map_err(|e| db_err(&path, e))?;
        let rating = tx
            .query_row(
                &format!(
                    "UPDATE cases SET {column} = {column} + 1, updated = ?2 WHERE id = ?1 RETURNING good, bad"
                ),
                params![id, now.0],
                |r| Ok(Rating { good: r.get(0)?, bad: r.get(1)? }),
            )
            .optional()
            .map_err(|e| db_err(&path, e))?;
        let Some(rating) = rating else {
            return Err(not_found(&self.index, id));
        };
        tx.execute(
            "INSERT INTO feedback (case_id, verdict, at) VALUES (?1, ?2, ?3)",
            params![id, column, now.0],
        )
        .map_err(|e| db_err(&path, e))?;
        tx.commit().map_err(|e| db_err(&path, e))?;
        self.index.set_rating(id, rating);
        Ok(rating)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::IndexValue;
    use std::collections::BTreeMap;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("armada-cbr-unit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("cases.db")
    }

    #[test]
    fn a_version_1_library_is_migrated_and_keeps_its_cases() {
        let path = temp("migrate");
        {
            let mut conn = Connection::open(&path).unwrap();
            conn.pragma_update(None, "journal_mode", "WAL").unwrap();
            let tx = conn.transaction().unwrap();
            tx.pragma_update(None, "application_id", APPLICATION_ID).unwrap();
            tx.execute_batch(MIGRATIONS[0]).unwrap();
            tx.execute("INSERT INTO schema_version VALUES (1, 0)", []).unwrap();
            let case = crate::builtin::cases(Timestamp(7)).unwrap().remove(0);
            insert_row(&tx, &case).unwrap();
            tx.commit().unwrap();
        }
        let mut store = SqliteStore::open_with(&path, Timestamp(9), true).unwrap();
        assert_eq!(store.schema_version().unwrap(), SCHEMA_VERSION);
        // An old library is not seeded again: it keeps the one case it had.
        assert_eq!(store.len(), 1);
        let id = store.index().ids().next().unwrap().to_string();
        store.rate(&id, Verdict::Good, Timestamp(10)).unwrap();
        assert_eq!(store.feedback(&id).unwrap(), [(Verdict::Good, Timestamp(10))]);
        let _ = std::fs::remove_dir_all(path.parent().unwrap());
    }

    #[test]
    fn raw_index_columns_read_as_the_index_maps_would() {
        let text = r#"{"Task":"InterceptTask","ENVIRONMENT":"*","EO_IR":true,"NumberOfRobots":2,"MAD":"\u0041","ENVIRONMENT":"AIR","Speed":1.5}"#;
        let raw: RawMap<'_, RawValue<'_>> = serde_json::from_str(text).unwrap();
        let ours: Vec<(String, IndexValue)> = raw
            .by_name()
            .into_iter()
            .map(|(k, v)| {
                let v = match v {
                    RawValue::Any => IndexValue::Any,
                    RawValue::Symbol(s) => IndexValue::Symbol(s.into_owned()),
                    RawValue::Number(x) => IndexValue::Number(x),
                };
                (k.into_owned(), v)
            })
            .collect();
        let theirs: BTreeMap<String, IndexValue> = serde_json::from_str(text).unwrap();
        assert_eq!(ours, theirs.into_iter().collect::<Vec<_>>());
        let weights = r#"{"b":0.5,"a":1,"b":0.25}"#;
        let raw: RawMap<'_, f64> = serde_json::from_str(weights).unwrap();
        let theirs: BTreeMap<String, f64> = serde_json::from_str(weights).unwrap();
        let ours: Vec<(String, f64)> = raw.by_name().into_iter().map(|(k, w)| (k.into_owned(), w)).collect();
        assert_eq!(ours, theirs.into_iter().collect::<Vec<_>>());
        for bad in [r#"{"Task":[1]}"#, r#"["Task"]"#, r#"{"Task":null}"#] {
            let ours = serde_json::from_str::<RawMap<'_, RawValue<'_>>>(bad).err().map(|e| e.to_string());
            let theirs =
                serde_json::from_str::<BTreeMap<String, IndexValue>>(bad).err().map(|e| e.to_string());
            assert_eq!(ours, theirs, "{bad}");
        }
    }
}
