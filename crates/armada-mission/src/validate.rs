//! Validation: checks a mission against the catalogue and the rules of FSAs, and returns every
//! problem at once, each naming the robot, state, transition or parameter at fault.

use crate::catalogue::{Catalogue, ParamSpec, Primitive, PrimitiveKind, catalogue, check_value};
use crate::fsa::{Fsa, FsaOwner, Mission, Params, State};
use crate::suggest::did_you_mean;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fmt;

/// How bad a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The document cannot be used as it is.
    Error,
    /// The document can be used, but something in it is probably not what was meant.
    Warning,
}

/// One part of a place in a document. Names and ids are as the document writes them, so a
/// message quotes what the operator typed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "part", rename_all = "snake_case")]
pub enum PlacePart {
    /// A robot, by id.
    Robot {
        /// The robot's id.
        id: String,
    },
    /// A named sub-FSA.
    SubFsa {
        /// Its key in the mission's `sub_fsa` table.
        name: String,
    },
    /// A state of an FSA.
    State {
        /// The state's id.
        id: String,
        /// The behaviour it runs, as written (perhaps unknown to the catalogue).
        behavior: String,
    },
    /// A transition of an FSA, by position (from 1) in the FSA's list.
    Transition {
        /// Its position in the FSA's transition list, from 1.
        number: usize,
        /// The state it leaves.
        from: String,
        /// The trigger it fires on, as written (perhaps unknown to the catalogue).
        trigger: String,
        /// The state it enters.
        to: String,
    },
    /// A parameter of a state, transition or actuator.
    Param {
        /// The parameter's name.
        name: String,
    },
    /// One of the mission's global parameters (the catalogue's `global` list).
    Global {
        /// As the mission or request writes it (perhaps misspelt: the message says).
        name: String,
    },
    /// A task of a request.
    Task {
        /// The task's id in the request.
        id: u32,
        /// The task's type (`InterceptTask`).
        name: String,
    },
    /// A robot-constraints block of a request.
    RobotConstraints {
        /// The robot's number.
        id: u32,
        /// The block's name.
        name: String,
    },
    /// A feature or constraint of a request.
    Feature {
        /// As the request writes it (perhaps unknown to the vocabulary: the message says).
        name: String,
    },
    /// A named field of a document.
    Field {
        /// The field's key as the document's TOML or JSON writes it (`robots`, `assignments` ...).
        name: String,
    },
}

impl fmt::Display for PlacePart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlacePart::Robot { id } => write!(f, "robot \"{id}\""),
            PlacePart::SubFsa { name } => write!(f, "sub-FSA \"{name}\""),
            PlacePart::State { id, behavior } => write!(f, "state \"{id}\" ({behavior})"),
            PlacePart::Transition { number, from, trigger, to } => {
                write!(f, "transition {number} (\"{from}\" -{trigger}-> \"{to}\")")
            }
            PlacePart::Param { name } => write!(f, "parameter \"{name}\""),
            PlacePart::Global { name } => write!(f, "global \"{name}\""),
            PlacePart::Task { id, name } => write!(f, "task {id} \"{name}\""),
            PlacePart::RobotConstraints { id, name } => write!(f, "robot-constraints {id} \"{name}\""),
            PlacePart::Feature { name } => write!(f, "feature \"{name}\""),
            PlacePart::Field { name } => write!(f, "field \"{name}\""),
        }
    }
}

/// Where in a document a problem is: a path from the outside in.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Place(pub Vec<PlacePart>);

impl Place {
    /// This place, one level further in.
    pub fn with(&self, part: PlacePart) -> Place {
        let mut p = self.clone();
        p.0.push(part);
        p
    }
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, part) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{part}")?;
        }
        Ok(())
    }
}

