//! `allocation-quality`: the paper's sequential auction (`cnp`) against the `optimal`
//! allocator (the most tasks, then the largest total bid), on random instances of growing size
//! and on the example requests over the example team.
//!
//! Two families of random instance, n tasks and n robots, n = 4, 8, ... 256:
//! - `uniform`: every robot bids on every task, bids uniform on (0, 1];
//! - `heterogeneous`: a random team (vehicle type, three random sensors, fuel from 20% to a
//!   full tank, one robot in four stealthy) and random tasks (an environment or none, a sensor
//!   half the time, stealth one time in ten, a moving target one time in four) on a
//!   10,000-unit square map; the robots' own bids ([`armada_cnp::RobotProfile::evaluate`]),
//!   0 where a hard constraint fails. (The generator of armada-cnp's benchmark.)
//!
//! Per instance: each allocator's total bid and tasks allocated, their ratio (cnp total over
//! optimal total; 1 where both are 0), and each allocator's time, the best of three runs (the
//! wall clock: the only figures of armada's experiments that depend on it; they are left out
//! of the determinism test). The example instances are `examples/*.feature.data` over
//! `examples/team.toml`, allocated as `armada plan` does ([`armada_cnp::allocate_request`]).

use crate::harness;
use crate::plot::{Chart, Point, Series, Style};
use crate::report::{Report, Table};
use crate::stats;
use armada_cnp::{Allocator, BidMatrix, Instant, allocate_matrix, allocate_request};
use serde::Serialize;

/// The instance sizes (tasks = robots = n).
pub const SIZES: [usize; 7] = [4, 8, 16, 32, 64, 128, 256];

/// The default number of random instances per family and size.
pub const DEFAULT_INSTANCES: usize = 50;

/// A family of random instances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// Dense uniform bids.
    Uniform,
    /// A random team's own bids for random tasks, with hard constraints.
    Heterogeneous,
}

impl Family {
    /// Every family, in the order the tables and charts list them.
    pub const ALL: [Family; 2] = [Family::Uniform, Family::Heterogeneous];

    /// Its name in the tables, the CSV's `family` column and the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Family::Uniform => "uniform",
            Family::Heterogeneous => "heterogeneous",
        }
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Random instances per family and size.
    pub instances: usize,
    /// The instance sizes n (n tasks, n robots), each from 1 to 2048.
    pub sizes: Vec<usize>,
    /// The experiment's seed: instance t of a condition has the seed of stream
    /// `condition * instances + t` ([`harness::run_seed`]).
    pub seed: u64,
}

impl Default for Config {
    fn default() -> Self {
        Config { instances: DEFAULT_INSTANCES, sizes: SIZES.to_vec(), seed: 1 }
    }
}

/// A uniform instance: n x n bids on (0, 1] (armada-cnp's seeded synthetic matrix).
pub fn uniform(n: usize, seed: u64) -> BidMatrix {
    armada_cnp::synthetic::uniform_matrix(n, seed)
}

/// A heterogeneous instance: a random team's bids for random tasks (0 for a refusal), from
/// armada-cnp's seeded synthetic team and task list.
pub fn heterogeneous(n: usize, seed: u64) -> BidMatrix {
    let (tasks, robots) = armada_cnp::synthetic::instance(n, n, seed);
    let mut bids = Vec::with_capacity(n * n);
    for t in &tasks {
        for r in &robots {
            bids.push(r.evaluate(t, Instant::ZERO).map_or(0.0, |b| b.value));
        }
    }
    // Bids are 0 or a robot's bid in (0, 1], n * n of them.
    #[allow(clippy::expect_used)]
    BidMatrix::new(n, n, bids).expect("n x n bids in [0, 1]")
}

/// A result and the time it took.
struct Timed<R> {
    /// The best of three runs, milliseconds of wall clock.
    ms: f64,
    /// The last run's result (every run gives the same).
    result: R,
}

