//! `POST /api/repair`: mission repair for the rehearsal view. armada-repair rehearses the plan
//! (same seed and faults as the page's rehearsal), finds the problems an operator would
//! complain about, each with its robot, state and time, adds the operator's own complaints
//! (made on the page by clicking a robot or a point of the rehearsal, or by drawing a zone the
//! robots must keep out of), and ranks concrete repairs per problem, each rehearsed again on
//! the same seed. With `apply`, the answer also carries the plan with that repair made and the
//! rehearsal before and after it.
//!
//! The finding, proposing, rehearsing and ranking are armada-repair's; this module reads the
//! body, checks it, and runs the repair on a blocking thread with a rehearsal permit. The case
//! library (which repair reads for "retrieve a different case") is not held while the
//! rehearsals run: a [`CaseSnapshot`] of what repair reads is taken under the library's lock,
//! which is then released, and the diagnosis runs on the snapshot. Should the snapshot lack a
//! case the diagnosis asks for, the diagnosis runs again on the library under its lock, so the
//! answer is always the one the library gives.

use crate::api::simulate::{check_fault_robots, check_faults, scenario_for};
use crate::body::JsonBody;
use crate::error::ApiError;
use crate::inputs;
use crate::state::{AppState, MAX_SIM_TIME, blocking};
use armada_cbr::case::{Case, Rating, Verdict};
use armada_cbr::store::{CaseSummary, StoreError, not_found};
use armada_cbr::time::Timestamp;
use armada_cbr::{CaseIndex, CaseStore, Query};
use armada_mission::plan::{Design, Plan};
use armada_mission::value::Value as MissionValue;
use armada_repair::complaint::Complaint;
use armada_repair::{Options, RepairError, Report, check_complaint, diagnose, edits};
use armada_sim::scenario::FaultSpec;
use axum::Json;
use axum::extract::State;
use serde::Deserialize;
use serde_json::{Value, json};
use std::cell::Cell;
use std::collections::BTreeMap;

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
    let seed = opts.seed;
    let permit = state
        .simulations
        .clone()
        .acquire_owned()
        .await
        .map_err(|_| ApiError::internal("the server is shutting down"))?;
    // The cases repair may read, taken under the library's lock; the rehearsals run after it
    // is released, so a plan or case request is not kept waiting by them.
    let (plan, snapshot) = state
        .with_store(move |store| {
            let snapshot = CaseSnapshot::take(&*store, &plan);
            Ok((plan, snapshot))
        })
        .await?;
    let (plan, opts, report) = blocking(move || {
        let report = diagnose_plan(&plan, &snapshot, &opts)?;
        Ok((plan, opts, report))
    })
    .await?;
    let (plan, report) = match report {
        Some(report) => (plan, report),
        // The snapshot lacked a case repair asked for (armada-repair read more of the library
        // than the snapshot takes): the whole diagnosis again on the library itself, under its
        // lock, so the answer is still the one the library gives.
        None => {
            state
                .with_store(move |store| {
                    let report = diagnose(&plan, Some(&*store), &opts).map_err(not_rehearsable)?;
                    Ok((plan, report))
                })
                .await?
        }
    };
    let answer = blocking(move || {
        let _permit = permit;
        answer(&plan, &report, seed, apply)
    })
    .await?;
    Ok(Json(answer))
}

fn not_rehearsable(e: RepairError) -> ApiError {
    ApiError::invalid("plan", format!("plan: cannot be rehearsed: {e}"))
}

