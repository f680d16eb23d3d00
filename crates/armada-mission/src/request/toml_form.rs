//! armada's TOML form of a request: the same content as `.feature.data`, written as people
//! write it.
//!
//! ```toml
//! kind = "request"
//! overlay = "shore_ovl"
//! cnp = "premission"            # disabled | premission | runtime | hybrid
//!
//! [globals]
//! NumberOfRobots = 41
//! MaxVelocity = 5.0
//!
//! [[task]]
//! id = 2
//! name = "InterceptTask"
//! location = [410.88, 254.08]
//! features = { ENVIRONMENT = "AIR", MISSION_STEALTHINESS = "NOT_STEALTHY" }
//! constraints = { ENVIRONMENT = "AIR", MISSION_STEALTHINESS = "NOT_STEALTHY" }
//! ```
//!
//! A feature of armada's vocabulary is written by its value alone: a toggle's option (or
//! `true`/`false` for a True/False toggle), a slider's number, a list of zones, a list of
//! strings. Its id and options come from the vocabulary. Any other feature is written in full:
//! `NAME = { id = 5, type = "toggle", options = ["A", "B"], selected = 0 }` (types `toggle`,
//! `slider1`, `slider10`, `slider100`, `polygons`, `strings`). Conversion to and from
//! `.feature.data` keeps everything, in order.

use super::{CnpMode, Feature, FeatureValue, REQUEST_VERSION, Request, RobotConstraints, SliderScale, Task};
use crate::error::ParseError;
use crate::suggest::did_you_mean;
use crate::value::Point;
use crate::vocabulary::{FeatureScope, FeatureSpec, OptionType, vocabulary};
use serde::Deserialize;
use serde::de::{Deserializer, MapAccess, Visitor};
use std::fmt;
use std::fmt::Write as _;
use toml::Spanned;