/// The best of three timings of `f`, and its result.
fn timed<R>(mut f: impl FnMut() -> R) -> Timed<R> {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64() * 1000.0);
        out = Some(r);
    }
    match out {
        Some(result) => Timed { ms: best, result },
        None => Timed { ms: best, result: f() },
    }
}

/// What one allocator made of an instance.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    /// The sum of the winning bids.
    total: f64,
    /// How many tasks got a robot.
    allocated: usize,
    /// Its time ([`Timed::ms`]).
    ms: f64,
}

/// One instance's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Instance {
    /// `uniform`, `heterogeneous`, or the example request's file.
    pub family: String,
    /// Its tasks: n for a random instance, the request's for an example.
    pub tasks: usize,
    /// Its robots: n for a random instance, the example team's for an example.
    pub robots: usize,
    /// Its number within its family and size, from 0 (0 for an example).
    pub instance: usize,
    /// Its seed (0 for an example).
    pub seed: u64,
    /// The sum of cnp's winning bids.
    pub cnp_total: f64,
    /// The sum of optimal's winning bids: at least cnp's when both allocate as many tasks.
    pub optimal_total: f64,
    /// cnp total over optimal total (1 where both are 0).
    pub ratio: f64,
    /// How many tasks cnp gave a robot.
    pub cnp_allocated: usize,
    /// How many tasks optimal gave a robot: never fewer than cnp.
    pub optimal_allocated: usize,
    /// cnp's time, ms (best of three).
    pub cnp_ms: f64,
    /// optimal's time, ms (best of three).
    pub optimal_ms: f64,
}

fn ratio(cnp: f64, optimal: f64) -> f64 {
    if optimal > 0.0 { cnp / optimal } else { 1.0 }
}

impl Instance {
    /// The figures of both allocators on one instance, numbered 0 with seed 0 (as an example
    /// is; a random instance sets its own).
    fn of(family: String, tasks: usize, robots: usize, cnp: Outcome, optimal: Outcome) -> Instance {
        Instance {
            family,
            tasks,
            robots,
            instance: 0,
            seed: 0,
            cnp_total: cnp.total,
            optimal_total: optimal.total,
            ratio: ratio(cnp.total, optimal.total),
            cnp_allocated: cnp.allocated,
            optimal_allocated: optimal.allocated,
            cnp_ms: cnp.ms,
            optimal_ms: optimal.ms,
        }
    }
}

fn compare(family: &str, instance: usize, seed: u64, m: &BidMatrix) -> Instance {
    let outcome = |allocator| {
        let t = timed(|| allocate_matrix(m, allocator));
        Outcome { total: t.result.total, allocated: t.result.assignments.len(), ms: t.ms }
    };
    let (cnp, optimal) = (outcome(Allocator::Cnp), outcome(Allocator::Optimal));
    Instance { instance, seed, ..Instance::of(family.to_string(), m.tasks(), m.robots(), cnp, optimal) }
}

/// Why the experiment cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AllocationError {
    /// The configuration is out of range; the message names the flag or the value.
    #[error("{0}")]
    Config(String),
    /// An example request or the example team does not read (a broken build).
    #[error(transparent)]
    Example(#[from] crate::examples::ExampleError),
    /// An example's task constraints cannot be read.
    #[error("examples/{file}: {source}")]
    Spec {
        /// The request's file under `examples/`.
        file: String,
        /// The task and constraint, and what is wrong with it.
        source: armada_cnp::SpecError,
    },
}

