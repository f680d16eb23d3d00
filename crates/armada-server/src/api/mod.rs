//! The JSON API under `/api` (docs/api.md documents every endpoint): the routes, and the JSON
//! answers for an unknown path (404) and a method a path does not take (405).

pub mod cases;
pub mod documents;
pub mod plan;
pub mod reference;
pub mod repair;
pub mod simulate;

use crate::error::ApiError;
use crate::state::AppState;
use axum::Router;
use axum::extract::OriginalUri;
use axum::http::{Method, StatusCode};
use axum::routing::{get, post};

/// The API's routes (to be nested under `/api`).
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/info", get(reference::info))
        .route("/vocabulary", get(reference::vocabulary_doc))
        .route("/primitives", get(reference::primitives))
        .route("/maps", get(reference::maps))
        .route("/maps/{name}", get(reference::map))
        .route("/team/example", get(reference::example_team))
        .route("/team", post(documents::team))
        .route("/plan", post(plan::plan))
        .route("/assemble", post(plan::assemble))
        .route("/simulate", post(simulate::simulate))
        .route("/repair", post(repair::repair))
        .route("/worlds", get(simulate::worlds))
        .route("/validate", post(documents::validate))
        .route("/export", post(documents::export))
        .route("/import", post(documents::import))
        .route("/cases", get(cases::list).post(cases::add))
        .route("/cases/query", post(cases::query))
        .route("/cases/{id}", get(cases::get))
        .route("/cases/{id}/rate", post(cases::rate))
        .fallback(unknown)
        .method_not_allowed_fallback(not_allowed)
}

async fn unknown(method: Method, OriginalUri(uri): OriginalUri) -> ApiError {
    ApiError::not_found(format!("no such endpoint: {method} {} (docs/api.md lists them)", uri.path()))
}

async fn not_allowed(method: Method, OriginalUri(uri): OriginalUri) -> ApiError {
    ApiError::new(
        StatusCode::METHOD_NOT_ALLOWED,
        format!("{} does not take {method} (docs/api.md says which methods it takes)", uri.path()),
    )
}
