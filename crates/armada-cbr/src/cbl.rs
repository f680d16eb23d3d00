//! Import of MissionLab `.cbl` case libraries (what MissionLab's CBRServer saves).
//!
//! A `.cbl` file is a list of plans, then the decision tree that indexes them:
//!
//! ```text
//! DATA START / TYPE 1 / ARCHTYPE AuRA.naval / PLAN START
//!   OPERATOR START                          one state
//!     OPERATOR-NAME MoveToward              its behaviour
//!     OPERATOR-INDEX $AN_2376               its name
//!     OPERATOR-DESC State2                  its label
//!     OPERATOR-PARM START / -NAME %Objects / -VALUE {Enemies} / OPERATOR-PARM END
//!     OPERATOR-PRECONDITION START / -NAME Notified / OPERATOR-PRECONDITION END   (incoming)
//!     OPERATOR-EFFECT START / -NAME Near / -INDEX $AN_2378 / -PARM ... / OPERATOR-EFFECT END
//!   OPERATOR END                                                                  (outgoing)
//! PLAN END / DATA END
//! ...
//! DECISIONTREE START
//!   NODE START / NODE-NAME Task / NODE-LEAF 0
//!     NODE-EDGE START / NODE-EDGE-PARENT Task / NODE-EDGE-VALUE InspectTask
//!       NODE-EDGE-NEXTNODE START / NODE START / NODE-LEAF 1
//!         NODE-DATA START / NODE-DATA-INDEXES START / NODE-DATA-INDEX 0 / ... END
//!           NODE-DATA-OTHERFEATURE START / -NAME NumberOfRobots / -VALUE 1 / ... END
//!       NODE-EDGE-NEXTNODE END              (closes the leaf node too: leaves have no NODE END)
//!     NODE-EDGE END
//!   NODE END
//! DECISIONTREE END
//! ```
//!
//! Each plan becomes a task case: a `Start` state (Stop) goes `Immediate` to the operator whose
//! `Immediate` precondition no effect supplies, each operator is a state (its label as its id
//! where unique), each effect a transition. Values lose their braces and quotes, `+` stands
//! for a space (`{"Enemy+stop."}` is `Enemy stop.`), and the catalogue types them. A case's
//! index is its leaf's path through the tree plus the leaf's other features, with names and
//! options matched to armada's vocabulary ignoring case (`Environment = Surface` becomes
//! `ENVIRONMENT = SURFACE`). A plan no leaf indexes is imported with an empty index, and the
//! import says so. Pure: text in, cases out.

use crate::case::{Case, CaseKind, IndexValue, Rating};
use crate::features;
use crate::time::Timestamp;
use armada_mission::catalogue::{ParamType, PrimitiveKind, catalogue};
use armada_mission::error::excerpt;
use armada_mission::fsa::{Editor, Fsa, Mission, Params, RobotMission, State, Transition};
use armada_mission::{ParseError, Value};
use std::collections::{BTreeMap, BTreeSet};

/// One parameter as the file writes it, with its line.
#[derive(Debug, Clone, PartialEq)]
struct RawParam {
    name: String,
    value: String,
    line: usize,
}

#[derive(Debug, Clone, PartialEq)]
struct Effect {
    trigger: String,
    to: String,
    params: Vec<RawParam>,
    line: usize,
}

#[derive(Debug, Clone, PartialEq)]
struct Operator {
    behavior: String,
    index: String,
    desc: Option<String>,
    params: Vec<RawParam>,
    preconditions: Vec<String>,
    effects: Vec<Effect>,
    line: usize,
}

#[derive(Debug, Clone, PartialEq)]
struct Plan {
    architecture: Option<String>,
    operators: Vec<Operator>,
    line: usize,
}

/// A leaf of the decision tree.
#[derive(Debug, Clone, PartialEq)]
struct Leaf {
    path: Vec<(String, String)>,
    indexes: Vec<(usize, usize)>,
    statuses: Vec<String>,
    other: Vec<(String, String)>,
}

/// What an import gives: the cases, and what the user should know about them.
#[derive(Debug, Clone, PartialEq)]
pub struct CblImport {
    /// One case per plan, in the file's order.
    pub cases: Vec<Case>,
    /// Remarks (a plan no leaf indexes, a plan two leaves index).
    pub notes: Vec<String>,
    /// The decision tree's levels, as the file names them (`Task` ...).
    pub levels: Vec<String>,
}

