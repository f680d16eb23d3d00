//! Remote robots: robots whose FSAs run outside the world, in their own processes (armada-net's
//! agents), while the world stays their environment: it perceives for them, applies their
//! commands and keeps the clock, one lockstep step at a time.
//!
//! Each step, [`crate::World::step_remote`] gives a [`Remote`] every active remote robot's
//! [`RemoteView`] at once (its perception, and the messages the radio model delivers to it
//! now) and takes back one [`RemoteTick`] each (its command, what its FSA did, and the
//! messages it sent). The messages themselves travel robot to robot over the network: the
//! world knows each only by reference (a [`Tag`]: its sender, the sender's life and its
//! number), and runs its radio model (range, loss, latency, in the order and with the random
//! draws of an all-local run) on the references. So a run whose robots are remote, with every
//! message arriving, is the run [`crate::World::step`] gives, step for step.
//!
//! It must not do IO: the [`Remote`] the caller passes does it.

use crate::executors::{cnp_setup_of, compiler, robot_seed};
use armada_cnp::AgentId;
use armada_mission::fsa::Mission;
use armada_mission::team::Team;
use armada_runtime::world::{Body, Command, Interest, Perception};
use armada_runtime::{Event, Executor, RuntimeError};
use std::sync::Arc;

/// Why a robot process cannot run its robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RemoteError {
    /// The scenario's team has no such robot.
    #[error("the team has no robot \"{robot}\" (its robots: {known})")]
    UnknownRobot {
        /// The robot asked for.
        robot: String,
        /// The team's robots.
        known: String,
    },
    /// The mission gives the robot no FSA.
    #[error("the mission has no FSA for robot \"{0}\"")]
    NoFsa(String),
    /// Its FSA cannot run.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

/// The executor a [`crate::World`] seeded `seed` builds for robot `id` of `mission` over
/// `team` (a scenario's, with its `lesion` setting), for the robot's own process to run: the
/// same FSA, Contract Net setup and seed, so that the process does what the robot would do in
/// the world. `incarnation` is the process's life (see
/// `armada_cnp::ParticipantConfig::incarnation`): a process that restarts takes a later one,
/// so that an award meant for a bid of its earlier life is refused.
pub fn executor(
    mission: &Mission,
    team: &Team,
    lesion: bool,
    seed: u64,
    id: &str,
    incarnation: u32,
) -> Result<Executor, RemoteError> {
    let Some(index) = team.robots.iter().position(|r| r.id == id) else {
        let known: Vec<&str> = team.robots.iter().map(|r| r.id.as_str()).collect();
        return Err(RemoteError::UnknownRobot { robot: id.to_string(), known: known.join(", ") });
    };
    if mission.robot(id).is_none() {
        return Err(RemoteError::NoFsa(id.to_string()));
    }
    let setup = cnp_setup_of(mission, team, lesion).map(|mut setup| {
        setup.participant.incarnation = incarnation;
        Arc::new(setup)
    });
    Ok(compiler(mission, setup).executor(id, robot_seed(seed, index))?)
}

/// A message a remote robot sent, as its sender numbers it: the sender's life (a process that
/// restarts takes a later one) and the message's number in that life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct MessageRef {
    /// The sender's life.
    pub life: u64,
    /// The message's number in it.
    pub seq: u64,
}

/// A Contract Net message a remote robot sent: which of its messages, and to whom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SentCnp {
    /// The message, as its sender numbers it.
    pub message: MessageRef,
    /// Its receivers, in the message's order.
    pub receivers: Vec<AgentId>,
}

/// A remote robot's message, known to the world by reference.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tag {
    /// The sender's robot id.
    pub from: Arc<str>,
    /// Which of its messages.
    pub message: MessageRef,
}

/// A message on the world's radio: carried here (a local robot's), or by reference (a remote
/// robot's).
#[derive(Debug, Clone)]
pub(crate) enum Carried<T> {
    /// The message itself.
    Here(T),
    /// A remote robot's message.
    Remote(Tag),
}

/// What a remote robot is given at a step.
#[derive(Debug, Clone)]
pub struct RemoteView {
    /// Its index in the world's robots.
    pub robot: usize,
    /// The team's id of it; the process of that robot takes the view.
    pub id: Arc<str>,
    /// Everything it perceives now (its process keeps what its FSA's interest asks for).
    pub perception: Perception,
    /// The notices delivered to it now, in the order to hand them to its FSA.
    pub notices: Vec<Tag>,
    /// The Contract Net messages delivered to it now, in order.
    pub cnp: Vec<Tag>,
}

/// What a remote robot did at a step. The default is a robot that did nothing (it stood
/// still): what the world takes from one that did not answer.
#[derive(Debug, Clone, Default)]
pub struct RemoteTick {
    /// What its FSA commanded, for the world to apply as a local robot's.
    pub command: Command,
    /// What its FSA did (for the trace; its Contract Net events let the world follow the
    /// auctions).
    pub events: Vec<Event>,
    /// The notices it broadcast.
    pub notices: Vec<MessageRef>,
    /// The Contract Net messages it sent.
    pub cnp: Vec<SentCnp>,
    /// The states its FSA is in, outermost first.
    pub state: Vec<String>,
    /// The tasks whose contracts it holds.
    pub contracts: Vec<u32>,
    /// Whether its mission has ended.
    pub finished: bool,
    /// Whether it answered at all (else the world keeps the states and contracts it last
    /// reported).
    pub answered: bool,
}

/// The remote robots' side of a step.
pub trait Remote {
    /// Gives each remote robot its view at time `now` and returns what each did, one tick per
    /// view in the views' order (a tick missing at the end counts as the default).
    fn exchange(&mut self, now: f64, views: Vec<RemoteView>) -> Vec<RemoteTick>;
}

/// A remote robot's body for one tick: the perception the world gave it, of which it keeps
/// what its FSA's interest asks for (exactly what the world would have given a local robot
/// of that interest), and the command its FSA gives.
#[derive(Debug, Clone, Default)]
pub struct ViewBody {
    /// Everything the robot perceives now, as [`RemoteView::perception`] gives it.
    pub perception: Perception,
    /// The command its FSA gave this tick.
    pub command: Command,
}

impl ViewBody {
    /// A body perceiving `perception`.
    pub fn new(perception: Perception) -> ViewBody {
        ViewBody { perception, command: Command::default() }
    }
}

/// Copies `full` into `into`, keeping only the objects `interest` asks for within their
/// distances.
pub fn keep_interest(full: &Perception, interest: &Interest, into: &mut Perception) {
    into.clone_from(full);
    if interest.is_everything() {
        return;
    }
    let pos = full.position;
    into.objects.retain(|o| match interest.reach(&o.class) {
        // The world tests some distances squared and some not: either way is kept.
        Some(w) => w.is_infinite() || o.position.dist2(pos) <= w * w || o.position.dist(pos) <= w,
        None => false,
    });
}

impl Body for ViewBody {
    fn perceive(&mut self, interest: &Interest, into: &mut Perception) {
        keep_interest(&self.perception, interest, into);
    }
    fn act(&mut self, command: &Command) {
        self.command.clone_from(command);
    }
}
