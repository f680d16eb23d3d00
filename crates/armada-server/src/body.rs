//! Reading request bodies: a JSON body (and nothing else: a `Content-Type` other than
//! `application/json` is a 415, which also keeps a cross-site form from posting to the API),
//! parsed so that an error names the field at fault and the line and column. The body is read
//! within the server's body timeout (a 408 past it); a large one is parsed off the async
//! threads. serde_json's recursion limit (128 levels) stays on: a deeper body is a 400.

use crate::error::ApiError;
use crate::state::{AppState, blocking, seconds};
use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::StatusCode;
use axum::http::header::CONTENT_TYPE;
use serde::de::DeserializeOwned;

/// A JSON request body of type `T`.
pub struct JsonBody<T>(pub T);

/// Whether a `Content-Type` header value is JSON (`application/json`, with any parameters).
pub fn is_json(content_type: &str) -> bool {
    let mime = content_type.split(';').next().unwrap_or("").trim();
    mime.eq_ignore_ascii_case("application/json")
}

/// Bodies larger than this (in bytes) are parsed on a blocking thread.
pub const PARSE_OFF_THREAD: usize = 64 * 1024;

impl<T: DeserializeOwned + Send + 'static> FromRequest<AppState> for JsonBody<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, ApiError> {
        let content_type = req.headers().get(CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("");
        if !is_json(content_type) {
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                format!(
                    "expected a JSON body (Content-Type: application/json), found {}",
                    if content_type.is_empty() {
                        "no Content-Type".to_string()
                    } else {
                        format!("Content-Type: {content_type}")
                    }
                ),
            ));
        }
        let timeout = state.body_timeout;
        let read = tokio::time::timeout(timeout, Bytes::from_request(req, state)).await.map_err(|_| {
            ApiError::new(
                StatusCode::REQUEST_TIMEOUT,
                format!(
                    "the request body: expected all of it within {} (the server's body timeout), found it still arriving",
                    seconds(timeout)
                ),
            )
        })?;
        let bytes = read.map_err(|r| {
            if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError::new(
                    StatusCode::PAYLOAD_TOO_LARGE,
                    "the request body is larger than the server takes (docs/api.md gives the limit)",
                )
            } else {
                ApiError::bad_request(None, format!("the request body cannot be read: {}", r.body_text()))
            }
        })?;
        if bytes.len() > PARSE_OFF_THREAD {
            blocking(move || parse(&bytes)).await.map(JsonBody)
        } else {
            parse(&bytes).map(JsonBody)
        }
    }
}

/// Parses a JSON body, naming the field at fault (`team.robot[2].fuel`) and the place.
pub fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = field_at_fault(&e.path().to_string(), &e.inner().to_string());
        let inner = e.into_inner();
        json_error(field.as_deref(), &inner)
    })?;
    de.end().map_err(|e| json_error(None, &e))?;
    Ok(value)
}

/// The field a deserialisation error is about: the path where it stopped, and for a missing
/// field, the missing one under it (`faults[0].robot`). None for the body as a whole.
pub fn field_at_fault(path: &str, message: &str) -> Option<String> {
    let missing = message.strip_prefix("missing field `").and_then(|r| r.split('`').next());
    match (path, missing) {
        (".", None) => None,
        (".", Some(m)) => Some(m.to_string()),
        (p, None) => Some(p.to_string()),
        (p, Some(m)) => Some(format!("{p}.{m}")),
    }
}

fn json_error(field: Option<&str>, e: &serde_json::Error) -> ApiError {
    let pe = armada_mission::ParseError::from_json(e);
    let place = match field {
        Some(f) => format!("field {f}: "),
        None => String::new(),
    };
    let mut err =
        ApiError::bad_request(field, format!("the body ({}:{}): {place}{}", pe.line, pe.column, pe.message));
    err.line = Some(pe.line);
    err.column = Some(pe.column);
    err
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Body {
        seed: u64,
        faults: Vec<Fault>,
    }

    #[derive(Debug, Deserialize)]
    #[allow(dead_code)]
    struct Fault {
        at: f64,
    }

    #[test]
    fn a_bad_field_is_named_with_its_path() {
        let e = parse::<Body>(br#"{"seed": 1, "faults": [{"at": 3}, {"at": "soon"}]}"#).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        assert_eq!(e.field.as_deref(), Some("faults[1].at"));
        assert!(
            e.message.contains("field faults[1].at: expected f64, found string \"soon\""),
            "{}",
            e.message
        );
        let e = parse::<Body>(br#"{"seed": 1, "faults": [{}]}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("faults[0].at"));
        let e = parse::<Body>(br#"{"faults": []}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("seed"));
    }

    #[test]
    fn trailing_text_and_broken_json_are_refused() {
        assert!(parse::<Body>(br#"{"seed": 1, "faults": []} x"#).is_err());
        let e = parse::<Body>(b"{\"seed\": ").unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        assert_eq!(e.line, Some(1));
        assert!(parse::<Body>(b"").is_err());
    }

    #[test]
    fn only_json_content_types_are_json() {
        assert!(is_json("application/json"));
        assert!(is_json("Application/JSON; charset=utf-8"));
        assert!(!is_json("text/plain"));
        assert!(!is_json("application/x-www-form-urlencoded"));
    }
}
