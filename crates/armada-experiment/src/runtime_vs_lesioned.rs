//! `runtime-vs-lesioned`: the paper's empirical evaluation (section V) of the runtime design
//! against a baseline whose dynamic reallocation is lesioned, after MissionLab's harness: every
//! bidder starts at a random point of the map where its vehicle may be (off the land boxes for
//! boats, submarines and aircraft, as `mine_land.txt` gave them; on land for ground robots),
//! and each condition (scenario x fault rate x design) runs many trials (250 by default).
//!
//! Each run goes through [`run_condition`]`(scenario, seed, lesion)`: the runtime design's
//! scenario (leader, bidders, reneging and re-auction; `examples/scenarios/runtime-*.toml`)
//! with its bidders placed at random, rehearsed with the scenario's lesion switch set for the
//! lesioned baseline (no reneging, no reallocation). The leader keeps its deployment point and
//! the robots that do not bid (the NMC survey boat) keep theirs: MissionLab placed the bidders.
//!
//! Seeds: the run of trial t of scenario s (its place in [`SCENARIOS`]) has the seed of stream
//! `s * runs + t`, whatever its fault rate and design, and whichever other scenarios run with
//! it (common random numbers): the same placement, the same radio and fault
//! draws under every fault rate and both designs, so a difference between the designs is the
//! design's, and the paired differences table compares like with like.

use crate::harness::{self, RunId};
use crate::plot::{Chart, Point, Series, Style};
use crate::report::{Report, Table};
use crate::stats::{self, Summary};
use armada_mission::team::VehicleType;
use armada_runtime::Vec2;
use armada_sim::{Metrics, Scenario};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use serde::Serialize;

/// A scenario of the experiment: its name on the command line, its example file, what it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioChoice {
    /// Its name (`--scenario NAME`).
    pub name: &'static str,
    /// Its file under `examples/`.
    pub file: &'static str,
    /// What it rehearses.
    pub about: &'static str,
    /// The name of its "leader lost" condition: the scenario with its leader killed mid-run.
    pub leader_lost: &'static str,
    /// When the leader is killed in that condition, mission seconds: after the first tasks
    /// are auctioned, well before a run ends.
    pub leader_lost_at: f64,
}

/// The experiment's scenarios: naval mine countermeasures, vessel interception, target
/// tracking.
pub const SCENARIOS: [ScenarioChoice; 3] = [
    ScenarioChoice {
        name: "nmc",
        file: "scenarios/runtime-nmc.toml",
        about: "naval mine countermeasures: the leader auctions a neutralisation for each mine the survey finds on the sea-mines map",
        leader_lost: "nmc-leader-lost",
        leader_lost_at: 120.0,
    },
    ScenarioChoice {
        name: "intercept",
        file: "scenarios/runtime-intercept.toml",
        about: "vessel interception: the leader auctions the interception of a vessel making for the shore map's pier",
        leader_lost: "intercept-leader-lost",
        leader_lost_at: 10.0,
    },
    ScenarioChoice {
        name: "track",
        file: "scenarios/runtime-track.toml",
        about: "target tracking: the leader auctions the tracking of a patrolling vessel, to be watched for five minutes",
        leader_lost: "track-leader-lost",
        leader_lost_at: 120.0,
    },
];

/// A scenario name that is not one of [`SCENARIOS`]; the message names the ones there are.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected a scenario {} or all, found \"{name}\"", scenario_names())]
pub struct UnknownScenario {
    /// The name as given (on the command line, or in the configuration).
    pub name: String,
}

fn scenario_names() -> String {
    SCENARIOS.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
}

/// The scenario of that name, or why not.
pub fn scenario_choice(name: &str) -> Result<ScenarioChoice, UnknownScenario> {
    SCENARIOS
        .iter()
        .copied()
        .find(|s| s.name == name)
        .ok_or_else(|| UnknownScenario { name: name.to_string() })
}

/// The design a run rehearses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Design {
    /// Runtime CNP: reneging and re-auction alive.
    Runtime,
    /// The baseline: reneging and reallocation switched off.
    Lesioned,
}

impl Design {
    /// Both, in table order.
    pub const ALL: [Design; 2] = [Design::Runtime, Design::Lesioned];

