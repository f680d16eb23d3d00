//! The pre-mission planning benchmark: issue 5's performance figure. A request of 500 tasks,
//! a team of 1,000 robots and a case library of 100,000 cases; the wall time of `armada plan`,
//! phase by phase as the CLI goes through them, and the real binary end to end.
//!
//! Run: `cargo build --release -p armada && cargo bench -p armada-planner --bench plan`.
//! Options (after `--`): `--tasks N --robots N --cases N` (sizes), `--runs N` (best of N,
//! default 5), `--dir DIR` (keep the generated files there and reuse them on the next run),
//! `--armada PATH` (the binary to time; default `armada` beside the bench's target directory).
//!
//! Everything generated is deterministic (a fixed seed): the request's tasks are the
//! vocabulary's task types with ENVIRONMENT, stealth, sensor and time-window constraints on an
//! 800 x 800 map; the team mixes UAVs, USVs, UUVs and UGVs with their sensors; the library is
//! the built-in cases plus variants of them (the built-in task and runtime cases as templates,
//! with varied indexes, weights and ratings: every one valid and adaptable). It prints
//! figures and checks only that the phases give the plan `plan_premission` gives, that every
//! run gives the same plan, and that the binary writes that plan.

#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)] // a benchmark prints its figures

use armada_cbr::case::{Case, CaseKind, IndexValue, Rating};
use armada_cbr::store::sqlite::SqliteStore;
use armada_cbr::{CaseStore, Timestamp};
use armada_mission::document::{self, Document};
use armada_mission::plan::{Plan, PlanStatus};
use armada_mission::request::validate_request;
use armada_mission::team::Team;
use armada_mission::validate::has_errors;
use armada_mission::vocabulary::vocabulary;
use armada_planner::{Options, plan_premission, premission, render};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Bumped whenever the generators change, so `--dir` regenerates stale files.
const GENERATOR_VERSION: u32 = 3;

/// The goal of issue 5, for the whole of `armada plan`.
const GOAL: Duration = Duration::from_secs(1);

/// The map's side, in map units.
const MAP: f64 = 800.0;

/// SplitMix64: a small deterministic generator, so every run benchmarks the same inputs.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len() as u64) as usize]
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.below(100) < percent
    }

    /// A coordinate on the map, to 0.01.
    fn coord(&mut self) -> f64 {
        self.below((MAP * 100.0) as u64) as f64 / 100.0
    }
}

const ENVIRONMENTS: &[&str] = &["AIR", "SURFACE", "UNDERWATER", "GROUND"];
const CASE_SENSORS: &[&str] = &["EO_IR", "EO_ESM", "SAR", "MAD", "SONAR", "RADAR", "CAMERA"];

/// The sensors a task in an environment may ask for beyond its type's own: ones the vehicles
/// that work there commonly carry.
fn common_sensors(env: &str) -> &'static [&'static str] {
    match env {
        "AIR" => &["EO_IR", "CAMERA", "RADAR"],
        "SURFACE" => &["RADAR", "CAMERA"],
        "UNDERWATER" => &["SONAR", "CAMERA"],
        _ => &["CAMERA"],
    }
}

/// What the built-in library says of each task type: for each environment its cases are made
/// for (every environment, for a case of any), the sensors those cases require.
type TaskKnowledge = BTreeMap<&'static str, BTreeSet<String>>;

