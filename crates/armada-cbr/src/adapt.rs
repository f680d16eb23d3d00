//! Adaptation: a retrieved case made to fit the request (the paper's section II-A and IV).
//!
//! - The task's coordinates go to the case's `task_location` slots (and a `task_area` is moved
//!   to be centred on them), its via points to `waypoints` slots, each robot's deployment point
//!   to `deployment` slots, the target to `target` slots.
//! - Globals: `MaxVelocity` becomes each robot's drive cap, and the cruising and cautious
//!   speeds scale with it; `Aggressiveness`, against the value the case was written for (its
//!   own global, else the catalogue's default 0.5), scales the goal-seeking gains up and the
//!   obstacle-avoidance gains and stand-off distances down, within each parameter's range.
//! - Robots: the case's robot FSAs go to the robots given, by id. A single-robot case is
//!   duplicated for more robots, each copy's states suffixed `_1`, `_2` ...; a case with more
//!   robot FSAs than robots is trimmed.
//!
//! Every change is recorded, with its place, old and new value and reason. Pure.

use crate::case::{Case, ElementRef, FsaRef, Slot, SlotKind, SlotPlace};
use armada_mission::catalogue::{ParamType, catalogue, check_value};
use armada_mission::fsa::{Fsa, Mission, Params, RobotMission, State};
use armada_mission::request::{Request, Task};
use armada_mission::validate::{Place, PlacePart};
use armada_mission::value::{Point, Value, fmt_number};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt;

/// Gains that pull a robot toward its goal: scaled up with aggressiveness.
pub const GOAL_GAINS: &[&str] = &[
    "move_to_location_gain",
    "move_to_object_gain",
    "move_forward_gain",
    "intercept_gain",
    "follow_gain",
    "survey_gain",
];
/// Gains and distances of caution: scaled down with aggressiveness.
pub const CAUTION_PARAMS: &[&str] = &["avoid_obstacle_gain", "stand_off"];

/// A robot a case is adapted for.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotSlot {
    /// The robot's id (the team file's).
    pub id: String,
    /// Where it is deployed, for cases with a deployment slot.
    pub deployment: Option<Point>,
}

impl RobotSlot {
    /// A robot without a deployment point.
    pub fn new(id: impl Into<String>) -> RobotSlot {
        RobotSlot { id: id.into(), deployment: None }
    }

    /// A robot deployed at a point.
    pub fn at(id: impl Into<String>, deployment: Point) -> RobotSlot {
        RobotSlot { id: id.into(), deployment: Some(deployment) }
    }
}

/// What a case is adapted to.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Adaptation {
    /// The adapted mission's name (default: the case's mission name).
    pub mission_name: Option<String>,
    /// The task's map location (none: the case's task-location slots keep their values, noted).
    pub task_location: Option<Point>,
    /// The task's via points (none: the case's are kept).
    pub waypoints: Vec<Point>,
    /// The object class of the target (`Vessels`, `Mines` ...).
    pub target: Option<String>,
    /// The MaxVelocity global (map units per second): each robot's drive cap; none leaves the
    /// case's speeds.
    pub max_velocity: Option<f64>,
    /// The Aggressiveness global, from 0.1 to 1, against the value the case was written for;
    /// none leaves its gains.
    pub aggressiveness: Option<f64>,
    /// The robots, in order (none: the case's robots, ids kept).
    pub robots: Vec<RobotSlot>,
}

impl Adaptation {
    /// The adaptation for a task of a request: its location and via points, the request's
    /// MaxVelocity and Aggressiveness, and the robots given.
    pub fn for_task(request: &Request, task: &Task, robots: Vec<RobotSlot>) -> Adaptation {
        Adaptation {
            mission_name: None,
            task_location: task.location,
            waypoints: task.via.clone(),
            target: None,
            robots,
            ..Adaptation::default()
        }
        .with_globals_of(request)
    }

    /// This adaptation with the request's MaxVelocity and Aggressiveness globals.
    pub fn with_globals_of(mut self, request: &Request) -> Adaptation {
        self.max_velocity =
            request.global("MaxVelocity").and_then(|f| f.value.number()).or(self.max_velocity);
        self.aggressiveness =
            request.global("Aggressiveness").and_then(|f| f.value.number()).or(self.aggressiveness);
        self
    }
}

