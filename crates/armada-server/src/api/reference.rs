//! What the page builds its controls from: `GET /api/info` (the server, the library, the
//! limits), `GET /api/vocabulary` (task types, features and their options, global parameters,
//! mission types), `GET /api/primitives` (behaviours and triggers with typed parameters),
//! `GET /api/maps` and `GET /api/maps/{name}` (the built-in maps: land, places, mines, size),
//! `GET /api/team/example` (the team the wizard opens with).

use crate::error::ApiError;
use crate::state::{AppState, MAX_ROBOTS, MAX_SIM_TIME, MAX_TASKS};
use armada_mission::catalogue::{Catalogue, catalogue};
use armada_mission::suggest::did_you_mean;
use armada_mission::team::Team;
use armada_mission::vocabulary::{Vocabulary, vocabulary};
use armada_sim::scenario::{BUILTIN_MAPS, builtin_map};
use axum::Json;
use axum::extract::{Path, State};
use serde_json::{Value, json};

/// `GET /api/info`.
pub async fn info(State(state): State<AppState>) -> Result<Json<Value>, ApiError> {
    let cases = state.read_store(|store| Ok(store.len())).await?;
    Ok(Json(json!({
        "name": "armada",
        "version": env!("CARGO_PKG_VERSION"),
        "store": &*state.store_name,
        "cases": cases,
        "token_required": state.token.is_some(),
        "limits": {
            "body_bytes": state.body_limit,
            "tasks": MAX_TASKS,
            "robots": MAX_ROBOTS,
            "simulated_seconds": MAX_SIM_TIME,
            "body_timeout_seconds": state.body_timeout.as_secs_f64(),
            "budget_seconds": state.budget.as_secs_f64(),
        },
    })))
}

/// `GET /api/vocabulary`.
pub async fn vocabulary_doc() -> Json<&'static Vocabulary> {
    Json(vocabulary())
}

/// `GET /api/primitives`.
pub async fn primitives() -> Json<&'static Catalogue> {
    Json(catalogue())
}

/// The overlay name a request gives for a built-in map (`sea-mines` -> `sea_mines_ovl`),
/// which `armada_sim::rehearsal::map_for_overlay` reads back.
pub fn overlay_name(map: &str) -> String {
    format!("{}_ovl", map.replace('-', "_"))
}

/// `GET /api/maps`.
pub async fn maps() -> Json<Value> {
    let list: Vec<Value> = BUILTIN_MAPS
        .iter()
        .filter_map(|name| {
            let (m, mines) = builtin_map(name)?;
            Some(json!({
                "name": name, "overlay": overlay_name(name), "width": m.width, "height": m.height,
                "places": m.places.len(), "mines": mines.len(),
            }))
        })
        .collect();
    Json(json!({ "maps": list }))
}

/// `GET /api/maps/{name}`.
pub async fn map(Path(name): Path<String>) -> Result<Json<Value>, ApiError> {
    let base = armada_sim::rehearsal::map_for_overlay(&name).unwrap_or("");
    let Some((m, mines)) = builtin_map(base) else {
        return Err(ApiError::not_found(format!(
            "expected a built-in map ({}), found \"{name}\"{}",
            BUILTIN_MAPS.join(", "),
            did_you_mean(&name, BUILTIN_MAPS.iter().copied())
        )));
    };
    Ok(Json(json!({ "name": base, "overlay": overlay_name(base), "map": m, "mines": mines })))
}

/// `GET /api/team/example`.
pub async fn example_team(State(state): State<AppState>) -> Json<Team> {
    Json((*state.example_team).clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlay_names_read_back_as_their_maps() {
        for name in BUILTIN_MAPS {
            assert_eq!(armada_sim::rehearsal::map_for_overlay(&overlay_name(name)), Some(name));
        }
    }
}
