//! The executor: runs one robot's FSA, tick by tick.
//!
//! Each tick: read the body's perception and the radio's notices; evaluate the current
//! state's outgoing transitions in order, the first whose trigger holds firing (an outer
//! FSA's transitions before those of the sub-FSA it runs, so a parent can preempt its task);
//! transitions chain within the tick while triggers hold on entry (Immediate at once), up to
//! [`MAX_HOPS`]; then run the innermost state's behaviour and hand its command to the body.
//!
//! The executor is deterministic: time is an argument, randomness (wander) comes from a
//! ChaCha generator seeded by the caller.

use crate::args::Args;
use crate::behavior::{self, Ctx, Globals};
use crate::geom::Vec2;
use crate::trigger::{self, Fired, TriggerCtx};
use crate::world::{Action, Body, Command, Comms, Notice};
use armada_mission::catalogue::{Catalogue, catalogue};
use armada_mission::fsa::{Fsa, Mission};
use armada_mission::validate::{Diagnostic, has_errors, validate_mission};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};

/// The most transitions that fire within one tick (a guard against Immediate loops).
pub const MAX_HOPS: usize = 32;

/// How long a state remembers where the robot was, for NoProgress.
const HISTORY_SECONDS: f64 = 3600.0;

/// Why an executor cannot run a robot's mission.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuntimeError {
    /// The mission has no FSA for the robot.
    #[error("the mission has no robot \"{0}\"")]
    UnknownRobot(String),
    /// The mission does not validate.
    #[error("the mission is not valid ({} errors); first: {}", .0.iter().filter(|d| d.severity == armada_mission::validate::Severity::Error).count(), .0.first().map(|d| d.to_string()).unwrap_or_default())]
    Invalid(Vec<Diagnostic>),
    /// A state or transition uses a primitive this executor cannot run as configured.
    #[error("robot \"{robot}\", {place}: {primitive} {reason}")]
    Unsupported {
        /// The robot.
        robot: String,
        /// The state or transition.
        place: String,
        /// The primitive.
        primitive: String,
        /// What it needs.
        reason: String,
    },
}

/// What happened in a tick, for traces.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// The robot entered a state.
    Entered {
        /// How deep: 0 for the robot's FSA, 1 for a sub-FSA it runs ...
        depth: usize,
        /// The FSA: the robot's own (`""`) or the sub-FSA's name.
        fsa: String,
        /// The state's id.
        state: String,
        /// Its behaviour.
        behavior: String,
        /// The trigger that fired, or none for the start state.
        trigger: Option<String>,
    },
    /// The robot took an action.
    Action(Action),
    /// The robot broadcast a notice.
    Broadcast(Notice),
    /// The robot's mission ended.
    Finished {
        /// The state it ended in.
        state: String,
    },
    /// Transitions kept firing and the tick stopped them.
    HopLimit {
        /// The state it stopped in.
        state: String,
    },
}

/// The memory of a state since it was entered.
#[derive(Debug, Clone, Default)]
pub struct Local {
    /// When the state was entered.
    pub entered_at: f64,
    /// The path length travelled since.
    pub travelled: f64,
    /// Where the robot was at the last tick.
    pub last_pos: Vec2,
    /// Recent positions, for NoProgress.
    pub history: VecDeque<(f64, Vec2)>,
    /// Whether the state's one-off action (a message, an alert ...) has been taken.
    pub acted: bool,
    /// When it was.
    pub acted_at: f64,
    /// The object a TestObject state tested.
    pub tested: Option<String>,
    /// The current wander direction and until when it holds.
    pub wander_dir: Vec2,
    /// Until when the wander direction holds.
    pub wander_until: f64,
    /// A survey's waypoints, once planned.
    pub waypoints: Option<Vec<Vec2>>,
    /// The next survey waypoint.
    pub next_waypoint: usize,
    /// The heading an AboutFace turns to.
    pub about_face: Option<f64>,
}

impl Local {
    fn new(now: f64, pos: Vec2) -> Local {
        Local { entered_at: now, last_pos: pos, history: VecDeque::from([(now, pos)]), ..Local::default() }
    }
}

/// One FSA being run: which, in which state, and the state's memory.
#[derive(Debug, Clone)]
struct Frame {
    /// `None` for the robot's own FSA, else the sub-FSA's name.
    fsa: Option<String>,
    state: usize,
    local: Local,
}

/// Runs one robot's FSA.
pub struct Executor {
    robot: String,
    main: Fsa,
    subs: BTreeMap<String, Fsa>,
    cat: &'static Catalogue,
    globals: Globals,
    rng: ChaCha8Rng,
    stack: Vec<Frame>,
    mailbox: Vec<Notice>,
    finished: bool,
    /// Surveys left part-way, by FSA and state: the lanes still to sweep, starting with the
    /// point where the robot left them. Re-entering the state resumes the sweep rather than
    /// starting it over.
    surveys: BTreeMap<(Option<String>, usize), Vec<Vec2>>,
}

const TASK_ASSEMBLAGES: [&str; 6] = [
    "StartSubMission",
    "Run_EODTask",
    "Run_InspectTask",
    "Run_InterceptTask",
    "Run_ObserveTask",
    "Run_TrackTask",
];

