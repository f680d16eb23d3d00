//! `armada cases list | show ID | add FILE | add --from-plan PLAN --robot R | remove ID |
//! import FILE.(toml|cbl) | export DIR | query KEY=VALUE ... | rate ID good|bad |
//! salvage -o NEW.db [--db PATH] [--json]`: the CBR case library.
//!
//! The library is an SQLite file: `--db PATH`, else `$ARMADA_DB`, else
//! `$XDG_DATA_HOME/armada/cases.db`, else `~/.local/share/armada/cases.db`. A missing or empty
//! file is seeded with the built-in expert cases. Bad input (an unknown case, a malformed file,
//! a file that is not a case library, a damaged library) exits 2 with a message naming it;
//! `salvage` copies the cases a damaged library still holds into a new one.

use super::validate::{counts, diagnostic_lines, load};
use crate::failure::Failure;
use crate::io::{read_input, write_output};
use armada_cbr::case::check_id;
use armada_cbr::from_plan::source_case_id;
use armada_cbr::store::sqlite::{SqliteStore, system_now};
use armada_cbr::{
    Case, CaseKind, CaseStore, Query, SaveAs, StoreError, Verdict, case_from_plan_in, cbl, features, render,
};
use armada_mission::document::Document;
use armada_mission::suggest::did_you_mean;
use armada_mission::validate::{Diagnostic, Severity};
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `armada cases`.
#[derive(clap::Args)]
pub struct Args {
    /// What to do with the library.
    #[command(subcommand)]
    pub action: Action,
    /// The case library file (default: $ARMADA_DB, else $XDG_DATA_HOME/armada/cases.db, else
    /// ~/.local/share/armada/cases.db).
    #[arg(long, global = true, value_name = "PATH")]
    pub db: Option<String>,
    /// Print the result as JSON.
    #[arg(long, global = true)]
    pub json: bool,
}

/// The `armada cases` subcommands.
#[derive(clap::Subcommand)]
pub enum Action {
    /// List the cases: id, kind, what each is for, rating, name.
    List,
    /// Print a case as its TOML document.
    Show {
        /// The case's id.
        id: String,
    },
    /// Add a case from its TOML (or JSON) document, or a plan's FSA (--from-plan PLAN --robot R).
    ///
    /// With --from-plan, the robot's FSA becomes a new case, found by what its task asked (as
    /// the planner retrieves). A case with errors is refused; its warnings are printed on stderr.
    Add {
        /// The case file.
        #[arg(required_unless_present = "from_plan", conflicts_with = "from_plan")]
        file: Option<String>,
        /// A valid plan (from `armada plan -o` or `armada assemble -o`) whose robot's FSA becomes
        /// the case.
        #[arg(long, value_name = "PLAN", requires = "robot")]
        from_plan: Option<String>,
        /// With --from-plan: the robot whose FSA it is (one with a task, or a runtime leader or
        /// bidder).
        #[arg(long, value_name = "R", requires = "from_plan", conflicts_with = "file")]
        robot: Option<String>,
        /// With --from-plan: the new case's id (default: the id of the case the FSA was
        /// adapted from, then the robot's: intercept-air-uav1).
        #[arg(long, requires = "from_plan")]
        id: Option<String>,
        /// With --from-plan: the new case's name, what it does in a line (default: R's FSA from
        /// plan "NAME").
        #[arg(long, requires = "from_plan")]
        name: Option<String>,
        /// With --from-plan: notes for whoever retrieves the case.
        #[arg(long, requires = "from_plan")]
        notes: Option<String>,
    },
    /// Remove a case.
    Remove {
        /// The case's id.
        id: String,
    },
    /// Import a case file (.toml, .json) or a MissionLab case library (.cbl), all or nothing.
    Import {
        /// The file.
        file: String,
    },
    /// Write every case to DIR/ID.toml.
    Export {
        /// The directory (made if missing).
        dir: String,
    },
    /// Retrieve the cases closest to KEY=VALUE features (`Task=InterceptTask ENVIRONMENT=AIR`).
    Query {
        /// Features asked, KEY=VALUE; names and options are matched ignoring case.
        #[arg(required = true, value_name = "KEY=VALUE")]
        pairs: Vec<String>,
        /// Only cases of this kind: task, runtime-bidder (bidder), runtime-leader (leader).
        #[arg(long)]
        kind: Option<String>,
        /// How many cases to show.
        #[arg(long, short = 'n', default_value_t = 5)]
        top: usize,
    },
    /// Mark a case good or bad: moves its rating, and so its rank.
    Rate {
        /// The case's id.
        id: String,
        /// good or bad.
        #[arg(value_parser = ["good", "bad"])]
        verdict: String,
    },
    /// Copy every case that can still be read from a damaged library (--db) into a new one.
    ///
    /// The damaged file is only read (a copy of it is opened); the new library must not exist.
    /// Says how many cases were copied and which could not be read.
    Salvage {
        /// The new library to write (refused if the file exists).
        #[arg(short, long, value_name = "NEW.db")]
        output: String,
    },
}

