//! `armada experiment NAME [--scenario nmc|intercept|track|all] [--runs N] [--fault-rate R ...]
//! [--seed S] [--out DIR] [--json]`: runs one of the paper's experiments (armada-experiment
//! owns them) on every core, with a progress bar on a terminal, writes its table, a CSV of
//! every run and its plots (SVG and PNG) into DIR, prints the table (or, with `--json`, the
//! summary) and says on stderr how long it took.

use crate::failure::Failure;
use crate::io::write_output;
use armada_experiment::output::{Formats, write_report};
use armada_experiment::report::Report;
use armada_experiment::{allocation, goms, runtime_vs_lesioned as rvl};
use std::io::IsTerminal;
use std::path::PathBuf;

/// The experiments, by name.
pub const EXPERIMENTS: [&str; 3] = ["allocation-quality", "goms", "runtime-vs-lesioned"];

/// Arguments of `armada experiment`.
#[derive(clap::Args)]
pub struct Args {
    /// allocation-quality (cnp against optimal), goms (the editor against the wizard) or
    /// runtime-vs-lesioned (runtime CNP against the lesioned baseline).
    #[arg(value_parser = EXPERIMENTS)]
    pub name: String,
    /// runtime-vs-lesioned: the scenario (nmc, intercept, track or all); may be given again.
    #[arg(long, value_name = "NAME")]
    pub scenario: Vec<String>,
    /// Trials per condition (runtime-vs-lesioned, default 250) or random instances per family
    /// and size (allocation-quality, default 50).
    #[arg(long)]
    pub runs: Option<usize>,
    /// runtime-vs-lesioned: fault rates per robot per second (default 0 0.001 0.003).
    #[arg(long = "fault-rate", value_name = "R", num_args = 1..)]
    pub fault_rate: Vec<f64>,
    /// The experiment's seed: every run's seed is derived from it.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where to write the table, the CSV and the plots (default target/experiments/NAME).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: one per core). The figures do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

fn refuse_unless(applies: bool, flag: &str, given: bool, name: &str) -> Result<(), Failure> {
    if given && !applies {
        return Err(Failure::bad_input(format!("{flag}: the {name} experiment does not take it")));
    }
    Ok(())
}

fn progress_bar(total: u64, what: &str) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() || total == 0 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{spinner}} {what} [{{bar:40}}] {{pos}}/{{len}} runs {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Some(bar)
}

/// Runs `armada experiment`.
#[allow(clippy::print_stderr)] // the wall time and the caveats go to stderr, the results to stdout
pub fn run(args: Args) -> Result<(), Failure> {
    let name = args.name.as_str();
    let rvl_only = name == "runtime-vs-lesioned";
    refuse_unless(rvl_only, "--scenario", !args.scenario.is_empty(), name)?;
    refuse_unless(rvl_only, "--fault-rate", !args.fault_rate.is_empty(), name)?;
    refuse_unless(name != "goms", "--runs", args.runs.is_some(), name)?;
    if args.runs == Some(0) {
        return Err(Failure::bad_input("--runs: expected at least 1, found 0"));
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(Failure::bad_input("--threads: expected at least 1, found 0"));
        }
        pool = pool.num_threads(n);
    }
    let pool =
        pool.build().map_err(|e| Failure::Internal(format!("cannot start the worker threads: {e}")))?;
    let threads = pool.current_num_threads();
    let started = std::time::Instant::now();
    let (report, runs): (Report, usize) = match name {
        "runtime-vs-lesioned" => {
            let mut scenarios = Vec::new();
            for s in &args.scenario {
                if s == "all" {
                    scenarios.extend(rvl::SCENARIOS.iter().map(|c| c.name.to_string()));
                } else {
                    rvl::scenario_choice(s).map_err(|e| Failure::bad_input(format!("--scenario: {e}")))?;
                    scenarios.push(s.clone());
                }
            }
            if scenarios.is_empty() {
                scenarios = rvl::SCENARIOS.iter().map(|c| c.name.to_string()).collect();
            }
            // Each once, in the order first given.
            let mut seen = std::collections::BTreeSet::new();
            scenarios.retain(|s| seen.insert(s.clone()));
            let config = rvl::Config {
                scenarios,
                runs: args.runs.unwrap_or(rvl::DEFAULT_RUNS),
                fault_rates: if args.fault_rate.is_empty() {
                    rvl::DEFAULT_FAULT_RATES.to_vec()
                } else {
                    args.fault_rate.clone()
                },
                seed: args.seed,
            };
            let total = config.total_runs();
            let bar = progress_bar(total as u64, name);
            let tick = || {
                if let Some(b) = &bar {
                    b.inc(1);
                }
            };
            let result = pool.install(|| rvl::run(&config, &tick));
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            let (_, report) = result.map_err(|e| match e {
                rvl::ExperimentError::Config(m) => Failure::bad_input(m),
                other => Failure::Internal(other.to_string()),
            })?;
            (report, total)
        }
        "allocation-quality" => {
            let config = allocation::Config {
                instances: args.runs.unwrap_or(allocation::DEFAULT_INSTANCES),
                seed: args.seed,
                ..allocation::Config::default()
            };
            let total = allocation::Family::ALL.len() * config.sizes.len() * config.instances;
            let bar = progress_bar(total as u64, name);
            let tick = || {
                if let Some(b) = &bar {
                    b.inc(1);
                }
            };
            let result = pool.install(|| allocation::run(&config, &tick));
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            let (all, report) = result.map_err(|e| match e {
                allocation::AllocationError::Config(m) => Failure::bad_input(m),
                other => Failure::Internal(other.to_string()),
            })?;
            (report, all.len())
        }
        _ => {
            let (rows, report) = goms::run().map_err(|e| Failure::Internal(e.to_string()))?;
            (report, rows.len())
        }
    };
    let wall = started.elapsed().as_secs_f64();
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("target/experiments").join(name));
    let written =
        write_report(&report, &out, Formats::default()).map_err(|e| Failure::Internal(e.to_string()))?;
    for w in &written.warnings {
        eprintln!("armada: warning: {w}");
    }
    eprintln!(
        "armada: {name}: {runs} runs in {wall:.2} s of wall time on {threads} thread{}; wrote {} files to {}",
        if threads == 1 { "" } else { "s" },
        written.files.len(),
        out.display()
    );
    if args.json {
        let mut json = report.json.clone();
        if let Some(obj) = json.as_object_mut() {
            obj.insert("wall_time_s".into(), serde_json::json!(wall));
            obj.insert("threads".into(), serde_json::json!(threads));
            obj.insert("out".into(), serde_json::json!(out.display().to_string()));
        }
        let text = serde_json::to_string_pretty(&json).map_err(|e| Failure::Internal(e.to_string()))?;
        write_output(None, &(text + "\n"))
    } else {
        write_output(None, &report.to_markdown())
    }
}
