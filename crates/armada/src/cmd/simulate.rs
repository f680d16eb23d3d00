//! `armada simulate PLAN.json | SCENARIO.toml`: rehearses a plan (a pre-mission or hybrid plan
//! in the world its tasks imply, an assembled runtime plan in its mission type's world) or a
//! scenario in the simulator and reports how it went.

use crate::failure::Failure;
use crate::io::{Input, io_reason, read_input, write_output};
use armada_mission::columns;
use armada_mission::document::{self, Document, Format};
use armada_mission::validate::has_errors;
use armada_sim::Metrics;
use armada_sim::rehearsal::{RehearsalError, scenario_for_plan};
use armada_sim::scenario::ScenarioFile;
use armada_sim::world::{Status, TaskStatus, TraceRecord, World};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::Path;

/// Arguments of `armada simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// The plan (JSON or TOML, from `armada plan -o`) or scenario (`kind = "scenario"`) to
    /// rehearse.
    pub file: String,
    #[command(flatten)]
    pub rehearsal: Rehearsal,
}

/// How a mission is rehearsed, and what is reported: the arguments `simulate`, `world` and
/// `run` share (`world` and `run` hand the seed and the lesion to every robot process too).
#[derive(clap::Args)]
pub struct Rehearsal {
    /// The seed of the run's randomness (message loss, random faults, wander).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop at this simulated time (seconds), if before the scenario's time limit.
    #[arg(long)]
    pub until: Option<f64>,
    /// Print the metrics as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write a JSON Lines trace: every robot's pose and state at every step, and every event.
    #[arg(long)]
    pub trace: Option<String>,
    /// The lesioned baseline: a runtime design's Contract Net without reneging or
    /// reallocation (a task stays with the robot that won it).
    #[arg(long)]
    pub lesion: bool,
    /// A fault to strike: ROBOT=KIND@SECONDS, KIND drive, radio, fuel_leak, sensor:NAME or killed
    /// (uuv1=drive@30). May be given more than once.
    #[arg(long, value_name = "ROBOT=KIND@T")]
    pub fault: Vec<String>,
}

impl Rehearsal {
    /// The world to rehearse `file` in: the plan's or scenario's, with the lesion and the
    /// faults asked for, checked, and its time limit cut to `--until`.
    pub fn scenario(&self, file: &str) -> Result<armada_sim::Scenario, Failure> {
        if let Some(u) = self.until {
            super::seconds("until", u)?;
        }
        let mut scenario = load(file, self.until)?;
        scenario.lesion |= self.lesion;
        for f in &self.fault {
            scenario.faults.push(parse_fault(f)?);
        }
        scenario.check().map_err(|e| Failure::bad_input(format!("{file}: {e}")))?;
        if let Some(u) = self.until {
            scenario.time_limit = scenario.time_limit.min(u);
        }
        Ok(scenario)
    }

    /// Writes the trace if one was asked for, then the metrics: as JSON, or the report.
    pub fn write(&self, name: &str, metrics: &Metrics, trace: &[TraceRecord]) -> Result<(), Failure> {
        if let Some(path) = &self.trace {
            let mut text = String::new();
            for r in trace {
                let line = serde_json::to_string(r).map_err(|e| Failure::Internal(e.to_string()))?;
                text.push_str(&line);
                text.push('\n');
            }
            write_output(Some(path), &text)?;
        }
        if self.json {
            let text = serde_json::to_string_pretty(metrics).map_err(|e| Failure::Internal(e.to_string()))?;
            write_output(None, &(text + "\n"))
        } else {
            write_output(None, &report(name, self.seed, metrics))
        }
    }
}

/// `ROBOT=KIND@T` as a scheduled fault.
pub(crate) fn parse_fault(arg: &str) -> Result<armada_sim::scenario::FaultSpec, Failure> {
    let bad = || {
        Failure::bad_input(format!(
            "--fault: expected ROBOT=KIND@SECONDS (such as uuv1=drive@30), found \"{arg}\""
        ))
    };
    let (robot, rest) = arg.split_once('=').ok_or_else(bad)?;
    let (kind, at) = rest.rsplit_once('@').ok_or_else(bad)?;
    let at: f64 = at.trim().parse().map_err(|_| bad())?;
    if robot.trim().is_empty() || !(at >= 0.0 && at.is_finite()) {
        return Err(bad());
    }
    armada_sim::fault::parse_fault(kind.trim())
        .map_err(|e| Failure::bad_input(format!("--fault {arg}: {e}")))?;
    Ok(armada_sim::scenario::FaultSpec { robot: robot.trim().to_string(), at, kind: kind.trim().to_string() })
}

/// Reads what to rehearse: a plan (its own world is built from its tasks), or a scenario
/// and the files it names (relative to its own directory).
pub fn load(path: &str, until: Option<f64>) -> Result<armada_sim::Scenario, Failure> {
    load_input(&read_input(path)?, until)
}

/// Whether a document of this format is a plan (its `kind` says so).
pub(crate) fn is_plan(format: Format, text: &str) -> bool {
    document::declared_kind(format, text).as_deref() == Some("plan")
}

