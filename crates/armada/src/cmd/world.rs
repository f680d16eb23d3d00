//! `armada world SCENARIO.toml | PLAN.json`: the simulator as the robots' environment on the
//! network. It publishes each robot's perception, applies the commands it receives, keeps
//! the clock (a lockstep: each step waits for every live robot), and records the trace and
//! the metrics, reported as `armada simulate` reports them.

use super::net::{NetArgs, net_failure};
use super::seconds;
use super::simulate::Rehearsal;
use crate::failure::Failure;
use armada_net::{Log, Part, WorldOptions, run_world};

/// Arguments of `armada world`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario (or pre-mission plan) whose world to run.
    pub file: String,
    /// The seed, the lesion (every robot process must be given the same), the faults, what
    /// is reported.
    #[command(flatten)]
    pub rehearsal: Rehearsal,
    /// Run at most this many simulated seconds per second of wall-clock time (default: as
    /// fast as the robots answer).
    #[arg(long, value_name = "X")]
    pub pace: Option<f64>,
    /// How long a step waits for a robot's answer, seconds (then it stands still that step).
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub step_timeout: f64,
    /// How long to wait for every robot's process before starting without the missing ones.
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    pub start_timeout: f64,
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `armada world`.
pub fn run(args: Args) -> Result<(), Failure> {
    let r = &args.rehearsal;
    if let Some(p) = args.pace {
        seconds("pace", p)?;
    }
    let scenario = r.scenario(&args.file)?;
    let name = scenario.name.clone();
    let net = args.net.config(Part::World)?;
    let opts = WorldOptions {
        seed: r.seed,
        poses: r.trace.is_some(),
        step_timeout: seconds("step-timeout", args.step_timeout)?,
        start_timeout: seconds("start-timeout", args.start_timeout)?,
        pace: args.pace,
        exit_with_stdin: args.net.exit_with_stdin,
    };
    let end = run_world(scenario, &opts, &net, Log::new("armada world")).map_err(net_failure)?;
    r.write(&name, &end.metrics, &end.trace)?;
    match end.stopped {
        Some(why) => Err(Failure::Internal(format!("the world was {why} before the mission's end"))),
        None => Ok(()),
    }
}