/// One change adaptation made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// Where: the mission's field, robot, sub-FSA, state or transition and parameter, or global.
    pub place: Place,
    /// The value before (none when there was none, or for a robot added).
    pub from: Option<String>,
    /// The value after (none for something dropped).
    pub to: Option<String>,
    /// Why, in words: what it was set to follow (`the task's location`, `MaxVelocity 10` ...).
    pub reason: String,
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.place.0.is_empty() {
            write!(f, "{}: ", self.place)?;
        }
        match (&self.from, &self.to) {
            (Some(a), Some(b)) => write!(f, "{a} -> {b}")?,
            (None, Some(b)) => write!(f, "set to {b}")?,
            (Some(a), None) => write!(f, "{a} dropped")?,
            (None, None) => {}
        }
        write!(f, " ({})", self.reason)
    }
}

/// An adapted case: the mission to run and how it came from the case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Adapted {
    /// The case it came from.
    pub case_id: String,
    /// The adapted mission: the case's template with the slots filled, the globals applied and
    /// the robots set.
    pub mission: Mission,
    /// Every change made, in order.
    pub changes: Vec<Change>,
    /// What could not be adapted and was kept as the case has it (a slot with nothing given
    /// for it).
    pub notes: Vec<String>,
}

/// Why a case could not be adapted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AdaptError {
    /// A value of the adaptation is wrong.
    #[error("{field}: {message}")]
    BadInput {
        /// Which value of the adaptation: `task_location`, `robots`, a global's name ...
        field: String,
        /// What was expected and found.
        message: String,
    },
    /// The case itself cannot be adapted (a slot names nothing).
    #[error("case \"{case}\": {message}")]
    BadCase {
        /// The case's id.
        case: String,
        /// What is wrong.
        message: String,
    },
}

fn bad(field: &str, message: impl Into<String>) -> AdaptError {
    AdaptError::BadInput { field: field.to_string(), message: message.into() }
}

fn check_point(field: &str, p: &Point) -> Result<(), AdaptError> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(bad(field, "expected a point of finite numbers"))
    }
}

fn check_inputs(a: &Adaptation) -> Result<(), AdaptError> {
    if let Some(p) = &a.task_location {
        check_point("task_location", p)?;
    }
    for p in &a.waypoints {
        check_point("waypoints", p)?;
    }
    let cat = catalogue();
    for (name, v) in [("MaxVelocity", a.max_velocity), ("Aggressiveness", a.aggressiveness)] {
        if let (Some(v), Some(spec)) = (v, cat.global(name)) {
            check_value(spec, &Value::Float(v)).map_err(|e| bad(name, e.to_string()))?;
        }
    }
    if let Some(t) = &a.target {
        let spec = cat.behavior("MoveToward").and_then(|b| b.param("Objects"));
        if let Some(spec) = spec {
            check_value(spec, &Value::Text(t.clone())).map_err(|e| bad("target", e.to_string()))?;
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    for r in &a.robots {
        if r.id.trim().is_empty() {
            return Err(bad("robots", "a robot has an empty id"));
        }
        if !seen.insert(r.id.as_str()) {
            return Err(bad("robots", format!("the robot id \"{}\" is given twice", r.id)));
        }
        if let Some(p) = &r.deployment {
            check_point(&format!("robot \"{}\" deployment", r.id), p)?;
        }
    }
    Ok(())
}

/// Rounds to nine decimals, away the noise of scaling (`0.1 * 3.0 = 0.30000000000000004`).
fn round(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

fn points_value(points: &[Point]) -> Value {
    Value::List(points.iter().map(|p| Value::point(*p)).collect())
}

fn fsa_place(mission: &Mission, at: &FsaRef) -> Place {
    match at {
        FsaRef::Robot(i) => Place(vec![PlacePart::Robot { id: mission.robots[*i].id.clone() }]),
        FsaRef::Sub(name) => Place(vec![PlacePart::SubFsa { name: name.clone() }]),
    }
}

fn element_place(fsa: &Fsa, el: ElementRef) -> PlacePart {
    match el {
        ElementRef::State(i) => {
            PlacePart::State { id: fsa.states[i].id.clone(), behavior: fsa.states[i].behavior.clone() }
        }
        ElementRef::Transition(i) => {
            let t = &fsa.transitions[i];
            PlacePart::Transition {
                number: i + 1,
                from: t.from.clone(),
                trigger: t.trigger.clone(),
                to: t.to.clone(),
            }
        }
    }
}

fn params_mut(fsa: &mut Fsa, el: ElementRef) -> &mut Params {
    match el {
        ElementRef::State(i) => &mut fsa.states[i].params,
        ElementRef::Transition(i) => &mut fsa.transitions[i].params,
    }
}

fn fsa_mut<'a>(mission: &'a mut Mission, at: &FsaRef) -> Option<&'a mut Fsa> {
    match at {
        FsaRef::Robot(i) => mission.robots.get_mut(*i).map(|r| &mut r.fsa),
        FsaRef::Sub(name) => mission.sub_fsas.get_mut(name),
    }
}

/// Suffixes every state id of an FSA (and the references to them).
fn suffix_states(fsa: &mut Fsa, suffix: &str) {
    let rename = |id: &str| format!("{id}{suffix}");
    fsa.start = rename(&fsa.start);
    for s in &mut fsa.states {
        s.id = rename(&s.id);
    }
    for t in &mut fsa.transitions {
        t.from = rename(&t.from);
        t.to = rename(&t.to);
    }
}

/// What adaptation has done so far: every change in order, and what it had to keep.
#[derive(Default)]
struct Recorder {
    changes: Vec<Change>,
    notes: Vec<String>,
}

impl Recorder {
    /// Sets `name` in `params`, recording the change at the place `at` gives if the value
    /// differs (an unchanged value is no change worth a line).
    fn put(
        &mut self,
        params: &mut Params,
        name: &str,
        value: Value,
        reason: &str,
        at: impl FnOnce() -> Place,
    ) {
        let old = params.get(name).cloned();
        if old.as_ref() == Some(&value) {
            return;
        }
        self.changes.push(Change {
            place: at(),
            from: old.map(|v| v.to_string()),
            to: Some(value.to_string()),
            reason: reason.to_string(),
        });
        params.insert(name.to_string(), value);
    }

    /// Sets a parameter of the element at `place`, recording the change if the value differs.
    fn set(&mut self, params: &mut Params, place: Place, name: &str, value: Value, reason: &str) {
        self.put(params, name, value, reason, || place.with(PlacePart::Param { name: name.to_string() }));
    }

    /// Sets a global parameter of the mission, recording the change if the value differs.
    fn global(&mut self, globals: &mut Params, name: &str, value: Value, reason: &str) {
        self.put(globals, name, value, reason, || Place(vec![PlacePart::Global { name: name.to_string() }]));
    }

    fn note(&mut self, place: Place, from: Option<String>, to: Option<String>, reason: String) {
        self.changes.push(Change { place, from, to, reason });
    }
}

/// A slot of the case with the FSA and element it names in the case's template.
struct ResolvedSlot<'c> {
    slot: &'c Slot,
    at: SlotPlace,
}

