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

use crate::failure::Failure;

/// Seconds from a flag, checked.
pub fn seconds(flag: &str, s: f64) -> Result<std::time::Duration, Failure> {
    if !(s > 0.0 && s.is_finite() && s < 1e9) {
        return Err(Failure::bad_input(format!("--{flag}: expected a time above 0 seconds, found {s}")));
    }
    Ok(std::time::Duration::from_secs_f64(s))
}
