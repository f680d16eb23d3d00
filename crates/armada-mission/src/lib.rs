//! armada-mission: the mission model every other armada crate speaks.
//!
//! It owns the FSA model (missions, robot missions, states, transitions, parameters), the
//! catalogue of behaviour and trigger primitives, validation, the team model and team file, the
//! mission request (MissionLab's `.feature.data` and armada's TOML), MissionLab CDL import, and
//! the exports to Graphviz DOT and W3C SCXML.
//!
//! It is pure: text in, values and text out. It never touches files, the network, the clock or
//! a random source, and never prints; the CLI and the server do that.

pub mod catalogue;
pub mod cdl;
pub mod columns;
pub mod document;
pub mod error;
pub mod export;
pub mod fsa;
pub mod names;
pub mod plan;
pub mod request;
pub mod suggest;
pub mod team;
mod toml_layout;
pub mod validate;
pub mod value;
pub mod vocabulary;

pub use catalogue::{Catalogue, ParamSpec, ParamType, Primitive, PrimitiveKind, catalogue};
pub use error::ParseError;
pub use fsa::{Editor, Fsa, Mission, Params, RobotMission, State, Transition};
pub use request::{CnpMode, Feature, FeatureValue, Request, Task};
pub use team::{Robot, Sensor, Team, VehicleType};
pub use validate::{Diagnostic, Place, PlacePart, Severity, validate_mission};
pub use value::{Point, Value};
pub use vocabulary::OptionType;
