//! A process's connection to the mission's network: one zenoh session in peer mode, the
//! envelopes it sends (each numbered, and tagged with the mission key when there is one), and
//! one queue of what arrives: messages that passed the checks (a sound envelope, a known
//! sender, the tag, no replay), liveliness changes, and requests to stop (a signal, the end of
//! standard input). Whatever fails a check is dropped and logged, never handed on.
//!
//! zenoh runs its own threads; the process's loop is synchronous: [`Bus::next`] waits on the
//! queue with a deadline.

use crate::auth::{MissionKey, Replay, ReplayGuard};
use crate::config::NetConfig;
use crate::error::NetError;
use crate::keys::Keys;
use crate::log::{DropKind, Log};
use crate::wire::{self, Envelope, Kind, Stamp};
use std::collections::BTreeSet;
use std::sync::mpsc;
use std::time::Instant;
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::sample::{Locality, SampleKind};

/// What the zenoh callbacks and the stop watchers put on the queue.
#[derive(Debug)]
pub enum Input {
    /// A sample on a subscribed key.
    Sample {
        /// The key expression it was published on (the tag covers it).
        key: String,
        /// The envelope, not yet checked.
        bytes: Vec<u8>,
    },
    /// A liveliness token appeared or went.
    Alive {
        /// The token's key expression (`armada/MISSION/alive/ID`).
        key: String,
        /// Whether it appeared.
        up: bool,
    },
    /// Stop, and why (for the log).
    Stop(String),
}

/// A message that passed the checks.
#[derive(Debug, Clone)]
pub struct Received {
    /// The key expression it came on.
    pub key: String,
    /// The decoded envelope: a known sender, its tag held, no replay.
    pub env: Envelope,
}

/// What [`Bus::next`] hands on.
#[derive(Debug, Clone)]
pub enum Incoming {
    /// A message that passed every check.
    Message(Received),
    /// A process's liveliness token appeared (`up`) or went.
    Alive {
        /// The process (a robot id, or `world`).
        id: String,
        /// Whether it appeared.
        up: bool,
    },
    /// Stop, and why.
    Stop(String),
}

/// A process's connection to the mission's network.
pub struct Bus {
    session: zenoh::Session,
    me: String,
    life: u64,
    seq: u64,
    key: Option<MissionKey>,
    keys: Keys,
    tx: mpsc::Sender<Input>,
    rx: mpsc::Receiver<Input>,
    guard: ReplayGuard,
    senders: Option<BTreeSet<String>>,
    log: Log,
    subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    token: Option<zenoh::liveliness::LivelinessToken>,
}

