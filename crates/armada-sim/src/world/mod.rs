//! The world: robots, vessels, mines and objects on a map, stepped in fixed time.
//!
//! A step is a list of phases, each in a module of its own: faults strike (`faults`); vessels
//! sail (`motion`); messages whose latency has passed are delivered (`radio`); a leader hears
//! its teammates' contact reports (`perception`); every active robot perceives and runs one
//! tick of its FSA on the same picture of the world (`think`, `perception`), following the
//! auctions its events tell of (`auctions`); then each robot's command moves it (`motion`)
//! and acts on the world (`actions`), and its messages go out (`radio`); tasks are checked
//! (`tasks`). Everything is seeded: same scenario and seed, same run, byte for byte.
//!
//! A world may instead have remote robots ([`World::make_remote`]): their FSAs run in other
//! processes, and [`World::step_remote`] hands each its perception and the messages the radio
//! model delivers to it, and takes its command (see [`crate::remote`]).

mod actions;
mod auctions;
mod entities;
mod faults;
mod motion;
mod outcome;
mod perception;
mod radio;
mod tasks;
mod think;

#[cfg(test)]
mod tests;

pub use entities::{Mine, Object, SimRobot, SimTask, Status, TaskStatus, Vessel};
pub use outcome::{AuctionOutcome, Metrics, RobotOutcome, TaskOutcome, TraceRecord};

use crate::executors::{compiler, robot_seed};
use crate::grid::Grid;
use crate::remote::Remote;
use crate::scenario::Scenario;
use armada_runtime::world::{Interest, Perception};
use armada_runtime::{Executor, RuntimeError, Vec2};
use auctions::Auction;
use radio::Radio;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use std::collections::BTreeMap;
use std::sync::Arc;

/// How far a robot knows its teammates' positions (their radios' position reports).
pub const TEAM_PICTURE: f64 = 300.0;
/// How close land, the map's edge or another robot must be to count as an obstacle.
pub const OBSTACLE_RANGE: f64 = 25.0;
/// How long after the last task is done the rehearsal waits for auctions still open to be
/// reported done (a contractor's report is on its way, or its FSA runs on past the task).
pub const AUCTION_GRACE: f64 = 60.0;
/// How fast a leaking tank empties, as a fraction of a full tank per second.
pub const LEAK_RATE: f64 = 0.002;

/// Why a world cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A robot's FSA cannot run.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

/// The world of one run.
pub struct World {
    /// The scenario it runs, its faults sorted by time (then robot).
    pub scenario: Scenario,
    /// World seconds since the start: `dt` times the steps taken.
    pub time: f64,
    /// In the team's order.
    pub robots: Vec<SimRobot>,
    /// In the scenario's order.
    pub vessels: Vec<Vessel>,
    /// In the scenario's order.
    pub mines: Vec<Mine>,
    /// In the scenario's order.
    pub objects: Vec<Object>,
    /// In the scenario's order.
    pub tasks: Vec<SimTask>,
    /// The one random stream of the world: random faults and each transmission's loss draw
    /// from it, in the order the phases reach them.
    rng: ChaCha8Rng,
    radio: Radio,
    /// The robot of each Contract Net agent id, by the id's number.
    agent_robot: Vec<Option<usize>>,
    /// The tasks auctioned, by the leader's task id.
    auctions: BTreeMap<u32, Auction>,
    reallocations: usize,
    terminated: bool,
    /// The next of the scenario's (sorted) faults to strike.
    fault_next: usize,
    /// The robots by cell, rebuilt every step.
    robot_grid: Grid,
    /// The mines by cell (they do not move).
    mine_grid: Grid,
    /// The class text every mine shares, and every robot as teammates see it (one `Arc`
    /// each, which the perception memo keys on).
    mine_class: Arc<str>,
    robot_class: Arc<str>,
    /// Whether a lost runtime leader may be succeeded (the mission names successors and the
    /// design is not lesioned): the robots' own contacts are then kept for a successor.
    failover: bool,
}

/// A uniform draw from [0, 1) of 53 bits.
fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

