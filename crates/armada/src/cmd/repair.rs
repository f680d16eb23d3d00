//! `armada repair PLAN`: rehearses a plan, lists what went wrong (and what the operator says
//! went wrong), and proposes ranked repairs, each rehearsed again on the same seed; `--apply K`
//! makes repair K and writes the fixed plan.

use super::validate::load;
use crate::failure::Failure;
use crate::io::write_output;
use armada_mission::document::Document;
use armada_mission::plan::Design;
use armada_repair::complaint::Complaint;
use armada_repair::{Options, Report, Summary, check_complaint, diagnose, edits};
use std::fmt::Write as _;

/// Arguments of `armada repair`.
#[derive(clap::Args)]
pub struct Args {
    /// The plan (JSON or TOML, from `armada plan -o`).
    pub plan: String,
    /// The rehearsal's seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// What went wrong, in the operator's words: task:N, robot:ID, zone:X,Y;X,Y;X,Y,
    /// point:ROBOT:X,Y[=X,Y] or behavior:ROBOT:STATE. May be given more than once.
    #[arg(long, value_name = "KIND:...")]
    pub complain: Vec<String>,
    /// A fault to strike in every rehearsal: ROBOT=KIND@SECONDS (as `simulate --fault`).
    #[arg(long, value_name = "ROBOT=KIND@T")]
    pub fault: Vec<String>,
    /// Make repair K (its number in the list) and rehearse the fixed plan.
    #[arg(long, value_name = "K")]
    pub apply: Option<usize>,
    /// Write the fixed plan here (with --apply).
    #[arg(short, long)]
    pub output: Option<String>,
    /// The case library (default: $ARMADA_DB, else the XDG data directory).
    #[arg(long)]
    pub db: Option<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

fn brief(s: &Summary) -> String {
    let problems = match s.problems {
        0 => "no problems".to_string(),
        1 => "1 problem".to_string(),
        n => format!("{n} problems"),
    };
    format!("{} of {} tasks done in {:.1} s, {problems}", s.tasks_done, s.tasks_total, s.time)
}

fn text(name: &str, seed: u64, report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{name}: rehearsed with seed {seed}: {}", brief(&report.before));
    if report.problems.is_empty() {
        let _ = writeln!(out, "nothing to repair");
        return out;
    }
    for (k, p) in report.problems.iter().enumerate() {
        let mut at = Vec::new();
        if let Some(s) = &p.state {
            at.push(format!("state {s}"));
        }
        if let Some(t) = p.time {
            at.push(format!("{t:.1} s"));
        }
        let at = if at.is_empty() { String::new() } else { format!(" [{}]", at.join(", ")) };
        let _ = writeln!(out, "\nproblem {}: {}{at}", k + 1, p.message);
        let mut any = false;
        for r in report.repairs.iter().filter(|r| r.problem == k) {
            any = true;
            let verdict = if r.fixed { "fixes it" } else { "does not fix it" };
            let _ = writeln!(out, "  repair {} ({verdict}): {}", r.number, r.description);
            let _ = writeln!(out, "    why: {}; rehearsed: {}", r.reason, brief(&r.after));
        }
        if !any {
            let _ = writeln!(out, "  no repair found");
        }
    }
    out
}

/// Runs `armada repair`.
pub fn run(args: Args) -> Result<(), Failure> {
    let (input, _, doc) = load(&args.plan)?;
    let Document::Plan(plan) = doc else {
        return Err(Failure::bad_input(format!("{}: expected a plan, found a {}", input.name, doc.kind())));
    };
    if plan.design == Design::Runtime {
        return Err(Failure::bad_input(format!(
            "{}: expected a pre-mission or hybrid plan, found a runtime plan: its tasks are found as it runs, so there is no plan of them to repair (rehearse it with armada simulate)",
            input.name
        )));
    }
    let mut complaints = Vec::new();
    for c in &args.complain {
        let complaint = Complaint::parse(c).map_err(|e| Failure::bad_input(format!("--complain: {e}")))?;
        check_complaint(&plan, &complaint).map_err(|e| Failure::bad_input(format!("--complain {c}: {e}")))?;
        complaints.push(complaint);
    }
    let mut faults = Vec::new();
    for f in &args.fault {
        faults.push(super::simulate::parse_fault(f)?);
    }
    if args.output.is_some() && args.apply.is_none() {
        return Err(Failure::bad_input(
            "-o: the fixed plan is written with --apply K; give the repair to make",
        ));
    }
    let store = super::cases::open(args.db.as_deref())?;
    let opts = Options { seed: args.seed, time_limit: None, faults, complaints };
    let report = diagnose(&plan, Some(&store), &opts)
        .map_err(|e| Failure::bad_input(format!("{}: {e}", input.name)))?;
    let mut printed = if args.json {
        let mut v = serde_json::to_value(&report).map_err(|e| Failure::Internal(e.to_string()))?;
        v["plan"] = serde_json::Value::String(input.name.clone());
        v["seed"] = args.seed.into();
        v
    } else {
        serde_json::Value::Null
    };
    let mut out = if args.json { String::new() } else { text(&input.name, args.seed, &report) };
    if let Some(k) = args.apply {
        let Some(repair) = report.repairs.iter().find(|r| r.number == k) else {
            return Err(Failure::bad_input(match report.repairs.len() {
                0 => format!("--apply: there is no repair to make, found {k}"),
                n => format!("--apply: expected a repair number from 1 to {n}, found {k}"),
            }));
        };
        let fixed = edits::apply(&plan, &repair.edit).map_err(|e| Failure::Internal(e.to_string()))?;
        if let Some(path) = &args.output {
            let text = if path.to_ascii_lowercase().ends_with(".toml") {
                fixed.to_toml()
            } else {
                fixed.to_json() + "\n"
            };
            write_output(Some(path), &text)?;
        }
        if args.json {
            printed["applied"] =
                serde_json::json!({ "number": k, "before": report.before, "after": repair.after });
        } else {
            let _ = writeln!(out, "\napplied repair {k}: {}", repair.description);
            let _ = writeln!(out, "  before: {}", brief(&report.before));
            let _ = writeln!(out, "  after:  {}", brief(&repair.after));
            if let Some(path) = &args.output {
                let _ = writeln!(out, "  the fixed plan is in {path}");
            }
        }
    }
    if args.json {
        out = serde_json::to_string_pretty(&printed).map_err(|e| Failure::Internal(e.to_string()))? + "\n";
    }
    write_output(None, &out)
}
