//! `goms`: the paper's usability analysis (section V) as a keystroke-level model (KLM, the
//! simplest member of the GOMS family; John and Kieras 1996): the time a skilled operator
//! needs to build a mission by hand as FSAs in an editor (MissionLab's CfgEdit: every state,
//! trigger and parameter of every robot, and the task-to-robot mapping in their head) against
//! the CBR Wizard (place each task on the map, set its constraints, choose the robots, let the
//! planner allocate and retrieve, review), as robots and tasks grow.
//!
//! Operator times, after Card, Moran and Newell, "The Keystroke-Level Model for User
//! Performance Time with Interactive Systems", *CACM* 23(7), 1980, pp. 396-410 (and *The
//! Psychology of Human-Computer Interaction*, 1983):
//!
//! | operator | what | seconds |
//! |---|---|---|
//! | K | a keystroke (an average non-secretarial typist, 40 wpm) | 0.28 |
//! | P | pointing with the mouse at a target on the screen | 1.10 |
//! | B | pressing or releasing a mouse button (a click is BB) | 0.10 |
//! | H | homing the hands between keyboard and mouse | 0.40 |
//! | M | mental preparation | 1.35 |
//!
//! System response time (R) is not counted: the planner answers in milliseconds
//! (`allocation-quality`). Every step is written as a KLM string (`M P BB`) in
//! [`EDITOR_STEPS`] and [`WIZARD_STEPS`]; a reader can check each count against the strings.
//!
//! The missions are real: task i of a mission (from 0) is done with the i-th task case of the
//! built-in library (sorted by id, cycling; 34 cases of 3 to 10 states, 2 to 10 transitions
//! and 2 to 25 parameters), its FSA built by hand in the editor exactly as the case has it,
//! and set up in the wizard with the 2 constraints of the paper's Fig. 8 (ENVIRONMENT,
//! MISSION_STEALTHINESS). The pre-mission design gives a robot at most one task, so a mission
//! has at least as many robots as tasks; robots without a task need nothing in the editor, and
//! one check-box each in the wizard.

use crate::plot::{Chart, Point, Series, Style};
use crate::report::{Report, Table};
use armada_mission::catalogue::{ParamType, catalogue};
use armada_mission::value::{Value, fmt_number};
use armada_mission::{Fsa, Params, RobotMission};
use serde::Serialize;

/// The operator times in seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Times {
    /// K: one keystroke.
    pub k: f64,
    /// P: pointing the mouse at a target on the screen.
    pub p: f64,
    /// B: pressing or releasing a mouse button (a click is two).
    pub b: f64,
    /// H: moving the hands between keyboard and mouse.
    pub h: f64,
    /// M: preparing mentally for the next step.
    pub m: f64,
}

/// Card, Moran and Newell's values (see the module's table).
pub const CMN: Times = Times { k: 0.28, p: 1.10, b: 0.10, h: 0.40, m: 1.35 };

/// Counts of each operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Ops {
    /// How many K (keystrokes).
    pub k: u64,
    /// How many P (pointings).
    pub p: u64,
    /// How many B (button presses and releases, each one).
    pub b: u64,
    /// How many H (homings between keyboard and mouse).
    pub h: u64,
    /// How many M (mental preparations).
    pub m: u64,
}

impl Ops {
    /// The operators of a KLM string such as `M P BB H KKK K H`: each letter K, P, B, H or M
    /// is one operator; spaces and anything in brackets (`[K per character]`, a count the
    /// caller adds) are skipped.
    pub fn of(klm: &str) -> Ops {
        let mut o = Ops::default();
        let mut depth = 0usize;
        for c in klm.chars() {
            match c {
                '[' => depth += 1,
                ']' => depth = depth.saturating_sub(1),
                _ if depth > 0 => {}
                'K' => o.k += 1,
                'P' => o.p += 1,
                'B' => o.b += 1,
                'H' => o.h += 1,
                'M' => o.m += 1,
                _ => {}
            }
        }
        o
    }

    /// `n` keystrokes.
    pub fn keys(n: u64) -> Ops {
        Ops { k: n, ..Ops::default() }
    }

    /// These operators `n` times over.
    pub fn times(self, n: u64) -> Ops {
        Ops { k: self.k * n, p: self.p * n, b: self.b * n, h: self.h * n, m: self.m * n }
    }