/// The example requests over the example team, both allocators.
pub fn example_instances() -> Result<Vec<Instance>, AllocationError> {
    let team = crate::examples::team("team.toml")?;
    let mut out = Vec::new();
    for path in crate::examples::request_paths() {
        let request = crate::examples::request(path)?;
        let outcome = |allocator| -> Result<Outcome, AllocationError> {
            let t = timed(|| allocate_request(&request, &team, allocator));
            let a = t.result.map_err(|source| AllocationError::Spec { file: path.to_string(), source })?;
            Ok(Outcome { total: a.total, allocated: a.assignments.len(), ms: t.ms })
        };
        let (cnp, optimal) = (outcome(Allocator::Cnp)?, outcome(Allocator::Optimal)?);
        out.push(Instance::of(path.to_string(), request.tasks.len(), team.robots.len(), cnp, optimal));
    }
    Ok(out)
}

/// A condition of the random instances: a family at a size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Condition {
    family: Family,
    /// Tasks, and robots: the instances are square.
    n: usize,
}

/// The conditions in run order: each family, and within it each size as configured.
fn conditions(config: &Config) -> Vec<Condition> {
    Family::ALL
        .iter()
        .flat_map(|&family| config.sizes.iter().map(move |&n| Condition { family, n }))
        .collect()
}

/// Runs the experiment (random instances in parallel on the current rayon pool; `progress`
/// after each).
pub fn run(
    config: &Config,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<Instance>, Report), AllocationError> {
    if config.instances == 0 {
        return Err(AllocationError::Config("--runs: expected at least 1 instance per size, found 0".into()));
    }
    if let Some(bad) = config.sizes.iter().find(|n| **n == 0 || **n > 2048) {
        return Err(AllocationError::Config(format!("expected instance sizes from 1 to 2048, found {bad}")));
    }
    let conditions = conditions(config);
    let random = harness::run_all(
        &conditions,
        config.instances,
        config.seed,
        &harness::by_index(config.instances),
        progress,
        |&Condition { family, n }, id| {
            let m = match family {
                Family::Uniform => uniform(n, id.seed),
                Family::Heterogeneous => heterogeneous(n, id.seed),
            };
            compare(family.name(), id.trial, id.seed, &m)
        },
    );
    let examples = example_instances()?;
    let report = report(config, &conditions, &random, &examples);
    let mut all = random;
    all.extend(examples);
    Ok((all, report))
}

fn ms(x: f64) -> String {
    if x < 0.1 { format!("{x:.4}") } else { format!("{x:.2}") }
}

/// One family and size summarised over its instances: a row of the first table, a point of
/// each chart, and an element of the JSON summary's `random` (the field names are its keys).
#[derive(Serialize)]
struct SizeSummary {
    family: &'static str,
    n: usize,
    ratio: stats::Summary,
    worst_ratio: f64,
    cnp_allocated: stats::Summary,
    optimal_allocated: stats::Summary,
    cnp_ms_median: f64,
    optimal_ms_median: f64,
}

fn summarise(condition: &Condition, xs: &[Instance]) -> SizeSummary {
    let col = |g: &dyn Fn(&Instance) -> f64| xs.iter().map(g).collect::<Vec<f64>>();
    SizeSummary {
        family: condition.family.name(),
        n: condition.n,
        ratio: stats::mean_ci(&col(&|x| x.ratio)),
        worst_ratio: col(&|x| x.ratio).into_iter().fold(f64::INFINITY, f64::min),
        cnp_allocated: stats::mean_ci(&col(&|x| x.cnp_allocated as f64)),
        optimal_allocated: stats::mean_ci(&col(&|x| x.optimal_allocated as f64)),
        cnp_ms_median: stats::median(&col(&|x| x.cnp_ms)),
        optimal_ms_median: stats::median(&col(&|x| x.optimal_ms)),
    }
}