/// Adapts a case. The result's mission is the case's template with every slot filled, the
/// globals applied and the robots set; [`Adapted::changes`] says what changed.
pub fn adapt(case: &Case, a: &Adaptation) -> Result<Adapted, AdaptError> {
    check_inputs(a)?;
    let slots = resolve_slots(case)?;
    let mut rec = Recorder::default();
    let mut mission = case.mission.clone();
    rename(&mut mission, a.mission_name.as_deref(), &mut rec);
    let template_of = assign_robots(case, &mut mission, &a.robots, &mut rec)?;
    fill_slots(&mut mission, &slots, &template_of, a, &mut rec);
    if let Some(v) = a.max_velocity {
        cap_velocity(&mut mission, v, &mut rec);
    }
    if let Some(agg) = a.aggressiveness {
        apply_aggressiveness(&mut mission, &case.mission, agg, &mut rec);
    }
    count_robots(&mut mission, !a.robots.is_empty(), &mut rec);
    Ok(Adapted { case_id: case.id.clone(), mission, changes: rec.changes, notes: rec.notes })
}

/// Every slot of the case found in its template, or the case's error naming the first that
/// names nothing.
fn resolve_slots(case: &Case) -> Result<Vec<ResolvedSlot<'_>>, AdaptError> {
    case.slots
        .iter()
        .enumerate()
        .map(|(i, slot)| match slot.resolve(&case.mission) {
            Ok(at) => Ok(ResolvedSlot { slot, at }),
            Err(e) => {
                Err(AdaptError::BadCase { case: case.id.clone(), message: format!("slot {}: {e}", i + 1) })
            }
        })
        .collect()
}

/// The mission renamed, if a name other than its own is given.
fn rename(mission: &mut Mission, name: Option<&str>, rec: &mut Recorder) {
    let Some(name) = name.filter(|n| *n != mission.name) else { return };
    rec.note(
        Place(vec![PlacePart::Field { name: "name".into() }]),
        Some(format!("{:?}", mission.name)),
        Some(format!("{name:?}")),
        "the mission's name".into(),
    );
    mission.name = name.to_string();
}

