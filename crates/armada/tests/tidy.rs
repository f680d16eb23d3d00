//! Tidy: checks of the house rules that plain `cargo test` runs.
//!
//! - every Rust file of every crate starts with a doc comment (`//!`) saying what it owns;
//! - no core crate depends on an IO crate (tokio, zenoh, axum, rusqlite ...);
//! - every crate is a workspace member that inherits the workspace lints.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn crates() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("Cargo.toml").exists())
        .collect();
    v.sort();
    v
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_file_starts_with_a_doc_comment() {
    let mut missing = Vec::new();
    for krate in crates() {
        let mut files = Vec::new();
        for sub in ["src", "tests", "benches", "examples"] {
            rust_files(&krate.join(sub), &mut files);
        }
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            if !first.starts_with("//!") {
                missing.push(f.strip_prefix(root()).unwrap().display().to_string());
            }
        }
    }
    assert!(missing.is_empty(), "files without a leading `//!` doc comment:\n{}", missing.join("\n"));
}

/// The crates that must stay free of IO, and the IO crates none of them may use.
const CORE: [&str; 6] =
    ["armada-mission", "armada-cnp", "armada-runtime", "armada-sim", "armada-planner", "armada-repair"];
const IO_CRATES: [&str; 9] =
    ["tokio", "zenoh", "axum", "rusqlite", "hyper", "reqwest", "tower-http", "async-std", "mio"];

#[test]
fn no_core_crate_depends_on_an_io_crate() {
    let mut bad = Vec::new();
    for krate in crates() {
        let manifest: toml::Table =
            toml::from_str(&std::fs::read_to_string(krate.join("Cargo.toml")).unwrap()).unwrap();
        let name = manifest["package"]["name"].as_str().unwrap().to_string();
        let deps = manifest.get("dependencies").and_then(|d| d.as_table()).cloned().unwrap_or_default();
        if CORE.contains(&name.as_str()) {
            for d in deps.keys().filter(|d| IO_CRATES.contains(&d.as_str())) {
                bad.push(format!("{name} depends on {d}"));
            }
        }
        // armada-cbr keeps its SQLite store behind a feature, so its core builds without it.
        if name == "armada-cbr" {
            if let Some(rusqlite) = deps.get("rusqlite") {
                if rusqlite.get("optional").and_then(|o| o.as_bool()) != Some(true) {
                    bad.push("armada-cbr depends on rusqlite without `optional = true`".into());
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// zenoh and its runtime stay inside armada-net: no other crate names it, in any of its
/// dependency tables, and no core crate depends on armada-net.
#[test]
fn zenoh_stays_inside_armada_net() {
    let mut bad = Vec::new();
    for krate in crates() {
        let manifest: toml::Table =
            toml::from_str(&std::fs::read_to_string(krate.join("Cargo.toml")).unwrap()).unwrap();
        let name = manifest["package"]["name"].as_str().unwrap().to_string();
        for table in ["dependencies", "dev-dependencies", "build-dependencies"] {
            let deps = manifest.get(table).and_then(|d| d.as_table()).cloned().unwrap_or_default();
            if name != "armada-net" && deps.contains_key("zenoh") {
                bad.push(format!("{name} names zenoh in [{table}]"));
            }
            if CORE.contains(&name.as_str()) && deps.contains_key("armada-net") {
                bad.push(format!("{name} (a core crate) depends on armada-net in [{table}]"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn every_crate_inherits_the_workspace_lints() {
    let mut bad = Vec::new();
    for krate in crates() {
        let manifest: toml::Table =
            toml::from_str(&std::fs::read_to_string(krate.join("Cargo.toml")).unwrap()).unwrap();
        let inherits =
            manifest.get("lints").and_then(|l| l.get("workspace")).and_then(|w| w.as_bool()) == Some(true);
        if !inherits {
            bad.push(krate.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    assert!(bad.is_empty(), "crates without `[lints] workspace = true`: {}", bad.join(", "));
}