fn task_knowledge(builtin: &[Case]) -> BTreeMap<String, TaskKnowledge> {
    let mut out: BTreeMap<String, TaskKnowledge> =
        vocabulary().task.iter().map(|t| (t.name.clone(), TaskKnowledge::new())).collect();
    for c in builtin.iter().filter(|c| c.kind == CaseKind::Task) {
        let Some(task) = c.index.get("Task").and_then(IndexValue::as_symbol) else { continue };
        let Some(k) = out.get_mut(task) else { continue };
        let envs: Vec<&'static str> = match c.index.get("ENVIRONMENT") {
            Some(IndexValue::Symbol(env)) => {
                ENVIRONMENTS.iter().copied().filter(|e| *e == env.as_str()).collect()
            }
            _ => ENVIRONMENTS.to_vec(),
        };
        let sensors: BTreeSet<String> = c
            .index
            .iter()
            .filter(|(name, v)| CASE_SENSORS.contains(&name.as_str()) && v.as_symbol() == Some("True"))
            .map(|(name, _)| name.clone())
            .collect();
        for e in envs {
            k.entry(e).or_default().extend(sensors.iter().cloned());
        }
    }
    for k in out.values_mut() {
        if k.is_empty() {
            for e in ENVIRONMENTS {
                k.insert(e, BTreeSet::new());
            }
        }
    }
    out
}

/// The request, in armada's TOML form: `tasks` tasks of the vocabulary's types on the map,
/// each with its features and hard constraints.
fn request_text(rng: &mut Rng, tasks: usize, knowledge: &BTreeMap<String, TaskKnowledge>) -> String {
    let types: Vec<&String> = knowledge.keys().collect();
    let mut out = String::new();
    out.push_str("# Generated by crates/armada-planner/benches/plan.rs: the benchmark's request.\n");
    out.push_str("kind = \"request\"\nversion = 1\noverlay = \"shore_ovl\"\ncnp = \"premission\"\n\n");
    out.push_str("[globals]\nNumberOfRobots = 100\nMaxVelocity = 5\nAggressiveness = 0.5\n");
    for id in 1..=tasks {
        let name = *rng.pick(&types);
        let k = &knowledge[name];
        // Mostly an environment the library's cases are made for; now and then another, so
        // some cases match only in part.
        let made_for: Vec<&str> = k.keys().copied().collect();
        let env = if rng.chance(10) { *rng.pick(ENVIRONMENTS) } else { *rng.pick(&made_for) };
        let stealthy = rng.chance(if env == "UNDERWATER" { 40 } else { 12 });
        let stealth = if stealthy { "STEALTHY" } else { "NOT_STEALTHY" };
        let mut sensors: BTreeSet<&str> = k.get(env).into_iter().flatten().map(String::as_str).collect();
        if rng.chance(30) {
            sensors.insert(*rng.pick(common_sensors(env)));
        }
        let mut features = format!("ENVIRONMENT = \"{env}\", MISSION_STEALTHINESS = \"{stealth}\"");
        if rng.chance(20) {
            let t = if rng.chance(50) { "RECON" } else { "SHORE_PROTECTION" };
            let _ = write!(features, ", MISSION_TYPE = \"{t}\"");
        }
        let mut constraints = format!("ENVIRONMENT = \"{env}\"");
        if stealthy || rng.chance(50) {
            let _ = write!(constraints, ", MISSION_STEALTHINESS = \"{stealth}\"");
        }
        for s in &sensors {
            let _ = write!(constraints, ", {s} = true");
        }
        if rng.chance(10) {
            let from = rng.below(30) * 60;
            let _ = write!(constraints, ", MISSION_OCCURANCE_TIME = [\"{from}-{}\"]", from + 3600);
        }
        let _ = write!(
            out,
            "\n[[task]]\nid = {id}\nname = \"{name}\"\nlocation = [{:.2}, {:.2}]\nfeatures = {{ {features} }}\nconstraints = {{ {constraints} }}\n",
            rng.coord(),
            rng.coord()
        );
    }
    out
}

