//! Compiles the built-in expert case library (`cases/*.toml` at the repository root) into the
//! crate: writes `builtin_cases.rs` to OUT_DIR, a sorted list of (file name, text) pairs made
//! with `include_str!`, so a new file in `cases/` is picked up without editing any code.
#![allow(clippy::print_stdout)] // cargo reads a build script's instructions from stdout

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let dir = manifest.join("../../cases");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut files: Vec<PathBuf> = match std::fs::read_dir(&dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect(),
        Err(e) => panic!("cannot read the built-in case library {}: {e}", dir.display()),
    };
    files.sort();
    let mut out = String::from("/// The built-in case files: (file name, text), sorted by file name.\n");
    out.push_str("pub static BUILTIN_FILES: &[(&str, &str)] = &[\n");
    for f in &files {
        let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let abs = f.canonicalize().unwrap_or_else(|_| f.clone());
        let _ = writeln!(out, "    ({name:?}, include_str!({:?})),", abs.display().to_string());
    }
    out.push_str("];\n");
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    if let Err(e) = std::fs::write(out_dir.join("builtin_cases.rs"), out) {
        panic!("cannot write builtin_cases.rs: {e}");
    }
}
