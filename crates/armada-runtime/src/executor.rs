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
use crate::cnp_role::{self, Award, CnpEvent, CnpSetup, RenegeCause, Role};
use crate::geom::Vec2;
use crate::memory::{Route, StateMemory};
use crate::params::{P, Resolved};
use crate::trigger::{self, Fired, TriggerCtx, TriggerKind};
use crate::world::{Action, Body, Command, Comms, Interest, Notice, Perception};
use armada_mission::catalogue::{Catalogue, catalogue};
use armada_mission::fsa::{Fsa, Mission, RobotMission, State, Transition};
use armada_mission::names::{RunTask, TaskFsaName, TaskNotice};
use armada_mission::validate::{Diagnostic, Severity, has_errors, validate_mission};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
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
    /// The robot's part of the mission (its FSA, the sub-FSAs and the globals) does not
    /// validate: every diagnostic, warnings included.
    #[error("the mission is not valid ({} errors); first: {}", .0.iter().filter(|d| d.severity == Severity::Error).count(), .0.first().map(|d| d.to_string()).unwrap_or_default())]
    Invalid(Vec<Diagnostic>),
    /// A state or transition uses a primitive this executor cannot run as configured.
    #[error("robot \"{robot}\", {place}: {primitive} {reason}")]
    Unsupported {
        /// The robot whose executor was asked for.
        robot: String,
        /// Where the primitive is: `state "ID"` or `transition "FROM" -TRIGGER-> "TO"`, after
        /// `sub-FSA "NAME", ` for one in a sub-FSA.
        place: String,
        /// The behaviour or trigger, as the mission names it.
        primitive: String,
        /// What running it needs, worded to follow the primitive's name.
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
        /// The state's id in its FSA.
        state: String,
        /// The state's behaviour, as the mission names it.
        behavior: String,
        /// The trigger that fired, or none for a start state (the robot's, or a sub-FSA's
        /// entered with its parent).
        trigger: Option<String>,
    },
    /// The robot took an action.
    Action(Action),
    /// The robot broadcast a notice.
    Broadcast(Notice),
    /// The robot's mission ended.
    Finished {
        /// The innermost state it ended in.
        state: String,
    },
    /// Something happened in the robot's part of the Contract Net.
    Cnp(CnpEvent),
    /// Transitions kept firing and the tick stopped them.
    HopLimit {
        /// The innermost state it stopped in.
        state: String,
    },
}

/// A state of one of the executor's compiled FSAs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct StateRef {
    /// The FSA's index in the executor's `fsas`.
    fsa: usize,
    /// The state's index in that FSA's `states`.
    state: usize,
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

/// What the executor watches in a frame of a won task's run. The task's end is reported once
/// per entry: a renege on the frame of the state that runs the task, a completion on the
/// frame of the task FSA's state that ends it.
#[derive(Debug, Clone, Default)]
struct TaskRunWatch {
    /// Whether the task's end has been posted.
    reported: bool,
    /// Whether the task's FSA has been in a state that closes on its target.
    target_held: bool,
    /// Since when (mission seconds) it has been searching again after closing on its target.
    lost_since: Option<f64>,
}

/// One FSA being run: which, in which state, and the state's memory.
#[derive(Debug, Clone)]
struct Frame {
    at: StateRef,
    memory: StateMemory,
    task: TaskRunWatch,
}

/// Runs one robot's FSA. Call [`Executor::tick`] once per tick; all its randomness comes from
/// the seed it was built with.
pub struct Executor {
    robot: String,
    /// The robot's FSA (index 0) and the sub-FSAs of the mission, compiled (and shared with
    /// every robot whose FSA is the same).
    fsas: Vec<Arc<CFsa>>,
    globals: Globals,
    rng: ChaCha8Rng,
    stack: Vec<Frame>,
    /// Notices received (and posted by the robot's own task runs) not yet taken by a Notified
    /// transition, oldest first.
    mailbox: Vec<Notice>,
    finished: bool,
    /// The perception buffer the body fills each tick (kept to reuse its memory).
    perception: Perception,
    /// The interest the perception is asked for (rebuilt each tick, memory kept).
    interest: Interest,
    /// Surveys left part-way, by state: the lanes still to sweep, starting with the point
    /// where the robot left them. Re-entering the state resumes the sweep rather than starting
    /// it over.
    surveys: BTreeMap<StateRef, Vec<Vec2>>,
    /// The robot's part in the runtime Contract Net, if its FSA takes one.
    cnp: Option<Box<CnpPart>>,
    /// For each anchored task FSA, the slot in `fsas` where its copy moved to the won task's
    /// place is kept (one slot per task FSA, reused by each task won).
    relocated: BTreeMap<usize, usize>,
    /// For a robot that may succeed the leader (the mission's `successors`), the leader's FSA,
    /// compiled: it replaces the robot's own when the robot takes over.
    lead_fsa: Option<Arc<CFsa>>,
}

/// A robot's part in the runtime Contract Net.
struct CnpPart {
    setup: Arc<CnpSetup>,
    role: Role,
    /// What happened in it this tick, for the tick's events.
    events: Vec<CnpEvent>,
    /// Whether the won task is being given up because its target was lost.
    lost_target: bool,
    /// Who leads now, as far as this robot knows: [`CnpSetup::leader_after`] the robots gone.
    leader: Option<String>,
    /// The robots whose liveliness has gone, by id, sorted.
    gone: Vec<String>,
}

/// Which part a robot's FSA takes in the Contract Net.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CnpPartKind {
    None,
    Bidder,
    Leader,
}

/// A primitive the executor cannot run, as the error says it.
fn unsupported(robot: &str, place: String, primitive: &str, reason: &str) -> RuntimeError {
    RuntimeError::Unsupported {
        robot: robot.to_string(),
        place,
        primitive: primitive.to_string(),
        reason: reason.to_string(),
    }
}

/// The index in an executor's `fsas` of the mission's sub-FSA `name` (the robot's own FSA is
/// index 0, the sub-FSAs follow in name order).
fn sub_fsa_index(mission: &Mission, name: &str) -> Option<usize> {
    mission.sub_fsas.keys().position(|k| k == name).map(|i| i + 1)
}

