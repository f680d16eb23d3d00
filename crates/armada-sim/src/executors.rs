//! How a run builds each robot's executor, so that the world (for its local robots) and a robot
//! process (for a remote one) build the same: the seed of each robot's randomness, and the
//! Contract Net setup a mission needs when some FSA of it uses a Contract Net primitive.

use crate::scenario::Scenario;
use armada_mission::fsa::Mission;
use armada_mission::team::Team;
use armada_runtime::{CnpSetup, Compiler};
use std::sync::Arc;

/// Whether any FSA of the mission uses a Contract Net primitive.
fn uses_cnp(mission: &Mission) -> bool {
    let fsas = mission.robots.iter().map(|r| &r.fsa).chain(mission.sub_fsas.values());
    fsas.flat_map(|f| {
        f.states.iter().map(|s| s.behavior.as_str()).chain(f.transitions.iter().map(|t| t.trigger.as_str()))
    })
    .any(|name| name.starts_with("CNP_"))
}

/// The Contract Net setup of a scenario's robots, when some FSA of its mission uses one.
pub fn cnp_setup(scenario: &Scenario) -> Option<CnpSetup> {
    cnp_setup_of(&scenario.mission, &scenario.team, scenario.lesion)
}

/// The Contract Net setup of a mission's robots over a team, when some FSA uses one.
pub fn cnp_setup_of(mission: &Mission, team: &Team, lesion: bool) -> Option<CnpSetup> {
    uses_cnp(mission).then(|| CnpSetup::new(mission, team, lesion))
}

/// The compiler of a mission's executors, with the Contract Net role `setup` gives them.
pub fn compiler<'m>(mission: &'m Mission, setup: Option<Arc<CnpSetup>>) -> Compiler<'m> {
    match setup {
        Some(setup) => Compiler::with_cnp(mission, setup),
        None => Compiler::new(mission),
    }
}

/// The seed of the executor of the team's robot `index` in a run seeded `seed`.
pub fn robot_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(index as u64 + 1)
}