/// The process's life: its start time in nanoseconds since 1970 (a restarted process has a
/// later one). The network's edge may read the clock.
fn life_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(1, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

impl Bus {
    /// Joins the network as process `me` (a robot id, or `world`).
    pub fn open(config: &NetConfig, me: &str, log: Log) -> Result<Bus, NetError> {
        config.check().map_err(|source| NetError::Setting { file: "the network settings".into(), source })?;
        let z = config.zenoh_config()?;
        let session = zenoh::open(z).wait().map_err(|e| NetError::Open {
            listen: config.listen.join(", "),
            connect: config.connect.join(", "),
            reason: e.to_string(),
        })?;
        let (tx, rx) = mpsc::channel();
        Ok(Bus {
            session,
            me: me.to_string(),
            life: life_now(),
            seq: 0,
            key: config.key.clone(),
            keys: Keys::new(&config.mission),
            tx,
            rx,
            guard: ReplayGuard::default(),
            senders: None,
            log,
            subscribers: Vec::new(),
            token: None,
        })
    }

    /// The mission's key expressions.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// This process's id.
    pub fn me(&self) -> &str {
        &self.me
    }

    /// This process's life: its start, nanoseconds since 1970 (see [`crate::auth::ReplayGuard`]).
    pub fn life(&self) -> u64 {
        self.life
    }

    /// Whether there is a mission key: every message sent is tagged, and untagged ones dropped.
    pub fn authenticated(&self) -> bool {
        self.key.is_some()
    }

    /// The log the bus reports dropped messages to.
    pub fn log(&self) -> &Log {
        &self.log
    }

    /// Takes messages only from these senders (robot ids, `world`); others are dropped.
    pub fn allow_senders(&mut self, ids: impl IntoIterator<Item = String>) {
        self.senders = Some(ids.into_iter().collect());
    }

    /// A sender for the queue (to stop the loop from elsewhere).
    pub fn queue(&self) -> mpsc::Sender<Input> {
        self.tx.clone()
    }

    /// Receives what other processes publish on `key_expr`.
    pub fn subscribe(&mut self, key_expr: &str) -> Result<(), NetError> {
        let tx = self.tx.clone();
        let sub = self
            .session
            .declare_subscriber(key_expr.to_string())
            .allowed_origin(Locality::Remote)
            .callback(move |s| {
                let _ = tx.send(Input::Sample {
                    key: s.key_expr().as_str().to_string(),
                    bytes: s.payload().to_bytes().into_owned(),
                });
            })
            .wait()
            .map_err(|e| NetError::Zenoh(format!("subscribing to {key_expr}: {e}")))?;
        self.subscribers.push(sub);
        Ok(())
    }

    /// Watches the mission's liveliness tokens: those alive now first, then each change.
    pub fn watch_alive(&mut self) -> Result<(), NetError> {
        let tx = self.tx.clone();
        let key = self.keys.alive_all();
        let sub = self
            .session
            .liveliness()
            .declare_subscriber(key.clone())
            .history(true)
            .callback(move |s| {
                let _ = tx.send(Input::Alive {
                    key: s.key_expr().as_str().to_string(),
                    up: s.kind() == SampleKind::Put,
                });
            })
            .wait()
            .map_err(|e| NetError::Zenoh(format!("watching {key}: {e}")))?;
        self.subscribers.push(sub);
        Ok(())
    }

    /// Declares this process alive (its token goes when it stops or dies).
    pub fn announce(&mut self) -> Result<(), NetError> {
        let key = self.keys.alive(&self.me);
        let token = self
            .session
            .liveliness()
            .declare_token(key.clone())
            .wait()
            .map_err(|e| NetError::Zenoh(format!("declaring {key}: {e}")))?;
        self.token = Some(token);
        Ok(())
    }

    /// Publishes a payload; returns its stamp.
    pub fn publish(&mut self, key_expr: &str, kind: Kind, payload: Vec<u8>) -> Result<Stamp, NetError> {
        self.seq += 1;
        let env = Envelope { kind, sender: self.me.clone(), life: self.life, seq: self.seq, payload };
        let bytes = wire::encode(&env, key_expr, self.key.as_ref());
        self.put(key_expr, bytes)?;
        Ok(Stamp { life: self.life, seq: self.seq })
    }

    /// Publishes bytes as they are (a test's forgeries, a benchmark's raw messages).
    pub fn put(&self, key_expr: &str, bytes: Vec<u8>) -> Result<(), NetError> {
        self.session
            .put(key_expr.to_string(), bytes)
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(|e| NetError::Zenoh(format!("publishing on {key_expr}: {e}")))
    }

    /// The zenoh session (for the benchmark's raw round trips).
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// The next thing that arrives by `deadline`, if anything does.
    pub fn next(&mut self, deadline: Instant) -> Option<Incoming> {
        loop {
            let wait = deadline.saturating_duration_since(Instant::now());
            let input = match self.rx.recv_timeout(wait) {
                Ok(i) => i,
                Err(_) => return None,
            };
            match input {
                Input::Stop(why) => return Some(Incoming::Stop(why)),
                Input::Alive { key, up } => {
                    if let Some(id) = self.keys.alive_of(&key) {
                        return Some(Incoming::Alive { id: id.to_string(), up });
                    }
                }
                Input::Sample { key, bytes } => {
                    if let Some(r) = self.check(&key, &bytes) {
                        return Some(Incoming::Message(r));
                    }
                }
            }
        }
    }

    /// A sample's checks; what fails one is logged and dropped.
    fn check(&mut self, key: &str, bytes: &[u8]) -> Option<Received> {
        let env = match wire::decode(bytes, key, self.key.as_ref()) {
            Ok(e) => e,
            Err(e) => {
                let from = sender_hint(bytes);
                let sender = from.trim_start_matches(" from \"").trim_end_matches('"');
                self.log.dropped(e.drop_kind(), sender, || format!("dropped a message on {key}{from}: {e}"));
                return None;
            }
        };
        if env.sender == self.me {
            return None;
        }
        if let Some(known) = &self.senders {
            if !known.contains(&env.sender) {
                self.log.dropped(DropKind::Stranger, &env.sender, || {
                    format!(
                        "dropped a message on {key} from \"{}\": not a process of this mission",
                        env.sender
                    )
                });
                return None;
            }
        }
        if let Err(r) = self.guard.admit(&env.sender, env.life, env.seq) {
            let why = match r {
                Replay::OldLife => "a replay (from an earlier life of its sender)",
                Replay::Seen => "a replay (its number was seen already)",
            };
            self.log.dropped(DropKind::Replay, &env.sender, || {
                format!("dropped a message on {key} from \"{}\": {why}", env.sender)
            });
            return None;
        }
        Some(Received { key: key.to_string(), env })
    }

    /// Stops the loop on SIGINT or SIGTERM.
    pub fn stop_on_signals(&self) -> Result<(), NetError> {
        stop_on_signals(self.tx.clone())
    }

    /// Stops the loop when standard input ends (the process that started this one, holding
    /// its other end, has gone: even killed, it leaves no orphan).
    pub fn stop_on_stdin_eof(&self) {
        stop_on_stdin_eof(self.tx.clone());
    }

    /// Leaves the network: the liveliness token goes first, then the session.
    pub fn close(mut self) {
        if let Some(t) = self.token.take() {
            let _ = t.undeclare().wait();
        }
        self.subscribers.clear();
        let _ = self.session.close().wait();
    }
}

/// Sends a stop on SIGINT or SIGTERM.
pub fn stop_on_signals(tx: mpsc::Sender<Input>) -> Result<(), NetError> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])
        .map_err(|e| NetError::Internal(format!("cannot watch for signals: {e}")))?;
    std::thread::spawn(move || {
        for s in signals.forever() {
            let name = if s == SIGINT { "SIGINT" } else { "SIGTERM" };
            if tx.send(Input::Stop(format!("stopped by {name}"))).is_err() {
                return;
            }
        }
    });
    Ok(())
}