/// Compiles one FSA of `mission` for `robot` (`""` for a sub-FSA, compiled once for all);
/// `cnp` says whether the robots have a Contract Net role.
fn compile(
    mission: &Mission,
    robot: &str,
    name: Option<String>,
    fsa: &Fsa,
    cnp: bool,
) -> Result<CFsa, RuntimeError> {
    let cat = catalogue();
    let mut states = Vec::with_capacity(fsa.states.len());
    for s in &fsa.states {
        states.push(compile_state(cat, mission, robot, fsa, s, cnp)?);
    }
    let mut transitions = Vec::with_capacity(fsa.transitions.len());
    for t in &fsa.transitions {
        transitions.push(compile_transition(cat, robot, fsa, t, cnp)?);
    }
    settle_interests(&mut states, &transitions);
    Ok(CFsa {
        name,
        start: state_index(fsa, &fsa.start),
        anchor: fsa.anchor.map(Vec2::from_point),
        states,
        transitions,
    })
}

/// The index of state `id` in `fsa`. Validation guarantees it exists.
fn state_index(fsa: &Fsa, id: &str) -> usize {
    fsa.states.iter().position(|s| s.id == id).unwrap_or(0)
}

fn compile_state(
    cat: &Catalogue,
    mission: &Mission,
    robot: &str,
    fsa: &Fsa,
    s: &State,
    cnp: bool,
) -> Result<CState, RuntimeError> {
    let place = format!("state \"{}\"", s.id);
    let cnp_part = s.behavior.starts_with("CNP_") && s.behavior != "CNP_ExecuteWonTask";
    if (cnp_part && !cnp) || (s.behavior == "CNP_ExecuteWonTask" && s.run.is_none()) {
        return Err(unsupported(
            robot,
            place,
            &s.behavior,
            "takes part in a Contract Net auction, which needs the runtime design's CNP role",
        ));
    }
    let prim = cat.behavior(&s.behavior);
    let (Some(prim), Some(kind)) = (prim, prim.and_then(BehaviorKind::of)) else {
        return Err(unsupported(robot, place, &s.behavior, "is not one the runtime runs"));
    };
    if prim.assemblage && s.run.is_none() {
        return Err(unsupported(
            robot,
            place,
            &s.behavior,
            "runs a task's FSA: give the state a sub-FSA with `run`",
        ));
    }
    let outgoing: Vec<usize> =
        fsa.transitions.iter().enumerate().filter(|(_, t)| t.from == s.id).map(|(i, _)| i).collect();
    Ok(CState {
        id: s.id.clone(),
        behavior_name: s.behavior.clone(),
        behavior: kind,
        args: Resolved::new(prim, &s.params),
        run: s.run.as_deref().and_then(|n| sub_fsa_index(mission, n)),
        dead_end: outgoing.is_empty() && prim.terminal,
        outgoing,
        interest: Interest::default(),
        history_window: None,
    })
}

fn compile_transition(
    cat: &Catalogue,
    robot: &str,
    fsa: &Fsa,
    t: &Transition,
    cnp: bool,
) -> Result<CTransition, RuntimeError> {
    let place = format!("transition \"{}\" -{}-> \"{}\"", t.from, t.trigger, t.to);
    if t.trigger.starts_with("CNP_") && !cnp {
        return Err(unsupported(
            robot,
            place,
            &t.trigger,
            "watches a Contract Net auction, which needs the runtime design's CNP role",
        ));
    }
    let (Some(prim), Some(kind)) = (cat.trigger(&t.trigger), TriggerKind::of(&t.trigger)) else {
        return Err(unsupported(robot, place, &t.trigger, "is not one the runtime evaluates"));
    };
    Ok(CTransition {
        to: state_index(fsa, &t.to),
        trigger_name: t.trigger.clone(),
        trigger: kind,
        args: Resolved::new(prim, &t.params),
    })
}

/// Each state's interest and NoProgress window: its own needs and its transitions', then
/// those of the states one transition away, so a state just entered has what it needs from
/// the perception taken before the transition.
fn settle_interests(states: &mut [CState], transitions: &[CTransition]) {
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
            .map(|&t| transitions[t].args.num(P::Delay))
            .reduce(f64::max);
    }
    for (k, s) in states.iter_mut().enumerate() {
        let mut i = own[k].clone();
        for &t in &s.outgoing {
            i.merge(&own[transitions[t].to]);
        }
        s.interest = i;
    }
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
        B::MoveAway => i.add(&args.objects, args.num(P::AvoidObjectsSphere) * 1.5),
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
        T::Near | T::AwayFrom => i.add(&args.objects, args.num(P::Distance)),
        _ => {}
    }
    i
}

/// A transition whose trigger holds.
struct Firing {
    /// The state it enters.
    to: StateRef,
    trigger_name: String,
    fired: Fired,
}

impl Executor {
    /// An executor for `robot`'s FSA in `mission`, with its random source seeded by `seed`.
    /// The robot's FSA and the sub-FSAs it runs must validate. (For a whole team, a
    /// [`Compiler`] shares the work and the compiled FSAs between robots.)
    pub fn new(mission: &Mission, robot: &str, seed: u64) -> Result<Executor, RuntimeError> {
        Compiler::new(mission).executor(robot, seed)
    }