impl World {
    /// Builds the world of a scenario, its randomness seeded by `seed`.
    pub fn new(scenario: Scenario, seed: u64) -> Result<World, SimError> {
        let cnp = crate::executors::cnp_setup(&scenario).map(Arc::new);
        let robots = Self::robots_of(&scenario, cnp.clone(), seed)?;
        let agent_robot = match &cnp {
            Some(setup) => {
                let mut of = vec![None; setup.agents.len()];
                for (id, agent) in &setup.agents {
                    if let Some(slot) = of.get_mut(agent.0 as usize) {
                        *slot = robots.iter().position(|r: &SimRobot| *r.id == **id);
                    }
                }
                of
            }
            None => Vec::new(),
        };
        let vessels = scenario.vessels.iter().map(Vessel::new).collect();
        let mines = scenario.mines.iter().map(Mine::new).collect();
        let objects = scenario.objects.iter().map(Object::new).collect();
        let tasks = scenario.tasks.iter().map(SimTask::new).collect();
        let mut scenario = scenario;
        scenario.faults.sort_by(|a, b| a.at.total_cmp(&b.at).then_with(|| a.robot.cmp(&b.robot)));
        let map = &scenario.map;
        let robot_grid = Grid::new(map.origin, map.width, map.height, 100.0);
        let mut mine_grid = Grid::new(map.origin, map.width, map.height, 100.0);
        for (i, m) in scenario.mines.iter().enumerate() {
            mine_grid.insert(i, Vec2::from_point(m.position));
        }
        let failover = cnp.as_ref().is_some_and(|c| !c.successors.is_empty());
        Ok(World {
            failover,
            agent_robot,
            auctions: BTreeMap::new(),
            reallocations: 0,
            robot_grid,
            mine_grid,
            mine_class: "Mine".into(),
            robot_class: "Friendly_Robot".into(),
            scenario,
            time: 0.0,
            robots,
            vessels,
            mines,
            objects,
            tasks,
            rng: ChaCha8Rng::seed_from_u64(seed),
            radio: Radio::default(),
            terminated: false,
            fault_next: 0,
        })
    }

    /// The team's robots, each running its FSA of the mission (a robot the mission gives no
    /// FSA stands by, finished).
    fn robots_of(
        scenario: &Scenario,
        cnp: Option<Arc<armada_runtime::CnpSetup>>,
        seed: u64,
    ) -> Result<Vec<SimRobot>, SimError> {
        let mut compiler = compiler(&scenario.mission, cnp);
        let mut robots = Vec::with_capacity(scenario.team.robots.len());
        for (i, r) in scenario.team.robots.iter().enumerate() {
            let exec: Option<Box<Executor>> = match scenario.mission.robot(&r.id) {
                Some(_) => Some(Box::new(compiler.executor(&r.id, robot_seed(seed, i))?)),
                None => None,
            };
            robots.push(SimRobot::new(r, exec));
        }
        Ok(robots)
    }

    /// Whether the rehearsal is over: every task settled (and every auction with it), every
    /// robot done, the mission terminated, or the time limit reached.
    pub fn is_over(&self) -> bool {
        let settled = !self.tasks.is_empty() && self.tasks.iter().all(|t| t.status != TaskStatus::Open);
        // Once every task is settled, open auctions get a little longer to be reported done.
        let last_settled = self.tasks.iter().filter_map(|t| match t.status {
            TaskStatus::Done { at, .. } => Some(at),
            _ => None,
        });
        let grace_over = last_settled.fold(0.0, f64::max) + AUCTION_GRACE <= self.time + 1e-9;
        self.terminated
            || self.time >= self.scenario.time_limit - 1e-9
            || (settled && (self.auctions.values().all(|a| a.ended) || grace_over))
            || self.robots.iter().all(|r| r.status != Status::Active)
    }

    /// Advances the world by one step.
    pub fn step(&mut self, trace: &mut Vec<TraceRecord>, poses: bool) {
        self.step_with(trace, poses, None);
    }

    /// Advances the world by one step whose remote robots (see [`World::make_remote`]) think
    /// through `remote`: it gets every active remote robot's view at once (all robots think on
    /// the same picture of the world, as in [`World::step`]) and gives back what each did.
    pub fn step_remote(&mut self, trace: &mut Vec<TraceRecord>, poses: bool, remote: &mut dyn Remote) {
        self.step_with(trace, poses, Some(remote));
    }

