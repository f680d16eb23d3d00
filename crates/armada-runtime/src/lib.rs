//! armada-runtime: executes a robot's mission FSA.
//!
//! It owns the executor (states, transitions, sub-FSAs, tick by tick), the behaviours as motor
//! schemas, the perceptual triggers, and the boundary with the world: the [`world::Body`]
//! trait (perception in, command out) and the [`world::Comms`] trait (messages in and out).
//! The simulator implements them for simulated robots; a robot process implements them over
//! its drivers and radio, so the same code runs in both.
//!
//! It must not do IO, read a clock or draw OS randomness: time is an argument and randomness
//! comes from a generator the caller seeds.

pub mod behavior;
pub mod cnp_role;
pub mod executor;
pub mod geom;
pub mod memory;
pub mod params;
pub mod trigger;
pub mod world;

pub use cnp_role::{CnpEvent, CnpSetup};
pub use executor::{Compiler, Event, Executor, RuntimeError};
pub use geom::Vec2;
pub use world::{Action, Body, Command, Comms, Notice, Perception, Seen};
