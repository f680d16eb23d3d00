//! The processes `armada run --processes` starts (the world, the leader, one agent per robot)
//! and how they are stopped: each child's standard input is a pipe whose other end the parent
//! holds, and a child stops when it ends. So closing the pipes stops them cleanly, and if the
//! parent itself is killed they stop all the same: no orphans. A child still running after
//! the grace is killed; every child is waited for.
//!
//! [`ProcessRun`] is `armada run`'s supervisor: it starts a mission's processes and watches
//! them until the world ends. A robot process killed from outside is lost and the mission goes
//! on without it (as it would in the field: its task is auctioned again); one that fails (bad
//! input, a network error) stops the run, as do a signal and the timeout.

use crate::error::NetError;
use crate::log::Log;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

struct Proc {
    name: String,
    child: Child,
    stdin: Option<ChildStdin>,
    status: Option<ExitStatus>,
}

/// A set of child processes, stopped and reaped when dropped.
pub struct Children {
    list: Vec<Proc>,
    log: Log,
}

impl Children {
    /// No children yet.
    pub fn new(log: Log) -> Children {
        Children { list: Vec::new(), log }
    }

    /// Starts `exe args` as child `name`, with `env` added; its standard error is this
    /// process's, its standard output goes to `stdout` (else it is discarded).
    pub fn spawn(
        &mut self,
        name: &str,
        exe: &Path,
        args: &[String],
        env: &[(String, String)],
        stdout: Option<std::fs::File>,
    ) -> Result<(), NetError> {
        let mut child = Command::new(exe)
            .args(args)
            .envs(env.iter().map(|(k, v)| (k.as_str(), v.as_str())))
            .stdin(Stdio::piped())
            .stdout(stdout.map_or_else(Stdio::null, Stdio::from))
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| NetError::Internal(format!("cannot start {name} ({}): {e}", exe.display())))?;
        let stdin = child.stdin.take();
        self.list.push(Proc { name: name.to_string(), child, stdin, status: None });
        Ok(())
    }

    /// The children that have ended since the last call, with their status.
    pub fn ended(&mut self) -> Vec<(String, ExitStatus)> {
        let mut out = Vec::new();
        for p in &mut self.list {
            if p.status.is_none() {
                if let Ok(Some(s)) = p.child.try_wait() {
                    p.status = Some(s);
                    out.push((p.name.clone(), s));
                }
            }
        }
        out
    }

    /// Whether child `name` has ended.
    pub fn has_ended(&self, name: &str) -> Option<ExitStatus> {
        self.list.iter().find(|p| p.name == name).and_then(|p| p.status)
    }

    /// The process id of child `name`.
    pub fn pid(&self, name: &str) -> Option<u32> {
        self.list.iter().find(|p| p.name == name).map(|p| p.child.id())
    }

    /// Stops every child: closes their pipes, waits up to `grace`, kills those still running,
    /// and reaps them all.
    pub fn stop_all(&mut self, grace: Duration) {
        for p in &mut self.list {
            p.stdin = None;
        }
        let until = Instant::now() + grace;
        while Instant::now() < until && self.list.iter_mut().any(|p| p.status.is_none() && !exited(p)) {
            std::thread::sleep(Duration::from_millis(20));
        }
        for p in &mut self.list {
            if p.status.is_none() && !exited(p) {
                self.log.warn(&format!(
                    "{} did not stop within {:.0} s: killed",
                    p.name,
                    grace.as_secs_f64()
                ));
                let _ = p.child.kill();
                p.status = p.child.wait().ok();
            }
        }
    }
}

fn exited(p: &mut Proc) -> bool {
    match p.child.try_wait() {
        Ok(Some(s)) => {
            p.status = Some(s);
            true
        }
        Ok(None) => false,
        Err(_) => true,
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        self.stop_all(Duration::from_secs(3));
    }
}

/// A TCP port free on 127.0.0.1 now.
pub fn free_port() -> Result<u16, NetError> {
    let l = std::net::TcpListener::bind("127.0.0.1:0")
        .map_err(|e| NetError::Internal(format!("no free port on 127.0.0.1: {e}")))?;
    l.local_addr().map(|a| a.port()).map_err(|e| NetError::Internal(e.to_string()))
}

/// A fresh mission key: 256 bits from the operating system's randomness (`/dev/urandom`),
/// as 64 hexadecimal digits.
pub fn random_key() -> Result<String, NetError> {
    use std::io::Read;
    let mut bytes = [0u8; 32];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .map_err(|e| NetError::Internal(format!("cannot draw a mission key from /dev/urandom: {e}")))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// A flag that SIGINT or SIGTERM raises.
pub fn stop_flag() -> Result<Arc<AtomicBool>, NetError> {
    let flag = Arc::new(AtomicBool::new(false));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(s, flag.clone())
            .map_err(|e| NetError::Internal(format!("cannot watch for signals: {e}")))?;
    }
    Ok(flag)
}

