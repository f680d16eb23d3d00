//! The world: robots, vessels, mines and objects on a map, stepped in fixed time.
//!
//! Each step: faults strike; vessels sail; notices whose latency has passed are delivered;
//! every active robot perceives (its sensors' reach, teammates' position reports, nearby
//! obstacles), runs one tick of its FSA and moves (never onto terrain its vehicle cannot be on,
//! never off the map), burning fuel by distance; its actions act on the world; tasks are
//! checked. Everything is seeded: same scenario and seed, same run, byte for byte.
//!
//! A world may instead have remote robots ([`World::make_remote`]): their FSAs run in other
//! processes, and [`World::step_remote`] hands each its perception and the messages the radio
//! model delivers to it, and takes its command (see [`crate::remote`]).

use crate::grid::Grid;
use crate::remote::{Carried, MessageRef, Remote, RemoteTick, RemoteView, Tag};
use crate::scenario::{Scenario, TaskGoal};
use crate::sensors::{self, DESTROY_REACH, Kind, NAKED_EYE, REACH};
use armada_cnp::Message;
use armada_mission::team::{Sensor, VehicleType};
use armada_runtime::world::{Action, Body, Command, Fault, Interest, Mailbox, Notice, Perception, Seen};
use armada_runtime::{CnpEvent, CnpSetup, Compiler, Event, Executor, RuntimeError, Vec2};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use serde::Serialize;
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

/// A fault's kind from its scenario name (`drive`, `radio`, `fuel_leak`, `sensor:SONAR`).
pub fn parse_fault(kind: &str) -> Result<Fault, String> {
    match kind {
        "drive" => Ok(Fault::Drive),
        "radio" => Ok(Fault::Radio),
        "fuel_leak" => Ok(Fault::FuelLeak),
        k => match k.strip_prefix("sensor:") {
            Some(s) if Sensor::from_name(s).is_some() => Ok(Fault::Sensor(s.to_string())),
            _ => Err(format!(
                "expected a fault kind drive, radio, fuel_leak or sensor:NAME (a sensor such as SONAR), found \"{k}\""
            )),
        },
    }
}

/// Where a robot stands.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// Running its mission.
    Active,
    /// Its mission has ended.
    Finished,
    /// It is out of the mission.
    Lost {
        /// Why.
        reason: String,
    },
}

/// A robot in the world.
pub struct SimRobot {
    /// Its id.
    pub id: Arc<str>,
    /// Its vehicle type.
    pub vehicle: VehicleType,
    /// Where it is.
    pub position: Vec2,
    /// Its heading, compass degrees.
    pub heading: f64,
    /// Its top speed.
    pub max_speed: f64,
    /// Fuel left, a fraction of a full tank.
    pub fuel: f64,
    range_on_full: f64,
    /// Its working sensors.
    pub sensors: Vec<Sensor>,
    /// Its radio's reach, if limited.
    pub comms_range: Option<f64>,
    /// Active, finished or lost.
    pub status: Status,
    /// What has gone wrong with it.
    pub faults: Vec<Fault>,
    /// The distance it has covered.
    pub distance: f64,
    /// The fuel it has burnt, in full tanks.
    pub fuel_used: f64,
    holding: Option<usize>,
    work: Option<(usize, f64)>,
    /// Boxed: it comes out of the robot for every tick, and a box moves as one pointer.
    exec: Option<Box<Executor>>,
    inbox: Vec<Notice>,
    cnp_inbox: Vec<Message>,
    tests: Vec<(String, bool)>,
    /// Whether it is the team's command-and-control vehicle: it sees what its teammates
    /// within radio reach report (the mines they have found, the vessels they see).
    pub leader: bool,
    /// The mines its teammates have reported to it (a leader's), by index.
    reported_mines: Vec<usize>,
    /// Whether its FSA runs outside the world (see [`World::make_remote`]).
    pub remote: bool,
    /// A remote robot's part as it last reported it: its states and the tasks it holds.
    remote_state: (Vec<String>, Vec<u32>),
    /// The messages of remote robots delivered to it, not yet handed over: notices, then
    /// Contract Net messages.
    remote_inbox: (Vec<Tag>, Vec<Tag>),
    /// Whether it is lost only because its remote process is gone (it may rejoin).
    absent: bool,
}

impl SimRobot {
    fn radio_ok(&self) -> bool {
        !self.faults.contains(&Fault::Radio)
    }

    fn drive_ok(&self) -> bool {
        !self.faults.contains(&Fault::Drive)
    }

    /// The states its FSA is in, outermost first.
    pub fn state_path(&self) -> Vec<String> {
        match &self.exec {
            Some(e) => e.state_path(),
            None => self.remote_state.0.clone(),
        }
    }
}

/// A vessel under way.
#[derive(Debug, Clone)]
pub struct Vessel {
    /// Its id.
    pub id: Arc<str>,
    /// Its class.
    pub class: Arc<str>,
    /// Where it is.
    pub position: Vec2,
    /// Its velocity.
    pub velocity: Vec2,
    route: Vec<Vec2>,
    next: usize,
    speed: f64,
    depart: f64,
    looping: bool,
    /// Whether a robot has stopped it.
    pub stopped: bool,
}

/// A mine.
#[derive(Debug, Clone)]
pub struct Mine {
    /// Its id.
    pub id: Arc<str>,
    /// Where it is.
    pub position: Vec2,
    /// Whether it has been neutralised.
    pub neutralized: bool,
    /// Who neutralised it.
    pub neutralized_by: Option<usize>,
}

/// An object (an explosive, a container ...).
#[derive(Debug, Clone)]
pub struct Object {
    /// Its id.
    pub id: Arc<str>,
    /// Its class.
    pub class: Arc<str>,
    /// Where it is.
    pub position: Vec2,
    /// Who holds it.
    pub held_by: Option<usize>,
    /// Whether it has been put in a disposal container.
    pub disposed: bool,
    /// Who disposed of it.
    pub disposed_by: Option<usize>,
    tests_positive: bool,
}