/// A TOML table read in document order, with the place of each value.
#[derive(Default)]
struct Entries(Vec<(String, Spanned<toml::Value>)>);

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Entries;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a table of features")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Entries, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, Spanned<toml::Value>>()? {
                    out.push((k, v));
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(V)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRequest {
    kind: Option<Spanned<String>>,
    version: Option<Spanned<u32>>,
    overlay: Option<String>,
    cnp: Option<Spanned<String>>,
    #[serde(default)]
    globals: Entries,
    #[serde(default)]
    task: Vec<RawTask>,
    #[serde(default)]
    robot_constraints: Vec<RawRobotConstraints>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    id: Spanned<u32>,
    name: String,
    location: Option<Spanned<Vec<f64>>>,
    geo: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    via: Vec<Spanned<Vec<f64>>>,
    #[serde(default)]
    features: Entries,
    constraints: Option<Entries>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobotConstraints {
    id: Spanned<u32>,
    name: String,
    #[serde(default)]
    constraints: Entries,
}

struct Ctx<'a> {
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: std::ops::Range<usize>, msg: impl Into<String>) -> ParseError {
        ParseError::at_offset(self.text, span.start, msg)
    }

    fn point(&self, v: &Spanned<Vec<f64>>, what: &str) -> Result<Point, ParseError> {
        match v.get_ref().as_slice() {
            [a, b] if a.is_finite() && b.is_finite() => Ok([*a, *b]),
            [_, _] => Err(self.err(v.span(), format!("expected {what} of finite numbers"))),
            other => Err(self
                .err(v.span(), format!("expected {what} [x, y], found a list of {} numbers", other.len()))),
        }
    }

    fn features(&self, entries: &Entries, scope: FeatureScope) -> Result<Vec<Feature>, ParseError> {
        let mut out: Vec<Feature> = Vec::new();
        for (name, value) in &entries.0 {
            let f = self.feature(name, value, scope)?;
            if let Some(other) = out.iter().find(|g| g.id == f.id) {
                return Err(self.err(
                    value.span(),
                    format!(
                        "expected a feature id of its own, found id {} as \"{}\" already has",
                        f.id, other.name
                    ),
                ));
            }
            out.push(f);
        }
        Ok(out)
    }

    fn feature(
        &self,
        name: &str,
        value: &Spanned<toml::Value>,
        scope: FeatureScope,
    ) -> Result<Feature, ParseError> {
        let span = value.span();
        if let toml::Value::Table(t) = value.get_ref() {
            return self.full_feature(name, t, span);
        }
        let vocab = vocabulary();
        let Some(spec) = vocab.feature(scope, name) else {
            let list = vocab.features(scope);
            return Err(self.err(
                span,
                format!(
                    "expected a feature of armada's vocabulary ({}), found \"{name}\"{} (a feature of your own is \
                     written in full: {name} = {{ id = ..., type = \"toggle\", options = [...], selected = 0 }})",
                    list.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", "),
                    did_you_mean(name, list.iter().map(|f| f.name.as_str()))
                ),
            ));
        };
        let value = self.short_value(spec, value.get_ref(), span)?;
        Ok(Feature { id: spec.id, name: name.to_string(), value })
    }

    fn short_value(
        &self,
        spec: &FeatureSpec,
        v: &toml::Value,
        span: std::ops::Range<usize>,
    ) -> Result<FeatureValue, ParseError> {
        let found = describe(v);
        match spec.option_type {
            OptionType::Toggle => {
                let is_bool_toggle = spec.options == ["True", "False"];
                let chosen = match v {
                    toml::Value::String(s) => s.clone(),
                    toml::Value::Boolean(b) if is_bool_toggle => {
                        if *b { "True" } else { "False" }.to_string()
                    }
                    _ => String::new(),
                };
                match spec.options.iter().position(|o| *o == chosen) {
                    Some(selected) => Ok(FeatureValue::Toggle { options: spec.options.clone(), selected }),
                    None => Err(self.err(
                        span,
                        format!(
                            "expected {} one of {}{}, found {found}{}",
                            spec.name,
                            spec.options.join(", "),
                            if is_bool_toggle { " (or true / false)" } else { "" },
                            did_you_mean(&chosen, spec.options.iter().map(String::as_str))
                        ),
                    )),
                }
            }
            OptionType::Slider1 | OptionType::Slider10 | OptionType::Slider100 => match number(v) {
                Some(value) => Ok(FeatureValue::Slider {
                    scale: SliderScale::of(spec.option_type).unwrap_or(SliderScale::Slider10),
                    value,
                }),
                None => Err(self.err(span, format!("expected {} as a number, found {found}", spec.name))),
            },
            OptionType::Polygons => {
                let polygons = polygons(v).ok_or_else(|| {
                    self.err(span, format!("expected {} as a list of zones [[[x, y], ...], ...], each of three corners or more, found {found}", spec.name))
                })?;
                Ok(FeatureValue::Polygons { polygons, selected: 0 })
            }
            OptionType::Strings => {
                let values = strings(v).ok_or_else(|| {
                    self.err(
                        span,
                        format!("expected {} as a string or a list of strings, found {found}", spec.name),
                    )
                })?;
                Ok(FeatureValue::Strings { values, selected: 0 })
            }
        }
    }

    fn full_feature(
        &self,
        name: &str,
        t: &toml::Table,
        span: std::ops::Range<usize>,
    ) -> Result<Feature, ParseError> {
        let err = |msg: String| self.err(span.clone(), format!("feature \"{name}\": {msg}"));
        let Some(ty) = t.get("type") else {
            return Err(err(
                "expected a full feature { id = ..., type = ..., ... }, found a table with no `type`".into(),
            ));
        };
        let option_type = match ty.as_str() {
            Some("toggle") => OptionType::Toggle,
            Some("slider1") => OptionType::Slider1,
            Some("slider10") => OptionType::Slider10,
            Some("slider100") => OptionType::Slider100,
            Some("polygons") => OptionType::Polygons,
            Some("strings") => OptionType::Strings,
            _ => {
                return Err(err(format!(
                    "expected type toggle, slider1, slider10, slider100, polygons or strings, found {}",
                    describe(ty)
                )));
            }
        };
        let allowed: &[&str] = match option_type {
            OptionType::Toggle => &["id", "type", "options", "selected"],
            OptionType::Polygons => &["id", "type", "polygons", "selected"],
            OptionType::Strings => &["id", "type", "values", "selected"],
            _ => &["id", "type", "value"],
        };
        if let Some(k) = t.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(err(format!("unknown field `{k}`, expected one of {}", allowed.join(", "))));
        }
        let id = match t.get("id") {
            Some(toml::Value::Integer(i)) if *i >= 0 && *i <= i64::from(u32::MAX) => *i as u32,
            Some(v) => return Err(err(format!("expected id as a whole number, found {}", describe(v)))),
            None => return Err(err("missing field `id`".into())),
        };
        let selected = match t.get("selected") {
            None => 0,
            Some(toml::Value::Integer(i)) if *i >= 0 => *i as usize,
            Some(v) => {
                return Err(err(format!("expected selected as an index from 0, found {}", describe(v))));
            }
        };
        let value = match option_type {
            OptionType::Toggle => {
                let options = t
                    .get("options")
                    .and_then(strings)
                    .ok_or_else(|| err("expected options as a list of strings".into()))?;
                if selected >= options.len() {
                    return Err(err(format!(
                        "expected selected from 0 to {}, found {selected}",
                        options.len().saturating_sub(1)
                    )));
                }
                FeatureValue::Toggle { options, selected }
            }
            OptionType::Polygons => FeatureValue::Polygons {
                polygons: t
                    .get("polygons")
                    .map_or(Some(Vec::new()), polygons)
                    .ok_or_else(|| err("expected polygons as a list of zones [[[x, y], ...], ...]".into()))?,
                selected,
            },
            OptionType::Strings => FeatureValue::Strings {
                values: t
                    .get("values")
                    .map_or(Some(Vec::new()), strings)
                    .ok_or_else(|| err("expected values as a list of strings".into()))?,
                selected,
            },
            slider => FeatureValue::Slider {
                scale: SliderScale::of(slider).unwrap_or(SliderScale::Slider10),
                value: t
                    .get("value")
                    .and_then(number)
                    .ok_or_else(|| err("expected value as a number".into()))?,
            },
        };
        Ok(Feature { id, name: name.to_string(), value })
    }
}

fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Array(_) => "a list".to_string(),
        toml::Value::Table(_) => "a table".to_string(),
        toml::Value::Datetime(d) => d.to_string(),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) if f.is_finite() => Some(*f),
        _ => None,
    }
}

fn strings(v: &toml::Value) -> Option<Vec<String>> {
    match v {
        toml::Value::String(s) => Some(vec![s.clone()]),
        toml::Value::Array(items) => items.iter().map(|i| i.as_str().map(String::from)).collect(),
        _ => None,
    }
}

fn polygons(v: &toml::Value) -> Option<Vec<Vec<Point>>> {
    let toml::Value::Array(zones) = v else { return None };
    zones
        .iter()
        .map(|z| {
            let toml::Value::Array(pts) = z else { return None };
            if pts.len() < 3 {
                return None;
            }
            pts.iter()
                .map(|p| match p {
                    toml::Value::Array(xy) if xy.len() == 2 => Some([number(&xy[0])?, number(&xy[1])?]),
                    _ => None,
                })
                .collect()
        })
        .collect()
}

/// The CNP modes as armada's TOML names them.
fn cnp_from_name(name: &str) -> Option<CnpMode> {
    match name {
        "disabled" => Some(CnpMode::Disabled),
        "premission" | "pre-mission" => Some(CnpMode::Premission),
        "runtime" => Some(CnpMode::Runtime),
        "hybrid" | "premission_and_runtime" => Some(CnpMode::Hybrid),
        _ => None,
    }
}

fn cnp_name(mode: CnpMode) -> &'static str {
    match mode {
        CnpMode::Disabled => "disabled",
        CnpMode::Premission => "premission",
        CnpMode::Runtime => "runtime",
        CnpMode::Hybrid => "hybrid",
    }
}

