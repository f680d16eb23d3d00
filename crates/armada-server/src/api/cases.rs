//! The case library over HTTP: `GET /api/cases` (list and search), `GET /api/cases/{id}`
//! (a case, its FSAs and its TOML), `POST /api/cases` (add a case document, or save a plan's
//! robot FSA as a new case), `POST /api/cases/{id}/rate` (good or bad), `POST
//! /api/cases/query` (retrieval by features, as the planner retrieves).
//!
//! Every store call runs on a blocking thread under the store's one lock, so two requests never
//! interleave inside the library, and every write is one SQLite transaction. A case saved from
//! a plan is made as heavy work from the server's copy of the library, outside the lock; only
//! its insertion takes the lock.

use crate::body::JsonBody;
use crate::error::ApiError;
use crate::inputs;
use armada_cbr::store::sqlite::system_now;
use armada_cbr::{
    Case, CaseKind, CaseStore, CaseSummary, Query, SaveAs, Verdict, case_from_plan_in, features,
};
use armada_mission::suggest::did_you_mean;
use armada_mission::value::Value;
use axum::Json;
use axum::extract::{Path, Query as UrlQuery, State};
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::BTreeMap;

use crate::state::AppState;

/// The query string of `GET /api/cases`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ListParams {
    /// Words that must each appear in the case's id, name or what it is for (any case).
    #[serde(default)]
    pub q: Option<String>,
    /// Only cases of this kind: `task`, `runtime-bidder`, `runtime-leader`.
    #[serde(default)]
    pub kind: Option<String>,
}

/// A case in a listing.
#[derive(Debug, Serialize)]
pub struct Listed {
    #[serde(flatten)]
    summary: CaseSummary,
    /// The rating from 0 to 1.
    score: f64,
}

fn kind_of(field: &str, k: &str) -> Result<CaseKind, ApiError> {
    CaseKind::from_name(k).ok_or_else(|| {
        ApiError::invalid(
            field,
            format!("{field}: expected task, runtime-bidder or runtime-leader, found \"{k}\""),
        )
    })
}

fn matches_words(s: &CaseSummary, words: &[String]) -> bool {
    let hay = format!("{} {} {}", s.id, s.name, s.key.as_deref().unwrap_or("")).to_lowercase();
    words.iter().all(|w| hay.contains(w.as_str()))
}

/// `GET /api/cases`.
pub async fn list(
    State(state): State<AppState>,
    params: Result<UrlQuery<ListParams>, axum::extract::rejection::QueryRejection>,
) -> Result<Json<serde_json::Value>, ApiError> {
    let UrlQuery(params) =
        params.map_err(|e| ApiError::bad_request(None, format!("the query string: {}", e.body_text())))?;
    let kind = params.kind.as_deref().filter(|k| !k.is_empty()).map(|k| kind_of("kind", k)).transpose()?;
    let words: Vec<String> =
        params.q.as_deref().unwrap_or("").split_whitespace().map(str::to_lowercase).collect();
    let list = state.read_store(|store| Ok(store.list()?)).await?;
    let cases: Vec<Listed> = list
        .into_iter()
        .filter(|s| kind.is_none_or(|k| s.kind == k) && matches_words(s, &words))
        .map(|summary| Listed { score: summary.rating.value(), summary })
        .collect();
    Ok(Json(json!({ "cases": cases })))
}

/// `GET /api/cases/{id}`.
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<serde_json::Value>, ApiError> {
    let case = state.read_store(move |store| Ok(store.get(&id)?)).await?;
    Ok(Json(json!({
        "case": case.to_json_value(),
        "toml": case.to_toml(),
        "score": case.rating.value(),
        "diagnostics": case.validate(),
    })))
}

/// The body of `POST /api/cases`: a case document, or a plan's robot FSA to save as one.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddBody {
    /// A case document: its TOML text or its JSON object.
    #[serde(default)]
    pub case: Option<serde_json::Value>,
    /// A plan whose robot's FSA becomes the case.
    #[serde(default)]
    pub plan: Option<serde_json::Value>,
    /// The robot whose FSA it is.
    #[serde(default)]
    pub robot: Option<String>,
    /// The new case's id.
    #[serde(default)]
    pub id: Option<String>,
    /// The new case's name.
    #[serde(default)]
    pub name: Option<String>,
    /// Notes for whoever retrieves it.
    #[serde(default)]
    pub notes: Option<String>,
}

fn required<'a>(v: &'a Option<String>, field: &str, what: &str) -> Result<&'a str, ApiError> {
    match v.as_deref().map(str::trim) {
        Some(s) if !s.is_empty() => Ok(s),
        _ => Err(ApiError::invalid(field, format!("{field}: expected {what}, found none"))),
    }
}