struct Lines<'a> {
    lines: Vec<(usize, &'a str, &'a str)>,
    pos: usize,
    last_line: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Lines<'a> {
        let lines: Vec<(usize, &str, &str)> = text
            .lines()
            .enumerate()
            .filter_map(|(i, l)| {
                let l = l.trim();
                if l.is_empty() {
                    return None;
                }
                let (key, rest) = l.split_once(char::is_whitespace).unwrap_or((l, ""));
                Some((i + 1, key, rest.trim()))
            })
            .collect();
        Lines { last_line: text.lines().count().max(1), lines, pos: 0 }
    }

    fn peek(&self) -> Option<(usize, &'a str, &'a str)> {
        self.lines.get(self.pos).copied()
    }

    fn is(&self, key: &str, rest: &str) -> bool {
        self.peek().is_some_and(|(_, k, r)| k == key && r == rest)
    }

    fn err_here(&self, expected: &str) -> ParseError {
        match self.peek() {
            Some((line, k, r)) => {
                let found = if r.is_empty() { k.to_string() } else { format!("{k} {r}") };
                ParseError::new(line, 1, format!("expected {expected}, found `{}`", excerpt(&found)))
            }
            None => {
                ParseError::new(self.last_line, 1, format!("expected {expected}, found the end of the file"))
            }
        }
    }

    /// Takes a line `KEY REST` exactly.
    fn expect(&mut self, key: &str, rest: &str) -> Result<usize, ParseError> {
        match self.peek() {
            Some((line, k, r)) if k == key && r == rest => {
                self.pos += 1;
                Ok(line)
            }
            _ => Err(self.err_here(&format!("`{key} {rest}`"))),
        }
    }

    /// Takes a line `KEY VALUE`, giving the value.
    fn value(&mut self, key: &str) -> Result<(usize, &'a str), ParseError> {
        match self.peek() {
            Some((line, k, r)) if k == key => {
                self.pos += 1;
                Ok((line, r))
            }
            _ => Err(self.err_here(&format!("`{key} ...`"))),
        }
    }
}

fn parse_params(lines: &mut Lines<'_>, prefix: &str) -> Result<RawParam, ParseError> {
    lines.expect(prefix, "START")?;
    let (line, name) = lines.value(&format!("{prefix}-NAME"))?;
    let (_, value) = lines.value(&format!("{prefix}-VALUE"))?;
    lines.expect(prefix, "END")?;
    Ok(RawParam { name: name.trim_start_matches('%').to_string(), value: value.to_string(), line })
}

fn parse_operator(lines: &mut Lines<'_>) -> Result<Operator, ParseError> {
    let line = lines.expect("OPERATOR", "START")?;
    let (mut behavior, mut index, mut desc) = (None, None, None);
    let (mut params, mut preconditions, mut effects) = (Vec::new(), Vec::new(), Vec::new());
    loop {
        match lines.peek() {
            Some((_, "OPERATOR", "END")) => {
                lines.pos += 1;
                break;
            }
            Some((_, "OPERATOR-NAME", v)) => {
                behavior = Some(v.to_string());
                lines.pos += 1;
            }
            Some((_, "OPERATOR-INDEX", v)) => {
                index = Some(v.to_string());
                lines.pos += 1;
            }
            Some((_, "OPERATOR-DESC", v)) => {
                desc = Some(v.to_string()).filter(|d| !d.is_empty());
                lines.pos += 1;
            }
            Some((_, "OPERATOR-PARM", "START")) => params.push(parse_params(lines, "OPERATOR-PARM")?),
            Some((_, "OPERATOR-PRECONDITION", "START")) => {
                lines.pos += 1;
                let (_, name) = lines.value("OPERATOR-PRECONDITION-NAME")?;
                // MissionLab writes no parameters for preconditions; accept and skip any.
                while lines.is("OPERATOR-PRECONDITION-PARM", "START") {
                    parse_params(lines, "OPERATOR-PRECONDITION-PARM")?;
                }
                lines.expect("OPERATOR-PRECONDITION", "END")?;
                preconditions.push(name.to_string());
            }
            Some((eline, "OPERATOR-EFFECT", "START")) => {
                lines.pos += 1;
                let (_, trigger) = lines.value("OPERATOR-EFFECT-NAME")?;
                let (_, to) = lines.value("OPERATOR-EFFECT-INDEX")?;
                let mut eparams = Vec::new();
                while lines.is("OPERATOR-EFFECT-PARM", "START") {
                    eparams.push(parse_params(lines, "OPERATOR-EFFECT-PARM")?);
                }
                lines.expect("OPERATOR-EFFECT", "END")?;
                effects.push(Effect {
                    trigger: trigger.to_string(),
                    to: to.to_string(),
                    params: eparams,
                    line: eline,
                });
            }
            _ => return Err(lines.err_here("an OPERATOR- line or `OPERATOR END`")),
        }
    }
    let missing = |what: &str| {
        ParseError::new(line, 1, format!("expected the operator to have an {what} line, found none"))
    };
    Ok(Operator {
        behavior: behavior.ok_or_else(|| missing("OPERATOR-NAME"))?,
        index: index.ok_or_else(|| missing("OPERATOR-INDEX"))?,
        desc,
        params,
        preconditions,
        effects,
        line,
    })
}

