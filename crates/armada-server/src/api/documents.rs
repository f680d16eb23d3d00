//! Documents over HTTP: `POST /api/validate` (what a document is, its summary and every
//! diagnostic with its place: the page calls it as the operator edits an FSA), `POST
//! /api/export` (a plan, mission, request or team as TOML, JSON, DOT, SCXML or `.feature.data`),
//! `POST /api/import` (a file's text: a `.feature.data` request, a plan, a MissionLab CDL
//! mission, a team), and `POST /api/team` (a team file read and checked). The reading,
//! checking and writing are armada-mission's; they run as heavy work
//! ([`crate::state::AppState::heavy`]): a 10,000-state document takes seconds to check.

use crate::body::JsonBody;
use crate::error::ApiError;
use crate::inputs;
use crate::state::AppState;
use armada_mission::document::{self, Document, Format};
use armada_mission::export::{dot, scxml};
use armada_mission::request::{feature_data, toml_form};
use armada_mission::validate::{Severity, has_errors};
use axum::Json;
use axum::extract::State;
use serde::Deserialize;
use serde_json::{Value, json};

/// A document given in a body: its JSON object, or its text with an optional file name that
/// tells the format (`.feature.data`, `.cdl`, `.toml`, `.json`; else the text tells).
pub fn read(field: &str, v: &Value, name: Option<&str>) -> Result<(Document, Format), ApiError> {
    let (format, text) = match v {
        Value::Object(_) => (Format::Json, v.to_string()),
        Value::String(t) => (document::detect_format(name.unwrap_or(""), t), t.clone()),
        _ => {
            return Err(ApiError::invalid(
                field,
                format!("{field}: expected a document's text or its JSON object"),
            ));
        }
    };
    let stem = name
        .map(|n| n.rsplit('/').next().unwrap_or(n))
        .map(|n| n.split('.').next().unwrap_or(n).to_string())
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| "imported".to_string());
    let doc = document::parse(format, &stem, &text).map_err(|e| ApiError::parse(field, &e))?;
    Ok((doc, format))
}

fn to_json(doc: &Document) -> Value {
    let v = match doc {
        Document::Request(r) => serde_json::to_value(r),
        Document::Team(t) => serde_json::to_value(t),
        Document::Mission(m) => serde_json::to_value(m),
        Document::Plan(p) => serde_json::to_value(p),
    };
    v.unwrap_or(Value::Null)
}

fn kind_name(doc: &Document) -> &'static str {
    match doc {
        Document::Request(_) => "request",
        Document::Team(_) => "team",
        Document::Mission(_) => "mission",
        Document::Plan(_) => "plan",
    }
}

/// The body of `POST /api/validate` and `POST /api/import`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DocumentBody {
    /// The document: its JSON object, or its text.
    pub document: Value,
    /// The file name it came from (tells the format of a text).
    #[serde(default)]
    pub name: Option<String>,
}

/// `POST /api/validate`.
pub async fn validate(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<DocumentBody>,
) -> Result<Json<Value>, ApiError> {
    state.heavy(move |_| validated(&body)).await.map(Json)
}

/// The answer of `POST /api/validate`.
pub fn validated(body: &DocumentBody) -> Result<Value, ApiError> {
    let (doc, format) = read("document", &body.document, body.name.as_deref())?;
    let diagnostics = armada_planner::check_document(&doc);
    let errors = diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
    Ok(json!({
        "kind": kind_name(&doc),
        "summary": document::summary(&doc, format),
        "errors": errors,
        "warnings": diagnostics.len() - errors,
        "diagnostics": diagnostics,
    }))
}

/// `POST /api/import`: the document, read, as JSON, with what it is and its diagnostics.
pub async fn import(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<DocumentBody>,
) -> Result<Json<Value>, ApiError> {
    state.heavy(move |_| imported(&body)).await.map(Json)
}

/// The answer of `POST /api/import`.
pub fn imported(body: &DocumentBody) -> Result<Value, ApiError> {
    let (doc, format) = read("document", &body.document, body.name.as_deref())?;
    Ok(json!({
        "kind": kind_name(&doc),
        "format": format.describe(),
        "summary": document::summary(&doc, format),
        "diagnostics": armada_planner::check_document(&doc),
        "document": to_json(&doc),
    }))
}