/// Where the library is when `--db` is not given.
fn default_db() -> Result<PathBuf, Failure> {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(p) = var("ARMADA_DB") {
        return Ok(p);
    }
    if let Some(d) = var("XDG_DATA_HOME").filter(|d| d.is_absolute()) {
        return Ok(d.join("armada").join("cases.db"));
    }
    if let Some(home) = var("HOME") {
        return Ok(home.join(".local").join("share").join("armada").join("cases.db"));
    }
    Err(Failure::bad_input("no place for the case library: give --db PATH, or set ARMADA_DB"))
}

fn failure(e: StoreError) -> Failure {
    match e {
        StoreError::Database { .. } => Failure::Internal(e.to_string()),
        other => Failure::bad_input(other),
    }
}

/// The case library's path: `--db PATH`, else the default place.
fn db_path(db: Option<&str>) -> Result<PathBuf, Failure> {
    match db {
        Some(p) => Ok(PathBuf::from(p)),
        None => default_db(),
    }
}

/// Opens the case library: `--db PATH`, else the default place. A damaged library, or a file
/// that is not one, is refused here (exit 2), for every command that reads cases.
pub(crate) fn open(db: Option<&str>) -> Result<SqliteStore, Failure> {
    SqliteStore::open(db_path(db)?).map_err(failure)
}

/// `armada cases salvage -o NEW.db`: the readable cases of the library into a new one.
fn salvage(db: Option<&str>, output: &str, json_out: bool) -> Result<String, Failure> {
    let damaged = db_path(db)?;
    let report =
        armada_cbr::store::salvage::salvage(&damaged, Path::new(output), system_now()).map_err(failure)?;
    if json_out {
        return Ok(json_text(&json!({
            "output": output,
            "copied": report.copied,
            "lost": report.lost,
            "verdicts": report.verdicts,
            "header_rebuilt": report.header_rebuilt,
        })));
    }
    let found = report.copied.len() + report.lost.len();
    let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let mut out = format!(
        "salvaged {} of {} from {} into {output}, with {}\n",
        report.copied.len(),
        plural(found, "case", "cases"),
        damaged.display(),
        plural(report.verdicts, "verdict", "verdicts"),
    );
    if report.header_rebuilt {
        out.push_str("its header was garbled: a copy of the file was read with the header rebuilt\n");
    }
    if !report.lost.is_empty() {
        let _ = writeln!(out, "could not read {}:", plural(report.lost.len(), "case", "cases"));
        for lost in &report.lost {
            let who = lost
                .id
                .as_deref()
                .map_or_else(|| format!("row {}", lost.row), |id| format!("{id} (row {})", lost.row));
            let _ = writeln!(out, "  {who}: {}", lost.why);
        }
    }
    Ok(out)
}

fn json_text(v: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_default();
    s.push('\n');
    s
}

/// Reads a case document (TOML, or JSON for a `.json` file), naming the file in any error.
fn read_case(path: &str) -> Result<Case, Failure> {
    let input = read_input(path)?;
    let now = system_now();
    let parsed = if input.path.ends_with(".json") {
        Case::from_json(&input.text, now)
    } else {
        Case::from_toml(&input.text, now)
    };
    parsed.map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))
}

/// Inserts cases, naming the file in the errors of an invalid case.
fn insert(store: &mut SqliteStore, file: &str, cases: Vec<Case>) -> Result<String, Failure> {
    let mut warnings = String::new();
    for c in &cases {
        for d in c.validate().iter().filter(|d| d.severity == Severity::Warning) {
            let _ = writeln!(warnings, "{file}: case \"{}\": {d}", c.id);
        }
    }
    store.insert_all(cases).map_err(|e| match e {
        StoreError::Invalid { id, diagnostics } => {
            let lines: Vec<String> =
                diagnostics.iter().map(|d| format!("{file}: case \"{id}\": {d}")).collect();
            Failure::bad_input(lines.join("\n"))
        }
        other => failure(other),
    })?;
    Ok(warnings)
}