    /// The time they take at these operator times, in seconds.
    pub fn seconds(&self, t: &Times) -> f64 {
        self.k as f64 * t.k
            + self.p as f64 * t.p
            + self.b as f64 * t.b
            + self.h as f64 * t.h
            + self.m as f64 * t.m
    }

    /// The operators as `K 12, P 3, B 8, H 2, M 4`.
    pub fn describe(&self) -> String {
        format!("K {}, P {}, B {}, H {}, M {}", self.k, self.p, self.b, self.h, self.m)
    }
}

impl std::ops::Add for Ops {
    type Output = Ops;
    fn add(self, o: Ops) -> Ops {
        Ops { k: self.k + o.k, p: self.p + o.p, b: self.b + o.b, h: self.h + o.h, m: self.m + o.m }
    }
}

impl std::ops::AddAssign for Ops {
    fn add_assign(&mut self, o: Ops) {
        *self = *self + o;
    }
}

/// A step of a method: its name, its KLM string (a typed value adds its keystrokes to the
/// string's, as its note says) and when it is done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepSpec {
    /// What the operator does, as the tables name it and [`Breakdown`] counts it.
    pub name: &'static str,
    /// Its KLM string: one operator a letter; what a bracket says the caller adds.
    pub klm: &'static str,
    /// When and how often it is done, for a reader checking the counts.
    pub when: &'static str,
}

/// The editor's steps (MissionLab's CfgEdit, by hand).
pub const EDITOR_STEPS: [StepSpec; 17] = [
    StepSpec { name: "start a new mission", klm: "M P BB", when: "once" },
    StepSpec {
        name: "type a global parameter",
        klm: "M P BBBB H [K per character, K for Return] H",
        when: "per global (2: MaxVelocity 5, Aggressiveness 0.25: 1 and 4 characters)",
    },
    StepSpec {
        name: "add a robot and open its FSA",
        klm: "M P BB P BB P BBBB",
        when: "per robot with a task",
    },
    StepSpec { name: "bind the robot to its vehicle", klm: "P BBBB M P BB", when: "per robot with a task" },
    StepSpec { name: "place a state", klm: "M P BB P BB", when: "per state of the task's case" },
    StepSpec { name: "choose the state's behaviour", klm: "P BBBB M P BB", when: "per state" },
    StepSpec {
        name: "draw a transition",
        klm: "M P BB P BB P BB",
        when: "per transition of the task's case",
    },
    StepSpec { name: "choose the transition's trigger", klm: "P BBBB M P BB", when: "per transition" },
    StepSpec {
        name: "type a number or text",
        klm: "M P BBBB H [K per character, K for Return] H",
        when: "per number or free-text parameter (its characters as the case writes it: 30 is 2, 0.5 is 3, Enemy stop. is 11)",
    },
    StepSpec {
        name: "type a map location",
        klm: "M P BBBB H [K per character of x, K for Tab, K per character of y, K for Return] H",
        when: "per [x, y] (a list of points or polygons: per point)",
    },
    StepSpec { name: "pick from a list", klm: "M P BB P BB", when: "per object-class or choice parameter" },
    StepSpec { name: "tick a box", klm: "M P BB", when: "per true/false parameter" },
    StepSpec {
        name: "close the parameter dialog",
        klm: "P BB",
        when: "per state or transition with parameters, and per robot with actuator settings",
    },
    StepSpec {
        name: "open the robot's actuator settings",
        klm: "P BBBB",
        when: "per robot with actuator settings (its settings are then parameters as above)",
    },
    StepSpec { name: "close the robot's FSA", klm: "P BB", when: "per robot with a task" },
    StepSpec {
        name: "weigh a robot for a task",
        klm: "M",
        when: "per task and robot of the team: the mapping by hand",
    },
    StepSpec {
        name: "save the mission",
        klm: "M P BB H KKKKKKKK K H",
        when: "once (an 8-character name, then Return)",
    },
];

