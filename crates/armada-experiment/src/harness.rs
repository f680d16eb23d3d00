//! The run harness: every run of an experiment (conditions x trials) in parallel on rayon's
//! pool, deterministic for a seed whatever the number of threads.
//!
//! Each run is a pure function of its condition and its seed; its seed comes from the
//! experiment's seed and the run's *stream* (by default its index in run order, condition-major:
//! condition c, trial t is run `c * trials + t`), through SplitMix64; results come back in run
//! order. So one thread or sixteen give the same results, byte for byte. An experiment may give
//! several conditions the same stream (common random numbers: the runtime and lesioned designs
//! of one scenario, fault rate and trial see the same placement and the same random faults, so
//! their difference is the design's alone).

use rayon::prelude::*;

/// SplitMix64's finaliser: a bijection of u64 that scatters nearby inputs.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `stream` of an experiment seeded `seed`.
pub fn run_seed(seed: u64, stream: u64) -> u64 {
    mix(mix(seed) ^ mix(stream.wrapping_add(0x5EED)))
}

/// One run's place in the experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunId {
    /// Its index in run order: condition c, trial t is `c * trials + t`.
    pub index: usize,
    /// Its condition's index in the slice given to [`run_all`].
    pub condition: usize,
    /// Its trial within the condition, from 0.
    pub trial: usize,
    /// Its seed: [`run_seed`] of the experiment's seed and the run's stream.
    pub seed: u64,
}

/// Runs `trials` trials of every condition, in parallel, and gives the results in run order
/// (condition-major). `stream(condition, trial)` names the random stream of a run (runs with
/// the same stream get the same seed); `progress` is called once after each run, from whichever
/// thread ran it.
pub fn run_all<C, R, F>(
    conditions: &[C],
    trials: usize,
    seed: u64,
    stream: &(dyn Fn(usize, usize) -> u64 + Sync),
    progress: &(dyn Fn() + Sync),
    run: F,
) -> Vec<R>
where
    C: Sync,
    R: Send,
    F: Fn(&C, RunId) -> R + Sync,
{
    let total = conditions.len() * trials;
    (0..total)
        .into_par_iter()
        .map(|index| {
            let (condition, trial) = (index / trials, index % trials);
            let id = RunId { index, condition, trial, seed: run_seed(seed, stream(condition, trial)) };
            let r = run(&conditions[condition], id);
            progress();
            r
        })
        .collect()
}

/// The default stream: the run's index in run order.
pub fn by_index(trials: usize) -> impl Fn(usize, usize) -> u64 + Sync {
    move |c, t| (c * trials + t) as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
    }

    #[test]
    fn results_come_back_in_run_order_whatever_the_threads() {
        let conditions = ["a", "b", "c"];
        let go = || {
            let done = AtomicUsize::new(0);
            let out = run_all(
                &conditions,
                50,
                7,
                &by_index(50),
                &|| {
                    done.fetch_add(1, Ordering::Relaxed);
                },
                |c, id| format!("{c}{}:{}:{:x}", id.trial, id.index, id.seed),
            );
            assert_eq!(done.load(Ordering::Relaxed), 150);
            out
        };
        let one = pool(1).install(go);
        let two = pool(2).install(go);
        let four = pool(4).install(go);
        assert_eq!(one, two);
        assert_eq!(one, four);
        assert!(one[0].starts_with("a0:0:") && one[149].starts_with("c49:149:"), "{}", one[149]);
    }

    #[test]
    fn runs_of_one_stream_share_a_seed_and_others_do_not() {
        let conditions = [0, 1];
        // Both conditions on the trial's stream.
        let seeds = run_all(&conditions, 4, 1, &|_, t| t as u64, &|| {}, |_, id| id.seed);
        assert_eq!(seeds[..4], seeds[4..]);
        let mut distinct = seeds[..4].to_vec();
        distinct.dedup();
        assert_eq!(distinct.len(), 4);
        // Another experiment seed, other run seeds.
        assert_ne!(run_seed(1, 0), run_seed(2, 0));
    }
}
