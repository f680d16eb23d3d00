//! Allocation figures: `cnp` through the protocol machines against its floor (the bids alone)
//! and against the consensus-based auction (CBAA) of the `kefli` crate on the same instances,
//! and `optimal` against `scipy.optimize.linear_sum_assignment` on the same matrices, with a
//! check that both optima agree.

use crate::report::{Figure, Goal};
use crate::timing::best_ms;
use anyhow::{Context, bail};
use armada_cnp::allocate::{AuctionResult, run_sequential_auctions};
use armada_cnp::synthetic::{instance, uniform_matrix};
use armada_cnp::{Allocator, BidMatrix, Instant, RobotProfile, TaskSpec, allocate_matrix};
use std::hint::black_box;
use std::sync::Arc;

const SECTION_FLOOR: &str = "allocation: cnp against its floor (evaluating every bid)";
const SECTION_CBAA: &str =
    "allocation: cnp against kefli's CBAA (consensus-based auction, one task per agent)";
const SECTION_LAP: &str = "allocation: optimal against scipy.optimize.linear_sum_assignment";

/// The sizes and repetitions of one run. A size n is n tasks and n robots.
pub struct Plan {
    /// For cnp against its floor.
    pub floor_sizes: Vec<usize>,
    /// For cnp against CBAA.
    pub cbaa_sizes: Vec<usize>,
    /// For optimal against scipy.
    pub lap_sizes: Vec<usize>,
    /// Repetitions of each timing (the best is kept).
    pub reps: usize,
}

impl Plan {
    pub fn new(quick: bool) -> Plan {
        if quick {
            Plan { floor_sizes: vec![250, 1000], cbaa_sizes: vec![25, 50], lap_sizes: vec![1000], reps: 1 }
        } else {
            Plan {
                floor_sizes: vec![250, 500, 1000],
                cbaa_sizes: vec![25, 50, 100],
                lap_sizes: vec![1000, 2000, 4000],
                reps: 3,
            }
        }
    }
}

pub fn run(plan: &Plan) -> Vec<Figure> {
    let mut out = Vec::new();
    for &n in &plan.floor_sizes {
        out.push(cnp_against_floor(n, plan.reps));
    }
    for &n in &plan.cbaa_sizes {
        out.extend(cnp_against_cbaa(n, plan.reps));
    }
    for &n in &plan.lap_sizes {
        out.extend(optimal_against_scipy(n, plan.reps));
    }
    out
}

fn bid_value(robot: &RobotProfile, task: &TaskSpec) -> Option<f64> {
    robot.evaluate(task, Instant::ZERO).ok().map(|b| b.value)
}

/// What an allocator made of an instance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Utility {
    /// The sum of the awarded bids.
    total: f64,
    /// How many tasks were awarded.
    awarded: usize,
}

fn cnp_utility(results: &[AuctionResult]) -> Utility {
    results.iter().fold(Utility { total: 0.0, awarded: 0 }, |u, r| match r {
        AuctionResult::Awarded(_, b) => Utility { total: u.total + b.value, awarded: u.awarded + 1 },
        AuctionResult::Failed(_) => u,
    })
}

fn cnp_against_floor(n: usize, reps: usize) -> Figure {
    let (tasks, robots) = instance(n, n, 7);
    let (floor_ms, (_, qualified)) = best_ms(reps, || {
        let mut sum = 0.0;
        let mut qualified = 0usize;
        for t in &tasks {
            for r in &robots {
                if let Some(v) = bid_value(black_box(r), black_box(t)) {
                    sum += v;
                    qualified += 1;
                }
            }
        }
        (sum, qualified)
    });
    let (cnp_ms, results) = best_ms(reps, || run_sequential_auctions(tasks.clone(), robots.clone()));
    let awarded = cnp_utility(&results).awarded;
    let fig = Figure::new(SECTION_FLOOR, format!("cnp, {n} tasks x {n} robots"), n, "ms")
        .measured(cnp_ms, "floor: the n^2 bids alone", Some(floor_ms))
        .note(format!("{awarded} tasks awarded; {qualified} of {} pairs qualify", n * n));
    if n == 1000 { fig.goal(Goal::at_most(1.5)) } else { fig }
}

/// kefli's scores for one agent: the robot's bid for each task, or none where it does not
/// qualify (CBAA then never selects the task).
struct Scores {
    /// Row-major: `bids[robot * tasks + task]`, NaN where the robot does not qualify.
    bids: Arc<Vec<f64>>,
    tasks: usize,
}

impl kefli::CostFunction<u32, u32> for Scores {
    fn calculate_cost(&self, agent: u32, task: &u32, _: &kefli::AssignmentContext<u32, u32>) -> f64 {
        let v = self.bids[agent as usize * self.tasks + *task as usize];
        if v.is_nan() { f64::NEG_INFINITY } else { v }
    }
}