fn report(config: &Config, conditions: &[Condition], random: &[Instance], examples: &[Instance]) -> Report {
    let k = config.instances;
    let rows: Vec<SizeSummary> =
        conditions.iter().zip(random.chunks(k)).map(|(c, xs)| summarise(c, xs)).collect();
    Report {
        experiment: "allocation-quality".into(),
        title: "Allocation quality: the sequential auction against the optimum".into(),
        notes: notes(config),
        tables: vec![random_table(k, &rows), examples_table(examples)],
        runs: runs_table(random, examples),
        charts: vec![ratio_chart(k, &rows), allocated_chart(k, &rows), time_chart(&rows)],
        json: serde_json::json!({
            "experiment": "allocation-quality",
            "seed": config.seed,
            "instances": k,
            "sizes": config.sizes,
            "random": rows,
            "examples": examples,
        }),
    }
}

fn random_table(k: usize, rows: &[SizeSummary]) -> Table {
    let mut table = Table::new(
        "Random instances (n tasks, n robots): mean ± 95% half-width (Student's t); times are medians",
        &[
            "family",
            "n",
            "instances",
            "cnp / optimal total",
            "worst ratio",
            "tasks allocated: cnp",
            "tasks allocated: optimal",
            "cnp ms",
            "optimal ms",
            "cnp / optimal time",
        ],
    );
    for r in rows {
        let (cm, om) = (r.cnp_ms_median, r.optimal_ms_median);
        table.push(vec![
            r.family.to_string(),
            r.n.to_string(),
            k.to_string(),
            r.ratio.display(4),
            format!("{:.4}", r.worst_ratio),
            r.cnp_allocated.display(2),
            r.optimal_allocated.display(2),
            ms(cm),
            ms(om),
            if om > 0.0 { format!("{:.2}", cm / om) } else { "-".into() },
        ]);
    }
    table
}

fn examples_table(examples: &[Instance]) -> Table {
    let mut ex = Table::new(
        "The example requests over examples/team.toml",
        &[
            "request",
            "tasks",
            "robots",
            "cnp total",
            "optimal total",
            "cnp / optimal",
            "allocated: cnp",
            "allocated: optimal",
            "cnp ms",
            "optimal ms",
        ],
    );
    for e in examples {
        ex.push(vec![
            e.family.clone(),
            e.tasks.to_string(),
            e.robots.to_string(),
            format!("{:.4}", e.cnp_total),
            format!("{:.4}", e.optimal_total),
            format!("{:.4}", e.ratio),
            e.cnp_allocated.to_string(),
            e.optimal_allocated.to_string(),
            ms(e.cnp_ms),
            ms(e.optimal_ms),
        ]);
    }
    ex
}

/// Every instance, random then examples, one CSV line each.
fn runs_table(random: &[Instance], examples: &[Instance]) -> Table {
    let mut runs = Table::new(
        "runs",
        &[
            "family",
            "tasks",
            "robots",
            "instance",
            "seed",
            "cnp_total",
            "optimal_total",
            "ratio",
            "cnp_allocated",
            "optimal_allocated",
            "cnp_ms",
            "optimal_ms",
        ],
    );
    for x in random.iter().chain(examples) {
        runs.push(vec![
            x.family.clone(),
            x.tasks.to_string(),
            x.robots.to_string(),
            x.instance.to_string(),
            x.seed.to_string(),
            format!("{:.12}", x.cnp_total),
            format!("{:.12}", x.optimal_total),
            format!("{:.12}", x.ratio),
            x.cnp_allocated.to_string(),
            x.optimal_allocated.to_string(),
            format!("{:.6}", x.cnp_ms),
            format!("{:.6}", x.optimal_ms),
        ]);
    }
    runs
}

/// One series per family (uniform in the palette's first colour, heterogeneous in its
/// second), a point per size.
fn family_series(
    rows: &[SizeSummary],
    point: &dyn Fn(&SizeSummary) -> Point,
    style: Style,
    name: &dyn Fn(&str) -> String,
) -> Vec<Series> {
    Family::ALL
        .iter()
        .map(|fam| Series {
            name: name(fam.name()),
            points: rows.iter().filter(|r| r.family == fam.name()).map(point).collect(),
            style,
            colour: Some(if fam == &Family::Uniform { 0 } else { 1 }),
        })
        .collect()
}

