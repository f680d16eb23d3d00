//! The allocation benchmark: prints figures, as ratios to a floor or a peer measured in the
//! same run (no timing assertions anywhere).
//!
//! - `cnp` allocation of 1,000 tasks x 1,000 robots through the protocol machines, against
//!   the floor of evaluating the 10^6 bids alone;
//! - `optimal` at n = 1,000 and 2,000 on uniform random dense bids, against
//!   `scipy.optimize.linear_sum_assignment` on the same matrix when python3 has scipy, with a
//!   check that both optima agree;
//! - `cnp` total over `optimal` total on those instances.
//!
//! Run: `cargo bench -p armada-cnp --bench allocate` (add `-- --quick` for one repetition).

#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use armada_cnp::allocate::{AuctionResult, run_sequential_auctions};
use armada_cnp::{
    Allocator, BidMatrix, BidWeights, Environment, Instant, Requirements, RobotProfile, SensorSet, TaskId,
    TaskSpec, allocate_matrix,
};
use armada_mission::{Sensor, VehicleType};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use std::hint::black_box;
use std::time::Instant as Clock;

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// The best of `reps` timings of `f`, in milliseconds, and its last result.
fn time<R>(reps: usize, mut f: impl FnMut() -> R) -> (f64, R) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps {
        let t = Clock::now();
        let r = black_box(f());
        best = best.min(t.elapsed().as_secs_f64() * 1000.0);
        out = Some(r);
    }
    (best, out.expect("at least one repetition"))
}

/// A random heterogeneous team and task list on a 10,000-unit square map.
fn instance(n_tasks: usize, n_robots: usize, seed: u64) -> (Vec<TaskSpec>, Vec<RobotProfile>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let robots: Vec<RobotProfile> = (0..n_robots)
        .map(|_| {
            let vehicle = VehicleType::ALL[(rng.next_u64() % 4) as usize];
            let mut sensors = SensorSet::EMPTY;
            for _ in 0..3 {
                sensors.insert(Sensor::ALL[(rng.next_u64() % 9) as usize]);
            }
            let efficiency = vehicle.default_fuel_efficiency();
            let fuel = 0.2 + 0.8 * unit(&mut rng);
            RobotProfile {
                vehicle,
                position: [unit(&mut rng) * 10_000.0, unit(&mut rng) * 10_000.0],
                speed: vehicle.default_max_speed(),
                range: efficiency * 1000.0 * fuel,
                full_range: efficiency * 1000.0,
                sensors,
                stealthy: rng.next_u64() % 4 == 0,
                available: None,
                weights: BidWeights::default(),
            }
        })
        .collect();
    let tasks: Vec<TaskSpec> = (0..n_tasks)
        .map(|t| {
            let env = match rng.next_u64() % 5 {
                4 => None,
                e => Some(Environment::ALL[e as usize]),
            };
            let mut sensors = SensorSet::EMPTY;
            if rng.next_u64() % 2 == 0 {
                sensors.insert(Sensor::ALL[(rng.next_u64() % 9) as usize]);
            }
            let requirements = Requirements {
                environment: env,
                stealthy: rng.next_u64() % 10 == 0,
                sensors,
                ..Default::default()
            };
            let mut spec = TaskSpec::new(TaskId(t as u32), "InterceptTask")
                .at([unit(&mut rng) * 10_000.0, unit(&mut rng) * 10_000.0])
                .requiring(requirements);
            if rng.next_u64() % 4 == 0 {
                spec.velocity = Some([unit(&mut rng) * 10.0 - 5.0, unit(&mut rng) * 10.0 - 5.0]);
            }
            spec
        })
        .collect();
    (tasks, robots)
}

fn uniform_matrix(n: usize, seed: u64) -> BidMatrix {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // (0, 1]: every robot bids on every task.
    let bids: Vec<f64> = (0..n * n).map(|_| 1.0 - unit(&mut rng)).collect();
    BidMatrix::new(n, n, bids).unwrap()
}

