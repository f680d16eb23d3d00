//! `POST /api/repair`: mission repair for the rehearsal view. armada-repair rehearses the plan
//! (same seed and faults as the page's rehearsal), finds the problems an operator would
//! complain about, each with its robot, state and time, adds the operator's own complaints
//! (made on the page by clicking a robot or a point of the rehearsal), and ranks concrete
//! repairs per problem, each rehearsed again on the same seed. With `apply`, the answer also
//! carries the plan with that repair made and the rehearsal before and after it.
//!
//! The finding, proposing, rehearsing and ranking are armada-repair's; this module reads the
//! body, checks it, and runs the repair on a blocking thread with a rehearsal permit, reading
//! the case library (for "retrieve a different case") under its lock.

use crate::api::simulate::{check_fault_robots, check_faults, scenario_for};
use crate::body::JsonBody;
use crate::error::ApiError;
use crate::inputs;
use crate::state::{AppState, MAX_SIM_TIME};
use armada_mission::plan::Design;
use armada_mission::value::Value as MissionValue;
use armada_repair::complaint::Complaint;
use armada_repair::{Options, check_complaint, diagnose, edits};
use armada_sim::scenario::FaultSpec;
use axum::Json;
use axum::extract::State;
use serde::Deserialize;
use serde_json::{Value, json};

/// The most complaints one request may make (each adds rehearsals of its candidate repairs).
pub const MAX_COMPLAINTS: usize = 20;

/// The body of `POST /api/repair`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepairBody {
    /// The plan: its JSON object, or the text of a plan document.
    pub plan: Value,
    /// The seed of every rehearsal (default 1).
    #[serde(default = "one")]
    pub seed: u64,
    /// Faults to strike in every rehearsal, as for `/api/simulate`.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// Stop every rehearsal at this simulated time, as for `/api/simulate`.
    #[serde(default)]
    pub time_limit: Option<f64>,
    /// The operator's complaints, in the command line's words: `task:N`, `robot:ID`,
    /// `point:ROBOT:X,Y[=X,Y]`, `behavior:ROBOT:STATE`, `zone:X,Y;X,Y;X,Y`.
    #[serde(default)]
    pub complaints: Vec<String>,
    /// The number of the repair to make.
    #[serde(default)]
    pub apply: Option<usize>,
}

fn one() -> u64 {
    1
}

/// `POST /api/repair`.
pub async fn repair(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<RepairBody>,
) -> Result<Json<Value>, ApiError> {
    if let Some(t) = body.time_limit {
        if !(t > 0.0 && t <= MAX_SIM_TIME) {
            return Err(ApiError::invalid(
                "time_limit",
                format!("time_limit: expected seconds above 0 and at most {MAX_SIM_TIME}, found {t}"),
            ));
        }
    }
    check_faults(&body.faults)?;
    if body.complaints.len() > MAX_COMPLAINTS {
        return Err(ApiError::invalid(
            "complaints",
            format!("complaints: expected at most {MAX_COMPLAINTS}, found {}", body.complaints.len()),
        ));
    }
    let plan = inputs::plan("plan", &body.plan)?;
    if plan.design == Design::Runtime {
        return Err(ApiError::invalid(
            "plan",
            "plan: expected a pre-mission or hybrid plan, found a runtime plan (its tasks are found as it runs, so repair has no planned task to change)",
        ));
    }
    let mut complaints = Vec::new();
    for (i, text) in body.complaints.iter().enumerate() {
        let field = format!("complaints[{i}]");
        let c = Complaint::parse(text).map_err(|m| ApiError::invalid(&field, format!("{field}: {m}")))?;
        check_complaint(&plan, &c).map_err(|m| ApiError::invalid(&field, format!("{field}: {text}: {m}")))?;
        complaints.push(c);
    }
    for (i, c) in complaints.iter().enumerate() {
        let points: Vec<[f64; 2]> = match c {
            Complaint::Zone { corners } => corners.clone(),
            Complaint::Point { near, to, .. } => std::iter::once(*near).chain(*to).collect(),
            _ => vec![],
        };
        for p in &points {
            crate::api::plan::check_point(&format!("complaints[{i}]"), p)?;
        }
    }
    // The rehearsal's limit as /api/simulate would set it: the body's, else the plan's own
    // (capped at the server's longest).
    let scenario = scenario_for(&plan, body.time_limit)?;
    check_fault_robots(&body.faults, &scenario.team)?;
    let own = plan.globals.get("MissionTime").and_then(MissionValue::as_f64).filter(|t| *t > 0.0);
    let time_limit = body.time_limit.or_else(|| {
        let natural = own.unwrap_or(scenario.time_limit);
        (natural > MAX_SIM_TIME).then_some(MAX_SIM_TIME)
    });
    let opts = Options { seed: body.seed, time_limit, faults: body.faults, complaints };
    let apply = body.apply;
    let permit = state
        .simulations
        .clone()
        .acquire_owned()
        .await
        .map_err(|_| ApiError::internal("the server is shutting down"))?;
    let seed = opts.seed;
    let answer = state
        .with_store(move |store| {
            let _permit = permit;
            let report = diagnose(&plan, Some(&*store), &opts)
                .map_err(|e| ApiError::invalid("plan", format!("plan: cannot be rehearsed: {e}")))?;
            let mut out = serde_json::to_value(&report)
                .map_err(|e| ApiError::internal(format!("the repair report: {e}")))?;
            out["seed"] = seed.into();
            if let Some(k) = apply {
                let Some(r) = report.repairs.iter().find(|r| r.number == k) else {
                    let message = match report.repairs.len() {
                        0 => format!("apply: the rehearsal shows nothing to repair, found repair {k}"),
                        n => format!("apply: expected a repair number from 1 to {n}, found {k}"),
                    };
                    return Err(ApiError::invalid("apply", message));
                };
                let fixed = edits::apply(&plan, &r.edit)
                    .map_err(|e| ApiError::invalid("apply", format!("apply: repair {k}: {e}")))?;
                out["applied"] = json!({
                    "number": k,
                    "description": r.description,
                    "reason": r.reason,
                    "fixed": r.fixed,
                    "before": report.before,
                    "after": r.after,
                    "plan": fixed,
                });
            }
            Ok(out)
        })
        .await?;
    Ok(Json(answer))
}