/// The team file: `robots` robots, UAVs, USVs, UUVs and UGVs in proportion 30:30:25:15, each
/// with the sensors its kind of vehicle carries, some stealthy, all over the map.
fn team_text(rng: &mut Rng, robots: usize) -> String {
    let mut out =
        String::from("# Generated by crates/armada-planner/benches/plan.rs: the benchmark's team.\n");
    for i in 0..robots {
        let (vehicle, speed, stealth, sensors): (&str, u64, u64, &[(&str, u64)]) = match rng.below(100) {
            0..30 => (
                "UAV",
                12 + rng.below(9),
                25,
                &[("EO_IR", 60), ("SAR", 30), ("EO_ESM", 30), ("RADAR", 40), ("CAMERA", 60), ("MAD", 20)],
            ),
            30..60 => (
                "USV",
                8 + rng.below(13),
                10,
                &[("RADAR", 80), ("CAMERA", 60), ("SONAR", 40), ("EO_IR", 30), ("AIS", 50)],
            ),
            60..85 => ("UUV", 2, 70, &[("SONAR", 90), ("CAMERA", 40), ("MAD", 30)]),
            _ => ("UGV", 5 + rng.below(6), 20, &[("CAMERA", 80), ("LIDAR", 60), ("EO_IR", 30)]),
        };
        let carried: Vec<String> =
            sensors.iter().filter(|(_, p)| rng.chance(*p)).map(|(s, _)| format!("\"{s}\"")).collect();
        let _ = write!(
            out,
            "\n[[robot]]\nid = \"{}{i:04}\"\nvehicle = \"{vehicle}\"\nposition = [{:.2}, {:.2}]\nmax_speed = {speed}.0\nsensors = [{}]\nstealthy = {}\nfuel = {:.2}\n",
            vehicle.to_ascii_lowercase(),
            rng.coord(),
            rng.coord(),
            carried.join(", "),
            rng.chance(stealth),
            0.5 + rng.below(51) as f64 / 100.0,
        );
    }
    out
}

fn sym(s: &str) -> IndexValue {
    IndexValue::symbol(s)
}

/// A variant of a built-in case: the same mission and slots (so it adapts as its template
/// does), under its own id, with a varied index, weights and rating.
fn variant(rng: &mut Rng, template: &Case, i: usize) -> Case {
    let mut c = template.clone();
    c.id = format!("{}-v{i:06}", template.id);
    c.name = format!("{} (variant {i})", template.name);
    c.author = "bench".into();
    let natural = template.index.get("ENVIRONMENT").cloned();
    if c.kind == CaseKind::Task {
        let env = match rng.below(100) {
            0..15 => IndexValue::Any,
            15..55 => natural.unwrap_or(IndexValue::Any),
            _ => sym(rng.pick::<&str>(ENVIRONMENTS)),
        };
        c.index.insert("ENVIRONMENT".into(), env);
        let stealth = match rng.below(100) {
            0..30 => IndexValue::Any,
            30..75 => sym("NOT_STEALTHY"),
            _ => sym("STEALTHY"),
        };
        c.index.insert("MISSION_STEALTHINESS".into(), stealth);
        if rng.chance(10) {
            let t = if rng.chance(50) { "RECON" } else { "SHORE_PROTECTION" };
            c.index.insert("MISSION_TYPE".into(), sym(t));
        }
    }
    for s in CASE_SENSORS {
        // A sensor the template requires stays required: its mission uses it.
        let required = template.index.get(*s).and_then(IndexValue::as_symbol) == Some("True");
        if !required && rng.chance(25) {
            c.index.insert(s.to_string(), sym(if rng.chance(50) { "True" } else { "False" }));
        }
    }
    if rng.chance(3) {
        c.weights.insert("ENVIRONMENT".into(), rng.below(101) as f64 / 100.0);
    }
    c.rating = Rating { good: rng.below(6) as u32, bad: rng.below(4) as u32 };
    c
}

