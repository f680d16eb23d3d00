//! Whether a library file is sound enough to open, decided before SQLite writes a byte of it:
//! its first bytes (SQLite's 100-byte header: the magic string, a page size SQLite can have,
//! the file as long as the header says), and SQLite's `quick_check` findings put in words.
//!
//! Only reads: the header as plain file bytes ([`read_header`]), then pure functions of those
//! bytes and lengths ([`parse_header`]) and of quick_check's rows ([`quick_check_problem`]).

use std::io::Read;
use std::path::{Path, PathBuf};

/// SQLite's magic string, the first 16 bytes of every database file.
pub const MAGIC: &[u8; 16] = b"SQLite format 3\0";

/// How many bytes of a file [`read_header`] reads: the header and page 1's b-tree header.
const HEAD: u64 = 112;

/// What the first bytes of a file say it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Header {
    /// No file, or an empty one: a new library may be made there.
    New,
    /// An SQLite database whose header is sound.
    Sqlite(SqliteHeader),
}

/// The fields of a sound SQLite header that the checks use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SqliteHeader {
    /// The `application_id` (0 when none was set; armada's is `APPLICATION_ID`).
    pub application_id: i32,
    /// Bytes per page, 512 to 65,536.
    pub page_size: u32,
}

/// Why a file's first bytes refuse it.
#[derive(Debug, thiserror::Error)]
pub enum HeaderProblem {
    /// The file is there but cannot be read.
    #[error("cannot read: {0}")]
    Unreadable(#[source] std::io::Error),
    /// The file is not an SQLite database.
    #[error(
        "is not an armada case library: it is not an SQLite database at all \
         (give --db a new path, or the path of an armada case library)"
    )]
    NotSqlite,
    /// An SQLite database (or what was one) whose header is damaged or whose file is cut short:
    /// what is wrong, in words.
    #[error("{0}")]
    Damaged(String),
}

/// The write-ahead log beside a database file (`cases.db-wal`).
pub fn wal_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push("-wal");
    PathBuf::from(name)
}

/// Reads a file's first bytes and says what it is. Opens the file for reading only.
pub fn read_header(path: &Path) -> Result<Header, HeaderProblem> {
    let mut f = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Header::New),
        Err(e) => return Err(HeaderProblem::Unreadable(e)),
    };
    let len = f.metadata().map_err(HeaderProblem::Unreadable)?.len();
    let mut head = Vec::with_capacity(HEAD as usize);
    f.by_ref().take(HEAD).read_to_end(&mut head).map_err(HeaderProblem::Unreadable)?;
    // A WAL of more than its 32-byte header holds frames: pages newer than the file's own.
    let wal_frames = std::fs::metadata(wal_path(path)).is_ok_and(|m| m.len() > 32);
    parse_header(&head, len, wal_frames)
}

fn be16(b: &[u8], at: usize) -> u32 {
    u32::from(u16::from_be_bytes([b[at], b[at + 1]]))
}

