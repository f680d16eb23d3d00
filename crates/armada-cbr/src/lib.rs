//! armada-cbr: case-based reasoning for armada's planner, after the paper's CBR Wizard and
//! MissionLab's CBRServer.
//!
//! It owns the case model ([`case`]), the decision-tree index and retrieval ([`index`]),
//! queries ([`query`]), adaptation of a retrieved case to a task, its robots and the mission's
//! globals ([`adapt`]), a plan's robot FSA saved as a new case ([`from_plan`]), import of
//! MissionLab `.cbl` case libraries ([`cbl`]), the built-in
//! expert library (the repository's `cases/`, compiled in: [`builtin`]), and the case stores
//! ([`store`]): a [`CaseStore`] trait, an in-memory store and, with the default `sqlite`
//! feature, an SQLite store.
//!
//! The case model, index, retrieval, adaptation and import are pure: values and text in,
//! values and text out, no clock (times are arguments), no randomness, no printing, and no
//! `HashMap` order in any result. The SQLite store is the crate's one IO edge: it reads and
//! writes its database file and nothing else. Build with `default-features = false` to get the
//! pure core without SQLite.

pub mod adapt;
pub mod builtin;
pub mod case;
pub mod cbl;
pub mod features;
pub mod from_plan;
pub mod index;
pub mod query;
pub mod render;
pub mod store;
pub mod synthetic;
pub mod time;

pub use adapt::{Adaptation, Adapted, Change, RobotSlot, adapt};
pub use case::{Case, CaseKind, IndexValue, Rating, Slot, SlotError, SlotKind, SlotPlace, Verdict};
pub use from_plan::{FromPlanError, SaveAs, case_from_plan, case_from_plan_in};
pub use index::{Branch, CaseIndex, FeatureMatch, IndexEntry, Match};
pub use query::Query;
#[cfg(feature = "sqlite")]
pub use store::sqlite::SqliteStore;
pub use store::{CaseStore, CaseSummary, MemoryStore, StoreError};
pub use time::Timestamp;
