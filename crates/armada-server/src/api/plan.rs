//! `POST /api/plan` (the pre-mission and hybrid designs) and `POST /api/assemble` (the
//! runtime design): the body's documents are read, checked against the limits, and handed to
//! armada-planner with a copy of the case library (the store's lock is not held while it
//! plans), as heavy work ([`AppState::heavy`]); the answer is the plan document itself, the one
//! `armada plan -o` writes. A plan whose tasks could not all be allocated is an answer, not an
//! error: `status` is `"failed"` and `failures` says, per task, why and what would fix it.

use crate::body::JsonBody;
use crate::error::ApiError;
use crate::inputs;
use crate::state::{AppState, MAX_COORDINATE, MAX_ROBOTS, MAX_TASKS};
use armada_cnp::Allocator;
use armada_mission::catalogue::{catalogue, check_value};
use armada_mission::fsa::Params;
use armada_mission::plan::Plan;
use armada_mission::request::{CnpMode, Request};
use armada_mission::suggest::did_you_mean;
use armada_mission::team::Team;
use armada_mission::value::{Point, Value};
use armada_planner::{Options, PlanError, RuntimeRequest, assemble_runtime, plan_hybrid, plan_premission};
use axum::Json;
use axum::extract::State;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The allocators, by name.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AllocatorName {
    /// The paper's sequential auction.
    #[default]
    Cnp,
    /// The most tasks, then the greatest total bid.
    Optimal,
}

/// The body of `POST /api/plan`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanBody {
    /// The request: its JSON object, or the text of a `.feature.data` or TOML request.
    pub request: serde_json::Value,
    /// The team: its JSON object or the text of a team file; the example team if none.
    #[serde(default)]
    pub team: Option<serde_json::Value>,
    /// The allocator, `cnp` (default) or `optimal`.
    #[serde(default)]
    pub allocator: AllocatorName,
    /// The hybrid design (also when the request says `CNP_MODE_PREMISSION_AND_RUNTIME`).
    #[serde(default)]
    pub hybrid: bool,
}

/// The body of `POST /api/assemble`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssembleBody {
    /// The mission type: `nmc`, `intercept`, `track`, `inspect` (or their vocabulary names).
    pub mission_type: String,
    /// The robots available, as for `/api/plan`; the example team if none.
    #[serde(default)]
    pub team: Option<serde_json::Value>,
    /// Where each robot deploys, by robot id; a robot not named deploys where it starts.
    #[serde(default)]
    pub deploy: BTreeMap<String, Point>,
    /// Global parameters of the mission (MaxVelocity, Aggressiveness ...).
    #[serde(default)]
    pub globals: BTreeMap<String, Value>,
}

/// Checks that a point is a place on a map: finite and within [`MAX_COORDINATE`].
pub fn check_point(field: &str, p: &Point) -> Result<(), ApiError> {
    if p.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE) {
        Ok(())
    } else {
        Err(ApiError::invalid(
            field,
            format!(
                "{field}: expected a point [x, y] within {MAX_COORDINATE} map units of the origin, found [{}, {}]",
                p[0], p[1]
            ),
        ))
    }
}

/// The team of a body, or `example`, checked against the limits.
pub fn team_or(example: &Team, team: Option<&serde_json::Value>) -> Result<Team, ApiError> {
    let team = match team {
        Some(v) => inputs::team("team", v)?,
        None => example.clone(),
    };
    for (i, r) in team.robots.iter().enumerate() {
        check_point(&format!("team.robot[{i}].position"), &r.position)?;
    }
    if team.robots.len() > MAX_ROBOTS {
        return Err(ApiError::invalid(
            "team",
            format!("team: expected at most {MAX_ROBOTS} robots, found {}", team.robots.len()),
        ));
    }
    Ok(team)
}

fn check_request_size(request: &Request) -> Result<(), ApiError> {
    if request.tasks.len() > MAX_TASKS {
        return Err(ApiError::invalid(
            "request",
            format!("request: expected at most {MAX_TASKS} tasks, found {}", request.tasks.len()),
        ));
    }
    for (i, t) in request.tasks.iter().enumerate() {
        for p in t.location.iter() {
            check_point(&format!("request.tasks[{i}].location"), p)?;
        }
        for p in &t.via {
            check_point(&format!("request.tasks[{i}].via"), p)?;
        }
    }
    Ok(())
}

