//! `armada run PLAN.json|SCENARIO.toml --processes`: the mission on the network, on this
//! machine: it starts the world, the leader and one agent per robot as child processes on
//! loopback (a free port, a fresh mission key unless one is given; TCP, or mutual TLS on
//! `localhost` with `--transport tls`), waits for the mission to
//! end, stops them all, and reports as `armada simulate` does (the same `--json` keys). With
//! every message delivered, the outcome is `simulate`'s on the same plan and seed. A robot
//! process killed from outside is lost and the mission goes on without it (its task is
//! auctioned again); one that fails (bad input, a network error) stops the run.

use super::net::{NetArgs, load_spec, net_failure, seconds};
use super::simulate::Rehearsal;
use crate::failure::Failure;
use crate::io::write_output;
use armada_net::auth::KEY_ENV;
use armada_net::supervise::{Children, free_port, raised, random_key, stop_flag};
use armada_net::{Log, Part};
use std::os::unix::process::ExitStatusExt;
use std::time::{Duration, Instant};

/// Arguments of `armada run`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario (or pre-mission plan) to run.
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
    let dir = std::env::temp_dir().join(format!("armada-run-{}-{port}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| {
        Failure::Internal(format!("{}: cannot create: {}", dir.display(), crate::io::io_reason(&e)))
    })?;
    let out_path = dir.join("world.out");
    let out = std::fs::File::create(&out_path).map_err(|e| {
        Failure::Internal(format!("{}: cannot create: {}", out_path.display(), crate::io::io_reason(&e)))
    })?;
    let log = Log::new("armada run");
    let mut children = Children::new(log.clone());
    let common = |extra: &[String]| -> Vec<String> {
        let mut a = extra.to_vec();
        a.extend([
            "--seed".into(),
            r.seed.to_string(),
            "--mission".into(),
            mission.clone(),
            "--exit-with-stdin".into(),
        ]);
        if r.lesion {
            a.push("--lesion".into());
        }
        a.extend(args.net.child_args());
        a
    };
    let world_endpoint = args.transport.endpoint(port);
    let mut world = common(&["world".into(), args.file.clone(), "--listen".into(), world_endpoint.clone()]);
    if let Some(u) = r.until {
        world.extend(["--until".into(), u.to_string()]);
    }
    if let Some(p) = args.pace {
        world.extend(["--pace".into(), p.to_string()]);
    }
    if r.json {
        world.push("--json".into());
    }
    if let Some(t) = &r.trace {
        world.extend(["--trace".into(), t.clone()]);
    }
    for f in &r.fault {
        world.extend(["--fault".into(), f.clone()]);
    }
    children.spawn("world", &exe, &world, &env, Some(out)).map_err(net_failure)?;
    let connect =
        ["--connect".to_string(), world_endpoint.clone(), "--listen".into(), args.transport.endpoint(0)];
    let leader = spec.leader();
    for robot in spec.robots() {
        let mut a = if leader.as_deref() == Some(robot.as_str()) {
            common(&["lead".into(), "--plan".into(), args.file.clone()])
        } else {
            common(&["agent".into(), "--plan".into(), args.file.clone(), "--robot".into(), robot.clone()])
        };
        a.extend(connect.iter().cloned());
        children.spawn(&robot, &exe, &a, &env, None).map_err(net_failure)?;
    }
    log.info(&format!(
        "started the world and {} robot process(es) on {world_endpoint}, mission {mission}",
        spec.robots().len()
    ));
    let start = Instant::now();
    let mut failed = None;
    let world_status = loop {
        for (name, status) in children.ended() {
            if name == "world" || status.success() || failed.is_some() {
                continue;
            }
            match status.signal() {
                // Killed from outside (a crash, kill -9): the robot is lost, and the world and
                // the leader go on without it, as they would in the field.
                Some(signal) => log.warn(&format!(
                    "{name}'s process was killed (signal {signal}): the mission goes on without it"
                )),
                None => {
                    failed = Some(format!("{name}'s process ended with {status} (its lines above say why)"))
                }
            }
        }
        if let Some(s) = children.has_ended("world") {
            break Some(s);
        }
        if failed.is_some() {
            break None;
        }
        if raised(&stop) {
            failed = Some("stopped by a signal".into());
            break None;
        }
        if start.elapsed() >= timeout {
            failed =
                Some(format!("the mission did not end within {:.0} s (--timeout)", timeout.as_secs_f64()));
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    children.stop_all(Duration::from_secs(3));
    drop(children);
    let text = std::fs::read_to_string(&out_path).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);
    if let Some(why) = failed {
        return Err(Failure::Internal(format!("armada run: {why}")));
    }
    match world_status {
        Some(s) if s.success() => write_output(None, &text),
        Some(s) => {
            write_output(None, &text)?;
            Err(Failure::Reported(s.code().and_then(|c| u8::try_from(c).ok()).unwrap_or(1)))
        }
        None => Err(Failure::Internal("armada run: the world did not end".into())),
    }
}
