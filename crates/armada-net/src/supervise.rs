//! The processes `armada run --processes` starts (the world, the leader, one agent per robot)
//! and how they are stopped: each child's standard input is a pipe whose other end the parent
//! holds, and a child stops when it ends. So closing the pipes stops them cleanly, and if the
//! parent itself is killed they stop all the same: no orphans. A child still running after
//! the grace is killed; every child is waited for.

use crate::error::NetError;
use crate::log::Log;
use std::path::Path;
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