/// The wizard's steps (the CBR Wizard on the map).
pub const WIZARD_STEPS: [StepSpec; 10] = [
    StepSpec { name: "open the wizard on the map", klm: "M P BB", when: "once" },
    StepSpec {
        name: "set a global parameter's slider",
        klm: "M P B P B",
        when: "per global (2: MaxVelocity, Aggressiveness)",
    },
    StepSpec { name: "place a task on the map", klm: "M P BB P BB", when: "per task" },
    StepSpec {
        name: "set a constraint",
        klm: "M P BB P BB",
        when: "per constraint of a task (2: ENVIRONMENT, MISSION_STEALTHINESS; pick the option, mark it hard)",
    },
    StepSpec { name: "close the task's dialog", klm: "P BB", when: "per task" },
    StepSpec { name: "choose the team", klm: "M", when: "once" },
    StepSpec { name: "tick a robot", klm: "P BB", when: "per robot of the team" },
    StepSpec {
        name: "ask for the plan",
        klm: "P BB",
        when: "once (the planner's response time is not counted)",
    },
    StepSpec {
        name: "review an assignment",
        klm: "M P BB",
        when: "per task: read the robot, its bid's explanation and its FSA's summary",
    },
    StepSpec {
        name: "accept and save the mission",
        klm: "M P BB H KKKKKKKK K H",
        when: "once (an 8-character name, then Return)",
    },
];

fn step(steps: &[StepSpec], name: &str) -> Ops {
    steps.iter().find(|s| s.name == name).map_or_else(Ops::default, |s| Ops::of(s.klm))
}

/// One step of a method as done for a mission: how often, and its operators over all of them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepDone {
    /// The step's [`StepSpec::name`].
    pub name: String,
    /// How many times it is done (never 0: a step not done is left out).
    pub times: u64,
    /// The operators of all of them together (a typed value's keystrokes included).
    pub ops: Ops,
}

/// A method's operators, step by step.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Breakdown {
    /// Each step done, in the order first done.
    pub steps: Vec<StepDone>,
}

impl Breakdown {
    fn add(&mut self, name: &str, n: u64, ops: Ops) {
        if n == 0 {
            return;
        }
        match self.steps.iter_mut().find(|s| s.name == name) {
            Some(done) => {
                done.times += n;
                done.ops += ops;
            }
            None => self.steps.push(StepDone { name: name.to_string(), times: n, ops }),
        }
    }

    /// The operators of every step together.
    pub fn total(&self) -> Ops {
        self.steps.iter().fold(Ops::default(), |acc, s| acc + s.ops)
    }

    /// The time, with these operator times.
    pub fn seconds(&self, t: &Times) -> f64 {
        self.total().seconds(t)
    }
}

/// The two global parameters both methods set (the paper's Fig. 8: MaxVelocity 5,
/// Aggressiveness 0.25).
pub const GLOBALS: [(&str, f64); 2] = [("MaxVelocity", 5.0), ("Aggressiveness", 0.25)];

/// The constraints set per task in the wizard (Fig. 8's ENVIRONMENT and MISSION_STEALTHINESS).
pub const CONSTRAINTS_PER_TASK: u64 = 2;

fn typed(b: &mut Breakdown, chars: usize) {
    let base = step(&EDITOR_STEPS, "type a number or text");
    b.add("type a number or text", 1, base + Ops::keys(chars as u64 + 1));
}

fn point_chars(v: &Value) -> Option<(usize, usize)> {
    match v {
        Value::List(xy) if xy.len() == 2 => match (xy[0].as_f64(), xy[1].as_f64()) {
            (Some(x), Some(y)) => Some((fmt_number(x).len(), fmt_number(y).len())),
            _ => None,
        },
        _ => None,
    }
}

fn points(b: &mut Breakdown, v: &Value) {
    if let Some((x, y)) = point_chars(v) {
        let base = step(&EDITOR_STEPS, "type a map location");
        b.add("type a map location", 1, base + Ops::keys((x + 1 + y + 1) as u64));
    } else if let Value::List(items) = v {
        for i in items {
            points(b, i);
        }
    }
}

