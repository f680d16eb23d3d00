//! armada's documents: telling a request, a team and a mission apart, reading any of them
//! from any of their formats, and summarising one for a person.

use crate::cdl;
use crate::error::ParseError;
use crate::fsa::Mission;
use crate::plan::{Plan, PlanStatus};
use crate::request::{self, Request, validate_request};
use crate::team::Team;
use crate::validate::{Diagnostic, validate_mission};
use crate::value::fmt_number;
use std::fmt::Write as _;

/// The formats documents come in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// MissionLab's `.feature.data` request.
    FeatureData,
    /// MissionLab's CDL mission.
    Cdl,
    /// armada's TOML (requests, teams, missions).
    Toml,
    /// JSON (requests, teams, missions).
    Json,
}

impl Format {
    /// How the format is called in messages.
    pub fn describe(self) -> &'static str {
        match self {
            Format::FeatureData => "MissionLab .feature.data",
            Format::Cdl => "MissionLab CDL",
            Format::Toml => "TOML",
            Format::Json => "JSON",
        }
    }
}

/// A document of any kind, as [`parse`] read it (its shape checked, its meaning not yet:
/// see [`Document::validate`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Document {
    /// A mission request: `.feature.data`, or TOML or JSON of kind `request`.
    Request(Request),
    /// A team file: TOML or JSON `[[robot]]` tables with no FSA.
    Team(Team),
    /// A mission: CDL, or TOML or JSON of kind `mission` (or robots with FSAs).
    Mission(Mission),
    /// A plan (a mission with how it was made).
    Plan(Box<Plan>),
}

impl Document {
    /// What kind of document it is, in a few words.
    pub fn kind(&self) -> &'static str {
        match self {
            Document::Request(_) => "mission request",
            Document::Team(_) => "team",
            Document::Mission(_) => "mission",
            Document::Plan(_) => "plan",
        }
    }

    /// Every problem in its meaning (its shape was checked when it was read).
    pub fn validate(&self) -> Vec<Diagnostic> {
        match self {
            Document::Request(r) => validate_request(r),
            Document::Team(_) => Vec::new(),
            Document::Mission(m) => validate_mission(m),
            Document::Plan(p) => p.validate(),
        }
    }
}

const FEATURE_DATA_WORDS: [&str; 10] = [
    "overlay",
    "cnp",
    "global-feature",
    "task",
    "coordinate",
    "geo-coordinate",
    "via-point",
    "feature",
    "task-constraints",
    "robot-constraints",
];

/// The `kind` a TOML or JSON document says it is (`"plan"`, `"scenario"` ...), if it reads as
/// a table with a string `kind`; what the CLI asks before choosing a reader.
pub fn declared_kind(format: Format, text: &str) -> Option<String> {
    match format {
        Format::Json => serde_json::from_str::<serde_json::Value>(text)
            .ok()
            .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(String::from)),
        Format::Toml => toml::from_str::<toml::Table>(text)
            .ok()
            .and_then(|t| t.get("kind").and_then(|k| k.as_str()).map(String::from)),
        _ => None,
    }
}

/// Tells the format of a document from its file name, or from its text where the name says
/// nothing (stdin, an unknown extension).
pub fn detect_format(file_name: &str, text: &str) -> Format {
    let lower = file_name.to_ascii_lowercase();
    if lower.ends_with(".feature.data") || lower.ends_with(".data") {
        return Format::FeatureData;
    }
    if lower.ends_with(".cdl") {
        return Format::Cdl;
    }
    if lower.ends_with(".json") {
        return Format::Json;
    }
    if lower.ends_with(".toml") {
        return Format::Toml;
    }
    let trimmed = text.trim_start();
    if trimmed.starts_with('{') {
        return Format::Json;
    }
    if trimmed.starts_with("/*") || trimmed.starts_with("bindArch") || trimmed.starts_with("instBP") {
        return Format::Cdl;
    }
    let first_line = trimmed.lines().next().unwrap_or("");
    let mut words = first_line.split_whitespace();
    if let (Some(w), second) = (words.next(), words.next()) {
        if FEATURE_DATA_WORDS.contains(&w) && second != Some("=") && !w.starts_with('[') {
            return Format::FeatureData;
        }
    }
    Format::Toml
}

