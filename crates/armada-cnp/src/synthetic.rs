//! Synthetic allocation instances for benchmarks and experiments: a random heterogeneous team
//! and task list, and dense random bid matrices. Seeded, so every run measures the same
//! instance.

use crate::{BidMatrix, BidWeights, Environment, Requirements, RobotProfile, SensorSet, TaskId, TaskSpec};
use armada_mission::{Sensor, VehicleType};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};

/// The side of the square map the instances are drawn on.
pub const MAP_SIDE: f64 = 10_000.0;

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A random heterogeneous team of `n_robots` (every vehicle type, three sensors each, a fuel
/// level between 20% and full, a quarter stealthy) and `n_tasks` interception tasks on a
/// [`MAP_SIDE`] square map, with random environment, stealth and sensor requirements; a quarter
/// of the targets move.
pub fn instance(n_tasks: usize, n_robots: usize, seed: u64) -> (Vec<TaskSpec>, Vec<RobotProfile>) {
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
                position: [unit(&mut rng) * MAP_SIDE, unit(&mut rng) * MAP_SIDE],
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
            let environment = match rng.next_u64() % 5 {
                4 => None,
                e => Some(Environment::ALL[e as usize]),
            };
            let mut sensors = SensorSet::EMPTY;
            if rng.next_u64() % 2 == 0 {
                sensors.insert(Sensor::ALL[(rng.next_u64() % 9) as usize]);
            }
            let requirements = Requirements {
                environment,
                stealthy: rng.next_u64() % 10 == 0,
                sensors,
                ..Default::default()
            };
            let mut spec = TaskSpec::new(TaskId(t as u32), "InterceptTask")
                .at([unit(&mut rng) * MAP_SIDE, unit(&mut rng) * MAP_SIDE])
                .requiring(requirements);
            if rng.next_u64() % 4 == 0 {
                spec.velocity = Some([unit(&mut rng) * 10.0 - 5.0, unit(&mut rng) * 10.0 - 5.0]);
            }
            spec
        })
        .collect();
    (tasks, robots)
}

/// A dense `n` x `n` matrix of bids drawn uniformly from (0, 1]: every robot bids on every task.
pub fn uniform_matrix(n: usize, seed: u64) -> BidMatrix {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bids: Vec<f64> = (0..n * n).map(|_| 1.0 - unit(&mut rng)).collect();
    match BidMatrix::new(n, n, bids) {
        Ok(m) => m,
        // The shape is n x n and every bid is finite and positive by construction.
        Err(e) => unreachable!("a uniform matrix is well formed: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instances_are_seeded() {
        let (t1, r1) = instance(20, 30, 5);
        let (t2, r2) = instance(20, 30, 5);
        assert_eq!((t1.len(), r1.len()), (20, 30));
        assert_eq!(format!("{t1:?}{r1:?}"), format!("{t2:?}{r2:?}"));
        let (t3, _) = instance(20, 30, 6);
        assert_ne!(format!("{t1:?}"), format!("{t3:?}"));
        let m = uniform_matrix(7, 1);
        assert_eq!(m.tasks(), 7);
        assert!(m.row(0).iter().all(|b| *b > 0.0 && *b <= 1.0));
    }
}