/// One problem found in a document.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostic {
    /// Whether the document is unusable (error) or probably not what was meant (warning).
    pub severity: Severity,
    /// Where in the document: robot, sub-FSA, state, transition, parameter ... from the outside in.
    pub place: Place,
    /// What is wrong: what was expected and what was found.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sev = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        if self.place.0.is_empty() {
            write!(f, "{sev}: {}", self.message)
        } else {
            write!(f, "{sev}: {}: {}", self.place, self.message)
        }
    }
}

/// Whether any of the diagnostics is an error.
pub fn has_errors(diagnostics: &[Diagnostic]) -> bool {
    diagnostics.iter().any(|d| d.severity == Severity::Error)
}

/// The diagnostics of one check, in the order they were found (errors and warnings mixed):
/// every check adds to it and none stops at the first.
#[derive(Default)]
pub(crate) struct Report {
    pub(crate) diagnostics: Vec<Diagnostic>,
}

impl Report {
    pub(crate) fn error(&mut self, place: &Place, message: impl Into<String>) {
        self.push(Severity::Error, place, message);
    }

    pub(crate) fn warning(&mut self, place: &Place, message: impl Into<String>) {
        self.push(Severity::Warning, place, message);
    }

    fn push(&mut self, severity: Severity, place: &Place, message: impl Into<String>) {
        self.diagnostics.push(Diagnostic { severity, place: place.clone(), message: message.into() });
    }
}

/// Checks a parameter map against a primitive's parameters.
fn check_params(report: &mut Report, place: &Place, prim: &Primitive, params: &Params) {
    for (name, value) in params {
        let at = place.with(PlacePart::Param { name: name.clone() });
        match prim.param(name) {
            Some(spec) => {
                if let Err(e) = check_value(spec, value) {
                    report.error(&at, e.to_string());
                }
            }
            None => {
                let kind = match prim.kind {
                    PrimitiveKind::Behavior => "behaviour",
                    PrimitiveKind::Trigger => "trigger",
                };
                let takes = if prim.params.is_empty() {
                    "it takes none".to_string()
                } else {
                    let names: Vec<&str> = prim.params.iter().map(|p| p.name.as_str()).collect();
                    format!("it takes {}", names.join(", "))
                };
                report.error(
                    &at,
                    format!(
                        "the {kind} {} has no parameter \"{name}\"{}; {takes}",
                        prim.name,
                        did_you_mean(name, prim.params.iter().map(|p| p.name.as_str()))
                    ),
                );
            }
        }
    }
    for spec in prim.params.iter().filter(|p| p.required() && !params.contains_key(&p.name)) {
        report.error(
            place,
            format!(
                "missing parameter \"{}\": {} needs {}",
                spec.name,
                prim.name,
                spec.ty.expectation(spec.unit.as_deref())
            ),
        );
    }
}

/// Checks a set of named values (globals or actuator settings) against their specs.
fn check_settings(
    report: &mut Report,
    place: &Place,
    specs: &[ParamSpec],
    values: &Params,
    what: &str,
    part: fn(String) -> PlacePart,
) {
    for (name, value) in values {
        let at = place.with(part(name.clone()));
        match specs.iter().find(|s| &s.name == name) {
            Some(spec) => {
                if let Err(e) = check_value(spec, value) {
                    report.error(&at, e.to_string());
                }
            }
            None => report.error(
                &at,
                format!(
                    "unknown {what}{}; known are {}",
                    did_you_mean(name, specs.iter().map(|s| s.name.as_str())),
                    specs.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
                ),
            ),
        }
    }
}

/// Checks one FSA: its states and transitions, and that every state is reachable and can end.
fn check_fsa(report: &mut Report, cat: &Catalogue, mission: &Mission, place: &Place, fsa: &Fsa) {
    if fsa.states.is_empty() {
        report.error(place, "the FSA has no states");
        return;
    }
    check_state_ids(report, place, fsa);
    check_states(report, cat, mission, place, fsa);
    check_transitions(report, cat, place, fsa);
    check_reachability(report, place, fsa);
    check_ways_out(report, cat, place, fsa);
}

