//! `armada lead --plan PLAN.json`: the leader's process: the robot whose FSA injects tasks,
//! with the initiators of its auctions, on the network. It watches its contractors: one that
//! leaves the network (or falls silent past its progress deadline) has its task auctioned
//! again.

use super::net::{NetArgs, load_spec};
use crate::failure::Failure;

/// Arguments of `armada lead`.
#[derive(clap::Args)]
pub struct Args {
    /// The plan (or the scenario the world runs) whose leader to run.
    #[arg(long, value_name = "FILE")]
    pub plan: String,
    /// The run's seed (the world's).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The lesioned baseline (as the world runs it).
    #[arg(long)]
    pub lesion: bool,
    /// How long a tick waits for a message the world says was delivered, seconds.
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub deliver_timeout: f64,
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `armada lead`.
pub fn run(args: Args) -> Result<(), Failure> {
    let spec = load_spec(&args.plan, args.lesion)?;
    let Some(leader) = spec.leader() else {
        return Err(Failure::bad_input(format!(
            "{}: expected a plan with a leader (a robot whose FSA injects tasks, CNP_InjectTask), found none: run each robot with `armada agent`",
            args.plan
        )));
    };
    super::agent::robot_process(
        &spec,
        &args.plan,
        &leader,
        args.seed,
        args.deliver_timeout,
        &args.net,
        "lead",
    )
}
