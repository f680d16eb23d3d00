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

use crate::behavior::{self, BehaviorKind, CnpBehavior, Ctx, Globals};
use crate::cnp_role::{self, CnpEvent, CnpSetup, Role};
use crate::geom::Vec2;
use crate::params::Resolved;
use crate::trigger::{self, Fired, TriggerCtx, TriggerKind};
use crate::world::{Action, Body, Command, Comms, Interest, Notice, Perception};
use armada_mission::catalogue::{Catalogue, catalogue};
use armada_mission::fsa::{Fsa, Mission};
use armada_mission::names::{RunTask, TaskFsaName, TaskNotice};
use armada_mission::validate::{Diagnostic, has_errors, validate_mission};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;

/// The most transitions that fire within one tick (a guard against Immediate loops).
pub const MAX_HOPS: usize = 32;

/// How long a won task's FSA may search for the target it lost before the robot gives the
/// task up ("NAMETask reneged.", which MissionLab's won-task sub-FSA reneges on).
pub const LOST_TARGET_AFTER: f64 = 60.0;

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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Something happened in the robot's part of the Contract Net.
    Cnp(CnpEvent),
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
    /// Whether the end of a task run for a won contract has been reported.
    pub task_reported: bool,
    /// For a state running a won task: whether the task's FSA has closed on its target.
    pub target_held: bool,
    /// Since when it has been searching again after losing the target.
    pub lost_since: Option<f64>,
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
    /// For a task's FSA run for a task won at runtime, the point standing for its place.
    anchor: Option<Vec2>,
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
    /// The robot's part in the runtime Contract Net, if its FSA takes one.
    cnp: Option<Box<CnpPart>>,
    /// For each anchored task FSA, the slot in `fsas` where its copy moved to the won task's
    /// place is kept (one slot per task FSA, reused by each task won).
    relocated: BTreeMap<usize, usize>,
}

/// A robot's part in the runtime Contract Net.
struct CnpPart {
    setup: Arc<CnpSetup>,
    role: Role,
    /// What happened in it this tick, for the tick's events.
    events: Vec<CnpEvent>,
    /// Whether the won task is being given up because its target was lost.
    lost_target: bool,
}

