//! Salvage: every case that can still be read from a damaged library, copied into a new one
//! (`armada cases salvage`).
//!
//! The damaged file is never written: it (and its write-ahead log, if one lies beside it) is
//! copied into a scratch directory beside the output, and only the copy is opened. A garbled
//! header is rebuilt in the copy from the layout of its first page. The cases' row ids are
//! gathered from whatever still reads (the table, its two indexes, then a probe of every row id
//! up to the largest seen), and each row is read on its own, so one damaged page loses only
//! the cases stored in it; those whose ids an index still holds are named. The new library is
//! made in the scratch directory and linked into place only when whole, and never over an
//! existing file.

use super::damage::{HeaderProblem, MAGIC, read_header, wal_path};
use super::sqlite::{APPLICATION_ID, SqliteStore};
use super::{CaseStore, StoreError, check_insertable};
use crate::case::{Case, Rating, Verdict};
use crate::time::Timestamp;
use rusqlite::{Connection, OpenFlags};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a salvage copied and what it could not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SalvageReport {
    /// The ids of the cases copied into the new library, in id order.
    pub copied: Vec<String>,
    /// The cases found but not copied, by row id.
    pub lost: Vec<LostCase>,
    /// How many of the copied cases' recorded verdicts (good or bad) were copied with them.
    pub verdicts: usize,
    /// Whether the damaged file's header had to be rebuilt (in the copy) to read it at all.
    pub header_rebuilt: bool,
}

/// A case found in the damaged library that could not be copied.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LostCase {
    /// Its id, when an index still holds it.
    pub id: Option<String>,
    /// Its row in the cases table.
    pub row: i64,
    /// Why it could not be copied.
    pub why: String,
}

fn refused(path: &Path, message: impl Into<String>) -> StoreError {
    StoreError::Refused { path: path.display().to_string(), message: message.into() }
}

fn failed(path: &Path, message: impl std::fmt::Display) -> StoreError {
    StoreError::Database { path: path.display().to_string(), message: message.to_string() }
}

/// A scratch directory, removed when dropped.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Copies every case that reads from the library at `damaged` into a new library at `out`
/// (refused if `out` exists), made `now`. `damaged` is only read.
pub fn salvage(damaged: &Path, out: &Path, now: Timestamp) -> Result<SalvageReport, StoreError> {
    if std::fs::symlink_metadata(out).is_ok() {
        return Err(refused(
            out,
            "is there already: salvage writes only a new file; give -o a path where there is none",
        ));
    }
    let len = match std::fs::metadata(damaged) {
        Ok(m) => m.len(),
        Err(e) => return Err(refused(damaged, format!("cannot read: {e}"))),
    };
    if len == 0 {
        return Err(refused(damaged, "is empty: there is nothing to salvage"));
    }
    let header_rebuilt = match read_header(damaged) {
        Err(HeaderProblem::NotSqlite) => {
            return Err(refused(
                damaged,
                "is not an SQLite database at all: there is no case library in it to salvage",
            ));
        }
        Err(HeaderProblem::Unreadable(e)) => return Err(refused(damaged, format!("cannot read: {e}"))),
        Err(HeaderProblem::Damaged(why)) => why.starts_with("its header"),
        Ok(_) => false,
    };
    let dir = out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "new.db".into());
    let scratch = Scratch(dir.join(format!(".{name}.salvage-{}", std::process::id())));
    std::fs::create_dir_all(&scratch.0).map_err(|e| {
        failed(out, format!("cannot make the scratch directory {}: {e}", scratch.0.display()))
    })?;
    let copy = scratch.0.join("damaged.db");
    std::fs::copy(damaged, &copy).map_err(|e| failed(damaged, format!("cannot copy it to read it: {e}")))?;
    if let Ok(m) = std::fs::metadata(wal_path(damaged)) {
        if m.len() > 0 {
            std::fs::copy(wal_path(damaged), wal_path(&copy))
                .map_err(|e| failed(damaged, format!("cannot copy its write-ahead log: {e}")))?;
        }
    }
    if header_rebuilt {
        rebuild_header(&copy)
            .map_err(|e| failed(damaged, format!("cannot rebuild its header in the copy: {e}")))?;
    }
    let found = read_cases(&copy, damaged)?;
    let fresh = scratch.0.join("new.db");
    let (copied, verdicts) = {
        let mut store = SqliteStore::open_with(&fresh, now, false)?;
        let ids: Vec<String> = found.cases.iter().map(|c| c.id.clone()).collect();
        store.insert_all(found.cases)?;
        let verdicts: Vec<(String, Verdict, Timestamp)> =
            found.verdicts.into_iter().filter(|(id, _, _)| store.index().contains(id)).collect();
        store.insert_feedback(&verdicts)?;
        (ids, verdicts.len())
    };
    // The new library is closed (its log folded in): link it into place, never over a file.
    std::fs::hard_link(&fresh, out)
        .or_else(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => Err(e),
            // A file system without hard links: rename, having looked once more.
            _ if std::fs::symlink_metadata(out).is_err() => std::fs::rename(&fresh, out),
            _ => Err(e),
        })
        .map_err(|e| failed(out, format!("cannot write the new library: {e}")))?;
    let mut copied = copied;
    copied.sort();
    Ok(SalvageReport { copied, lost: found.lost, verdicts, header_rebuilt })
}