/// Generates the three input files in `dir` (the library as an SQLite store seeded with the
/// built-in cases, then `cases` variants in one transaction).
fn generate(dir: &Path, sizes: Sizes) -> Duration {
    let t = Instant::now();
    let builtin = armada_cbr::builtin::cases(Timestamp(0)).unwrap();
    let knowledge = task_knowledge(&builtin);
    let mut rng = Rng(0x0A2_3ADA_5001);
    std::fs::write(dir.join("request.toml"), request_text(&mut rng, sizes.tasks, &knowledge)).unwrap();
    std::fs::write(dir.join("team.toml"), team_text(&mut rng, sizes.robots)).unwrap();
    let db = dir.join("cases.db");
    let _ = std::fs::remove_file(&db);
    let _ = std::fs::remove_file(dir.join("cases.db-wal"));
    let _ = std::fs::remove_file(dir.join("cases.db-shm"));
    let mut store = SqliteStore::open_with(&db, Timestamp(0), true).unwrap();
    // Mostly task cases, as a library is; a few runtime ones.
    let (tasks, runtime): (Vec<&Case>, Vec<&Case>) = builtin.iter().partition(|c| c.kind == CaseKind::Task);
    let cases: Vec<Case> = (0..sizes.cases)
        .map(|i| {
            let template = if rng.chance(2) { *rng.pick(&runtime) } else { *rng.pick(&tasks) };
            let c = variant(&mut rng, template, i);
            assert!(c.validate().is_empty(), "generated case {} is not clean: {:?}", c.id, c.validate());
            c
        })
        .collect();
    store.insert_all(cases).unwrap();
    drop(store);
    std::fs::write(dir.join("stamp"), sizes.stamp()).unwrap();
    t.elapsed()
}

#[derive(Debug, Clone, Copy)]
struct Sizes {
    tasks: usize,
    robots: usize,
    cases: usize,
}

impl Sizes {
    fn stamp(&self) -> String {
        format!(
            "generator {GENERATOR_VERSION}: {} tasks, {} robots, {} cases\n",
            self.tasks, self.robots, self.cases
        )
    }
}

/// One run's time in each phase, in the CLI's order.
#[derive(Debug, Clone, Default)]
struct Phases {
    parse: Duration,
    open: Duration,
    allocate: Duration,
    tree: Duration,
    retrieve: Duration,
    assemble: Duration,
    write: Duration,
    render: Duration,
}

impl Phases {
    const NAMES: [&'static str; 8] = [
        "parse (request and team text to values)",
        "open the store (load the index)",
        "allocate (validate, Contract Net)",
        "retrieve: build the decision tree",
        "retrieve: a query and a case read per task",
        "adapt and assemble",
        "write (plan to JSON, file written)",
        "render (the text printed)",
    ];

    fn values(&self) -> [Duration; 8] {
        [
            self.parse,
            self.open,
            self.allocate,
            self.tree,
            self.retrieve,
            self.assemble,
            self.write,
            self.render,
        ]
    }

    fn total(&self) -> Duration {
        self.values().iter().sum()
    }
}

/// Writes a file as the CLI does: a temporary file, synced, renamed over the target.
fn write_atomically(path: &Path, text: &str) {
    let tmp = path.with_extension("json.tmp");
    let mut f = std::fs::File::create(&tmp).unwrap();
    f.write_all(text.as_bytes()).unwrap();
    f.sync_all().unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

/// One in-process run of what `armada plan REQUEST --team TEAM --db DB -o OUT` does.
fn run_phases(dir: &Path, out: &Path) -> (Phases, Plan) {
    let mut p = Phases::default();
    let t = Instant::now();
    let request_path = dir.join("request.toml");
    let text = std::fs::read_to_string(&request_path).unwrap();
    let format = document::detect_format(&request_path.to_string_lossy(), &text);
    let Document::Request(request) = document::parse(format, "request", &text).unwrap() else {
        panic!("the generated request is not read as a request")
    };
    let team = Team::from_toml(&std::fs::read_to_string(dir.join("team.toml")).unwrap()).unwrap();
    p.parse = t.elapsed();

    let t = Instant::now();
    let store = SqliteStore::open(dir.join("cases.db")).unwrap();
    p.open = t.elapsed();

    let options = Options::default();
    let t = Instant::now();
    assert!(!has_errors(&validate_request(&request)));
    let allocation = premission::allocate(&request, &team, &options).unwrap();
    p.allocate = t.elapsed();

    // The CLI builds the tree on the first query; timed apart here to show its share.
    let t = Instant::now();
    store.index().build();
    p.tree = t.elapsed();
    let t = Instant::now();
    let retrieved = premission::retrieve(&request, &allocation, &store).unwrap();
    p.retrieve = t.elapsed();

    let t = Instant::now();
    let plan = premission::assemble(&request, &team, &options, &allocation, retrieved).unwrap();
    p.assemble = t.elapsed();

    let t = Instant::now();
    let json = plan.to_json() + "\n";
    write_atomically(out, &json);
    p.write = t.elapsed();

    let t = Instant::now();
    let text = render::plan_text(&plan);
    std::hint::black_box(text);
    p.render = t.elapsed();

    // What the process frees on exit is part of the binary's time, not of a phase.
    drop(store);
    (p, plan)
}

fn arg<T: std::str::FromStr>(name: &str) -> Option<T> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok())
}