fn parse_plan(lines: &mut Lines<'_>) -> Result<Plan, ParseError> {
    let line = lines.expect("DATA", "START")?;
    let mut architecture = None;
    loop {
        match lines.peek() {
            Some((_, "TYPE", _)) => lines.pos += 1,
            Some((_, "ARCHTYPE", v)) => {
                architecture = Some(v.to_string());
                lines.pos += 1;
            }
            _ => break,
        }
    }
    lines.expect("PLAN", "START")?;
    let mut operators = Vec::new();
    while lines.is("OPERATOR", "START") {
        operators.push(parse_operator(lines)?);
    }
    lines.expect("PLAN", "END")?;
    lines.expect("DATA", "END")?;
    if operators.is_empty() {
        return Err(ParseError::new(line, 1, "expected a plan of at least one OPERATOR, found none"));
    }
    Ok(Plan { architecture, operators, line })
}

/// Reads a node; `path` is the branch values above it. Leaves push themselves to `leaves`.
fn parse_node(
    lines: &mut Lines<'_>,
    path: &mut Vec<(String, String)>,
    leaves: &mut Vec<Leaf>,
    levels: &mut Vec<String>,
) -> Result<(), ParseError> {
    lines.expect("NODE", "START")?;
    let mut name: Option<String> = None;
    let mut leaf: Option<Leaf> = None;
    loop {
        match lines.peek() {
            Some((_, "NODE", "END")) => {
                lines.pos += 1;
                break;
            }
            // A leaf node has no NODE END: the edge that holds it closes it.
            Some((_, "NODE-EDGE-NEXTNODE", "END")) | Some((_, "DECISIONTREE", "END")) => break,
            Some((_, "NODE-NAME", v)) => {
                name = Some(v.to_string());
                if !levels.iter().any(|l| l == v) {
                    levels.push(v.to_string());
                }
                lines.pos += 1;
            }
            Some((_, "NODE-LEAF", _)) => lines.pos += 1,
            Some((_, "NODE-EDGE", "START")) => {
                lines.pos += 1;
                let (_, parent) = lines.value("NODE-EDGE-PARENT")?;
                let (_, value) = lines.value("NODE-EDGE-VALUE")?;
                let feature =
                    if parent.is_empty() { name.clone().unwrap_or_default() } else { parent.to_string() };
                lines.expect("NODE-EDGE-NEXTNODE", "START")?;
                path.push((feature, value.to_string()));
                parse_node(lines, path, leaves, levels)?;
                path.pop();
                lines.expect("NODE-EDGE-NEXTNODE", "END")?;
                lines.expect("NODE-EDGE", "END")?;
            }
            Some((_, "NODE-DATA", "START")) => {
                lines.pos += 1;
                let mut l =
                    Leaf { path: path.clone(), indexes: Vec::new(), statuses: Vec::new(), other: Vec::new() };
                loop {
                    match lines.peek() {
                        Some((_, "NODE-DATA", "END")) => {
                            lines.pos += 1;
                            break;
                        }
                        Some((_, "NODE-DATA-INDEXES", "START")) => {
                            lines.pos += 1;
                            while let Some((line, "NODE-DATA-INDEX", v)) = lines.peek() {
                                let i = v.parse::<usize>().map_err(|_| {
                                    ParseError::new(
                                        line,
                                        1,
                                        format!("expected a plan number (0, 1 ...), found `{}`", excerpt(v)),
                                    )
                                })?;
                                l.indexes.push((i, line));
                                lines.pos += 1;
                            }
                            lines.expect("NODE-DATA-INDEXES", "END")?;
                        }
                        Some((_, "NODE-DATA-STATUSES", "START")) => {
                            lines.pos += 1;
                            while let Some((_, "NODE-DATA-STATUS", v)) = lines.peek() {
                                l.statuses.push(v.to_string());
                                lines.pos += 1;
                            }
                            lines.expect("NODE-DATA-STATUSES", "END")?;
                        }
                        Some((_, "NODE-DATA-OTHERFEATURE", "START")) => {
                            lines.pos += 1;
                            let (_, n) = lines.value("NODE-DATA-OTHERFEATURE-NAME")?;
                            let (_, v) = lines.value("NODE-DATA-OTHERFEATURE-VALUE")?;
                            lines.expect("NODE-DATA-OTHERFEATURE", "END")?;
                            l.other.push((n.to_string(), v.to_string()));
                        }
                        _ => return Err(lines.err_here("a NODE-DATA- line or `NODE-DATA END`")),
                    }
                }
                leaf = Some(l);
            }
            _ => return Err(lines.err_here("a NODE- line or `NODE END`")),
        }
    }
    if let Some(l) = leaf {
        leaves.push(l);
    }
    Ok(())
}

