//! The mission request: what the operator asks for on the map (the paper's Fig. 8).
//!
//! Global features, tasks placed on the map with their features and hard constraints, and
//! robot constraints. It reads and writes as MissionLab's `.feature.data`
//! ([`feature_data`]), as armada's TOML ([`toml_form`]) and as JSON (this module's serde
//! shape). Option types are modelled: a toggle is its options and the chosen one, a slider its
//! scale and value, a zone its polygons.

pub mod feature_data;
pub mod toml_form;

use crate::error::ParseError;
use crate::suggest::did_you_mean;
use crate::validate::{Diagnostic, Place, PlacePart, Report};
use crate::value::{Point, fmt_number};
use crate::vocabulary::{FeatureScope, OptionType, vocabulary};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fmt;

/// The version of the request's JSON and TOML documents.
pub const REQUEST_VERSION: u32 = 1;

/// When task allocation happens (the request's `cnp` line).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CnpMode {
    /// No allocation by CNP (`CNP_MODE_DISABLED`).
    Disabled,
    /// While the mission is planned (`CNP_MODE_PREMISSION`; Fig. 8 spells it `PERMISSION`).
    Premission,
    /// While the mission runs (`CNP_MODE_RUNTIME`).
    Runtime,
    /// Both: the pre-mission plan keeps runtime re-auction (`CNP_MODE_PREMISSION_AND_RUNTIME`).
    Hybrid,
}

impl CnpMode {
    /// The mode's name in a `.feature.data` file.
    pub fn feature_data_name(self) -> &'static str {
        match self {
            CnpMode::Disabled => "CNP_MODE_DISABLED",
            CnpMode::Premission => "CNP_MODE_PREMISSION",
            CnpMode::Runtime => "CNP_MODE_RUNTIME",
            CnpMode::Hybrid => "CNP_MODE_PREMISSION_AND_RUNTIME",
        }
    }

    /// The mode of a `.feature.data` name, accepting the figure's spelling `PERMISSION`.
    pub fn from_feature_data_name(name: &str) -> Option<CnpMode> {
        match name {
            "CNP_MODE_DISABLED" => Some(CnpMode::Disabled),
            "CNP_MODE_PREMISSION" | "CNP_MODE_PERMISSION" => Some(CnpMode::Premission),
            "CNP_MODE_RUNTIME" => Some(CnpMode::Runtime),
            "CNP_MODE_PREMISSION_AND_RUNTIME" | "CNP_MODE_PERMISSION_AND_RUNTIME" => Some(CnpMode::Hybrid),
            _ => None,
        }
    }

    /// A phrase for people: "pre-mission".
    pub fn describe(self) -> &'static str {
        match self {
            CnpMode::Disabled => "no CNP allocation",
            CnpMode::Premission => "pre-mission",
            CnpMode::Runtime => "runtime",
            CnpMode::Hybrid => "hybrid (pre-mission and runtime)",
        }
    }
}

/// A slider's scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SliderScale {
    /// 0.1 to 1.
    Slider1,
    /// 1 to 10.
    Slider10,
    /// 1 to 100.
    Slider100,
}

impl SliderScale {
    /// The option type of this scale.
    pub fn option_type(self) -> OptionType {
        match self {
            SliderScale::Slider1 => OptionType::Slider1,
            SliderScale::Slider10 => OptionType::Slider10,
            SliderScale::Slider100 => OptionType::Slider100,
        }
    }

    /// The scale of a slider option type.
    pub fn of(t: OptionType) -> Option<SliderScale> {
        match t {
            OptionType::Slider1 => Some(SliderScale::Slider1),
            OptionType::Slider10 => Some(SliderScale::Slider10),
            OptionType::Slider100 => Some(SliderScale::Slider100),
            _ => None,
        }
    }
}

/// A feature's value, by option type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum FeatureValue {
    /// One of the options is chosen.
    Toggle {
        /// The options, in order.
        options: Vec<String>,
        /// The index of the chosen option.
        selected: usize,
    },
    /// A slider's value.
    Slider {
        /// Which of MissionLab's three sliders it is: the range its value is read on.
        scale: SliderScale,
        /// Where the slider stands, on its scale's range (validation checks it is within).
        value: f64,
    },
    /// Zones on the map.
    Polygons {
        /// Each zone's corners.
        polygons: Vec<Vec<Point>>,
        /// The index of the selected zone.
        selected: usize,
    },
    /// Strings, such as MISSION_OCCURANCE_TIME's `"FROM-TO"`.
    Strings {
        /// The strings, in order; none for a feature written with the one option `"N/A"`.
        values: Vec<String>,
        /// The index of the selected string.
        selected: usize,
    },
}