fn ms(d: Duration) -> String {
    format!("{:.1} ms", d.as_secs_f64() * 1e3)
}

/// The `armada` binary of the target directory this bench was built in.
fn default_binary() -> PathBuf {
    // The bench runs as TARGET/release/deps/plan-HASH.
    let exe = std::env::current_exe().unwrap();
    let release = exe.parent().and_then(Path::parent).map(Path::to_path_buf).unwrap_or_default();
    release.join(format!("armada{}", std::env::consts::EXE_SUFFIX))
}

fn main() {
    let sizes = Sizes {
        tasks: arg("--tasks").unwrap_or(500),
        robots: arg("--robots").unwrap_or(1000),
        cases: arg("--cases").unwrap_or(100_000),
    };
    let runs: usize = arg("--runs").unwrap_or(5).max(1);
    let keep: Option<PathBuf> = arg("--dir");
    let dir = keep
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("armada-plan-bench-{}", std::process::id())));
    std::fs::create_dir_all(&dir).unwrap();
    println!(
        "armada plan benchmark: {} tasks, {} robots, {} generated cases (+ the built-in library); best of {runs} runs",
        sizes.tasks, sizes.robots, sizes.cases
    );
    prepare(&dir, sizes);
    let reference = reference_plan(&dir);
    let reference_json = reference.to_json() + "\n";
    let best_total = in_process(&dir, runs, &reference, &reference_json);
    // The binary, end to end: the figure issue 5 asks for.
    let binary: PathBuf = arg("--armada").unwrap_or_else(default_binary);
    println!();
    if binary.exists() {
        through_the_binary(&dir, &binary, runs, &reference_json);
    } else {
        println!(
            "no binary at {}: build it (cargo build --release -p armada) or pass --armada PATH",
            binary.display()
        );
        println!(
            "goal: under {} in all: in process {} ({:.2}x the goal)",
            ms(GOAL),
            if best_total < GOAL { "met" } else { "NOT met" },
            best_total.as_secs_f64() / GOAL.as_secs_f64()
        );
    }
    if keep.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The generated request, team and store, made again unless `dir` holds those of `sizes`.
fn prepare(dir: &Path, sizes: Sizes) {
    let fresh = std::fs::read_to_string(dir.join("stamp")).ok() != Some(sizes.stamp());
    if fresh {
        let took = generate(dir, sizes);
        println!("generated the request, the team and the store in {} ({})", ms(took), dir.display());
    } else {
        println!("reusing the generated files in {}", dir.display());
    }
    let size = std::fs::metadata(dir.join("cases.db")).map(|m| m.len()).unwrap_or(0);
    println!("store: {:.0} MB", size as f64 / 1e6);
}

