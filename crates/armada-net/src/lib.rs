//! armada-net: armada's runtime over a real network, on zenoh in peer mode, so that one plan
//! runs on several processes or hosts.
//!
//! It owns:
//! - the network settings ([`config`]: endpoints, scouting, the mission key, a zenoh file
//!   underneath; loopback only by default) and the mission's key expressions ([`keys`]);
//! - what goes on the wire ([`wire`]: one versioned envelope with the sender's robot id, its
//!   life and message number, and an HMAC-SHA256 tag under the mission key; Contract Net
//!   messages in armada-cnp's encoding) and its checks ([`auth`]: tags, replays);
//! - a process's connection ([`bus`]): one zenoh session, checked messages in, liveliness,
//!   stops on SIGINT/SIGTERM or the end of standard input;
//! - the processes: a robot's ([`agent`]: its FSA on armada-runtime, its Contract Net role on
//!   the network; the leader is the robot whose FSA injects tasks), the world ([`world`]:
//!   armada-sim's world with remote robots, stepped in lockstep), and the children of
//!   `armada run --processes` ([`supervise`]);
//! - the raw zenoh peers the benchmark report measures the auction against ([`probe`]).
//!
//! zenoh and its runtime stay inside this crate: no other crate depends on them, and nothing
//! here depends on the CLI. It is an IO edge: it reads its configuration files and the clock
//! (deadlines, a process's life), opens sockets and logs to stderr. The mission's logic is
//! the core crates': this crate carries their messages and never decides for them.

pub mod agent;
pub mod auth;
pub mod bus;
pub mod config;
pub mod error;
pub mod keys;
pub mod log;
pub mod mission;
pub mod probe;
pub mod supervise;
pub mod wire;
pub mod world;

pub use agent::{AgentEnd, AgentOptions, run_agent};
pub use config::{NetConfig, Part};
pub use error::NetError;
pub use log::Log;
pub use mission::MissionSpec;
pub use world::{WorldEnd, WorldOptions, run_world};
