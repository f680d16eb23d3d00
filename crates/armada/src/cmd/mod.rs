//! One module per subcommand: its arguments and what it does.

pub mod agent;
pub mod allocate;
pub mod assemble;
pub mod cases;
pub mod experiment;
pub mod export;
pub mod import;
pub mod lead;
pub mod net;
pub mod plan;
pub mod primitives;
pub mod repair;
pub mod run;
pub mod serve;
pub mod simulate;
pub mod validate;
pub mod world;
