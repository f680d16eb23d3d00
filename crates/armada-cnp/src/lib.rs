//! armada-cnp: task allocation by the Contract Net Protocol, after FIPA.
//!
//! It owns:
//! - the ids of agents and tasks every other part speaks of ([`id`]);
//! - the FIPA-ACL messages of the protocol ([`message`]) and their one encoding, versioned, in a
//!   compact binary form and in JSON ([`codec`]);
//! - the protocol as sans-IO state machines in the manner of quinn-proto: an [`Initiator`] per
//!   task auction and a [`Participant`] per robot ([`initiator`], [`participant`]); messages and
//!   time go in, messages, events and the next timer come out;
//! - the bid a robot makes for a task: hard constraints first, then heuristics, with the terms
//!   that explain it ([`bid`], [`task`]);
//! - the pre-mission allocators, the paper's sequential auction (`cnp`, run through the
//!   machines) and the `optimal` one (a linear assignment solver), with one result type
//!   ([`allocate`], [`lap`]);
//! - seeded synthetic instances for benchmarks and experiments ([`synthetic`]);
//! - a deterministic multi-party harness that runs the machines over a simulated network with
//!   virtual time, latency, loss, duplication, reordering, partitions and crashes ([`harness`]).
//!
//! It must not do IO, read a clock, start a thread or draw OS randomness: time is an argument
//! ([`Instant`], milliseconds), randomness a seeded ChaCha generator passed in, and no
//! `HashMap` iteration order reaches a result. Same input, same output, byte for byte. It never
//! prints. It must not depend on tokio, zenoh, axum or rusqlite.

pub mod allocate;
pub mod bid;
pub mod codec;
pub mod harness;
pub mod id;
pub mod initiator;
pub mod lap;
pub mod message;
pub mod participant;
mod queue;
pub mod synthetic;
pub mod task;
pub mod time;

pub use allocate::{
    Allocation, Allocator, Assignment, BidMatrix, ColumnRefusal, CsvError, CsvProblem, RobotRefusal,
    TeamAllocation, TeamAssignment, TeamFailure, Unassigned, UnassignedReason, UnknownAllocator,
    allocate_matrix, allocate_request,
};
pub use bid::{Bid, BidTerms, BidWeights, Bidder, RobotProfile, TableBidder, Terms};
pub use codec::DecodeError;
pub use id::{AgentId, TaskId};
pub use initiator::{AgentBid, Failure, Initiator, InitiatorConfig, InitiatorEvent, Outcome};
pub use message::{
    Body, ConversationId, FailureContent, Message, MessageId, Performative, Receivers, RejectReason, Report,
    Sighting,
};
pub use participant::{LostReason, Participant, ParticipantConfig, ParticipantEvent};
pub use task::{
    Constraint, ConstraintSet, Environment, Refusal, Requirements, SensorSet, SpecError, TaskSpec,
};
pub use time::{Duration, Instant};