/// What a TOML or JSON document says it is, by its `kind` or its telling keys.
enum Kind {
    Request,
    Team,
    Mission,
    Plan,
    /// A `kind` armada does not read, as written.
    Other(String),
}

/// Tells a TOML table's or JSON object's kind from its `kind` value, whether it has a key, and
/// whether any of its `robot` entries holds an `fsa` (a mission's robots do, a team's do not).
fn kind_of(kind: Option<&str>, has: &dyn Fn(&str) -> bool, robot_has_fsa: bool) -> Result<Kind, ParseError> {
    match kind {
        Some("request") => Ok(Kind::Request),
        Some("mission") => Ok(Kind::Mission),
        Some("team") => Ok(Kind::Team),
        Some("plan") => Ok(Kind::Plan),
        Some(other) => Ok(Kind::Other(other.to_string())),
        None if has("robot") && robot_has_fsa => Ok(Kind::Mission),
        None if has("robot") => Ok(Kind::Team),
        None if ["task", "globals", "cnp", "overlay", "tasks"].iter().any(|k| has(k)) => Ok(Kind::Request),
        None => Err(ParseError::new(
            1,
            1,
            "expected an armada document: a team (`[[robot]]` tables with id, vehicle and position), \
             a request (`[[task]]` tables, `[globals]`) or a mission (kind = \"mission\"), found none of these",
        )),
    }
}

/// One format's reader of each kind of document.
struct Readers {
    request: fn(&str) -> Result<Request, ParseError>,
    team: fn(&str) -> Result<Team, ParseError>,
    mission: fn(&str) -> Result<Mission, ParseError>,
    plan: fn(&str) -> Result<Plan, ParseError>,
}

const TOML_READERS: Readers = Readers {
    request: request::toml_form::parse,
    team: Team::from_toml,
    mission: Mission::from_toml,
    plan: Plan::from_toml,
};

const JSON_READERS: Readers = Readers {
    request: Request::from_json,
    team: Team::from_json,
    mission: Mission::from_json,
    plan: Plan::from_json,
};

impl Kind {
    /// Reads `text` as a document of this kind with the format's readers.
    fn read(self, text: &str, readers: &Readers) -> Result<Document, ParseError> {
        match self {
            Kind::Request => Ok(Document::Request((readers.request)(text)?)),
            Kind::Team => Ok(Document::Team((readers.team)(text)?)),
            Kind::Mission => Ok(Document::Mission((readers.mission)(text)?)),
            Kind::Plan => Ok(Document::Plan(Box::new((readers.plan)(text)?))),
            Kind::Other(k) => Err(unknown_kind(text, &k)),
        }
    }
}

/// Reads a document of the given format. `name` names a mission imported from CDL (which
/// has no name of its own).
pub fn parse(format: Format, name: &str, text: &str) -> Result<Document, ParseError> {
    match format {
        Format::FeatureData => Ok(Document::Request(request::feature_data::parse(text)?)),
        Format::Cdl => Ok(Document::Mission(cdl::import(name, text)?)),
        Format::Toml => {
            let table: toml::Table = toml::from_str(text).map_err(|e| ParseError::from_toml(text, &e))?;
            let robot_has_fsa = match table.get("robot") {
                Some(toml::Value::Array(a)) => a.iter().any(|r| r.get("fsa").is_some()),
                _ => false,
            };
            let kind = table.get("kind").and_then(|k| k.as_str());
            kind_of(kind, &|k| table.contains_key(k), robot_has_fsa)?.read(text, &TOML_READERS)
        }
        Format::Json => {
            let v: serde_json::Value = serde_json::from_str(text).map_err(|e| ParseError::from_json(&e))?;
            let Some(obj) = v.as_object() else {
                return Err(ParseError::new(1, 1, "expected a JSON object, found another JSON value"));
            };
            let robot_has_fsa = match obj.get("robot") {
                Some(serde_json::Value::Array(a)) => a.iter().any(|r| r.get("fsa").is_some()),
                _ => false,
            };
            let kind = obj.get("kind").and_then(|k| k.as_str());
            kind_of(kind, &|k| obj.contains_key(k), robot_has_fsa)?.read(text, &JSON_READERS)
        }
    }
}

