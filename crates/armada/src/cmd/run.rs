//! `armada run PLAN.json|SCENARIO.toml --processes`: the mission on the network, on this
//! machine: it starts the world, the leader and one agent per robot as child processes on
//! loopback (a free port, a fresh mission key unless one is given; TCP, or mutual TLS on
//! `localhost` with `--transport tls`), waits for the mission to
//! end, stops them all, and reports as `armada simulate` does (the same `--json` keys). With
//! every message delivered, the outcome is `simulate`'s on the same plan and seed. A robot
//! process killed from outside is lost and the mission goes on without it (its task is
//! auctioned again); one that fails (bad input, a network error) stops the run.

use super::net::{NetArgs, load_spec, net_failure};
use super::seconds;
use super::simulate::Rehearsal;
use crate::failure::Failure;
use crate::io::write_output;
use armada_net::auth::KEY_ENV;
use armada_net::supervise::{ChildCommand, ProcessRun, RunEnd, free_port, random_key, stop_flag};
use armada_net::{Log, MissionSpec, Part};

/// Arguments of `armada run`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario or plan (pre-mission, hybrid, or assembled runtime) to run.
    pub file: String,
    /// One process per robot, the leader's and the world's (the only way `run` runs).
    #[arg(long)]
    pub processes: bool,
    /// The seed, the lesion, the faults and what is reported, handed to the world (and the
    /// seed and lesion to every robot process).
    #[command(flatten)]
    pub rehearsal: Rehearsal,
    /// Run at most this many simulated seconds per second of wall-clock time.
    #[arg(long, value_name = "X")]
    pub pace: Option<f64>,
    /// Give up (and stop every process) after this many seconds of wall-clock time.
    #[arg(long, value_name = "S", default_value_t = 3600.0)]
    pub timeout: f64,
    /// How the processes talk: tcp, or tls (mutual TLS on localhost, with the certificates the
    /// zenoh_config of the --net file names; an armada built with the tls feature).
    #[arg(long, value_enum, default_value_t = Transport::Tcp)]
    pub transport: Transport,
    #[command(flatten)]
    pub net: NetArgs,
}

/// The transport between the processes of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Transport {
    /// TCP on 127.0.0.1.
    Tcp,
    /// zenoh's TLS on localhost (a certificate's name must match it).
    Tls,
}

impl Transport {
    /// The endpoint of `port` on this machine.
    fn endpoint(self, port: u16) -> String {
        match self {
            Transport::Tcp => format!("tcp/127.0.0.1:{port}"),
            Transport::Tls => format!("tls/localhost:{port}"),
        }
    }
}