/// A parameter's steps, from its type in the catalogue (or, for one the catalogue does not
/// have, the value's shape).
fn parameter(b: &mut Breakdown, ty: Option<&ParamType>, value: &Value) {
    match (ty, value) {
        (Some(ParamType::Objects | ParamType::Choice { .. }), _) => {
            b.add("pick from a list", 1, step(&EDITOR_STEPS, "pick from a list"));
        }
        (_, Value::Bool(_)) => b.add("tick a box", 1, step(&EDITOR_STEPS, "tick a box")),
        (_, Value::Int(i)) => typed(b, i.to_string().len()),
        (_, Value::Float(x)) => typed(b, fmt_number(*x).len()),
        (_, Value::Text(s)) => typed(b, s.chars().count()),
        (_, Value::List(_)) => points(b, value),
    }
}

fn parameters(b: &mut Breakdown, params: &Params, spec: &dyn Fn(&str) -> Option<ParamType>) {
    for (name, value) in params {
        parameter(b, spec(name).as_ref(), value);
    }
    if !params.is_empty() {
        b.add("close the parameter dialog", 1, step(&EDITOR_STEPS, "close the parameter dialog"));
    }
}

fn fsa(b: &mut Breakdown, f: &Fsa) {
    let cat = catalogue();
    for s in &f.states {
        b.add("place a state", 1, step(&EDITOR_STEPS, "place a state"));
        b.add("choose the state's behaviour", 1, step(&EDITOR_STEPS, "choose the state's behaviour"));
        let prim = cat.behavior(&s.behavior);
        parameters(b, &s.params, &|p| prim.and_then(|x| x.param(p)).map(|x| x.ty.clone()));
    }
    for t in &f.transitions {
        b.add("draw a transition", 1, step(&EDITOR_STEPS, "draw a transition"));
        b.add("choose the transition's trigger", 1, step(&EDITOR_STEPS, "choose the transition's trigger"));
        let prim = cat.trigger(&t.trigger);
        parameters(b, &t.params, &|p| prim.and_then(|x| x.param(p)).map(|x| x.ty.clone()));
    }
}

/// The editor's operators for a mission whose tasks are done by these robots' FSAs (one robot
/// each, as the task's case has it), in a team of `team` robots.
pub fn editor(task_robots: &[&RobotMission], team: usize) -> Breakdown {
    let mut b = Breakdown::default();
    let s = |n: &str| step(&EDITOR_STEPS, n);
    b.add("start a new mission", 1, s("start a new mission"));
    for (_, v) in GLOBALS {
        typed_global(&mut b, v);
    }
    let cat = catalogue();
    for r in task_robots {
        b.add("add a robot and open its FSA", 1, s("add a robot and open its FSA"));
        b.add("bind the robot to its vehicle", 1, s("bind the robot to its vehicle"));
        if !r.actuator.is_empty() {
            b.add("open the robot's actuator settings", 1, s("open the robot's actuator settings"));
            parameters(&mut b, &r.actuator, &|p| cat.actuator_setting(p).map(|x| x.ty.clone()));
        }
        fsa(&mut b, &r.fsa);
        b.add("close the robot's FSA", 1, s("close the robot's FSA"));
    }
    let pairs = (task_robots.len() * team) as u64;
    b.add("weigh a robot for a task", pairs, s("weigh a robot for a task").times(pairs));
    b.add("save the mission", 1, s("save the mission"));
    b
}

fn typed_global(b: &mut Breakdown, v: f64) {
    let chars = fmt_number(v).len() as u64;
    b.add(
        "type a global parameter",
        1,
        step(&EDITOR_STEPS, "type a global parameter") + Ops::keys(chars + 1),
    );
}

/// The wizard's operators for `tasks` tasks and a team of `team` robots.
pub fn wizard(tasks: u64, team: u64) -> Breakdown {
    let mut b = Breakdown::default();
    let s = |n: &str| step(&WIZARD_STEPS, n);
    b.add("open the wizard on the map", 1, s("open the wizard on the map"));
    let g = GLOBALS.len() as u64;
    b.add("set a global parameter's slider", g, s("set a global parameter's slider").times(g));
    b.add("place a task on the map", tasks, s("place a task on the map").times(tasks));
    let c = tasks * CONSTRAINTS_PER_TASK;
    b.add("set a constraint", c, s("set a constraint").times(c));
    b.add("close the task's dialog", tasks, s("close the task's dialog").times(tasks));
    b.add("choose the team", 1, s("choose the team"));
    b.add("tick a robot", team, s("tick a robot").times(team));
    b.add("ask for the plan", 1, s("ask for the plan"));
    b.add("review an assignment", tasks, s("review an assignment").times(tasks));
    b.add("accept and save the mission", 1, s("accept and save the mission"));
    b
}

