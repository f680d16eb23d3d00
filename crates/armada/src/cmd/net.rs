//! What `armada world`, `agent`, `lead` and `run` share: the network flags over a settings
//! file and the environment, and the mission a robot process runs, read from a plan or a
//! scenario.

use crate::failure::Failure;
use crate::io::read_input;
use armada_mission::document::{self, Document};
use armada_mission::plan::Design;
use armada_net::{MissionSpec, NetConfig, NetError, Part};

/// The network flags.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct NetArgs {
    /// The network settings (TOML: mission, listen, connect, multicast_scouting, key or
    /// key_file, zenoh_config); the flags below override it. The mission key may also come
    /// from $ARMADA_MISSION_KEY.
    #[arg(long, value_name = "FILE")]
    pub net: Option<String>,
    /// The mission's name on the network (every key expression starts armada/NAME/).
    #[arg(long, value_name = "NAME")]
    pub mission: Option<String>,
    /// An endpoint to listen on (tcp/127.0.0.1:7447). May be given more than once.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// An endpoint to connect to. May be given more than once.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Turn on zenoh's multicast scouting (find peers on the LAN by themselves; off by
    /// default, so nothing leaves the machine unless an endpoint says so).
    #[arg(long)]
    pub multicast_scouting: bool,
    /// A file holding the mission key (every message is then authenticated).
    #[arg(long, value_name = "FILE")]
    pub key_file: Option<String>,
    /// Stop when standard input ends (for the children of `armada run`).
    #[arg(long, hide = true)]
    pub exit_with_stdin: bool,
}

impl NetArgs {
    /// The settings: the defaults of `part`, the file, the environment's key, the flags.
    pub fn config(&self, part: Part) -> Result<NetConfig, Failure> {
        let mut c = match &self.net {
            Some(path) => NetConfig::load_file(part, path).map_err(net_failure)?,
            None => NetConfig::defaults(part),
        };
        c.key_from_env().map_err(net_failure)?;
        if let Some(path) = &self.key_file {
            let text = std::fs::read_to_string(path).map_err(|e| {
                Failure::bad_input(format!("{path}: cannot read: {}", crate::io::io_reason(&e)))
            })?;
            c.key = Some(
                armada_net::auth::MissionKey::new(text.trim_end())
                    .map_err(|m| Failure::bad_input(format!("--key-file {path}: {m}")))?,
            );
        }
        if let Some(m) = &self.mission {
            c.mission = m.clone();
        }
        if self.multicast_scouting {
            c.multicast_scouting = true;
        }
        if !self.listen.is_empty() {
            c.listen = self.listen.clone();
        }
        if !self.connect.is_empty() {
            c.connect = self.connect.clone();
        }
        c.check().map_err(|m| Failure::bad_input(format!("--{m}")))?;
        Ok(c)
    }

    /// The flags again, for a child process (`armada run`), without listen and connect.
    pub fn child_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(n) = &self.net {
            out.extend(["--net".to_string(), n.clone()]);
        }
        if let Some(k) = &self.key_file {
            out.extend(["--key-file".to_string(), k.clone()]);
        }
        if self.multicast_scouting {
            out.push("--multicast-scouting".to_string());
        }
        out
    }
}

/// A network error as a command's failure: bad input (exit 2) or not (exit 1).
pub fn net_failure(e: NetError) -> Failure {
    if e.is_bad_input() { Failure::BadInput(e.to_string()) } else { Failure::Internal(e.to_string()) }
}

/// The mission a robot process runs: that of the world `armada world` builds from the same
/// file (a scenario's; a plan's, in the world its tasks or its mission type give it), so that
/// every process of a mission started on one file agrees. A runtime plan that cannot be put in
/// its mission type's world (its robots stand elsewhere: real robots on their own drivers) runs
/// its own FSAs and team.
pub fn load_spec(path: &str, lesion: bool) -> Result<MissionSpec, Failure> {
    let input = read_input(path)?;
    let world = super::simulate::load_input(&input, None);
    let scenario = match world {
        Ok(scenario) => scenario,
        Err(failure) => {
            let format = document::detect_format(&input.path, &input.text);
            match document::parse(format, "plan", &input.text) {
                Ok(Document::Plan(plan)) if plan.design == Design::Runtime => {
                    return MissionSpec::new(plan.mission(), plan.team.clone(), lesion)
                        .map_err(|e| Failure::bad_input(format!("{}: {e}", input.name)));
                }
                _ => return Err(failure),
            }
        }
    };
    MissionSpec::new(scenario.mission, scenario.team, scenario.lesion || lesion)
        .map_err(|e| Failure::bad_input(format!("{path}: {e}")))
}