/// Whether a flag from [`stop_flag`] is raised.
pub fn raised(flag: &AtomicBool) -> bool {
    flag.load(Ordering::Relaxed)
}

/// One child of a run: its name (`world`, or the robot's id) and its command line after the
/// binary.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChildCommand {
    /// `world`, or the robot's id.
    pub name: String,
    /// The arguments after the binary.
    pub args: Vec<String>,
}

/// A mission run as processes on this machine: the world and one process per robot, each a
/// run of the binary `exe`.
#[derive(Debug, Clone)]
pub struct ProcessRun {
    /// The armada binary the children run.
    pub exe: PathBuf,
    /// The world's process; its standard output is the run's report.
    pub world: ChildCommand,
    /// The robots' processes, in the order they are started.
    pub robots: Vec<ChildCommand>,
    /// Added to every child's environment (the mission key, when the run draws one).
    pub env: Vec<(String, String)>,
    /// Wall-clock time after which the run gives up.
    pub timeout: Duration,
    /// Where the world's report is kept until it ends (a directory of the run's own, removed
    /// afterwards).
    pub scratch: PathBuf,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunEnd {
    /// The world ended, with this exit status and this report on its standard output.
    World {
        /// Its exit status.
        status: ExitStatus,
        /// What it printed.
        report: String,
    },
    /// The run was stopped before the world ended, and why (`c2's process ended with exit
    /// status: 2 ...`, `stopped by a signal`, the timeout).
    Stopped(String),
}

/// A run whose processes have started ([`ProcessRun::start`]).
pub struct Running {
    children: Children,
    world: String,
    report_path: PathBuf,
    scratch: PathBuf,
    timeout: Duration,
}

impl ProcessRun {
    /// Starts the run's processes: the world first, its report kept under `scratch`.
    pub fn start(&self, log: &Log) -> Result<Running, NetError> {
        std::fs::create_dir_all(&self.scratch)
            .map_err(|e| NetError::Internal(format!("{}: cannot create: {e}", self.scratch.display())))?;
        let report_path = self.scratch.join("world.out");
        let report = std::fs::File::create(&report_path)
            .map_err(|e| NetError::Internal(format!("{}: cannot create: {e}", report_path.display())))?;
        let mut children = Children::new(log.clone());
        children.spawn(&self.world.name, &self.exe, &self.world.args, &self.env, Some(report))?;
        for robot in &self.robots {
            children.spawn(&robot.name, &self.exe, &robot.args, &self.env, None)?;
        }
        Ok(Running {
            children,
            world: self.world.name.clone(),
            report_path,
            scratch: self.scratch.clone(),
            timeout: self.timeout,
        })
    }
}

impl Running {
    /// Watches the processes until the world ends, a robot process fails, a signal comes
    /// (`stop`) or the timeout passes; then stops them all and says how the run ended.
    pub fn wait(mut self, stop: &AtomicBool, log: &Log) -> RunEnd {
        let stopped = watch(&mut self.children, &self.world, self.timeout, stop, log);
        self.children.stop_all(Duration::from_secs(3));
        let world = self.children.has_ended(&self.world);
        let report = std::fs::read_to_string(&self.report_path).unwrap_or_default();
        let _ = std::fs::remove_dir_all(&self.scratch);
        match (stopped, world) {
            (Some(why), _) => RunEnd::Stopped(why),
            (None, Some(status)) => RunEnd::World { status, report },
            (None, None) => RunEnd::Stopped("the world did not end".into()),
        }
    }
}

/// Watches the children until the world ends (`None`) or the run must stop (why).
fn watch(
    children: &mut Children,
    world: &str,
    timeout: Duration,
    stop: &AtomicBool,
    log: &Log,
) -> Option<String> {
    let start = Instant::now();
    loop {
        for (name, status) in children.ended() {
            if name == world || status.success() {
                continue;
            }
            match status.signal() {
                // Killed from outside (a crash, kill -9): the robot is lost, and the world and
                // the leader go on without it, as they would in the field.
                Some(signal) => log.warn(&format!(
                    "{name}'s process was killed (signal {signal}): the mission goes on without it"
                )),
                None => {
                    return Some(format!("{name}'s process ended with {status} (its lines above say why)"));
                }
            }
        }
        if children.has_ended(world).is_some() {
            return None;
        }
        if raised(stop) {
            return Some("stopped by a signal".into());
        }
        if start.elapsed() >= timeout {
            return Some(format!(
                "the mission did not end within {:.0} s (--timeout)",
                timeout.as_secs_f64()
            ));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
