//! What every request passes before a handler sees it, in this order: a single `Host` header
//! (two are a 400, as RFC 9112 asks: two names for one request is how a request is smuggled
//! past a check of one of them), the token (when the server has one,
//! every request must carry it: `Authorization: Bearer T`, the `armada_token` cookie the page
//! gets, or `?token=T`), the `Host` (without a token the server answers only to loopback names,
//! so a web page elsewhere cannot reach it through DNS rebinding), and the declared body size.
//! None of them reads the body: a request refused here is answered before its body is read
//! (hyper then closes the connection rather than read the rest). Also the exposure rule: a
//! non-loopback address needs a token.

use crate::error::ApiError;
use crate::state::AppState;
use axum::extract::{Request, State};
use axum::http::header::{AUTHORIZATION, CONTENT_LENGTH, COOKIE, HOST, SET_COOKIE};
use axum::http::{HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{Html, IntoResponse, Response};
use std::net::SocketAddr;

/// The cookie that carries the token for the page's own requests.
pub const TOKEN_COOKIE: &str = "armada_token";

/// Why the server will not listen where asked.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ExposureError {
    /// A non-loopback address without a token.
    #[error(
        "--addr {addr}: expected a loopback address (127.0.0.1, ::1) or a token (--token-file, $ARMADA_TOKEN or --token), found a non-loopback address without one: every request must then carry the token"
    )]
    NeedsToken {
        /// The address asked for with `--addr`.
        addr: SocketAddr,
    },
    /// A token too short to guess hard, or with characters a URL or cookie cannot carry.
    #[error(
        "--token: expected at least 16 characters, each a letter, a digit or one of - _ . ~, found {length} characters{}",
        if *.plain { "" } else { " with others among them" }
    )]
    WeakToken {
        /// In characters.
        length: usize,
        /// Whether it holds only the characters allowed.
        plain: bool,
    },
}

/// Checks the address and token: loopback needs nothing; anything else needs a token, and a
/// token given must be at least 16 characters.
pub fn check_exposure(addr: &SocketAddr, token: Option<&str>) -> Result<(), ExposureError> {
    if let Some(t) = token {
        let plain = t.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '~'));
        if t.chars().count() < 16 || !plain {
            return Err(ExposureError::WeakToken { length: t.chars().count(), plain });
        }
    }
    if !addr.ip().is_loopback() && token.is_none() {
        return Err(ExposureError::NeedsToken { addr: *addr });
    }
    Ok(())
}

/// Compares in time that does not depend on where the strings differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The token a request carries, and whether it came in the query (the page's first load).
fn carried(req: &Request) -> Option<(String, bool)> {
    let headers = req.headers();
    if let Some(v) = headers.get(AUTHORIZATION).and_then(|v| v.to_str().ok()) {
        if let Some(t) = v.strip_prefix("Bearer ") {
            return Some((t.trim().to_string(), false));
        }
    }
    for v in headers.get_all(COOKIE).iter().filter_map(|v| v.to_str().ok()) {
        for part in v.split(';') {
            if let Some((k, val)) = part.trim().split_once('=') {
                if k == TOKEN_COOKIE {
                    return Some((val.to_string(), false));
                }
            }
        }
    }
    let query = req.uri().query()?;
    query.split('&').find_map(|kv| {
        let (k, v) = kv.split_once('=')?;
        (k == "token").then(|| (percent_decode(v), true))
    })
}

fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'%' if i + 2 < bytes.len() => {
                let hex = std::str::from_utf8(&bytes[i + 1..i + 3])
                    .ok()
                    .and_then(|h| u8::from_str_radix(h, 16).ok());
                match hex {
                    Some(b) => {
                        out.push(b);
                        i += 3;
                    }
                    None => {
                        out.push(b'%');
                        i += 1;
                    }
                }
            }
            b'+' => {
                out.push(b' ');
                i += 1;
            }
            b => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Whether a `Host` header names this machine's loopback (any port).
