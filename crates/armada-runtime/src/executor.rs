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

use crate::behavior::{self, BehaviorKind, Ctx, Globals};
use crate::geom::Vec2;
use crate::params::Resolved;
use crate::trigger::{self, Fired, TriggerCtx, TriggerKind};
use crate::world::{Action, Body, Command, Comms, Interest, Notice, Perception};
use armada_mission::catalogue::{Catalogue, catalogue};
use armada_mission::fsa::{Fsa, Mission};
use armada_mission::validate::{Diagnostic, has_errors, validate_mission};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;

/// The most transitions that fire within one tick (a guard against Immediate loops).
pub const MAX_HOPS: usize = 32;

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

/// A state, compiled: its behaviour and parameters resolved, its way out listed.
#[derive(Debug, Clone)]
struct CState {
    id: String,
    behavior_name: String,
    behavior: BehaviorKind,
    args: Resolved,
    /// The compiled FSA its assemblage runs.
    run: Option<usize>,
    /// Its outgoing transitions, in the order they are tried.
    outgoing: Vec<usize>,
    /// Whether the FSA ends in it: no way out, and a behaviour that ends a mission.
    dead_end: bool,
    /// What it and its transitions perceive, and what the states one transition away do.
    interest: Interest,
    /// How far back its NoProgress transitions look, if it has any (positions are only
    /// remembered for states that need them).
    history_window: Option<f64>,
}

/// A transition, compiled.
#[derive(Debug, Clone)]
struct CTransition {
    to: usize,
    trigger_name: String,
    trigger: TriggerKind,
    args: Resolved,
}

/// An FSA, compiled.
#[derive(Debug, Clone)]
struct CFsa {
    /// `None` for the robot's own FSA, else the sub-FSA's name.
    name: Option<String>,
    start: usize,
    states: Vec<CState>,
    transitions: Vec<CTransition>,
}

/// One FSA being run: which, in which state, and the state's memory.
#[derive(Debug, Clone)]
struct Frame {
    fsa: usize,
    state: usize,
    local: Local,
}

/// Runs one robot's FSA.
pub struct Executor {
    robot: String,
    /// The robot's FSA (index 0) and the sub-FSAs of the mission, compiled (and shared with
    /// every robot whose FSA is the same).
    fsas: Vec<Arc<CFsa>>,
    globals: Globals,
    rng: ChaCha8Rng,
    stack: Vec<Frame>,
    mailbox: Vec<Notice>,
    finished: bool,
    /// The perception buffer the body fills each tick (kept to reuse its memory).
    perception: Perception,
    /// The interest the perception is asked for (rebuilt each tick, memory kept).
    interest: Interest,
    /// Surveys left part-way, by FSA and state: the lanes still to sweep, starting with the
    /// point where the robot left them. Re-entering the state resumes the sweep rather than
    /// starting it over.
    surveys: BTreeMap<(usize, usize), Vec<Vec2>>,
}

const TASK_ASSEMBLAGES: [&str; 6] = [
    "StartSubMission",
    "Run_EODTask",
    "Run_InspectTask",
    "Run_InterceptTask",
    "Run_ObserveTask",
    "Run_TrackTask",
];