/// Why the model has no missions to build.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GomsError {
    /// A built-in case file does not read (the library compiled into armada-cbr is broken).
    #[error("{0}")]
    Library(#[from] armada_cbr::builtin::BuiltinError),
    /// The built-in library has cases but none of them a task case.
    #[error("the built-in case library has no task case")]
    NoTaskCase,
}

/// A built-in task case as the editor builds it: the FSA of its (first) robot.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskCase {
    /// The case's id in the library.
    pub id: String,
    /// Its first robot's mission: the FSA and actuator settings built by hand.
    pub robot: RobotMission,
}

/// The built-in task cases (sorted by id) whose FSAs the editor's missions are built from.
pub fn task_cases() -> Result<Vec<TaskCase>, GomsError> {
    let cases = armada_cbr::builtin::cases(armada_cbr::time::Timestamp(0))?;
    let mut out: Vec<TaskCase> = cases
        .into_iter()
        .filter(|c| c.kind == armada_cbr::case::CaseKind::Task)
        .filter_map(|c| c.mission.robots.first().cloned().map(|robot| TaskCase { id: c.id.clone(), robot }))
        .collect();
    out.sort_by(|a, b| a.id.cmp(&b.id));
    if out.is_empty() {
        return Err(GomsError::NoTaskCase);
    }
    Ok(out)
}

/// One size of mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Tasks in the mission: one robot's FSA each in the editor.
    pub tasks: usize,
    /// Robots in the team, at least one per task.
    pub robots: usize,
    /// States built by hand in the editor: every task case's, summed.
    pub states: usize,
    /// Transitions built by hand in the editor: every task case's, summed.
    pub transitions: usize,
    /// The editor's operators for the whole mission.
    pub editor: Ops,
    /// The wizard's operators for the whole mission.
    pub wizard: Ops,
    /// The editor's time at Card, Moran and Newell's operator times ([`CMN`]), seconds.
    pub editor_s: f64,
    /// The part of `editor_s` spent weighing every robot for every task, seconds.
    pub editor_mapping_s: f64,
    /// The wizard's time at [`CMN`]'s operator times, seconds.
    pub wizard_s: f64,
}

/// One mission size under both methods.
pub fn row(cases: &[TaskCase], tasks: usize, robots: usize) -> Row {
    let used: Vec<&RobotMission> = (0..tasks).map(|i| &cases[i % cases.len()].robot).collect();
    let e = editor(&used, robots);
    let w = wizard(tasks as u64, robots as u64);
    let mapping =
        e.steps.iter().find(|s| s.name == "weigh a robot for a task").map_or(0.0, |s| s.ops.seconds(&CMN));
    Row {
        tasks,
        robots,
        states: used.iter().map(|r| r.fsa.states.len()).sum(),
        transitions: used.iter().map(|r| r.fsa.transitions.len()).sum(),
        editor: e.total(),
        wizard: w.total(),
        editor_s: e.seconds(&CMN),
        editor_mapping_s: mapping,
        wizard_s: w.seconds(&CMN),
    }
}

/// The task counts of the sweep.
pub const TASKS: [usize; 6] = [1, 2, 4, 8, 16, 32];
/// Robots per task in the sweep.
pub const ROBOTS_PER_TASK: [usize; 3] = [1, 2, 4];

fn minutes(s: f64) -> String {
    format!("{:.1}", s / 60.0)
}

/// Runs the model over the sweep.
pub fn run() -> Result<(Vec<Row>, Report), GomsError> {
    let cases = task_cases()?;
    let rows = sweep(&cases);
    let report = Report {
        experiment: "goms".into(),
        title: "GOMS (keystroke-level) model: building a mission by hand against the wizard".into(),
        notes: notes(cases.len()),
        tables: vec![time_table(&rows), steps_table(), per_case_table(&cases)],
        runs: runs_table(&rows),
        charts: vec![time_chart(&rows), ratio_chart(&rows)],
        json: serde_json::json!({
            "experiment": "goms",
            "operator_times": CMN,
            "constraints_per_task": CONSTRAINTS_PER_TASK,
            "cases": cases.iter().map(|c| c.id.clone()).collect::<Vec<_>>(),
            "rows": rows,
        }),
    };
    Ok((rows, report))
}