impl FeatureValue {
    /// The option type this value is of (a slider's follows its scale).
    pub fn option_type(&self) -> OptionType {
        match self {
            FeatureValue::Toggle { .. } => OptionType::Toggle,
            FeatureValue::Slider { scale, .. } => scale.option_type(),
            FeatureValue::Polygons { .. } => OptionType::Polygons,
            FeatureValue::Strings { .. } => OptionType::Strings,
        }
    }

    /// A toggle's chosen option.
    pub fn chosen(&self) -> Option<&str> {
        match self {
            FeatureValue::Toggle { options, selected } => options.get(*selected).map(String::as_str),
            _ => None,
        }
    }

    /// A slider's value.
    pub fn number(&self) -> Option<f64> {
        match self {
            FeatureValue::Slider { value, .. } => Some(*value),
            _ => None,
        }
    }
}

impl fmt::Display for FeatureValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FeatureValue::Toggle { options, selected } => match options.get(*selected) {
                Some(o) => f.write_str(o),
                None => write!(f, "option {selected} of {}", options.len()),
            },
            FeatureValue::Slider { value, .. } => f.write_str(&fmt_number(*value)),
            FeatureValue::Polygons { polygons, .. } => match polygons.len() {
                0 => f.write_str("no zones"),
                1 => f.write_str("1 zone"),
                n => write!(f, "{n} zones"),
            },
            FeatureValue::Strings { values, .. } => {
                if values.is_empty() {
                    f.write_str("none")
                } else {
                    write!(f, "{}", values.join(", "))
                }
            }
        }
    }
}

/// A named feature with its id in its list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Feature {
    /// Its id in its list (the vocabulary's, for a known feature), unique within the list.
    pub id: u32,
    /// As the request writes it; validation warns of names the vocabulary does not know.
    pub name: String,
    /// The value with its option type and, for a toggle, its options.
    pub value: FeatureValue,
}

/// A task placed on the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Its id, unique in the request.
    pub id: u32,
    /// Its type (`InterceptTask`).
    pub name: String,
    /// Where it is on the map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub location: Option<Point>,
    /// Where it is on the globe, `[latitude, longitude]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geo: Option<Point>,
    /// Points of a path through the task (`via-point`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub via: Vec<Point>,
    /// Its features (preferences and CBR index).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub features: Vec<Feature>,
    /// Its hard constraints, if the request gives a `task-constraints` block for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constraints: Option<Vec<Feature>>,
}

impl Task {
    /// The hard constraint of that name.
    pub fn constraint(&self, name: &str) -> Option<&Feature> {
        self.constraints.as_ref()?.iter().find(|f| f.name == name)
    }

    /// The feature of that name.
    pub fn feature(&self, name: &str) -> Option<&Feature> {
        self.features.iter().find(|f| f.name == name)
    }
}

/// Hardware constraints stated for one robot (`robot-constraints`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConstraints {
    /// The robot's number, unique among the request's blocks (not a team robot's id).
    pub id: u32,
    /// The name the block carries.
    pub name: String,
    /// The block's `robot-constraint` features, in order.
    pub constraints: Vec<Feature>,
}

/// A mission request: what the operator asks for, in any of its three formats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Request {
    /// Always `"request"`.
    #[serde(default = "request_kind")]
    pub kind: String,
    /// The document version, [`REQUEST_VERSION`]; a newer one is refused when read.
    #[serde(default = "request_version")]
    pub version: u32,
    /// The map overlay (`overlay shore_ovl`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overlay: Option<String>,
    /// When allocation happens; none when the request does not say (the caller's options decide).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cnp: Option<CnpMode>,
    /// The global features, in the file's order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub globals: Vec<Feature>,
    /// Tasks, in the order they are auctioned.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tasks: Vec<Task>,
    /// The `robot-constraints` blocks, in the file's order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robot_constraints: Vec<RobotConstraints>,
}

fn request_kind() -> String {
    "request".to_string()
}

fn request_version() -> u32 {
    REQUEST_VERSION
}

impl Default for Request {
    fn default() -> Self {
        Request {
            kind: request_kind(),
            version: REQUEST_VERSION,
            overlay: None,
            cnp: None,
            globals: Vec::new(),
            tasks: Vec::new(),
            robot_constraints: Vec::new(),
        }
    }
}

impl Request {
    /// The global feature of that name.
    pub fn global(&self, name: &str) -> Option<&Feature> {
        self.globals.iter().find(|f| f.name == name)
    }

    /// The task of that id.
    pub fn task(&self, id: u32) -> Option<&Task> {
        self.tasks.iter().find(|t| t.id == id)
    }

