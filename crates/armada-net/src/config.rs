//! How a process joins the network: the mission's name (the key expressions' prefix), the
//! endpoints it listens on and connects to, scouting, the mission key, and an optional zenoh
//! configuration file underneath (for TLS and other transport settings). From a TOML file,
//! then the environment, then flags, each overriding the one before.
//!
//! The default keeps everything on this machine: listening on 127.0.0.1 only, multicast
//! scouting off. Nothing leaves the machine unless the operator says so.

use crate::auth::{KEY_ENV, MissionKey};
use crate::error::{BadName, NetError, SettingError};
use serde::Deserialize;

/// The port a world listens on by default (zenoh's own default port).
pub const DEFAULT_PORT: u16 = 7447;

/// A file's text and the name messages show it by (its path as read).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileText {
    /// The path as messages show it (joined to the configuration file's directory).
    pub shown: String,
    /// The whole file, as read (UTF-8).
    pub text: String,
}

/// Reads a file a configuration names (its path as written there).
pub type ReadFile<'a> = dyn FnMut(&str) -> Result<FileText, NetError> + 'a;

/// What a process is, for its default endpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The world: listens on the well-known port.
    World,
    /// A robot process (agent or leader): listens on a port of its own and connects to the
    /// world.
    Robot,
    /// A process that only watches or sends (a test, a tool): connects to the world.
    Tool,
}

/// A process's network settings.
#[derive(Debug, Clone, PartialEq)]
pub struct NetConfig {
    /// The mission's name: every key expression starts `armada/NAME/`.
    pub mission: String,
    /// The endpoints to listen on (`tcp/127.0.0.1:7447`).
    pub listen: Vec<String>,
    /// The endpoints to connect to (a robot's: the world's).
    pub connect: Vec<String>,
    /// Whether zenoh's multicast scouting is on (it finds peers on the LAN by itself).
    pub multicast_scouting: bool,
    /// The mission key: with one, every message is authenticated and anything else dropped.
    pub key: Option<MissionKey>,
    /// A zenoh configuration (JSON5) to start from, with the file it came from.
    pub zenoh: Option<FileText>,
}

impl NetConfig {
    /// The defaults for a part: loopback only, multicast scouting off, no key, mission
    /// `armada`.
    pub fn defaults(part: Part) -> NetConfig {
        let world = format!("tcp/127.0.0.1:{DEFAULT_PORT}");
        let (listen, connect) = match part {
            Part::World => (vec![world], Vec::new()),
            Part::Robot => (vec!["tcp/127.0.0.1:0".to_string()], vec![world]),
            Part::Tool => (Vec::new(), vec![world]),
        };
        NetConfig {
            mission: "armada".into(),
            listen,
            connect,
            multicast_scouting: false,
            key: None,
            zenoh: None,
        }
    }

    /// Reads a configuration file over the defaults of `part`. Paths in it (`key_file`,
    /// `zenoh_config`) are relative to the file's directory.
    pub fn load_file(part: Part, path: &str) -> Result<NetConfig, NetError> {
        let text = std::fs::read_to_string(path).map_err(|e| NetError::io(path, &e))?;
        let dir = std::path::Path::new(path).parent().map(std::path::Path::to_path_buf).unwrap_or_default();
        NetConfig::parse(part, path, &text, &mut |p| {
            let full = dir.join(p);
            let shown = full.display().to_string();
            match std::fs::read_to_string(&full) {
                Ok(text) => Ok(FileText { shown, text }),
                Err(e) => Err(NetError::io(&shown, &e)),
            }
        })
    }

    /// Parses a configuration file's text (`name` for messages) over the defaults of `part`;
    /// `read` reads the files it names.
    pub fn parse(part: Part, name: &str, text: &str, read: &mut ReadFile<'_>) -> Result<NetConfig, NetError> {
        let file: File = toml::from_str(text).map_err(|e| {
            let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
            NetError::Config { file: name.to_string(), message: format!("{line}:{col}: {}", e.message()) }
        })?;
        let mut c = NetConfig::defaults(part);
        if let Some(m) = file.mission {
            c.mission = m;
        }
        if let Some(l) = file.listen {
            c.listen = l;
        }
        if let Some(l) = file.connect {
            c.connect = l;
        }
        if let Some(m) = file.multicast_scouting {
            c.multicast_scouting = m;
        }
        let short = |at: String| move |source| NetError::Key { at: format!("{name}: {at}"), source };
        match (file.key, file.key_file) {
            (Some(_), Some(_)) => {
                return Err(NetError::Config {
                    file: name.to_string(),
                    message: "key: expected key or key_file, found both".into(),
                });
            }
            (Some(k), None) => c.key = Some(MissionKey::new(&k).map_err(short("key".into()))?),
            (None, Some(f)) => {
                let key_file = read(&f)?;
                let at = format!("key_file ({})", key_file.shown);
                c.key = Some(MissionKey::new(key_file.text.trim_end()).map_err(short(at))?);
            }
            (None, None) => {}
        }
        if let Some(z) = file.zenoh_config {
            c.zenoh = Some(read(&z)?);
        }
        c.check().map_err(|source| NetError::Setting { file: name.to_string(), source })?;
        Ok(c)
    }