fn be32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// What a file's first bytes (`head`, up to 112 of them) say, given its length in bytes and
/// whether a write-ahead log with frames lies beside it (then the file may rightly be shorter
/// than its header says: the log holds the rest).
pub fn parse_header(head: &[u8], len: u64, wal_frames: bool) -> Result<Header, HeaderProblem> {
    if head.is_empty() {
        return Ok(Header::New);
    }
    if head.len() < 100 {
        if MAGIC.starts_with(head) || head.starts_with(MAGIC) {
            return Err(HeaderProblem::Damaged(format!(
                "truncated: the file has only {len} bytes, less than an SQLite database's 100-byte header"
            )));
        }
        return Err(HeaderProblem::NotSqlite);
    }
    if &head[..16] != MAGIC {
        if laid_out_as_page_one(head, len) {
            return Err(HeaderProblem::Damaged(
                "its header (the first 100 bytes) is garbled: it does not begin with \"SQLite format 3\", \
                 yet what follows is laid out as an SQLite database's first page"
                    .into(),
            ));
        }
        return Err(HeaderProblem::NotSqlite);
    }
    let garbled =
        |what: String| HeaderProblem::Damaged(format!("its header (the first 100 bytes) is garbled: {what}"));
    let page_size = match be16(head, 16) {
        1 => 65_536,
        n if (512..=32_768).contains(&n) && n.is_power_of_two() => n,
        n => return Err(garbled(format!("the page size reads {n}, not a power of two from 512 to 65536"))),
    };
    if !matches!(head[18], 1 | 2) || !matches!(head[19], 1 | 2) {
        return Err(garbled(format!(
            "the file format versions read {} and {}, not 1 (rollback journal) or 2 (WAL)",
            head[18], head[19]
        )));
    }
    if head[21..24] != [64, 32, 32] {
        return Err(garbled(format!(
            "the payload fractions read {}, {} and {}, not 64, 32 and 32",
            head[21], head[22], head[23]
        )));
    }
    // 0 in a database that has no text yet.
    if !matches!(be32(head, 56), 0..=3) {
        return Err(garbled(format!("the text encoding reads {}, not 1, 2 or 3", be32(head, 56))));
    }
    if len % u64::from(page_size) != 0 && !wal_frames {
        return Err(HeaderProblem::Damaged(format!(
            "truncated: the file has {len} bytes, not a whole number of its {page_size}-byte pages"
        )));
    }
    // The page count is to be trusted only when written by the same change as the header.
    let pages = be32(head, 28);
    if pages > 0 && be32(head, 24) == be32(head, 92) && !wal_frames {
        let expected = u64::from(pages) * u64::from(page_size);
        if len < expected {
            return Err(HeaderProblem::Damaged(format!(
                "truncated: its header says it holds {pages} pages of {page_size} bytes ({expected} bytes), \
                 but the file has {len} bytes"
            )));
        }
    }
    let application_id = i32::from_be_bytes([head[68], head[69], head[70], head[71]]);
    Ok(Header::Sqlite(SqliteHeader { application_id, page_size }))
}

/// Whether bytes 100 onwards read as page 1's b-tree header (a table page, interior or leaf,
/// with few fragmented bytes) in a file of whole 512-byte multiples: an SQLite database whose
/// first 100 bytes were overwritten, rather than some other file.
fn laid_out_as_page_one(head: &[u8], len: u64) -> bool {
    head.len() >= 108 && len >= 1024 && len % 512 == 0 && matches!(head[100], 0x05 | 0x0D) && head[107] <= 60
}

/// What quick_check's rows say is wrong, in a line: `None` when it found the file sound. At
/// most three findings are quoted (its `*** in database main ***` banner left out).
pub fn quick_check_problem(rows: &[String]) -> Option<String> {
    if rows.len() == 1 && rows[0] == "ok" {
        return None;
    }
    let findings: Vec<&str> = rows
        .iter()
        .map(|r| r.trim())
        .filter(|r| !r.is_empty() && !r.starts_with("*** in database"))
        .collect();
    if findings.is_empty() {
        return Some("SQLite's quick_check found it damaged".into());
    }
    let shown: Vec<&str> = findings.iter().take(3).copied().collect();
    let more = if findings.len() > 3 { "; and more" } else { "" };
    Some(format!("SQLite's quick_check found: {}{more}", shown.join("; ")))
}

