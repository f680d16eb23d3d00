//! `armada serve [--addr 127.0.0.1:8080] [--db PATH] [--token-file PATH | --token T]`: the
//! map-based mission wizard in the browser and its JSON API (armada-server), over the case
//! library the other commands use. Prints the address to open, and serves until Ctrl-C.
//!
//! Loopback by default; a non-loopback address needs a token, which every request must then
//! carry (the printed address carries it for the page). The token comes from `--token-file`
//! or `--token` (not both), else `$ARMADA_TOKEN`; `--token` shows in `ps`, the others do not.
//! The limits (timeouts, connections, the heavy requests' budget) are armada-server's, each
//! with a flag.

use crate::failure::Failure;
use crate::io::io_reason;
use armada_server::state::{
    DEFAULT_BODY_TIMEOUT, DEFAULT_BUDGET, DEFAULT_HEADER_TIMEOUT, DEFAULT_MAX_CONNECTIONS,
};
use armada_server::{Config, ExposureError, check_exposure, listen};
use std::io::Write as _;
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::time::Duration;

/// The environment variable a token may come from.
pub const TOKEN_VAR: &str = "ARMADA_TOKEN";

/// Arguments of `armada serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Where to listen: HOST:PORT (port 0 picks a free one). Loopback unless a token is given.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "HOST:PORT")]
    pub addr: String,
    /// The case library (default: $ARMADA_DB, else the XDG data directory).
    #[arg(long)]
    pub db: Option<String>,
    /// A file holding the token every request must carry (16 or more letters, digits, - _ . ~;
    /// surrounding whitespace ignored). Else --token, else $ARMADA_TOKEN. A token is needed to
    /// listen beyond loopback.
    #[arg(long, value_name = "PATH", conflicts_with = "token")]
    pub token_file: Option<PathBuf>,
    /// The token itself. It shows in `ps` to every user of the machine: prefer --token-file or
    /// $ARMADA_TOKEN.
    #[arg(long)]
    pub token: Option<String>,
    /// Seconds a client may take to send a request's head, counted from when its connection
    /// opens or its last answer is sent (so also how long an idle keep-alive connection stays
    /// open); past it the connection is closed.
    #[arg(long, value_name = "SECS", value_parser = seconds, default_value_t = DEFAULT_HEADER_TIMEOUT.as_secs_f64(), visible_alias = "idle-timeout")]
    pub header_timeout: f64,
    /// Seconds a client may take to send a request's whole body; past it, a 408.
    #[arg(long, value_name = "SECS", value_parser = seconds, default_value_t = DEFAULT_BODY_TIMEOUT.as_secs_f64())]
    pub body_timeout: f64,
    /// The most connections served at once (lowered to what the process may open); one more
    /// is answered 503 and closed at once.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_CONNECTIONS as u32, value_parser = clap::value_parser!(u32).range(1..=1_048_576))]
    pub max_connections: u32,
    /// Seconds of work a heavy request (validate, import, plan, simulate, repair ...) may take,
    /// waiting for its turn included; past it, a 503.
    #[arg(long, value_name = "SECS", value_parser = seconds, default_value_t = DEFAULT_BUDGET.as_secs_f64())]
    pub budget: f64,
}

/// A number of seconds above 0 (a day at most).
fn seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s > 0.0 && s <= 86_400.0 => Ok(s),
        _ => Err(format!("expected seconds above 0 and at most 86400, found \"{text}\"")),
    }
}

fn address(arg: &str) -> Result<SocketAddr, Failure> {
    if let Ok(a) = arg.parse::<SocketAddr>() {
        return Ok(a);
    }
    let bad = |why: String| {
        Failure::bad_input(format!(
            "--addr: expected HOST:PORT (such as 127.0.0.1:8080), found \"{arg}\"{why}"
        ))
    };
    let mut found = arg.to_socket_addrs().map_err(|e| bad(format!(": {}", io_reason(&e))))?;
    found.next().ok_or_else(|| bad(": it names no address".into()))
}