/// scipy's time (ms, best of `reps`) and optimum for the same matrix, if python3 has scipy.
fn scipy(m: &BidMatrix, reps: usize) -> Option<(f64, f64)> {
    let n = m.tasks();
    let path = std::env::temp_dir().join(format!("armada-cnp-bench-{}-{n}.f64", std::process::id()));
    let mut raw = Vec::with_capacity(n * n * 8);
    for t in 0..n {
        for b in m.row(t) {
            raw.extend_from_slice(&b.to_le_bytes());
        }
    }
    std::fs::write(&path, raw).ok()?;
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
        .output()
        .ok();
    let _ = std::fs::remove_file(&path);
    let out = out?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8(out.stdout).ok()?;
    let mut it = text.split_whitespace();
    let ms: f64 = it.next()?.parse().ok()?;
    let total: f64 = it.next()?.parse().ok()?;
    Some((ms, total))
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 1 } else { 5 };
    println!("armada-cnp allocation benchmark (best of {reps})");
    println!();

    // --- cnp through the machines against the floor of evaluating every bid -------------------
    let n = 1000;
    let (tasks, robots) = instance(n, n, 7);
    let now = Instant::ZERO;
    let (floor_ms, (floor_sum, floor_bids)) = time(reps, || {
        let mut sum = 0.0;
        let mut bids = 0usize;
        for t in &tasks {
            for r in &robots {
                if let Ok(b) = black_box(r).evaluate(black_box(t), now) {
                    sum += b.value;
                    bids += 1;
                }
            }
        }
        (sum, bids)
    });
    let (cnp_ms, results) = time(reps, || run_sequential_auctions(tasks.clone(), robots.clone()));
    let awarded = results.iter().filter(|r| matches!(r, AuctionResult::Awarded(..))).count();
    let cnp_total: f64 = results
        .iter()
        .map(|r| match r {
            AuctionResult::Awarded(_, b) => b.value,
            AuctionResult::Failed(_) => 0.0,
        })
        .sum();
    println!("cnp, {n} tasks x {n} robots (random heterogeneous team; {floor_bids} of 10^6 pairs qualify):");
    println!("  floor: evaluate the 10^6 bids       {floor_ms:9.1} ms  (sum {floor_sum:.1})");
    println!("  cnp through the machines            {cnp_ms:9.1} ms  ({awarded} tasks awarded)");
    println!("  ratio cnp / floor                   {:9.2}   (goal <= 1.5)", cnp_ms / floor_ms);
    let team_opt = {
        let mut values = Vec::with_capacity(n * n);
        for t in &tasks {
            for r in &robots {
                values.push(r.evaluate(t, now).map_or(0.0, |b| b.value));
            }
        }
        let m = BidMatrix::new(n, n, values).unwrap();
        let (ms, a) = time(1, || allocate_matrix(&m, Allocator::Optimal));
        println!(
            "  optimal on the same bids            {ms:9.1} ms  ({} tasks awarded)",
            a.assignments.len()
        );
        a
    };
    println!(
        "  cnp total / optimal total           {:9.4}   ({cnp_total:.2} / {:.2}; tasks {awarded} / {})",
        cnp_total / team_opt.total,
        team_opt.total,
        team_opt.assignments.len()
    );
    println!();

    // --- optimal against scipy -------------------------------------------------------------------
    for n in [1000, 2000] {
        let m = uniform_matrix(n, n as u64);
        let (opt_ms, opt) = time(reps, || allocate_matrix(&m, Allocator::Optimal));
        let (cnp_ms, cnp) = time(1, || allocate_matrix(&m, Allocator::Cnp));
        println!("optimal, n = {n} (uniform random dense bids in (0, 1]):");
        println!("  optimal                             {opt_ms:9.1} ms  (total {:.6})", opt.total);
        match scipy(&m, reps) {
            Some((sp_ms, sp_total)) => {
                let agree = (sp_total - opt.total).abs() <= 1e-9 * sp_total.abs().max(1.0);
                println!("  scipy linear_sum_assignment         {sp_ms:9.1} ms  (total {sp_total:.6})");
                println!("  ratio optimal / scipy               {:9.2}   (goal <= 0.6)", opt_ms / sp_ms);
                println!(
                    "  optima agree                        {:>9}   (difference {:.2e})",
                    if agree { "yes" } else { "NO" },
                    (sp_total - opt.total).abs()
                );
            }
            None => println!("  scipy                               (python3 with scipy not available)"),
        }
        println!("  cnp (through the machines)          {cnp_ms:9.1} ms  (total {:.6})", cnp.total);
        println!("  cnp total / optimal total           {:9.4}", cnp.total / opt.total);
        println!();
    }
}
