//! armada-server: the HTTP API and the map-based mission wizard in the browser (`armada
//! serve`).
//!
//! It owns the JSON API under `/api` ([`api`]: planning, assembly, rehearsal, repair, the case
//! library, documents; docs/api.md documents it), the page ([`page`]: plain HTML, CSS and
//! JavaScript with SVG, embedded in the binary), and the safety around them ([`guard`]: the
//! token, loopback-only without one, body limits; [`body`]: JSON bodies whose errors name the
//! field; a panic is a 500, never a crash). Every planning, checking and rehearsal decision is
//! a library's: armada-planner plans, armada-mission reads, checks and writes documents,
//! armada-sim rehearses, armada-repair finds problems and repairs, armada-cbr keeps the cases. This crate only carries them over HTTP.
//!
//! After mini-redis, [`run`] takes its listener and its shutdown signal from the caller, so
//! tests bind port 0 and talk to the real server. The case store is blocking (SQLite): it is
//! used on blocking threads only, one request at a time ([`state::AppState::with_store`]), and
//! its lock is never held while a request plans: planning reads a copy ([`library`]).
//!
//! The limits, their defaults, and what a client meets past each (docs/api.md says the same):
//!
//! | limit | default | past it |
//! |---|---|---|
//! | [`Config::header_timeout`]: a request's head, counted from the connection's opening or its last answer (so also the keep-alive idle time) | 10 s | the connection is closed |
//! | [`Config::body_timeout`]: the whole body, from when the handler reads it | 30 s | 408, closed |
//! | [`Config::max_connections`]: connections served at once (lowered to the open-files limit less 64) | 4,096 | 503 at once, closed |
//! | [`Config::budget`]: one heavy request's work (validate, import, export, team, plan, assemble, simulate, repair, a case saved from a plan), queueing included | 60 s | 503, the work stopped or abandoned |
//! | [`Config::heavy_jobs`]: heavy jobs at once | the machine's cores | the next waits, within its budget |
//! | [`Config::body_limit`] | 4 MiB | 413 before the body is read |
//!
//! Each request passes, in order: the duplicate-`Host` check, the token (so a client without
//! it is answered 401 before its body is read), the loopback `Host` rule, the declared size;
//! then the handler reads the body.
//!
//! It must not hold logic a library should own, and no core crate may depend on it.

pub mod api;
pub mod body;
pub mod error;
pub mod guard;
pub mod inputs;
pub mod library;
pub mod listen;
pub mod page;
pub mod state;

pub use error::ApiError;
pub use guard::{ExposureError, check_exposure};
pub use state::{AppState, Config};

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::Uri;
use axum::response::{IntoResponse, Response};
use std::future::Future;
use tokio::net::TcpListener;
use tower_http::catch_panic::CatchPanicLayer;

/// The whole application: the page, the API, and the guard in front of both.
pub fn app(config: Config) -> Router {
    let state = AppState::new(config);
    let limit = state.body_limit;
    Router::new()
        .nest("/api", api::routes())
        .fallback(static_or_404)
        .layer(DefaultBodyLimit::max(limit))
        .layer(axum::middleware::from_fn_with_state(state.clone(), guard::guard))
        .layer(CatchPanicLayer::custom(panic_response))
        .with_state(state)
}

async fn static_or_404(uri: Uri) -> Response {
    match page::asset(uri.path()) {
        Some(r) => r,
        None if uri.path().starts_with("/api") => {
            ApiError::not_found(format!("no such endpoint: {} (docs/api.md lists them)", uri.path()))
                .into_response()
        }
        None => {
            (axum::http::StatusCode::NOT_FOUND, "armada: no such page; the wizard is at /\n").into_response()
        }
    }
}

fn panic_response(_: Box<dyn std::any::Any + Send + 'static>) -> Response {
    ApiError::internal("the request failed inside the server (a bug: please report what you sent)")
        .into_response()
}

/// Serves the application on `listener` until `shutdown` completes, then finishes the
/// requests in flight and returns. The caller owns the runtime, the socket and the signal.
pub async fn run(
    listener: TcpListener,
    config: Config,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let limits = listen::Limits {
        header_timeout: config.header_timeout,
        max_connections: listen::effective_cap(config.max_connections, listen::open_files_limit()),
    };
    listen::serve(listener, app(config), limits, shutdown).await
}

/// Serves on `addr` from the calling thread until Ctrl-C: raises the process's open-files
/// limit to its hard limit ([`listen::raise_open_files_limit`]: a soft limit of 1,024 would
/// cap the connections at 960), builds the runtime, binds the address, calls `ready` with the
/// address bound (port 0 is given one), and runs. For a caller without a runtime of its own,
/// such as the command line.
pub fn serve_until_ctrl_c(
    addr: std::net::SocketAddr,
    config: Config,
    ready: impl FnOnce(std::net::SocketAddr),
) -> std::io::Result<()> {
    listen::raise_open_files_limit();
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    runtime.block_on(async move {
        let listener = TcpListener::bind(addr).await?;
        ready(listener.local_addr()?);
        let shutdown = async {
            // If the signal cannot be listened for, serve until the process is killed.
            if tokio::signal::ctrl_c().await.is_err() {
                std::future::pending::<()>().await;
            }
        };
        run(listener, config, shutdown).await
    })?;
    // Heavy work given up past its budget may still be running on a blocking thread: the
    // process does not wait for it to end.
    runtime.shutdown_timeout(std::time::Duration::from_secs(1));
    Ok(())
}
