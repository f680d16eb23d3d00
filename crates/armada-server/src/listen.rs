//! Serving connections: the accept loop, the cap on connections served at once (one more is
//! answered 503 and closed at once, never queued), and each connection served by hyper's
//! HTTP/1 with a header read timeout (which also closes idle keep-alive connections), until a
//! graceful shutdown. The request itself (the guard, the body timeout, the handlers) is the
//! [`crate::app`]'s.

use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Semaphore, watch};

/// The most connections the cap may be set to (a bound far above any machine's open files,
/// so the shutdown's wait for every permit is always a number the semaphore holds).
pub const MAX_CAP: usize = 1 << 20;

/// Files a server process keeps open besides its connections (the listener, the case
/// library, standard streams, the runtime's own): the cap stays this far below the limit.
pub const RESERVED_FILES: u64 = 64;

/// How the connections are served.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// See [`crate::state::Config::header_timeout`].
    pub header_timeout: Duration,
    /// The most connections served at once (already within [`effective_cap`]).
    pub max_connections: usize,
}

/// The open files this process may have (its soft limit), where the system says
/// (`/proc/self/limits` on Linux); none elsewhere or if unlimited.
pub fn open_files_limit() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = text.lines().find(|l| l.starts_with("Max open files"))?;
    line.trim_start_matches("Max open files").split_whitespace().next()?.parse().ok()
}

/// Raises this process's soft limit on open files to its hard limit (at most 1,048,576), as
/// a server that holds many connections should; returns the soft limit in force after. Unix
/// only; elsewhere, or if the system refuses, the limit stays as it was.
#[cfg(unix)]
pub fn raise_open_files_limit() -> Option<u64> {
    use rustix::process::{Resource, Rlimit, getrlimit, setrlimit};
    let now = getrlimit(Resource::Nofile);
    let want = now.maximum.map_or(1 << 20, |m| m.min(1 << 20));
    if now.current.is_some_and(|c| c < want) {
        let _ = setrlimit(Resource::Nofile, Rlimit { current: Some(want), maximum: now.maximum });
    }
    getrlimit(Resource::Nofile).current
}

/// Raises this process's soft limit on open files (on Unix only: here it stays as it is).
#[cfg(not(unix))]
pub fn raise_open_files_limit() -> Option<u64> {
    None
}

/// The cap on connections that this process can keep: the one asked, lowered to
/// [`RESERVED_FILES`] below the open-files limit (past it, accepting fails and new clients
/// would wait in the kernel's queue instead of being answered), and within 1 to [`MAX_CAP`].
pub fn effective_cap(asked: usize, open_files: Option<u64>) -> usize {
    let room = open_files
        .map_or(usize::MAX, |n| usize::try_from(n.saturating_sub(RESERVED_FILES)).unwrap_or(usize::MAX));
    asked.min(room).clamp(1, MAX_CAP)
}

/// The answer to a connection over the cap, written without waiting, before it is closed.
fn over_cap_answer(cap: usize) -> Vec<u8> {
    let body = format!(
        "{{\"status\":503,\"message\":\"the server is serving its most connections at once ({cap}, armada serve --max-connections): try again shortly\"}}"
    );
    format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\ncontent-length: {}\r\nretry-after: 1\r\nconnection: close\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

/// Whether an accept error concerns only the one connection (the next accept may succeed at
/// once), rather than the process (out of files: wait a moment before the next).
fn only_that_connection(e: &std::io::Error) -> bool {
    use std::io::ErrorKind as K;
    matches!(e.kind(), K::ConnectionAborted | K::ConnectionReset | K::ConnectionRefused | K::Interrupted)
}

/// Serves `app` on `listener` until `shutdown` completes; then stops accepting, asks every
/// connection to finish (an idle one closes at once, one in a request after its answer) and
/// returns when all have.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: Limits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let cap = limits.max_connections.clamp(1, MAX_CAP);
    let slots = Arc::new(Semaphore::new(cap));
    let refusal: Arc<[u8]> = over_cap_answer(cap).into();
    let mut http = http1::Builder::new();
    http.timer(TokioTimer::new()).header_read_timeout(limits.header_timeout).keep_alive(true);
    let (stop, stopped) = watch::channel(false);
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        let accepted = tokio::select! {
            biased;
            () = &mut shutdown => break,
            accepted = listener.accept() => accepted,
        };
        let stream = match accepted {
            Ok((stream, _)) => stream,
            Err(e) if only_that_connection(&e) => continue,
            Err(_) => {
                // Out of files (or the like): a connection closing frees one.
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let Ok(slot) = slots.clone().try_acquire_owned() else {
            refuse(stream, &refusal);
            continue;
        };
        let _ = stream.set_nodelay(true);
        let connection = http.serve_connection(TokioIo::new(stream), TowerToHyperService::new(app.clone()));
        let mut stopped = stopped.clone();
        tokio::spawn(async move {
            let _slot = slot;
            let mut connection = std::pin::pin!(connection);
            tokio::select! {
                _ = connection.as_mut() => {}
                () = async { let _ = stopped.wait_for(|s| *s).await; } => {
                    connection.as_mut().graceful_shutdown();
                    let _ = connection.await;
                }
            }
        });
    }
    drop(listener);
    let _ = stop.send(true);
    // Every slot back is every connection ended. `cap` is at most MAX_CAP, within u32.
    let _ = slots.acquire_many(u32::try_from(cap).unwrap_or(u32::MAX)).await;
    Ok(())
}

/// Answers a connection over the cap and closes it, without waiting on the client.
fn refuse(stream: TcpStream, answer: &[u8]) {
    let _ = stream.try_write(answer);
    drop(stream);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_stays_below_the_open_files_limit() {
        assert_eq!(effective_cap(4096, Some(1024)), 960);
        assert_eq!(effective_cap(4096, Some(20_000)), 4096);
        assert_eq!(effective_cap(4096, None), 4096);
        assert_eq!(effective_cap(0, None), 1);
        assert_eq!(effective_cap(4096, Some(10)), 1);
        assert_eq!(effective_cap(usize::MAX, None), MAX_CAP);
    }

    #[test]
    fn the_refusal_is_a_whole_http_answer() {
        let text = String::from_utf8(over_cap_answer(7)).unwrap();
        let (head, body) = text.split_once("\r\n\r\n").unwrap();
        assert!(head.starts_with("HTTP/1.1 503 "));
        assert!(head.contains(&format!("content-length: {}", body.len())));
        let v: serde_json::Value = serde_json::from_str(body).unwrap();
        assert_eq!(v["status"], 503);
    }
}