/// The names of the catalogue's behaviours that are `which`, in catalogue order: `A, B, C`.
fn behaviour_names(cat: &Catalogue, which: fn(&Primitive) -> bool) -> String {
    cat.behaviors.iter().filter(|b| which(b)).map(|b| b.name.as_str()).collect::<Vec<_>>().join(", ")
}

/// The place of one of an FSA's states.
fn state_place(place: &Place, s: &State) -> Place {
    place.with(PlacePart::State { id: s.id.clone(), behavior: s.behavior.clone() })
}

/// State ids are given and unique, and the start state is one of them.
fn check_state_ids(report: &mut Report, place: &Place, fsa: &Fsa) {
    let mut seen: BTreeSet<&str> = BTreeSet::new();
    for s in &fsa.states {
        if s.id.trim().is_empty() {
            report.error(place, "a state has an empty id");
        } else if !seen.insert(&s.id) {
            report.error(place, format!("the state id \"{}\" is used by two states", s.id));
        }
    }
    if fsa.state(&fsa.start).is_none() {
        report.error(
            place,
            format!(
                "the start state \"{}\" does not exist{}",
                fsa.start,
                did_you_mean(&fsa.start, fsa.states.iter().map(|s| s.id.as_str()))
            ),
        );
    }
}

/// Each state's behaviour is known, with sound parameters, and a sub-FSA it runs exists and
/// is run by an assemblage.
fn check_states(report: &mut Report, cat: &Catalogue, mission: &Mission, place: &Place, fsa: &Fsa) {
    for s in &fsa.states {
        let at = state_place(place, s);
        match cat.behavior(&s.behavior) {
            None => report.error(
                &at,
                format!(
                    "unknown behaviour \"{}\"{}",
                    s.behavior,
                    did_you_mean(&s.behavior, cat.names(PrimitiveKind::Behavior))
                ),
            ),
            Some(prim) => {
                check_params(report, &at, prim, &s.params);
                if let Some(sub) = &s.run {
                    if !prim.assemblage {
                        report.error(
                            &at,
                            format!(
                                "runs sub-FSA \"{sub}\", but only an assemblage behaviour ({}) can run one",
                                behaviour_names(cat, |b| b.assemblage)
                            ),
                        );
                    }
                    if !mission.sub_fsas.contains_key(sub) {
                        report.error(
                            &at,
                            format!(
                                "runs sub-FSA \"{sub}\", which the mission does not define{}",
                                did_you_mean(sub, mission.sub_fsas.keys().map(String::as_str))
                            ),
                        );
                    }
                }
            }
        }
    }
}

/// Each transition joins states that exist, on a known trigger with sound parameters.
fn check_transitions(report: &mut Report, cat: &Catalogue, place: &Place, fsa: &Fsa) {
    for (i, t) in fsa.transitions.iter().enumerate() {
        let at = place.with(PlacePart::Transition {
            number: i + 1,
            from: t.from.clone(),
            trigger: t.trigger.clone(),
            to: t.to.clone(),
        });
        let ids = || fsa.states.iter().map(|s| s.id.as_str());
        if fsa.state(&t.from).is_none() {
            report.error(
                &at,
                format!(
                    "leaves the state \"{}\", which does not exist{}",
                    t.from,
                    did_you_mean(&t.from, ids())
                ),
            );
        }
        if fsa.state(&t.to).is_none() {
            report.error(
                &at,
                format!("goes to the state \"{}\", which does not exist{}", t.to, did_you_mean(&t.to, ids())),
            );
        }
        match cat.trigger(&t.trigger) {
            None => report.error(
                &at,
                format!(
                    "unknown trigger \"{}\"{}",
                    t.trigger,
                    did_you_mean(&t.trigger, cat.names(PrimitiveKind::Trigger))
                ),
            ),
            Some(prim) => check_params(report, &at, prim, &t.params),
        }
    }
}

