//! `armada lead --plan PLAN.json`: the leader's process: the robot whose FSA injects tasks,
//! with the initiators of its auctions, on the network. It watches its contractors: one that
//! leaves the network (or falls silent past its progress deadline) has its task auctioned
//! again.

use super::net::load_spec;
use crate::failure::Failure;

/// Arguments of `armada lead`: a robot's process, the leader's.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub process: super::agent::Process,
}

/// Runs `armada lead`.
pub fn run(args: Args) -> Result<(), Failure> {
    let p = &args.process;
    let spec = load_spec(&p.plan, p.lesion)?;
    let Some(leader) = spec.leader() else {
        return Err(Failure::bad_input(format!(
            "{}: expected a plan with a leader (a robot whose FSA injects tasks, CNP_InjectTask), found none: run each robot with `armada agent`",
            p.plan
        )));
    };
    super::agent::robot_process(&spec, p, &leader, "lead")
}