    /// Its name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Design::Runtime => "runtime",
            Design::Lesioned => "lesioned",
        }
    }

    /// Whether it is the lesioned baseline.
    pub fn lesion(self) -> bool {
        self == Design::Lesioned
    }
}

/// The default fault rates, per robot per second: none, 0.001 (3.6 faults per robot-hour: a
/// fault in about one nmc run in three), 0.003 (10.8 per robot-hour). The missions last from
/// under a minute (intercept) to about half an hour (nmc), so lower rates hardly ever strike.
pub const DEFAULT_FAULT_RATES: [f64; 3] = [0.0, 0.001, 0.003];

/// The default number of trials per condition (MissionLab's harness ran 250).
pub const DEFAULT_RUNS: usize = 250;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The scenarios, by name ([`SCENARIOS`]).
    pub scenarios: Vec<String>,
    /// Trials per condition, at least 1.
    pub runs: usize,
    /// Fault rates, per robot per second (each from 0 to 1).
    pub fault_rates: Vec<f64>,
    /// The experiment's seed: trial t of scenario s runs with the seed of stream `s * runs + t`.
    pub seed: u64,
}

impl Config {
    /// How many runs the experiment makes: per scenario, each fault rate's conditions and the
    /// leader-lost condition, under each design, `runs` trials each.
    pub fn total_runs(&self) -> usize {
        self.scenarios.len() * (self.fault_rates.len() + 1) * Design::ALL.len() * self.runs
    }
}

impl Default for Config {
    fn default() -> Self {
        Config {
            scenarios: SCENARIOS.iter().map(|s| s.name.to_string()).collect(),
            runs: DEFAULT_RUNS,
            fault_rates: DEFAULT_FAULT_RATES.to_vec(),
            seed: 1,
        }
    }
}

/// Why the experiment cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExperimentError {
    /// The configuration is out of range; the message names the flag and the value.
    #[error("{0}")]
    Config(String),
    /// An example scenario does not read (a broken build).
    #[error(transparent)]
    Example(#[from] crate::examples::ExampleError),
    /// A run cannot be made.
    #[error("scenario {scenario}, fault rate {fault_rate}, {design}, trial {trial} (seed {seed}): {source}")]
    Run {
        /// The scenario's name.
        scenario: String,
        /// The fault rate, per robot per second.
        fault_rate: f64,
        /// The design's name ([`Design::name`]).
        design: &'static str,
        /// The trial, from 0.
        trial: usize,
        /// The run's seed.
        seed: u64,
        /// What went wrong (boxed: a simulator error is large, and rare).
        source: Box<RunError>,
    },
}

/// Why one run cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A bidder finds no room on the map.
    #[error(transparent)]
    Placement(#[from] NoRoom),
    /// The placed scenario does not rehearse (a robot's FSA cannot run).
    #[error(transparent)]
    Simulation(#[from] armada_sim::world::SimError),
}

/// Where a robot may start: the land boxes and polygons of its map, or anywhere off them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ground {
    /// On land (a ground robot).
    Land,
    /// Off land (a boat, a submarine or an aircraft).
    Water,
}

impl std::fmt::Display for Ground {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Ground::Land => "on land",
            Ground::Water => "off land",
        })
    }
}

/// A robot for which 100,000 uniform draws found no point of its ground on the
/// map (a map all land for a boat, or without land for a ground robot).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "robot \"{robot}\" (a {vehicle}) finds no point {ground} on the {width} x {height} map \"{map}\" in {PLACEMENT_TRIES} draws"
)]
pub struct NoRoom {
    /// The robot's id.
    pub robot: String,
    /// Its vehicle, which decides its ground.
    pub vehicle: VehicleType,
    /// Where it had to be.
    pub ground: Ground,
    /// The map's width, map units.
    pub width: f64,
    /// The map's height, map units.
    pub height: f64,
    /// The map's name.
    pub map: String,
}

/// How many points a robot's random start may be drawn from before the map is declared to
/// have no room for it.
const PLACEMENT_TRIES: usize = 100_000;

