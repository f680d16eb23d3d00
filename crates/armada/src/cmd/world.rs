//! `armada world SCENARIO.toml | PLAN.json`: the simulator as the robots' environment on the
//! network. It publishes each robot's perception, applies the commands it receives, keeps
//! the clock (a lockstep: each step waits for every live robot), and records the trace and
//! the metrics, reported as `armada simulate` reports them.

use super::net::{NetArgs, net_failure, seconds};
use crate::failure::Failure;
use crate::io::write_output;
use armada_net::{Log, Part, WorldOptions, run_world};

/// Arguments of `armada world`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario (or pre-mission plan) whose world to run.
    pub file: String,
    /// The seed of the run's randomness (every robot process must be given the same).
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
    /// The lesioned baseline (every robot process must be given it too).
    #[arg(long)]
    pub lesion: bool,
    /// A fault to strike: ROBOT=KIND@SECONDS (uuv1=drive@30). May be given more than once.
    #[arg(long, value_name = "ROBOT=KIND@T")]
    pub fault: Vec<String>,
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
    if let Some(u) = args.until {
        seconds("until", u)?;
    }
    if let Some(p) = args.pace {
        seconds("pace", p)?;
    }
    let mut scenario = super::simulate::load(&args.file, args.until)?;
    scenario.lesion |= args.lesion;
    for f in &args.fault {
        scenario.faults.push(super::simulate::parse_fault(f)?);
    }
    scenario.check().map_err(|e| Failure::bad_input(format!("{}: {e}", args.file)))?;
    if let Some(u) = args.until {
        scenario.time_limit = scenario.time_limit.min(u);
    }
    let name = scenario.name.clone();
    let net = args.net.config(Part::World)?;
    let opts = WorldOptions {
        seed: args.seed,
        poses: args.trace.is_some(),
        step_timeout: seconds("step-timeout", args.step_timeout)?,
        start_timeout: seconds("start-timeout", args.start_timeout)?,
        pace: args.pace,
        exit_with_stdin: args.net.exit_with_stdin,
    };
    let end = run_world(scenario, &opts, &net, Log::new("armada world")).map_err(net_failure)?;
    if let Some(path) = &args.trace {
        let mut text = String::new();
        for r in &end.trace {
            let line = serde_json::to_string(r).map_err(|e| Failure::Internal(e.to_string()))?;
            text.push_str(&line);
            text.push('\n');
        }
        write_output(Some(path), &text)?;
    }
    if args.json {
        let text =
            serde_json::to_string_pretty(&end.metrics).map_err(|e| Failure::Internal(e.to_string()))?;
        write_output(None, &(text + "\n"))?;
    } else {
        write_output(None, &super::simulate::report(&name, args.seed, &end.metrics))?;
    }
    match end.stopped {
        Some(why) => Err(Failure::Internal(format!("the world was {why} before the mission's end"))),
        None => Ok(()),
    }
}
