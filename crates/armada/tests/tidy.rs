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

/// The edge crates: they may depend on the core crates, never the other way.
const EDGE: [&str; 5] = ["armada", "armada-server", "armada-net", "armada-experiment", "armada-bench"];

#[test]
fn no_core_crate_depends_on_an_edge_crate() {
    let mut bad = Vec::new();
    for krate in crates() {
        let manifest: toml::Table =
            toml::from_str(&std::fs::read_to_string(krate.join("Cargo.toml")).unwrap()).unwrap();
        let name = manifest["package"]["name"].as_str().unwrap().to_string();
        if EDGE.contains(&name.as_str()) {
            continue;
        }
        let deps = manifest.get("dependencies").and_then(|d| d.as_table()).cloned().unwrap_or_default();
        for d in deps.keys().filter(|d| EDGE.contains(&d.as_str())) {
            bad.push(format!("{name} (a core crate) depends on {d}, an edge crate"));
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

/// The crates' Rust sources outside tests, each with its module path (`a::b` for
/// `src/a/b.rs` or `src/a/b/mod.rs`; empty for the crate root).
fn source_modules(krate: &Path) -> Vec<(PathBuf, Vec<String>)> {
    let src = krate.join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let rel = f.strip_prefix(&src).unwrap();
            let mut parts: Vec<String> =
                rel.iter().map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string()).collect();
            if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
                parts.pop();
            }
            (f, parts)
        })
        .collect()
}

/// Whether an item's attributes make it test-only (`#[cfg(test)]`).
fn is_test_only(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| {
        a.path().is_ident("cfg")
            && matches!(&a.meta, syn::Meta::List(l) if l.tokens.to_string().trim() == "test")
    })
}

/// What one file's code (tests left out) refers to: every `crate::`, `super::` and `self::`
/// path as module segments from the crate root, and every function's lines.
struct FileFacts {
    module: Vec<String>,
    /// The inline modules the visitor is inside (for `super::` within them).
    inline: Vec<String>,
    paths: Vec<Vec<String>>,
    functions: Vec<(String, usize, usize)>,
}

impl FileFacts {
    fn here(&self) -> Vec<String> {
        self.module.iter().chain(&self.inline).cloned().collect()
    }

    fn record(&mut self, segments: Vec<String>) {
        let mut base = match segments.first().map(String::as_str) {
            Some("crate") => Vec::new(),
            Some("super" | "self") => self.here(),
            _ => return,
        };
        let mut rest = segments.into_iter().skip_while(|s| s == "crate").peekable();
        while let Some(s) = rest.next_if(|s| s == "super" || s == "self") {
            if s == "super" {
                base.pop();
            }
        }
        base.extend(rest);
        self.paths.push(base);
    }

    fn function(&mut self, name: &syn::Ident, fn_token: &syn::token::Fn, block: &syn::Block) {
        let start = fn_token.span.start().line;
        let end = block.brace_token.span.close().end().line;
        self.functions.push((name.to_string(), start, end));
    }
}

fn use_paths(tree: &syn::UseTree, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            use_paths(&p.tree, prefix, out);
            prefix.pop();
        }
        syn::UseTree::Name(n) => out.push(prefix.iter().cloned().chain([n.ident.to_string()]).collect()),
        syn::UseTree::Rename(r) => out.push(prefix.iter().cloned().chain([r.ident.to_string()]).collect()),
        syn::UseTree::Glob(_) => out.push(prefix.clone()),
        syn::UseTree::Group(g) => g.items.iter().for_each(|t| use_paths(t, prefix, out)),
    }
}

impl<'ast> syn::visit::Visit<'ast> for FileFacts {
    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        if is_test_only(&m.attrs) {
            return;
        }
        self.inline.push(m.ident.to_string());
        syn::visit::visit_item_mod(self, m);
        self.inline.pop();
    }
    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        if is_test_only(&f.attrs) {
            return;
        }
        self.function(&f.sig.ident, &f.sig.fn_token, &f.block);
        syn::visit::visit_item_fn(self, f);
    }
    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        if is_test_only(&f.attrs) {
            return;
        }
        self.function(&f.sig.ident, &f.sig.fn_token, &f.block);
        syn::visit::visit_impl_item_fn(self, f);
    }
    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if let Some(block) = &f.default {
            self.function(&f.sig.ident, &f.sig.fn_token, block);
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
    fn visit_item_impl(&mut self, i: &'ast syn::ItemImpl) {
        if !is_test_only(&i.attrs) {
            syn::visit::visit_item_impl(self, i);
        }
    }
    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        if is_test_only(&u.attrs) {
            return;
        }
        let mut found = Vec::new();
        use_paths(&u.tree, &mut Vec::new(), &mut found);
        for p in found {
            self.record(p);
        }
    }
    fn visit_path(&mut self, p: &'ast syn::Path) {
        self.record(p.segments.iter().map(|s| s.ident.to_string()).collect());
        syn::visit::visit_path(self, p);
    }
}