/// Sends a stop when standard input ends.
pub fn stop_on_stdin_eof(tx: mpsc::Sender<Input>) {
    std::thread::spawn(move || {
        use std::io::Read;
        let mut buf = [0u8; 64];
        let mut stdin = std::io::stdin();
        loop {
            match stdin.read(&mut buf) {
                Ok(0) | Err(_) => {
                    let _ = tx.send(Input::Stop("the process that started this one is gone".into()));
                    return;
                }
                Ok(_) => {}
            }
        }
    });
}

/// ` from "ID"` when the bytes show a sender, for a dropped message's log line.
fn sender_hint(bytes: &[u8]) -> String {
    let n = bytes.get(7).copied().unwrap_or(0) as usize;
    match bytes.get(8..8 + n).and_then(|s| std::str::from_utf8(s).ok()) {
        Some(s) if bytes.starts_with(&wire::MAGIC) && !s.is_empty() => format!(" from \"{s}\""),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dropped_message_names_its_sender_when_its_bytes_show_one() {
        let env = Envelope { kind: Kind::Notice, sender: "usv1".into(), life: 1, seq: 1, payload: vec![] };
        let bytes = wire::encode(&env, "armada/m/notice", None);
        assert_eq!(sender_hint(&bytes), " from \"usv1\"");
        assert_eq!(sender_hint(&bytes[..10]), "", "the sender cut short");
        assert_eq!(sender_hint(b"XXXX\x01\x02\x00\x04usv1"), "", "not an armada envelope");
        assert_eq!(sender_hint(b""), "");
    }

    #[test]
    fn a_life_is_the_time_the_process_started() {
        let year_2020_ns = 1_577_836_800u64 * 1_000_000_000;
        assert!(life_now() > year_2020_ns);
    }
}