fn loopback_host(host: &str) -> bool {
    let name = if let Some(rest) = host.strip_prefix('[') {
        rest.split(']').next().unwrap_or("")
    } else {
        host.rsplit_once(':')
            .map_or(host, |(h, port)| if port.chars().all(|c| c.is_ascii_digit()) { h } else { host })
    };
    let name = name.to_ascii_lowercase();
    name == "localhost"
        || name.ends_with(".localhost")
        || name.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

fn refuse(req: &Request, err: ApiError) -> Response {
    if req.uri().path().starts_with("/api") {
        return err.into_response();
    }
    let page = format!(
        "<!doctype html><meta charset=utf-8><title>armada</title><h1>{}</h1><p>{}</p>",
        err.status.as_u16(),
        html_escape(&err.message)
    );
    (err.status, Html(page)).into_response()
}

/// Escapes text for HTML.
pub fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The guard: one `Host`, the token, the loopback `Host`, the size, in that order.
pub async fn guard(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let hosts = req.headers().get_all(HOST).iter().count();
    if hosts > 1 {
        return refuse(
            &req,
            ApiError::new(
                StatusCode::BAD_REQUEST,
                format!("the Host header: expected one, found {hosts}: a request names one host"),
            ),
        );
    }
    let mut set_cookie = None;
    match &state.token {
        Some(token) => match carried(&req) {
            Some((t, from_query)) if same(t.as_bytes(), token.as_bytes()) => {
                if from_query {
                    set_cookie = Some(format!("{TOKEN_COOKIE}={t}; Path=/; HttpOnly; SameSite=Strict"));
                }
            }
            Some(_) => {
                return refuse(&req, ApiError::new(StatusCode::UNAUTHORIZED, "the token is wrong"));
            }
            None => {
                return refuse(
                    &req,
                    ApiError::new(
                        StatusCode::UNAUTHORIZED,
                        "this server takes only requests with its token: open the address armada serve printed (it carries ?token=...), or send Authorization: Bearer TOKEN",
                    ),
                );
            }
        },
        None => {
            let host = req.headers().get(HOST).and_then(|h| h.to_str().ok()).unwrap_or("");
            if !loopback_host(host) {
                return refuse(
                    &req,
                    ApiError::new(
                        StatusCode::FORBIDDEN,
                        format!(
                            "expected a loopback Host (localhost, 127.0.0.1, [::1]), found \"{host}\": without --token this server answers only on this machine"
                        ),
                    ),
                );
            }
        }
    }
    let declared =
        req.headers().get(CONTENT_LENGTH).and_then(|v| v.to_str().ok()).and_then(|v| v.parse::<u64>().ok());
    if let Some(n) = declared {
        if n > state.body_limit as u64 {
            return refuse(
                &req,
                ApiError::new(
                    StatusCode::PAYLOAD_TOO_LARGE,
                    format!(
                        "expected a request body of at most {} bytes, found one of {n}",
                        state.body_limit
                    ),
                ),
            );
        }
    }
    let mut resp = next.run(req).await;
    if let Some(c) = set_cookie.and_then(|c| HeaderValue::from_str(&c).ok()) {
        resp.headers_mut().append(SET_COOKIE, c);
    }
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_goes_without_a_token() {
        let lo: SocketAddr = "127.0.0.1:8080".parse().unwrap();
        let any: SocketAddr = "0.0.0.0:8080".parse().unwrap();
        assert_eq!(check_exposure(&lo, None), Ok(()));
        assert_eq!(check_exposure(&"[::1]:0".parse().unwrap(), None), Ok(()));
        assert!(matches!(check_exposure(&any, None), Err(ExposureError::NeedsToken { .. })));
        assert_eq!(
            check_exposure(&any, Some("short")),
            Err(ExposureError::WeakToken { length: 5, plain: true })
        );
        assert!(check_exposure(&lo, Some("sixteen chars; and more")).is_err());
        assert_eq!(check_exposure(&any, Some("a-token-of-enough-length")), Ok(()));
    }

    #[test]
    fn loopback_hosts_are_told_apart_from_others() {
        for h in ["localhost", "localhost:8080", "127.0.0.1:80", "[::1]:8080", "127.1.2.3"] {
            assert!(loopback_host(h), "{h}");
        }
        for h in ["", "example.com", "evil.test:8080", "10.0.0.2:8080", "localhost.evil.test"] {
            assert!(!loopback_host(h), "{h}");
        }
    }

    #[test]
    fn tokens_compare_whole() {
        assert!(same(b"abc", b"abc"));
        assert!(!same(b"abc", b"abd"));
        assert!(!same(b"abc", b"abcd"));
        assert_eq!(percent_decode("a%2Bb+c%zz"), "a+b c%zz");
    }
}