/// Every mission size of the sweep: [`TASKS`] x [`ROBOTS_PER_TASK`], tasks first.
fn sweep(cases: &[TaskCase]) -> Vec<Row> {
    let mut rows = Vec::new();
    for &t in &TASKS {
        for &k in &ROBOTS_PER_TASK {
            rows.push(row(cases, t, t * k));
        }
    }
    rows
}

fn time_table(rows: &[Row]) -> Table {
    let mut table = Table::new(
        "Time to build the mission (minutes), editor against wizard",
        &[
            "tasks",
            "robots",
            "states + transitions by hand",
            "editor (min)",
            "of which the mapping (min)",
            "wizard (min)",
            "editor / wizard",
        ],
    );
    for r in rows {
        table.push(vec![
            r.tasks.to_string(),
            r.robots.to_string(),
            format!("{} + {}", r.states, r.transitions),
            minutes(r.editor_s),
            minutes(r.editor_mapping_s),
            minutes(r.wizard_s),
            format!("{:.1}", r.editor_s / r.wizard_s),
        ]);
    }
    table
}

/// The model itself: the steps, as a reader can check them.
fn steps_table() -> Table {
    let mut steps = Table::new("The steps and their operators", &["method", "step", "operators", "when"]);
    for (method, list) in [("editor", &EDITOR_STEPS[..]), ("wizard", &WIZARD_STEPS[..])] {
        for s in list {
            steps.push(vec![method.into(), s.name.into(), format!("`{}`", s.klm), s.when.into()]);
        }
    }
    steps
}

/// Each case built by hand, alone (one task, one robot).
fn per_case_table(cases: &[TaskCase]) -> Table {
    let mut per_case = Table::new(
        "Each task case built by hand (one task, one robot)",
        &["case", "states", "transitions", "parameters", "editor operators", "editor (s)"],
    );
    for TaskCase { id, robot: r } in cases {
        let e = editor(&[r], 1);
        let params = r.fsa.states.iter().map(|s| s.params.len()).sum::<usize>()
            + r.fsa.transitions.iter().map(|t| t.params.len()).sum::<usize>()
            + r.actuator.len();
        per_case.push(vec![
            id.clone(),
            r.fsa.states.len().to_string(),
            r.fsa.transitions.len().to_string(),
            params.to_string(),
            e.total().describe(),
            format!("{:.0}", e.seconds(&CMN)),
        ]);
    }
    per_case
}

fn runs_table(rows: &[Row]) -> Table {
    let mut csv = Table::new(
        "runs",
        &[
            "tasks",
            "robots",
            "states",
            "transitions",
            "editor_k",
            "editor_p",
            "editor_b",
            "editor_h",
            "editor_m",
            "editor_s",
            "editor_mapping_s",
            "wizard_k",
            "wizard_p",
            "wizard_b",
            "wizard_h",
            "wizard_m",
            "wizard_s",
        ],
    );
    for r in rows {
        csv.push(vec![
            r.tasks.to_string(),
            r.robots.to_string(),
            r.states.to_string(),
            r.transitions.to_string(),
            r.editor.k.to_string(),
            r.editor.p.to_string(),
            r.editor.b.to_string(),
            r.editor.h.to_string(),
            r.editor.m.to_string(),
            format!("{:.2}", r.editor_s),
            format!("{:.2}", r.editor_mapping_s),
            r.wizard.k.to_string(),
            r.wizard.p.to_string(),
            r.wizard.b.to_string(),
            r.wizard.h.to_string(),
            r.wizard.m.to_string(),
            format!("{:.2}", r.wizard_s),
        ]);
    }
    csv
}

/// The series of the sweep's sizes with `k` robots per task: `y` of each, against tasks.
fn series_for(
    rows: &[Row],
    k: usize,
    y: &dyn Fn(&Row) -> f64,
    name: String,
    style: Style,
    colour: usize,
) -> Series {
    Series {
        name,
        points: rows
            .iter()
            .filter(|r| r.robots == r.tasks * k)
            .map(|r| Point::at(r.tasks as f64, y(r)))
            .collect(),
        style,
        colour: Some(colour),
    }
}

