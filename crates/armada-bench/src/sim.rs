//! Simulator figures: robot-steps per second at 10, 100 and 1,000 robots running the synthetic
//! sweep (FSAs with sensing and comms), each size against the size below it: a ratio of 1.00
//! is linear cost in the team's size.

use crate::report::Figure;
use anyhow::Context;
use armada_sim::scenario::synthetic::sweep;
use armada_sim::world::World;
use std::time::Instant;

const SECTION: &str = "simulator: robot-steps per second (one core), against the size below";

/// The absolute goal issue 6 set at 100 robots, in robot-steps per second.
pub const GOAL_AT_100: f64 = 2_000_000.0;

/// The sizes of one run.
pub struct Plan {
    /// Team sizes.
    pub sizes: Vec<usize>,
    /// Steps per run (the same stretch of simulated time at every size).
    pub steps: usize,
    /// Robot-steps to reach at each size (fresh worlds are run until they are).
    pub target: usize,
}

impl Plan {
    /// The full run, or the quick one.
    pub fn new(quick: bool) -> Plan {
        if quick {
            Plan { sizes: vec![10, 100, 1000], steps: 400, target: 400_000 }
        } else {
            Plan { sizes: vec![10, 100, 1000], steps: 2000, target: 4_000_000 }
        }
    }
}

fn rate(n: usize, steps: usize, target: usize) -> anyhow::Result<(f64, usize)> {
    let runs = (target / (n * steps)).max(1);
    let mut trace = Vec::new();
    let mut secs = 0.0;
    for run in 0..runs {
        let mut world = World::new(sweep(n), run as u64 + 1).context("the sweep scenario does not load")?;
        let start = Instant::now();
        for _ in 0..steps {
            world.step(&mut trace, false);
            trace.clear();
        }
        secs += start.elapsed().as_secs_f64();
    }
    Ok(((runs * steps * n) as f64 / secs.max(1e-9), runs))
}

/// Every simulator figure.
pub fn run(plan: &Plan) -> anyhow::Result<Vec<Figure>> {
    let mut out = Vec::new();
    let mut below: Option<(usize, f64)> = None;
    for &n in &plan.sizes {
        let (r, runs) = rate(n, plan.steps, plan.target)?;
        let peer =
            below.map_or_else(|| "(smallest size)".to_string(), |(m, _)| format!("the rate at {m} robots"));
        let mut fig = Figure::new(SECTION, format!("robot-steps/s, {n} robots"), n, "steps/s")
            .measured(r, peer, below.map(|(_, v)| v))
            .note(format!("{runs} runs x {} steps", plan.steps));
        if n == 100 {
            fig = fig.note(format!(
                "{runs} runs x {} steps; goal >= {GOAL_AT_100:.0} robot-steps/s at 100 robots: {}",
                plan.steps,
                if r >= GOAL_AT_100 { "met" } else { "MISSED" }
            ));
        }
        out.push(fig);
        below = Some((n, r));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_run_measures() {
        let figs = run(&Plan { sizes: vec![5, 20], steps: 20, target: 200 }).unwrap();
        assert_eq!(figs.len(), 2);
        assert!(figs[0].ratio.is_none());
        assert!(figs[1].ratio.is_some() && figs[1].value > 0.0);
    }
}