/// Compiles one FSA; `index_of` gives the compiled index of a sub-FSA by name.
fn compile(
    cat: &Catalogue,
    robot: &str,
    name: Option<String>,
    fsa: &Fsa,
    index_of: &dyn Fn(&str) -> Option<usize>,
) -> Result<CFsa, RuntimeError> {
    let unsupported = |place: String, primitive: &str, reason: &str| RuntimeError::Unsupported {
        robot: robot.to_string(),
        place,
        primitive: primitive.to_string(),
        reason: reason.to_string(),
    };
    let state_index = |id: &str| fsa.states.iter().position(|s| s.id == id);
    let mut states = Vec::with_capacity(fsa.states.len());
    for s in &fsa.states {
        let place = format!("state \"{}\"", s.id);
        let cnp_part = s.behavior.starts_with("CNP_") && s.behavior != "CNP_ExecuteWonTask";
        if cnp_part || (s.behavior == "CNP_ExecuteWonTask" && s.run.is_none()) {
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
        let (Some(prim), Some(kind)) = (cat.behavior(&s.behavior), BehaviorKind::of(&s.behavior)) else {
            return Err(unsupported(place, &s.behavior, "is not one the runtime runs"));
        };
        let outgoing: Vec<usize> =
            fsa.transitions.iter().enumerate().filter(|(_, t)| t.from == s.id).map(|(i, _)| i).collect();
        states.push(CState {
            id: s.id.clone(),
            behavior_name: s.behavior.clone(),
            behavior: kind,
            args: Resolved::new(prim, &s.params),
            run: s.run.as_deref().and_then(index_of),
            dead_end: outgoing.is_empty() && prim.terminal,
            outgoing,
            interest: Interest::default(),
            history_window: None,
        });
    }
    let mut transitions = Vec::with_capacity(fsa.transitions.len());
    for t in &fsa.transitions {
        let place = format!("transition \"{}\" -{}-> \"{}\"", t.from, t.trigger, t.to);
        if t.trigger.starts_with("CNP_") {
            return Err(unsupported(
                place,
                &t.trigger,
                "watches a Contract Net auction, which needs the runtime design's CNP role",
            ));
        }
        let (Some(prim), Some(kind)) = (cat.trigger(&t.trigger), TriggerKind::of(&t.trigger)) else {
            return Err(unsupported(place, &t.trigger, "is not one the runtime evaluates"));
        };
        // Validation guarantees both ends exist.
        let to = state_index(&t.to).unwrap_or(0);
        transitions.push(CTransition {
            to,
            trigger_name: t.trigger.clone(),
            trigger: kind,
            args: Resolved::new(prim, &t.params),
        });
    }
    // Each state's own needs, then those of the states one transition away, so a state just
    // entered has what it needs from the perception taken before the transition.
    let own: Vec<Interest> = states
        .iter()
        .map(|s| {
            let mut i = behavior_interest(s.behavior, &s.args);
            for &t in &s.outgoing {
                i.merge(&trigger_interest(transitions[t].trigger, &transitions[t].args));
            }
            i
        })
        .collect();
    for s in states.iter_mut() {
        s.history_window = s
            .outgoing
            .iter()
            .filter(|&&t| transitions[t].trigger == TriggerKind::NoProgress)
            .map(|&t| transitions[t].args.num(crate::params::P::Delay))
            .reduce(f64::max);
    }
    for (k, s) in states.iter_mut().enumerate() {
        let mut i = own[k].clone();
        for &t in &s.outgoing {
            i.merge(&own[transitions[t].to]);
        }
        s.interest = i;
    }
    Ok(CFsa { name, start: state_index(&fsa.start).unwrap_or(0), states, transitions })
}

/// The object classes a behaviour looks at, and how far.
fn behavior_interest(kind: BehaviorKind, args: &Resolved) -> Interest {
    use BehaviorKind as B;
    let mut i = Interest::default();
    match kind {
        B::MoveToward
        | B::Intercept
        | B::Follow
        | B::StayWith
        | B::PickUp
        | B::Neutralize
        | B::TerminateObject
        | B::TestObject
        | B::LookFor
        | B::Broadcast => i.add(&args.objects, f64::INFINITY),
        // Aggressiveness can widen a repulsion sphere by half.
        B::MoveAway => i.add(&args.objects, args.num(crate::params::P::AvoidObjectsSphere) * 1.5),
        _ => {}
    }
    i
}

/// The object classes a trigger looks at, and how far.
fn trigger_interest(kind: TriggerKind, args: &Resolved) -> Interest {
    use TriggerKind as T;
    let mut i = Interest::default();
    match kind {
        T::Detect | T::TrackTarget | T::NotDetected | T::TargetUntrackable => {
            i.add(&args.objects, f64::INFINITY)
        }
        T::Near | T::AwayFrom => i.add(&args.objects, args.num(crate::params::P::Distance)),
        _ => {}
    }
    i
}

impl Executor {
    /// An executor for `robot`'s FSA in `mission`, with its random source seeded by `seed`.
    /// The robot's FSA and the sub-FSAs it runs must validate. (For a whole team, a
    /// [`Compiler`] shares the work and the compiled FSAs between robots.)
    pub fn new(mission: &Mission, robot: &str, seed: u64) -> Result<Executor, RuntimeError> {
        Compiler::new(mission).executor(robot, seed)
    }

    /// The robot's id.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Whether its mission has ended.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    fn state(&self, f: &Frame) -> &CState {
        &self.fsas[f.fsa].states[f.state]
    }

    /// The states the robot is in, outermost first (its own FSA's, then each sub-FSA's).
    pub fn state_path(&self) -> Vec<String> {
        self.stack.iter().map(|f| self.state(f).id.clone()).collect()
    }

    /// The behaviour the robot runs now (the innermost state's).
    pub fn behavior(&self) -> Option<&str> {
        self.stack.last().map(|f| self.state(f).behavior_name.as_str())
    }

    /// Enters state `index` of the FSA at stack depth `depth` (leaving every deeper state),
    /// and the start states of the sub-FSAs it runs.
    #[allow(clippy::too_many_arguments)]
    fn enter(
        &mut self,
        depth: usize,
        fsa: usize,
        index: usize,
        via: Option<&str>,
        now: f64,
        pos: Vec2,
        events: &mut Vec<Event>,
    ) {
        for left in self.stack.drain(depth..).collect::<Vec<_>>() {
            if let Some(wps) = &left.local.waypoints {
                let mut rest = Vec::new();
                if left.local.next_waypoint < wps.len() {
                    rest.push(pos);
                    rest.extend_from_slice(&wps[left.local.next_waypoint..]);
                }
                self.surveys.insert((left.fsa, left.state), rest);
            }
        }
        let (mut fsa, mut index, mut via) = (fsa, index, via.map(String::from));
        loop {
            let state = &self.fsas[fsa].states[index];
            events.push(Event::Entered {
                depth: self.stack.len(),
                fsa: self.fsas[fsa].name.clone().unwrap_or_default(),
                state: state.id.clone(),
                behavior: state.behavior_name.clone(),
                trigger: via.take(),
            });
            let run = state.run;
            let mut local = Local::new(now, pos);
            if let Some(rest) = self.surveys.remove(&(fsa, index)) {
                local.waypoints = Some(rest);
            }
            self.stack.push(Frame { fsa, state: index, local });
            match run {
                Some(sub) if !self.fsas[sub].states.is_empty() => {
                    index = self.fsas[sub].start;
                    fsa = sub;
                }
                _ => break,
            }
        }
    }

    /// One tick at time `now`.
    pub fn tick(&mut self, now: f64, body: &mut dyn Body, comms: &mut dyn Comms) -> Vec<Event> {
        // The perception buffer comes out of the executor for the tick (so the tick can borrow
        // the rest of it) and goes back after, keeping its memory.
        let mut p = std::mem::take(&mut self.perception);
        // One state's interest is used as it is; a stack of them is merged (sub-FSAs only).
        match self.stack.as_slice() {
            [] => body.perceive(&self.fsas[0].states[self.fsas[0].start].interest, &mut p),
            [only] => body.perceive(&self.fsas[only.fsa].states[only.state].interest, &mut p),
            frames => {
                let mut interest = Interest::rebuild(std::mem::take(&mut self.interest));
                for f in frames {
                    interest.merge(&self.fsas[f.fsa].states[f.state].interest);
                }
                body.perceive(&interest, &mut p);
                self.interest = interest;
            }
        }
        let events = self.step(now, &p, body, comms);
        self.perception = p;
        events
    }

    /// The tick's work on the perception taken.
    fn step(&mut self, now: f64, p: &Perception, body: &mut dyn Body, comms: &mut dyn Comms) -> Vec<Event> {
        let mut events = Vec::new();
        self.mailbox.extend(comms.receive());
        if self.finished {
            body.act(&Command::default());
            return events;
        }
        if self.stack.is_empty() {
            let start = self.fsas[0].start;
            let pos = p.position;
            self.enter(0, 0, start, None, now, pos, &mut events);
        }
        for f in &mut self.stack {
            let window = self.fsas[f.fsa].states[f.state].history_window;
            let l = &mut f.local;
            l.travelled += l.last_pos.dist(p.position);
            l.last_pos = p.position;
            if let Some(window) = window {
                l.history.push_back((now, p.position));
                // Keep the newest sample at least `window` old, and nothing older.
                while l.history.len() > 1 && l.history[1].0 <= now - window {
                    l.history.pop_front();
                }
            }
        }
        let mut hops = 0;
        'fire: loop {
            for depth in 0..self.stack.len() {
                let frame = &self.stack[depth];
                let fsa = &self.fsas[frame.fsa];
                let state = &fsa.states[frame.state];
                let sub_done = self.stack.get(depth + 1).is_some_and(|f| self.state(f).dead_end);
                let cx = TriggerCtx {
                    now,
                    p,
                    local: &frame.local,
                    mailbox: &self.mailbox,
                    sub_done,
                    has_sub: state.run.is_some(),
                };
                let fired = state.outgoing.iter().find_map(|&t| {
                    let tr = &fsa.transitions[t];
                    trigger::holds(tr.trigger, &tr.args, &cx).map(|f| (t, f))
                });
                if let Some((t, f)) = fired {
                    let (fsa_index, to, name) =
                        (frame.fsa, fsa.transitions[t].to, fsa.transitions[t].trigger_name.clone());
                    if let Fired::TakesNotice(i) = f {
                        self.mailbox.remove(i);
                    }
                    hops += 1;
                    self.enter(depth, fsa_index, to, Some(&name), now, p.position, &mut events);
                    if hops >= MAX_HOPS {
                        let state = self.stack.last().map(|f| self.state(f).id.clone()).unwrap_or_default();
                        events.push(Event::HopLimit { state });
                        break 'fire;
                    }
                    continue 'fire;
                }
            }
            break;
        }
        // The innermost state's behaviour.
        let depth = self.stack.len() - 1;
        let (fsa_index, index) = (self.stack[depth].fsa, self.stack[depth].state);
        let state = &self.fsas[fsa_index].states[index];
        let frame = &mut self.stack[depth];
        if state.behavior == BehaviorKind::Broadcast && !frame.local.acted {
            let object = if state.behavior_name == "NotifyRobots_ObjectLocation" {
                p.nearest(&state.args.objects).map(|o| (o.class.to_string(), o.position))
            } else {
                None
            };
            let text = if object.is_some() {
                "ObjectLocation".to_string()
            } else {
                state.args.text("notify_message").to_string()
            };
            let notice = Notice { from: self.robot.clone(), text, object };
            frame.local.acted = true;
            frame.local.acted_at = now;
            comms.broadcast(notice.clone());
            events.push(Event::Broadcast(notice));
        }
        let mut cx = Ctx {
            now,
            p,
            args: &state.args,
            globals: self.globals,
            rng: &mut self.rng,
            local: &mut frame.local,
        };
        let (v, actions) = behavior::run(state.behavior, &mut cx);
        let command = Command { velocity: if v.is_finite() { v } else { Vec2::ZERO }, actions };
        let ended_in = state.id.clone();
        for a in &command.actions {
            events.push(Event::Action(a.clone()));
            if matches!(a, Action::TerminateRobot | Action::TerminateMission) {
                self.finished = true;
            }
        }
        if !self.finished && self.stack.len() == 1 && self.state(&self.stack[0]).dead_end {
            self.finished = true;
        }
        if self.finished {
            events.push(Event::Finished { state: ended_in });
        }
        body.act(&command);
        events
    }
}