fn time_chart(rows: &[Row]) -> Chart {
    Chart {
        name: "time".into(),
        title: "Time to build the mission: editor by hand against the wizard".into(),
        subtitle: Some("keystroke-level model, Card, Moran and Newell's operator times".into()),
        x_label: "tasks".into(),
        y_label: "minutes".into(),
        x_log2: true,
        y_range: None,
        series: vec![
            series_for(rows, 1, &|r| r.editor_s / 60.0, "editor, robots = tasks".into(), Style::Line, 1),
            series_for(
                rows,
                4,
                &|r| r.editor_s / 60.0,
                "editor, robots = 4 x tasks".into(),
                Style::Dashed,
                1,
            ),
            series_for(rows, 1, &|r| r.wizard_s / 60.0, "wizard, robots = tasks".into(), Style::Line, 0),
            series_for(
                rows,
                4,
                &|r| r.wizard_s / 60.0,
                "wizard, robots = 4 x tasks".into(),
                Style::Dashed,
                0,
            ),
        ],
    }
}

fn ratio_chart(rows: &[Row]) -> Chart {
    Chart {
        name: "ratio".into(),
        title: "How many times longer the editor takes than the wizard".into(),
        subtitle: Some("keystroke-level model".into()),
        x_label: "tasks".into(),
        y_label: "editor time / wizard time".into(),
        x_log2: true,
        y_range: None,
        series: ROBOTS_PER_TASK
            .iter()
            .map(|&k| {
                let name =
                    if k == 1 { "robots = tasks".to_string() } else { format!("robots = {k} x tasks") };
                let style = if k == 1 { Style::Line } else { Style::Dashed };
                series_for(rows, k, &|r| r.editor_s / r.wizard_s, name, style, k.trailing_zeros() as usize)
            })
            .collect(),
    }
}

