//! `POST /api/repair`: mission repair for the rehearsal view. armada-repair rehearses the plan
//! (same seed and faults as the page's rehearsal), finds the problems an operator would
//! complain about, each with its robot, state and time, adds the operator's own complaints
//! (made on the page by clicking a robot or a point of the rehearsal, or by drawing a zone the
//! robots must keep out of), and ranks concrete repairs per problem, each rehearsed again on
//! the same seed. With `apply`, the answer also carries the plan with that repair made and the
//! rehearsal before and after it.
//!
//! The finding, proposing, rehearsing and ranking are armada-repair's; this module reads the
//! body, checks it, and runs the repair as heavy work with a rehearsal permit
//! ([`AppState::rehearsal`]). The case library (which repair reads for "retrieve a different
//! case") is not held while the rehearsals run: repair reads the server's copy of it
//! ([`Library`]), taken under the store's lock, which is then released.

use crate::api::simulate::{check_fault_robots, check_faults, scenario_for};
use crate::body::JsonBody;
use crate::error::ApiError;
use crate::inputs;
use crate::library::Library;
use crate::state::{AppState, MAX_SIM_TIME};
use armada_cbr::CaseStore;
use armada_mission::plan::{Design, Plan};
use armada_mission::value::Value as MissionValue;
use armada_repair::complaint::Complaint;
use armada_repair::{Options, RepairError, Report, check_complaint, diagnose, edits};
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

/// What `POST /api/repair` repairs, read from its body.
pub struct RepairInput {
    /// The plan.
    pub plan: Plan,
    /// The rehearsals' seed, faults, time limit, and the complaints.
    pub opts: Options,
    /// The number of the repair to make.
    pub apply: Option<usize>,
}

/// Reads and checks the body of `POST /api/repair`.
pub fn repair_input(body: RepairBody) -> Result<RepairInput, ApiError> {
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
    Ok(RepairInput { plan, opts, apply: body.apply })
}

/// `POST /api/repair`.
pub async fn repair(
    State(state): State<AppState>,
    JsonBody(body): JsonBody<RepairBody>,
) -> Result<Json<Value>, ApiError> {
    let library = state.library().await?;
    let answer = state
        .rehearsal(move |_| {
            let input = repair_input(body)?;
            let report = diagnose_on(&input.plan, &library, &input.opts)?;
            answer(&input.plan, &report, input.opts.seed, input.apply)
        })
        .await?;
    Ok(Json(answer))
}

fn not_rehearsable(e: RepairError) -> ApiError {
    ApiError::invalid("plan", format!("plan: cannot be rehearsed: {e}"))
}

/// Diagnoses the plan on the copy of the case library. It takes no lock: it is given no
/// handle to the store.
pub fn diagnose_on(plan: &Plan, library: &Library, opts: &Options) -> Result<Report, ApiError> {
    diagnose(plan, Some(library as &dyn CaseStore), opts).map_err(not_rehearsable)
}

/// The answer: the report, the seed and, with `apply`, the plan with that repair made.
fn answer(plan: &Plan, report: &Report, seed: u64, apply: Option<usize>) -> Result<Value, ApiError> {
    let mut out =
        serde_json::to_value(report).map_err(|e| ApiError::internal(format!("the repair report: {e}")))?;
    out["seed"] = seed.into();
    if let Some(k) = apply {
        let Some(r) = report.repairs.iter().find(|r| r.number == k) else {
            let message = match report.repairs.len() {
                0 => format!("apply: the rehearsal shows nothing to repair, found repair {k}"),
                n => format!("apply: expected a repair number from 1 to {n}, found {k}"),
            };
            return Err(ApiError::invalid("apply", message));
        };
        let fixed = edits::apply(plan, &r.edit)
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{Config, EXAMPLE_TEAM};
    use armada_cbr::MemoryStore;
    use armada_cbr::time::Timestamp;
    use armada_mission::team::Team;
    use armada_repair::edits::Edit;

    /// The shore patrol with every robot capped at 1 m/s in a mission of five minutes: tasks
    /// go undone, and "the library's next case" is among their repairs.
    fn slow_shore_patrol(store: &dyn CaseStore) -> Plan {
        let text = include_str!("../../../../examples/shore-patrol.feature.data");
        let request = armada_mission::request::feature_data::parse(text).unwrap();
        let team = Team::from_toml(EXAMPLE_TEAM).unwrap();
        let options = armada_planner::Options { allocator: armada_cnp::Allocator::Cnp };
        let mut plan = armada_planner::plan_premission(&request, &team, store, &options).unwrap();
        plan.globals.insert("MaxVelocity".into(), MissionValue::Float(1.0));
        plan.globals.insert("MissionTime".into(), MissionValue::Float(300.0));
        plan
    }

    #[test]
    fn the_diagnosis_runs_on_the_library_copy_while_the_store_is_locked_and_gives_the_stores_report() {
        let store = MemoryStore::with_builtin(Timestamp(0)).unwrap();
        let plan = slow_shore_patrol(&store);
        let opts = Options { seed: 1, ..Options::default() };
        let live = diagnose(&plan, Some(&store as &dyn CaseStore), &opts).unwrap();
        assert!(
            live.repairs.iter().any(|r| matches!(r.edit, Edit::UseCase { .. })),
            "the library is read: {:#?}",
            live.repairs
        );

        let state = AppState::new(Config::new(Box::new(store), "in memory"));
        let runtime = tokio::runtime::Builder::new_current_thread().build().unwrap();
        let library = runtime.block_on(state.library()).unwrap();
        // Another request holds the store's lock for the whole diagnosis.
        let (held, is_held) = std::sync::mpsc::channel();
        let (release, released) = std::sync::mpsc::channel::<()>();
        let holder = {
            let state = state.clone();
            std::thread::spawn(move || {
                let runtime = tokio::runtime::Builder::new_current_thread().build().unwrap();
                runtime
                    .block_on(state.with_store(move |_| {
                        held.send(()).unwrap();
                        released.recv().unwrap();
                        Ok(())
                    }))
                    .unwrap();
            })
        };
        is_held.recv().unwrap();
        let on_copy = diagnose_on(&plan, &library, &opts).unwrap();
        release.send(()).unwrap();
        holder.join().unwrap();
        assert_eq!(on_copy, live);
    }
}