/// Whether the FSA runs the sub-FSA `name`, directly or through the sub-FSAs it runs.
fn runs(mission: &Mission, fsa: &Fsa, name: &str) -> bool {
    let mut todo: Vec<&Fsa> = vec![fsa];
    let mut seen: Vec<&str> = Vec::new();
    while let Some(f) = todo.pop() {
        for s in &f.states {
            if let Some(sub) = s.run.as_deref() {
                if sub == name {
                    return true;
                }
                if !seen.contains(&sub) {
                    seen.push(sub);
                    if let Some(next) = mission.sub_fsas.get(sub) {
                        todo.push(next);
                    }
                }
            }
        }
    }
    false
}

/// Builds the executors of a mission's robots, validating and compiling each distinct FSA
/// once: robots with the same FSA (a runtime design's bidders, a large team) share it.
pub struct Compiler<'m> {
    mission: &'m Mission,
    /// The mission's sub-FSAs, compiled once (an error is kept until a robot runs it).
    subs: Vec<Result<Arc<CFsa>, RuntimeError>>,
    /// Robot FSAs compiled (and validated) so far: the source and its compiled form.
    cache: Vec<(Fsa, Arc<CFsa>)>,
}

impl<'m> Compiler<'m> {
    /// A compiler for the robots of `mission`.
    pub fn new(mission: &'m Mission) -> Compiler<'m> {
        let cat = catalogue();
        let names: Vec<&String> = mission.sub_fsas.keys().collect();
        let index_of = |n: &str| names.iter().position(|k| k.as_str() == n).map(|i| i + 1);
        let subs = mission
            .sub_fsas
            .iter()
            .map(|(name, f)| compile(cat, "", Some(name.clone()), f, &index_of).map(Arc::new))
            .collect();
        Compiler { mission, subs, cache: Vec::new() }
    }

    /// The executor of `robot`, its random source seeded by `seed`.
    pub fn executor(&mut self, robot: &str, seed: u64) -> Result<Executor, RuntimeError> {
        let mission = self.mission;
        let rm = mission.robot(robot).ok_or_else(|| RuntimeError::UnknownRobot(robot.to_string()))?;
        let main = match self.cache.iter().find(|(f, _)| *f == rm.fsa) {
            Some((_, c)) => c.clone(),
            None => {
                // Validate this robot's part only (its FSA with the sub-FSAs and globals), so
                // that building a team's executors costs in proportion to the team.
                let mut own = Mission::new(mission.name.clone());
                own.globals = mission.globals.clone();
                own.sub_fsas = mission.sub_fsas.clone();
                own.robots.push(rm.clone());
                let diagnostics = validate_mission(&own);
                if has_errors(&diagnostics) {
                    return Err(RuntimeError::Invalid(diagnostics));
                }
                let names: Vec<&String> = mission.sub_fsas.keys().collect();
                let index_of = |n: &str| names.iter().position(|k| k.as_str() == n).map(|i| i + 1);
                let c = Arc::new(compile(catalogue(), robot, None, &rm.fsa, &index_of)?);
                self.cache.push((rm.fsa.clone(), c.clone()));
                c
            }
        };
        let mut fsas = vec![main];
        for ((name, _), sub) in mission.sub_fsas.iter().zip(&self.subs) {
            match sub {
                Ok(c) => fsas.push(c.clone()),
                // A sub-FSA this robot never runs cannot stop it from running.
                Err(e) if runs(mission, &rm.fsa, name) => {
                    return Err(match e.clone() {
                        RuntimeError::Unsupported { place, primitive, reason, .. } => {
                            RuntimeError::Unsupported {
                                robot: robot.to_string(),
                                place: format!("sub-FSA \"{name}\", {place}"),
                                primitive,
                                reason,
                            }
                        }
                        other => other,
                    });
                }
                Err(_) => fsas.push(Arc::new(CFsa {
                    name: Some(name.clone()),
                    start: 0,
                    states: Vec::new(),
                    transitions: Vec::new(),
                })),
            }
        }
        Ok(Executor {
            robot: robot.to_string(),
            fsas,
            globals: Globals {
                max_velocity: mission.globals.get("MaxVelocity").and_then(|v| v.as_f64()),
                aggressiveness: mission.globals.get("Aggressiveness").and_then(|v| v.as_f64()).unwrap_or(0.5),
            },
            rng: ChaCha8Rng::seed_from_u64(seed),
            stack: Vec::new(),
            mailbox: Vec::new(),
            finished: false,
            perception: Perception::default(),
            interest: Interest::default(),
            surveys: BTreeMap::new(),
        })
    }
}