impl Executor {
    /// An executor for `robot`'s FSA in `mission`, with its random source seeded by `seed`.
    pub fn new(mission: &Mission, robot: &str, seed: u64) -> Result<Executor, RuntimeError> {
        let rm = mission.robot(robot).ok_or_else(|| RuntimeError::UnknownRobot(robot.to_string()))?;
        let diagnostics = validate_mission(mission);
        if has_errors(&diagnostics) {
            return Err(RuntimeError::Invalid(diagnostics));
        }
        let exec = Executor {
            robot: robot.to_string(),
            main: rm.fsa.clone(),
            subs: mission.sub_fsas.clone(),
            cat: catalogue(),
            globals: Globals {
                max_velocity: mission.globals.get("MaxVelocity").and_then(|v| v.as_f64()),
                aggressiveness: mission.globals.get("Aggressiveness").and_then(|v| v.as_f64()).unwrap_or(0.5),
            },
            rng: ChaCha8Rng::seed_from_u64(seed),
            stack: Vec::new(),
            mailbox: Vec::new(),
            finished: false,
            surveys: BTreeMap::new(),
        };
        exec.check_supported(&exec.main, &mut Vec::new())?;
        Ok(exec)
    }

    /// Refuses FSAs with primitives that need what this executor lacks (a Contract Net role).
    fn check_supported(&self, fsa: &Fsa, seen: &mut Vec<String>) -> Result<(), RuntimeError> {
        let unsupported = |place: String, primitive: &str, reason: &str| RuntimeError::Unsupported {
            robot: self.robot.clone(),
            place,
            primitive: primitive.to_string(),
            reason: reason.to_string(),
        };
        for s in &fsa.states {
            let place = format!("state \"{}\"", s.id);
            if s.behavior.starts_with("CNP_") && s.behavior != "CNP_ExecuteWonTask"
                || s.behavior == "CNP_ExecuteWonTask" && s.run.is_none()
            {
                return Err(unsupported(
                    place,
                    &s.behavior,
                    "takes part in a Contract Net auction, which needs the runtime design's CNP role",
                ));
            }
            if TASK_ASSEMBLAGES.contains(&s.behavior.as_str()) && s.run.is_none() {
                return Err(unsupported(
                    place,
                    &s.behavior,
                    "runs a task's FSA: give the state a sub-FSA with `run`",
                ));
            }
            if let Some(sub) = &s.run {
                if !seen.contains(sub) {
                    seen.push(sub.clone());
                    if let Some(f) = self.subs.get(sub) {
                        self.check_supported(f, seen)?;
                    }
                }
            }
        }
        for t in &fsa.transitions {
            if t.trigger.starts_with("CNP_") {
                let place = format!("transition \"{}\" -{}-> \"{}\"", t.from, t.trigger, t.to);
                return Err(unsupported(
                    place,
                    &t.trigger,
                    "watches a Contract Net auction, which needs the runtime design's CNP role",
                ));
            }
        }
        Ok(())
    }

