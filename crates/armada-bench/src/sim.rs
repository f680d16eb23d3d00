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
    /// Team sizes, smallest first (each is compared with the one before).
    pub sizes: Vec<usize>,
    /// Steps per run (the same stretch of simulated time at every size).
    pub steps: usize,
    /// Robot-steps to reach at each size (fresh worlds are run until they are).
    pub target: usize,
}

impl Plan {
    pub fn new(quick: bool) -> Plan {
        if quick {
            Plan { sizes: vec![10, 100, 1000], steps: 400, target: 400_000 }
        } else {
            Plan { sizes: vec![10, 100, 1000], steps: 2000, target: 4_000_000 }
        }
    }
}

/// The simulator's speed at one team size.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rate {
    robots: usize,
    /// Robot-steps per second of wall clock, over every run.
    per_second: f64,
    /// Fresh worlds run to reach the plan's target.
    runs: usize,
}

fn rate(n: usize, steps: usize, target: usize) -> anyhow::Result<Rate> {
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
    Ok(Rate { robots: n, per_second: (runs * steps * n) as f64 / secs.max(1e-9), runs })
}

pub fn run(plan: &Plan) -> anyhow::Result<Vec<Figure>> {
    let mut out = Vec::new();
    let mut below: Option<Rate> = None;
    for &n in &plan.sizes {
        let Rate { per_second: r, runs, .. } = rate(n, plan.steps, plan.target)?;
        let peer = below
            .map_or_else(|| "(smallest size)".to_string(), |b| format!("the rate at {} robots", b.robots));
        let mut fig = Figure::new(SECTION, format!("robot-steps/s, {n} robots"), n, "steps/s")
            .measured(r, peer, below.map(|b| b.per_second))
            .note(format!("{runs} runs x {} steps", plan.steps));
        if n == 100 {
            fig = fig.note(format!(
                "{runs} runs x {} steps; goal >= {GOAL_AT_100:.0} robot-steps/s at 100 robots: {}",
                plan.steps,
                if r >= GOAL_AT_100 { "met" } else { "MISSED" }
            ));
        }
        out.push(fig);
        below = Some(Rate { robots: n, per_second: r, runs });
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