/// Warns of states the start state cannot reach (in list order, so the report is
/// deterministic). Without a start state there is nothing to reach from.
fn check_reachability(report: &mut Report, place: &Place, fsa: &Fsa) {
    if fsa.state(&fsa.start).is_some() {
        let mut reached: BTreeSet<&str> = BTreeSet::new();
        let mut queue = VecDeque::from([fsa.start.as_str()]);
        reached.insert(&fsa.start);
        while let Some(id) = queue.pop_front() {
            for t in fsa.outgoing(id) {
                if fsa.state(&t.to).is_some() && reached.insert(&t.to) {
                    queue.push_back(&t.to);
                }
            }
        }
        for s in fsa.states.iter().filter(|s| !reached.contains(s.id.as_str())) {
            let at = state_place(place, s);
            report.warning(&at, format!("cannot be reached from the start state \"{}\"", fsa.start));
        }
    }
}

/// A state with no transition out must run a behaviour that ends a mission.
fn check_ways_out(report: &mut Report, cat: &Catalogue, place: &Place, fsa: &Fsa) {
    for s in &fsa.states {
        let terminal = cat.behavior(&s.behavior).is_none_or(|b| b.terminal);
        if !terminal && fsa.outgoing(&s.id).next().is_none() {
            let at = state_place(place, s);
            report.error(
                &at,
                format!(
                    "has no way out, and its behaviour {} does not end a mission (only {} do)",
                    s.behavior,
                    behaviour_names(cat, |b| b.terminal)
                ),
            );
        }
    }
}

/// The most sub-FSAs a "runs itself" message names before it says how many more.
const CYCLE_SHOWN: usize = 32;

/// Finds sub-FSAs that run themselves, directly or through others. Only the sub-FSAs on a
/// cycle are searched (the strongly connected groups of the run graph, found in linear time).
/// In each group, a depth-first search from its first member (by name), staying inside the
/// group and remembering parents, not paths, finds a path back to it; every member on that
/// cycle is told the cycle from itself (a rotation, at most [`CYCLE_SHOWN`] names built), and
/// any other member of the group is pointed at the first. So the check costs no more than
/// reading the mission, for a chain or a ring of thousands of sub-FSAs alike.
fn check_sub_fsa_cycles(report: &mut Report, mission: &Mission) {
    let runs: BTreeMap<&str, Vec<&str>> = mission
        .sub_fsas
        .iter()
        .map(|(name, f)| (name.as_str(), f.states.iter().filter_map(|s| s.run.as_deref()).collect()))
        .collect();
    let group = cyclic_groups(&runs);
    // Each group's members in name order; its first member's cycle, found once.
    let mut members: BTreeMap<usize, Vec<&str>> = BTreeMap::new();
    for (name, g) in &group {
        members.entry(*g).or_default().push(name);
    }
    let mut messages: BTreeMap<&str, String> = BTreeMap::new();
    for (g, names) in &members {
        let Some(&first) = names.first() else { continue };
        let cycle = cycle_back_to(first, &runs, |n| group.get(n) == Some(g));
        // `cycle` is first -> ... -> first; each member on it hears it from itself.
        let ring = &cycle[..cycle.len() - 1];
        let mut on_cycle = BTreeSet::new();
        for (k, &name) in ring.iter().enumerate() {
            if on_cycle.insert(name) {
                messages.insert(name, format!("runs itself: {}", shown_rotation(ring, k)));
            }
        }
        for &name in names {
            messages.entry(name).or_insert_with(|| {
                format!("runs itself: it runs and is run by sub-FSA \"{first}\", whose cycle is named there")
            });
        }
    }
    for (name, message) in messages {
        report.error(&Place(vec![PlacePart::SubFsa { name: name.to_string() }]), message);
    }
}