/// Puts every bidder of the scenario (a robot whose FSA bids, CNP_BidOnTask) at a random point
/// of its map where its vehicle may be: off land (the land boxes and polygons) for a boat, a
/// submarine or an aircraft, on land for a ground robot; uniform over the map, by rejection.
/// The leader and the robots that do not bid keep their places. The generator is seeded by the
/// caller.
pub fn place_at_random(scenario: &mut Scenario, rng: &mut ChaCha8Rng) -> Result<(), NoRoom> {
    let map = &scenario.map;
    let unit = |rng: &mut ChaCha8Rng| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mission = &scenario.mission;
    let bids = |id: &str| {
        mission.robot(id).is_some_and(|r| r.fsa.states.iter().any(|s| s.behavior == "CNP_BidOnTask"))
    };
    for robot in scenario.team.robots.iter_mut().filter(|r| bids(&r.id)) {
        let ground =
            if armada_sim::sensors::allowed_on_water(robot.vehicle) { Ground::Water } else { Ground::Land };
        let on_land = ground == Ground::Land;
        let mut placed = None;
        for _ in 0..PLACEMENT_TRIES {
            let p = Vec2::new(map.origin.x + unit(rng) * map.width, map.origin.y + unit(rng) * map.height);
            if map.contains(p) && map.is_land(p) == on_land {
                placed = Some(p);
                break;
            }
        }
        let Some(p) = placed else {
            return Err(NoRoom {
                robot: robot.id.clone(),
                vehicle: robot.vehicle,
                ground,
                width: map.width,
                height: map.height,
                map: map.name.clone(),
            });
        };
        robot.position = [p.x, p.y];
    }
    Ok(())
}

/// The salt that separates a run's placement generator from the simulator's own.
const PLACEMENT_SALT: u64 = 0x504C_4143_454D_454E; // "PLACEMEN"

/// One run of a condition: the scenario (with the condition's fault rate already set) with its
/// robots placed at random ([`place_at_random`], from `seed`), rehearsed with `seed`.
///
/// `lesion` switches reneging and reallocation off (the scenario's lesion switch).
pub fn run_condition(scenario: &Scenario, seed: u64, lesion: bool) -> Result<Metrics, RunError> {
    let mut scenario = scenario.clone();
    scenario.lesion = lesion;
    let mut rng = ChaCha8Rng::seed_from_u64(harness::mix(seed ^ PLACEMENT_SALT));
    place_at_random(&mut scenario, &mut rng)?;
    Ok(armada_sim::run(scenario, seed, false, None).map(|(m, _)| m)?)
}

/// A condition: a scenario at a fault rate under a design, or a scenario's "leader lost"
/// condition (its leader killed mid-run, no random faults) under a design.
#[derive(Debug, Clone)]
pub struct Condition {
    /// The scenario's name, or its "leader lost" condition's ([`ScenarioChoice::leader_lost`]).
    pub scenario: &'static str,
    /// Its index in [`SCENARIOS`] (its random streams).
    pub scenario_index: usize,
    /// The fault rate, per robot per second.
    pub fault_rate: f64,
    /// Whether reneging and reallocation are alive, or lesioned.
    pub design: Design,
    /// The scenario with the fault rate set.
    pub world: Scenario,
}

/// One run's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// The scenario's name.
    pub scenario: &'static str,
    /// The fault rate, per robot per second.
    pub fault_rate: f64,
    /// Which design ran: the runtime one, or the lesioned baseline.
    pub design: Design,
    /// The trial within its condition, from 0.
    pub trial: usize,
    /// Its seed: the same for this trial under every fault rate and both designs.
    pub seed: u64,
    /// Whether every task was done by the end.
    pub success: bool,
    /// Simulated seconds until the mission ended or its time limit.
    pub time: f64,
    /// Tasks in the scenario.
    pub tasks_total: usize,
    /// Tasks done by the end.
    pub tasks_done: usize,
    /// Tasks not done by the end: `tasks_total - tasks_done`.
    pub tasks_failed: usize,
    /// Tasks given to another robot during the mission (always 0 when lesioned).
    pub reallocations: usize,
    /// Robots lost by the end (out of fuel: a fault may leak it).
    pub robots_lost: usize,
    /// Radio transmissions, notices and Contract Net messages alike: one per receiver in
    /// reach.
    pub messages_sent: usize,
    /// Of those, lost to the radio's loss rate.
    pub messages_lost: usize,
    /// The team's distance, map units.
    pub distance: f64,
    /// The team's fuel burnt, in full tanks.
    pub fuel: f64,
}