/// Runs `armada cases`.
pub fn run(args: Args) -> Result<(), Failure> {
    if let Action::Salvage { output } = &args.action {
        // Salvage reads a library that `open` would refuse.
        return write_output(None, &salvage(args.db.as_deref(), output, args.json)?);
    }
    let mut store = open(args.db.as_deref())?;
    let out = match args.action {
        Action::List => {
            let list = store.list().map_err(failure)?;
            if args.json { json_text(&json!(list)) } else { render::summaries(&list) }
        }
        Action::Show { id } => {
            let case = store.get(&id).map_err(failure)?;
            if args.json { json_text(&case.to_json_value()) } else { case.to_toml() }
        }
        Action::Add { file: Some(file), .. } => {
            let case = read_case(&file)?;
            let (id, name) = (case.id.clone(), case.name.clone());
            let warnings = insert(&mut store, &file, vec![case])?;
            if args.json {
                json_text(&json!({ "added": [id] }))
            } else {
                format!("added {id}: {name}\n{warnings}")
            }
        }
        Action::Add { file: None, from_plan, robot, id, name, notes } => {
            // clap requires a FILE or --from-plan, and --robot with --from-plan.
            let (Some(plan), Some(robot)) = (from_plan, robot) else {
                return Err(Failure::bad_input("cases add: give a case FILE, or --from-plan PLAN --robot R"));
            };
            let saving = FromPlan { plan, robot, id, name, notes: notes.unwrap_or_default() };
            add_from_plan(&mut store, saving, args.json)?
        }
        Action::Remove { id } => {
            let case = store.remove(&id).map_err(failure)?;
            if args.json {
                json_text(&json!({ "removed": case.id }))
            } else {
                format!("removed {}: {}\n", case.id, case.name)
            }
        }
        Action::Import { file } => import(&mut store, &file, args.json)?,
        Action::Export { dir } => {
            let list = store.list().map_err(failure)?;
            std::fs::create_dir_all(&dir).map_err(|e| {
                Failure::bad_input(format!("{dir}: cannot make the directory: {}", crate::io::io_reason(&e)))
            })?;
            let mut files = Vec::new();
            for summary in &list {
                let case = store.get(&summary.id).map_err(failure)?;
                let path = Path::new(&dir).join(format!("{}.toml", case.id));
                let path = path.display().to_string();
                write_output(Some(&path), &case.to_toml())?;
                files.push(path);
            }
            if args.json {
                json_text(&json!({ "exported": files }))
            } else {
                format!("exported {} case{} to {dir}\n", list.len(), if list.len() == 1 { "" } else { "s" })
            }
        }
        Action::Query { pairs, kind, top } => {
            let kind = match kind.as_deref() {
                None => None,
                Some(k) => Some(CaseKind::from_name(k).ok_or_else(|| {
                    Failure::bad_input(format!(
                        "--kind: expected task, runtime-bidder or runtime-leader, found {k:?}"
                    ))
                })?),
            };
            let query =
                Query::from_pairs(kind, pairs.iter().map(String::as_str)).map_err(Failure::bad_input)?;
            check_features(&store, &query)?;
            let found = store.retrieve(&query, top);
            if args.json {
                json_text(&json!({ "query": query.describe(), "matches": found }))
            } else {
                format!("query {}\n{}", query.describe(), render::matches(&found))
            }
        }
        Action::Rate { id, verdict } => {
            let verdict = Verdict::from_name(&verdict)
                .ok_or_else(|| Failure::bad_input(format!("expected good or bad, found {verdict:?}")))?;
            let rating = store.rate(&id, verdict, system_now()).map_err(failure)?;
            if args.json {
                json_text(
                    &json!({ "id": id, "good": rating.good, "bad": rating.bad, "rating": rating.value() }),
                )
            } else {
                format!("{id}: rating {rating}\n")
            }
        }
        // Handled above, before the library is opened; never reached.
        Action::Salvage { .. } => {
            return Err(Failure::Internal("cases salvage: the library was opened".into()));
        }
    };
    write_output(None, &out)
}

