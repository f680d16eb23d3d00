//! Wall-clock timing for the report (the one place armada reads a clock to measure itself):
//! the best of several repetitions, and percentiles of many.

use std::hint::black_box;
use std::time::{Duration, Instant};

/// The best of `reps` timings of `f`, in milliseconds, and its last result.
pub fn best_ms<R>(reps: usize, mut f: impl FnMut() -> R) -> (f64, R) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        let r = black_box(f());
        best = best.min(t.elapsed().as_secs_f64() * 1000.0);
        out = Some(r);
    }
    match out {
        Some(r) => (best, r),
        // reps.max(1) runs the loop at least once.
        None => unreachable!("at least one repetition"),
    }
}

/// Times one call of `f`.
pub fn once<R>(f: impl FnOnce() -> R) -> (Duration, R) {
    let t = Instant::now();
    let r = black_box(f());
    (t.elapsed(), r)
}

/// The `p` quantile (0..=1) of sorted durations, in microseconds.
pub fn percentile_us(sorted: &[Duration], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)].as_secs_f64() * 1e6
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles() {
        let d: Vec<Duration> = (1..=100).map(Duration::from_micros).collect();
        assert_eq!(percentile_us(&d, 0.5), 51.0);
        assert_eq!(percentile_us(&d, 0.99), 99.0);
        assert!(percentile_us(&[], 0.5).is_nan());
        let (ms, v) = best_ms(3, || 7);
        assert!(ms >= 0.0);
        assert_eq!(v, 7);
    }
}
