//! One module per subcommand: its arguments and what it does.

pub mod allocate;
pub mod assemble;
pub mod cases;
pub mod experiment;
pub mod export;
pub mod import;
pub mod plan;
pub mod primitives;
pub mod repair;
pub mod simulate;
pub mod validate;