/// A `.cbl` value made plain: braces and quotes off, `+` as a space.
fn plain(raw: &str) -> String {
    let v = raw.trim();
    let v = v.strip_prefix('{').and_then(|v| v.strip_suffix('}')).unwrap_or(v).trim();
    let v = if v.len() >= 2 && v.starts_with('"') && v.ends_with('"') { &v[1..v.len() - 1] } else { v };
    v.replace('+', " ")
}

fn typed(raw: &str, ty: Option<&ParamType>) -> Value {
    let v = plain(raw);
    let t = v.trim();
    match ty {
        Some(ParamType::Text | ParamType::Choice { .. } | ParamType::Objects | ParamType::Constraints) => {
            Value::Text(v)
        }
        Some(ParamType::Number { .. }) => t.parse::<f64>().map_or(Value::Text(v.clone()), Value::Float),
        Some(ParamType::Integer { .. }) => t.parse::<i64>().map_or(Value::Text(v.clone()), Value::Int),
        Some(ParamType::Bool) => match t {
            "true" | "TRUE" | "True" => Value::Bool(true),
            "false" | "FALSE" | "False" => Value::Bool(false),
            _ => Value::Text(v),
        },
        _ => {
            if let Ok(i) = t.parse::<i64>() {
                Value::Int(i)
            } else if let Ok(x) = t.parse::<f64>() {
                Value::Float(x)
            } else {
                Value::Text(v)
            }
        }
    }
}

fn params_of(kind: PrimitiveKind, prim: &str, raw: &[RawParam]) -> Result<Params, ParseError> {
    let spec = catalogue().primitive(kind, prim);
    let mut out = Params::new();
    for p in raw {
        let ty = spec.and_then(|s| s.param(&p.name)).map(|s| &s.ty);
        if out.insert(p.name.clone(), typed(&p.value, ty)).is_some() {
            return Err(ParseError::new(
                p.line,
                1,
                format!("expected each parameter once, found %{} again", p.name),
            ));
        }
    }
    Ok(out)
}