/// [`load`] of a document already read.
pub(crate) fn load_input(input: &Input, until: Option<f64>) -> Result<armada_sim::Scenario, Failure> {
    let format = document::detect_format(&input.path, &input.text);
    if is_plan(format, &input.text) {
        let doc = document::parse(format, "plan", &input.text)
            .map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))?;
        let Document::Plan(plan) = doc else {
            return Err(Failure::bad_input(format!(
                "{}: expected a plan, found a {}",
                input.name,
                doc.kind()
            )));
        };
        let problems = plan.validate();
        if has_errors(&problems) {
            return Err(Failure::BadInput(format!(
                "{}{}: not rehearsed: {}",
                super::validate::diagnostic_lines(&input.name, &problems),
                input.name,
                super::validate::counts(&problems)
            )));
        }
        return scenario_for_plan(&plan, until).map_err(|e| match e {
            RehearsalError::UnknownMissionType { .. } => {
                Failure::bad_input(format!("{}: mission_type: {e}", input.name))
            }
            e => Failure::bad_input(format!("{}: {e}", input.name)),
        });
    }
    let file =
        ScenarioFile::parse(&input.text).map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))?;
    let dir = Path::new(&input.path).parent().map(Path::to_path_buf).unwrap_or_default();
    file.resolve(&input.name, &mut |p| {
        let full = dir.join(p);
        let shown = full.display().to_string();
        std::fs::read(&full).map(|t| (shown, t)).map_err(|e| io_reason(&e))
    })
    .map_err(Failure::bad_input)
}

pub(crate) fn report(name: &str, seed: u64, m: &Metrics) -> String {
    let mut out = String::new();
    let verdict = if m.success { "success" } else { "failure" };
    let _ = writeln!(out, "{name}: {verdict} after {:.1} s (seed {seed})", m.time);
    let _ = writeln!(out, "  tasks: {} of {} done, {} failed", m.tasks_done, m.tasks_total, m.tasks_failed);
    let _ = writeln!(
        out,
        "  robots lost: {}; messages: {} sent, {} lost; reallocations: {}",
        m.robots_lost, m.messages_sent, m.messages_lost, m.reallocations
    );
    if !m.tasks.is_empty() {
        let w = columns::width(m.tasks.iter().map(|t| t.id.len()), 4);
        let _ = writeln!(out, "\n  {:w$}  outcome", "task");
        for t in &m.tasks {
            let outcome = match &t.status {
                TaskStatus::Done { at, robot } => format!("done at {at:.1} s by {robot}"),
                TaskStatus::Failed { reason } => format!("failed: {reason}"),
                TaskStatus::Open => "open".to_string(),
            };
            let _ = writeln!(out, "  {:w$}  {outcome}", t.id);
        }
    }
    if !m.auctions.is_empty() {
        let _ = writeln!(out, "\n  auction  task           outcome");
        for a in &m.auctions {
            let outcome =
                if a.done { format!("done by {}", a.detail) } else { format!("failed: {}", a.detail) };
            let turns = match (a.contractors.len() > 1, a.reallocated.is_empty()) {
                (true, true) => format!(" (held by {})", a.contractors.join(", then ")),
                (true, false) => format!(
                    " (held by {}; auctioned again as {})",
                    a.contractors.join(", then "),
                    a.reallocated.join("; then as ")
                ),
                (false, false) => format!(" (auctioned again as {})", a.reallocated.join("; then as ")),
                (false, true) => String::new(),
            };
            let at = a.at.map(|p| format!(" at ({:.0}, {:.0})", p[0], p[1])).unwrap_or_default();
            let _ = writeln!(
                out,
                "  {:>7}  {:13}  {outcome}{turns}; injected at {:.1} s{at}",
                a.task, a.name, a.injected
            );
        }
    }
    let w = columns::width(m.robots.iter().map(|r| r.id.len()), 5);
    let _ =
        writeln!(out, "\n  {:w$}  {:>9}  {:>9}  {:>9}  end", "robot", "distance", "fuel used", "fuel left");
    for r in &m.robots {
        let end = match &r.status {
            Status::Active => "running".to_string(),
            Status::Finished => "finished".to_string(),
            Status::Lost { reason } => format!("lost: {reason}"),
        };
        let state = if r.state.is_empty() { String::new() } else { format!(" in {}", r.state.join(" > ")) };
        let _ = writeln!(
            out,
            "  {:w$}  {:>9.1}  {:>8.1}%  {:>8.1}%  {end}{state}",
            r.id,
            r.distance,
            r.fuel_used * 100.0,
            r.fuel_left * 100.0
        );
    }
    out
}

/// Runs `armada simulate`.
pub fn run(args: Args) -> Result<(), Failure> {
    let r = &args.rehearsal;
    let scenario = r.scenario(&args.file)?;
    let name = scenario.name.clone();
    let mut world =
        World::new(scenario, r.seed).map_err(|e| Failure::bad_input(format!("{}: {e}", args.file)))?;
    let steps = (world.scenario.time_limit / world.scenario.dt).ceil() as u64;
    let bar = if std::io::stderr().is_terminal() && steps > 20_000 {
        let bar = indicatif::ProgressBar::new(steps);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} simulating [{bar:40}] {pos}/{len} steps {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(bar)
    } else {
        None
    };
    let mut trace: Vec<TraceRecord> = Vec::new();
    let keep_trace = r.trace.is_some();
    while !world.is_over() {
        let mut step = Vec::new();
        world.step(&mut step, keep_trace);
        if keep_trace {
            trace.extend(step);
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let metrics = world.finish();
    r.write(&name, &metrics, &trace)
}