/// What `cases add --from-plan` was given.
struct FromPlan {
    /// The plan file.
    plan: String,
    robot: String,
    /// The new case's id, if given.
    id: Option<String>,
    /// The new case's name, if given.
    name: Option<String>,
    /// Blank for none.
    notes: String,
}

/// Saves a plan's robot FSA as a new case; its warnings go to stderr, naming the plan file.
#[allow(clippy::print_stderr)] // the case's warnings are reported, not printed as the result
fn add_from_plan(store: &mut SqliteStore, from: FromPlan, json_out: bool) -> Result<String, Failure> {
    let (input, _, doc) = load(&from.plan)?;
    let Document::Plan(plan) = doc else {
        return Err(Failure::bad_input(format!("{}: expected a plan, found a {}", input.name, doc.kind())));
    };
    let errors: Vec<Diagnostic> =
        plan.validate().into_iter().filter(|d| d.severity == Severity::Error).collect();
    if !errors.is_empty() {
        return Err(Failure::bad_input(format!(
            "{}{}: not valid: {}; a case is saved only from a valid plan",
            diagnostic_lines(&input.name, &errors),
            input.name,
            counts(&errors)
        )));
    }
    let id = match from.id {
        Some(id) => {
            check_id(&id).map_err(|e| Failure::bad_input(format!("--id: {e}")))?;
            id
        }
        None => {
            let id = format!("{}-{}", source_case_id(&plan, &from.robot).unwrap_or("plan"), from.robot);
            check_id(&id)
                .map_err(|e| Failure::bad_input(format!("the id made for the case: {e}; give --id ID")))?;
            id
        }
    };
    let name = from.name.unwrap_or_else(|| format!("{}'s FSA from plan \"{}\"", from.robot, plan.name));
    let save = SaveAs { id, name, notes: from.notes, saved_by: "armada cases add".into(), now: system_now() };
    let case = case_from_plan_in(&*store, &plan, &from.robot, &save)
        .map_err(|e| Failure::bad_input(format!("{}: --robot: {e}", input.name)))?;
    let (id, name) = (case.id.clone(), case.name.clone());
    let diagnostics = case.validate();
    let warnings = insert(store, &input.name, vec![case])?;
    for line in warnings.lines() {
        eprintln!("armada: {line}");
    }
    Ok(if json_out {
        json_text(&json!({ "added": [id], "diagnostics": diagnostics }))
    } else {
        format!("added {id}: {name}\n")
    })
}

/// A feature neither armada's vocabulary nor any case knows is probably a typo.
fn check_features(store: &SqliteStore, query: &Query) -> Result<(), Failure> {
    let mut known: Vec<String> = features::known_features().into_iter().map(str::to_string).collect();
    known.extend(store.index().feature_names().map(str::to_string));
    for name in query.features.keys() {
        if !known.contains(name) {
            return Err(Failure::bad_input(format!(
                "unknown feature {name:?}: neither armada's vocabulary nor any case has it{}",
                did_you_mean(name, known.iter().map(String::as_str))
            )));
        }
    }
    Ok(())
}

fn import(store: &mut SqliteStore, file: &str, json_out: bool) -> Result<String, Failure> {
    let lower = file.to_ascii_lowercase();
    let (cases, notes) = if lower.ends_with(".cbl") {
        let input = read_input(file)?;
        let stem = Path::new(file).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let lib = cbl::import(&stem, &input.text, system_now())
            .map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))?;
        (lib.cases, lib.notes)
    } else if lower.ends_with(".toml") || lower.ends_with(".json") {
        (vec![read_case(file)?], Vec::new())
    } else {
        return Err(Failure::bad_input(format!(
            "{file}: expected a case file (.toml or .json) or a MissionLab case library (.cbl)"
        )));
    };
    let rows: Vec<(String, String)> = cases.iter().map(|c| (c.id.clone(), c.name.clone())).collect();
    let warnings = insert(store, file, cases)?;
    if json_out {
        let ids: Vec<&str> = rows.iter().map(|(id, _)| id.as_str()).collect();
        return Ok(json_text(&json!({ "imported": ids, "notes": notes })));
    }
    let mut out =
        format!("imported {} case{} from {file}:\n", rows.len(), if rows.len() == 1 { "" } else { "s" });
    for (id, name) in &rows {
        let _ = writeln!(out, "  {id}: {name}");
    }
    for n in &notes {
        let _ = writeln!(out, "note: {n}");
    }
    out.push_str(&warnings);
    Ok(out)
}