    fn step_with(&mut self, trace: &mut Vec<TraceRecord>, poses: bool, remote: Option<&mut dyn Remote>) {
        self.strike_faults(trace);
        self.sail();
        self.deliver_due();
        self.index_robots();
        self.gather_reports();
        let outs = self.think(trace, remote);
        self.act_out(outs, trace);
        self.check_tasks(trace);
        self.time += self.scenario.dt;
        if poses {
            self.record_poses(trace);
        }
    }

    /// The robots by cell for this step's neighbourhood queries (lost robots are nowhere).
    fn index_robots(&mut self) {
        self.robot_grid.clear();
        for (i, r) in self.robots.iter().enumerate() {
            if !r.is_lost() {
                self.robot_grid.insert(i, r.position);
            }
        }
    }

    fn record_poses(&self, trace: &mut Vec<TraceRecord>) {
        for r in &self.robots {
            trace.push(TraceRecord::Pose {
                t: self.time,
                robot: r.id.to_string(),
                x: r.position.x,
                y: r.position.y,
                heading: r.heading,
                fuel: r.fuel,
                state: r.state_path(),
            });
        }
    }

    /// Makes every robot that runs an FSA a remote robot: its executor here is dropped, and
    /// from now on [`World::step_remote`] asks for what it does. Returns their ids, in robot
    /// order. (A world is all local or all remote: a remote robot's messages travel robot to
    /// robot, and the world knows them by reference only.)
    pub fn make_remote(&mut self) -> Vec<String> {
        let mut ids = Vec::new();
        for r in &mut self.robots {
            if let Some(exec) = r.exec.take() {
                r.remote = true;
                r.remote_report = entities::RemoteReport { states: exec.state_path(), contracts: Vec::new() };
                ids.push(r.id.to_string());
            }
        }
        ids
    }

    /// A remote robot whose process has gone: it is lost (it hears nothing, is seen by no one
    /// and does no task) until it rejoins. Returns whether it was a running remote robot.
    pub fn set_absent(&mut self, id: &str, reason: &str, trace: &mut Vec<TraceRecord>) -> bool {
        let now = self.time;
        let Some(r) = self.robots.iter_mut().find(|r| *r.id == *id && r.remote) else { return false };
        if r.status != Status::Active {
            return false;
        }
        r.status = Status::Lost { reason: reason.to_string() };
        r.absent = true;
        r.remote_report.contracts.clear();
        r.remote_inbox = entities::RemoteInbox::default();
        trace.push(TraceRecord::World { t: now, what: format!("lost: {} ({reason})", r.id) });
        true
    }

    /// A remote robot whose process is back: it runs again where it stopped, its FSA started
    /// afresh by its process. Returns whether it was absent.
    pub fn rejoin(&mut self, id: &str, trace: &mut Vec<TraceRecord>) -> bool {
        let now = self.time;
        let Some(r) = self.robots.iter_mut().find(|r| *r.id == *id && r.absent) else { return false };
        r.absent = false;
        r.status = Status::Active;
        r.remote_report = entities::RemoteReport::default();
        trace.push(TraceRecord::World { t: now, what: format!("rejoined: {}", r.id) });
        true
    }

    /// What robot `i` perceives now, everything its sensors reach (a remote robot's process
    /// keeps what its FSA's interest asks for: the same as [`World::step`] would give it).
    pub fn perception_of(&self, i: usize) -> Perception {
        let mut p = Perception::default();
        self.perceive_into(i, &Interest::everything(), &mut p);
        p
    }
}

/// Runs a scenario to its end: the metrics, and the trace if asked for (`poses` adds every
/// robot's pose at every step).
pub fn run(
    scenario: Scenario,
    seed: u64,
    poses: bool,
    until: Option<f64>,
) -> Result<(Metrics, Vec<TraceRecord>), SimError> {
    let mut world = World::new(scenario, seed)?;
    if let Some(u) = until {
        world.scenario.time_limit = world.scenario.time_limit.min(u);
    }
    let mut trace = Vec::new();
    while !world.is_over() {
        world.step(&mut trace, poses);
    }
    Ok((world.finish(), trace))
}
