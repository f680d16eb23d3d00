//! The errors of armada-net, each naming its place (file, field, robot, endpoint) and what
//! was expected and found.

/// Why a networked process cannot run on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetError {
    /// A configuration is malformed.
    #[error("{file}: {message}")]
    Config {
        /// The file (or `$ARMADA_MISSION_KEY`, or a flag).
        file: String,
        /// Where and what.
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
        source: crate::config::SettingError,
    },
    /// A file cannot be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why.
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

impl NetError {
    /// A file error.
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