fn file_facts(file: &Path, module: &[String]) -> FileFacts {
    let text = std::fs::read_to_string(file).unwrap();
    let ast = syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let mut facts =
        FileFacts { module: module.to_vec(), inline: Vec::new(), paths: Vec::new(), functions: Vec::new() };
    syn::visit::Visit::visit_file(&mut facts, &ast);
    facts
}

/// The groups of modules that reach each other through their imports (strongly connected
/// components of more than one module), each sorted, in order.
fn cycles_of(edges: &std::collections::BTreeSet<(Vec<String>, Vec<String>)>) -> Vec<Vec<Vec<String>>> {
    let nodes: std::collections::BTreeSet<&Vec<String>> = edges.iter().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &Vec<String>| {
        let mut seen = std::collections::BTreeSet::new();
        let mut todo = vec![from.clone()];
        while let Some(n) = todo.pop() {
            for (a, b) in edges {
                if *a == n && seen.insert(b.clone()) {
                    todo.push(b.clone());
                }
            }
        }
        seen
    };
    let reaches: std::collections::BTreeMap<&Vec<String>, _> = nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut groups: Vec<Vec<Vec<String>>> = Vec::new();
    for n in &nodes {
        let group: Vec<Vec<String>> = nodes
            .iter()
            .filter(|m| reaches[*n].contains(**m) && reaches[**m].contains(*n))
            .map(|m| (*m).clone())
            .collect();
        if group.len() > 1 && !groups.contains(&group) {
            groups.push(group);
        }
    }
    groups
}

/// No module imports a module that imports it back. Modules are compared as siblings: a
/// reference from `a::x` to `b::y` is an edge from `a` to `b` under their common parent, so a
/// cycle through a module's children counts; a module and its own ancestors or descendants
/// are one subtree and may refer to each other.
#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let mut cycles = Vec::new();
    for krate in crates() {
        let modules = source_modules(&krate);
        let known: std::collections::BTreeSet<Vec<String>> = modules.iter().map(|m| m.1.clone()).collect();
        let mut edges: std::collections::BTreeSet<(Vec<String>, Vec<String>)> = Default::default();
        for (file, module) in &modules {
            for path in file_facts(file, module).paths {
                // The deepest module the path names.
                let target = (0..=path.len()).rev().map(|n| path[..n].to_vec()).find(|p| known.contains(p));
                let Some(target) = target else { continue };
                let common = module.iter().zip(&target).take_while(|(a, b)| a == b).count();
                if common == module.len() || common == target.len() {
                    continue; // one is the other's ancestor
                }
                edges.insert((module[..=common].to_vec(), target[..=common].to_vec()));
            }
        }
        let name = krate.file_name().unwrap().to_string_lossy().into_owned();
        for cycle in cycles_of(&edges) {
            let names: Vec<String> = cycle.iter().map(|m| m.join("::")).collect();
            cycles.push(format!("{name}: {}", names.join(" <-> ")));
        }
    }
    assert!(cycles.is_empty(), "modules that import each other:\n{}", cycles.join("\n"));
}

/// The longest a function outside tests may be without a comment, just above it, that
/// starts `// One piece:` and says why it must be one.
const LONGEST_FUNCTION: usize = 120;

#[test]
fn no_function_is_over_120_lines_without_saying_why() {
    let mut long = Vec::new();
    for krate in crates() {
        let mut files: Vec<(PathBuf, Vec<String>)> = source_modules(&krate);
        if krate.join("build.rs").exists() {
            files.push((krate.join("build.rs"), Vec::new()));
        }
        for dir in ["benches", "examples"] {
            let mut more = Vec::new();
            rust_files(&krate.join(dir), &mut more);
            files.extend(more.into_iter().map(|f| (f, Vec::new())));
        }
        for (file, module) in files {
            let text = std::fs::read_to_string(&file).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            for (name, start, end) in file_facts(&file, &module).functions {
                let length = end + 1 - start;
                if length <= LONGEST_FUNCTION {
                    continue;
                }
                let above = lines[..start - 1]
                    .iter()
                    .rev()
                    .take_while(|l| {
                        let l = l.trim_start();
                        l.starts_with("//") || l.starts_with("#[")
                    })
                    .any(|l| l.trim_start().starts_with("// One piece:"));
                if !above {
                    let rel = file.strip_prefix(root()).unwrap().display().to_string();
                    long.push(format!("{rel}:{start}: fn {name} is {length} lines"));
                }
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over {LONGEST_FUNCTION} lines without a `// One piece:` comment:\n{}",
        long.join("\n")
    );
}