/// What CBAA made of an instance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cbaa {
    /// Its assignments, a task held twice counted once.
    utility: Utility,
    /// Auction and consensus rounds until no assignment changed (or the loop's bound).
    rounds: usize,
    /// Whether no task was held by two agents.
    conflict_free: bool,
}

/// CBAA on a fully connected team: every agent bids, every agent hears every other's winning
/// bids, until no assignment changes.
fn run_cbaa(bids: &Arc<Vec<f64>>, tasks: usize, agents: usize) -> Cbaa {
    let task_ids: Vec<u32> = (0..tasks as u32).collect();
    let mut team: Vec<kefli::CBAA<u32, u32, Scores>> = (0..agents as u32)
        .map(|a| {
            let scores = Scores { bids: Arc::clone(bids), tasks };
            kefli::CBAA::new(a, scores, task_ids.clone(), Some(kefli::AuctionConfig::cbaa()))
        })
        .collect();
    let mut last: Vec<Option<u32>> = vec![None; agents];
    let mut rounds = 0;
    // CBAA converges within (tasks x diameter) rounds on a connected network; the bound only
    // guards the loop.
    for _ in 0..(4 * tasks.max(agents) + 4) {
        rounds += 1;
        for a in &mut team {
            let _ = a.auction_phase();
        }
        let messages: Vec<kefli::ConsensusMessage<u32, u32>> = team
            .iter()
            .map(|a| kefli::ConsensusMessage::WinningBids {
                agent_id: a.get_agent_id(),
                bids: a.get_winning_bids(),
            })
            .collect();
        for (i, a) in team.iter_mut().enumerate() {
            let others: Vec<_> =
                messages.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, m)| m.clone()).collect();
            let _ = a.consensus_phase(others);
        }
        let now: Vec<Option<u32>> = team.iter().map(|a| a.get_assignment()).collect();
        if now == last && now.iter().any(Option::is_some) {
            break;
        }
        last = now;
    }
    let mut held = vec![false; tasks];
    let mut conflict_free = true;
    let (mut total, mut assigned) = (0.0, 0);
    for (agent, task) in last.iter().enumerate() {
        if let Some(t) = task {
            let t = *t as usize;
            if held[t] {
                conflict_free = false;
                continue;
            }
            held[t] = true;
            total += bids[agent * tasks + t];
            assigned += 1;
        }
    }
    Cbaa { utility: Utility { total, awarded: assigned }, rounds, conflict_free }
}

/// Robot-major bids (`bids[robot * tasks + task]`, NaN where the robot does not qualify).
fn robot_major_bids(tasks: &[TaskSpec], robots: &[RobotProfile]) -> Arc<Vec<f64>> {
    let mut bids = Vec::with_capacity(tasks.len() * robots.len());
    for r in robots {
        for t in tasks {
            bids.push(bid_value(r, t).unwrap_or(f64::NAN));
        }
    }
    Arc::new(bids)
}

/// The optimum of an n x n instance's bids (a robot that does not qualify bids 0).
fn optimum(bids: &[f64], n: usize) -> f64 {
    let values: Vec<f64> = (0..n * n)
        .map(|i| {
            let (t, r) = (i / n, i % n);
            let v = bids[r * n + t];
            if v.is_nan() { 0.0 } else { v }
        })
        .collect();
    BidMatrix::new(n, n, values).map(|m| allocate_matrix(&m, Allocator::Optimal).total).unwrap_or(f64::NAN)
}

fn cnp_against_cbaa(n: usize, reps: usize) -> Vec<Figure> {
    let (tasks, robots) = instance(n, n, 11 + n as u64);
    let bids = robot_major_bids(&tasks, &robots);
    let (cnp_ms, results) = best_ms(reps, || run_sequential_auctions(tasks.clone(), robots.clone()));
    let cnp = cnp_utility(&results);
    let (kefli_ms, cbaa) = best_ms(reps, || run_cbaa(&bids, n, n));
    let optimum = optimum(&bids, n);
    vec![
        Figure::new(SECTION_CBAA, format!("cnp time, {n} tasks x {n} robots"), n, "ms")
            .measured(cnp_ms, "kefli CBAA, fully connected", Some(kefli_ms))
            .note(format!(
                "CBAA took {} rounds{}",
                cbaa.rounds,
                if cbaa.conflict_free { "" } else { "; its result has conflicts" }
            )),
        Figure::new(SECTION_CBAA, format!("cnp utility, {n} tasks x {n} robots"), n, "sum of bids")
            .measured(cnp.total, "kefli CBAA's utility", Some(cbaa.utility.total))
            .note(format!(
                "tasks assigned: cnp {}, CBAA {}; optimum {optimum:.3} (cnp {:.1}%, CBAA {:.1}%)",
                cnp.awarded,
                cbaa.utility.awarded,
                100.0 * cnp.total / optimum,
                100.0 * cbaa.utility.total / optimum
            )),
    ]
}