/// Reads a request from armada's TOML form.
pub fn parse(text: &str) -> Result<Request, ParseError> {
    let raw: RawRequest = toml::from_str(text).map_err(|e| ParseError::from_toml(text, &e))?;
    let cx = Ctx { text };
    if let Some(k) = &raw.kind {
        if k.get_ref() != "request" {
            return Err(cx.err(k.span(), format!("expected kind = \"request\", found \"{}\"", k.get_ref())));
        }
    }
    if let Some(v) = &raw.version {
        if *v.get_ref() != REQUEST_VERSION {
            return Err(cx.err(
                v.span(),
                format!(
                    "this armada reads requests of version {REQUEST_VERSION}, found version {}",
                    v.get_ref()
                ),
            ));
        }
    }
    let cnp = match &raw.cnp {
        None => None,
        Some(m) => Some(cnp_from_name(m.get_ref()).ok_or_else(|| {
            cx.err(
                m.span(),
                format!(
                    "expected cnp = \"disabled\", \"premission\", \"runtime\" or \"hybrid\", found \"{}\"",
                    m.get_ref()
                ),
            )
        })?),
    };
    let globals = cx.features(&raw.globals, FeatureScope::Global)?;
    let mut tasks: Vec<Task> = Vec::new();
    for t in &raw.task {
        if tasks.iter().any(|u| u.id == *t.id.get_ref()) {
            return Err(cx.err(
                t.id.span(),
                format!("expected a task id of its own, found id {} again", t.id.get_ref()),
            ));
        }
        tasks.push(Task {
            id: *t.id.get_ref(),
            name: t.name.clone(),
            location: t.location.as_ref().map(|p| cx.point(p, "a location")).transpose()?,
            geo: t.geo.as_ref().map(|p| cx.point(p, "a geo location [latitude, longitude]")).transpose()?,
            via: t.via.iter().map(|p| cx.point(p, "a via point")).collect::<Result<_, _>>()?,
            features: cx.features(&t.features, FeatureScope::Task)?,
            constraints: t.constraints.as_ref().map(|c| cx.features(c, FeatureScope::Task)).transpose()?,
        });
    }
    let mut robot_constraints: Vec<RobotConstraints> = Vec::new();
    for rc in &raw.robot_constraints {
        if robot_constraints.iter().any(|r| r.id == *rc.id.get_ref()) {
            return Err(cx.err(
                rc.id.span(),
                format!(
                    "expected one robot_constraints block per robot, found robot {} again",
                    rc.id.get_ref()
                ),
            ));
        }
        robot_constraints.push(RobotConstraints {
            id: *rc.id.get_ref(),
            name: rc.name.clone(),
            constraints: cx.features(&rc.constraints, FeatureScope::Robot)?,
        });
    }
    Ok(Request {
        kind: "request".into(),
        version: REQUEST_VERSION,
        overlay: raw.overlay,
        cnp,
        globals,
        tasks,
        robot_constraints,
    })
}

fn point_value(p: &Point) -> toml::Value {
    toml::Value::Array(vec![toml::Value::Float(p[0]), toml::Value::Float(p[1])])
}