fn state_id_ok(id: &str) -> bool {
    !id.is_empty()
        && id != "Start"
        && id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

fn plan_fsa(plan: &Plan) -> Result<Fsa, ParseError> {
    let mut desc_count: BTreeMap<&str, usize> = BTreeMap::new();
    for op in &plan.operators {
        if let Some(d) = &op.desc {
            *desc_count.entry(d).or_default() += 1;
        }
    }
    let mut ids: BTreeMap<&str, String> = BTreeMap::new();
    let mut taken: BTreeSet<String> = BTreeSet::from(["Start".to_string()]);
    for op in &plan.operators {
        if ids.contains_key(op.index.as_str()) {
            return Err(ParseError::new(
                op.line,
                1,
                format!("expected each operator index once, found {} again", op.index),
            ));
        }
        let fallback = op.index.trim_start_matches('$').to_string();
        let id = match &op.desc {
            Some(d) if desc_count[d.as_str()] == 1 && state_id_ok(d) => d.clone(),
            _ => fallback.clone(),
        };
        let id = if taken.contains(&id) { fallback } else { id };
        taken.insert(id.clone());
        ids.insert(&op.index, id);
    }
    let mut states = vec![State {
        id: "Start".into(),
        behavior: "Stop".into(),
        params: Params::new(),
        run: None,
        editor: Editor::default(),
    }];
    let mut transitions = Vec::new();
    let immediate_targets: BTreeSet<&str> = plan
        .operators
        .iter()
        .flat_map(|o| o.effects.iter())
        .filter(|e| e.trigger == "Immediate")
        .map(|e| e.to.as_str())
        .collect();
    let first = plan
        .operators
        .iter()
        .find(|o| {
            o.preconditions.iter().any(|p| p == "Immediate") && !immediate_targets.contains(o.index.as_str())
        })
        .unwrap_or(&plan.operators[0]);
    transitions.push(Transition {
        from: "Start".into(),
        to: ids[first.index.as_str()].clone(),
        trigger: "Immediate".into(),
        params: Params::new(),
        editor: Editor::default(),
    });
    for op in &plan.operators {
        let id = ids[op.index.as_str()].clone();
        states.push(State {
            id: id.clone(),
            behavior: op.behavior.clone(),
            params: params_of(PrimitiveKind::Behavior, &op.behavior, &op.params)?,
            run: None,
            editor: Editor { label: op.desc.clone(), pos: None, source: Some(op.index.clone()) },
        });
        for e in &op.effects {
            let Some(to) = ids.get(e.to.as_str()) else {
                return Err(ParseError::new(
                    e.line,
                    1,
                    format!(
                        "expected the effect to lead to an operator of the plan, found {}, which the plan does not have",
                        e.to
                    ),
                ));
            };
            transitions.push(Transition {
                from: id.clone(),
                to: to.clone(),
                trigger: e.trigger.clone(),
                params: params_of(PrimitiveKind::Trigger, &e.trigger, &e.params)?,
                editor: Editor::default(),
            });
        }
    }
    Ok(Fsa::new("Start", states, transitions))
}

fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}

fn index_value(feature: &str, raw: &str) -> IndexValue {
    match IndexValue::parse(&plain(raw)) {
        IndexValue::Symbol(s) => IndexValue::Symbol(features::canonical_symbol(feature, &s)),
        other => other,
    }
}