/// What scipy's solver made of a matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scipy {
    /// Its time, the best of the repetitions, as python3 measured it.
    ms: f64,
    /// The optimum's total.
    total: f64,
}

/// scipy's time and optimum for the same matrix, or why it could not run (the reason and its
/// causes, as `{:#}` prints them).
fn scipy(m: &BidMatrix, reps: usize) -> anyhow::Result<Scipy> {
    let n = m.tasks();
    let path = std::env::temp_dir().join(format!("armada-bench-{}-{n}.f64", std::process::id()));
    let mut raw = Vec::with_capacity(n * n * 8);
    for t in 0..n {
        for b in m.row(t) {
            raw.extend_from_slice(&b.to_le_bytes());
        }
    }
    std::fs::write(&path, raw).with_context(|| format!("cannot write {}", path.display()))?;
    let script = format!(
        "import sys, time, numpy as np\n\
         from scipy.optimize import linear_sum_assignment\n\
         m = np.fromfile(sys.argv[1], dtype='<f8').reshape({n}, {n})\n\
         best = 1e9\n\
         for _ in range({reps}):\n\
         \x20   t = time.perf_counter(); r, c = linear_sum_assignment(m, maximize=True); best = min(best, time.perf_counter() - t)\n\
         print(best * 1000.0, repr(float(m[r, c].sum())))\n"
    );
    // OpenBLAS tuning variables slow numpy down here; the solver itself does not use BLAS.
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .env_remove("OPENBLAS_CORETYPE")
        .env_remove("OPENBLAS_L2_SIZE")
        .output();
    let _ = std::fs::remove_file(&path);
    let out = out.context("python3 did not start")?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").trim().to_string();
        bail!("python3 with scipy failed: {last}");
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut it = text.split_whitespace();
    let ms = it.next().and_then(|v| v.parse().ok());
    let total = it.next().and_then(|v| v.parse().ok());
    ms.zip(total)
        .map(|(ms, total)| Scipy { ms, total })
        .with_context(|| format!("unexpected output from python3: {text}"))
}

fn optimal_against_scipy(n: usize, reps: usize) -> Vec<Figure> {
    let m = uniform_matrix(n, n as u64);
    let (opt_ms, opt) = best_ms(reps, || allocate_matrix(&m, Allocator::Optimal));
    let (_, cnp) = best_ms(1, || allocate_matrix(&m, Allocator::Cnp));
    let name = format!("optimal, n = {n} (dense uniform bids)");
    let time = match scipy(&m, reps) {
        Ok(Scipy { ms: sp_ms, total: sp_total }) => {
            let diff = (sp_total - opt.total).abs();
            let agree = diff <= 1e-9 * sp_total.abs().max(1.0);
            Figure::new(SECTION_LAP, name, n, "ms")
                .measured(opt_ms, "scipy linear_sum_assignment", Some(sp_ms))
                .goal(Goal::at_most(0.6))
                .note(format!(
                    "same optimum: {} (armada {:.6}, scipy {sp_total:.6}, difference {diff:.1e})",
                    if agree { "yes" } else { "NO" },
                    opt.total
                ))
        }
        Err(why) => Figure::new(SECTION_LAP, name, n, "ms")
            .measured(opt_ms, "scipy linear_sum_assignment", None)
            .goal(Goal::at_most(0.6))
            .note(format!("{why:#}")),
    };
    let quality = Figure::new(SECTION_LAP, format!("cnp utility, n = {n}"), n, "sum of bids").measured(
        cnp.total,
        "the optimum",
        Some(opt.total),
    );
    vec![time, quality]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cbaa_finds_a_conflict_free_assignment_no_better_than_the_optimum() {
        let n = 12;
        let (tasks, robots) = instance(n, n, 3);
        let bids = robot_major_bids(&tasks, &robots);
        let cbaa = run_cbaa(&bids, n, n);
        assert!(cbaa.conflict_free);
        assert!(cbaa.utility.awarded > 0 && cbaa.rounds > 0);
        let best = optimum(&bids, n);
        assert!(cbaa.utility.total <= best + 1e-9, "{} > {best}", cbaa.utility.total);
        let cnp = cnp_utility(&run_sequential_auctions(tasks, robots)).total;
        assert!(cnp <= best + 1e-9, "{cnp} > {best}");
        assert_eq!(cnp_against_cbaa(n, 1).len(), 2);
    }

    #[test]
    fn the_floor_figure_names_its_goal_at_1000_only() {
        assert!(cnp_against_floor(40, 1).goal.is_none());
    }
}
