//! Reading inputs and writing outputs: files by path, `-` for stdin and stdout.

use crate::failure::Failure;
use std::io::{Read, Write};
use std::path::Path;

/// An input's text and the name to use for it in messages.
pub struct Input {
    /// The path as given, or `<stdin>`.
    pub name: String,
    /// The file's extension-bearing name, for format detection (empty for stdin).
    pub path: String,
    /// The whole input, read as UTF-8.
    pub text: String,
}

/// Reads a file, or stdin for `-`. The file must be UTF-8 text.
pub fn read_input(path: &str) -> Result<Input, Failure> {
    if path == "-" {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|e| Failure::bad_input(format!("<stdin>: cannot read: {e}")))?;
        return Ok(Input { name: "<stdin>".into(), path: String::new(), text });
    }
    let bytes = std::fs::read(path)
        .map_err(|e| Failure::bad_input(format!("{path}: cannot read: {}", io_reason(&e))))?;
    let text = armada_mission::error::ParseError::utf8(bytes)
        .map_err(|e| Failure::bad_input(format!("{path}:{e}")))?;
    Ok(Input { name: path.to_string(), path: path.to_string(), text })
}

/// A short reason for an IO error, without Rust's "(os error 2)".
pub fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        std::io::ErrorKind::IsADirectory => "it is a directory".to_string(),
        _ => {
            let s = e.to_string();
            match s.find(" (os error") {
                Some(i) => s[..i].to_string(),
                None => s,
            }
        }
    }
}

/// Writes text to a file, or stdout for `-` or no path. A file is written whole or not at
/// all: the text goes to a temporary file beside it, which is then renamed over it, so a
/// failed write never leaves a half-written file where a good one was.
pub fn write_output(path: Option<&str>, text: &str) -> Result<(), Failure> {
    match path {
        None | Some("-") => {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())
                .and_then(|()| out.flush())
                .or_else(|e| if e.kind() == std::io::ErrorKind::BrokenPipe { Ok(()) } else { Err(e) })
                .map_err(|e| Failure::Internal(format!("cannot write to stdout: {}", io_reason(&e))))
        }
        Some(p) => write_file_atomically(Path::new(p), text)
            .map_err(|e| Failure::Internal(format!("{p}: cannot write: {}", io_reason(&e)))),
    }
}

fn write_file_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{file_name}.armada-tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