/// Runs `armada run`.
pub fn run(args: Args) -> Result<(), Failure> {
    if !args.processes {
        return Err(Failure::bad_input(
            "armada run: expected --processes (the world, the leader and each robot as processes on this machine); `armada simulate FILE` runs them in one process",
        ));
    }
    if !args.net.listen.is_empty() || !args.net.connect.is_empty() {
        return Err(Failure::bad_input(
            "armada run: --listen and --connect are chosen by run (loopback, a free port); start `armada world`, `lead` and `agent` yourself to choose them",
        ));
    }
    let timeout = seconds("timeout", args.timeout)?;
    // Read it as the children will, so that bad input fails here, once.
    let r = &args.rehearsal;
    let spec = load_spec(&args.file, r.lesion)?;
    r.scenario(&args.file)?;
    let net = args.net.config(Part::World)?;
    if args.transport == Transport::Tls {
        if !cfg!(feature = "tls") {
            return Err(Failure::bad_input(
                "armada run --transport tls: this armada was built without TLS; build it with `cargo build --release -p armada --features tls`",
            ));
        }
        if net.zenoh.is_none() {
            return Err(Failure::bad_input(
                "armada run --transport tls: expected --net FILE whose zenoh_config names the certificates (crates/armada-net/README.md, TLS), found no zenoh_config",
            ));
        }
    }
    let stop = stop_flag().map_err(net_failure)?;
    let exe = std::env::current_exe()
        .map_err(|e| Failure::Internal(format!("cannot find the armada binary: {e}")))?;
    let port = free_port().map_err(net_failure)?;
    let mission = match &args.net.mission {
        Some(m) => m.clone(),
        None => format!("run-{}-{port}", std::process::id()),
    };
    let mut env = Vec::new();
    if net.key.is_none() {
        env.push((KEY_ENV.to_string(), random_key().map_err(net_failure)?));
    }
    let world_endpoint = args.transport.endpoint(port);
    let run = ProcessRun {
        exe,
        world: ChildCommand { name: "world".into(), args: world_args(&args, &mission, &world_endpoint) },
        robots: robot_commands(&args, &spec, &mission, &world_endpoint),
        env,
        timeout,
        scratch: std::env::temp_dir().join(format!("armada-run-{}-{port}", std::process::id())),
    };
    let log = Log::new("armada run");
    let running = run.start(&log).map_err(net_failure)?;
    log.info(&format!(
        "started the world and {} robot process(es) on {world_endpoint}, mission {mission}",
        run.robots.len()
    ));
    match running.wait(&stop, &log) {
        RunEnd::Stopped(why) => Err(Failure::Internal(format!("armada run: {why}"))),
        RunEnd::World { status, report } if status.success() => write_output(None, &report),
        RunEnd::World { status, report } => {
            write_output(None, &report)?;
            Err(Failure::Reported(status.code().and_then(|c| u8::try_from(c).ok()).unwrap_or(1)))
        }
    }
}

/// The arguments every child of the run gets after its own: the seed, the mission's name,
/// the lesion and the network flags; each child ends with `run` (its standard input).
fn common_args(args: &Args, mission: &str, own: &[String]) -> Vec<String> {
    let r = &args.rehearsal;
    let mut a = own.to_vec();
    a.extend([
        "--seed".into(),
        r.seed.to_string(),
        "--mission".into(),
        mission.to_string(),
        "--exit-with-stdin".into(),
    ]);
    if r.lesion {
        a.push("--lesion".into());
    }
    a.extend(args.net.child_args());
    a
}

/// `armada world FILE ...`: listening where the robots connect, reporting as asked.
fn world_args(args: &Args, mission: &str, endpoint: &str) -> Vec<String> {
    let r = &args.rehearsal;
    let own = ["world".into(), args.file.clone(), "--listen".into(), endpoint.to_string()];
    let mut a = common_args(args, mission, &own);
    if let Some(u) = r.until {
        a.extend(["--until".into(), u.to_string()]);
    }
    if let Some(p) = args.pace {
        a.extend(["--pace".into(), p.to_string()]);
    }
    if r.json {
        a.push("--json".into());
    }
    if let Some(t) = &r.trace {
        a.extend(["--trace".into(), t.clone()]);
    }
    for f in &r.fault {
        a.extend(["--fault".into(), f.clone()]);
    }
    a
}

/// `armada lead` for the leader and `armada agent` for every other robot, connecting to the
/// world.
fn robot_commands(args: &Args, spec: &MissionSpec, mission: &str, world: &str) -> Vec<ChildCommand> {
    let connect = ["--connect".to_string(), world.to_string(), "--listen".into(), args.transport.endpoint(0)];
    let leader = spec.leader();
    spec.robots()
        .into_iter()
        .map(|robot| {
            let own: Vec<String> = if leader.as_deref() == Some(robot.as_str()) {
                vec!["lead".into(), "--plan".into(), args.file.clone()]
            } else {
                vec!["agent".into(), "--plan".into(), args.file.clone(), "--robot".into(), robot.clone()]
            };
            let mut a = common_args(args, mission, &own);
            a.extend(connect.iter().cloned());
            ChildCommand { name: robot, args: a }
        })
        .collect()
}