/// The body of `POST /api/export`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportBody {
    /// The document: its JSON object, or its text.
    pub document: Value,
    /// `toml`, `json`, `dot`, `scxml` or `feature-data`.
    pub format: String,
    /// The file name it came from.
    #[serde(default)]
    pub name: Option<String>,
}

/// A name fit for a file: letters, digits, `-` and `_` (others become `-`).
fn file_stem(name: &str) -> String {
    let s: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '-' }).collect();
    let s = s.trim_matches('-').to_string();
    if s.is_empty() { "armada".into() } else { s.chars().take(60).collect() }
}

/// `POST /api/export`.
pub async fn export(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<ExportBody>,
) -> Result<Json<Value>, ApiError> {
    state.heavy(move |_| exported(&body)).await.map(Json)
}

/// The answer of `POST /api/export`.
pub fn exported(body: &ExportBody) -> Result<Value, ApiError> {
    let (doc, _) = read("document", &body.document, body.name.as_deref())?;
    let diagnostics = doc.validate();
    if has_errors(&diagnostics) {
        return Err(ApiError::diagnostics("document", kind_name(&doc), diagnostics));
    }
    let wrong = |what: &str| {
        Err(ApiError::invalid("format", format!("format: a {} cannot be written as {what}", doc.kind())))
    };
    let (text, ext, media) = match (body.format.as_str(), &doc) {
        ("dot", Document::Mission(m)) => (dot::to_dot(m), "dot", "text/vnd.graphviz"),
        ("dot", Document::Plan(p)) => (dot::to_dot(&p.mission()), "dot", "text/vnd.graphviz"),
        ("dot", _) => return wrong("DOT: DOT draws missions and plans"),
        ("scxml", Document::Mission(m)) => (scxml::to_scxml(m), "scxml", "application/scxml+xml"),
        ("scxml", Document::Plan(p)) => (scxml::to_scxml(&p.mission()), "scxml", "application/scxml+xml"),
        ("scxml", _) => return wrong("SCXML: SCXML holds missions and plans"),
        ("feature-data", Document::Request(r)) => (
            feature_data::write(r).map_err(|e| ApiError::invalid("document", format!("document: {e}")))?,
            "feature.data",
            "text/plain",
        ),
        ("feature-data", Document::Plan(p)) => match &p.request {
            Some(r) => (
                feature_data::write(r)
                    .map_err(|e| ApiError::invalid("document", format!("document: {e}")))?,
                "feature.data",
                "text/plain",
            ),
            None => return wrong(".feature.data: a runtime plan has no request"),
        },
        ("feature-data", _) => return wrong(".feature.data: it holds requests"),
        ("toml", Document::Plan(p)) => (p.to_toml(), "toml", "application/toml"),
        ("toml", Document::Mission(m)) => (m.to_toml(), "toml", "application/toml"),
        ("toml", Document::Request(r)) => (toml_form::write(r), "toml", "application/toml"),
        ("toml", Document::Team(t)) => (t.to_toml(), "toml", "application/toml"),
        ("json", d) => {
            (serde_json::to_string_pretty(&to_json(d)).unwrap_or_default() + "\n", "json", "application/json")
        }
        (other, _) => {
            return Err(ApiError::invalid(
                "format",
                format!("format: expected toml, json, dot, scxml or feature-data, found \"{other}\""),
            ));
        }
    };
    let stem = match &doc {
        Document::Plan(p) => file_stem(&p.name),
        Document::Mission(m) => file_stem(&m.name),
        Document::Request(r) => file_stem(r.overlay.as_deref().unwrap_or("request")),
        Document::Team(_) => "team".to_string(),
    };
    Ok(
        json!({ "format": body.format, "filename": format!("{stem}.{ext}"), "media_type": media, "text": text }),
    )
}

/// The body of `POST /api/team`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeamBody {
    /// The team: its JSON object or a team file's text.
    pub team: Value,
}

/// `POST /api/team`: the team read and checked, as JSON and as its TOML file.
pub async fn team(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<TeamBody>,
) -> Result<Json<Value>, ApiError> {
    state.heavy(move |_| team_read(&body)).await.map(Json)
}

/// The answer of `POST /api/team`.
pub fn team_read(body: &TeamBody) -> Result<Value, ApiError> {
    let team = inputs::team("team", &body.team)?;
    Ok(json!({ "team": team, "toml": team.to_toml() }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_stems_are_safe() {
        assert_eq!(file_stem("shore patrol/../x"), "shore-patrol----x");
        assert_eq!(file_stem("..."), "armada");
    }
}
