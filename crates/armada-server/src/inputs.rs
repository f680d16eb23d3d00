//! The documents a request body carries, read into armada's models: a mission request, a team
//! or a plan, each given as its JSON object or as the text of one of its files
//! (`.feature.data`, TOML or JSON). Every error names the field, and for text the line and
//! column, and says what was expected and what was found. The reading itself is
//! armada-mission's; this module only says which field a document came from.

use crate::error::ApiError;
use armada_mission::document::{self, Document, Format};
use armada_mission::plan::Plan;
use armada_mission::request::Request;
use armada_mission::team::Team;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// What a JSON value is, for messages.
fn describe(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "text",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

/// Deserialises an object, naming the inner field at fault (`team.robot[1].fuel`).
fn from_object<T: DeserializeOwned>(field: &str, v: &Value) -> Result<T, ApiError> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let at = match crate::body::field_at_fault(&e.path().to_string(), &e.inner().to_string()) {
            Some(inner) => format!("{field}.{inner}"),
            None => field.to_string(),
        };
        ApiError::invalid(
            &at,
            format!("{at}: {}", armada_mission::error::plain_serde_message(&e.into_inner().to_string())),
        )
    })
}

/// Reads a document given as text, telling its format from its content.
fn from_text(field: &str, text: &str) -> Result<Document, ApiError> {
    let format = document::detect_format("", text);
    document::parse(format, field, text).map_err(|e| ApiError::parse(field, &e))
}

/// A mission request: its JSON object, or the text of a `.feature.data` or TOML request.
pub fn request(field: &str, v: &Value) -> Result<Request, ApiError> {
    match v {
        Value::Object(_) => {
            let r: Request = from_object(field, v)?;
            // The model's own reader checks the document's kind and version.
            Request::from_json(&v.to_string())
                .map_err(|e| ApiError::invalid(field, format!("{field}: {}", e.message)))?;
            Ok(r)
        }
        Value::String(text) => match from_text(field, text)? {
            Document::Request(r) => Ok(r),
            other => Err(ApiError::invalid(
                field,
                format!(
                    "{field}: expected a mission request (.feature.data, TOML or JSON), found a {}",
                    other.kind()
                ),
            )),
        },
        other => Err(ApiError::invalid(
            field,
            format!(
                "{field}: expected a request (its JSON object, or the text of a .feature.data or TOML request), found {}",
                describe(other)
            ),
        )),
    }
}

/// A team: its JSON object (`{"robot": [...]}`), or the text of a team file.
pub fn team(field: &str, v: &Value) -> Result<Team, ApiError> {
    match v {
        Value::Object(_) => {
            let _shape: Team = from_object(field, v)?;
            // The model's reader checks what the shape cannot: unique ids, fuel, ranges.
            Team::from_json(&v.to_string())
                .map_err(|e| ApiError::invalid(field, format!("{field}: {}", e.message)))
        }
        Value::String(text) => {
            // A team file is TOML; a JSON text is read as JSON.
            let parsed = if document::detect_format("", text) == Format::Json {
                Team::from_json(text)
            } else {
                Team::from_toml(text)
            };
            parsed.map_err(|e| ApiError::parse(field, &e))
        }
        other => Err(ApiError::invalid(
            field,
            format!(
                "{field}: expected a team (its JSON object with a \"robot\" list, or the text of a team file), found {}",
                describe(other)
            ),
        )),
    }
}

/// A plan: its JSON object, or the text of a plan document (JSON or TOML).
pub fn plan(field: &str, v: &Value) -> Result<Plan, ApiError> {
    match v {
        Value::Object(_) => {
            let _shape: Plan = from_object(field, v)?;
            Plan::from_json(&v.to_string())
                .map_err(|e| ApiError::invalid(field, format!("{field}: {}", e.message)))
        }
        Value::String(text) => match from_text(field, text)? {
            Document::Plan(p) => Ok(*p),
            other => Err(ApiError::invalid(
                field,
                format!("{field}: expected a plan (kind = \"plan\"), found a {}", other.kind()),
            )),
        },
        other => Err(ApiError::invalid(
            field,
            format!(
                "{field}: expected a plan (its JSON object, or the text of a plan document), found {}",
                describe(other)
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_request_reads_from_feature_data_text_and_names_the_line() {
        let fig8 = include_str!("../../../examples/fig8.feature.data");
        let r = request("request", &json!(fig8)).unwrap();
        assert_eq!(r.tasks.len(), 1);
        let e = request("request", &json!("overlay shore_ovl\ntask x \"InterceptTask\"\n")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("request"));
        assert_eq!(e.line, Some(2));
        let e = request("request", &json!(7)).unwrap_err();
        assert!(e.message.ends_with("found a number"), "{}", e.message);
    }

    #[test]
    fn a_team_object_names_the_robot_field_at_fault() {
        let e = team(
            "team",
            &json!({"robot": [{"id": "a", "vehicle": "USV", "position": [1, 2], "fuel": "full"}]}),
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("team.robot[0].fuel"), "{}", e.message);
        let e =
            team("team", &json!({"robot": [{"id": "a", "vehicle": "USV", "position": [1, 2], "fuel": 1.5}]}))
                .unwrap_err();
        assert!(e.message.contains("robot \"a\""), "{}", e.message);
        let t = team("team", &json!(include_str!("../../../examples/team.toml"))).unwrap();
        assert_eq!(t.robots.len(), 8);
    }
}
