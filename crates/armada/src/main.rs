//! The `armada` command line: a thin layer over the library crates. It parses arguments, reads
//! and writes files, prints, and maps errors to exit statuses (0 success, 2 bad input, 3 a plan
//! that cannot be made). Everything else happens in the libraries.

mod cmd;
mod failure;
mod io;

use clap::{Parser, Subcommand};
use failure::Failure;
use std::process::ExitCode;

/// armada: mission specification and task allocation for heterogeneous robot teams.
#[derive(Parser)]
#[command(name = "armada", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a request, team or mission file; say which it is and summarise it.
    Validate(cmd::validate::Args),
    /// Convert a document to another format (dot, scxml, toml, json, feature-data).
    Export(cmd::export::Args),
    /// Import a MissionLab CDL mission as an armada mission.
    Import(cmd::import::Args),
    /// List the behaviours and triggers missions are built from.
    Primitives(cmd::primitives::Args),
    /// Plan a mission before it starts: allocate the request's tasks by Contract Net and build
    /// each robot's FSA from the case library (the pre-mission design).
    Plan(cmd::plan::Args),
    /// Assemble a mission whose tasks are allocated while it runs: a leader that auctions
    /// tasks and bidders that win and do them (the runtime design).
    Assemble(cmd::assemble::Args),
    /// Rehearse a plan (pre-mission, hybrid, or assembled runtime) or a scenario in the
    /// simulator and report how it went.
    Simulate(cmd::simulate::Args),
    /// Rehearse a plan, find what went wrong, and propose repairs, each rehearsed again.
    Repair(cmd::repair::Args),
    /// Allocate tasks to robots from a bid matrix (CSV: a row per task in auction order, a
    /// column per robot, 0 a refusal).
    Allocate(cmd::allocate::Args),
    /// The CBR case library: list, show, add, remove, import, export, query and rate cases.
    Cases(cmd::cases::Args),
    /// Run one of the paper's experiments (allocation-quality, goms, runtime-vs-lesioned) and
    /// write its table, runs and plots.
    Experiment(cmd::experiment::Args),
    /// Serve the map-based mission wizard and its JSON API in the browser: open the address it
    /// prints.
    Serve(cmd::serve::Args),
    /// Run the simulator as the robots' world on the network (zenoh): it publishes their
    /// perception, applies their commands and keeps the clock.
    World(cmd::world::Args),
    /// Run one robot's process on the network: its FSA and its Contract Net participant.
    Agent(cmd::agent::Args),
    /// Run the leader's process on the network: its FSA and the initiators of its auctions.
    Lead(cmd::lead::Args),
    /// Run a mission as processes on this machine (--processes): the world, the leader and an
    /// agent per robot, then report as simulate does.
    Run(cmd::run::Args),
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Validate(args) => cmd::validate::run(args),
        Command::Export(args) => cmd::export::run(args),
        Command::Import(args) => cmd::import::run(args),
        Command::Primitives(args) => cmd::primitives::run(args),
        Command::Plan(args) => cmd::plan::run(args),
        Command::Assemble(args) => cmd::assemble::run(args),
        Command::Simulate(args) => cmd::simulate::run(args),
        Command::Repair(args) => cmd::repair::run(args),
        Command::Allocate(args) => cmd::allocate::run(args),
        Command::Cases(args) => cmd::cases::run(args),
        Command::Experiment(args) => cmd::experiment::run(args),
        Command::Serve(args) => cmd::serve::run(args),
        Command::World(args) => cmd::world::run(args),
        Command::Agent(args) => cmd::agent::run(args),
        Command::Lead(args) => cmd::lead::run(args),
        Command::Run(args) => cmd::run::run(args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => f.report(),
    }
}
