//! The corpus of malformed inputs: every file under `data/malformed/` must be refused by
//! `armada validate` with exit status 2 and exactly the message in its `.err` file beside it.
//!
//! To add a case, put the file there, run `ARMADA_BLESS=1 cargo test --test malformed`, and read
//! the `.err` it wrote before committing it: it must name the place and say what was expected
//! and what was found.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::Path;
use std::process::Command;

#[test]
fn every_malformed_input_gives_its_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/malformed");
    let bless = std::env::var_os("ARMADA_BLESS").is_some();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_none_or(|e| e != "err"))
        .collect();
    files.sort();
    assert!(files.len() >= 25, "the corpus has {} files; it should have at least 25", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let out = Command::new(env!("CARGO_BIN_EXE_armada"))
            .arg("validate")
            .arg(&name)
            .current_dir(&dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8(out.stderr).unwrap();
        let expected_path = path.with_file_name(format!("{name}.err"));
        if bless {
            std::fs::write(&expected_path, &stderr).unwrap();
        }
        let expected = std::fs::read_to_string(&expected_path).unwrap_or_default();
        if out.status.code() != Some(2) {
            failures.push(format!("{name}: exit status {:?}, expected 2", out.status.code()));
        }
        if stderr != expected {
            failures.push(format!("{name}:\n  expected: {expected:?}\n  found:    {stderr:?}"));
        }
        if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
            failures.push(format!("{name}: panicked"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
