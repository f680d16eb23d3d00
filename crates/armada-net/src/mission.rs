//! The mission as the processes of a network run share it: its FSAs, its team and the lesion
//! setting; its digest (so that processes started on different files, or different versions
//! of one, find out before they step); which robots run an FSA; and which one leads.

use crate::config::check_chunk;
use crate::error::NetError;
use armada_mission::fsa::Mission;
use armada_mission::team::MAX_ROBOT_ID_BYTES;
use armada_mission::team::Team;
use armada_runtime::CnpSetup;
use armada_runtime::cnp_role::Role;
use sha2::{Digest, Sha256};

/// The id the world takes on the network (no robot may have it).
pub const WORLD: &str = "world";

/// What every process of a mission must agree on.
#[derive(Debug, Clone)]
pub struct MissionSpec {
    /// The robots' FSAs; a robot with one runs a process.
    pub mission: Mission,
    /// Every robot of the plan, with an FSA or without one (the world simulates those).
    pub team: Team,
    /// The lesioned baseline (no reneging, no reallocation).
    pub lesion: bool,
}

impl MissionSpec {
    /// The spec, its robot ids checked (each becomes a chunk of the key expressions).
    pub fn new(mission: Mission, team: Team, lesion: bool) -> Result<MissionSpec, NetError> {
        for id in
            team.robots.iter().map(|r| r.id.as_str()).chain(mission.robots.iter().map(|r| r.id.as_str()))
        {
            check_chunk(&format!("robot \"{id}\""), id).map_err(|e| NetError::Robot(e.to_string()))?;
            if id.len() > MAX_ROBOT_ID_BYTES {
                return Err(NetError::Robot(format!(
                    "robot \"{}…\": expected an id of at most {MAX_ROBOT_ID_BYTES} bytes (every message carries it), found one of {}",
                    id.chars().take(16).collect::<String>(),
                    id.len()
                )));
            }
            if id == WORLD {
                return Err(NetError::Robot(format!(
                    "robot \"{WORLD}\": expected another id (\"{WORLD}\" is the world process's), found \"{WORLD}\""
                )));
            }
        }
        Ok(MissionSpec { mission, team, lesion })
    }

    /// A digest of the FSAs, the team and the lesion setting: 32 hexadecimal digits.
    pub fn digest(&self) -> String {
        let mut h = Sha256::new();
        h.update(serde_json::to_string(&self.mission).unwrap_or_default().as_bytes());
        h.update([0]);
        h.update(serde_json::to_string(&self.team).unwrap_or_default().as_bytes());
        h.update([u8::from(self.lesion)]);
        h.finalize().iter().take(16).map(|b| format!("{b:02x}")).collect()
    }

    /// The robots that run an FSA (the ones with a process), in team order.
    pub fn robots(&self) -> Vec<String> {
        self.team
            .robots
            .iter()
            .filter(|r| self.mission.robot(&r.id).is_some())
            .map(|r| r.id.clone())
            .collect()
    }

    /// Every robot id the mission knows (team and FSAs).
    pub fn known(&self) -> Vec<String> {
        let mut ids: Vec<String> = self
            .team
            .robots
            .iter()
            .map(|r| r.id.clone())
            .chain(self.mission.robots.iter().map(|r| r.id.clone()))
            .collect();
        ids.sort();
        ids.dedup();
        ids
    }

    /// The Contract Net setup, when the mission uses one.
    pub fn setup(&self) -> Option<CnpSetup> {
        armada_sim::executors::cnp_setup_of(&self.mission, &self.team, self.lesion)
    }

    /// The leader: the robot whose FSA injects tasks (it runs the Contract Net's initiators).
    pub fn leader(&self) -> Option<String> {
        self.robots().into_iter().find(|id| {
            armada_sim::remote::executor(&self.mission, &self.team, self.lesion, 0, id, 0)
                .ok()
                .is_some_and(|e| matches!(e.cnp_role(), Some(Role::Leader(_))))
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use armada_mission::document::{Document, Format, parse};

    /// The runtime design's interception plan from `examples/`: leader `c2`, bidders `usv1`
    /// to `usv3`.
    pub(crate) fn intercept() -> MissionSpec {
        let text = include_str!("../../../examples/scenarios/runtime-intercept.plan.json");
        let Ok(Document::Plan(plan)) = parse(Format::Json, "plan", text) else { panic!("a plan") };
        MissionSpec::new(plan.mission(), plan.team.clone(), false).unwrap()
    }

    #[test]
    fn a_runtime_plan_has_a_process_per_robot_and_its_leader_injects_the_tasks() {
        let spec = intercept();
        assert_eq!(spec.robots(), ["c2", "usv1", "usv2", "usv3"]);
        assert_eq!(spec.known(), ["c2", "usv1", "usv2", "usv3"]);
        assert_eq!(spec.leader().as_deref(), Some("c2"));
        assert!(spec.setup().is_some_and(|s| s.agents.len() == 4));
    }

    #[test]
    fn the_digest_is_the_plans_and_the_lesion_settings() {
        let spec = intercept();
        let digest = spec.digest();
        assert_eq!(digest.len(), 32);
        assert!(digest.chars().all(|c| c.is_ascii_hexdigit()), "{digest}");
        assert_eq!(intercept().digest(), digest, "the same plan, the same digest");
        let lesioned = MissionSpec::new(spec.mission.clone(), spec.team.clone(), true).unwrap();
        assert_ne!(lesioned.digest(), digest);
    }

    #[test]
    fn a_robot_named_world_or_not_a_key_chunk_is_refused() {
        let spec = intercept();
        let renamed = |id: &str| {
            let mut team = spec.team.clone();
            team.robots[3].id = id.into();
            MissionSpec::new(spec.mission.clone(), team, false).unwrap_err()
        };
        assert_eq!(
            renamed("world").to_string(),
            "robot \"world\": expected another id (\"world\" is the world process's), found \"world\""
        );
        let e = renamed("usv/3");
        assert!(matches!(e, NetError::Robot(_)), "{e:?}");
        assert_eq!(
            e.to_string(),
            "robot \"usv/3\": expected a name of letters, digits and _ - . ~ + @ (it is a chunk of the key expressions), found \"usv/3\""
        );
    }
}
