//! Compiles the repository's example files into the crate (`examples/*.feature.data`,
//! `examples/*.toml` and every file of `examples/scenarios/`): writes `builtin_examples.rs`
//! to OUT_DIR, a sorted list of (path under `examples/`, text) pairs made with `include_str!`,
//! so the experiments run the same inputs from any directory and a new scenario file is picked
//! up without editing code.
#![allow(clippy::print_stdout)] // cargo reads a build script's instructions from stdout

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn collect(dir: &Path, prefix: &str, out: &mut Vec<(String, PathBuf)>) {
    println!("cargo:rerun-if-changed={}", dir.display());
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => panic!("cannot read the examples directory {}: {e}", dir.display()),
    };
    for e in entries.filter_map(Result::ok) {
        let p = e.path();
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if p.is_dir() {
            if name == "scenarios" {
                collect(&p, &format!("{prefix}{name}/"), out);
            }
        } else if !prefix.is_empty() || name.ends_with(".toml") || name.ends_with(".feature.data") {
            // Every file of scenarios/ (a scenario may name a mission or plan in any format);
            // the requests and the team at the top.
            out.push((format!("{prefix}{name}"), p));
        }
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let dir = manifest.join("../../examples");
    let mut files = Vec::new();
    collect(&dir, "", &mut files);
    files.sort();
    let mut out = String::from("/// The example files: (path under `examples/`, text), sorted by path.\n");
    out.push_str("pub static EXAMPLE_FILES: &[(&str, &str)] = &[\n");
    for (name, f) in &files {
        let abs = f.canonicalize().unwrap_or_else(|_| f.clone());
        let _ = writeln!(out, "    ({name:?}, include_str!({:?})),", abs.display().to_string());
    }
    out.push_str("];\n");
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    if let Err(e) = std::fs::write(out_dir.join("builtin_examples.rs"), out) {
        panic!("cannot write builtin_examples.rs: {e}");
    }
}