/// What could be read from the copy.
struct Found {
    cases: Vec<Case>,
    lost: Vec<LostCase>,
    verdicts: Vec<(String, Verdict, Timestamp)>,
}

/// Reads every case that reads from the copy at `copy` (`damaged` names it in messages).
fn read_cases(copy: &Path, damaged: &Path) -> Result<Found, StoreError> {
    let flags = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let conn = Connection::open_with_flags(copy, flags).map_err(|e| failed(damaged, e))?;
    // SQLite refuses a file shorter than its header says unless the schema is writable; then
    // it reads the pages there are. Nothing is written to the copy's schema.
    conn.pragma_update(None, "writable_schema", true).map_err(|e| failed(damaged, e))?;
    let app: i32 = conn.query_row("PRAGMA application_id", [], |r| r.get(0)).unwrap_or(0);
    let has_cases = conn
        .query_row("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'cases'", [], |r| {
            r.get::<_, i64>(0)
        })
        .map_err(|e| {
            refused(
                damaged,
                format!("SQLite cannot read even its list of tables ({e}): nothing can be salvaged"),
            )
        })?;
    if has_cases == 0 {
        let what = if app == APPLICATION_ID {
            "its list of tables names no cases table"
        } else {
            "it is not an armada case library"
        };
        return Err(refused(damaged, format!("{what}: there are no cases to salvage")));
    }
    let rows = row_ids(&conn);
    let mut cases: Vec<Case> = Vec::new();
    let mut lost = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for (&row, id) in &rows {
        match read_case(&conn, row) {
            Ok(case) if !seen.insert(case.id.clone()) => lost.push(LostCase {
                id: Some(case.id),
                row,
                why: "a second row with the id of a case already copied".into(),
            }),
            Ok(case) => match check_insertable(&case) {
                Ok(()) => cases.push(case),
                Err(e) => lost.push(LostCase { id: Some(case.id), row, why: e.to_string() }),
            },
            Err(why) => lost.push(LostCase { id: id.clone(), row, why }),
        }
    }
    Ok(Found { cases, lost, verdicts: verdicts(&conn) })
}

/// The row ids of the cases table, with the case's id where something that reads holds it:
/// each way in read until it fails, then every row id up to the largest seen probed.
fn row_ids(conn: &Connection) -> BTreeMap<i64, Option<String>> {
    let mut rows: BTreeMap<i64, Option<String>> = BTreeMap::new();
    for sql in [
        "SELECT rowid, id FROM cases INDEXED BY cases_index_data",
        "SELECT rowid, id FROM cases INDEXED BY sqlite_autoindex_cases_1",
        "SELECT rowid, id FROM cases NOT INDEXED",
    ] {
        let Ok(mut stmt) = conn.prepare(sql) else { continue };
        let Ok(mut found) = stmt.query([]) else { continue };
        while let Ok(Some(r)) = found.next() {
            if let Ok(row) = r.get::<_, i64>(0) {
                let id = r.get::<_, String>(1).ok();
                let slot = rows.entry(row).or_insert(None);
                if slot.is_none() {
                    *slot = id;
                }
            }
        }
    }
    let last = rows.keys().next_back().copied().unwrap_or(0);
    if let Ok(mut stmt) = conn.prepare("SELECT id FROM cases WHERE rowid = ?1") {
        for row in 1..last {
            if rows.contains_key(&row) {
                continue;
            }
            // A row id that does not read here is a deleted row or a damaged one: it cannot be
            // told which, so only rows that read are added.
            if let Ok(id) = stmt.query_row([row], |r| r.get::<_, String>(0)) {
                rows.insert(row, Some(id));
            }
        }
    }
    rows
}