impl Run {
    fn of(c: &Condition, id: RunId, m: &Metrics) -> Run {
        Run {
            scenario: c.scenario,
            fault_rate: c.fault_rate,
            design: c.design,
            trial: id.trial,
            seed: id.seed,
            success: m.success,
            time: m.time,
            tasks_total: m.tasks_total,
            tasks_done: m.tasks_done,
            tasks_failed: m.tasks_failed,
            reallocations: m.reallocations,
            robots_lost: m.robots_lost,
            messages_sent: m.messages_sent,
            messages_lost: m.messages_lost,
            distance: m.robots.iter().map(|r| r.distance).sum(),
            fuel: m.robots.iter().map(|r| r.fuel_used).sum(),
        }
    }
}

/// A condition's figures over its trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionSummary {
    /// The scenario's name.
    pub scenario: &'static str,
    /// The fault rate, per robot per second.
    pub fault_rate: f64,
    /// Which design ran: the runtime one, or the lesioned baseline.
    pub design: Design,
    /// Its trials ([`Config::runs`]).
    pub runs: usize,
    /// Mission success rate (Wilson interval).
    pub success: Summary,
    /// Tasks done per run.
    pub tasks_done: Summary,
    /// Tasks in the scenario (as its first run counted them).
    pub tasks_total: usize,
    /// Simulated time to the end of every run (success or not).
    pub time: Summary,
    /// Time to completion of the successful runs.
    pub completion_time: Summary,
    /// The team's distance per run, map units.
    pub distance: Summary,
    /// The team's fuel per run, in full tanks.
    pub fuel: Summary,
    /// Reallocations per run ([`Run::reallocations`]).
    pub reallocations: Summary,
    /// Radio transmissions per run ([`Run::messages_sent`]).
    pub messages_sent: Summary,
    /// Transmissions lost per run.
    pub messages_lost: Summary,
    /// Robots lost per run.
    pub robots_lost: Summary,
}

fn summarise(c: &Condition, runs: &[Run]) -> ConditionSummary {
    let f = |g: &dyn Fn(&Run) -> f64| stats::mean_ci(&runs.iter().map(g).collect::<Vec<_>>());
    let done: Vec<f64> = runs.iter().filter(|r| r.success).map(|r| r.time).collect();
    ConditionSummary {
        scenario: c.scenario,
        fault_rate: c.fault_rate,
        design: c.design,
        runs: runs.len(),
        success: stats::proportion_ci(runs.iter().filter(|r| r.success).count(), runs.len()),
        tasks_done: f(&|r| r.tasks_done as f64),
        tasks_total: runs.first().map_or(0, |r| r.tasks_total),
        time: f(&|r| r.time),
        completion_time: stats::mean_ci(&done),
        distance: f(&|r| r.distance),
        fuel: f(&|r| r.fuel),
        reallocations: f(&|r| r.reallocations as f64),
        messages_sent: f(&|r| r.messages_sent as f64),
        messages_lost: f(&|r| r.messages_lost as f64),
        robots_lost: f(&|r| r.robots_lost as f64),
    }
}