/// The token and where it came from (for messages): `--token-file PATH`, `--token`, or
/// `$ARMADA_TOKEN`; none if no source gives one.
fn token(args: &Args) -> Result<Option<(String, String)>, Failure> {
    if let Some(path) = &args.token_file {
        let source = format!("--token-file {}", path.display());
        let text = std::fs::read_to_string(path).map_err(|e| {
            Failure::bad_input(format!(
                "{source}: expected a file holding the token, found {}",
                io_reason(&e)
            ))
        })?;
        let token = text.trim();
        if token.is_empty() {
            return Err(Failure::bad_input(format!(
                "{source}: expected the token (16 or more letters, digits, - _ . ~), found an empty file"
            )));
        }
        return Ok(Some((token.to_string(), source)));
    }
    if let Some(t) = &args.token {
        return Ok(Some((t.clone(), "--token".to_string())));
    }
    match std::env::var(TOKEN_VAR) {
        Ok(t) if t.trim().is_empty() => Err(Failure::bad_input(format!(
            "${TOKEN_VAR}: expected the token (16 or more letters, digits, - _ . ~), found it empty (unset it to serve without a token)"
        ))),
        Ok(t) => Ok(Some((t.trim().to_string(), format!("${TOKEN_VAR}")))),
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(_)) => Err(Failure::bad_input(format!(
            "${TOKEN_VAR}: expected the token (16 or more letters, digits, - _ . ~), found text that is not UTF-8"
        ))),
    }
}

/// Runs `armada serve`.
pub fn run(args: Args) -> Result<(), Failure> {
    let addr = address(&args.addr)?;
    let token = token(&args)?;
    check_exposure(&addr, token.as_ref().map(|(t, _)| t.as_str())).map_err(|e| match (&e, &token) {
        // The message names the flag; the token may have come from elsewhere.
        (ExposureError::WeakToken { .. }, Some((_, source))) => {
            Failure::bad_input(format!("{source}{}", e.to_string().trim_start_matches("--token")))
        }
        _ => Failure::bad_input(e),
    })?;
    let token = token.map(|(t, _)| t);
    let store = super::cases::open(args.db.as_deref())?;
    let store_name = store.path().display().to_string();
    let cases = armada_cbr::CaseStore::len(&store);
    let mut config = Config::new(Box::new(store), store_name.clone());
    config.token = token.clone();
    config.header_timeout = Duration::from_secs_f64(args.header_timeout);
    config.body_timeout = Duration::from_secs_f64(args.body_timeout);
    config.budget = Duration::from_secs_f64(args.budget);
    let asked = args.max_connections as usize;
    config.max_connections = asked;
    armada_server::serve_until_ctrl_c(addr, config, move |bound| {
        // Read here, after the server raised the limit it may.
        let open_files = listen::open_files_limit();
        let cap = listen::effective_cap(asked, open_files);
        // Written, not printed: a reader that goes away (`armada serve | head -1`) must not
        // bring the server down with it.
        let query = token.as_deref().map(|t| format!("?token={t}")).unwrap_or_default();
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "armada serve: the mission wizard is at http://{bound}/{query}");
        if bound.ip().is_unspecified() {
            let _ = writeln!(
                out,
                "  (listening on every interface: on this machine, http://127.0.0.1:{}/{query})",
                bound.port()
            );
        }
        let _ = writeln!(
            out,
            "  case library: {store_name} ({cases} cases); the API is described in docs/api.md; Ctrl-C stops"
        );
        if cap < asked {
            let _ = writeln!(
                out,
                "  at most {cap} connections at once, not {}: this process may open {} files (raise `ulimit -n` for more)",
                asked,
                open_files.unwrap_or(0)
            );
        }
        let _ = out.flush();
    })
    .map_err(|e| Failure::Internal(format!("--addr {addr}: cannot serve: {}", io_reason(&e))))
}
