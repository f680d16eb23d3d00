//! `armada serve [--addr 127.0.0.1:8080] [--db PATH] [--token T]`: the map-based mission
//! wizard in the browser and its JSON API (armada-server), over the case library the other
//! commands use. Prints the address to open, and serves until Ctrl-C.
//!
//! Loopback by default; a non-loopback address needs `--token`, which every request must then
//! carry (the printed address carries it for the page).

use crate::failure::Failure;
use crate::io::io_reason;
use armada_server::{Config, check_exposure};
use std::io::Write as _;
use std::net::{SocketAddr, ToSocketAddrs};

/// Arguments of `armada serve`.
#[derive(clap::Args)]
pub struct Args {
    /// Where to listen: HOST:PORT (port 0 picks a free one). Loopback unless --token is given.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "HOST:PORT")]
    pub addr: String,
    /// The case library (default: $ARMADA_DB, else the XDG data directory).
    #[arg(long)]
    pub db: Option<String>,
    /// A token (16 or more letters, digits, - _ . ~) every request must carry; needed to listen
    /// beyond loopback.
    #[arg(long)]
    pub token: Option<String>,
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

/// Runs `armada serve`.
pub fn run(args: Args) -> Result<(), Failure> {
    let addr = address(&args.addr)?;
    check_exposure(&addr, args.token.as_deref()).map_err(Failure::bad_input)?;
    let store = super::cases::open(args.db.as_deref())?;
    let store_name = store.path().display().to_string();
    let cases = armada_cbr::CaseStore::len(&store);
    let mut config = Config::new(Box::new(store), store_name.clone());
    config.token = args.token.clone();
    let token = args.token;
    armada_server::serve_until_ctrl_c(addr, config, move |bound| {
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
        let _ = out.flush();
    })
    .map_err(|e| Failure::Internal(format!("--addr {addr}: cannot serve: {}", io_reason(&e))))
}