fn unknown_kind(text: &str, kind: &str) -> ParseError {
    let offset = text.find("kind").unwrap_or(0);
    ParseError::at_offset(
        text,
        offset,
        format!("expected kind \"request\", \"team\", \"mission\" or \"plan\", found kind \"{kind}\""),
    )
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// A summary of a document for a person: what it is and what it holds.
pub fn summary(doc: &Document, format: Format) -> String {
    let mut out = String::new();
    match doc {
        Document::Request(r) => summarise_request(&mut out, r, format),
        Document::Team(t) => summarise_team(&mut out, t, format),
        Document::Plan(p) => summarise_plan(&mut out, p, format),
        Document::Mission(m) => summarise_mission(&mut out, m, format),
    }
    out
}

/// A request's overlay, allocation mode, globals, tasks (with their via points, features and
/// constraints) and robot constraints, a line each.
fn summarise_request(out: &mut String, r: &Request, format: Format) {
    let _ = writeln!(out, "a mission request ({})", format.describe());
    if let Some(o) = &r.overlay {
        let _ = writeln!(out, "  overlay: {o}");
    }
    if let Some(m) = r.cnp {
        let _ = writeln!(out, "  allocation: {} ({})", m.describe(), m.feature_data_name());
    }
    if !r.globals.is_empty() {
        let _ = writeln!(out, "  globals:");
        for g in &r.globals {
            let _ = writeln!(out, "    {} = {}", g.name, g.value);
        }
    }
    let _ = writeln!(out, "  {}:", plural(r.tasks.len(), "task", "tasks"));
    for t in &r.tasks {
        let at = match t.location {
            Some([x, y]) => format!(" at ({}, {})", fmt_number(x), fmt_number(y)),
            None => String::new(),
        };
        let _ = writeln!(out, "    task {} {}{at}", t.id, t.name);
        if !t.via.is_empty() {
            let via: Vec<String> =
                t.via.iter().map(|[x, y]| format!("({}, {})", fmt_number(*x), fmt_number(*y))).collect();
            let _ = writeln!(out, "      via: {}", via.join(", "));
        }
        if !t.features.is_empty() {
            let _ = writeln!(out, "      features: {}", features_line(&t.features));
        }
        match &t.constraints {
            Some(cs) if !cs.is_empty() => {
                let _ = writeln!(out, "      constraints: {}", features_line(cs));
            }
            Some(_) => {
                let _ = writeln!(out, "      constraints: none");
            }
            None => {}
        }
    }
    for rc in &r.robot_constraints {
        let _ = writeln!(out, "  robot {} \"{}\": {}", rc.id, rc.name, features_line(&rc.constraints));
    }
}

/// Features as `NAME = VALUE, ...`.
fn features_line(features: &[request::Feature]) -> String {
    features.iter().map(|f| format!("{} = {}", f.name, f.value)).collect::<Vec<_>>().join(", ")
}

/// A team's size, then a line per robot, ids padded to one width.
fn summarise_team(out: &mut String, t: &Team, format: Format) {
    let _ = writeln!(out, "a team of {} ({})", plural(t.robots.len(), "robot", "robots"), format.describe());
    let width = crate::columns::width(t.robots.iter().map(|r| r.id.chars().count()), 0);
    for r in &t.robots {
        let mut line = format!(
            "  {:width$}  {} at ({}, {}), speed {}, fuel {}%",
            r.id,
            r.vehicle,
            fmt_number(r.position[0]),
            fmt_number(r.position[1]),
            fmt_number(r.speed()),
            fmt_number((r.fuel * 100.0 * 10.0).round() / 10.0),
        );
        if r.stealthy {
            line.push_str(", stealthy");
        }
        if !r.sensors.is_empty() {
            let s: Vec<&str> = r.sensors.iter().map(|s| s.name()).collect();
            let _ = write!(line, ", sensors {}", s.join(" "));
        }
        if !r.payloads.is_empty() {
            let _ = write!(line, ", payloads {}", r.payloads.join(" "));
        }
        let _ = writeln!(out, "{line}");
    }
}

/// A plan's status and counts, then its assignments and failures, a line each.
fn summarise_plan(out: &mut String, p: &Plan, format: Format) {
    let status = match p.status {
        PlanStatus::Ok => "every task has a robot",
        PlanStatus::Failed => "some tasks have no robot",
    };
    let _ = writeln!(
        out,
        "a plan \"{}\" ({}, {} design): {status}; {}, {}",
        p.name,
        format.describe(),
        p.design.describe(),
        plural(p.assignments.len(), "assignment", "assignments"),
        plural(p.robots.len(), "robot FSA", "robot FSAs")
    );
    for a in &p.assignments {
        let _ = writeln!(
            out,
            "  task {} {} -> {} (bid {:.3}, case {})",
            a.task_id, a.task, a.robot, a.bid, a.case_id
        );
    }
    for f in &p.failures {
        let _ = writeln!(out, "  task {} {}: no robot: {}", f.task_id, f.task, f.reason);
    }
}

/// A mission's counts, its globals, then a line per FSA.
fn summarise_mission(out: &mut String, m: &Mission, format: Format) {
    let arch = m.architecture.as_ref().map(|a| format!(", architecture {a}")).unwrap_or_default();
    let _ = writeln!(
        out,
        "a mission \"{}\" ({}{arch}): {}, {}",
        m.name,
        format.describe(),
        plural(m.robots.len(), "robot", "robots"),
        plural(m.sub_fsas.len(), "sub-FSA", "sub-FSAs")
    );
    for (k, v) in &m.globals {
        let _ = writeln!(out, "  global {k} = {v}");
    }
    for (owner, fsa) in m.fsas() {
        let who = match owner {
            crate::fsa::FsaOwner::Robot(id) => format!("robot {id}"),
            crate::fsa::FsaOwner::SubFsa(name) => format!("sub-FSA {name}"),
        };
        let _ = writeln!(
            out,
            "  {who}: {}, {}, starts in {}",
            plural(fsa.states.len(), "state", "states"),
            plural(fsa.transitions.len(), "transition", "transitions"),
            fsa.start
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_declared_kind_is_read_from_toml_and_json_alone() {
        assert_eq!(declared_kind(Format::Toml, "kind = \"scenario\"\n").as_deref(), Some("scenario"));
        assert_eq!(declared_kind(Format::Json, "{\"kind\": \"plan\"}").as_deref(), Some("plan"));
        assert_eq!(declared_kind(Format::Toml, "kind = 3\n"), None);
        assert_eq!(declared_kind(Format::Json, "[1]"), None);
        assert_eq!(declared_kind(Format::Cdl, "kind = \"plan\""), None);
    }

    #[test]
    fn formats_are_told_by_name_then_by_content() {
        assert_eq!(detect_format("x.feature.data", ""), Format::FeatureData);
        assert_eq!(detect_format("x.CDL", ""), Format::Cdl);
        assert_eq!(detect_format("", "  {\"kind\": 1}"), Format::Json);
        assert_eq!(detect_format("", "/* cfgedit */\nbindArch AuRA.naval;"), Format::Cdl);
        assert_eq!(detect_format("", "overlay shore_ovl\ncnp X\n"), Format::FeatureData);
        assert_eq!(detect_format("", "task = 3\n"), Format::Toml);
        assert_eq!(detect_format("", "[[robot]]\nid = \"a\"\n"), Format::Toml);
    }

    #[test]
    fn toml_documents_are_told_apart_by_kind_or_keys() {
        let team = "[[robot]]\nid = \"a\"\nvehicle = \"UAV\"\nposition = [0, 0]\n";
        assert!(matches!(parse(Format::Toml, "t", team).unwrap(), Document::Team(_)));
        let req = "[[task]]\nid = 1\nname = \"EODTask\"\n";
        assert!(matches!(parse(Format::Toml, "t", req).unwrap(), Document::Request(_)));
        let err = parse(Format::Toml, "t", "x = 1\n").unwrap_err();
        assert!(err.message.starts_with("expected an armada document"));
        let err = parse(Format::Toml, "t", "a = 1\nkind = \"case\"\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "2:1: expected kind \"request\", \"team\", \"mission\" or \"plan\", found kind \"case\""
        );
    }
}