/// A path from `start` back to itself through sub-FSAs for which `inside` holds (`start`
/// first and last): a depth-first search that records each node's parent.
fn cycle_back_to<'a>(
    start: &'a str,
    runs: &BTreeMap<&'a str, Vec<&'a str>>,
    inside: impl Fn(&str) -> bool,
) -> Vec<&'a str> {
    let mut stack: Vec<&str> = vec![start];
    let mut parent: BTreeMap<&str, &str> = BTreeMap::new();
    while let Some(node) = stack.pop() {
        for &next in runs.get(node).into_iter().flatten() {
            if next == start {
                let mut cycle = vec![next];
                let mut at = node;
                while at != start {
                    cycle.push(at);
                    at = parent.get(at).copied().unwrap_or(start);
                }
                cycle.push(start);
                cycle.reverse();
                return cycle;
            }
            if inside(next) && !parent.contains_key(next) {
                parent.insert(next, node);
                stack.push(next);
            }
        }
    }
    // A member of a strongly connected group always finds its way back; if not, itself alone.
    vec![start, start]
}

/// The cycle `ring` (each name once, the first running the second ...) told from its `k`-th
/// name, back to it, joined by arrows, the middle left out past [`CYCLE_SHOWN`] names; only
/// the names shown are gathered.
fn shown_rotation(ring: &[&str], k: usize) -> String {
    let len = ring.len() + 1;
    let at = |i: usize| ring[(k + i) % ring.len()];
    if len <= CYCLE_SHOWN {
        return (0..len).map(at).collect::<Vec<_>>().join(" -> ");
    }
    let head = (0..CYCLE_SHOWN - 2).map(at).collect::<Vec<_>>().join(" -> ");
    let tail = (len - 2..len).map(at).collect::<Vec<_>>().join(" -> ");
    format!("{head} -> ... ({} more) -> {tail}", len - CYCLE_SHOWN)
}

/// The sub-FSAs that lie on a cycle of the run graph (one that runs itself, directly or not),
/// each with the number of its strongly connected group. Tarjan's algorithm, iterative so
/// that a long chain cannot exhaust the stack.
fn cyclic_groups<'a>(runs: &BTreeMap<&'a str, Vec<&'a str>>) -> BTreeMap<&'a str, usize> {
    let mut index: BTreeMap<&str, usize> = BTreeMap::new();
    let mut low: BTreeMap<&str, usize> = BTreeMap::new();
    let mut on_stack: BTreeSet<&str> = BTreeSet::new();
    let mut stack: Vec<&str> = Vec::new();
    let mut groups: BTreeMap<&str, usize> = BTreeMap::new();
    let mut next_group = 0;
    for &root in runs.keys() {
        if index.contains_key(root) {
            continue;
        }
        // Each frame: a node and how many of its successors have been looked at.
        let mut frames: Vec<(&str, usize)> = vec![(root, 0)];
        index.insert(root, index.len());
        low.insert(root, index[root]);
        stack.push(root);
        on_stack.insert(root);
        while let Some(&mut (node, ref mut k)) = frames.last_mut() {
            let succ: &[&str] = runs.get(node).map_or(&[], |v| v.as_slice());
            if let Some(&next) = succ.get(*k) {
                *k += 1;
                if !runs.contains_key(next) {
                    continue; // a sub-FSA that does not exist: named by another check
                }
                if !index.contains_key(next) {
                    let i = index.len();
                    index.insert(next, i);
                    low.insert(next, i);
                    stack.push(next);
                    on_stack.insert(next);
                    frames.push((next, 0));
                } else if on_stack.contains(next) {
                    let l = low[node].min(index[next]);
                    low.insert(node, l);
                }
                continue;
            }
            frames.pop();
            if let Some(&(up, _)) = frames.last() {
                let l = low[up].min(low[node]);
                low.insert(up, l);
            }
            if low[node] == index[node] {
                let mut members = Vec::new();
                while let Some(m) = stack.pop() {
                    on_stack.remove(m);
                    members.push(m);
                    if m == node {
                        break;
                    }
                }
                let loops = members.len() > 1 || runs.get(node).is_some_and(|v| v.contains(&node));
                if loops {
                    for m in members {
                        groups.insert(m, next_group);
                    }
                    next_group += 1;
                }
            }
        }
    }
    groups
}