/// Gives the case's robot FSAs to the robots given, duplicating a case's FSAs for more robots
/// (states suffixed `_1`, `_2` ...) and trimming the FSAs no robot gets. Returns, for each
/// robot of the result in order, the position of the template robot FSA it runs (with no
/// robots given, the case's robots each run their own).
fn assign_robots(
    case: &Case,
    mission: &mut Mission,
    robots: &[RobotSlot],
    rec: &mut Recorder,
) -> Result<Vec<usize>, AdaptError> {
    let template = &case.mission;
    let m = template.robots.len();
    if robots.is_empty() {
        return Ok((0..m).collect());
    }
    if m == 0 {
        return Err(AdaptError::BadCase {
            case: case.id.clone(),
            message: "the case has no robot FSA to give to the robots".into(),
        });
    }
    let n = robots.len();
    let template_of: Vec<usize> = (0..n).map(|k| if m == 1 { 0 } else { k % m }).collect();
    let uses = |t: usize| template_of.iter().filter(|x| **x == t).count();
    let mut copies: BTreeMap<usize, usize> = BTreeMap::new();
    let mut assigned = Vec::with_capacity(n);
    for (slot, &t) in robots.iter().zip(&template_of) {
        let tr = &template.robots[t];
        let mut rm = RobotMission { id: slot.id.clone(), ..tr.clone() };
        let copy = copies.entry(t).or_default();
        *copy += 1;
        let place = Place(vec![PlacePart::Robot { id: slot.id.clone() }]);
        if uses(t) > 1 {
            let suffix = format!("_{copy}");
            suffix_states(&mut rm.fsa, &suffix);
            rec.note(
                place,
                Some(format!("robot FSA \"{}\"", tr.id)),
                Some(format!("copy {copy}, states suffixed {suffix}")),
                format!(
                    "the case has {m} robot FSA{}, the task {n} robots: duplicated",
                    if m == 1 { "" } else { "s" }
                ),
            );
        } else if tr.id != slot.id {
            rec.note(
                place,
                Some(format!("robot \"{}\"", tr.id)),
                Some(format!("robot \"{}\"", slot.id)),
                "the robot given".into(),
            );
        }
        assigned.push(rm);
    }
    for dropped in template.robots.iter().skip(n) {
        rec.note(
            Place(vec![PlacePart::Robot { id: dropped.id.clone() }]),
            Some(format!("robot FSA \"{}\"", dropped.id)),
            None,
            format!("the case has {m} robot FSAs, the task {n} robots: trimmed"),
        );
    }
    mission.robots = assigned;
    Ok(template_of)
}