/// The conditions of a configuration, in run order: scenario, then fault rate, then design.
pub fn conditions(config: &Config) -> Result<Vec<Condition>, ExperimentError> {
    if config.runs == 0 {
        return Err(ExperimentError::Config("--runs: expected at least 1 run per condition, found 0".into()));
    }
    if config.fault_rates.is_empty() {
        return Err(ExperimentError::Config("--fault-rate: expected at least one fault rate".into()));
    }
    for r in &config.fault_rates {
        if !(0.0..=1.0).contains(r) {
            return Err(ExperimentError::Config(format!(
                "--fault-rate: expected a rate from 0 to 1 per robot per second, found {r}"
            )));
        }
    }
    let mut out = Vec::new();
    for name in &config.scenarios {
        let choice =
            scenario_choice(name).map_err(|e| ExperimentError::Config(format!("--scenario: {e}")))?;
        // Its place in SCENARIOS, so a scenario's trials are the same run alone or with others.
        let si = SCENARIOS.iter().position(|s| s.name == choice.name).unwrap_or(0);
        let base = crate::examples::scenario(choice.file)?;
        for &rate in &config.fault_rates {
            for design in Design::ALL {
                let mut world = base.clone();
                world.fault_rate = rate;
                out.push(Condition {
                    scenario: choice.name,
                    scenario_index: si,
                    fault_rate: rate,
                    design,
                    world,
                });
            }
        }
        // The leader lost: the same trials (the scenario's streams), the runtime design's
        // successor taking over against the baseline's none.
        let world = leader_lost(&base, choice.leader_lost_at);
        for design in Design::ALL {
            out.push(Condition {
                scenario: choice.leader_lost,
                scenario_index: si,
                fault_rate: 0.0,
                design,
                world: world.clone(),
            });
        }
    }
    Ok(out)
}

/// The scenario with its leader (the robot the team marks `leader`) killed at `at` seconds
/// and no random faults.
pub fn leader_lost(base: &Scenario, at: f64) -> Scenario {
    let mut world = base.clone();
    world.fault_rate = 0.0;
    if let Some(leader) = world.team.robots.iter().find(|r| r.leader) {
        let robot = leader.id.clone();
        world.faults.push(armada_sim::scenario::FaultSpec { robot, at, kind: "killed".into() });
    }
    world
}

/// Runs the experiment: every condition's trials in parallel (on the current rayon pool),
/// `progress` called after each run.
pub fn run(config: &Config, progress: &(dyn Fn() + Sync)) -> Result<(Vec<Run>, Report), ExperimentError> {
    let conditions = conditions(config)?;
    let runs = config.runs;
    let stream = |c: usize, t: usize| (conditions[c].scenario_index * runs + t) as u64;
    let results = harness::run_all(&conditions, runs, config.seed, &stream, progress, |c, id| {
        run_condition(&c.world, id.seed, c.design.lesion()).map(|m| Run::of(c, id, &m)).map_err(|source| {
            ExperimentError::Run {
                scenario: c.scenario.to_string(),
                fault_rate: c.fault_rate,
                design: c.design.name(),
                trial: id.trial,
                seed: id.seed,
                source: Box::new(source),
            }
        })
    });
    let all: Vec<Run> = results.into_iter().collect::<Result<_, _>>()?;
    let report = report(config, &conditions, &all);
    Ok((all, report))
}

fn rate_text(r: f64) -> String {
    let s = format!("{r}");
    if s.contains('e') { format!("{r:.6}") } else { s }
}

/// The runs of condition `index` (each condition's trials stand together, in trial order).
fn trials_of(all: &[Run], index: usize, runs: usize) -> &[Run] {
    &all[index * runs..(index + 1) * runs]
}

/// The report of the runs of these conditions.
pub fn report(config: &Config, conditions: &[Condition], all: &[Run]) -> Report {
    let runs = config.runs;
    let summaries: Vec<ConditionSummary> =
        conditions.iter().enumerate().map(|(i, c)| summarise(c, trials_of(all, i, runs))).collect();
    Report {
        experiment: "runtime-vs-lesioned".into(),
        title: "Runtime CNP against the lesioned baseline".into(),
        notes: notes(config),
        tables: vec![conditions_table(&summaries), differences_table(conditions, all, runs)],
        runs: runs_table(all),
        charts: charts(config, conditions, all, &summaries),
        json: serde_json::json!({
            "experiment": "runtime-vs-lesioned",
            "seed": config.seed,
            "runs": runs,
            "fault_rates": config.fault_rates,
            "scenarios": config.scenarios,
            "conditions": summaries,
        }),
    }
}

