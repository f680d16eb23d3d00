//! The key expressions of a mission, all under `armada/MISSION/` (README.md has the table):
//!
//! | key | from | to | what |
//! |---|---|---|---|
//! | `robot/ID/inbox` | any robot | robot ID | Contract Net messages to that one robot |
//! | `cfp` | the leader | every bidder | the leader's Contract Net messages to several robots at once: calls for proposals, a round's rejections |
//! | `notice` | any robot | every robot | broadcast notices (NotifyRobots) |
//! | `robot/ID/perception` | the world, or robot ID's drivers | robot ID | each tick's [`crate::wire::Frame`] |
//! | `robot/ID/command` | robot ID | the world, or its drivers | [`crate::wire::Uplink`]: its readiness, each tick's command and report |
//! | `robot/ID/telemetry` | robot ID | anyone | [`crate::wire::Telemetry`] each tick |
//! | `world/status` | the world | every process | [`crate::wire::Status`]: waiting, running, over |
//! | `alive/ID` | each process (`world` for the world) | anyone | its zenoh liveliness token |

/// The key expressions of one mission.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    prefix: String,
}

impl Keys {
    /// The keys of mission `name`.
    pub fn new(name: &str) -> Keys {
        Keys { prefix: format!("armada/{name}") }
    }

    /// Every key of the mission (`armada/MISSION/**`).
    pub fn all(&self) -> String {
        format!("{}/**", self.prefix)
    }

    /// Robot `id`'s inbox.
    pub fn inbox(&self, id: &str) -> String {
        format!("{}/robot/{id}/inbox", self.prefix)
    }

    /// The leader's messages to several robots.
    pub fn cfp(&self) -> String {
        format!("{}/cfp", self.prefix)
    }

    /// Every robot's broadcast notices, one key for all.
    pub fn notice(&self) -> String {
        format!("{}/notice", self.prefix)
    }

    /// Robot `id`'s frames.
    pub fn perception(&self, id: &str) -> String {
        format!("{}/robot/{id}/perception", self.prefix)
    }

    /// Robot `id`'s answers to its frames, and its readiness.
    pub fn command(&self, id: &str) -> String {
        format!("{}/robot/{id}/command", self.prefix)
    }

    /// Every robot's answers (a wildcard, for the world's subscription).
    pub fn commands(&self) -> String {
        format!("{}/robot/*/command", self.prefix)
    }

    /// Robot `id`'s telemetry.
    pub fn telemetry(&self, id: &str) -> String {
        format!("{}/robot/{id}/telemetry", self.prefix)
    }

    /// The world's status.
    pub fn status(&self) -> String {
        format!("{}/world/status", self.prefix)
    }

    /// Process `id`'s liveliness token.
    pub fn alive(&self, id: &str) -> String {
        format!("{}/alive/{id}", self.prefix)
    }

    /// Every process's liveliness token.
    pub fn alive_all(&self) -> String {
        format!("{}/alive/*", self.prefix)
    }

    /// The robot a robot key (`robot/ID/WHAT`) names, if it is one with that last chunk.
    pub fn robot_of<'k>(&self, key: &'k str, what: &str) -> Option<&'k str> {
        let rest = key.strip_prefix(self.prefix.as_str())?.strip_prefix("/robot/")?;
        let (id, tail) = rest.split_once('/')?;
        (tail == what).then_some(id)
    }

    /// The process a liveliness key names.
    pub fn alive_of<'k>(&self, key: &'k str) -> Option<&'k str> {
        key.strip_prefix(self.prefix.as_str())?.strip_prefix("/alive/")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_name_their_robot_and_parse_back() {
        let k = Keys::new("m1");
        assert_eq!(k.inbox("usv1"), "armada/m1/robot/usv1/inbox");
        assert_eq!(k.robot_of(&k.command("usv1"), "command"), Some("usv1"));
        assert_eq!(k.robot_of(&k.command("usv1"), "inbox"), None);
        assert_eq!(k.robot_of("armada/m2/robot/usv1/command", "command"), None, "another mission");
        assert_eq!(k.alive_of(&k.alive("world")), Some("world"));
        assert_eq!(k.cfp(), "armada/m1/cfp");
    }
}