/// Diagnoses the plan on the snapshot; none if the snapshot turned out to lack a case the
/// diagnosis asked for. It takes no lock: it is given no handle to the library.
pub fn diagnose_plan(
    plan: &Plan,
    snapshot: &CaseSnapshot,
    opts: &Options,
) -> Result<Option<Report>, ApiError> {
    let report = diagnose(plan, Some(snapshot as &dyn CaseStore), opts).map_err(not_rehearsable)?;
    Ok(snapshot.was_enough().then_some(report))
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

/// How many of the library's cases armada-repair weighs for a task ("the library's next case"
/// comes from the best four); the snapshot holds at least these.
const CASES_PER_TASK: usize = 4;

/// What repair reads of the case library, copied out of it under its lock: the whole index
/// (so any retrieval gives what the library gives) and the cases retrieval can name for the
/// plan's tasks. It is read-only; a case it lacks is noted (see [`CaseSnapshot::was_enough`]).
pub struct CaseSnapshot {
    index: CaseIndex,
    cases: BTreeMap<String, Case>,
    /// Ids the library holds but could not be read: the library's own error for each.
    unreadable: BTreeMap<String, StoreError>,
    /// Whether a case was asked for that the snapshot did not take.
    missed: Cell<bool>,
}

impl CaseSnapshot {
    /// Takes the index and, for each task the plan gives a robot, the cases the library
    /// retrieves for it.
    pub fn take(store: &dyn CaseStore, plan: &Plan) -> CaseSnapshot {
        let mut cases = BTreeMap::new();
        let mut unreadable = BTreeMap::new();
        if let Some(request) = &plan.request {
            for a in &plan.assignments {
                let Some(task) = request.task(a.task_id) else { continue };
                for m in store.retrieve(&Query::for_task(task, 1), CASES_PER_TASK) {
                    if cases.contains_key(&m.case_id) || unreadable.contains_key(&m.case_id) {
                        continue;
                    }
                    match store.get(&m.case_id) {
                        Ok(case) => {
                            cases.insert(m.case_id, case);
                        }
                        Err(e) => {
                            unreadable.insert(m.case_id, e);
                        }
                    }
                }
            }
        }
        CaseSnapshot { index: store.index().clone(), cases, unreadable, missed: Cell::new(false) }
    }

    /// Whether every case asked of it was one it took (else the diagnosis on it may differ
    /// from the library's, and must be run on the library).
    pub fn was_enough(&self) -> bool {
        !self.missed.get()
    }

    fn read_only(&self) -> StoreError {
        StoreError::Refused {
            path: "<the repair's snapshot of the case library>".into(),
            message: "the snapshot is read-only".into(),
        }
    }
}

impl CaseStore for CaseSnapshot {
    fn index(&self) -> &CaseIndex {
        &self.index
    }

    fn get(&self, id: &str) -> Result<Case, StoreError> {
        if let Some(case) = self.cases.get(id) {
            return Ok(case.clone());
        }
        if let Some(e) = self.unreadable.get(id) {
            return Err(e.clone());
        }
        if self.index.contains(id) {
            self.missed.set(true);
        }
        Err(not_found(&self.index, id))
    }

    fn list(&self) -> Result<Vec<CaseSummary>, StoreError> {
        Ok(self.cases.values().map(CaseSummary::of).collect())
    }

    fn insert(&mut self, _: Case) -> Result<(), StoreError> {
        Err(self.read_only())
    }

    fn insert_all(&mut self, _: Vec<Case>) -> Result<(), StoreError> {
        Err(self.read_only())
    }

    fn remove(&mut self, _: &str) -> Result<Case, StoreError> {
        Err(self.read_only())
    }

    fn rate(&mut self, _: &str, _: Verdict, _: Timestamp) -> Result<Rating, StoreError> {
        Err(self.read_only())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{Config, EXAMPLE_TEAM};
    use armada_cbr::MemoryStore;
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
    fn the_diagnosis_runs_on_a_snapshot_while_the_library_is_locked_and_gives_the_librarys_report() {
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
        let for_snapshot = plan.clone();
        let snapshot = runtime
            .block_on(state.with_store(move |store| Ok(CaseSnapshot::take(&*store, &for_snapshot))))
            .unwrap();
        // Another request holds the library's lock for the whole diagnosis.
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
        let on_snapshot = diagnose_plan(&plan, &snapshot, &opts).unwrap();
        release.send(()).unwrap();
        holder.join().unwrap();
        assert_eq!(on_snapshot, Some(live));
    }

    #[test]
    fn a_snapshot_without_a_case_the_diagnosis_asks_for_says_so() {
        let store = MemoryStore::with_builtin(Timestamp(0)).unwrap();
        let plan = slow_shore_patrol(&store);
        let mut snapshot = CaseSnapshot::take(&store, &plan);
        assert!(!snapshot.cases.is_empty());
        snapshot.cases.clear();
        let opts = Options { seed: 1, ..Options::default() };
        assert_eq!(diagnose_plan(&plan, &snapshot, &opts).unwrap(), None);
        assert!(snapshot.insert(store.get("intercept-surface").unwrap()).is_err(), "read-only");
    }
}
