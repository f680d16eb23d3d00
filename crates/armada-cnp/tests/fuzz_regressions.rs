//! Inputs the fuzz targets once failed on, kept so they never fail again: each file under
//! tests/data/fuzz-machines is an operation sequence for `harness::run_ops`.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::Path;

#[test]
fn operation_sequences_the_fuzzer_found_keep_every_invariant() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz-machines");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(!files.is_empty());
    for f in files {
        let ops = std::fs::read(&f).unwrap();
        if let Err(e) = armada_cnp::harness::run_ops(&ops) {
            panic!("{}: {e}", f.display());
        }
    }
}
