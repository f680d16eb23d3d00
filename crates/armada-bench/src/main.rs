//! armada-bench: the benchmark report. One run measures every performance figure the earlier
//! issues named, each next to its peer or floor measured in the same run, and prints a table
//! (or, with `--json`, one object): `cnp` against its floor and against kefli's CBAA,
//! `optimal` against scipy, case retrieval against a linear scan, the simulator's
//! robot-steps per second, a networked auction round against zenoh's own round trip.
//! BENCHMARKS.md holds the latest figures.
//!
//! It reads the wall clock (that is its job) and nothing it measures does.

#![allow(clippy::print_stdout, clippy::print_stderr)] // a report prints its figures
#![allow(missing_docs)] // a binary no one links against: its docs say only what a reader could not guess

mod alloc;
mod net;
mod plot;
mod report;
mod retrieval;
mod sim;
mod timing;

use clap::{Parser, ValueEnum};
use report::{Machine, Report};
use std::path::PathBuf;
use std::time::Instant;

/// The benchmark report: armada's figures against their peers, measured side by side.
#[derive(Parser)]
#[command(name = "armada-bench")]
struct Args {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Print Markdown tables instead (for BENCHMARKS.md).
    #[arg(long, conflicts_with = "json")]
    markdown: bool,
    /// Smaller sizes and one repetition: under a minute.
    #[arg(long)]
    quick: bool,
    /// Measure only these sections (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    only: Vec<Section>,
    /// Internal: run as one of the network section's child processes (bidder or echo).
    #[arg(long, num_args = 2..=3, hide = true, value_names = ["ROLE", "PORT", "ID"])]
    child: Option<Vec<String>>,
    /// Write a growth plot (SVG) per measured quantity into this directory.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Section {
    /// cnp against its floor and kefli's CBAA; optimal against scipy.
    Allocation,
    /// The decision tree against a linear scan.
    Retrieval,
    /// Simulator robot-steps per second.
    Simulator,
    /// An auction round over zenoh against zenoh's own round trip and fan-out.
    Network,
}

fn main() {
    let args = Args::parse();
    if let Some(child) = &args.child {
        if let Err(e) = net::child(child) {
            eprintln!("armada-bench child: error: {e:#}");
            std::process::exit(1);
        }
        return;
    }
    if let Err(e) = run(&args) {
        eprintln!("armada-bench: error: {e:#}");
        std::process::exit(1);
    }
}

fn run(args: &Args) -> anyhow::Result<()> {
    let wants = |s: Section| args.only.is_empty() || args.only.contains(&s);
    let machine = Machine::this();
    let start = Instant::now();
    let mut figures = Vec::new();
    let progress = |what: &str| eprintln!("measuring {what} ...");
    if wants(Section::Allocation) {
        progress("allocation");
        figures.extend(alloc::run(&alloc::Plan::new(args.quick)));
    }
    if wants(Section::Retrieval) {
        progress("case retrieval");
        figures.extend(retrieval::run(&retrieval::Plan::new(args.quick))?);
    }
    if wants(Section::Simulator) {
        progress("the simulator");
        figures.extend(sim::run(&sim::Plan::new(args.quick))?);
    }
    if wants(Section::Network) {
        progress("the network (a process per bidder)");
        figures.extend(net::run(&net::Plan::new(args.quick))?);
    }
    let report = Report { machine, quick: args.quick, figures, seconds: start.elapsed().as_secs_f64() };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else if args.markdown {
        print!("{}", report.markdown());
    } else {
        print!("{}", report.table());
    }
    if let Some(dir) = &args.plots {
        for path in plot::write(&report.figures, dir)? {
            eprintln!("wrote {path}");
        }
    }
    Ok(())
}