/// Imports a `.cbl` library. `stem` (the file's name without `.cbl`) prefixes the case ids;
/// `now` is their creation time.
pub fn import(stem: &str, text: &str, now: Timestamp) -> Result<CblImport, ParseError> {
    let mut lines = Lines::new(text);
    let mut plans = Vec::new();
    while lines.is("DATA", "START") {
        plans.push(parse_plan(&mut lines)?);
    }
    let mut leaves = Vec::new();
    let mut levels = Vec::new();
    if lines.is("DECISIONTREE", "START") {
        lines.pos += 1;
        if lines.is("NODE", "START") {
            parse_node(&mut lines, &mut Vec::new(), &mut leaves, &mut levels)?;
        }
        lines.expect("DECISIONTREE", "END")?;
    }
    if lines.peek().is_some() {
        return Err(lines.err_here(if plans.is_empty() {
            "`DATA START`"
        } else {
            "`DATA START`, `DECISIONTREE START` or the end of the file"
        }));
    }
    if plans.is_empty() {
        return Err(ParseError::new(1, 1, "expected a case library of plans (`DATA START` ...), found none"));
    }
    let stem_slug = match slug(stem) {
        s if s.is_empty() => "cbl".to_string(),
        s => s,
    };
    // Which leaf indexes each plan.
    let mut leaf_of: BTreeMap<usize, &Leaf> = BTreeMap::new();
    let mut notes = Vec::new();
    for leaf in &leaves {
        for (i, line) in &leaf.indexes {
            if *i >= plans.len() {
                return Err(ParseError::new(
                    *line,
                    1,
                    format!("expected a plan number from 0 to {}, found {i}", plans.len() - 1),
                ));
            }
            if leaf_of.insert(*i, leaf).is_some() {
                notes.push(format!("plan {i} is indexed by two leaves; the last one is kept"));
            }
        }
    }
    let mut cases = Vec::with_capacity(plans.len());
    let mut used: BTreeSet<String> = BTreeSet::new();
    for (i, plan) in plans.iter().enumerate() {
        let fsa = plan_fsa(plan)?;
        let mut index = BTreeMap::new();
        let mut notes_for = Vec::new();
        let base = match leaf_of.get(&i) {
            Some(leaf) => {
                for (f, v) in leaf.path.iter().chain(&leaf.other) {
                    let name = features::canonical_feature(f);
                    index.insert(name.clone(), index_value(&name, v));
                }
                if !leaf.statuses.is_empty() {
                    notes_for.push(format!("MissionLab status {}", leaf.statuses.join(", ")));
                }
                leaf.path.iter().map(|(_, v)| slug(v)).collect::<Vec<_>>().join("-")
            }
            None => {
                notes.push(format!("plan {i} (line {}) is indexed by no leaf of the decision tree: imported with an empty index", plan.line));
                format!("plan{i}")
            }
        };
        let mut id = format!("{stem_slug}-{}", if base.is_empty() { format!("plan{i}") } else { base });
        id.truncate(60);
        if !used.insert(id.clone()) {
            id = format!("{id}-{i}");
            used.insert(id.clone());
        }
        let what = index.get(features::TASK).map_or_else(|| format!("plan {i}"), |t| t.to_string());
        let mut mission = Mission::new(id.clone());
        mission.architecture = plan.architecture.clone();
        mission.robots.push(RobotMission {
            id: "robot1".into(),
            actuator: Params::new(),
            editor: Editor::default(),
            fsa,
        });
        notes_for.insert(0, format!("Imported from MissionLab {stem}.cbl, plan {i} (line {}).", plan.line));
        cases.push(Case {
            id,
            name: format!("{what} ({stem}.cbl plan {i})"),
            kind: CaseKind::Task,
            index,
            weights: BTreeMap::new(),
            slots: Vec::new(),
            mission,
            author: format!("MissionLab ({stem}.cbl)"),
            notes: notes_for.join(" "),
            rating: Rating::default(),
            created: now,
            updated: now,
        });
    }
    Ok(CblImport { cases, notes, levels })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_lose_braces_quotes_and_pluses() {
        assert_eq!(plain("{\"Enemy+stop.\"}"), "Enemy stop.");
        assert_eq!(plain("{Mines+|+Friendly_Robots}"), "Mines | Friendly_Robots");
        assert_eq!(plain("{\"\"}"), "");
        assert_eq!(typed("{100}", Some(&ParamType::Number { min: 0.0, max: 1e5 })), Value::Float(100.0));
    }

    #[test]
    fn a_broken_library_names_the_line() {
        let text = "DATA START\nPLAN START\nOPERATOR START\nOPERATOR-NAME Stop\nOPERATOR-EFFECT START\n\
                    OPERATOR-EFFECT-NAME Immediate\nOPERATOR-EFFECT-INDEX $X\nOPERATOR-EFFECT END\n\
                    OPERATOR END\nPLAN END\nDATA END\n";
        let err = import("t", text, Timestamp(0)).unwrap_err();
        assert_eq!(err.to_string(), "3:1: expected the operator to have an OPERATOR-INDEX line, found none");
        let err = import("t", "DATA START\nPLAN START\nOPERATR START\n", Timestamp(0)).unwrap_err();
        assert_eq!(err.to_string(), "3:1: expected `PLAN END`, found `OPERATR START`");
        let err = import("t", "", Timestamp(0)).unwrap_err();
        assert!(err.message.contains("found none"), "{err}");
    }
}