/// The case in a row, as [`SqliteStore`]'s `get` reads it, or why it does not read.
fn read_case(conn: &Connection, row: i64) -> Result<Case, String> {
    let (id, doc, good, bad, created, updated) = conn
        .query_row("SELECT id, doc, good, bad, created, updated FROM cases WHERE rowid = ?1", [row], |r| {
            Ok((
                r.get::<_, String>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, u32>(2)?,
                r.get::<_, u32>(3)?,
                r.get::<_, i64>(4)?,
                r.get::<_, i64>(5)?,
            ))
        })
        .map_err(|e| format!("SQLite cannot read its row: {e}"))?;
    let mut case =
        Case::from_toml(&doc, Timestamp(created)).map_err(|e| format!("its document does not read: {e}"))?;
    if case.id != id {
        return Err(format!("its row says id \"{id}\" but its document \"{}\"", case.id));
    }
    case.rating = Rating { good, bad };
    case.created = Timestamp(created);
    case.updated = Timestamp(updated);
    Ok(case)
}

/// The recorded verdicts that read, oldest first, until the first that does not.
fn verdicts(conn: &Connection) -> Vec<(String, Verdict, Timestamp)> {
    let mut out = Vec::new();
    let Ok(mut stmt) = conn.prepare("SELECT case_id, verdict, at FROM feedback ORDER BY seq") else {
        return out;
    };
    let Ok(mut rows) = stmt.query([]) else { return out };
    while let Ok(Some(r)) = rows.next() {
        let (Ok(id), Ok(v), Ok(at)) = (r.get::<_, String>(0), r.get::<_, String>(1), r.get::<_, i64>(2))
        else {
            continue;
        };
        if let Some(v) = Verdict::from_name(&v) {
            out.push((id, v, Timestamp(at)));
        }
    }
    out
}

/// The page sizes SQLite can have, smallest first.
const PAGE_SIZES: [u32; 8] = [512, 1024, 2048, 4096, 8192, 16_384, 32_768, 65_536];

/// The page size of a database whose header is lost: the smallest that divides the file and at
/// whose every boundary a page begins as SQLite's pages do (a b-tree page's kind, or the zero
/// high byte of an overflow or freelist page's next-page number). 4096 (SQLite's default, and
/// armada's) when none fits.
fn guess_page_size(bytes: &[u8]) -> u32 {
    let fits = |size: u32| {
        let size = size as usize;
        bytes.len() % size == 0
            && bytes.len() >= 2 * size
            && (1..bytes.len() / size).all(|p| matches!(bytes[p * size], 0 | 2 | 5 | 10 | 13))
    };
    PAGE_SIZES.into_iter().find(|&s| fits(s)).unwrap_or(4096)
}

/// Writes a plain header over the first 100 bytes of `copy`: SQLite's magic, a page size
/// guessed from the layout, the page count from the length, no free list, UTF-8, rollback
/// journal, armada's application id.
fn rebuild_header(copy: &Path) -> std::io::Result<()> {
    let mut bytes = std::fs::read(copy)?;
    if bytes.len() < 100 {
        return Err(std::io::Error::other("the file is shorter than a header"));
    }
    let size = guess_page_size(&bytes);
    let pages = u32::try_from(bytes.len() / size as usize).unwrap_or(u32::MAX);
    let mut h = [0u8; 100];
    h[..16].copy_from_slice(MAGIC);
    // 65,536 is written as 1; every other size fits in 16 bits.
    let size_field = if size == 65_536 { 1 } else { u16::try_from(size).unwrap_or(4096) };
    h[16..18].copy_from_slice(&size_field.to_be_bytes());
    h[18] = 1;
    h[19] = 1;
    h[21..24].copy_from_slice(&[64, 32, 32]);
    h[24..28].copy_from_slice(&1u32.to_be_bytes());
    h[28..32].copy_from_slice(&pages.to_be_bytes());
    h[40..44].copy_from_slice(&1u32.to_be_bytes()); // schema cookie
    h[44..48].copy_from_slice(&4u32.to_be_bytes()); // schema format
    h[56..60].copy_from_slice(&1u32.to_be_bytes()); // UTF-8
    h[68..72].copy_from_slice(&APPLICATION_ID.to_be_bytes());
    h[92..96].copy_from_slice(&1u32.to_be_bytes());
    h[96..100].copy_from_slice(&3_046_000u32.to_be_bytes());
    bytes[..100].copy_from_slice(&h);
    std::fs::write(copy, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_size_is_guessed_from_where_pages_begin() {
        // Four 4096-byte pages: a table page, an overflow page, a leaf, a leaf; text between.
        let mut bytes = vec![b'x'; 4 * 4096];
        for (page, kind) in [(0usize, 13u8), (1, 0), (2, 13), (3, 10)] {
            bytes[page * 4096] = kind;
        }
        assert_eq!(guess_page_size(&bytes), 4096);
        assert_eq!(guess_page_size(&vec![b'x'; 1000]), 4096, "none fits: SQLite's default");
    }
}