fn conditions_table(summaries: &[ConditionSummary]) -> Table {
    let mut table = Table::new(
        "Per condition: mean ± 95% confidence half-width",
        &[
            "scenario",
            "fault rate (/robot/s)",
            "design",
            "runs",
            "success rate [95% CI]",
            "tasks done",
            "time (s)",
            "completion time of successes (s)",
            "distance",
            "fuel (tanks)",
            "reallocations",
            "messages sent",
            "robots lost",
        ],
    );
    for s in summaries {
        table.push(vec![
            s.scenario.to_string(),
            rate_text(s.fault_rate),
            s.design.name().to_string(),
            s.runs.to_string(),
            format!(
                "{:.1}% [{:.1}, {:.1}]",
                s.success.mean * 100.0,
                s.success.low * 100.0,
                s.success.high * 100.0
            ),
            format!("{} of {}", s.tasks_done.display(2), s.tasks_total),
            s.time.display(1),
            if s.completion_time.n == 0 {
                "- (no success)".to_string()
            } else {
                format!("{} (n = {})", s.completion_time.display(1), s.completion_time.n)
            },
            s.distance.display(0),
            s.fuel.display(3),
            s.reallocations.display(2),
            s.messages_sent.display(1),
            s.robots_lost.display(2),
        ]);
    }
    table
}

/// Paired differences, runtime minus lesioned, trial by trial: one row per runtime condition
/// followed by its lesioned twin (as [`conditions`] orders them).
fn differences_table(conditions: &[Condition], all: &[Run], runs: usize) -> Table {
    let mut diff = Table::new(
        "Runtime minus lesioned, paired by trial: mean difference ± 95% half-width (Student's t)",
        &["scenario", "fault rate (/robot/s)", "pairs", "success (points of %)", "tasks done", "time (s)"],
    );
    let mut i = 0;
    while i + 1 < conditions.len() {
        let (a, b) = (&conditions[i], &conditions[i + 1]);
        if a.design == Design::Runtime && b.design == Design::Lesioned && a.scenario == b.scenario {
            let (ra, rb) = (trials_of(all, i, runs), trials_of(all, i + 1, runs));
            let d = |g: &dyn Fn(&Run) -> f64| {
                stats::mean_ci(&ra.iter().zip(rb).map(|(x, y)| g(x) - g(y)).collect::<Vec<_>>())
            };
            let succ = d(&|r| if r.success { 100.0 } else { 0.0 });
            diff.push(vec![
                a.scenario.to_string(),
                rate_text(a.fault_rate),
                runs.to_string(),
                succ.display(1),
                d(&|r| r.tasks_done as f64).display(2),
                d(&|r| r.time).display(1),
            ]);
        }
        i += 2;
    }
    diff
}

fn runs_table(all: &[Run]) -> Table {
    let mut runs_table = Table::new(
        "runs",
        &[
            "scenario",
            "fault_rate",
            "design",
            "trial",
            "seed",
            "success",
            "time",
            "tasks_total",
            "tasks_done",
            "tasks_failed",
            "reallocations",
            "robots_lost",
            "messages_sent",
            "messages_lost",
            "distance",
            "fuel",
        ],
    );
    for r in all {
        runs_table.push(vec![
            r.scenario.to_string(),
            rate_text(r.fault_rate),
            r.design.name().to_string(),
            r.trial.to_string(),
            r.seed.to_string(),
            r.success.to_string(),
            format!("{:.1}", r.time),
            r.tasks_total.to_string(),
            r.tasks_done.to_string(),
            r.tasks_failed.to_string(),
            r.reallocations.to_string(),
            r.robots_lost.to_string(),
            r.messages_sent.to_string(),
            r.messages_lost.to_string(),
            format!("{:.3}", r.distance),
            format!("{:.6}", r.fuel),
        ]);
    }
    runs_table
}

/// Two charts per scenario run, in the order the configuration names them: the success rate
/// against the fault rate, and the completion times.
fn charts(
    config: &Config,
    conditions: &[Condition],
    all: &[Run],
    summaries: &[ConditionSummary],
) -> Vec<Chart> {
    let mut charts = Vec::new();
    for name in &config.scenarios {
        let Some(choice) = SCENARIOS.iter().find(|s| s.name == name.as_str()) else { continue };
        charts.push(success_chart(choice, summaries));
        charts.push(completion_chart(choice, config, conditions, all));
    }
    charts
}