/// The TOML value of a feature: its short form where armada's vocabulary has it as it is,
/// its full form otherwise.
fn feature_value(f: &Feature, scope: FeatureScope) -> toml::Value {
    let spec = vocabulary().feature(scope, &f.name);
    let short_fits = spec.is_some_and(|s| {
        s.id == f.id
            && s.option_type == f.value.option_type()
            && match &f.value {
                FeatureValue::Toggle { options, .. } => *options == s.options,
                FeatureValue::Polygons { selected, .. } | FeatureValue::Strings { selected, .. } => {
                    *selected == 0
                }
                FeatureValue::Slider { .. } => true,
            }
    });
    let polys = |ps: &[Vec<Point>]| {
        toml::Value::Array(
            ps.iter().map(|p| toml::Value::Array(p.iter().map(point_value).collect())).collect(),
        )
    };
    let strs = |vs: &[String]| toml::Value::Array(vs.iter().cloned().map(toml::Value::String).collect());
    if short_fits {
        return match &f.value {
            FeatureValue::Toggle { options, selected } => {
                let chosen = options[*selected].clone();
                if *options == ["True", "False"] {
                    toml::Value::Boolean(chosen == "True")
                } else {
                    toml::Value::String(chosen)
                }
            }
            FeatureValue::Slider { value, .. } => toml::Value::Float(*value),
            FeatureValue::Polygons { polygons, .. } => polys(polygons),
            FeatureValue::Strings { values, .. } => strs(values),
        };
    }
    let mut t = toml::Table::new();
    t.insert("id".into(), toml::Value::Integer(i64::from(f.id)));
    t.insert("type".into(), toml::Value::String(f.value.option_type().name().into()));
    match &f.value {
        FeatureValue::Toggle { options, selected } => {
            t.insert("options".into(), strs(options));
            t.insert("selected".into(), toml::Value::Integer(*selected as i64));
        }
        FeatureValue::Slider { value, .. } => {
            t.insert("value".into(), toml::Value::Float(*value));
        }
        FeatureValue::Polygons { polygons, selected } => {
            t.insert("polygons".into(), polys(polygons));
            t.insert("selected".into(), toml::Value::Integer(*selected as i64));
        }
        FeatureValue::Strings { values, selected } => {
            t.insert("values".into(), strs(values));
            t.insert("selected".into(), toml::Value::Integer(*selected as i64));
        }
    }
    toml::Value::Table(t)
}

/// A key as TOML writes it: bare where it can be, quoted otherwise.
fn key(k: &str) -> String {
    if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        k.to_string()
    } else {
        toml::Value::String(k.to_string()).to_string()
    }
}

/// A value in TOML's inline syntax; whole slider values as integers, as people write them.
fn inline(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) if f.fract() == 0.0 && f.abs() < 1e15 => format!("{}", *f as i64),
        other => other.to_string(),
    }
}

/// Writes `[header]` and one `NAME = value` line per feature, in order. Full-form features are
/// inline tables, so the order survives (a sub-table would have to come last).
fn write_features(out: &mut String, header: &str, list: &[Feature], scope: FeatureScope) {
    let _ = writeln!(out, "\n[{header}]");
    for f in list {
        let _ = writeln!(out, "{} = {}", key(&f.name), inline(&feature_value(f, scope)));
    }
}