/// Where a task stands.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum TaskStatus {
    /// Not done yet.
    Open,
    /// Done, at this time, by this robot.
    Done {
        /// When.
        at: f64,
        /// By whom.
        robot: String,
    },
    /// Failed, and why.
    Failed {
        /// Why.
        reason: String,
    },
}

/// A task and its progress.
#[derive(Debug, Clone)]
pub struct SimTask {
    /// Its id.
    pub id: String,
    /// What it takes.
    pub goal: TaskGoal,
    /// Where it stands.
    pub status: TaskStatus,
    /// The robot that must do it, if one must.
    pub by: Option<String>,
    /// Since when some robot has held the condition (track, inspect), and which.
    held_since: Option<(f64, usize)>,
}

/// One line of a trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum TraceRecord {
    /// A robot's pose and state at a step.
    Pose {
        /// The time.
        t: f64,
        /// The robot.
        robot: String,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// Heading.
        heading: f64,
        /// Fuel left.
        fuel: f64,
        /// Its states, outermost first.
        state: Vec<String>,
    },
    /// Something a robot's FSA did.
    Robot {
        /// The time.
        t: f64,
        /// The robot.
        robot: String,
        /// What.
        #[serde(flatten)]
        event: Event,
    },
    /// Something that happened in the world.
    World {
        /// The time.
        t: f64,
        /// What.
        what: String,
    },
}

/// The outcome of a rehearsal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Whether every task was done.
    pub success: bool,
    /// Simulated seconds until the end.
    pub time: f64,
    /// Tasks in the scenario.
    pub tasks_total: usize,
    /// Tasks done.
    pub tasks_done: usize,
    /// Tasks failed.
    pub tasks_failed: usize,
    /// Tasks given to another robot during the mission.
    pub reallocations: usize,
    /// Robots lost.
    pub robots_lost: usize,
    /// Notices sent (one per receiver in range).
    pub messages_sent: usize,
    /// Of those, lost on the way.
    pub messages_lost: usize,
    /// Each task's outcome.
    pub tasks: Vec<TaskOutcome>,
    /// Each robot's distance, fuel and end.
    pub robots: Vec<RobotOutcome>,
    /// The tasks auctioned during the mission (a runtime design's), each with how it ended.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub auctions: Vec<AuctionOutcome>,
}

/// How a task auctioned during the mission ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AuctionOutcome {
    /// The task's id (the leader's numbering).
    pub task: u32,
    /// Its type (EODTask ...).
    pub name: String,
    /// Where it was, when injected.
    pub at: Option<[f64; 2]>,
    /// When it was injected.
    pub injected: f64,
    /// The robots it was awarded to, in turn.
    pub contractors: Vec<String>,
    /// Why it was auctioned again, each time (a renege and what the reneger lost, a yield, a
    /// contractor presumed lost ...).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub reallocated: Vec<String>,
    /// Whether it was done.
    pub done: bool,
    /// Who did it, or why it failed.
    pub detail: String,
}

/// A task's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskOutcome {
    /// The task.
    pub id: String,
    /// How it ended.
    #[serde(flatten)]
    pub status: TaskStatus,
}

/// A robot's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotOutcome {
    /// The robot.
    pub id: String,
    /// Distance covered.
    pub distance: f64,
    /// Fuel burnt, in full tanks.
    pub fuel_used: f64,
    /// Fuel left.
    pub fuel_left: f64,
    /// How it ended.
    #[serde(flatten)]
    pub status: Status,
    /// The states it ended in.
    pub state: Vec<String>,
}

/// Why a world cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A robot's FSA cannot run.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

/// An auction as the world follows it.
#[derive(Debug, Clone)]
struct Auction {
    outcome: AuctionOutcome,
    ended: bool,
}

/// The world.
pub struct World {
    /// The scenario it runs.
    pub scenario: Scenario,
    /// The time.
    pub time: f64,
    /// The robots.
    pub robots: Vec<SimRobot>,
    /// The vessels.
    pub vessels: Vec<Vessel>,
    /// The mines.
    pub mines: Vec<Mine>,
    /// The objects.
    pub objects: Vec<Object>,
    /// The tasks.
    pub tasks: Vec<SimTask>,
    rng: ChaCha8Rng,
    in_flight: Vec<(f64, usize, Carried<Notice>)>,
    /// The robot of each CNP agent id.
    agent_robot: Vec<Option<usize>>,
    cnp_in_flight: Vec<(f64, usize, Carried<Message>)>,
    /// The tasks auctioned, by the leader's task id.
    auctions: BTreeMap<u32, Auction>,
    reallocations: usize,
    messages_sent: usize,
    messages_lost: usize,
    terminated: bool,
    fault_next: usize,
    /// The robots by cell, rebuilt every step.
    robot_grid: Grid,
    /// The mines by cell (they do not move).
    mine_grid: Grid,
    mine_class: Arc<str>,
    robot_class: Arc<str>,
}

/// A robot's body for one tick: the world it perceives, the command it gives.
struct WorldBody<'w> {
    world: &'w World,
    robot: usize,
    command: Command,
}

impl Body for WorldBody<'_> {
    fn perceive(&mut self, interest: &Interest, into: &mut Perception) {
        self.world.perceive_into(self.robot, interest, into);
    }
    fn act(&mut self, command: &Command) {
        self.command.clone_from(command);
    }
}

/// What a robot's tick gives the world: its command, the notices and the Contract Net
/// messages it sends.
type TickOut = (Command, Vec<Notice>, Vec<Message>);

/// What a robot's step gives the world: a local robot's tick, or what a remote robot
/// reported (its command, and the notices and Contract Net messages it sent, by reference,
/// each with its receivers).
enum StepOut {
    Local(TickOut),
    Remote(Command, Vec<MessageRef>, Vec<(MessageRef, Vec<armada_cnp::AgentId>)>),
}

/// Whether any FSA of the mission uses a Contract Net primitive.
fn uses_cnp(mission: &armada_mission::fsa::Mission) -> bool {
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
pub fn cnp_setup_of(
    mission: &armada_mission::fsa::Mission,
    team: &armada_mission::team::Team,
    lesion: bool,
) -> Option<CnpSetup> {
    uses_cnp(mission).then(|| CnpSetup::new(mission, team, lesion))
}

/// The seed of the executor of the team's robot `index` in a run seeded `seed`.
pub fn robot_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(index as u64 + 1)
}

fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

impl World {
    /// Builds the world of a scenario, its randomness seeded by `seed`.
    pub fn new(scenario: Scenario, seed: u64) -> Result<World, SimError> {
        let mut robots = Vec::new();
        let cnp = cnp_setup(&scenario).map(Arc::new);
        let mut compiler = match &cnp {
            Some(setup) => Compiler::with_cnp(&scenario.mission, setup.clone()),
            None => Compiler::new(&scenario.mission),
        };
        for (i, r) in scenario.team.robots.iter().enumerate() {
            let exec = match scenario.mission.robot(&r.id) {
                Some(_) => Some(Box::new(compiler.executor(&r.id, robot_seed(seed, i))?)),
                None => None,
            };
            robots.push(SimRobot {
                id: r.id.as_str().into(),
                vehicle: r.vehicle,
                position: Vec2::from_point(r.position),
                heading: 0.0,
                max_speed: r.speed(),
                fuel: r.fuel,
                range_on_full: r.fuel_efficiency.unwrap_or_else(|| r.vehicle.default_fuel_efficiency())
                    * 1000.0,
                sensors: r.sensors.clone(),
                comms_range: r.comms_range,
                status: if exec.is_some() { Status::Active } else { Status::Finished },
                faults: Vec::new(),
                distance: 0.0,
                fuel_used: 0.0,
                holding: None,
                work: None,
                exec,
                inbox: Vec::new(),
                cnp_inbox: Vec::new(),
                tests: Vec::new(),
                leader: r.leader,
                reported_mines: Vec::new(),
                remote: false,
                remote_state: (Vec::new(), Vec::new()),
                remote_inbox: (Vec::new(), Vec::new()),
                absent: false,
            });
        }
        let vessels = scenario
            .vessels
            .iter()
            .map(|v| Vessel {
                id: v.id.as_str().into(),
                class: v.class.as_str().into(),
                position: Vec2::from_point(v.route[0]),
                velocity: Vec2::ZERO,
                route: v.route.iter().map(|p| Vec2::from_point(*p)).collect(),
                next: 1,
                speed: v.speed,
                depart: v.depart,
                looping: v.looping,
                stopped: false,
            })
            .collect();
        let mines = scenario
            .mines
            .iter()
            .map(|m| Mine {
                id: m.id.as_str().into(),
                position: Vec2::from_point(m.position),
                neutralized: false,
                neutralized_by: None,
            })
            .collect();
        let objects = scenario
            .objects
            .iter()
            .map(|o| Object {
                id: o.id.as_str().into(),
                class: o.class.as_str().into(),
                position: Vec2::from_point(o.position),
                held_by: None,
                disposed: false,
                disposed_by: None,
                tests_positive: o.tests_positive,
            })
            .collect();
        let tasks = scenario
            .tasks
            .iter()
            .map(|t| SimTask {
                id: t.id.clone(),
                goal: t.goal.clone(),
                status: TaskStatus::Open,
                by: t.by.clone(),
                held_since: None,
            })
            .collect();
        let mut faults = scenario.faults.clone();
        faults.sort_by(|a, b| a.at.total_cmp(&b.at).then_with(|| a.robot.cmp(&b.robot)));
        let mut scenario = scenario;
        scenario.faults = faults;
        let map = &scenario.map;
        let robot_grid = Grid::new(map.origin, map.width, map.height, 100.0);
        let mut mine_grid = Grid::new(map.origin, map.width, map.height, 100.0);
        for (i, m) in scenario.mines.iter().enumerate() {
            mine_grid.insert(i, Vec2::from_point(m.position));
        }
        let mut agent_robot = Vec::new();
        if let Some(setup) = &cnp {
            agent_robot = vec![None; setup.agents.len()];
            for (id, agent) in &setup.agents {
                if let Some(slot) = agent_robot.get_mut(agent.0 as usize) {
                    *slot = robots.iter().position(|r: &SimRobot| *r.id == **id);
                }
            }
        }
        Ok(World {
            agent_robot,
            cnp_in_flight: Vec::new(),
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
            in_flight: Vec::new(),
            messages_sent: 0,
            messages_lost: 0,
            terminated: false,
            fault_next: 0,
        })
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

    fn strike(&mut self, robot: usize, fault: Fault, trace: &mut Vec<TraceRecord>) {
        let r = &mut self.robots[robot];
        if r.faults.contains(&fault) {
            return;
        }
        if let Fault::Sensor(name) = &fault {
            if let Some(s) = Sensor::from_name(name) {
                r.sensors.retain(|x| *x != s);
            }
        }
        trace.push(TraceRecord::World {
            t: self.time,
            what: format!("fault: {} {}", r.id, fault_name(&fault)),
        });
        r.faults.push(fault);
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

    /// Makes every robot that runs an FSA a remote robot: its executor here is dropped, and
    /// from now on [`World::step_remote`] asks for what it does. Returns their ids, in robot
    /// order. (A world is all local or all remote: a remote robot's messages travel robot to
    /// robot, and the world knows them by reference only.)
    pub fn make_remote(&mut self) -> Vec<String> {
        let mut ids = Vec::new();
        for r in &mut self.robots {
            if let Some(exec) = r.exec.take() {
                r.remote = true;
                r.remote_state = (exec.state_path(), Vec::new());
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
        r.remote_state.1.clear();
        r.remote_inbox.0.clear();
        r.remote_inbox.1.clear();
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
        r.remote_state = (Vec::new(), Vec::new());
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

    fn step_with(&mut self, trace: &mut Vec<TraceRecord>, poses: bool, mut remote: Option<&mut dyn Remote>) {
        let dt = self.scenario.dt;
        let now = self.time;
        // Faults due now.
        while let Some(f) = self.scenario.faults.get(self.fault_next) {
            if f.at > now + 1e-9 {
                break;
            }
            let (robot, kind) = (f.robot.clone(), f.kind.clone());
            self.fault_next += 1;
            if let (Some(i), Ok(fault)) =
                (self.robots.iter().position(|r| *r.id == *robot), parse_fault(&kind))
            {
                self.strike(i, fault, trace);
            }
        }
        if self.scenario.fault_rate > 0.0 {
            for i in 0..self.robots.len() {
                if self.robots[i].status == Status::Active
                    && uniform(&mut self.rng) < self.scenario.fault_rate * dt
                {
                    let fault = match self.rng.next_u64() % 4 {
                        0 => Fault::Drive,
                        1 => Fault::Radio,
                        2 => Fault::FuelLeak,
                        _ => match self.robots[i].sensors.first() {
                            Some(s) => Fault::Sensor(s.name().to_string()),
                            None => Fault::Drive,
                        },
                    };
                    self.strike(i, fault, trace);
                }
            }
        }
        self.sail(dt);
        // Notices whose latency has passed.
        let mut waiting = Vec::new();
        for (at, to, n) in std::mem::take(&mut self.in_flight) {
            if at <= now + 1e-9 {
                match n {
                    Carried::Here(n) => self.robots[to].inbox.push(n),
                    Carried::Remote(tag) => self.robots[to].remote_inbox.0.push(tag),
                }
            } else {
                waiting.push((at, to, n));
            }
        }
        self.in_flight = waiting;
        let mut waiting = Vec::new();
        for (at, to, m) in std::mem::take(&mut self.cnp_in_flight) {
            if at <= now + 1e-9 {
                match m {
                    Carried::Here(m) => self.robots[to].cnp_inbox.push(m),
                    Carried::Remote(tag) => self.robots[to].remote_inbox.1.push(tag),
                }
            } else {
                waiting.push((at, to, m));
            }
        }
        self.cnp_in_flight = waiting;
        self.robot_grid.clear();
        for (i, r) in self.robots.iter().enumerate() {
            if !matches!(r.status, Status::Lost { .. }) {
                self.robot_grid.insert(i, r.position);
            }
        }
        self.gather_reports();
        // Every active robot thinks, on the same picture of the world.
        let mut commands: Vec<Option<StepOut>> = Vec::with_capacity(self.robots.len());
        let mut views: Vec<RemoteView> = Vec::new();
        for i in 0..self.robots.len() {
            // The executor comes out of the robot for its tick, so the body can look at the
            // whole world while the executor changes.
            if self.robots[i].status != Status::Active {
                commands.push(None);
                continue;
            }
            if self.robots[i].remote {
                let (notices, cnp) = std::mem::take(&mut self.robots[i].remote_inbox);
                let perception = self.perception_of(i);
                views.push(RemoteView { robot: i, id: self.robots[i].id.clone(), perception, notices, cnp });
                commands.push(None);
                continue;
            }
            let Some(mut exec) = self.robots[i].exec.take() else {
                commands.push(None);
                continue;
            };
            let inbox = std::mem::take(&mut self.robots[i].inbox);
            let cnp_inbox = std::mem::take(&mut self.robots[i].cnp_inbox);
            let mut radio = Mailbox { inbox, cnp_inbox, ..Mailbox::default() };
            let mut body = WorldBody { world: &*self, robot: i, command: Command::default() };
            let events = exec.tick(now, &mut body, &mut radio);
            let command = std::mem::take(&mut body.command);
            for e in &events {
                if let Event::Cnp(c) = e {
                    self.follow_auction(now, c);
                }
            }
            let r = &mut self.robots[i];
            for e in events {
                trace.push(TraceRecord::Robot { t: now, robot: r.id.to_string(), event: e });
            }
            if exec.is_finished() {
                r.status = Status::Finished;
            }
            r.exec = Some(exec);
            commands.push(Some(StepOut::Local((command, radio.outbox, radio.cnp_outbox))));
        }
        if !views.is_empty() {
            let robots: Vec<usize> = views.iter().map(|v| v.robot).collect();
            let mut ticks = match remote.as_mut() {
                Some(remote) => remote.exchange(now, views),
                None => Vec::new(),
            }
            .into_iter();
            // In robot order, as the local robots' ticks.
            for i in robots {
                let tick: RemoteTick = ticks.next().unwrap_or_default();
                for e in &tick.events {
                    if let Event::Cnp(c) = e {
                        self.follow_auction(now, c);
                    }
                }
                let r = &mut self.robots[i];
                for e in tick.events {
                    trace.push(TraceRecord::Robot { t: now, robot: r.id.to_string(), event: e });
                }
                if tick.answered {
                    r.remote_state = (tick.state, tick.contracts);
                    if tick.finished {
                        r.status = Status::Finished;
                    }
                }
                commands[i] = Some(StepOut::Remote(tick.command, tick.notices, tick.cnp));
            }
        }
        for (i, c) in commands.into_iter().enumerate() {
            match c {
                Some(StepOut::Local((command, outbox, cnp_outbox))) => {
                    self.apply(i, &command, dt, trace);
                    for n in outbox {
                        self.send(i, Carried::Here(n));
                    }
                    for m in cnp_outbox {
                        let to = self.cnp_receivers(m.receivers.as_slice());
                        self.send_cnp(i, &to, Carried::Here(m));
                    }
                }
                Some(StepOut::Remote(command, notices, cnp)) => {
                    self.apply(i, &command, dt, trace);
                    let from = self.robots[i].id.clone();
                    for message in notices {
                        self.send(i, Carried::Remote(Tag { from: from.clone(), message }));
                    }
                    for (message, receivers) in cnp {
                        let to = self.cnp_receivers(&receivers);
                        self.send_cnp(i, &to, Carried::Remote(Tag { from: from.clone(), message }));
                    }
                }
                None => {}
            }
        }
        self.check_tasks(trace);
        self.time = now + dt;
        if poses {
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
    }

    fn sail(&mut self, dt: f64) {
        for v in &mut self.vessels {
            if v.stopped || self.time < v.depart {
                v.velocity = Vec2::ZERO;
                continue;
            }
            let mut budget = v.speed * dt;
            while budget > 1e-12 {
                if v.next >= v.route.len() {
                    if v.looping && v.route.len() > 1 {
                        v.next = 0;
                    } else {
                        break;
                    }
                }
                let to = v.route[v.next];
                let d = to.dist(v.position);
                if d <= budget {
                    v.position = to;
                    budget -= d;
                    v.next += 1;
                } else {
                    v.position += (to - v.position).unit() * budget;
                    budget = 0.0;
                }
            }
            v.velocity = match v.route.get(v.next) {
                Some(to) if v.speed > 0.0 => (*to - v.position).unit() * v.speed,
                _ => Vec2::ZERO,
            };
        }
    }

    /// What robot `i` perceives now, of what its mission can use (`interest`), into `p`.
    fn perceive_into(&self, i: usize, interest: &Interest, p: &mut Perception) {
        let r = &self.robots[i];
        let pos = r.position;
        let objects = &mut p.objects;
        objects.clear();
        // How far each class matters, worked out once per class: objects of a class share its
        // text (one Arc, alive while the world is borrowed, so one address is one text).
        let mut memo: [(*const u8, usize, Option<f64>); 2] = [(std::ptr::null(), 0, None); 2];
        let mut reach_of = |class: &Arc<str>| {
            let key = (class.as_ptr(), class.len());
            if let Some(m) = memo.iter().find(|m| (m.0, m.1) == key) {
                return m.2;
            }
            let want = interest.reach(class);
            memo[1] = memo[0];
            memo[0] = (key.0, key.1, want);
            want
        };
        let mine_want = interest.reach(&self.mine_class);
        if let Some(want) = mine_want {
            let reach = sensors::reach(&r.sensors, Kind::Mine).max(NAKED_EYE).min(want);
            self.mine_grid.near(pos, reach, |k| {
                let m = &self.mines[k];
                if !m.neutralized && m.position.dist2(pos) <= reach * reach {
                    objects.push(Seen {
                        class: self.mine_class.clone(),
                        id: m.id.clone(),
                        position: m.position,
                        velocity: Vec2::ZERO,
                    });
                }
            });
        }
        if let (true, Some(want)) = (r.leader, mine_want) {
            for &k in &r.reported_mines {
                let m = &self.mines[k];
                if !m.neutralized && m.position.dist(pos) <= want && !objects.iter().any(|o| o.id == m.id) {
                    objects.push(Seen {
                        class: self.mine_class.clone(),
                        id: m.id.clone(),
                        position: m.position,
                        velocity: Vec2::ZERO,
                    });
                }
            }
        }
        let vessel_reach = sensors::reach(&r.sensors, Kind::Vessel).max(NAKED_EYE * 4.0);
        for v in &self.vessels {
            let Some(want) = reach_of(&v.class) else { continue };
            let reach = vessel_reach.min(want);
            // A leader also sees what its teammates within radio reach see.
            let reported = r.leader
                && v.position.dist(pos) <= want
                && (0..self.robots.len()).any(|j| {
                    let t = &self.robots[j];
                    self.hears(j, i)
                        && !matches!(t.status, Status::Lost { .. })
                        && v.position.dist(t.position) <= sensors::reach(&t.sensors, Kind::Vessel)
                });
            if v.position.dist2(pos) <= reach * reach || reported {
                objects.push(Seen {
                    class: v.class.clone(),
                    id: v.id.clone(),
                    position: v.position,
                    velocity: v.velocity,
                });
            }
        }
        let object_reach = sensors::reach(&r.sensors, Kind::Object).max(NAKED_EYE);
        for o in self.objects.iter().filter(|o| !o.disposed && o.held_by.is_none()) {
            let Some(want) = reach_of(&o.class) else { continue };
            let reach = object_reach.min(want);
            if o.position.dist2(pos) <= reach * reach {
                objects.push(Seen {
                    class: o.class.clone(),
                    id: o.id.clone(),
                    position: o.position,
                    velocity: Vec2::ZERO,
                });
            }
        }
        let picture = match r.comms_range {
            Some(c) => c.min(TEAM_PICTURE),
            None => TEAM_PICTURE,
        };
        let picture = if r.radio_ok() {
            interest.reach(&self.robot_class).map_or(0.0, |w| w.min(picture))
        } else {
            0.0
        };
        let obstacles = &mut p.obstacles;
        obstacles.clear();
        self.robot_grid.near(pos, picture.max(OBSTACLE_RANGE), |j| {
            let o = &self.robots[j];
            if j == i {
                return;
            }
            let d2 = o.position.dist2(pos);
            if d2 <= picture * picture && o.radio_ok() {
                objects.push(Seen {
                    class: self.robot_class.clone(),
                    id: o.id.clone(),
                    position: o.position,
                    velocity: Vec2::ZERO,
                });
            }
            let same_medium = (o.vehicle == VehicleType::Uav) == (r.vehicle == VehicleType::Uav);
            if same_medium && d2 <= OBSTACLE_RANGE * OBSTACLE_RANGE {
                obstacles.push((o.position, 1.0));
            }
        });
        // Nearest first, ties by id, so the order never depends on the grid.
        objects.sort_by(|a, b| {
            a.position.dist2(pos).total_cmp(&b.position.dist2(pos)).then_with(|| a.id.cmp(&b.id))
        });
        if r.vehicle != VehicleType::Uav {
            for land in &self.scenario.map.land {
                let (q, d) = land.nearest_edge(pos);
                if d <= OBSTACLE_RANGE {
                    obstacles.push((q, 0.0));
                }
            }
        }
        let m = &self.scenario.map;
        for q in [
            Vec2::new(m.origin.x, pos.y),
            Vec2::new(m.origin.x + m.width, pos.y),
            Vec2::new(pos.x, m.origin.y),
            Vec2::new(pos.x, m.origin.y + m.height),
        ] {
            if q.dist2(pos) <= OBSTACLE_RANGE * OBSTACLE_RANGE {
                obstacles.push((q, 0.0));
            }
        }
        p.holding = r.holding.map(|o| {
            let o = &self.objects[o];
            Seen { class: o.class.clone(), id: o.id.clone(), position: pos, velocity: Vec2::ZERO }
        });
        p.dt = self.scenario.dt;
        p.position = pos;
        p.heading = r.heading;
        p.max_speed = if r.drive_ok() && r.work.is_none() { r.max_speed } else { 0.0 };
        p.fuel = r.fuel;
        p.test_results.clone_from(&r.tests);
        p.faults.clone_from(&r.faults);
    }

    fn can_be_at(&self, i: usize, p: Vec2) -> bool {
        let map = &self.scenario.map;
        if !map.contains(p) {
            return false;
        }
        let v = self.robots[i].vehicle;
        if map.is_land(p) { sensors::allowed_on_land(v) } else { sensors::allowed_on_water(v) }
    }

    fn apply(&mut self, i: usize, command: &Command, dt: f64, trace: &mut Vec<TraceRecord>) {
        let now = self.time;
        // Moving.
        let (pos, drive_ok, max_speed, work) = {
            let r = &self.robots[i];
            (r.position, r.drive_ok(), r.max_speed, r.work)
        };
        let v = command.velocity.clamp_len(max_speed);
        if drive_ok && work.is_none() && v.len() > 1e-12 && self.robots[i].fuel > 0.0 {
            let target = pos + v * dt;
            // Blocked by terrain: slide along whichever axis is free, else stay.
            let next = [target, Vec2::new(target.x, pos.y), Vec2::new(pos.x, target.y)]
                .into_iter()
                .find(|p| self.can_be_at(i, *p))
                .unwrap_or(pos);
            let r = &mut self.robots[i];
            let d = next.dist(pos);
            r.position = next;
            r.heading = v.heading();
            r.distance += d;
            let burn = d / r.range_on_full;
            r.fuel -= burn;
            r.fuel_used += burn;
        }
        {
            let r = &mut self.robots[i];
            if r.faults.contains(&Fault::FuelLeak) {
                let leak = (LEAK_RATE * dt).min(r.fuel.max(0.0));
                r.fuel -= leak;
                r.fuel_used += leak;
            }
            if r.fuel <= 0.0 && r.status == Status::Active {
                r.fuel = 0.0;
                let reason = "out of fuel".to_string();
                trace.push(TraceRecord::World { t: now, what: format!("lost: {} ({reason})", r.id) });
                r.status = Status::Lost { reason };
                return;
            }
        }
        // Work under way (neutralising a mine) finishes.
        if let Some((mine, until)) = self.robots[i].work {
            if now + 1e-9 >= until {
                self.robots[i].work = None;
                if !self.mines[mine].neutralized {
                    self.mines[mine].neutralized = true;
                    self.mines[mine].neutralized_by = Some(i);
                    trace.push(TraceRecord::World {
                        t: now,
                        what: format!("neutralized: {} by {}", self.mines[mine].id, self.robots[i].id),
                    });
                }
            }
        }
        for a in &command.actions {
            match a {
                Action::Neutralize { object, duration } => {
                    let pos = self.robots[i].position;
                    let reach = if *duration <= 0.0 { DESTROY_REACH } else { REACH };
                    if let Some(m) = self
                        .mines
                        .iter()
                        .position(|m| *m.id == **object && !m.neutralized && m.position.dist(pos) <= reach)
                    {
                        if *duration <= 0.0 {
                            self.mines[m].neutralized = true;
                            self.mines[m].neutralized_by = Some(i);
                            trace.push(TraceRecord::World {
                                t: now,
                                what: format!("neutralized: {} by {}", object, self.robots[i].id),
                            });
                        } else {
                            self.robots[i].work = Some((m, now + duration));
                        }
                    }
                }
                Action::PickUp { object } => {
                    let pos = self.robots[i].position;
                    if self.robots[i].holding.is_none() {
                        if let Some(o) = self.objects.iter().position(|o| {
                            *o.id == **object
                                && o.held_by.is_none()
                                && !o.disposed
                                && o.position.dist(pos) <= REACH
                        }) {
                            self.objects[o].held_by = Some(i);
                            self.robots[i].holding = Some(o);
                            trace.push(TraceRecord::World {
                                t: now,
                                what: format!("picked up: {} by {}", object, self.robots[i].id),
                            });
                        }
                    }
                }
                Action::Drop => {
                    if let Some(o) = self.robots[i].holding.take() {
                        self.objects[o].held_by = None;
                        self.objects[o].position = self.robots[i].position;
                    }
                }
                Action::PutInEod => {
                    if let Some(o) = self.robots[i].holding.take() {
                        self.objects[o].held_by = None;
                        self.objects[o].disposed = true;
                        self.objects[o].disposed_by = Some(i);
                        trace.push(TraceRecord::World {
                            t: now,
                            what: format!("disposed: {} by {}", self.objects[o].id, self.robots[i].id),
                        });
                    }
                }
                Action::Test { object, .. } => {
                    let pos = self.robots[i].position;
                    let result = self
                        .objects
                        .iter()
                        .find(|o| *o.id == **object && o.position.dist(pos) <= REACH)
                        .map(|o| o.tests_positive)
                        .or_else(|| {
                            self.mines
                                .iter()
                                .any(|m| *m.id == **object && m.position.dist(pos) <= REACH)
                                .then_some(true)
                        });
                    if let Some(r) = result {
                        self.robots[i].tests.push((object.clone(), r));
                    }
                }
                Action::TerminateMission => {
                    self.terminated = true;
                    trace.push(TraceRecord::World {
                        t: now,
                        what: format!("mission terminated by {}", self.robots[i].id),
                    });
                }
                Action::Alert { .. } | Action::NotifyOperator { .. } | Action::TerminateRobot => {}
            }
        }
        if let Some(o) = self.robots[i].holding {
            self.objects[o].position = self.robots[i].position;
        }
    }

    /// Queues a notice from robot `from` to every robot its radio reaches.
    fn send(&mut self, from: usize, notice: Carried<Notice>) {
        let (pos, range, ok) = {
            let r = &self.robots[from];
            (r.position, r.comms_range, r.radio_ok())
        };
        if !ok {
            return;
        }
        let latency = self.scenario.comms.latency;
        let mut receivers: Vec<usize> = Vec::new();
        match range {
            Some(c) => self.robot_grid.near(pos, c, |j| receivers.push(j)),
            None => receivers.extend(0..self.robots.len()),
        }
        // In robot order, so the draws of the loss model do not depend on the grid.
        receivers.sort_unstable();
        for j in receivers {
            if j == from || self.robots[j].status != Status::Active || !self.robots[j].radio_ok() {
                continue;
            }
            if range.is_some_and(|c| self.robots[j].position.dist(pos) > c) {
                continue;
            }
            self.messages_sent += 1;
            if uniform(&mut self.rng) < self.scenario.comms.loss {
                self.messages_lost += 1;
                continue;
            }
            self.in_flight.push((self.time + latency, j, notice.clone()));
        }
    }

    /// Whether robot `j` hears robot `from`: both radios work, `j` is running, and `j` is
    /// within `from`'s radio reach.
    fn hears(&self, from: usize, j: usize) -> bool {
        let (a, b) = (&self.robots[from], &self.robots[j]);
        j != from
            && a.radio_ok()
            && b.radio_ok()
            && b.status == Status::Active
            && a.comms_range.is_none_or(|c| a.position.dist(b.position) <= c)
    }

    /// The robots of a Contract Net message's receivers, in the message's order.
    fn cnp_receivers(&self, receivers: &[armada_cnp::AgentId]) -> Vec<usize> {
        receivers.iter().filter_map(|a| self.agent_robot.get(a.0 as usize).copied().flatten()).collect()
    }

    /// Queues a Contract Net message from robot `from` to each of its receivers (`to`, in the
    /// message's order) its radio reaches (one transmission per receiver, each lost or
    /// delayed on its own).
    fn send_cnp(&mut self, from: usize, to: &[usize], m: Carried<Message>) {
        let latency = self.scenario.comms.latency;
        for &j in to {
            if !self.hears(from, j) {
                continue;
            }
            self.messages_sent += 1;
            if uniform(&mut self.rng) < self.scenario.comms.loss {
                self.messages_lost += 1;
                continue;
            }
            self.cnp_in_flight.push((self.time + latency, j, m.clone()));
        }
    }

    /// A leader hears of the mines its teammates within radio reach sense (their contact
    /// reports), and keeps them in its picture until they are neutralised.
    fn gather_reports(&mut self) {
        for l in 0..self.robots.len() {
            if !self.robots[l].leader || self.robots[l].status != Status::Active {
                continue;
            }
            let mut found = Vec::new();
            for j in 0..self.robots.len() {
                if !self.hears(j, l) || matches!(self.robots[j].status, Status::Lost { .. }) {
                    continue;
                }
                let r = &self.robots[j];
                let reach = sensors::reach(&r.sensors, Kind::Mine);
                if reach <= 0.0 {
                    continue;
                }
                let pos = r.position;
                self.mine_grid.near(pos, reach, |k| {
                    if !self.mines[k].neutralized && self.mines[k].position.dist2(pos) <= reach * reach {
                        found.push(k);
                    }
                });
            }
            let known = &mut self.robots[l].reported_mines;
            known.extend(found);
            known.sort_unstable();
            known.dedup();
            let mines = &self.mines;
            known.retain(|&k| !mines[k].neutralized);
        }
    }

    /// Follows an auction from what its leader and contractors tell.
    fn follow_auction(&mut self, now: f64, e: &CnpEvent) {
        match e {
            CnpEvent::Injected { task, name, at } => {
                self.auctions.insert(
                    *task,
                    Auction {
                        outcome: AuctionOutcome {
                            task: *task,
                            name: name.clone(),
                            at: *at,
                            injected: now,
                            contractors: Vec::new(),
                            reallocated: Vec::new(),
                            done: false,
                            detail: String::new(),
                        },
                        ended: false,
                    },
                );
            }
            CnpEvent::Awarded { task, robot, .. } => {
                if let Some(a) = self.auctions.get_mut(task) {
                    a.outcome.contractors.push(robot.clone());
                }
            }
            CnpEvent::Reallocated { task, after, .. } => {
                self.reallocations += 1;
                if let Some(a) = self.auctions.get_mut(task) {
                    a.outcome.reallocated.push(after.clone());
                }
            }
            CnpEvent::Ended { task, done, detail, .. } => {
                if let Some(a) = self.auctions.get_mut(task) {
                    a.outcome.done = *done;
                    a.outcome.detail = detail.clone();
                    a.ended = true;
                }
            }
            CnpEvent::Won { .. }
            | CnpEvent::Reneged { .. }
            | CnpEvent::Yielded { .. }
            | CnpEvent::Bid { .. } => {}
        }
    }

    /// The contracts the robots hold now, by task: never more than one robot each (the
    /// invariant the runtime design keeps).
    pub fn contractors(&self) -> BTreeMap<u32, Vec<String>> {
        let mut held: BTreeMap<u32, Vec<String>> = BTreeMap::new();
        let now = armada_runtime::cnp_role::instant(self.time);
        for r in &self.robots {
            if let Some(role) = r.exec.as_ref().and_then(|e| e.cnp_role()) {
                for task in role.contracts(now) {
                    held.entry(task).or_default().push(r.id.to_string());
                }
            } else if r.remote && r.status == Status::Active {
                for &task in &r.remote_state.1 {
                    held.entry(task).or_default().push(r.id.to_string());
                }
            }
        }
        held
    }

    /// The auctions so far, each with its outcome if it has ended.
    pub fn auctions(&self) -> impl Iterator<Item = (&AuctionOutcome, bool)> {
        self.auctions.values().map(|a| (&a.outcome, a.ended))
    }

    fn check_tasks(&mut self, trace: &mut Vec<TraceRecord>) {
        let now = self.time;
        for t in 0..self.tasks.len() {
            if self.tasks[t].status != TaskStatus::Open {
                continue;
            }
            // The robot that must do it, if one must.
            let by: Option<usize> = match &self.tasks[t].by {
                Some(id) => match self.robots.iter().position(|r| *r.id == **id) {
                    Some(i) => Some(i),
                    None => continue,
                },
                None => None,
            };
            let counts = |i: usize| by.is_none_or(|b| b == i);
            let near = |world: &World, p: Vec2, d: f64| -> Option<usize> {
                world.robots.iter().enumerate().position(|(i, r)| {
                    counts(i) && !matches!(r.status, Status::Lost { .. }) && r.position.dist(p) <= d
                })
            };
            let done: Option<usize> = match self.tasks[t].goal.clone() {
                TaskGoal::Neutralize { mine } => {
                    let m = self.mines.iter().find(|m| *m.id == *mine);
                    m.filter(|m| m.neutralized).and_then(|m| m.neutralized_by).filter(|i| counts(*i))
                }
                TaskGoal::Intercept { vessel, distance } => {
                    let v = self.vessels.iter().position(|v| *v.id == *vessel);
                    match v.and_then(|v| near(self, self.vessels[v].position, distance).map(|r| (v, r))) {
                        Some((v, r)) => {
                            self.vessels[v].stopped = true;
                            Some(r)
                        }
                        None => None,
                    }
                }
                TaskGoal::Track { vessel, distance, duration }
                | TaskGoal::Inspect { target: vessel, distance, duration } => {
                    let p = self
                        .vessels
                        .iter()
                        .find(|v| *v.id == *vessel)
                        .map(|v| v.position)
                        .or_else(|| self.objects.iter().find(|o| *o.id == *vessel).map(|o| o.position))
                        .or_else(|| self.mines.iter().find(|m| *m.id == *vessel).map(|m| m.position));
                    // The robot already keeping watch goes on holding it while it stays close,
                    // though another comes closer or earlier in the team.
                    let keeper = |p: Vec2| {
                        self.tasks[t].held_since.map(|(_, who)| who).filter(|&i| {
                            let r = &self.robots[i];
                            counts(i)
                                && !matches!(r.status, Status::Lost { .. })
                                && r.position.dist(p) <= distance
                        })
                    };
                    match p.and_then(|p| keeper(p).or_else(|| near(self, p, distance))) {
                        Some(r) => {
                            let since = match self.tasks[t].held_since {
                                Some((s, who)) if who == r => s,
                                _ => {
                                    self.tasks[t].held_since = Some((now, r));
                                    now
                                }
                            };
                            (now - since >= duration - 1e-9).then_some(r)
                        }
                        None => {
                            self.tasks[t].held_since = None;
                            None
                        }
                    }
                }
                TaskGoal::Reach { point, radius, robot } => {
                    let p = Vec2::from_point(point);
                    match robot {
                        Some(id) => self
                            .robots
                            .iter()
                            .position(|r| *r.id == *id && r.position.dist(p) <= radius)
                            .filter(|i| counts(*i)),
                        None => near(self, p, radius),
                    }
                }
                TaskGoal::Dispose { object } => {
                    let o = self.objects.iter().find(|o| *o.id == *object);
                    o.filter(|o| o.disposed).and_then(|o| o.disposed_by).filter(|i| counts(*i))
                }
            };
            if let Some(r) = done {
                let robot = self.robots.get(r).map(|r| r.id.clone()).unwrap_or_default();
                trace.push(TraceRecord::World {
                    t: now,
                    what: format!("task done: {} by {}", self.tasks[t].id, robot),
                });
                self.tasks[t].status = TaskStatus::Done { at: now, robot: robot.to_string() };
            }
        }
    }

    /// Settles open tasks at the end and reports the outcome.
    pub fn finish(&mut self) -> Metrics {
        let limit_reached = self.time >= self.scenario.time_limit - 1e-9;
        for t in &mut self.tasks {
            if t.status == TaskStatus::Open {
                let reason = if self.terminated {
                    "the mission was terminated before it was done".to_string()
                } else if limit_reached {
                    format!("not done by the time limit ({} s)", self.scenario.time_limit)
                } else {
                    "no robot was left to do it".to_string()
                };
                t.status = TaskStatus::Failed { reason };
            }
        }
        for a in self.auctions.values_mut().filter(|a| !a.ended) {
            let end = if self.terminated {
                "the mission was terminated".to_string()
            } else if limit_reached {
                format!("the time limit ({} s) was reached", self.scenario.time_limit)
            } else if self.robots.iter().all(|r| r.status != Status::Active) {
                "no robot was left running".to_string()
            } else {
                "the rehearsal ended, every task done,".to_string()
            };
            a.outcome.detail = match a.outcome.contractors.last() {
                Some(c) => format!("not reported done: {end} while {c} held it"),
                None => format!("not awarded: {end} first"),
            };
            a.ended = true;
        }
        let done = self.tasks.iter().filter(|t| matches!(t.status, TaskStatus::Done { .. })).count();
        let failed = self.tasks.len() - done;
        Metrics {
            success: failed == 0,
            time: self.time,
            tasks_total: self.tasks.len(),
            tasks_done: done,
            tasks_failed: failed,
            reallocations: self.reallocations,
            robots_lost: self.robots.iter().filter(|r| matches!(r.status, Status::Lost { .. })).count(),
            messages_sent: self.messages_sent,
            messages_lost: self.messages_lost,
            tasks: self
                .tasks
                .iter()
                .map(|t| TaskOutcome { id: t.id.clone(), status: t.status.clone() })
                .collect(),
            robots: self
                .robots
                .iter()
                .map(|r| RobotOutcome {
                    id: r.id.to_string(),
                    distance: r.distance,
                    fuel_used: r.fuel_used,
                    fuel_left: r.fuel,
                    status: r.status.clone(),
                    state: r.state_path(),
                })
                .collect(),
            auctions: self.auctions.values().map(|a| a.outcome.clone()).collect(),
        }
    }
}

fn fault_name(f: &Fault) -> String {
    match f {
        Fault::Drive => "drive".into(),
        Fault::Radio => "radio".into(),
        Fault::FuelLeak => "fuel_leak".into(),
        Fault::Sensor(s) => format!("sensor:{s}"),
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