/// Fills every slot in each FSA that holds it: a robot FSA's slot in every copy of that FSA,
/// a sub-FSA's once (for the first robot given).
fn fill_slots(
    mission: &mut Mission,
    slots: &[ResolvedSlot<'_>],
    template_of: &[usize],
    a: &Adaptation,
    rec: &mut Recorder,
) {
    for resolved in slots {
        let targets: Vec<FsaRef> = match &resolved.at.fsa {
            FsaRef::Robot(t) => {
                (0..template_of.len()).filter(|k| template_of[*k] == *t).map(FsaRef::Robot).collect()
            }
            FsaRef::Sub(name) => vec![FsaRef::Sub(name.clone())],
        };
        for target in targets {
            let robot = match &target {
                FsaRef::Robot(k) => a.robots.get(*k),
                FsaRef::Sub(_) => a.robots.first(),
            };
            fill_slot(mission, resolved, &target, robot, a, rec);
        }
    }
}

/// Fills one slot in one FSA, or notes that nothing was given for it.
fn fill_slot(
    mission: &mut Mission,
    resolved: &ResolvedSlot<'_>,
    target: &FsaRef,
    robot: Option<&RobotSlot>,
    a: &Adaptation,
    rec: &mut Recorder,
) {
    let slot = resolved.slot;
    let place = fsa_place(mission, target);
    let Some(fsa) = fsa_mut(mission, target) else { return };
    let place = place.with(element_place(fsa, resolved.at.element));
    let params = params_mut(fsa, resolved.at.element);
    let (value, reason) = slot_value(slot, params, robot, a);
    match value {
        Some(v) => rec.set(params, place, &slot.param, v, reason),
        // A case names a likely target; keeping it is no surprise worth a note.
        None if slot.fill == SlotKind::Target => {}
        None => {
            let kept = params.get(&slot.param).map(|v| v.to_string()).unwrap_or_default();
            rec.notes.push(format!(
                "{}: no {} given; the case's {kept} is kept",
                place.with(PlacePart::Param { name: slot.param.clone() }),
                slot.fill.name().replace('_', " ")
            ));
        }
    }
}

/// What the adaptation puts into a slot (none: it gives nothing for it), and why.
fn slot_value(
    slot: &Slot,
    params: &Params,
    robot: Option<&RobotSlot>,
    a: &Adaptation,
) -> (Option<Value>, &'static str) {
    match slot.fill {
        SlotKind::TaskLocation => (a.task_location.map(Value::point), "the task's location"),
        SlotKind::Deployment => {
            (robot.and_then(|r| r.deployment).map(Value::point), "the robot's deployment point")
        }
        SlotKind::Waypoints => {
            ((!a.waypoints.is_empty()).then(|| points_value(&a.waypoints)), "the task's via points")
        }
        SlotKind::TaskArea => (
            a.task_location.and_then(|c| params.get(&slot.param).and_then(|v| centred(v, c))),
            "the case's area, centred on the task's location",
        ),
        SlotKind::Target => (a.target.clone().map(Value::Text), "the task's target"),
    }
}

/// MaxVelocity `v`: each robot's drive capped at it, its other speeds scaled in proportion,
/// and the global set.
fn cap_velocity(mission: &mut Mission, v: f64, rec: &mut Recorder) {
    let cat = catalogue();
    let default = |name: &str, fallback: f64| {
        cat.actuator_setting(name)
            .and_then(|s| s.default.as_ref())
            .and_then(Value::as_f64)
            .unwrap_or(fallback)
    };
    for r in &mut mission.robots {
        let place = Place(vec![PlacePart::Robot { id: r.id.clone() }]);
        let old_max =
            r.actuator.get("max_vel").and_then(Value::as_f64).unwrap_or_else(|| default("max_vel", 5.0));
        let ratio = if old_max > 0.0 { v / old_max } else { 1.0 };
        rec.set(
            &mut r.actuator,
            place.clone(),
            "max_vel",
            Value::Float(v),
            &format!("MaxVelocity {}", fmt_number(v)),
        );
        for (name, fallback) in [("base_vel", 2.5), ("cautious_vel", 0.5)] {
            let old = r.actuator.get(name).and_then(Value::as_f64).unwrap_or_else(|| default(name, fallback));
            let new = round(old * ratio);
            rec.set(
                &mut r.actuator,
                place.clone(),
                name,
                Value::Float(new),
                &format!("MaxVelocity {}: scaled by {}", fmt_number(v), fmt_number(round(ratio))),
            );
        }
    }
    rec.global(&mut mission.globals, "MaxVelocity", Value::Float(v), "the request's MaxVelocity");
}

/// The reasons recorded for gains scaled by aggressiveness.
struct GainReasons {
    /// For a goal-seeking gain scaled up.
    up: String,
    /// For a caution parameter scaled down.
    down: String,
}

/// Aggressiveness `agg`, against the value the case was written for (its own global, else the
/// catalogue's default, else 0.5): every FSA's goal-seeking gains scaled up by their ratio and
/// its caution scaled down, each within its parameter's range; and the global set.
fn apply_aggressiveness(mission: &mut Mission, template: &Mission, agg: f64, rec: &mut Recorder) {
    let written = template.globals.get("Aggressiveness").and_then(Value::as_f64).unwrap_or_else(|| {
        catalogue()
            .global("Aggressiveness")
            .and_then(|s| s.default.as_ref())
            .and_then(Value::as_f64)
            .unwrap_or(0.5)
    });
    let k = if written > 0.0 { agg / written } else { 1.0 };
    if k != 1.0 {
        let against = format!("Aggressiveness {} against {}", fmt_number(agg), fmt_number(written));
        let reasons = GainReasons {
            up: format!("{against}: goal gains x{}", fmt_number(round(k))),
            down: format!("{against}: caution /{}", fmt_number(round(k))),
        };
        let owners: Vec<FsaRef> = (0..mission.robots.len())
            .map(FsaRef::Robot)
            .chain(mission.sub_fsas.keys().cloned().map(FsaRef::Sub))
            .collect();
        for owner in owners {
            let base = fsa_place(mission, &owner);
            let Some(fsa) = fsa_mut(mission, &owner) else { continue };
            for s in &mut fsa.states {
                scale_gains(s, &base, k, &reasons, rec);
            }
        }
    }
    rec.global(&mut mission.globals, "Aggressiveness", Value::Float(agg), "the request's Aggressiveness");
}

/// A state's goal-seeking gains multiplied by `k` and its caution parameters divided by it,
/// clamped to each parameter's range (a parameter the state leaves to its default is scaled
/// from the default).
fn scale_gains(s: &mut State, base: &Place, k: f64, reasons: &GainReasons, rec: &mut Recorder) {
    let Some(prim) = catalogue().behavior(&s.behavior) else { return };
    let place = base.with(PlacePart::State { id: s.id.clone(), behavior: s.behavior.clone() });
    for spec in &prim.params {
        let up = GOAL_GAINS.contains(&spec.name.as_str());
        let down = CAUTION_PARAMS.contains(&spec.name.as_str());
        if !up && !down {
            continue;
        }
        let Some(old) = s.params.get(&spec.name).or(spec.default.as_ref()).and_then(Value::as_f64) else {
            continue;
        };
        let scaled = if up { old * k } else { old / k };
        let scaled = match spec.ty {
            ParamType::Number { min, max } => scaled.clamp(min, max),
            _ => scaled,
        };
        let reason = if up { &reasons.up } else { &reasons.down };
        rec.set(&mut s.params, place.clone(), &spec.name, Value::Float(round(scaled)), reason);
    }
}

/// NumberOfRobots set to the adapted mission's robots, when robots were given or the case
/// sets it.
fn count_robots(mission: &mut Mission, robots_given: bool, rec: &mut Recorder) {
    if robots_given || mission.globals.contains_key("NumberOfRobots") {
        let n = mission.robots.len() as i64;
        rec.global(
            &mut mission.globals,
            "NumberOfRobots",
            Value::Int(n),
            "the robots of the adapted mission",
        );
    }
}

/// The polygon moved so that its centre (the mean of its corners) is `c`.
fn centred(area: &Value, c: Point) -> Option<Value> {
    let Value::List(items) = area else { return None };
    let pts: Option<Vec<Point>> = items.iter().map(Value::as_point).collect();
    let pts = pts?;
    if pts.is_empty() {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p[0]).sum::<f64>() / n, pts.iter().map(|p| p[1]).sum::<f64>() / n);
    let moved: Vec<Point> = pts.iter().map(|p| [round(p[0] - mx + c[0]), round(p[1] - my + c[1])]).collect();
    Some(points_value(&moved))
}

