//! The API's errors: every failure a client can meet, as an HTTP status and a JSON body that
//! says what was wrong and names the field at fault (and, for a document, its line and column
//! and every diagnostic with its place).

use armada_mission::ParseError;
use armada_mission::validate::{Diagnostic, Severity};
use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// An error answer of the API.
///
/// Its JSON body: `{"status": 422, "message": "...", "field": "team", "line": 5, "column": 8,
/// "diagnostics": [...]}`; `field`, `line`, `column` and `diagnostics` only where known.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApiError {
    /// The HTTP status.
    #[serde(serialize_with = "status_code")]
    pub status: StatusCode,
    /// What was wrong: what was expected and what was found.
    pub message: String,
    /// The field of the request body at fault (`team`, `request.tasks[0].location`), if one is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// For a document given as text: the line of the problem, from 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// For a document given as text: the column of the problem, from 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
    /// Every problem found in a document that does not validate, each with its place.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub diagnostics: Vec<Diagnostic>,
}

fn status_code<S: serde::Serializer>(s: &StatusCode, ser: S) -> Result<S::Ok, S::Error> {
    ser.serialize_u16(s.as_u16())
}

impl ApiError {
    /// An error of a status with a message.
    pub fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            message: message.into(),
            field: None,
            line: None,
            column: None,
            diagnostics: vec![],
        }
    }

    /// 400: the body cannot be read as what the endpoint takes.
    pub fn bad_request(field: Option<&str>, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::BAD_REQUEST, message).at(field)
    }

    /// 422: the body reads, but a field's content is wrong.
    pub fn invalid(field: &str, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, message).at(Some(field))
    }

    /// 404: no such thing.
    pub fn not_found(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::NOT_FOUND, message)
    }

    /// 500: something on the server's side failed.
    pub fn internal(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, message)
    }

    /// The same error, naming the field at fault.
    pub fn at(mut self, field: Option<&str>) -> ApiError {
        self.field = field.map(str::to_string);
        self
    }

    /// 422: a document in a field does not parse; the message carries the line and column.
    pub fn parse(field: &str, e: &ParseError) -> ApiError {
        let mut err = ApiError::invalid(field, format!("{field}:{e}"));
        err.line = Some(e.line);
        err.column = Some(e.column);
        err
    }

    /// 422: a document in a field does not validate; every diagnostic comes along, the message
    /// gives the errors.
    pub fn diagnostics(field: &str, what: &str, diagnostics: Vec<Diagnostic>) -> ApiError {
        let errors: Vec<String> =
            diagnostics.iter().filter(|d| d.severity == Severity::Error).map(|d| d.to_string()).collect();
        let mut err = ApiError::invalid(
            field,
            format!(
                "{field}: the {what} is not valid ({} error{}): {}",
                errors.len(),
                if errors.len() == 1 { "" } else { "s" },
                errors.join("; ")
            ),
        );
        err.diagnostics = diagnostics;
        err
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.status.as_u16(), self.message)
    }
}

impl std::error::Error for ApiError {}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, Json(self)).into_response()
    }
}

/// The case library's errors as API errors: an unknown case is a 404, a duplicate a 409, an
/// invalid case a 422, a database failure a 500.
impl From<armada_cbr::StoreError> for ApiError {
    fn from(e: armada_cbr::StoreError) -> ApiError {
        use armada_cbr::StoreError as E;
        match e {
            E::NotFound { .. } => ApiError::not_found(e.to_string()),
            E::Duplicate { .. } => ApiError::new(StatusCode::CONFLICT, e.to_string()).at(Some("id")),
            E::Invalid { ref diagnostics, .. } => {
                let mut err = ApiError::invalid("case", e.to_string());
                err.diagnostics = diagnostics.clone();
                err
            }
            E::Index(_) => ApiError::invalid("case", e.to_string()),
            E::Refused { .. } | E::Damaged { .. } | E::Database { .. } => ApiError::internal(e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_names_its_field_and_place_in_json() {
        let e = ApiError::parse("team", &ParseError::new(5, 8, "expected fuel from 0 to 1, found 1.5"));
        let v = serde_json::to_value(&e).unwrap();
        assert_eq!(v["status"], 422);
        assert_eq!(v["field"], "team");
        assert_eq!(v["line"], 5);
        assert_eq!(v["message"], "team:5:8: expected fuel from 0 to 1, found 1.5");
        assert!(v.get("diagnostics").is_none());
    }
}