fn notes(cases: usize) -> Vec<String> {
    vec![
        format!(
            "A keystroke-level model (Card, Moran and Newell 1980): K = {} s, P = {} s, B = {} s, H = {} s, M = {} s; system response not counted. Task i of a mission is built with the i-th of the {} built-in task cases (sorted by id, cycling), one robot per task.",
            CMN.k, CMN.p, CMN.b, CMN.h, CMN.m, cases
        ),
        "The editor's time includes weighing every robot of the team for every task (one M each): the mapping the wizard's Contract Net makes. Its share is shown, so a reader who would not count it can take it off.".into(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use armada_mission::Mission;

    #[test]
    fn klm_strings_count_their_letters_and_skip_brackets() {
        assert_eq!(Ops::of("M P BB H KKK K H"), Ops { k: 4, p: 1, b: 2, h: 2, m: 1 });
        assert_eq!(
            Ops::of("M P BBBB H [K per character, K for Return] H"),
            Ops { k: 0, p: 1, b: 4, h: 2, m: 1 }
        );
        let t = Ops { k: 1, p: 1, b: 1, h: 1, m: 1 }.seconds(&CMN);
        assert!((t - 3.23).abs() < 1e-12, "{t}");
    }

    const TINY: &str = r#"
kind = "mission"
version = 1
name = "tiny"

[[robot]]
id = "r1"

[robot.fsa]
start = "Start"

[[robot.fsa.state]]
id = "Start"
behavior = "Stop"

[[robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [10.0, 20.0] }

[[robot.fsa.transition]]
from = "Start"
to = "Go"
trigger = "Immediate"
"#;

    #[test]
    fn the_editor_on_a_two_state_mission_counts_as_by_hand() {
        let m = Mission::from_toml(TINY).unwrap();
        let e = editor(&[&m.robots[0]], 1);
        // By hand, step by step (M, P, B, H, K):
        //   start a new mission            M P BB                    1 1 2 0 0
        //   global MaxVelocity "5"         M P BBBB H KK H           1 1 4 2 2
        //   global Aggressiveness "0.25"   M P BBBB H KKKKK H        1 1 4 2 5
        //   add robot, open its FSA        M P BB P BB P BBBB        1 3 8 0 0
        //   bind its vehicle               P BBBB M P BB             1 2 6 0 0
        //   place Start                    M P BB P BB               1 2 4 0 0
        //   Start's behaviour (Stop)       P BBBB M P BB             1 2 6 0 0
        //   place Go                       M P BB P BB               1 2 4 0 0
        //   Go's behaviour (GoTo)          P BBBB M P BB             1 2 6 0 0
        //   Goal_Location "10" Tab "20" ⏎  M P BBBB H KKKKKK H       1 1 4 2 6
        //   close Go's parameters          P BB                      0 1 2 0 0
        //   draw Start -> Go               M P BB P BB P BB          1 3 6 0 0
        //   its trigger (Immediate)        P BBBB M P BB             1 2 6 0 0
        //   close the robot's FSA          P BB                      0 1 2 0 0
        //   weigh r1 for the task          M                         1 0 0 0 0
        //   save, 8 characters and ⏎       M P BB H KKKKKKKKK H      1 1 2 2 9
        //   total                                                    14 25 66 8 22
        assert_eq!(e.total(), Ops { m: 14, p: 25, b: 66, h: 8, k: 22 }, "{:#?}", e.steps);
        // 22 K x 0.28 + 25 P x 1.10 + 66 B x 0.10 + 8 H x 0.40 + 14 M x 1.35 = 62.36 s.
        assert!((e.seconds(&CMN) - 62.36).abs() < 1e-9, "{}", e.seconds(&CMN));
        // Two more robots in the team: two more robots to weigh for the task.
        assert_eq!(editor(&[&m.robots[0]], 3).total().m, 16);
    }

    #[test]
    fn the_wizard_on_small_missions_counts_as_by_hand() {
        // One task, one robot (M, P, B, H, K):
        //   open the wizard                M P BB                    1 1 2 0 0
        //   two sliders                    (M P B P B) x 2           2 4 4 0 0
        //   place the task                 M P BB P BB               1 2 4 0 0
        //   two constraints                (M P BB P BB) x 2         2 4 8 0 0
        //   close the task's dialog        P BB                      0 1 2 0 0
        //   choose the team                M                         1 0 0 0 0
        //   tick the robot                 P BB                      0 1 2 0 0
        //   ask for the plan               P BB                      0 1 2 0 0
        //   review the assignment          M P BB                    1 1 2 0 0
        //   accept and save                M P BB H KKKKKKKKK H      1 1 2 2 9
        //   total                                                    9 16 28 2 9
        let w = wizard(1, 1);
        assert_eq!(w.total(), Ops { m: 9, p: 16, b: 28, h: 2, k: 9 }, "{:#?}", w.steps);
        // 9 K x 0.28 + 16 P x 1.10 + 28 B x 0.10 + 2 H x 0.40 + 9 M x 1.35 = 35.87 s.
        assert!((w.seconds(&CMN) - 35.87).abs() < 1e-9, "{}", w.seconds(&CMN));
        // Two tasks, three robots: one more task (1 M 2 P 4 B placing it, 2 M 4 P 8 B its
        // constraints, 1 P 2 B closing, 1 M 1 P 2 B reviewing) and two more ticks (2 P 4 B):
        // 9 + 4 = 13 M, 16 + 10 = 26 P, 28 + 20 = 48 B.
        assert_eq!(wizard(2, 3).total(), Ops { m: 13, p: 26, b: 48, h: 2, k: 9 });
    }

    #[test]
    fn every_step_the_methods_take_is_written_out() {
        let cases = task_cases().unwrap();
        let used: Vec<&RobotMission> = cases.iter().map(|c| &c.robot).collect();
        for done in editor(&used, used.len()).steps {
            assert!(EDITOR_STEPS.iter().any(|s| s.name == done.name), "editor step {}", done.name);
        }
        for done in wizard(3, 5).steps {
            assert!(WIZARD_STEPS.iter().any(|s| s.name == done.name), "wizard step {}", done.name);
        }
    }

    #[test]
    fn the_wizard_is_faster_and_more_so_as_the_mission_grows() {
        let cases = task_cases().unwrap();
        let mut last = 0.0;
        for t in TASKS {
            let r = row(&cases, t, t);
            let ratio = r.editor_s / r.wizard_s;
            assert!(ratio > 1.0 && ratio >= last, "{t} tasks: {ratio}");
            last = ratio;
        }
    }
}