/// Validates a mission against the built-in catalogue: every problem, errors first within each
/// place, in document order.
pub fn validate_mission(mission: &Mission) -> Vec<Diagnostic> {
    validate_mission_with(catalogue(), mission)
}

/// Validates a mission against a given catalogue.
pub fn validate_mission_with(cat: &Catalogue, mission: &Mission) -> Vec<Diagnostic> {
    let mut report = Report::default();
    let top = Place::default();
    if mission.name.trim().is_empty() {
        report.error(&top.with(PlacePart::Field { name: "name".into() }), "the mission has no name");
    }
    check_settings(&mut report, &top, &cat.globals, &mission.globals, "global parameter", |name| {
        PlacePart::Global { name }
    });
    let mut ids: BTreeSet<&str> = BTreeSet::new();
    for r in &mission.robots {
        if r.id.trim().is_empty() {
            report.error(&top, "a robot has an empty id");
        } else if !ids.insert(&r.id) {
            report.error(&top, format!("the robot id \"{}\" is used twice", r.id));
        }
    }
    if mission.robots.is_empty() && mission.sub_fsas.is_empty() {
        report.error(&top, "the mission has no robots and no sub-FSAs");
    }
    for (owner, fsa) in mission.fsas() {
        let place = match owner {
            FsaOwner::Robot(id) => Place(vec![PlacePart::Robot { id: id.to_string() }]),
            FsaOwner::SubFsa(name) => Place(vec![PlacePart::SubFsa { name: name.to_string() }]),
        };
        if let FsaOwner::Robot(id) = owner {
            if let Some(r) = mission.robot(id) {
                check_settings(&mut report, &place, &cat.actuator, &r.actuator, "actuator setting", |name| {
                    PlacePart::Param { name }
                });
            }
        }
        check_fsa(&mut report, cat, mission, &place, fsa);
    }
    check_sub_fsa_cycles(&mut report, mission);
    report.diagnostics
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fsa::{Editor, RobotMission, Transition};
    use crate::value::Value;

    fn state(id: &str, behavior: &str, params: &[(&str, Value)]) -> State {
        State {
            id: id.into(),
            behavior: behavior.into(),
            params: params.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
            run: None,
            editor: Editor::default(),
        }
    }

    fn tr(from: &str, to: &str, trigger: &str, params: &[(&str, Value)]) -> Transition {
        Transition {
            from: from.into(),
            to: to.into(),
            trigger: trigger.into(),
            params: params.iter().map(|(k, v)| (k.to_string(), v.clone())).collect(),
            editor: Editor::default(),
        }
    }

    fn mission(states: Vec<State>, transitions: Vec<Transition>) -> Mission {
        let mut m = Mission::new("t");
        m.robots.push(RobotMission {
            id: "r1".into(),
            actuator: Params::new(),
            editor: Editor::default(),
            fsa: Fsa {
                name: None,
                start: "Start".into(),
                editor: Editor::default(),
                anchor: None,
                states,
                transitions,
            },
        });
        m
    }

    fn messages(m: &Mission) -> Vec<String> {
        validate_mission(m).iter().map(|d| d.to_string()).collect()
    }

    #[test]
    fn a_sound_mission_is_clean() {
        let m = mission(
            vec![
                state("Start", "Stop", &[]),
                state("Go", "GoTo", &[("Goal_Location", Value::point([1.0, 2.0]))]),
                state("Done", "Stop", &[]),
            ],
            vec![
                tr("Start", "Go", "Immediate", &[]),
                tr("Go", "Done", "AtGoal", &[("Goal_Location", Value::point([1.0, 2.0]))]),
            ],
        );
        assert_eq!(messages(&m), Vec::<String>::new());
    }

    #[test]
    fn every_problem_is_reported_at_once_with_its_place() {
        let m = mission(
            vec![
                state("Start", "Stop", &[]),
                state("A", "Interecpt", &[]),
                state("B", "Intercept", &[("intercept_gain", Value::Float(12.0)), ("gain", Value::Int(1))]),
                state("C", "GoTo", &[]),
                state("D", "Stop", &[]),
            ],
            vec![
                tr("Start", "A", "Immediate", &[]),
                tr("A", "B", "Near", &[("Distance", Value::Text("far".into()))]),
                tr("B", "Z", "Wiat", &[]),
                tr("Start", "C", "Immediate", &[]),
            ],
        );
        assert_eq!(
            messages(&m),
            [
                "error: robot \"r1\", state \"A\" (Interecpt): unknown behaviour \"Interecpt\"; did you mean \"Intercept\"?",
                "error: robot \"r1\", state \"B\" (Intercept), parameter \"gain\": the behaviour Intercept has no parameter \"gain\"; it takes Objects, intercept_gain, avoid_obstacle_gain, wander_gain, avoid_obstacle_sphere, avoid_obstacle_safety_margin",
                "error: robot \"r1\", state \"B\" (Intercept), parameter \"intercept_gain\": expected a number from 0 to 10, found 12",
                "error: robot \"r1\", state \"C\" (GoTo): missing parameter \"Goal_Location\": GoTo needs a map point [x, y]",
                "error: robot \"r1\", transition 2 (\"A\" -Near-> \"B\"), parameter \"Distance\": expected a number from 0 to 100000 m, found text \"far\"",
                "error: robot \"r1\", transition 3 (\"B\" -Wiat-> \"Z\"): goes to the state \"Z\", which does not exist",
                "error: robot \"r1\", transition 3 (\"B\" -Wiat-> \"Z\"): unknown trigger \"Wiat\"; did you mean \"Wait\"?",
                "warning: robot \"r1\", state \"D\" (Stop): cannot be reached from the start state \"Start\"",
                "error: robot \"r1\", state \"C\" (GoTo): has no way out, and its behaviour GoTo does not end a mission (only Stop, Terminate, TerminateMission do)",
            ]
        );
    }

    #[test]
    fn a_missing_start_state_is_named() {
        let mut m = mission(vec![state("Begin", "Stop", &[])], vec![]);
        m.robots[0].fsa.start = "Strat".into();
        assert_eq!(messages(&m), ["error: robot \"r1\": the start state \"Strat\" does not exist"]);
    }

    #[test]
    fn sub_fsas_must_exist_be_run_by_assemblages_and_not_recurse() {
        let mut m = mission(vec![state("Start", "Stop", &[])], vec![]);
        m.robots[0].fsa.states[0].run = Some("Tasks".into());
        let mut sub = Fsa {
            name: None,
            start: "S".into(),
            editor: Editor::default(),
            anchor: None,
            states: vec![state("S", "CNP_ExecuteWonTask", &[])],
            transitions: vec![],
        };
        sub.states[0].run = Some("Tasks".into());
        sub.transitions.push(tr("S", "S", "Never", &[]));
        m.sub_fsas.insert("Tasks".into(), sub);
        assert_eq!(
            messages(&m),
            [
                "error: robot \"r1\", state \"Start\" (Stop): runs sub-FSA \"Tasks\", but only an assemblage behaviour (StartSubMission, Run_EODTask, Run_InspectTask, Run_InterceptTask, Run_ObserveTask, Run_TrackTask, CNP_ExecuteWonTask) can run one",
                "error: sub-FSA \"Tasks\": runs itself: Tasks -> Tasks",
            ]
        );
    }

    /// A mission whose sub-FSAs `S0` .. `S{n-1}` each run the next; the last runs `S{back}` if
    /// given.
    fn chained(n: usize, back: Option<usize>) -> Mission {
        let mut m = mission(vec![state("Start", "StartSubMission", &[])], vec![]);
        m.robots[0].fsa.states[0].run = Some("S0".into());
        m.robots[0].fsa.transitions.push(tr("Start", "Start", "Never", &[]));
        for i in 0..n {
            let mut s = state("A", "StartSubMission", &[]);
            s.run = match (i + 1 < n, back) {
                (true, _) => Some(format!("S{}", i + 1)),
                (false, Some(b)) => Some(format!("S{b}")),
                (false, None) => None,
            };
            if s.run.is_none() {
                s.behavior = "Stop".into();
            }
            let mut sub = Fsa::new("A", vec![s], vec![]);
            sub.transitions.push(tr("A", "A", "Never", &[]));
            m.sub_fsas.insert(format!("S{i}"), sub);
        }
        m
    }

    #[test]
    fn a_long_chain_of_sub_fsas_has_no_cycle_and_a_ring_names_each_member_once() {
        let cycles =
            |m: &Mission| messages(m).into_iter().filter(|d| d.contains("runs itself")).collect::<Vec<_>>();
        assert!(cycles(&chained(10_000, None)).is_empty());
        let ring = cycles(&chained(3, Some(0)));
        assert_eq!(
            ring,
            [
                "error: sub-FSA \"S0\": runs itself: S0 -> S1 -> S2 -> S0",
                "error: sub-FSA \"S1\": runs itself: S1 -> S2 -> S0 -> S1",
                "error: sub-FSA \"S2\": runs itself: S2 -> S0 -> S1 -> S2",
            ]
        );
        // A tail into a ring: only the ring's members run themselves.
        let tail = cycles(&chained(6, Some(4)));
        assert_eq!(
            tail,
            [
                "error: sub-FSA \"S4\": runs itself: S4 -> S5 -> S4",
                "error: sub-FSA \"S5\": runs itself: S5 -> S4 -> S5"
            ]
        );
        // Two rings sharing S1: S2 is in the group but not on the cycle found from S0.
        let mut eight = chained(3, Some(1));
        if let Some(s1) = eight.sub_fsas.get_mut("S1") {
            let mut back = state("B", "StartSubMission", &[]);
            back.run = Some("S0".into());
            s1.states.push(back);
        }
        assert_eq!(
            cycles(&eight),
            [
                "error: sub-FSA \"S0\": runs itself: S0 -> S1 -> S0",
                "error: sub-FSA \"S1\": runs itself: S1 -> S0 -> S1",
                "error: sub-FSA \"S2\": runs itself: it runs and is run by sub-FSA \"S0\", whose cycle is named there",
            ]
        );
        let long = cycles(&chained(100, Some(0)));
        assert_eq!(long.len(), 100);
        assert!(long[0].ends_with("S29 -> ... (69 more) -> S99 -> S0"), "{}", long[0]);
    }

    #[test]
    fn globals_and_actuator_settings_are_typed() {
        let mut m = mission(vec![state("Start", "Stop", &[])], vec![]);
        m.globals.insert("MaxVelocity".into(), Value::Float(500.0));
        m.globals.insert("Agressiveness".into(), Value::Float(0.5));
        m.robots[0].actuator.insert("max_vel".into(), Value::Text("fast".into()));
        let msgs = messages(&m);
        assert_eq!(
            msgs[0],
            "error: global \"Agressiveness\": unknown global parameter; did you mean \"Aggressiveness\"?; known are NumberOfRobots, MaxVelocity, Aggressiveness, MissionTime, OverlayName, WeatherZone, NoFlyZone, NoCommZone"
        );
        assert_eq!(
            msgs[1],
            "error: global \"MaxVelocity\": expected a number from 0.1 to 100 m/s, found 500"
        );
        assert_eq!(
            msgs[2],
            "error: robot \"r1\", parameter \"max_vel\": expected a number from 0 to 1000 m/s, found text \"fast\""
        );
    }
}