/// Writes a request in armada's TOML form.
pub fn write(req: &Request) -> String {
    let s = |v: &str| toml::Value::String(v.to_string()).to_string();
    let mut out = String::new();
    let _ = writeln!(out, "kind = \"request\"\nversion = {REQUEST_VERSION}");
    if let Some(o) = &req.overlay {
        let _ = writeln!(out, "overlay = {}", s(o));
    }
    if let Some(m) = req.cnp {
        let _ = writeln!(out, "cnp = \"{}\"", cnp_name(m));
    }
    if !req.globals.is_empty() {
        write_features(&mut out, "globals", &req.globals, FeatureScope::Global);
    }
    for t in &req.tasks {
        let _ = writeln!(out, "\n[[task]]\nid = {}\nname = {}", t.id, s(&t.name));
        if let Some(p) = &t.location {
            let _ = writeln!(out, "location = {}", point_value(p));
        }
        if let Some(p) = &t.geo {
            let _ = writeln!(out, "geo = {}", point_value(p));
        }
        if !t.via.is_empty() {
            let _ = writeln!(out, "via = {}", toml::Value::Array(t.via.iter().map(point_value).collect()));
        }
        if !t.features.is_empty() {
            write_features(&mut out, "task.features", &t.features, FeatureScope::Task);
        }
        if let Some(cs) = &t.constraints {
            write_features(&mut out, "task.constraints", cs, FeatureScope::Task);
        }
    }
    for rc in &req.robot_constraints {
        let _ = writeln!(out, "\n[[robot_constraints]]\nid = {}\nname = {}", rc.id, s(&rc.name));
        write_features(&mut out, "robot_constraints.constraints", &rc.constraints, FeatureScope::Robot);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::request::feature_data;

    const FIG8_TOML: &str = r#"
overlay = "shore_ovl"
cnp = "premission"

[globals]
NumberOfRobots = 41
MaxVelocity = 5.0
Aggressiveness = 0.25

[[task]]
id = 2
name = "InterceptTask"
location = [410.88, 254.08]
features = { ENVIRONMENT = "AIR", MISSION_STEALTHINESS = "NOT_STEALTHY" }
constraints = { ENVIRONMENT = "AIR", MISSION_STEALTHINESS = "NOT_STEALTHY" }
"#;

    #[test]
    fn the_toml_form_of_fig8_is_the_same_request() {
        let from_toml = parse(FIG8_TOML).unwrap();
        let from_fd = feature_data::parse(feature_data::tests::FIG8).unwrap();
        assert_eq!(from_toml, from_fd);
    }

    #[test]
    fn conversion_both_ways_keeps_everything() {
        let r = feature_data::parse(feature_data::tests::FIG8).unwrap();
        let toml = write(&r);
        assert_eq!(parse(&toml).unwrap(), r);
        assert_eq!(feature_data::parse(&feature_data::write(&parse(&toml).unwrap()).unwrap()).unwrap(), r);
    }

    #[test]
    fn features_outside_the_vocabulary_are_written_in_full() {
        let text = "[[task]]\nid = 1\nname = \"X\"\nconstraints = {}\n\
                    [task.features]\nSPEED = { id = 12, type = \"slider10\", value = 3 }\n\
                    ENVIRONMENT = { id = 0, type = \"toggle\", options = [\"AIR\", \"SEA\"], selected = 1 }\n\
                    EO_IR = true\n";
        let r = parse(text).unwrap();
        let t = &r.tasks[0];
        assert_eq!(t.features[0].value, FeatureValue::Slider { scale: SliderScale::Slider10, value: 3.0 });
        assert_eq!(t.features[1].value.chosen(), Some("SEA"));
        assert_eq!(t.features[2].value.chosen(), Some("True"));
        assert_eq!(t.constraints, Some(vec![]));
        let back = parse(&write(&r)).unwrap();
        assert_eq!(back, r);
        assert!(write(&r).contains("EO_IR = true"));
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn errors_say_where_and_what() {
        assert_eq!(
            err("[[task]]\nid = 1\nname = \"X\"\nfeatures = { ENVIRONMENT = \"AIRR\" }\n"),
            "4:28: expected ENVIRONMENT one of AIR, SURFACE, UNDERWATER, GROUND, found \"AIRR\"; did you mean \"AIR\"?"
        );
        assert!(
            err("[[task]]\nid = 1\nname = \"X\"\nfeatures = { ENVIRONMNT = \"AIR\" }\n")
                .starts_with("4:27: expected a feature of armada's vocabulary (ENVIRONMENT, ")
        );
        assert_eq!(
            err("cnp = \"later\"\n"),
            "1:7: expected cnp = \"disabled\", \"premission\", \"runtime\" or \"hybrid\", found \"later\""
        );
        assert_eq!(
            err("[[task]]\nid = 1\nname = \"X\"\nlocation = [1, 2, 3]\n"),
            "4:12: expected a location [x, y], found a list of 3 numbers"
        );
        assert_eq!(
            err("[globals]\nMaxVelocity = \"fast\"\n"),
            "2:15: expected MaxVelocity as a number, found \"fast\""
        );
        assert_eq!(err("kind = \"team\"\n"), "1:8: expected kind = \"request\", found \"team\"");
        assert!(err("[[task]]\nid = 1\nnam = \"X\"\n").starts_with("3:1: unknown field `nam`"));
        assert_eq!(
            err("[[task]]\nid = 1\nname = \"X\"\n[[task]]\nid = 1\nname = \"Y\"\n"),
            "5:6: expected a task id of its own, found id 1 again"
        );
    }
}
