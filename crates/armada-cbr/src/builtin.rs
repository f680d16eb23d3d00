//! The built-in expert library: the case files of the repository's `cases/` directory,
//! compiled in by the build script, so a new store is seeded without reading any file.

use crate::case::Case;
use crate::time::Timestamp;
use armada_mission::ParseError;
use std::fmt;

include!(concat!(env!("OUT_DIR"), "/builtin_cases.rs"));

/// A built-in file that does not read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BuiltinError {
    /// The file's name in `cases/`.
    pub file: String,
    /// What is wrong there.
    pub error: ParseError,
}

impl fmt::Display for BuiltinError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cases/{}:{}", self.file, self.error)
    }
}

impl std::error::Error for BuiltinError {}

/// The built-in case files: (file name, text), by file name.
pub fn files() -> &'static [(&'static str, &'static str)] {
    BUILTIN_FILES
}

/// The built-in cases, created `now` unless a file says otherwise.
pub fn cases(now: Timestamp) -> Result<Vec<Case>, BuiltinError> {
    BUILTIN_FILES
        .iter()
        .map(|(file, text)| {
            Case::from_toml(text, now).map_err(|error| BuiltinError { file: file.to_string(), error })
        })
        .collect()
}
