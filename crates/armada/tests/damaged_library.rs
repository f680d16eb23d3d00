//! A damaged case library is refused by every command that opens it (the `cases` commands,
//! `plan`, `assemble`, `repair`, and `serve`, which must not start), with the exact message
//! and exit status 2, and its bytes are left as they were; `armada cases salvage` copies the
//! cases that still read into a new library, never writing the damaged file or over an
//! existing one. The damage is made deterministically: a library is written, then its bytes are
//! cut or overwritten at offsets computed from its page size and the cases table's pages.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

struct Dir(PathBuf);

impl Dir {
    fn new() -> Dir {
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::SeqCst);
        let d = std::env::temp_dir().join(format!("armada-cli-damaged-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }

    fn path(&self, name: &str) -> String {
        self.0.join(name).display().to_string()
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs armada (no ARMADA_DB or XDG_DATA_HOME): (exit status, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(args)
        .env_remove("ARMADA_DB")
        .env_remove("XDG_DATA_HOME")
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn builtin_count() -> usize {
    std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases")).unwrap().count()
}

fn digest(path: &str) -> String {
    format!("{:x}", Sha256::digest(std::fs::read(path).unwrap()))
}

/// A seeded library with one verdict recorded, closed (its log folded into the file).
fn library(d: &Dir, name: &str) -> String {
    let db = d.path(name);
    assert_eq!(run(&["cases", "rate", "track", "good", "--db", &db]).0, 0);
    assert!(!Path::new(&format!("{db}-wal")).exists(), "the last connection folded the log in");
    db
}

/// The page size, the page count, and the cases table's root page.
fn layout(db: &str) -> (usize, usize, usize) {
    let conn = rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
    let int = |sql: &str| -> usize { conn.query_row(sql, [], |r| r.get::<_, i64>(0)).unwrap() as usize };
    let size = int("PRAGMA page_size");
    let count = int("PRAGMA page_count");
    let root = int("SELECT rootpage FROM sqlite_master WHERE name = 'cases'");
    (size, count, root)
}

fn be16(b: &[u8], at: usize) -> usize {
    usize::from(u16::from_be_bytes([b[at], b[at + 1]]))
}

/// The cases table's first leaf page: down from the root by each interior page's first child.
fn first_leaf(bytes: &[u8], size: usize, root: usize) -> usize {
    let mut page = root;
    loop {
        let at = (page - 1) * size;
        match bytes[at] {
            0x0D => return page,
            0x05 => {
                let cell = be16(bytes, at + 12);
                let b = &bytes[at + cell..at + cell + 4];
                page = u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize;
            }
            kind => panic!("page {page} is not a table b-tree page (kind {kind})"),
        }
    }
}

/// Deterministic junk.
fn garbage(n: usize) -> Vec<u8> {
    (0..n).map(|i| ((i * 37 + 11) % 256) as u8).collect()
}

/// A kind of damage: how it is made, and the problem armada must name.
struct Damage {
    name: &'static str,
    db: String,
    /// The message's problem, after "the case library is damaged: "; None for a refusal that
    /// is not damage (the whole stderr line then).
    problem: Result<String, String>,
}

fn truncated(d: &Dir) -> Damage {
    let db = library(d, "truncated.db");
    let (size, count, _) = layout(&db);
    let bytes = std::fs::read(&db).unwrap();
    assert_eq!(bytes.len(), size * count);
    std::fs::write(&db, &bytes[..bytes.len() / 2]).unwrap();
    let problem = format!(
        "truncated: its header says it holds {count} pages of {size} bytes ({} bytes), but the file has {} bytes",
        size * count,
        size * count / 2
    );
    Damage { name: "truncated to half", db, problem: Ok(problem) }
}

fn page_overwritten(d: &Dir) -> (Damage, usize) {
    let db = library(d, "page.db");
    let (size, _, root) = layout(&db);
    let mut bytes = std::fs::read(&db).unwrap();
    let leaf = first_leaf(&bytes, size, root);
    let at = (leaf - 1) * size;
    bytes[at..at + size].copy_from_slice(&garbage(size));
    std::fs::write(&db, &bytes).unwrap();
    // SQLite's quick_check stops at this page rather than naming it.
    let problem =
        "SQLite's quick_check stops with \"database disk image is malformed\" in the table cases".to_string();
    (Damage { name: "a leaf page of the cases table overwritten", db, problem: Ok(problem) }, leaf)
}

fn header_garbled(d: &Dir) -> Damage {
    let db = library(d, "header.db");
    let mut bytes = std::fs::read(&db).unwrap();
    bytes[..100].copy_from_slice(&garbage(100));
    std::fs::write(&db, &bytes).unwrap();
    let problem = "its header (the first 100 bytes) is garbled: it does not begin with \"SQLite format 3\", \
                   yet what follows is laid out as an SQLite database's first page"
        .to_string();
    Damage { name: "the 100-byte header garbled", db, problem: Ok(problem) }
}

fn text_file(d: &Dir) -> Damage {
    let db = d.path("notes.db");
    std::fs::write(&db, "my notes, not a database\n".repeat(200)).unwrap();
    let line = format!(
        "armada: {db}: is not an armada case library: it is not an SQLite database at all (give --db a new path, or the path of an armada case library)\n"
    );
    Damage { name: "a text file", db, problem: Err(line) }
}

fn other_application(d: &Dir) -> Damage {
    let db = d.path("invoices.db");
    {
        let conn = rusqlite::Connection::open(&db).unwrap();
        conn.execute_batch("CREATE TABLE invoices (id INTEGER PRIMARY KEY, total REAL); INSERT INTO invoices VALUES (1, 9.5);")
            .unwrap();
    }
    let line = format!(
        "armada: {db}: is an SQLite database but not an armada case library (it has the tables invoices); give --db a new path, or the path of an armada case library\n"
    );
    Damage { name: "another program's SQLite file", db, problem: Err(line) }
}

fn no_tables(d: &Dir) -> Damage {
    let db = d.path("blank.db");
    {
        let conn = rusqlite::Connection::open(&db).unwrap();
        conn.pragma_update(None, "user_version", 1).unwrap();
    }
    let line = format!(
        "armada: {db}: is an SQLite database but not an armada case library (it has no tables; armada makes a new library only in a missing or empty file); give --db a new path, or the path of an armada case library\n"
    );
    Damage { name: "an SQLite file without tables", db, problem: Err(line) }
}

fn expected_stderr(damage: &Damage) -> String {
    match &damage.problem {
        Ok(problem) => format!(
            "armada: {db}: the case library is damaged: {problem}\n\
             armada: it was left as it was (armada neither reads nor writes a damaged library); to copy the cases it can still read into a new library: armada cases salvage --db {db} -o NEW.db\n",
            db = damage.db
        ),
        Err(line) => line.clone(),
    }
}

/// `armada serve` on the library: it must exit (not serve) within a generous bound.
fn serve(db: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db", db])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("armada serve started on the damaged library {db}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// Every command that opens the library refuses it with the message, exit 2, and leaves its
/// bytes as they were.
fn every_command_refuses(d: &Dir, damage: &Damage, plan: &str) {
    let db = damage.db.as_str();
    let before = digest(db);
    let expected = expected_stderr(damage);
    let export_dir = d.path("exported");
    let commands: Vec<Vec<&str>> = vec![
        vec!["cases", "list"],
        vec!["cases", "show", "track"],
        vec!["cases", "query", "Task=InterceptTask"],
        vec!["cases", "rate", "track", "good"],
        vec!["cases", "add", "cases/track.toml"],
        vec!["cases", "import", "cases/track.toml"],
        vec!["cases", "export", &export_dir],
        vec!["cases", "remove", "track"],
        vec!["plan", "examples/fig8.feature.data", "--team", "examples/team.toml"],
        vec!["assemble", "--mission-type", "nmc", "--team", "examples/team.toml"],
        vec!["repair", plan],
    ];
    for args in commands {
        let mut all = args.clone();
        all.extend_from_slice(&["--db", db]);
        let (code, out, err) = run(&all);
        assert_eq!(
            (code, out.as_str(), err.as_str()),
            (2, "", expected.as_str()),
            "{}: {args:?}",
            damage.name
        );
        assert_eq!(digest(db), before, "{}: {args:?} left the file as it was", damage.name);
    }
    let (code, out, err) = serve(db);
    assert_eq!((code, out.as_str(), err.as_str()), (2, "", expected.as_str()), "{}: serve", damage.name);
    assert_eq!(digest(db), before, "{}: serve left the file as it was", damage.name);
    assert!(!Path::new(&export_dir).exists(), "{}: export made nothing", damage.name);
}

/// A plan made on a sound library, for `repair`.
fn a_plan(d: &Dir) -> String {
    let plan = d.path("fig8-plan.json");
    let good = d.path("good.db");
    let (code, _, err) = run(&[
        "plan",
        "examples/fig8.feature.data",
        "--team",
        "examples/team.toml",
        "--db",
        &good,
        "-o",
        &plan,
    ]);
    assert_eq!((code, err.as_str()), (0, ""));
    plan
}

#[test]
fn every_command_refuses_each_kind_of_damage_and_leaves_the_file_as_it_was() {
    let d = Dir::new();
    let plan = a_plan(&d);
    let damages = [
        truncated(&d),
        page_overwritten(&d).0,
        header_garbled(&d),
        text_file(&d),
        other_application(&d),
        no_tables(&d),
    ];
    for damage in &damages {
        every_command_refuses(&d, damage, &plan);
    }
}

#[test]
fn an_empty_file_becomes_a_new_seeded_library() {
    let d = Dir::new();
    let db = d.path("empty.db");
    std::fs::write(&db, b"").unwrap();
    let (code, out, err) = run(&["cases", "list", "--db", &db]);
    assert_eq!((code, err.as_str()), (0, ""));
    assert_eq!(out.lines().count(), builtin_count() + 1);
    assert!(std::fs::metadata(&db).unwrap().len() > 0);
}

/// The ids `cases list` shows.
fn ids(db: &str) -> Vec<String> {
    let (code, out, err) = run(&["cases", "list", "--db", db]);
    assert_eq!((code, err.as_str()), (0, ""), "{db}");
    out.lines().skip(1).map(|l| l.split_whitespace().next().unwrap().to_string()).collect()
}

/// Salvages `damage` into a new file: checks the report adds up, the new library reads, the
/// damaged file is unchanged, and a second salvage onto the same output is refused. Gives the
/// ids copied and lost.
fn salvaged(d: &Dir, damage: &Damage, out_name: &str) -> (Vec<String>, Vec<String>) {
    let out = d.path(out_name);
    let before = digest(&damage.db);
    let (code, stdout, err) = run(&["cases", "salvage", "--db", &damage.db, "-o", &out, "--json"]);
    assert_eq!((code, err.as_str()), (0, ""), "{}", damage.name);
    assert_eq!(digest(&damage.db), before, "{}: salvage only reads the damaged file", damage.name);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let copied: Vec<String> =
        report["copied"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_string()).collect();
    let lost: Vec<String> = report["lost"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["id"].as_str().unwrap_or("(unknown)").to_string())
        .collect();
    assert_eq!(ids(&out), copied, "{}: the new library holds what was copied", damage.name);
    // No scratch files left beside the output.
    let left: Vec<String> = std::fs::read_dir(&d.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // Never over an existing file.
    let new_digest = digest(&out);
    let (code, stdout, err) = run(&["cases", "salvage", "--db", &damage.db, "-o", &out]);
    assert_eq!(
        (code, stdout.as_str(), err),
        (
            2,
            "",
            format!(
                "armada: {out}: is there already: salvage writes only a new file; give -o a path where there is none\n"
            )
        )
    );
    assert_eq!(digest(&out), new_digest);
    (copied, lost)
}

#[test]
fn salvage_copies_the_cases_that_read_out_of_a_page_damaged_library() {
    let d = Dir::new();
    let (damage, leaf) = page_overwritten(&d);
    let (copied, lost) = salvaged(&d, &damage, "page-salvaged.db");
    assert!(!lost.is_empty(), "the cases on page {leaf} are lost");
    assert!(!lost.contains(&"(unknown)".to_string()), "an index names every lost case: {lost:?}");
    assert_eq!(copied.len() + lost.len(), builtin_count(), "every case copied or named as lost");
    // The text report says the same.
    let out = d.path("page-text.db");
    let (code, stdout, err) = run(&["cases", "salvage", "--db", &damage.db, "-o", &out]);
    assert_eq!((code, err.as_str()), (0, ""));
    let verdicts = if copied.contains(&"track".to_string()) { "1 verdict" } else { "0 verdicts" };
    let mut expected = format!(
        "salvaged {} of {} cases from {} into {out}, with {verdicts}\ncould not read {} case{}:\n",
        copied.len(),
        builtin_count(),
        damage.db,
        lost.len(),
        if lost.len() == 1 { "" } else { "s" }
    );
    for (line, id) in stdout.lines().skip(2).zip(&lost) {
        assert!(line.starts_with(&format!("  {id} (row ")), "{line}");
        assert!(line.ends_with("): SQLite cannot read its row: database disk image is malformed"), "{line}");
        expected.push_str(line);
        expected.push('\n');
    }
    assert_eq!(stdout, expected);
    // A salvaged library is sound: every command takes it.
    let (code, _, err) = run(&["cases", "rate", &copied[0], "good", "--db", &out]);
    assert_eq!((code, err.as_str()), (0, ""));
}

#[test]
fn salvage_copies_the_first_half_of_a_truncated_library() {
    let d = Dir::new();
    let damage = truncated(&d);
    let (copied, lost) = salvaged(&d, &damage, "truncated-salvaged.db");
    assert!(!copied.is_empty() && copied.len() < builtin_count(), "{} copied", copied.len());
    assert!(copied.len() + lost.len() <= builtin_count());
}

#[test]
fn salvage_rebuilds_a_garbled_header_in_a_copy_and_copies_every_case() {
    let d = Dir::new();
    let damage = header_garbled(&d);
    let (copied, lost) = salvaged(&d, &damage, "header-salvaged.db");
    assert_eq!((copied.len(), lost), (builtin_count(), Vec::<String>::new()));
}

#[test]
fn salvage_refuses_what_holds_no_library() {
    let d = Dir::new();
    for damage in [text_file(&d), other_application(&d)] {
        let out = d.path("nothing.db");
        let (code, _, err) = run(&["cases", "salvage", "--db", &damage.db, "-o", &out]);
        assert_eq!(code, 2, "{}: {err}", damage.name);
        assert!(err.starts_with(&format!("armada: {}: ", damage.db)), "{err}");
        assert!(!Path::new(&out).exists());
    }
}