fn ratio_chart(k: usize, rows: &[SizeSummary]) -> Chart {
    Chart {
        name: "ratio".into(),
        title: "cnp total bid over optimal total bid".into(),
        subtitle: Some(format!("{k} random instances per point; mean and 95% CI")),
        x_label: "n (tasks = robots)".into(),
        y_label: "cnp / optimal".into(),
        x_log2: true,
        y_range: None,
        series: family_series(
            rows,
            &|r| Point { x: r.n as f64, y: r.ratio.mean, ci: Some((r.ratio.low, r.ratio.high)) },
            Style::Line,
            &|f| f.to_string(),
        ),
    }
}

fn allocated_chart(k: usize, rows: &[SizeSummary]) -> Chart {
    let mut series = family_series(
        rows,
        &|r| Point { x: r.n as f64, y: r.cnp_allocated.mean / r.n as f64, ci: None },
        Style::Line,
        &|f| format!("cnp, {f}"),
    );
    series.extend(family_series(
        rows,
        &|r| Point { x: r.n as f64, y: r.optimal_allocated.mean / r.n as f64, ci: None },
        Style::Dashed,
        &|f| format!("optimal, {f}"),
    ));
    Chart {
        name: "allocated".into(),
        title: "share of tasks allocated".into(),
        subtitle: Some(format!("{k} random instances per point; mean")),
        x_label: "n (tasks = robots)".into(),
        y_label: "tasks allocated / n".into(),
        x_log2: true,
        y_range: Some((0.0, 1.05)),
        series,
    }
}

fn time_chart(rows: &[SizeSummary]) -> Chart {
    let mut series = family_series(rows, &|r| Point::at(r.n as f64, r.cnp_ms_median), Style::Line, &|f| {
        format!("cnp, {f}")
    });
    series.extend(family_series(
        rows,
        &|r| Point::at(r.n as f64, r.optimal_ms_median),
        Style::Dashed,
        &|f| format!("optimal, {f}"),
    ));
    Chart {
        name: "time".into(),
        title: "allocation time (median, best of 3 per instance)".into(),
        subtitle: Some("wall clock on this machine: figures vary from run to run".into()),
        x_label: "n (tasks = robots)".into(),
        y_label: "milliseconds".into(),
        x_log2: true,
        y_range: None,
        series,
    }
}

fn notes(config: &Config) -> Vec<String> {
    vec![format!(
        "{} random instances per family and size, seed {}; sizes {}. `cnp` is the paper's sequential auction through the protocol machines (one auction per task in order, highest bid wins, a robot holds one task); `optimal` allocates the most tasks, then the largest total bid. Ratios are cnp's total over optimal's (1 where both are 0). Times are the wall clock (best of three runs per instance, median over instances) and vary between runs; every other figure is a function of the seed.",
        config.instances,
        config.seed,
        config.sizes.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
    )]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn optimal_is_never_beaten_and_cnp_is_optimal_on_one_task() {
        for seed in 0..20 {
            for m in [uniform(6, seed), heterogeneous(6, seed)] {
                let x = compare("t", 0, seed, &m);
                assert!(x.optimal_allocated >= x.cnp_allocated);
                if x.optimal_allocated == x.cnp_allocated {
                    assert!(x.optimal_total >= x.cnp_total - 1e-12, "{x:?}");
                }
            }
            let x = compare("t", 0, seed, &uniform(1, seed));
            assert_eq!(x.ratio, 1.0);
        }
    }

    #[test]
    fn the_examples_allocate() {
        let ex = example_instances().unwrap();
        assert!(ex.len() >= 2);
        for e in &ex {
            assert!(e.optimal_allocated >= e.cnp_allocated, "{e:?}");
            assert!(e.ratio > 0.0 && e.ratio <= 1.0 + 1e-12, "{e:?}");
        }
    }
}