fn success_chart(choice: &ScenarioChoice, summaries: &[ConditionSummary]) -> Chart {
    let of = |d: Design| summaries.iter().filter(move |s| s.scenario == choice.name && s.design == d);
    Chart {
        name: format!("success-{}", choice.name),
        title: format!("{}: mission success rate against fault rate", choice.name),
        subtitle: None,
        x_label: "fault rate (per robot per second)".into(),
        y_label: "success rate (95% Wilson CI)".into(),
        x_log2: false,
        y_range: Some((0.0, 1.05)),
        series: Design::ALL
            .iter()
            .map(|&d| Series {
                name: d.name().into(),
                points: of(d)
                    .map(|s| Point {
                        x: s.fault_rate,
                        y: s.success.mean,
                        ci: Some((s.success.low, s.success.high)),
                    })
                    .collect(),
                style: if d == Design::Runtime { Style::Line } else { Style::Dashed },
                colour: None,
            })
            .collect(),
    }
}

/// Completion-time distributions: the share of runs done by each time (an empirical CDF; a
/// run that failed never reaches 1), one series per fault rate and design.
fn completion_chart(
    choice: &ScenarioChoice,
    config: &Config,
    conditions: &[Condition],
    all: &[Run],
) -> Chart {
    let runs = config.runs;
    let mut series = Vec::new();
    for (ci, c) in conditions.iter().enumerate() {
        if c.scenario != choice.name {
            continue;
        }
        // One colour per fault rate; the lesioned design dashed.
        let rate_index = config.fault_rates.iter().position(|r| *r == c.fault_rate).unwrap_or(0);
        let rs = trials_of(all, ci, runs);
        let mut times: Vec<f64> = rs.iter().filter(|r| r.success).map(|r| r.time).collect();
        times.sort_by(f64::total_cmp);
        let n = rs.len() as f64;
        let mut points = vec![Point::at(0.0, 0.0)];
        for (k, t) in times.iter().enumerate() {
            points.push(Point::at(*t, k as f64 / n));
            points.push(Point::at(*t, (k + 1) as f64 / n));
        }
        let end = c.world.time_limit;
        points.push(Point::at(end, times.len() as f64 / n));
        series.push(Series {
            name: format!("{}, rate {}", c.design.name(), rate_text(c.fault_rate)),
            points,
            style: if c.design == Design::Runtime { Style::Plain } else { Style::PlainDashed },
            colour: Some(rate_index),
        });
    }
    Chart {
        name: format!("completion-{}", choice.name),
        title: format!("{}: share of runs complete by each time", choice.name),
        subtitle: None,
        x_label: "simulated time (s)".into(),
        y_label: "share of runs with every task done".into(),
        x_log2: false,
        y_range: Some((0.0, 1.05)),
        series,
    }
}