    /// Reads a request from its JSON form.
    pub fn from_json(text: &str) -> Result<Request, ParseError> {
        let r: Request = serde_json::from_str(text).map_err(|e| ParseError::from_json(&e))?;
        if r.kind != "request" {
            return Err(ParseError::new(1, 1, format!("expected kind \"request\", found \"{}\"", r.kind)));
        }
        if r.version != REQUEST_VERSION {
            return Err(ParseError::new(
                1,
                1,
                format!(
                    "this armada reads requests of version {REQUEST_VERSION}, found version {}",
                    r.version
                ),
            ));
        }
        Ok(r)
    }

    /// The request's JSON form.
    pub fn to_json(&self) -> String {
        // Plain data with string keys; cannot fail.
        #[allow(clippy::expect_used)]
        serde_json::to_string_pretty(self).expect("a request is always representable in JSON")
    }
}

/// Checks a feature's value for soundness (the parsers already hold to this; documents built
/// in code or read from JSON may not).
fn check_feature(report: &mut Report, place: &Place, f: &Feature, scope: FeatureScope) {
    let at = place.with(PlacePart::Feature { name: f.name.clone() });
    match &f.value {
        FeatureValue::Toggle { options, selected } => {
            if *selected >= options.len() {
                report.error(
                    &at,
                    format!("selects option {selected}, but there are only {} options", options.len()),
                );
            }
        }
        FeatureValue::Slider { scale, value } => {
            // MissionLab itself writes values off its sliders' scales (a MaxVelocity of 50 on
            // a 1-10 slider), so this is a warning.
            if let Some((lo, hi)) = scale.option_type().slider_range() {
                if !value.is_finite() {
                    report.error(&at, "the slider value is not a finite number");
                } else if let Some(e) = planned_global_error(scope, &f.name, *value) {
                    report.error(&at, e);
                } else if *value < lo || *value > hi {
                    report.warning(
                        &at,
                        format!(
                            "{} is off its slider's scale ({} to {})",
                            fmt_number(*value),
                            fmt_number(lo),
                            fmt_number(hi)
                        ),
                    );
                }
            }
        }
        FeatureValue::Polygons { polygons, .. } => {
            for (i, p) in polygons.iter().enumerate() {
                if p.len() < 3 || !p.iter().flatten().all(|c| c.is_finite()) {
                    report.error(&at, format!("zone {} needs at least three finite corners", i + 1));
                }
            }
        }
        FeatureValue::Strings { .. } => {}
    }
    let vocab = vocabulary();
    match vocab.feature(scope, &f.name) {
        None => {
            let known = vocab.features(scope).iter().map(|s| s.name.as_str());
            report.error(
                &at,
                format!(
                    "armada's vocabulary has no such feature{}, so the planner cannot use it; use a feature of the vocabulary or remove it",
                    did_you_mean(&f.name, known)
                ),
            );
        }
        Some(spec) => {
            if spec.option_type != f.value.option_type() {
                report.warning(
                    &at,
                    format!(
                        "armada's vocabulary has it as a {}, found a {}",
                        spec.option_type.name(),
                        f.value.option_type().name()
                    ),
                );
            } else if let FeatureValue::Toggle { options, .. } = &f.value {
                if options != &spec.options {
                    report.warning(
                        &at,
                        format!(
                            "its options differ from armada's vocabulary: expected {}, found {}",
                            spec.options.join(", "),
                            options.join(", ")
                        ),
                    );
                }
            }
        }
    }
}

/// The globals the planner writes into every mission it adapts (armada-cbr's adaptation
/// refuses values outside the catalogue's range), so request validation refuses them too.
pub const PLANNED_GLOBALS: [&str; 2] = ["MaxVelocity", "Aggressiveness"];

/// Why a global slider's value cannot be planned with, if it cannot: the catalogue's range
/// decides, the same check the adaptation makes. MissionLab writes values off a slider's own
/// scale, which is only a warning; off the catalogue's range no mission can be made.
fn planned_global_error(scope: FeatureScope, name: &str, value: f64) -> Option<String> {
    if scope != FeatureScope::Global || !PLANNED_GLOBALS.contains(&name) {
        return None;
    }
    let spec = crate::catalogue::catalogue().global(name)?;
    crate::catalogue::check_value(spec, &crate::value::Value::Float(value)).err().map(|e| e.to_string())
}