/// Assembles a runtime-CNP mission (the paper's section IV-B): the leader case for the first
/// robot of `a.robots`, and the bidder case for each of the others, each adapted on its own so
/// that every bidder's FSA is the same but for its deployment point. Sub-FSAs are shared.
pub fn adapt_runtime(leader: &Case, bidder: &Case, a: &Adaptation) -> Result<Adapted, AdaptError> {
    let Some((lead, bidders)) = a.robots.split_first() else {
        return Err(bad("robots", "a runtime mission needs a leader robot (the first) and bidders"));
    };
    let one = |robot: &RobotSlot| Adaptation { robots: vec![robot.clone()], ..a.clone() };
    let mut out = adapt(leader, &one(lead))?;
    out.case_id = format!("{}+{}", leader.id, bidder.id);
    for robot in bidders {
        let b = adapt(bidder, &one(robot))?;
        for (name, fsa) in b.mission.sub_fsas {
            match out.mission.sub_fsas.get(&name) {
                Some(existing) if *existing != fsa => {
                    return Err(AdaptError::BadCase {
                        case: bidder.id.clone(),
                        message: format!(
                            "its sub-FSA \"{name}\" differs from the leader case's of the same name"
                        ),
                    });
                }
                Some(_) => {}
                None => {
                    out.mission.sub_fsas.insert(name, fsa);
                }
            }
        }
        out.mission.robots.extend(b.mission.robots);
        out.changes.extend(
            b.changes.into_iter().filter(|c| !matches!(c.place.0.first(), Some(PlacePart::Global { .. }))),
        );
        out.notes.extend(b.notes);
    }
    let n = out.mission.robots.len() as i64;
    let mut rec = Recorder { changes: std::mem::take(&mut out.changes), notes: Vec::new() };
    rec.global(&mut out.mission.globals, "NumberOfRobots", Value::Int(n), "the leader and its bidders");
    out.changes = rec.changes;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::Timestamp;

    /// Robot "a"'s FSA going to a point, the task-location slot (a slot names the first robot's
    /// FSA when it names none); [`case`] adds robot "b" going to another.
    const ONE_ROBOT: &str = r#"
kind = "case"
id = "pair"
name = "Two robots go to points"
case_kind = "task"

[[slot]]
fill = "task_location"
state = "Go"
param = "Goal_Location"

[mission]
name = "pair"

[[mission.robot]]
id = "a"
[mission.robot.fsa]
start = "Start"
[[mission.robot.fsa.state]]
id = "Start"
behavior = "Stop"
[[mission.robot.fsa.state]]
id = "Go"
behavior = "GoTo"
params = { Goal_Location = [10.0, 10.0], move_to_location_gain = 8.0 }
[[mission.robot.fsa.transition]]
from = "Start"
to = "Go"
trigger = "Immediate"
"#;

    /// Two robot FSAs, each going to its own point, the first's point the slot.
    fn case() -> Case {
        let mut case = Case::from_toml(ONE_ROBOT, Timestamp(0)).unwrap_or_else(|e| panic!("{e}"));
        let mut b = case.mission.robots[0].clone();
        b.id = "b".into();
        b.fsa.states[1].params = [("Goal_Location".to_string(), Value::point([20.0, 20.0]))].into();
        case.mission.robots.push(b);
        case
    }

    fn robots(ids: &[&str]) -> Adaptation {
        Adaptation { robots: ids.iter().map(|id| RobotSlot::new(*id)).collect(), ..Adaptation::default() }
    }

    fn run(case: &Case, a: &Adaptation) -> Adapted {
        adapt(case, a).unwrap_or_else(|e| panic!("{e}"))
    }

    fn changes(out: &Adapted) -> Vec<String> {
        out.changes.iter().map(Change::to_string).collect()
    }

    fn goal(out: &Adapted, robot: usize, state: &str) -> Option<Value> {
        out.mission.robots[robot].fsa.state(state).map(|s| s.params["Goal_Location"].clone())
    }

    fn param(out: &Adapted, state: &str, name: &str) -> Option<Value> {
        out.mission.robots[0].fsa.state(state).and_then(|s| s.params.get(name).cloned())
    }

    #[test]
    fn a_two_robot_case_is_trimmed_to_one_robot() {
        let out = run(&case(), &robots(&["x"]));
        assert_eq!(out.mission.robots.len(), 1);
        assert_eq!(out.mission.robots[0].id, "x");
        assert!(out.mission.robots[0].fsa.state("Go").is_some(), "a robot alone keeps its state ids");
        assert_eq!(
            changes(&out),
            [
                "robot \"x\": robot \"a\" -> robot \"x\" (the robot given)",
                "robot \"b\": robot FSA \"b\" dropped (the case has 2 robot FSAs, the task 1 robots: trimmed)",
                "global \"NumberOfRobots\": set to 1 (the robots of the adapted mission)",
            ]
        );
    }

    #[test]
    fn a_third_robot_gets_a_copy_of_the_first_fsa_and_its_slot() {
        let a = Adaptation { task_location: Some([7.0, 8.0]), ..robots(&["x", "y", "z"]) };
        let out = run(&case(), &a);
        let ids: Vec<&str> = out.mission.robots.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, ["x", "y", "z"]);
        // x and z both run a's FSA, so both copies are suffixed; y alone runs b's.
        assert_eq!(goal(&out, 0, "Go_1"), Some(Value::point([7.0, 8.0])));
        assert_eq!(goal(&out, 1, "Go"), Some(Value::point([20.0, 20.0])), "b's FSA has no slot");
        assert_eq!(goal(&out, 2, "Go_2"), Some(Value::point([7.0, 8.0])));
        assert_eq!(out.mission.robots[2].fsa.start, "Start_2");
        assert_eq!(out.mission.globals["NumberOfRobots"], Value::Int(3));
    }

    #[test]
    fn a_slot_given_nothing_keeps_the_cases_value_and_says_so() {
        let out = run(&case(), &Adaptation::default());
        assert_eq!(out.mission, case().mission, "nothing given, nothing changed");
        assert!(out.changes.is_empty());
        assert_eq!(
            out.notes,
            [
                "robot \"a\", state \"Go\" (GoTo), parameter \"Goal_Location\": no task location given; the case's [10, 10] is kept"
            ]
        );
    }

    #[test]
    fn a_new_name_is_recorded_and_the_same_name_is_not() {
        let same = Adaptation { mission_name: Some("pair".into()), ..Adaptation::default() };
        assert!(run(&case(), &same).changes.is_empty());
        let other = Adaptation { mission_name: Some("patrol".into()), ..Adaptation::default() };
        let out = run(&case(), &other);
        assert_eq!(out.mission.name, "patrol");
        assert_eq!(changes(&out), ["field \"name\": \"pair\" -> \"patrol\" (the mission's name)"]);
    }

    #[test]
    fn max_velocity_caps_the_drive_and_scales_its_other_speeds() {
        let a = Adaptation { max_velocity: Some(10.0), ..robots(&["x"]) };
        let out = run(&case(), &a);
        let drive = &out.mission.robots[0].actuator;
        // Against the catalogue's defaults: max 5, cruising 2.5, cautious 0.5.
        assert_eq!(drive["max_vel"], Value::Float(10.0));
        assert_eq!(drive["base_vel"], Value::Float(5.0));
        assert_eq!(drive["cautious_vel"], Value::Float(1.0));
        assert!(changes(&out).contains(
            &"robot \"x\", parameter \"base_vel\": set to 5 (MaxVelocity 10: scaled by 2)".to_string()
        ));
        assert_eq!(out.mission.globals["MaxVelocity"], Value::Float(10.0));
    }

    #[test]
    fn aggressiveness_scales_goal_gains_up_and_caution_down_within_their_ranges() {
        let a = Adaptation { aggressiveness: Some(1.0), ..robots(&["x"]) };
        let out = run(&case(), &a);
        // 1 against the default 0.5: x2. The gain of 8 stops at its maximum, 10; the
        // avoidance gain left at its default 1 is halved.
        assert_eq!(param(&out, "Go", "move_to_location_gain"), Some(Value::Float(10.0)));
        assert_eq!(param(&out, "Go", "avoid_obstacle_gain"), Some(Value::Float(0.5)));
        assert!(
            changes(&out).contains(
                &"robot \"x\", state \"Go\" (GoTo), parameter \"avoid_obstacle_gain\": set to 0.5 (Aggressiveness 1 against 0.5: caution /2)"
                    .to_string()
            ),
            "{:#?}",
            changes(&out)
        );
        assert_eq!(param(&out, "Start", "avoid_obstacle_gain"), None, "Stop takes no gains");
    }

    #[test]
    fn the_aggressiveness_a_case_was_written_for_changes_nothing() {
        let mut written = case();
        written.mission.globals.insert("Aggressiveness".into(), Value::Float(0.8));
        let out = run(&written, &Adaptation { aggressiveness: Some(0.8), ..Adaptation::default() });
        assert_eq!(out.mission, written.mission);
        assert!(out.changes.is_empty(), "{:#?}", out.changes);
    }

    #[test]
    fn bad_inputs_are_refused_naming_the_value() {
        let twice = robots(&["x", "x"]);
        assert_eq!(
            adapt(&case(), &twice).map_err(|e| e.to_string()),
            Err("robots: the robot id \"x\" is given twice".to_string())
        );
        let nowhere = Adaptation { task_location: Some([f64::NAN, 0.0]), ..Adaptation::default() };
        assert_eq!(
            adapt(&case(), &nowhere).map_err(|e| e.to_string()),
            Err("task_location: expected a point of finite numbers".to_string())
        );
    }

    #[test]
    fn a_case_whose_slot_names_nothing_or_that_has_no_robot_fsa_is_refused() {
        let mut misnamed = case();
        misnamed.slots[0].state = Some("Og".into());
        assert_eq!(
            adapt(&misnamed, &Adaptation::default()).map_err(|e| e.to_string()),
            Err("case \"pair\": slot 1: names the state \"Og\", which the FSA does not have; did you mean \"Go\"?"
                .to_string())
        );
        let mut empty = case();
        empty.slots.clear();
        empty.mission.robots.clear();
        assert_eq!(
            adapt(&empty, &robots(&["x"])).map_err(|e| e.to_string()),
            Err("case \"pair\": the case has no robot FSA to give to the robots".to_string())
        );
    }

    #[test]
    fn an_unchanged_value_is_no_change() {
        let mut rec = Recorder::default();
        let mut params: Params = [("gain".to_string(), Value::Float(1.0))].into();
        rec.set(&mut params, Place::default(), "gain", Value::Float(1.0), "same");
        assert!(rec.changes.is_empty());
        rec.set(&mut params, Place::default(), "gain", Value::Float(2.0), "doubled");
        assert_eq!(rec.changes.len(), 1);
        assert_eq!(rec.changes[0].to_string(), "parameter \"gain\": 1 -> 2 (doubled)");
        assert_eq!(params["gain"], Value::Float(2.0));
    }

    #[test]
    fn an_area_is_moved_to_be_centred_on_the_task() {
        let square = points_value(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]);
        assert_eq!(
            centred(&square, [100.0, 50.0]),
            Some(points_value(&[[95.0, 45.0], [105.0, 45.0], [105.0, 55.0], [95.0, 55.0]]))
        );
        assert_eq!(centred(&Value::List(Vec::new()), [1.0, 1.0]), None, "no corners, no centre");
        assert_eq!(centred(&Value::Float(3.0), [1.0, 1.0]), None, "not a polygon");
    }

    #[test]
    fn rounding_hides_the_noise_of_scaling() {
        assert_ne!(0.1 * 3.0, 0.3);
        assert_eq!(round(0.1 * 3.0), 0.3);
        assert_eq!(round(0.123_456_789_4), 0.123_456_789);
    }

    #[test]
    fn suffixed_states_keep_their_start_and_transitions() {
        let mut fsa = case().mission.robots[0].fsa.clone();
        suffix_states(&mut fsa, "_2");
        assert_eq!(fsa.start, "Start_2");
        let ids: Vec<&str> = fsa.states.iter().map(|s| s.id.as_str()).collect();
        assert_eq!(ids, ["Start_2", "Go_2"]);
        assert_eq!((fsa.transitions[0].from.as_str(), fsa.transitions[0].to.as_str()), ("Start_2", "Go_2"));
    }
}