fn notes(config: &Config) -> Vec<String> {
    vec![format!(
        "{} trials per condition; seed {}; fault rates {} per robot per second; scenarios {}. Each scenario's \"leader lost\" condition (SCENARIO-leader-lost) kills its leader mid-run ({}; no random faults): the runtime design's first live successor takes over, the lesioned baseline has no failover. Every bidder starts at a random point of the map where its vehicle may be (off land for boats, submarines and aircraft); the leader and the survey boat keep their places. Success rates carry 95% Wilson score intervals; the other figures a mean ± the 95% half-width by Student's t (n - 1 degrees of freedom). Trial t of a scenario has the same seed under every fault rate and design (common random numbers).",
        config.runs,
        config.seed,
        config.fault_rates.iter().map(|r| rate_text(*r)).collect::<Vec<_>>().join(", "),
        config.scenarios.join(", "),
        SCENARIOS
            .iter()
            .filter(|s| config.scenarios.iter().any(|n| n == s.name))
            .map(|s| format!("{} at {} s", s.name, s.leader_lost_at))
            .collect::<Vec<_>>()
            .join(", ")
    )]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_keeps_boats_off_the_land_boxes() {
        let mut s = crate::examples::scenario("scenarios/sea-mines.toml").unwrap();
        for seed in 0..200 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            place_at_random(&mut s, &mut rng).unwrap();
            for r in &s.team.robots {
                let p = Vec2::from_point(r.position);
                assert!(s.map.contains(p) && !s.map.is_land(p), "{} at {:?}", r.id, r.position);
            }
            s.check().unwrap();
        }
    }

    #[test]
    fn a_ground_robot_on_a_map_without_land_says_it_finds_no_room() {
        let mut s = crate::examples::scenario(SCENARIOS[0].file).unwrap();
        s.map.land.clear();
        let bidder = s
            .team
            .robots
            .iter_mut()
            .find(|r| {
                s.mission
                    .robot(&r.id)
                    .is_some_and(|m| m.fsa.states.iter().any(|st| st.behavior == "CNP_BidOnTask"))
            })
            .unwrap();
        bidder.vehicle = VehicleType::Ugv;
        let id = bidder.id.clone();
        let e = place_at_random(&mut s, &mut ChaCha8Rng::seed_from_u64(1)).unwrap_err();
        assert_eq!(e.ground, Ground::Land);
        assert_eq!(
            e.to_string(),
            format!(
                "robot \"{id}\" (a UGV) finds no point on land on the {} x {} map \"{}\" in 100000 draws",
                s.map.width, s.map.height, s.map.name
            )
        );
    }

    #[test]
    fn a_scenario_run_alone_gives_the_runs_it_gives_with_the_others() {
        let alone = Config { scenarios: vec!["track".into()], runs: 2, fault_rates: vec![0.0], seed: 3 };
        let all = Config { scenarios: vec!["intercept".into(), "track".into()], ..alone.clone() };
        let (a, _) = run(&alone, &|| {}).unwrap();
        let (b, _) = run(&all, &|| {}).unwrap();
        // Four conditions a scenario (one fault rate and the leader lost, two designs each).
        assert_eq!(a[..], b[8..]);
    }

    #[test]
    fn an_unknown_scenario_names_the_known_ones() {
        let e = scenario_choice("mines").unwrap_err().to_string();
        assert_eq!(e, "expected a scenario nmc, intercept, track or all, found \"mines\"");
    }

    #[test]
    fn a_bad_fault_rate_is_refused_with_the_range() {
        let c = Config { fault_rates: vec![1.5], ..Config::default() };
        let e = conditions(&c).unwrap_err().to_string();
        assert_eq!(e, "--fault-rate: expected a rate from 0 to 1 per robot per second, found 1.5");
    }

    #[test]
    fn the_designs_share_their_seeds_and_only_the_runtime_design_reallocates() {
        let c = Config { scenarios: vec!["intercept".into()], runs: 6, fault_rates: vec![0.01], seed: 5 };
        let (runs, _) = run(&c, &|| {}).unwrap();
        assert_eq!(runs.len(), 24, "the fault rate and the leader lost, two designs each");
        for t in 0..6 {
            let (a, b) = (&runs[t], &runs[6 + t]);
            assert_eq!((a.design, b.design, a.trial, a.seed), (Design::Runtime, Design::Lesioned, t, b.seed));
            assert_eq!(b.reallocations, 0, "the lesioned baseline never reallocates");
            let lost = &runs[12 + t];
            assert_eq!((lost.scenario, lost.seed), ("intercept-leader-lost", a.seed), "the same trials");
        }
        assert!(
            runs[..6].iter().any(|r| r.reallocations > 0),
            "at this fault rate some runtime run reallocates"
        );
    }

    #[test]
    fn with_the_nmc_leader_lost_the_runtime_design_fails_over_and_the_baseline_does_not() {
        let c = Config { scenarios: vec!["nmc".into()], runs: 3, fault_rates: vec![0.0], seed: 1 };
        let (runs, _) = run(&c, &|| {}).unwrap();
        let lost: Vec<&Run> = runs.iter().filter(|r| r.scenario == "nmc-leader-lost").collect();
        assert_eq!(lost.len(), 6);
        assert!(lost.iter().all(|r| r.robots_lost >= 1), "the leader is killed in every run");
        let wins = |d: Design| lost.iter().filter(|r| r.design == d && r.success).count();
        assert!(
            wins(Design::Runtime) > wins(Design::Lesioned),
            "runtime {} lesioned {}",
            wins(Design::Runtime),
            wins(Design::Lesioned)
        );
    }
}