/// The whole pipeline once, for the plan every timed run must give again.
fn reference_plan(dir: &Path) -> Plan {
    let text = std::fs::read_to_string(dir.join("request.toml")).unwrap();
    let Document::Request(request) = document::parse(document::Format::Toml, "request", &text).unwrap()
    else {
        panic!("the generated request is not read as a request")
    };
    let team = Team::from_toml(&std::fs::read_to_string(dir.join("team.toml")).unwrap()).unwrap();
    let store = SqliteStore::open(dir.join("cases.db")).unwrap();
    let reference = plan_premission(&request, &team, &store, &Options::default()).unwrap();
    let partial = reference.warnings.iter().filter(|w| w.contains("matches only in part")).count();
    println!(
        "plan: {} tasks allocated, {} failed, {} robots idle, {partial} cases matched only in part ({})",
        reference.assignments.len(),
        reference.failures.len(),
        reference.provenance.values().filter(|p| p.role == "idle").count(),
        match reference.status {
            PlanStatus::Ok => "every task has a robot",
            PlanStatus::Failed => "not every task has a robot",
        }
    );
    reference
}

/// The phases in process, `runs` times, each run's plan checked against the reference; prints
/// the best of each phase and returns the best whole run.
fn in_process(dir: &Path, runs: usize, reference: &Plan, reference_json: &str) -> Duration {
    let out = dir.join("plan.json");
    let mut all: Vec<Phases> = Vec::new();
    for _ in 0..runs {
        let (p, plan) = run_phases(dir, &out);
        assert_eq!(plan, *reference, "the phases gave another plan than plan_premission");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), reference_json);
        all.push(p);
    }
    let best = |f: fn(&Phases) -> Duration| all.iter().map(f).min().unwrap_or_default();
    let best_total = all.iter().map(Phases::total).min().unwrap_or_default();
    println!();
    println!("in process, best of {runs} runs per phase:");
    let best_phases = Phases {
        parse: best(|p| p.parse),
        open: best(|p| p.open),
        allocate: best(|p| p.allocate),
        tree: best(|p| p.tree),
        retrieve: best(|p| p.retrieve),
        assemble: best(|p| p.assemble),
        write: best(|p| p.write),
        render: best(|p| p.render),
    };
    for (name, d) in Phases::NAMES.iter().zip(best_phases.values()) {
        println!(
            "  {name:<42} {:>10}  {:>5.1}%",
            ms(d),
            100.0 * d.as_secs_f64() / best_phases.total().as_secs_f64()
        );
    }
    println!("  {:<42} {:>10}", "sum of the best phases", ms(best_phases.total()));
    println!("  {:<42} {:>10}", "best whole run", ms(best_total));
    best_total
}

/// `armada plan` end to end, `runs` times, against the goal; the plan it writes must be the
/// reference.
fn through_the_binary(dir: &Path, binary: &Path, runs: usize, reference_json: &str) {
    let bin_out = dir.join("plan-bin.json");
    let mut times = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let status = Command::new(binary)
            .arg("plan")
            .arg(dir.join("request.toml"))
            .arg("--team")
            .arg(dir.join("team.toml"))
            .arg("--db")
            .arg(dir.join("cases.db"))
            .arg("-o")
            .arg(&bin_out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap();
        times.push(t.elapsed());
        assert!(status.code() == Some(0) || status.code() == Some(3), "armada plan failed: {status}");
    }
    assert_eq!(std::fs::read_to_string(&bin_out).unwrap(), reference_json, "the binary wrote another plan");
    let best_bin = times.iter().min().copied().unwrap_or_default();
    println!(
        "{} plan request.toml --team team.toml --db cases.db -o plan.json > /dev/null",
        binary.display()
    );
    println!(
        "  wall time, best of {runs}: {}  (worst {}); the plan it wrote is the one above",
        ms(best_bin),
        ms(times.iter().max().copied().unwrap_or_default())
    );
    println!(
        "goal: under {} in all: {} ({:.2}x the goal)",
        ms(GOAL),
        if best_bin < GOAL { "met" } else { "NOT met" },
        best_bin.as_secs_f64() / GOAL.as_secs_f64()
    );
}
