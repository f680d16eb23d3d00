//! The errors of armada-net, each naming its place (file, field, robot, endpoint) and what
//! was expected and found: [`NetError`], and the settings' own ([`SettingError`], [`BadName`]).

/// Why a networked process cannot run on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetError {
    /// A configuration is malformed.
    #[error("{file}: {message}")]
    Config {
        /// The file (or `$ARMADA_MISSION_KEY`, or a flag).
        file: String,
        /// Where in the file (`LINE:COLUMN`, or the field) and what was expected and found.
        message: String,
    },
    /// A mission key is too short.
    #[error("{at}: {source}")]
    Key {
        /// Where the key came from: `FILE: key`, `FILE: key_file (PATH)` or
        /// `$ARMADA_MISSION_KEY`.
        at: String,
        /// How short it is.
        source: crate::auth::KeyTooShort,
    },
    /// A name or endpoint of the settings cannot be used.
    #[error("{file}: {source}")]
    Setting {
        /// The configuration file, or `the network settings` for settings made in code.
        file: String,
        /// The name or endpoint, and what was expected.
        source: SettingError,
    },
    /// A file cannot be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file as named (in a flag or a configuration).
        path: String,
        /// Why, shortened for the common cases (`no such file`, `permission denied`).
        reason: String,
    },
    /// The network session cannot be opened (an endpoint in use, a bad address ...).
    #[error("cannot join the network (listening on {listen}, connecting to {connect}): {reason}")]
    Open {
        /// The endpoints listened on.
        listen: String,
        /// The endpoints connected to.
        connect: String,
        /// What zenoh said.
        reason: String,
    },
    /// A network operation failed.
    #[error("network: {0}")]
    Zenoh(String),
    /// The processes of a mission disagree (its plan, its seed).
    #[error("{0}")]
    Mismatch(String),
    /// The robot cannot run (not in the team, no FSA, an FSA that does not compile).
    #[error("{0}")]
    Robot(String),
    /// Something that should not happen.
    #[error("internal error: {0}")]
    Internal(String),
}

/// A name or endpoint of the settings that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SettingError {
    /// A name that cannot be a chunk of the key expressions.
    #[error(transparent)]
    Name(#[from] BadName),
    /// An endpoint that is not `PROTOCOL/ADDRESS`.
    #[error(
        "{field}: expected an endpoint PROTOCOL/ADDRESS:PORT such as tcp/127.0.0.1:7447, found \"{found}\""
    )]
    Endpoint {
        /// `listen` or `connect`.
        field: &'static str,
        /// The endpoint as given.
        found: String,
    },
}

/// A name that cannot be one chunk of a key expression (it holds a `/`, a wildcard, a
/// space ...).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{what}: expected a name of letters, digits and _ - . ~ + @ (it is a chunk of the key expressions), found \"{name}\""
)]
pub struct BadName {
    /// What the name names: `mission`, `robot "ID"`.
    pub what: String,
    /// The name as given.
    pub name: String,
}

impl NetError {
    /// A file's read error, its reason shortened for the common cases.
    pub fn io(path: &str, e: &std::io::Error) -> NetError {
        let reason = match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
            _ => e.to_string(),
        };
        NetError::Io { path: path.to_string(), reason }
    }

    /// Whether the error is the input's fault (a configuration, a file, a robot, a mismatch)
    /// rather than the network's.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            NetError::Config { .. }
                | NetError::Key { .. }
                | NetError::Setting { .. }
                | NetError::Io { .. }
                | NetError::Robot(_)
                | NetError::Mismatch(_)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Error, ErrorKind};

    #[test]
    fn file_errors_say_the_common_reasons_plainly() {
        let reason = |e: Error| NetError::io("net.toml", &e).to_string();
        assert_eq!(reason(ErrorKind::NotFound.into()), "net.toml: no such file");
        assert_eq!(reason(ErrorKind::PermissionDenied.into()), "net.toml: permission denied");
        assert_eq!(reason(Error::other("the disk is gone")), "net.toml: the disk is gone");
    }

    #[test]
    fn the_inputs_errors_are_bad_input_and_the_networks_are_not() {
        let key = crate::auth::MissionKey::new("short").unwrap_err();
        let setting = crate::config::check_chunk("mission", "a/b").unwrap_err().into();
        for e in [
            NetError::Config { file: "f".into(), message: "m".into() },
            NetError::Key { at: "$ARMADA_MISSION_KEY".into(), source: key },
            NetError::Setting { file: "f".into(), source: setting },
            NetError::io("f", &ErrorKind::NotFound.into()),
            NetError::Robot("r".into()),
            NetError::Mismatch("m".into()),
        ] {
            assert!(e.is_bad_input(), "{e}");
        }
        for e in [
            NetError::Open { listen: "l".into(), connect: "c".into(), reason: "r".into() },
            NetError::Zenoh("z".into()),
            NetError::Internal("i".into()),
        ] {
            assert!(!e.is_bad_input(), "{e}");
        }
    }

    #[test]
    fn a_short_key_says_where_it_came_from() {
        let source = crate::auth::MissionKey::new("short").unwrap_err();
        let e = NetError::Key { at: "$ARMADA_MISSION_KEY".into(), source };
        assert_eq!(
            e.to_string(),
            "$ARMADA_MISSION_KEY: expected a mission key of at least 16 characters, found 5"
        );
        assert!(std::error::Error::source(&e).is_some(), "the key's error is kept as the source");
    }
}
