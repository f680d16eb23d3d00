//! `armada validate FILE`: reads any armada document, says what it is, summarises it and
//! reports every problem in it. A scenario is checked as `simulate` checks it, by the same
//! code (the files it names read, its parts fitted together).

use crate::failure::Failure;
use crate::io::{read_input, write_output};
use armada_mission::document::{self, Document, Format};
use armada_mission::validate::{Diagnostic, Severity, has_errors};
use armada_mission::value::fmt_number;
use serde_json::json;

/// Arguments of `armada validate`.
#[derive(clap::Args)]
pub struct Args {
    /// The file: a request (.feature.data or .toml), a team (.toml), a mission (.toml, .json
    /// or MissionLab .cdl), a plan, a scenario (.toml, `kind = "scenario"`); `-` reads stdin.
    pub file: String,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Reads a document, naming the file in any error.
pub fn load(path: &str) -> Result<(crate::io::Input, Format, Document), Failure> {
    let input = read_input(path)?;
    let format = document::detect_format(&input.path, &input.text);
    let doc = document::parse(format, &mission_name(&input.path), &input.text)
        .map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))?;
    Ok((input, format, doc))
}

/// The name of a mission read from a file without one (a CDL file): the file's stem.
pub fn mission_name(path: &str) -> String {
    let file =
        std::path::Path::new(path).file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
    let stem = file.strip_suffix(".cdl").or_else(|| file.strip_suffix(".CDL")).unwrap_or(&file);
    if stem.is_empty() { "imported".to_string() } else { stem.to_string() }
}

/// "2 errors, 1 warning".
pub fn counts(diagnostics: &[Diagnostic]) -> String {
    let errors = diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
    let warnings = diagnostics.len() - errors;
    let n = |k: usize, one: &str| format!("{k} {one}{}", if k == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, w) => n(w, "warning"),
        (e, 0) => n(e, "error"),
        (e, w) => format!("{}, {}", n(e, "error"), n(w, "warning")),
    }
}

/// The diagnostics as lines naming the file.
pub fn diagnostic_lines(name: &str, diagnostics: &[Diagnostic]) -> String {
    diagnostics.iter().map(|d| format!("{name}: {d}\n")).collect()
}

/// Whether a document is a scenario (a TOML file whose `kind` says so).
fn is_scenario(format: Format, text: &str) -> bool {
    format == Format::Toml && document::declared_kind(format, text).as_deref() == Some("scenario")
}

/// `validate` of a scenario: what `simulate` refuses, refused here with the same message.
fn validate_scenario(input: &crate::io::Input, json: bool) -> Result<(), Failure> {
    let scenario = super::simulate::load_input(input, None)?;
    scenario.check().map_err(|e| Failure::bad_input(format!("{}: {e}", input.name)))?;
    if json {
        let out = json!({
            "file": input.name,
            "kind": "scenario",
            "format": Format::Toml.describe(),
            "valid": true,
            "diagnostics": [],
        });
        return write_output(None, &format!("{out:#}\n"));
    }
    let plural = |n: usize, one: &str| format!("{n} {one}{}", if n == 1 { "" } else { "s" });
    write_output(
        None,
        &format!(
            "{name}: a scenario ({format}): {title}\n  map: {w} x {h} m\n  {robots}, {tasks}, {vessels}, {mines}\n  time limit {limit} s, step {dt} s\n{name}: valid\n",
            name = input.name,
            format = Format::Toml.describe(),
            title = scenario.name,
            w = fmt_number(scenario.map.width),
            h = fmt_number(scenario.map.height),
            robots = plural(scenario.team.robots.len(), "robot"),
            tasks = plural(scenario.tasks.len(), "task"),
            vessels = plural(scenario.vessels.len(), "vessel"),
            mines = plural(scenario.mines.len(), "mine"),
            limit = fmt_number(scenario.time_limit),
            dt = fmt_number(scenario.dt),
        ),
    )
}

/// Runs `armada validate`.
pub fn run(args: Args) -> Result<(), Failure> {
    let input = read_input(&args.file)?;
    let format = document::detect_format(&input.path, &input.text);
    if is_scenario(format, &input.text) {
        return validate_scenario(&input, args.json);
    }
    let doc = document::parse(format, &mission_name(&input.path), &input.text)
        .map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))?;
    // What planning checks, for a request: `validate` passes only what `plan` takes.
    let diagnostics = armada_planner::check_document(&doc);
    let errors = has_errors(&diagnostics);
    if args.json {
        let out = json!({
            "file": input.name,
            "kind": doc.kind(),
            "format": format.describe(),
            "valid": !errors,
            "diagnostics": diagnostics,
        });
        write_output(None, &format!("{out:#}\n"))?;
        return if errors { Err(Failure::Reported(2)) } else { Ok(()) };
    }
    let mut out = format!("{}: {}", input.name, document::summary(&doc, format));
    if errors {
        write_output(None, &out)?;
        return Err(Failure::BadInput(format!(
            "{}{}: not valid: {}",
            diagnostic_lines(&input.name, &diagnostics),
            input.name,
            counts(&diagnostics)
        )));
    }
    if diagnostics.is_empty() {
        out.push_str(&format!("{}: valid\n", input.name));
    } else {
        out.push_str(&diagnostic_lines(&input.name, &diagnostics));
        out.push_str(&format!("{}: valid, with {}\n", input.name, counts(&diagnostics)));
    }
    write_output(None, &out)
}