/// The case a body of `POST /api/cases` adds: its document read, or the plan's robot FSA saved
/// as a case (reading `library` for the slots' cases).
pub fn case_of(body: &AddBody, library: &dyn CaseStore) -> Result<Case, ApiError> {
    match (&body.case, &body.plan) {
        (Some(_), Some(_)) => Err(ApiError::invalid(
            "case",
            "case: expected a case document or a plan to save from, found both",
        )),
        (None, None) => Err(ApiError::invalid(
            "case",
            "case: expected a case document (\"case\") or a plan with a robot, an id and a name (\"plan\"), found neither",
        )),
        (Some(doc), None) => {
            let now = system_now();
            match doc {
                serde_json::Value::String(text) => {
                    Case::from_toml(text, now).map_err(|e| ApiError::parse("case", &e))
                }
                serde_json::Value::Object(_) => Case::from_json(&doc.to_string(), now)
                    .map_err(|e| ApiError::invalid("case", format!("case: {}", e.message))),
                _ => Err(ApiError::invalid("case", "case: expected a case's TOML text or its JSON object")),
            }
        }
        (None, Some(p)) => {
            let plan = inputs::plan("plan", p)?;
            let robot = required(&body.robot, "robot", "the robot whose FSA becomes the case")?.to_string();
            let id = required(&body.id, "id", "an id for the new case")?.to_string();
            armada_cbr::case::check_id(&id).map_err(|m| ApiError::invalid("id", format!("id: {m}")))?;
            let name = required(&body.name, "name", "a name for the new case (what it does, in a line)")?
                .to_string();
            let notes = body.notes.clone().unwrap_or_default();
            let save = SaveAs { id, name, notes, saved_by: "armada serve".into(), now: system_now() };
            case_from_plan_in(library, &plan, &robot, &save)
                .map_err(|e| ApiError::invalid("robot", format!("robot: {e}")))
        }
    }
}

/// `POST /api/cases`.
pub async fn add(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<AddBody>,
) -> Result<(StatusCode, Json<serde_json::Value>), ApiError> {
    let library = state.library().await?;
    let case = state.heavy(move |_| case_of(&body, &*library)).await?;
    let case = state
        .with_store(move |store| {
            store.insert(case.clone())?;
            Ok(case)
        })
        .await?;
    Ok((
        StatusCode::CREATED,
        Json(json!({ "case": case.to_json_value(), "toml": case.to_toml(), "diagnostics": case.validate() })),
    ))
}

/// The body of `POST /api/cases/{id}/rate`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateBody {
    /// `good` or `bad`.
    pub verdict: String,
}

/// `POST /api/cases/{id}/rate`.
pub async fn rate(
    State(state): State<AppState>,
    Path(id): Path<String>,
    JsonBody(body): JsonBody<RateBody>,
) -> Result<Json<serde_json::Value>, ApiError> {
    let verdict = Verdict::from_name(&body.verdict).ok_or_else(|| {
        ApiError::invalid("verdict", format!("verdict: expected good or bad, found \"{}\"", body.verdict))
    })?;
    let (id, rating) = state
        .with_store(move |store| {
            let rating = store.rate(&id, verdict, system_now())?;
            Ok((id, rating))
        })
        .await?;
    Ok(Json(json!({ "id": id, "good": rating.good, "bad": rating.bad, "score": rating.value() })))
}

/// The body of `POST /api/cases/query`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QueryBody {
    /// The features asked: name to value (a symbol, a number, or `"*"`).
    #[serde(default)]
    pub features: BTreeMap<String, Value>,
    /// Only cases of this kind.
    #[serde(default)]
    pub kind: Option<String>,
    /// How many to give (default 5, at most 50).
    #[serde(default)]
    pub top: Option<usize>,
}

/// `POST /api/cases/query`.
pub async fn query(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<QueryBody>,
) -> Result<Json<serde_json::Value>, ApiError> {
    let kind = body.kind.as_deref().map(|k| kind_of("kind", k)).transpose()?;
    let top = body.top.unwrap_or(5);
    if !(1..=50).contains(&top) {
        return Err(ApiError::invalid("top", format!("top: expected 1 to 50, found {top}")));
    }
    let mut pairs = Vec::new();
    for (k, v) in &body.features {
        let text = match v {
            Value::Text(s) => s.clone(),
            Value::Int(_) | Value::Float(_) | Value::Bool(_) => v.to_string(),
            Value::List(_) => {
                return Err(ApiError::invalid(
                    &format!("features.{k}"),
                    format!("features.{k}: expected a symbol or a number, found a list"),
                ));
            }
        };
        pairs.push(format!("{k}={text}"));
    }
    let q = Query::from_pairs(kind, pairs.iter().map(String::as_str))
        .map_err(|m| ApiError::invalid("features", format!("features: {m}")))?;
    let found = state
        .read_store(move |store| {
            let mut known: Vec<String> = features::known_features().into_iter().map(str::to_string).collect();
            known.extend(store.index().feature_names().map(str::to_string));
            for name in q.features.keys() {
                if !known.contains(name) {
                    return Err(ApiError::invalid(
                        &format!("features.{name}"),
                        format!(
                            "features.{name}: neither armada's vocabulary nor any case has this feature{}",
                            did_you_mean(name, known.iter().map(String::as_str))
                        ),
                    ));
                }
            }
            Ok((q.describe(), store.retrieve(&q, top)))
        })
        .await?;
    Ok(Json(json!({ "query": found.0, "matches": found.1 })))
}