    /// The robot's id, as the mission names it.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Whether its mission has ended (a Terminate, or its own FSA's dead end): every tick
    /// since holds the robot still.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    fn state(&self, f: &Frame) -> &CState {
        &self.fsas[f.at.fsa].states[f.at.state]
    }

    /// The states the robot is in, outermost first (its own FSA's, then each sub-FSA's).
    pub fn state_path(&self) -> Vec<String> {
        self.stack.iter().map(|f| self.state(f).id.clone()).collect()
    }

    /// The behaviour the robot runs now (the innermost state's).
    pub fn behavior(&self) -> Option<&str> {
        self.stack.last().map(|f| self.state(f).behavior_name.as_str())
    }

    /// The robot's part in the Contract Net, if it has one.
    pub fn cnp_role(&self) -> Option<&Role> {
        self.cnp.as_ref().map(|c| &c.role)
    }

    /// Enters state `to` at stack depth `depth` (leaving every deeper state), and the start
    /// states of the sub-FSAs it runs.
    fn enter(
        &mut self,
        depth: usize,
        to: StateRef,
        via: Option<&str>,
        now: f64,
        pos: Vec2,
        events: &mut Vec<Event>,
    ) {
        for left in self.stack.drain(depth..) {
            if let Some(route) = &left.memory.behavior.route {
                self.surveys.insert(left.at, route.rest_from(pos));
            }
        }
        let (mut at, mut via) = (to, via.map(String::from));
        loop {
            let state = &self.fsas[at.fsa].states[at.state];
            events.push(Event::Entered {
                depth: self.stack.len(),
                fsa: self.fsas[at.fsa].name.clone().unwrap_or_default(),
                state: state.id.clone(),
                behavior: state.behavior_name.clone(),
                trigger: via.take(),
            });
            let run = state.run;
            let mut memory = StateMemory::new(now, pos);
            if let Some(rest) = self.surveys.remove(&at) {
                memory.behavior.route = Some(Route::new(rest));
            }
            self.stack.push(Frame { at, memory, task: TaskRunWatch::default() });
            match run {
                Some(sub) if !self.fsas[sub].states.is_empty() => {
                    let sub = self.relocate(sub);
                    at = StateRef { fsa: sub, state: self.fsas[sub].start };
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
        self.surveys.retain(|at, _| at.fsa != slot);
        slot
    }

    /// One tick at time `now` (mission seconds, rising from tick to tick): perceive, fire
    /// transitions, run the innermost state's behaviour, act. What happened, in order.
    pub fn tick(&mut self, now: f64, body: &mut dyn Body, comms: &mut dyn Comms) -> Vec<Event> {
        // The perception buffer comes out of the executor for the tick (so the tick can borrow
        // the rest of it) and goes back after, keeping its memory.
        let mut p = std::mem::take(&mut self.perception);
        // One state's interest is used as it is; a stack of them is merged (sub-FSAs only).
        match self.stack.as_slice() {
            [] => body.perceive(&self.fsas[0].states[self.fsas[0].start].interest, &mut p),
            [only] => body.perceive(&self.state(only).interest, &mut p),
            frames => {
                let mut interest = Interest::rebuild(std::mem::take(&mut self.interest));
                for f in frames {
                    interest.merge(&self.state(f).interest);
                }
                body.perceive(&interest, &mut p);
                self.interest = interest;
            }
        }
        let events = self.step(now, &p, body, comms);
        self.perception = p;
        events
    }

    /// The tick's work on the perception taken, phase by phase.
    fn step(&mut self, now: f64, p: &Perception, body: &mut dyn Body, comms: &mut dyn Comms) -> Vec<Event> {
        let mut events = Vec::new();
        self.mailbox.extend(comms.receive());
        if self.finished {
            body.act(&Command::default());
            return events;
        }
        self.take_in_cnp(now, p, comms);
        if self.stack.is_empty() {
            let start = StateRef { fsa: 0, state: self.fsas[0].start };
            self.enter(0, start, None, now, p.position, &mut events);
        }
        for f in &mut self.stack {
            let window = self.fsas[f.at.fsa].states[f.at.state].history_window;
            f.memory.track.advance(now, p.position, window);
        }
        self.fire_transitions(now, p, &mut events);
        let command = self.run_innermost(now, p, comms, &mut events);
        self.flush_cnp(comms, &mut events);
        if !self.finished && self.stack.len() == 1 && self.state(&self.stack[0]).dead_end {
            self.finished = true;
        }
        if self.finished {
            let state = self.stack.last().map(|f| self.state(f).id.clone()).unwrap_or_default();
            events.push(Event::Finished { state });
        }
        body.act(&command);
        events
    }

    /// Brings the Contract Net role up to date: the robots lost (the failover), the robot's
    /// state, the messages that arrived and the time, and sends what that makes it send.
    fn take_in_cnp(&mut self, now: f64, p: &Perception, comms: &mut dyn Comms) {
        if let Some(part) = &mut self.cnp {
            part.role.update(p, now);
            let inbox = comms.receive_cnp();
            part.role.handle(cnp_role::instant(now), &inbox);
            part.role.flush(&part.setup, comms, &mut part.events);
        }
        // After the messages: an award that came with the news is held, and handed over (or,
        // the successor's, auctioned again).
        let lost = comms.lost_robots();
        if !lost.is_empty() {
            self.fail_over(now, lost);
        }
    }

    /// Leader failover: notes the robots `lost`; if the leader is among them, its successor
    /// ([`CnpSetup::leader_after`]) is this robot, which takes over (its FSA becomes the
    /// leader's, entered at its start this tick, and its role the leader's), or another, to
    /// which this robot hands the contract it holds with the lost leader.
    fn fail_over(&mut self, now: f64, lost: Vec<String>) {
        let Some(part) = &mut self.cnp else { return };
        for id in lost {
            if !part.gone.contains(&id) {
                part.gone.push(id);
            }
        }
        part.gone.sort();
        let next = part.setup.leader_after(&part.gone).map(String::from);
        let (Some(old), Some(new)) = (part.leader.clone(), next.clone()) else {
            part.leader = next;
            return;
        };
        part.leader = next;
        if old == new {
            return;
        }
        let took = part.role.fail_over(
            &part.setup,
            cnp_role::instant(now),
            &old,
            &new,
            &part.gone,
            &mut part.events,
        );
        if let (true, Some(lead)) = (took, self.lead_fsa.clone()) {
            self.fsas[0] = lead;
            self.stack.clear();
            self.surveys.clear();
        }
    }

    /// Sends what the tick made the Contract Net role send, and adds what happened in it to the
    /// tick's events.
    fn flush_cnp(&mut self, comms: &mut dyn Comms, events: &mut Vec<Event>) {
        if let Some(part) = &mut self.cnp {
            part.role.flush(&part.setup, comms, &mut part.events);
            events.extend(part.events.drain(..).map(Event::Cnp));
        }
    }

    /// Fires transitions until none holds, a state that acts once is entered, or [`MAX_HOPS`]
    /// have fired.
    fn fire_transitions(&mut self, now: f64, p: &Perception, events: &mut Vec<Event>) {
        let mut hops = 0;
        while self.fire_one(now, p, events) {
            hops += 1;
            // A state that acts once (a message, an auction) acts before it can be left: the
            // chain stops there, its behaviour runs this tick.
            if self.stack.last().is_some_and(|f| self.state(f).behavior.acts_once()) {
                break;
            }
            if hops >= MAX_HOPS {
                let state = self.stack.last().map(|f| self.state(f).id.clone()).unwrap_or_default();
                events.push(Event::HopLimit { state });
                break;
            }
        }
    }

    /// Fires the first transition that holds, outermost FSA first; whether one did.
    fn fire_one(&mut self, now: f64, p: &Perception, events: &mut Vec<Event>) -> bool {
        for depth in 0..self.stack.len() {
            let Some(firing) = self.firing_at(depth, now, p) else { continue };
            match firing.fired {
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
            self.enter(depth, firing.to, Some(&firing.trigger_name), now, p.position, events);
            return true;
        }
        false
    }

    /// The first of the outgoing transitions of the state at `depth` whose trigger holds.
    fn firing_at(&self, depth: usize, now: f64, p: &Perception) -> Option<Firing> {
        let frame = &self.stack[depth];
        let fsa = &self.fsas[frame.at.fsa];
        let state = &fsa.states[frame.at.state];
        let cx = TriggerCtx {
            now,
            p,
            memory: &frame.memory,
            mailbox: &self.mailbox,
            sub_done: self.stack.get(depth + 1).is_some_and(|f| self.state(f).dead_end),
            has_sub: state.run.is_some(),
            role: self.cnp_role(),
        };
        state.outgoing.iter().find_map(|&t| {
            let tr = &fsa.transitions[t];
            let fired = trigger::holds(tr.trigger, &tr.args, &cx)?;
            let to = StateRef { fsa: frame.at.fsa, state: tr.to };
            Some(Firing { to, trigger_name: tr.trigger_name.clone(), fired })
        })
    }

    /// The innermost state's tick: its one act on entry, its behaviour, and in a won task's
    /// run, the watch for a lost target and the report of the task's end. The command for the
    /// body.
    fn run_innermost(
        &mut self,
        now: f64,
        p: &Perception,
        comms: &mut dyn Comms,
        events: &mut Vec<Event>,
    ) -> Command {
        let depth = self.stack.len() - 1;
        // The compiled FSA is shared: holding it by its own handle lets the behaviour change
        // the rest of the executor.
        let at = self.stack[depth].at;
        let cfsa = self.fsas[at.fsa].clone();
        let state = &cfsa.states[at.state];
        let task_run = self.task_run(depth);
        self.act_on_entry(state, depth, now, p, comms, events);
        let mut cx = Ctx {
            now,
            p,
            args: &state.args,
            globals: self.globals,
            rng: &mut self.rng,
            memory: &mut self.stack[depth].memory,
        };
        let mut command = behavior::run(state.behavior, &mut cx);
        if !command.velocity.is_finite() {
            command.velocity = Vec2::ZERO;
        }
        let terminated = self.take_actions(&mut command, task_run.is_some(), events);
        if let Some(task) = &task_run {
            self.watch_for_lost_target(task, state.behavior, depth, now);
            if state.dead_end || terminated {
                self.report_task_completed(task, depth);
            }
        }
        command
    }

    /// The task type the state at `depth` runs for a won contract, if it does: the state that
    /// runs it is a `Run_NAME`, or its FSA is a planned task's `task:NAME#ID` (which a hybrid
    /// plan runs with StartSubMission). Only a robot with a Contract Net role runs tasks.
    fn task_run(&self, depth: usize) -> Option<String> {
        if depth == 0 || self.cnp.is_none() {
            return None;
        }
        let parent = self.state(&self.stack[depth - 1]);
        RunTask::task_of(&parent.behavior_name).map(String::from).or_else(|| {
            let name = self.fsas[self.stack[depth].at.fsa].name.as_deref()?;
            name.parse::<TaskFsaName>().ok().map(|n| n.task)
        })
    }

    /// The one act of a CNP or broadcast state, the first tick after it is entered.
    fn act_on_entry(
        &mut self,
        state: &CState,
        depth: usize,
        now: f64,
        p: &Perception,
        comms: &mut dyn Comms,
        events: &mut Vec<Event>,
    ) {
        match state.behavior {
            BehaviorKind::Cnp(b) if self.stack[depth].memory.act.take() => {
                self.cnp_behavior(b, &state.args, now, p)
            }
            BehaviorKind::Broadcast if self.stack[depth].memory.act.take() => {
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
                comms.broadcast(notice.clone());
                events.push(Event::Broadcast(notice));
            }
            _ => {}
        }
    }

    /// Puts the command's actions in the tick's events; a Terminate ends the robot's mission.
    /// In a won task's run (`task_run`) a Terminate ends the task instead and is dropped from
    /// the command: whether one was.
    fn take_actions(&mut self, command: &mut Command, task_run: bool, events: &mut Vec<Event>) -> bool {
        let ends = |a: &Action| matches!(a, Action::TerminateRobot | Action::TerminateMission);
        let mut terminated = false;
        if task_run {
            let before = command.actions.len();
            command.actions.retain(|a| !ends(a));
            terminated = command.actions.len() < before;
        }
        for a in &command.actions {
            events.push(Event::Action(a.clone()));
            if ends(a) {
                self.finished = true;
            }
        }
        terminated
    }

    /// Gives up a won task whose FSA closed on its target and has searched for it since for
    /// [`LOST_TARGET_AFTER`]: `NAME reneged.` to the robot's own mailbox, and the renege's
    /// reason to its CNP role.
    fn watch_for_lost_target(&mut self, task: &str, behavior: BehaviorKind, depth: usize, now: f64) {
        use BehaviorKind as B;
        let closing = matches!(behavior, B::Follow | B::Intercept | B::StayWith | B::MoveToward);
        let searching = matches!(behavior, B::LookFor | B::Wander);
        let watch = &mut self.stack[depth - 1].task;
        if closing {
            watch.target_held = true;
            watch.lost_since = None;
        } else if searching && watch.target_held {
            let since = *watch.lost_since.get_or_insert(now);
            if now - since >= LOST_TARGET_AFTER - 1e-9 && !watch.reported {
                watch.reported = true;
                if let Some(part) = &mut self.cnp {
                    part.lost_target = true;
                }
                self.post(TaskNotice::reneged(task).to_string());
            }
        }
    }

    /// Posts `NAME completed.` to the robot's own mailbox, once per entry of the state at
    /// `depth`: what the won-task sub-FSA (MissionLab's subfsa_run_won_task) waits for.
    fn report_task_completed(&mut self, task: &str, depth: usize) {
        let watch = &mut self.stack[depth].task;
        if !watch.reported {
            watch.reported = true;
            self.post(TaskNotice::completed(task).to_string());
        }
    }

    /// Puts a notice from the robot itself in its own mailbox, for its own Notified
    /// transitions (not broadcast).
    fn post(&mut self, text: String) {
        self.mailbox.push(Notice { from: self.robot.clone(), text, object: None });
    }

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
                let awarded_to =
                    match (part.setup.agents.get(to), cnp_role::outside_bid(args.num(P::AwardedBid))) {
                        (Some(agent), Some(bid)) if !to.is_empty() => Some(Award { contractor: *agent, bid }),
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
                self.post("Dynamic constraints saved.".into());
            }
            CnpBehavior::NotifyTaskCompleted => part.role.complete(at),
            CnpBehavior::NotifyTaskReneged => {
                let cause = if std::mem::take(&mut part.lost_target) {
                    RenegeCause {
                        needs: armada_cnp::Requirements::default(),
                        reason: format!("lost its target for {LOST_TARGET_AFTER:.0} s"),
                    }
                } else {
                    cnp_role::renege_needs(p, false)
                };
                part.role.renege(at, cause, &mut part.events);
            }
        }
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
fn sub_fsas_run<'m>(mission: &'m Mission, fsa: &'m Fsa) -> BTreeMap<&'m str, &'m Fsa> {
    let mut todo: Vec<&Fsa> = vec![fsa];
    let mut seen: BTreeMap<&str, &Fsa> = BTreeMap::new();
    while let Some(f) = todo.pop() {
        for s in &f.states {
            if let Some((name, next)) = s.run.as_deref().and_then(|n| mission.sub_fsas.get_key_value(n)) {
                if !seen.contains_key(name.as_str()) {
                    seen.insert(name.as_str(), next);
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
    let all: Vec<&Fsa> = std::iter::once(fsa).chain(sub_fsas_run(mission, fsa).into_values()).collect();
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

/// A robot FSA the compiler has validated and compiled.
struct CompiledFsa {
    source: Fsa,
    compiled: Arc<CFsa>,
}

/// Builds the executors of a mission's robots, validating and compiling each distinct FSA
/// once: robots with the same FSA (a runtime design's bidders, a large team) share it.
pub struct Compiler<'m> {
    mission: &'m Mission,
    /// The mission's sub-FSAs, compiled once (an error is kept until a robot runs it).
    subs: Vec<Result<Arc<CFsa>, RuntimeError>>,
    /// Robot FSAs compiled (and validated) so far.
    cache: Vec<CompiledFsa>,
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
        let subs = mission
            .sub_fsas
            .iter()
            .map(|(name, f)| compile(mission, "", Some(name.clone()), f, cnp.is_some()).map(Arc::new))
            .collect();
        Compiler { mission, subs, cache: Vec::new(), cnp }
    }

    /// The executor of `robot`, its random source seeded by `seed`.
    pub fn executor(&mut self, robot: &str, seed: u64) -> Result<Executor, RuntimeError> {
        let mission = self.mission;
        let rm = mission.robot(robot).ok_or_else(|| RuntimeError::UnknownRobot(robot.to_string()))?;
        let main = self.robot_fsa(rm)?;
        let fsas = self.fsas_of(robot, main, &rm.fsa)?;
        let cnp = self.cnp_part(robot, &rm.fsa)?;
        let lead_fsa = self.lead_fsa(robot)?;
        Ok(Executor {
            robot: robot.to_string(),
            fsas,
            globals: Globals::of(mission),
            rng: ChaCha8Rng::seed_from_u64(seed),
            stack: Vec::new(),
            mailbox: Vec::new(),
            finished: false,
            perception: Perception::default(),
            interest: Interest::default(),
            surveys: BTreeMap::new(),
            cnp,
            relocated: BTreeMap::new(),
            lead_fsa,
        })
    }

    /// The leader's FSA, compiled, for a robot that may succeed the leader.
    fn lead_fsa(&mut self, robot: &str) -> Result<Option<Arc<CFsa>>, RuntimeError> {
        let Some(setup) = &self.cnp else { return Ok(None) };
        if !setup.successors.iter().any(|s| s == robot) {
            return Ok(None);
        }
        let mission = self.mission;
        match setup.leader.as_deref().filter(|l| *l != robot).and_then(|l| mission.robot(l)) {
            Some(rm) => self.robot_fsa(rm).map(Some),
            None => Ok(None),
        }
    }

    /// The robot's own FSA, compiled: from the cache, or validated and compiled now.
    fn robot_fsa(&mut self, rm: &RobotMission) -> Result<Arc<CFsa>, RuntimeError> {
        if let Some(c) = self.cache.iter().find(|c| c.source == rm.fsa) {
            return Ok(c.compiled.clone());
        }
        let mission = self.mission;
        // Validate this robot's part only (its FSA with the sub-FSAs and globals), so that
        // building a team's executors costs in proportion to the team.
        let mut own = Mission::new(mission.name.clone());
        own.globals = mission.globals.clone();
        own.sub_fsas = mission.sub_fsas.clone();
        own.robots.push(rm.clone());
        let diagnostics = validate_mission(&own);
        if has_errors(&diagnostics) {
            return Err(RuntimeError::Invalid(diagnostics));
        }
        let compiled = Arc::new(compile(mission, &rm.id, None, &rm.fsa, self.cnp.is_some())?);
        self.cache.push(CompiledFsa { source: rm.fsa.clone(), compiled: compiled.clone() });
        Ok(compiled)
    }

    /// The executor's FSAs: the robot's own, then every sub-FSA of the mission by name (one
    /// that does not compile stands as an empty FSA, unless the robot runs it).
    fn fsas_of(&self, robot: &str, main: Arc<CFsa>, fsa: &Fsa) -> Result<Vec<Arc<CFsa>>, RuntimeError> {
        let run = sub_fsas_run(self.mission, fsa);
        let mut fsas = vec![main];
        for ((name, _), sub) in self.mission.sub_fsas.iter().zip(&self.subs) {
            match sub {
                Ok(c) => fsas.push(c.clone()),
                // A sub-FSA this robot never runs cannot stop it from running.
                Err(e) if run.contains_key(name.as_str()) => {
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
        Ok(fsas)
    }

    /// The robot's part in the Contract Net, for a runtime design whose FSA for it takes one.
    fn cnp_part(&self, robot: &str, fsa: &Fsa) -> Result<Option<Box<CnpPart>>, RuntimeError> {
        let Some(setup) = &self.cnp else { return Ok(None) };
        let (role, primitive) = match cnp_part_kind(self.mission, fsa) {
            CnpPartKind::Leader => (Role::leader(setup, robot), "CNP_InjectTask"),
            CnpPartKind::Bidder => (Role::bidder(setup, robot), "CNP_BidOnTask"),
            CnpPartKind::None => return Ok(None),
        };
        let role = role.ok_or_else(|| {
            unsupported(
                robot,
                "its FSA".into(),
                primitive,
                "takes part in the Contract Net, but the team has no such robot to bid with",
            )
        })?;
        Ok(Some(Box::new(CnpPart {
            setup: setup.clone(),
            role,
            events: Vec::new(),
            lost_target: false,
            leader: setup.leader.clone(),
            gone: Vec::new(),
        })))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

    use super::*;
    use crate::world::Mailbox;

    /// A point-mass body that sees nothing and goes where it is told, `DT` seconds a tick.
    struct PointMass {
        position: Vec2,
    }

    const DT: f64 = 0.1;

    impl Body for PointMass {
        fn perceive(&mut self, _interest: &Interest, into: &mut Perception) {
            *into = Perception {
                dt: DT,
                position: self.position,
                max_speed: 5.0,
                fuel: 1.0,
                ..Perception::default()
            };
        }
        fn act(&mut self, command: &Command) {
            self.position += command.velocity * DT;
        }
    }

    fn mission(robot_toml: &str) -> Mission {
        let text = format!("kind = \"mission\"\nname = \"t\"\n\n[[robot]]\nid = \"r\"\n\n{robot_toml}");
        Mission::from_toml(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
    }

    /// `[robot.fsa]` with the states (`ID = "BEHAVIOR"`) and transitions (`FROM > TO: TRIGGER`).
    fn fsa_toml(prefix: &str, states: &[(&str, &str)], transitions: &[(&str, &str, &str)]) -> String {
        let (start, _) = states[0];
        let mut out = format!("[{prefix}]\nstart = \"{start}\"\n");
        for (id, behavior) in states {
            out += &format!("[[{prefix}.state]]\nid = \"{id}\"\nbehavior = \"{behavior}\"\n");
        }
        for (from, to, trigger) in transitions {
            out += &format!(
                "[[{prefix}.transition]]\nfrom = \"{from}\"\nto = \"{to}\"\ntrigger = \"{trigger}\"\n"
            );
        }
        out
    }

    fn entered(events: &[Event]) -> Vec<String> {
        events
            .iter()
            .filter_map(|e| if let Event::Entered { state, .. } = e { Some(state.clone()) } else { None })
            .collect()
    }

    fn tick(exec: &mut Executor, t: f64) -> Vec<Event> {
        exec.tick(t, &mut PointMass { position: Vec2::ZERO }, &mut Mailbox::default())
    }

    #[test]
    fn an_immediate_chain_stops_at_the_hop_limit() {
        let ids: Vec<String> = (0..=40).map(|k| format!("S{k}")).collect();
        // The last one ends the mission: every other state needs a way out.
        let states: Vec<(&str, &str)> =
            ids.iter().map(|id| (id.as_str(), if id == "S40" { "Stop" } else { "Wander" })).collect();
        let hops: Vec<(&str, &str, &str)> =
            ids.windows(2).map(|w| (w[0].as_str(), w[1].as_str(), "Immediate")).collect();
        let mut exec = Executor::new(&mission(&fsa_toml("robot.fsa", &states, &hops)), "r", 1).unwrap();
        let events = tick(&mut exec, 0.0);
        assert_eq!(entered(&events).len(), 1 + MAX_HOPS, "the start state, then the hops");
        assert_eq!(
            events.iter().filter(|e| matches!(e, Event::HopLimit { state } if state == "S32")).count(),
            1
        );
        let events = tick(&mut exec, DT);
        assert_eq!(entered(&events).last().map(String::as_str), Some("S40"), "the chain goes on next tick");
        assert!(!events.iter().any(|e| matches!(e, Event::HopLimit { .. })));
    }

    #[test]
    fn a_state_that_acts_once_stops_the_chain_until_it_has_acted() {
        let fsa = fsa_toml(
            "robot.fsa",
            &[("A", "Stop"), ("Tell", "NotifyRobots"), ("C", "Stop")],
            &[("A", "Tell", "Immediate"), ("Tell", "C", "Immediate")],
        );
        let mut exec = Executor::new(&mission(&fsa), "r", 1).unwrap();
        let mut radio = Mailbox::default();
        let mut body = PointMass { position: Vec2::ZERO };
        let first = exec.tick(0.0, &mut body, &mut radio);
        assert_eq!(entered(&first), ["A", "Tell"]);
        assert_eq!(radio.outbox.len(), 1, "it broadcast in the tick it was entered");
        let second = exec.tick(DT, &mut body, &mut radio);
        assert_eq!(entered(&second), ["C"]);
        assert_eq!(radio.outbox.len(), 1, "once");
    }

    #[test]
    fn an_outer_transition_preempts_the_sub_fsa_it_runs() {
        let mut text = fsa_toml("robot.fsa", &[("Work", "StartSubMission"), ("Home", "Stop")], &[]);
        text += "[[robot.fsa.transition]]\nfrom = \"Work\"\nto = \"Home\"\ntrigger = \"Wait\"\nparams = { Delay = 1.0 }\n";
        text = text
            .replace("behavior = \"StartSubMission\"", "behavior = \"StartSubMission\"\nrun = \"errand\"");
        text += &fsa_toml("sub_fsa.errand", &[("Go", "Stop"), ("There", "Stop")], &[]);
        text += "[[sub_fsa.errand.transition]]\nfrom = \"Go\"\nto = \"There\"\ntrigger = \"Wait\"\nparams = { Delay = 1.0 }\n";
        let mut exec = Executor::new(&mission(&text), "r", 1).unwrap();
        assert_eq!(entered(&tick(&mut exec, 0.0)), ["Work", "Go"]);
        assert_eq!(exec.state_path(), ["Work", "Go"]);
        assert_eq!(entered(&tick(&mut exec, 1.0)), ["Home"], "both hold; the parent's fires first");
        assert_eq!(exec.state_path(), ["Home"]);
    }

    #[test]
    fn a_state_that_runs_a_task_without_a_sub_fsa_is_refused_naming_it() {
        for (behavior, reason) in [
            ("Run_EODTask", "runs a task's FSA: give the state a sub-FSA with `run`"),
            ("StartSubMission", "runs a task's FSA: give the state a sub-FSA with `run`"),
            (
                "CNP_ExecuteWonTask",
                "takes part in a Contract Net auction, which needs the runtime design's CNP role",
            ),
        ] {
            // Compiled without validation, which would refuse it first.
            let m = mission(&fsa_toml("robot.fsa", &[("Go", behavior)], &[]));
            let err = compile(&m, "r", None, &m.robots[0].fsa, true).err().unwrap();
            assert_eq!(err, unsupported("r", "state \"Go\"".into(), behavior, reason));
        }
    }

    #[test]
    fn a_state_perceives_what_the_states_one_transition_away_need() {
        let mut text = fsa_toml(
            "robot.fsa",
            &[("A", "Stop"), ("B", "MoveToward"), ("C", "MoveAway")],
            &[("A", "B", "Immediate"), ("B", "C", "Immediate")],
        );
        text = text.replace(
            "behavior = \"MoveToward\"",
            "behavior = \"MoveToward\"\nparams = { Objects = \"Mines\" }",
        );
        text = text.replace(
            "behavior = \"MoveAway\"",
            "behavior = \"MoveAway\"\nparams = { Objects = \"Enemies\", avoid_objects_sphere = 10.0 }",
        );
        let m = mission(&text);
        let c = compile(&m, "r", None, &m.robots[0].fsa, false).unwrap();
        assert_eq!(c.states[0].interest.radius("Mine"), Some(f64::INFINITY), "B is one transition away");
        assert_eq!(c.states[0].interest.radius("Enemy"), None, "C is two");
        assert_eq!(
            c.states[1].interest.radius("Enemy"),
            Some(15.0),
            "a sphere Aggressiveness may widen by half"
        );
    }

    #[test]
    fn only_a_state_with_no_progress_remembers_its_positions_and_as_far_back_as_its_longest_window() {
        let mut text =
            fsa_toml("robot.fsa", &[("A", "Wander"), ("B", "Stop"), ("C", "Stop")], &[("B", "C", "Wait")]);
        for (to, delay) in [("B", 5.0), ("C", 9.0)] {
            text += &format!(
                "[[robot.fsa.transition]]\nfrom = \"A\"\nto = \"{to}\"\ntrigger = \"NoProgress\"\nparams = {{ Delay = {delay:.1} }}\n"
            );
        }
        let m = mission(&text);
        let c = compile(&m, "r", None, &m.robots[0].fsa, false).unwrap();
        assert_eq!(c.states[0].history_window, Some(9.0));
        assert_eq!(c.states[1].history_window, None);
    }

    #[test]
    fn a_survey_left_part_way_is_kept_from_where_the_robot_left_it() {
        let mut text = fsa_toml("robot.fsa", &[("Sweep", "Survey"), ("Pause", "Stop")], &[]);
        text = text.replace(
            "behavior = \"Survey\"",
            "behavior = \"Survey\"\nparams = { Area = [[0, 0], [60, 0], [60, 30], [0, 30]], lane_spacing = 20.0 }",
        );
        text += "[[robot.fsa.transition]]\nfrom = \"Sweep\"\nto = \"Pause\"\ntrigger = \"Wait\"\nparams = { Delay = 1.0 }\n";
        let mut exec = Executor::new(&mission(&text), "r", 1).unwrap();
        let (mut body, mut radio) = (PointMass { position: Vec2::ZERO }, Mailbox::default());
        for k in 0..=10 {
            exec.tick(f64::from(k) * DT, &mut body, &mut radio);
        }
        assert_eq!(exec.state_path(), ["Pause"]);
        let rest = &exec.surveys[&StateRef { fsa: 0, state: 0 }];
        assert_eq!(rest[0], body.position, "it starts where the robot left it (still since)");
        assert_eq!(rest.len(), 1 + 6, "the robot's place, then the three lanes' six ends not reached");
    }

    /// An executor running errand's Chase state inside Work, the stack two deep.
    fn running_a_task(chase: &str) -> Executor {
        let mut text = fsa_toml(
            "robot.fsa",
            &[("Work", "StartSubMission"), ("Done", "Stop")],
            &[("Work", "Done", "Never")],
        );
        text = text
            .replace("behavior = \"StartSubMission\"", "behavior = \"StartSubMission\"\nrun = \"errand\"");
        text +=
            &fsa_toml("sub_fsa.errand", &[("Chase", chase), ("End", "Stop")], &[("Chase", "End", "Never")]);
        let mut exec = Executor::new(&mission(&text), "r", 1).unwrap();
        tick(&mut exec, 0.0);
        assert_eq!(exec.stack.len(), 2);
        exec
    }

    #[test]
    fn a_task_run_that_lost_its_target_for_a_minute_is_given_up_once() {
        let mut exec = running_a_task("Wander");
        let given_up =
            |exec: &Executor| exec.mailbox.iter().filter(|n| n.text == "InterceptTask reneged.").count();
        exec.watch_for_lost_target("InterceptTask", BehaviorKind::Intercept, 1, 0.0);
        exec.watch_for_lost_target("InterceptTask", BehaviorKind::LookFor, 1, 10.0);
        exec.watch_for_lost_target("InterceptTask", BehaviorKind::LookFor, 1, 69.9);
        assert_eq!(given_up(&exec), 0, "not yet a minute");
        exec.watch_for_lost_target("InterceptTask", BehaviorKind::Wander, 1, 70.0);
        assert_eq!(given_up(&exec), 1);
        exec.watch_for_lost_target("InterceptTask", BehaviorKind::Wander, 1, 200.0);
        assert_eq!(given_up(&exec), 1, "once");
        assert_eq!(exec.mailbox[0].from, "r", "to the robot's own mailbox");
    }

    #[test]
    fn a_task_run_that_closes_on_its_target_again_starts_its_minute_over() {
        let mut exec = running_a_task("Wander");
        for (behavior, t) in [
            (BehaviorKind::Follow, 0.0),
            (BehaviorKind::LookFor, 1.0),
            (BehaviorKind::StayWith, 50.0),
            (BehaviorKind::LookFor, 51.0),
            (BehaviorKind::LookFor, 110.0),
        ] {
            exec.watch_for_lost_target("TrackTask", behavior, 1, t);
        }
        assert!(exec.mailbox.is_empty(), "searching 59 s since it last held the target");
        exec.watch_for_lost_target("TrackTask", BehaviorKind::LookFor, 1, 111.0);
        assert_eq!(exec.mailbox.len(), 1);
    }

    #[test]
    fn a_task_run_that_never_held_its_target_is_not_given_up_for_searching() {
        let mut exec = running_a_task("LookFor");
        for t in [0.0, 100.0, 1000.0] {
            exec.watch_for_lost_target("ObserveTask", BehaviorKind::LookFor, 1, t);
        }
        assert!(exec.mailbox.is_empty());
    }

    #[test]
    fn a_terminate_in_a_task_run_ends_the_task_not_the_robot() {
        let mut exec = running_a_task("Wander");
        let mut events = Vec::new();
        let mut command =
            Command { velocity: Vec2::ZERO, actions: vec![Action::Drop, Action::TerminateRobot] };
        assert!(exec.take_actions(&mut command, true, &mut events));
        assert_eq!(command.actions, [Action::Drop]);
        assert_eq!(events, [Event::Action(Action::Drop)]);
        assert!(!exec.is_finished());
        let mut command = Command { velocity: Vec2::ZERO, actions: vec![Action::TerminateMission] };
        assert!(!exec.take_actions(&mut command, false, &mut events));
        assert!(exec.is_finished(), "outside a task run it ends the robot's mission");
    }

    #[test]
    fn a_task_fsa_moved_to_its_task_takes_the_anchor_to_the_place_and_shifts_its_area() {
        let mut args = Resolved::default();
        args.point = Some(Vec2::new(10.0, 10.0));
        args.area = vec![Vec2::new(0.0, 0.0), Vec2::new(20.0, 0.0)];
        move_to_task(&mut args, Vec2::new(10.0, 10.0), Vec2::new(110.0, 60.0));
        assert_eq!(args.point, Some(Vec2::new(110.0, 60.0)));
        assert_eq!(args.area, [Vec2::new(100.0, 50.0), Vec2::new(120.0, 50.0)]);
        let mut elsewhere = Resolved::default();
        elsewhere.point = Some(Vec2::new(1.0, 1.0));
        move_to_task(&mut elsewhere, Vec2::new(10.0, 10.0), Vec2::new(110.0, 60.0));
        assert_eq!(elsewhere.point, Some(Vec2::new(1.0, 1.0)), "a point other than the anchor stays");
    }

    #[test]
    fn a_sub_fsa_that_cannot_run_stops_only_the_robots_that_run_it() {
        let mut text = fsa_toml("robot.fsa", &[("Idle", "Stop")], &[]);
        text += "\n[[robot]]\nid = \"q\"\n\n";
        text += &fsa_toml(
            "robot.fsa",
            &[("Work", "StartSubMission"), ("Done", "Stop")],
            &[("Work", "Done", "Never")],
        )
        .replace("behavior = \"StartSubMission\"", "behavior = \"StartSubMission\"\nrun = \"auction\"");
        text += &fsa_toml(
            "sub_fsa.auction",
            &[("Bid", "CNP_BidOnTask"), ("End", "Stop")],
            &[("Bid", "End", "Never")],
        );
        let m = mission(&text);
        let mut compiler = Compiler::new(&m);
        assert!(compiler.executor("r", 1).is_ok());
        let err = compiler.executor("q", 1).err().unwrap();
        assert_eq!(
            err.to_string(),
            "robot \"q\", sub-FSA \"auction\", state \"Bid\": CNP_BidOnTask takes part in a Contract Net auction, which needs the runtime design's CNP role"
        );
    }

    #[test]
    fn robots_with_the_same_fsa_share_its_compiled_form() {
        let fsa = fsa_toml("robot.fsa", &[("Idle", "Stop")], &[]);
        let m = mission(&format!("{fsa}\n[[robot]]\nid = \"q\"\n\n{fsa}"));
        let mut compiler = Compiler::new(&m);
        let (r, q) = (compiler.executor("r", 1).unwrap(), compiler.executor("q", 2).unwrap());
        assert!(Arc::ptr_eq(&r.fsas[0], &q.fsas[0]));
        assert_eq!(compiler.cache.len(), 1);
    }
}