/// What is wrong when quick_check stops with SQLite's error `error` rather than listing faults,
/// given the tables it fails on when run on each alone.
pub fn quick_check_stopped(error: &str, tables: &[String]) -> String {
    match tables {
        [] => format!("SQLite's quick_check stops with \"{error}\""),
        [one] => format!("SQLite's quick_check stops with \"{error}\" in the table {one}"),
        many => format!("SQLite's quick_check stops with \"{error}\" in the tables {}", many.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sound header of an armada library: 4096-byte pages, 50 of them, WAL, UTF-8.
    fn sound() -> Vec<u8> {
        let mut h = vec![0u8; 112];
        h[..16].copy_from_slice(MAGIC);
        h[16..18].copy_from_slice(&4096u16.to_be_bytes());
        h[18] = 2;
        h[19] = 2;
        h[21..24].copy_from_slice(&[64, 32, 32]);
        h[24..28].copy_from_slice(&7u32.to_be_bytes());
        h[28..32].copy_from_slice(&50u32.to_be_bytes());
        h[56..60].copy_from_slice(&1u32.to_be_bytes());
        h[68..72].copy_from_slice(&0x4152_4d43u32.to_be_bytes());
        h[92..96].copy_from_slice(&7u32.to_be_bytes());
        h[100] = 0x0D;
        h
    }

    fn damaged(head: &[u8], len: u64, wal: bool) -> String {
        match parse_header(head, len, wal) {
            Err(HeaderProblem::Damaged(why)) => why,
            other => panic!("expected damage, got {other:?}"),
        }
    }

    #[test]
    fn a_sound_header_gives_its_application_id_and_page_size() {
        let h = parse_header(&sound(), 50 * 4096, false).unwrap();
        assert_eq!(h, Header::Sqlite(SqliteHeader { application_id: 0x4152_4d43, page_size: 4096 }));
        assert_eq!(parse_header(&[], 0, false).unwrap(), Header::New);
    }

    #[test]
    fn a_file_shorter_than_its_header_says_is_truncated() {
        assert_eq!(
            damaged(&sound(), 25 * 4096, false),
            "truncated: its header says it holds 50 pages of 4096 bytes (204800 bytes), but the file has 102400 bytes"
        );
        assert_eq!(
            damaged(&sound(), 25 * 4096 + 10, false),
            "truncated: the file has 102410 bytes, not a whole number of its 4096-byte pages"
        );
        assert_eq!(
            damaged(&sound()[..40], 40, false),
            "truncated: the file has only 40 bytes, less than an SQLite database's 100-byte header"
        );
        // With a WAL holding frames the file may be shorter: the log holds the rest.
        assert!(parse_header(&sound(), 25 * 4096, true).is_ok());
        // A page count from an older change than the header's is not trusted.
        let mut h = sound();
        h[92..96].copy_from_slice(&6u32.to_be_bytes());
        assert!(parse_header(&h, 25 * 4096, false).is_ok());
    }

    #[test]
    fn garbled_header_fields_are_named() {
        let mut h = sound();
        h[16..18].copy_from_slice(&1000u16.to_be_bytes());
        assert_eq!(
            damaged(&h, 50 * 4096, false),
            "its header (the first 100 bytes) is garbled: the page size reads 1000, not a power of two from 512 to 65536"
        );
        let mut h = sound();
        h[22] = 99;
        assert_eq!(
            damaged(&h, 50 * 4096, false),
            "its header (the first 100 bytes) is garbled: the payload fractions read 64, 99 and 32, not 64, 32 and 32"
        );
        let mut h = sound();
        h[..16].copy_from_slice(b"garbage garbage!");
        assert!(damaged(&h, 50 * 4096, false).contains("does not begin with \"SQLite format 3\""));
    }

    #[test]
    fn a_file_of_other_bytes_is_not_sqlite() {
        let text = b"these are my notes, not a database\n".repeat(4);
        assert!(matches!(parse_header(&text[..112], 140, false), Err(HeaderProblem::NotSqlite)));
        assert!(matches!(parse_header(b"hello", 5, false), Err(HeaderProblem::NotSqlite)));
    }

    #[test]
    fn quick_check_findings_are_quoted_at_most_three() {
        assert_eq!(quick_check_problem(&["ok".into()]), None);
        let rows: Vec<String> = ["*** in database main ***", "Tree 3 page 9: a", "b", "c", "d"]
            .into_iter()
            .map(String::from)
            .collect();
        assert_eq!(
            quick_check_problem(&rows).unwrap(),
            "SQLite's quick_check found: Tree 3 page 9: a; b; c; and more"
        );
        assert_eq!(
            quick_check_stopped("database disk image is malformed", &["cases".into()]),
            "SQLite's quick_check stops with \"database disk image is malformed\" in the table cases"
        );
    }
}