/// A planner error as an API error, naming the field it concerns.
pub fn plan_error(e: PlanError) -> ApiError {
    match e {
        PlanError::InvalidRequest(d) => ApiError::diagnostics("request", "request", d),
        PlanError::Store(s) => ApiError::from(s),
        PlanError::UnknownMissionType { .. } | PlanError::NoRuntimeCase { .. } => {
            ApiError::invalid("mission_type", e.to_string())
        }
        PlanError::EmptyTeam | PlanError::NoBidders { .. } => ApiError::invalid("team", e.to_string()),
        PlanError::UnknownRobot { .. } => ApiError::invalid("deploy", e.to_string()),
        PlanError::Spec(_) | PlanError::NoCase { .. } | PlanError::Adapt { .. } => {
            ApiError::invalid("request", e.to_string())
        }
        PlanError::AdaptRuntime { .. } => ApiError::invalid("mission_type", e.to_string()),
    }
}

/// What `POST /api/plan` plans, read from its body.
pub struct PlanInput {
    /// The request.
    pub request: Request,
    /// The team, the example team if the body gave none.
    pub team: Team,
    /// The allocator.
    pub options: Options,
    /// Whether the plan is of the hybrid design.
    pub hybrid: bool,
}

/// Reads and checks the body of `POST /api/plan` (`example`: the team if it gives none).
pub fn plan_input(example: &Team, body: &PlanBody) -> Result<PlanInput, ApiError> {
    let request = inputs::request("request", &body.request)?;
    check_request_size(&request)?;
    let team = team_or(example, body.team.as_ref())?;
    let options = Options {
        allocator: match body.allocator {
            AllocatorName::Cnp => Allocator::Cnp,
            AllocatorName::Optimal => Allocator::Optimal,
        },
    };
    let hybrid = body.hybrid || request.cnp == Some(CnpMode::Hybrid);
    Ok(PlanInput { request, team, options, hybrid })
}

/// `POST /api/plan`.
pub async fn plan(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<PlanBody>,
) -> Result<Json<Plan>, ApiError> {
    let library = state.library().await?;
    let example = state.example_team.clone();
    let plan = state
        .heavy(move |_| {
            let input = plan_input(&example, &body)?;
            let made = if input.hybrid {
                plan_hybrid(&input.request, &input.team, &*library, &input.options)
            } else {
                plan_premission(&input.request, &input.team, &*library, &input.options)
            };
            made.map_err(plan_error)
        })
        .await?;
    Ok(Json(plan))
}

/// Checks the globals against the catalogue's global parameters.
pub fn check_globals(globals: &BTreeMap<String, Value>) -> Result<Params, ApiError> {
    let cat = catalogue();
    let mut out = Params::new();
    for (name, value) in globals {
        let field = format!("globals.{name}");
        let Some(spec) = cat.global(name) else {
            return Err(ApiError::invalid(
                &field,
                format!(
                    "{field}: expected a global parameter ({}), found \"{name}\"{}",
                    cat.globals.iter().map(|g| g.name.as_str()).collect::<Vec<_>>().join(", "),
                    did_you_mean(name, cat.globals.iter().map(|g| g.name.as_str()))
                ),
            ));
        };
        check_value(spec, value).map_err(|m| ApiError::invalid(&field, format!("{field}: {m}")))?;
        out.insert(name.clone(), value.clone());
    }
    Ok(out)
}

/// Reads and checks the body of `POST /api/assemble` (`example`: the team if it gives none).
pub fn assemble_input(example: &Team, body: AssembleBody) -> Result<(RuntimeRequest, Team), ApiError> {
    let team = team_or(example, body.team.as_ref())?;
    let globals = check_globals(&body.globals)?;
    for (robot, p) in &body.deploy {
        check_point(&format!("deploy.{robot}"), p)?;
    }
    Ok((RuntimeRequest { mission_type: body.mission_type, deploy: body.deploy, globals }, team))
}

/// `POST /api/assemble`.
pub async fn assemble(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<AssembleBody>,
) -> Result<Json<Plan>, ApiError> {
    let library = state.library().await?;
    let example = state.example_team.clone();
    let plan = state
        .heavy(move |_| {
            let (request, team) = assemble_input(&example, body)?;
            assemble_runtime(&request, &team, &*library).map_err(plan_error)
        })
        .await?;
    Ok(Json(plan))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globals_are_checked_against_the_catalogue() {
        let mut g = BTreeMap::new();
        g.insert("MaxVelocity".to_string(), Value::Float(8.0));
        assert!(check_globals(&g).is_ok());
        g.insert("Aggressiveness".to_string(), Value::Float(7.0));
        let e = check_globals(&g).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("globals.Aggressiveness"));
        let mut g = BTreeMap::new();
        g.insert("MaxVelocty".to_string(), Value::Float(8.0));
        let e = check_globals(&g).unwrap_err();
        assert!(e.message.contains("did you mean \"MaxVelocity\"?"), "{}", e.message);
    }
}