    /// The robot's id.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Whether its mission has ended.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    fn fsa(&self, name: &Option<String>) -> &Fsa {
        match name {
            None => &self.main,
            // Validation guarantees every `run` names a sub-FSA of the mission.
            Some(n) => self.subs.get(n).unwrap_or(&self.main),
        }
    }

    /// The states the robot is in, outermost first (its own FSA's, then each sub-FSA's).
    pub fn state_path(&self) -> Vec<String> {
        self.stack.iter().map(|f| self.fsa(&f.fsa).states[f.state].id.clone()).collect()
    }

    /// The behaviour the robot runs now (the innermost state's).
    pub fn behavior(&self) -> Option<&str> {
        let f = self.stack.last()?;
        Some(self.fsa(&f.fsa).states[f.state].behavior.as_str())
    }

    /// Enters state `id` at stack depth `depth`, and the start states of the sub-FSAs it runs.
    fn enter(
        &mut self,
        depth: usize,
        id: &str,
        via: Option<&str>,
        now: f64,
        pos: Vec2,
        events: &mut Vec<Event>,
    ) {
        for left in self.stack.drain(depth..).collect::<Vec<_>>() {
            if let Some(wps) = &left.local.waypoints {
                let mut rest = vec![pos];
                rest.extend_from_slice(wps.get(left.local.next_waypoint..).unwrap_or(&[]));
                if left.local.next_waypoint >= wps.len() {
                    rest.clear();
                }
                self.surveys.insert((left.fsa.clone(), left.state), rest);
            }
        }
        let fsa_name = if depth == 0 { None } else { self.stack_fsa_for(depth) };
        let mut name = fsa_name;
        let mut id = id.to_string();
        let mut via = via.map(String::from);
        loop {
            let fsa = self.fsa(&name);
            let Some(index) = fsa.states.iter().position(|s| s.id == id) else { return };
            let state = &fsa.states[index];
            events.push(Event::Entered {
                depth: self.stack.len(),
                fsa: name.clone().unwrap_or_default(),
                state: state.id.clone(),
                behavior: state.behavior.clone(),
                trigger: via.take(),
            });
            let run = state.run.clone();
            let mut local = Local::new(now, pos);
            if let Some(rest) = self.surveys.remove(&(name.clone(), index)) {
                local.waypoints = Some(rest);
            }
            self.stack.push(Frame { fsa: name.clone(), state: index, local });
            match run {
                Some(sub) => {
                    id = self.fsa(&Some(sub.clone())).start.clone();
                    name = Some(sub);
                }
                None => break,
            }
        }
    }

    /// The FSA a frame at `depth` runs: the sub-FSA of the state above it.
    fn stack_fsa_for(&self, depth: usize) -> Option<String> {
        let parent = &self.stack[depth - 1];
        self.fsa(&parent.fsa).states[parent.state].run.clone()
    }

    fn dead_end(&self, frame: &Frame) -> bool {
        let fsa = self.fsa(&frame.fsa);
        let s = &fsa.states[frame.state];
        fsa.outgoing(&s.id).next().is_none() && self.cat.behavior(&s.behavior).is_some_and(|b| b.terminal)
    }

    /// One tick at time `now`.
    pub fn tick(&mut self, now: f64, body: &mut dyn Body, comms: &mut dyn Comms) -> Vec<Event> {
        let mut events = Vec::new();
        let p = body.perceive();
        self.mailbox.extend(comms.receive());
        if self.finished {
            body.act(&Command::default());
            return events;
        }
        if self.stack.is_empty() {
            let start = self.main.start.clone();
            self.enter(0, &start, None, now, p.position, &mut events);
        }
        for f in &mut self.stack {
            let l = &mut f.local;
            l.travelled += l.last_pos.dist(p.position);
            l.last_pos = p.position;
            l.history.push_back((now, p.position));
            while l.history.front().is_some_and(|(t, _)| *t < now - HISTORY_SECONDS) && l.history.len() > 2 {
                l.history.pop_front();
            }
        }
        let mut hops = 0;
        'fire: loop {
            for depth in 0..self.stack.len() {
                let frame = &self.stack[depth];
                let fsa = self.fsa(&frame.fsa);
                let state = &fsa.states[frame.state];
                let sub_done = self.stack.get(depth + 1).is_some_and(|f| self.dead_end(f));
                let mut fired = None;
                for t in fsa.outgoing(&state.id) {
                    let Some(prim) = self.cat.trigger(&t.trigger) else { continue };
                    let cx = TriggerCtx {
                        now,
                        p: &p,
                        local: &frame.local,
                        mailbox: &self.mailbox,
                        sub_done,
                        has_sub: state.run.is_some(),
                    };
                    if let Some(f) = trigger::holds(&t.trigger, Args::new(prim, &t.params), &cx) {
                        fired = Some((t.to.clone(), t.trigger.clone(), f));
                        break;
                    }
                }
                if let Some((to, trig, f)) = fired {
                    if let Fired::TakesNotice(i) = f {
                        self.mailbox.remove(i);
                    }
                    hops += 1;
                    self.enter(depth, &to, Some(&trig), now, p.position, &mut events);
                    if hops >= MAX_HOPS {
                        events.push(Event::HopLimit { state: to });
                        break 'fire;
                    }
                    continue 'fire;
                }
            }
            break;
        }
        // The innermost state's behaviour.
        let depth = self.stack.len() - 1;
        let (name, index) = (self.stack[depth].fsa.clone(), self.stack[depth].state);
        let state = self.fsa(&name).states[index].clone();
        let mut command = Command::default();
        if let Some(prim) = self.cat.behavior(&state.behavior) {
            let args = Args::new(prim, &state.params);
            let frame = &mut self.stack[depth];
            if matches!(state.behavior.as_str(), "NotifyRobots" | "NotifyRobots_ObjectLocation")
                && !frame.local.acted
            {
                let object = if state.behavior == "NotifyRobots_ObjectLocation" {
                    p.nearest(&args.classes("Objects")).map(|o| (o.class.clone(), o.position))
                } else {
                    None
                };
                let text = if object.is_some() {
                    "ObjectLocation".to_string()
                } else {
                    args.text("notify_message").to_string()
                };
                let notice = Notice { from: self.robot.clone(), text, object };
                frame.local.acted = true;
                frame.local.acted_at = now;
                comms.broadcast(notice.clone());
                events.push(Event::Broadcast(notice));
            }
            let mut cx =
                Ctx { now, p: &p, args, globals: self.globals, rng: &mut self.rng, local: &mut frame.local };
            let (v, actions) = behavior::run(&state.behavior, &mut cx);
            command.velocity = if v.is_finite() { v } else { Vec2::ZERO };
            command.actions = actions;
        }
        for a in &command.actions {
            events.push(Event::Action(a.clone()));
            if matches!(a, Action::TerminateRobot | Action::TerminateMission) {
                self.finished = true;
            }
        }
        if !self.finished && self.stack.len() == 1 && self.dead_end(&self.stack[0]) {
            self.finished = true;
        }
        if self.finished {
            events.push(Event::Finished { state: state.id.clone() });
        }
        body.act(&command);
        events
    }
}
