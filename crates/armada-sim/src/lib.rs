//! armada-sim: the simulator operators rehearse missions in.
//!
//! It owns the deterministic 2D world (maps of land and water from MissionLab overlays and
//! land boxes, ports and places, vessels on routes, mines, objects), the robots' kinematics
//! and fuel, the sensor and radio models, faults, the scenario format, the built-in maps,
//! metrics and traces. Robots run their FSAs on armada-runtime through its `Body` and `Comms`
//! traits; or, as remote robots, in their own processes, the world giving them their
//! perception and taking their commands step by step (`remote`).
//!
//! It must not read files, print, look at the wall clock or draw OS randomness: scenarios come
//! in with their files already read (through a loader the caller passes), time is the
//! world's own, and randomness comes from a ChaCha generator seeded by the caller.

pub mod executors;
pub mod fault;
pub mod grid;
pub mod map;
pub mod rehearsal;
pub mod remote;
pub mod scenario;
pub mod sensors;
pub mod world;

pub use scenario::{Scenario, ScenarioFile};
pub use world::{Metrics, TraceRecord, World, run};