/// Checks a request's meaning: unique task ids, sound feature values, and the features and
/// task types armada's vocabulary knows (unknown ones are warnings).
pub fn validate_request(request: &Request) -> Vec<Diagnostic> {
    let mut report = Report::default();
    let top = Place::default();
    let dup_ids = |report: &mut Report, place: &Place, list: &[Feature]| {
        let mut ids = BTreeSet::new();
        let mut names = BTreeSet::new();
        for f in list {
            if !ids.insert(f.id) {
                report.error(place, format!("the feature id {} is used twice", f.id));
            }
            if !names.insert(f.name.as_str()) {
                report.error(place, format!("the feature \"{}\" is given twice", f.name));
            }
        }
    };
    dup_ids(&mut report, &top, &request.globals);
    for g in &request.globals {
        check_feature(&mut report, &top, g, FeatureScope::Global);
    }
    let mut task_ids = BTreeSet::new();
    for t in &request.tasks {
        let place = top.with(PlacePart::Task { id: t.id, name: t.name.clone() });
        if !task_ids.insert(t.id) {
            report.error(&place, format!("the task id {} is used twice", t.id));
        }
        if vocabulary().task_type(&t.name).is_none() {
            report.warning(
                &place,
                format!(
                    "armada's vocabulary has no task type \"{}\"{}",
                    t.name,
                    did_you_mean(&t.name, vocabulary().task.iter().map(|t| t.name.as_str()))
                ),
            );
        }
        if t.location.is_none() {
            report.warning(&place, "the task has no map location (`coordinate`)");
        }
        for p in t.location.iter().chain(&t.via).chain(&t.geo) {
            if !p.iter().all(|c| c.is_finite()) {
                report.error(&place, "a coordinate is not a finite number");
            }
        }
        dup_ids(&mut report, &place, &t.features);
        for f in &t.features {
            check_feature(&mut report, &place, f, FeatureScope::Task);
        }
        if let Some(cs) = &t.constraints {
            let cplace = place.with(PlacePart::Field { name: "constraints".into() });
            dup_ids(&mut report, &cplace, cs);
            for f in cs {
                check_feature(&mut report, &cplace, f, FeatureScope::Task);
            }
        }
    }
    for rc in &request.robot_constraints {
        let place = top.with(PlacePart::RobotConstraints { id: rc.id, name: rc.name.clone() });
        dup_ids(&mut report, &place, &rc.constraints);
        for f in &rc.constraints {
            check_feature(&mut report, &place, f, FeatureScope::Robot);
        }
    }
    report.diagnostics
}

#[cfg(test)]
mod tests {
    use super::*;

    fn messages(text: &str) -> Vec<String> {
        validate_request(&feature_data::parse(text).unwrap()).iter().map(|d| d.to_string()).collect()
    }

    #[test]
    fn the_figure_is_clean() {
        assert_eq!(messages(include_str!("../../../../examples/fig8.feature.data")), Vec::<String>::new());
    }

    #[test]
    fn a_planned_global_off_the_catalogues_range_is_an_error_off_its_slider_a_warning() {
        let text = "global-feature 1 -5.00 1 2 \"MaxVelocity\"\noption 0 \"N/A\"\n\
                    global-feature 2 50.00 1 1 \"Aggressiveness\"\noption 0 \"N/A\"\n";
        assert_eq!(
            messages(text),
            [
                "error: feature \"MaxVelocity\": expected a number from 0.1 to 100 m/s, found -5",
                "error: feature \"Aggressiveness\": expected a number from 0.1 to 1, found 50",
            ]
        );
        let text = "global-feature 1 50.00 1 2 \"MaxVelocity\"\noption 0 \"N/A\"\n";
        assert_eq!(
            messages(text),
            ["warning: feature \"MaxVelocity\": 50 is off its slider's scale (1 to 10)"]
        );
    }

    #[test]
    fn unknown_task_types_are_warnings_and_unknown_features_and_clashes_are_errors() {
        let text = "global-feature 1 50.00 1 2 \"MaxVelocity\"\noption 0 \"N/A\"\n\
                    task 1 \"InterceptTsk\"\ncoordinate 1 2\n\
                    feature 0 0.00 2 0 \"ENVIRONMENT\"\noption 0 \"SEA\"\noption 1 \"AIR\"\n\
                    feature 5 0.00 1 0 \"ENVIRONMENT\"\noption 0 \"AIR\"\n\
                    feature 9 0.00 1 0 \"COLOUR\"\noption 0 \"RED\"\n";
        assert_eq!(
            messages(text),
            [
                "warning: feature \"MaxVelocity\": 50 is off its slider's scale (1 to 10)",
                "warning: task 1 \"InterceptTsk\": armada's vocabulary has no task type \"InterceptTsk\"; did you mean \"InterceptTask\"?",
                "error: task 1 \"InterceptTsk\": the feature \"ENVIRONMENT\" is given twice",
                "warning: task 1 \"InterceptTsk\", feature \"ENVIRONMENT\": its options differ from armada's vocabulary: expected AIR, SURFACE, UNDERWATER, GROUND, found SEA, AIR",
                "warning: task 1 \"InterceptTsk\", feature \"ENVIRONMENT\": its options differ from armada's vocabulary: expected AIR, SURFACE, UNDERWATER, GROUND, found AIR",
                "error: task 1 \"InterceptTsk\", feature \"COLOUR\": armada's vocabulary has no such feature, so the planner cannot use it; use a feature of the vocabulary or remove it",
            ]
        );
    }
}