/// Which part a robot's FSA takes in the Contract Net.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CnpPartKind {
    None,
    Bidder,
    Leader,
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
    cnp: bool,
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
        if (cnp_part && !cnp) || (s.behavior == "CNP_ExecuteWonTask" && s.run.is_none()) {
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
        if t.trigger.starts_with("CNP_") && !cnp {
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
    Ok(CFsa {
        name,
        start: state_index(&fsa.start).unwrap_or(0),
        anchor: fsa.anchor.map(Vec2::from_point),
        states,
        transitions,
    })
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
                    let sub = self.relocate(sub);
                    index = self.fsas[sub].start;
                    fsa = sub;
                }
                _ => break,
            }
        }
    }

    /// The FSA to run for sub-FSA `sub`: itself, or for a task FSA with an anchor (built for
    /// tasks won at runtime), a copy moved to the place of the task the robot holds.
    fn relocate(&mut self, sub: usize) -> usize {
        // A hybrid plan keeps each pre-mission task's own FSA as `task:NAME#ID`: whoever holds
        // task ID runs that one, in place.
        let won = self.cnp.as_ref().and_then(|c| c.role.won_task()).map(|t| t.id.0);
        if let (Some(name), Some(id)) = (&self.fsas[sub].name, won) {
            let base = name.split('#').next().unwrap_or(name);
            let specific = format!("{base}#{id}");
            if let Some(i) = self.fsas.iter().position(|f| f.name.as_deref() == Some(specific.as_str())) {
                return i;
            }
        }
        let Some(anchor) = self.fsas[sub].anchor else { return sub };
        let won = self.cnp.as_ref().and_then(|c| c.role.won_task()).and_then(|t| t.location);
        let Some(at) = won.map(Vec2::from_point) else { return sub };
        let mut moved = CFsa::clone(&self.fsas[sub]);
        moved.anchor = None;
        for s in &mut moved.states {
            move_to_task(&mut s.args, anchor, at);
        }
        for t in &mut moved.transitions {
            move_to_task(&mut t.args, anchor, at);
        }
        let slot = match self.relocated.get(&sub) {
            Some(&slot) => {
                self.fsas[slot] = Arc::new(moved);
                slot
            }
            None => {
                self.fsas.push(Arc::new(moved));
                self.relocated.insert(sub, self.fsas.len() - 1);
                self.fsas.len() - 1
            }
        };
        // A sweep left part-way belongs to the task before.
        self.surveys.retain(|(f, _), _| *f != slot);
        slot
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
        if let Some(part) = &mut self.cnp {
            part.role.update(p, now);
            let inbox = comms.receive_cnp();
            part.role.handle(cnp_role::instant(now), &inbox);
            part.role.flush(&part.setup, comms, &mut part.events);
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
                    role: self.cnp.as_ref().map(|c| &c.role),
                };
                let fired = state.outgoing.iter().find_map(|&t| {
                    let tr = &fsa.transitions[t];
                    trigger::holds(tr.trigger, &tr.args, &cx).map(|f| (t, f))
                });
                if let Some((t, f)) = fired {
                    let (fsa_index, to, name) =
                        (frame.fsa, fsa.transitions[t].to, fsa.transitions[t].trigger_name.clone());
                    match f {
                        Fired::TakesNotice(i) => {
                            self.mailbox.remove(i);
                        }
                        Fired::TakesCnp(c) => {
                            if let Some(part) = &mut self.cnp {
                                part.role.consume(c);
                            }
                        }
                        Fired::Yes => {}
                    }
                    hops += 1;
                    self.enter(depth, fsa_index, to, Some(&name), now, p.position, &mut events);
                    // A state that acts once (a message, an auction) acts before it can be left:
                    // the chain stops there, its behaviour runs this tick.
                    if self.stack.last().is_some_and(|f| self.state(f).behavior.acts_once()) {
                        break 'fire;
                    }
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
        // The innermost state's behaviour. (The compiled FSA is shared: holding it by its own
        // handle lets the behaviour change the rest of the executor.)
        let depth = self.stack.len() - 1;
        let (fsa_index, index) = (self.stack[depth].fsa, self.stack[depth].state);
        let cfsa = self.fsas[fsa_index].clone();
        let state = &cfsa.states[index];
        // The task a won contract runs: the state that runs it (Run_EODTask ...), if any.
        let task_run = (depth > 0)
            .then(|| {
                let parent = self.state(&self.stack[depth - 1]);
                RunTask::task_of(&parent.behavior_name).map(String::from).or_else(|| {
                    // A task FSA a hybrid plan runs with StartSubMission: `task:NAME#ID`.
                    let name = self.fsas[self.stack[depth].fsa].name.as_deref()?;
                    name.parse::<TaskFsaName>().ok().map(|n| n.task)
                })
            })
            .flatten()
            .filter(|_| self.cnp.is_some());
        if let (BehaviorKind::Cnp(b), false) = (state.behavior, self.stack[depth].local.acted) {
            self.stack[depth].local.acted = true;
            self.stack[depth].local.acted_at = now;
            self.cnp_behavior(b, &state.args, now, p);
        }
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
        let mut task_ended = state.dead_end;
        let mut command = command;
        if task_run.is_some() {
            // A task run for a contract ends the task, not the robot's mission.
            let before = command.actions.len();
            command.actions.retain(|a| !matches!(a, Action::TerminateRobot | Action::TerminateMission));
            task_ended |= command.actions.len() < before;
        }
        for a in &command.actions {
            events.push(Event::Action(a.clone()));
            if matches!(a, Action::TerminateRobot | Action::TerminateMission) {
                self.finished = true;
            }
        }
        // A task whose FSA closed on its target and has been searching for it since, too long.
        if let Some(task) = &task_run {
            let closing = matches!(
                state.behavior,
                BehaviorKind::Follow
                    | BehaviorKind::Intercept
                    | BehaviorKind::StayWith
                    | BehaviorKind::MoveToward
            );
            let searching = matches!(state.behavior, BehaviorKind::LookFor | BehaviorKind::Wander);
            let run = &mut self.stack[depth - 1].local;
            if closing {
                run.target_held = true;
                run.lost_since = None;
            } else if searching && run.target_held {
                let since = *run.lost_since.get_or_insert(now);
                if now - since >= LOST_TARGET_AFTER - 1e-9 && !run.task_reported {
                    run.task_reported = true;
                    if let Some(part) = &mut self.cnp {
                        part.lost_target = true;
                    }
                    self.mailbox.push(Notice {
                        from: self.robot.clone(),
                        text: TaskNotice::reneged(task).to_string(),
                        object: None,
                    });
                }
            }
        }
        if let Some(task) = task_run.filter(|_| task_ended) {
            let frame = &mut self.stack[depth];
            if !frame.local.task_reported {
                frame.local.task_reported = true;
                // What the won-task sub-FSA (MissionLab's subfsa_run_won_task) waits for.
                self.mailbox.push(Notice {
                    from: self.robot.clone(),
                    text: TaskNotice::completed(&task).to_string(),
                    object: None,
                });
            }
        }
        if let Some(part) = &mut self.cnp {
            part.role.flush(&part.setup, comms, &mut part.events);
            events.extend(part.events.drain(..).map(Event::Cnp));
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

impl Executor {
    /// A CNP behaviour's one act on entering its state.
    fn cnp_behavior(&mut self, b: CnpBehavior, args: &Resolved, now: f64, p: &Perception) {
        let Some(part) = &mut self.cnp else { return };
        let at = cnp_role::instant(now);
        match b {
            // The bid goes out when the call for proposals comes in; progress reports go out
            // on their own while a contract is held.
            CnpBehavior::BidOnTask | CnpBehavior::NotifyWonTaskStarted => {}
            CnpBehavior::InjectTask => {
                let to = args.text("awarded_to");
                let bid = armada_cnp::Bid::external(args.num(crate::params::P::AwardedBid))
                    .or_else(|| armada_cnp::Bid::external(1.0));
                let awarded_to = match (part.setup.agents.get(to), bid) {
                    (Some(agent), Some(bid)) if !to.is_empty() => Some((*agent, bid)),
                    _ => None,
                };
                let inject = cnp_role::Inject {
                    name: args.text("task_name"),
                    task_id: args.text("task_id"),
                    constraints: args.text("task_constraints"),
                    awarded_to,
                };
                part.role.inject(at, &inject, p.position, &mut part.events);
            }
            CnpBehavior::SaveTargetLocation => {
                if let Some(o) = p.nearest(&args.objects) {
                    part.role.save_target(o.position, o.velocity, now);
                }
            }
            CnpBehavior::SaveDynConstraintsTrack => {
                if let Some(o) =
                    p.objects.iter().find(|o| !crate::world::class_is(&o.class, "friendly_robot"))
                {
                    part.role.save_target(o.position, o.velocity, now);
                }
                self.mailbox.push(Notice {
                    from: self.robot.clone(),
                    text: "Dynamic constraints saved.".into(),
                    object: None,
                });
            }
            CnpBehavior::NotifyTaskCompleted => part.role.complete(at, &mut part.events),
            CnpBehavior::NotifyTaskReneged => {
                let (needs, why) = if std::mem::take(&mut part.lost_target) {
                    (
                        armada_cnp::Requirements::default(),
                        format!("lost its target for {LOST_TARGET_AFTER:.0} s"),
                    )
                } else {
                    cnp_role::renege_needs(p, false)
                };
                part.role.renege(at, needs, why, &mut part.events);
            }
        }
    }

    /// The robot's part in the Contract Net, if it has one.
    pub fn cnp_role(&self) -> Option<&Role> {
        self.cnp.as_ref().map(|c| &c.role)
    }
}

/// Moves a task FSA's parameters from its anchor to the task's place: the anchor point
/// itself becomes the place, areas and paths move with it.
fn move_to_task(args: &mut Resolved, anchor: Vec2, at: Vec2) {
    if args.point.is_some_and(|q| q.dist(anchor) < 1e-6) {
        args.point = Some(at);
    }
    let shift = at - anchor;
    for q in &mut args.area {
        *q += shift;
    }
}

/// The sub-FSAs an FSA runs, directly or through the sub-FSAs it runs, by name.
fn sub_fsas_run<'m>(mission: &'m Mission, fsa: &'m Fsa) -> Vec<(&'m str, &'m Fsa)> {
    let mut todo: Vec<&Fsa> = vec![fsa];
    let mut seen: Vec<(&str, &Fsa)> = Vec::new();
    while let Some(f) = todo.pop() {
        for s in &f.states {
            if let Some((name, next)) = s.run.as_deref().and_then(|n| mission.sub_fsas.get_key_value(n)) {
                if !seen.iter().any(|(k, _)| *k == name.as_str()) {
                    seen.push((name.as_str(), next));
                    todo.push(next);
                }
            }
        }
    }
    seen
}

/// The part an FSA (with the sub-FSAs it runs) takes in the Contract Net: a leader injects
/// tasks; a bidder uses any other CNP primitive.
fn cnp_part_kind(mission: &Mission, fsa: &Fsa) -> CnpPartKind {
    let all: Vec<&Fsa> =
        std::iter::once(fsa).chain(sub_fsas_run(mission, fsa).into_iter().map(|(_, f)| f)).collect();
    let states = || all.iter().flat_map(|f| &f.states);
    if states().any(|s| s.behavior == "CNP_InjectTask") {
        CnpPartKind::Leader
    } else if states().any(|s| s.behavior.starts_with("CNP_"))
        || all.iter().flat_map(|f| &f.transitions).any(|t| t.trigger.starts_with("CNP_"))
    {
        CnpPartKind::Bidder
    } else {
        CnpPartKind::None
    }
}

/// Builds the executors of a mission's robots, validating and compiling each distinct FSA
/// once: robots with the same FSA (a runtime design's bidders, a large team) share it.
pub struct Compiler<'m> {
    mission: &'m Mission,
    /// The mission's sub-FSAs, compiled once (an error is kept until a robot runs it).
    subs: Vec<Result<Arc<CFsa>, RuntimeError>>,
    /// Robot FSAs compiled (and validated) so far: the source and its compiled form.
    cache: Vec<(Fsa, Arc<CFsa>)>,
    /// The Contract Net the robots take part in, for a runtime design.
    cnp: Option<Arc<CnpSetup>>,
}

impl<'m> Compiler<'m> {
    /// A compiler for the robots of `mission`, which must not use the CNP primitives.
    pub fn new(mission: &'m Mission) -> Compiler<'m> {
        Compiler::build(mission, None)
    }

    /// A compiler for the robots of a runtime design: those whose FSAs use the CNP primitives
    /// take their part (leader or bidder) in the Contract Net of `setup`.
    pub fn with_cnp(mission: &'m Mission, setup: Arc<CnpSetup>) -> Compiler<'m> {
        Compiler::build(mission, Some(setup))
    }

    fn build(mission: &'m Mission, cnp: Option<Arc<CnpSetup>>) -> Compiler<'m> {
        let cat = catalogue();
        let names: Vec<&String> = mission.sub_fsas.keys().collect();
        let index_of = |n: &str| names.iter().position(|k| k.as_str() == n).map(|i| i + 1);
        let subs = mission
            .sub_fsas
            .iter()
            .map(|(name, f)| compile(cat, "", Some(name.clone()), f, &index_of, cnp.is_some()).map(Arc::new))
            .collect();
        Compiler { mission, subs, cache: Vec::new(), cnp }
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
                let c = Arc::new(compile(catalogue(), robot, None, &rm.fsa, &index_of, self.cnp.is_some())?);
                self.cache.push((rm.fsa.clone(), c.clone()));
                c
            }
        };
        let run = sub_fsas_run(mission, &rm.fsa);
        let mut fsas = vec![main];
        for ((name, _), sub) in mission.sub_fsas.iter().zip(&self.subs) {
            match sub {
                Ok(c) => fsas.push(c.clone()),
                // A sub-FSA this robot never runs cannot stop it from running.
                Err(e) if run.iter().any(|(n, _)| *n == name.as_str()) => {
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
                    anchor: None,
                    states: Vec::new(),
                    transitions: Vec::new(),
                })),
            }
        }
        let cnp = match (&self.cnp, cnp_part_kind(mission, &rm.fsa)) {
            (Some(setup), kind @ (CnpPartKind::Bidder | CnpPartKind::Leader)) => {
                let role = if kind == CnpPartKind::Leader {
                    Role::leader(setup, robot)
                } else {
                    Role::bidder(setup, robot)
                };
                let role = role.ok_or_else(|| RuntimeError::Unsupported {
                    robot: robot.to_string(),
                    place: "its FSA".into(),
                    primitive: if kind == CnpPartKind::Leader { "CNP_InjectTask" } else { "CNP_BidOnTask" }
                        .into(),
                    reason: "takes part in the Contract Net, but the team has no such robot to bid with"
                        .into(),
                })?;
                Some(Box::new(CnpPart { setup: setup.clone(), role, events: Vec::new(), lost_target: false }))
            }
            _ => None,
        };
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
            cnp,
            relocated: BTreeMap::new(),
        })
    }
}
