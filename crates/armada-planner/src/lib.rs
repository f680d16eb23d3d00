//! armada-planner: the CBR Wizard's pipelines, after the paper's section IV.
//!
//! It owns the designs that turn what an operator gives into a plan: the pre-mission design
//! ([`premission`]: a request's tasks allocated by Contract Net, a case retrieved and adapted for
//! each task and its robot, the plan assembled with provenance), the runtime design ([`runtime`]:
//! a leader and bidders from the library's runtime cases, with the FSAs of the tasks they may
//! win), the hybrid design ([`hybrid`]: the pre-mission plan whose robots keep the bidder
//! role, so a failed robot's task is auctioned again), and the text a person reads of a plan
//! ([`render`]).
//!
//! It is pure: the request, the team and a case store come in, a plan or an error naming the
//! task goes out. It does no IO of its own (the case store is the caller's), reads no clock and
//! draws no randomness: the same inputs give the same plan.

pub mod hybrid;
pub mod premission;
pub mod render;
pub mod runtime;

pub use hybrid::plan_hybrid;
pub use premission::{Options, PlanError, check_document, check_request, plan_premission};
pub use runtime::{RuntimeRequest, assemble_runtime};