    /// Takes the mission key from the environment (`ARMADA_MISSION_KEY`), if it is set there.
    pub fn key_from_env(&mut self) -> Result<(), NetError> {
        if let Ok(k) = std::env::var(KEY_ENV) {
            if !k.is_empty() {
                self.key = Some(
                    MissionKey::new(&k)
                        .map_err(|source| NetError::Key { at: format!("${KEY_ENV}"), source })?,
                );
            }
        }
        Ok(())
    }

    /// Checks the names and endpoints: the mission's name must be a plain key chunk, and each
    /// endpoint `PROTOCOL/ADDRESS`.
    pub fn check(&self) -> Result<(), SettingError> {
        check_chunk("mission", &self.mission)?;
        for (field, list) in [("listen", &self.listen), ("connect", &self.connect)] {
            for e in list {
                let ok = e.split_once('/').is_some_and(|(proto, addr)| {
                    !proto.is_empty() && proto.chars().all(|c| c.is_ascii_lowercase()) && !addr.is_empty()
                });
                if !ok {
                    return Err(SettingError::Endpoint { field, found: e.clone() });
                }
            }
        }
        Ok(())
    }

    /// The zenoh configuration: the zenoh file if one was given, with armada's settings on
    /// top: peer mode, these endpoints, multicast scouting as set, gossip scouting on (peers
    /// that reach the world learn of each other through it).
    pub fn zenoh_config(&self) -> Result<zenoh::Config, NetError> {
        let mut z = match &self.zenoh {
            Some(FileText { shown, text }) => zenoh::Config::from_json5(text)
                .map_err(|e| NetError::Config { file: shown.clone(), message: e.to_string() })?,
            None => zenoh::Config::default(),
        };
        let list = |l: &[String]| -> Result<String, NetError> {
            serde_json::to_string(l).map_err(|e| NetError::Internal(e.to_string()))
        };
        let set = |z: &mut zenoh::Config, key: &str, value: &str| {
            z.insert_json5(key, value).map_err(|e| NetError::Config {
                file: "zenoh configuration".into(),
                message: format!("{key}: {e}"),
            })
        };
        set(&mut z, "mode", "\"peer\"")?;
        set(&mut z, "listen/endpoints", &list(&self.listen)?)?;
        set(&mut z, "connect/endpoints", &list(&self.connect)?)?;
        set(&mut z, "scouting/multicast/enabled", if self.multicast_scouting { "true" } else { "false" })?;
        set(&mut z, "scouting/gossip/enabled", "true")?;
        Ok(z)
    }
}

/// Checks a name that becomes one chunk of a key expression (a mission, a robot id).
pub fn check_chunk(what: &str, name: &str) -> Result<(), BadName> {
    let ok = !name.is_empty()
        && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '~' | '+' | '@'));
    if ok { Ok(()) } else { Err(BadName { what: what.to_string(), name: name.to_string() }) }
}

fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The configuration file's fields, each optional: what is absent keeps the part's default.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    mission: Option<String>,
    listen: Option<Vec<String>>,
    connect: Option<Vec<String>>,
    multicast_scouting: Option<bool>,
    key: Option<String>,
    key_file: Option<String>,
    zenoh_config: Option<String>,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn parse(text: &str) -> Result<NetConfig, NetError> {
        NetConfig::parse(Part::Robot, "net.toml", text, &mut |p| {
            Ok(FileText { shown: p.to_string(), text: "a key of twenty chars\n".into() })
        })
    }

    #[test]
    fn the_defaults_stay_on_loopback_with_multicast_off() {
        for part in [Part::World, Part::Robot, Part::Tool] {
            let c = NetConfig::defaults(part);
            assert!(!c.multicast_scouting);
            assert!(c.listen.iter().chain(&c.connect).all(|e| e.starts_with("tcp/127.0.0.1:")), "{c:?}");
        }
        assert_eq!(NetConfig::defaults(Part::World).listen, ["tcp/127.0.0.1:7447"]);
    }

    #[test]
    fn a_file_overrides_the_defaults_and_reads_its_key_file() {
        let c =
            parse("mission = \"harbour\"\nconnect = [\"tcp/127.0.0.1:9000\"]\nkey_file = \"k\"\n").unwrap();
        assert_eq!(c.mission, "harbour");
        assert_eq!(c.connect, ["tcp/127.0.0.1:9000"]);
        assert_eq!(c.listen, ["tcp/127.0.0.1:0"]);
        assert!(c.key.is_some());
    }

    #[test]
    fn bad_files_name_the_field_and_what_was_found() {
        let e = parse("misson = \"x\"\n").unwrap_err().to_string();
        assert!(e.starts_with("net.toml: 1:1: unknown field `misson`"), "{e}");
        let e = parse("mission = \"a/b\"\n").unwrap_err().to_string();
        assert!(e.contains("mission: expected a name of letters") && e.contains("found \"a/b\""), "{e}");
        let e = parse("listen = [\"127.0.0.1:7447\"]\n").unwrap_err().to_string();
        assert!(e.contains("listen: expected an endpoint PROTOCOL/ADDRESS:PORT"), "{e}");
        let e = parse("key = \"short\"\n").unwrap_err().to_string();
        assert!(e.contains("key: expected a mission key of at least 16 characters, found 5"), "{e}");
    }

    #[test]
    fn the_zenoh_configuration_is_peer_mode_on_the_given_endpoints() {
        let c = NetConfig::defaults(Part::World);
        let z = c.zenoh_config().unwrap();
        let json = format!("{z}");
        assert!(json.contains("127.0.0.1:7447"), "{json}");
    }
}
