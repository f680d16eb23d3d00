//! `armada agent --plan PLAN.json --robot ID`: one robot's process: its FSA on
//! armada-runtime, its Contract Net participant on the network, fed by the world (or the
//! robot's own drivers) on its perception key.

use super::net::{NetArgs, load_spec, net_failure};
use super::seconds;
use crate::failure::Failure;
use armada_net::{AgentEnd, AgentOptions, Log, Part, run_agent};

/// Arguments of `armada agent`.
#[derive(clap::Args)]
pub struct Args {
    /// The robot this process is: its id in the plan's team.
    #[arg(long, value_name = "ID")]
    pub robot: String,
    #[command(flatten)]
    pub process: Process,
}

/// What a robot's process (an agent or the leader) is given: `agent` and `lead` share it.
#[derive(clap::Args)]
pub struct Process {
    /// The plan (or the scenario the world runs) whose robot (agent) or leader (lead) to run.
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

/// Runs `armada agent`.
pub fn run(args: Args) -> Result<(), Failure> {
    let p = &args.process;
    let spec = load_spec(&p.plan, p.lesion)?;
    if spec.leader().as_deref() == Some(args.robot.as_str()) {
        return Err(Failure::bad_input(format!(
            "--robot {}: {} is the plan's leader: run it with `armada lead --plan {}`",
            args.robot, args.robot, p.plan
        )));
    }
    robot_process(&spec, p, &args.robot, "agent")
}

/// Runs a robot's process (an agent, or the leader) until the mission is over or it is
/// stopped.
pub fn robot_process(
    spec: &armada_net::MissionSpec,
    process: &Process,
    robot: &str,
    what: &str,
) -> Result<(), Failure> {
    let net = process.net.config(Part::Robot)?;
    let mut opts = AgentOptions::new(robot);
    opts.seed = process.seed;
    opts.deliver_timeout = seconds("deliver-timeout", process.deliver_timeout)?;
    opts.exit_with_stdin = process.net.exit_with_stdin;
    let plan = &process.plan;
    let log = Log::new(format!("armada {what} {robot}"));
    let end = run_agent(spec, &opts, &net, log.clone()).map_err(|e| match e {
        armada_net::NetError::Robot(m) => Failure::bad_input(format!("{plan}: {m}")),
        e => net_failure(e),
    })?;
    match end {
        AgentEnd::Over(summary) => {
            log.info(&format!("the mission is over: {summary}"));
            Ok(())
        }
        AgentEnd::Stopped(why) => {
            log.info(&why);
            Ok(())
        }
        AgentEnd::WorldGone => Err(Failure::Internal(format!(
            "{what} {robot}: the world left the network before the mission was over"
        ))),
    }
}
