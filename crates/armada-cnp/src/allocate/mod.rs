//! Pre-mission allocation: which robot does which task, before the mission runs.
//!
//! Two allocators with one result type ([`Allocation`] for a bid matrix, [`TeamAllocation`]
//! for a request over a team):
//! - [`Allocator::Cnp`], the paper's (section IV-A): one auction per task in request order,
//!   run through the protocol machines ([`Initiator`] and [`Participant`]); the highest bid
//!   wins, ties going to the lower robot id; a robot wins at most one task (it refuses as busy
//!   once it holds one); a task on which no robot bids above 0 is left unassigned with its
//!   reasons, and the auctions go on.
//! - [`Allocator::Optimal`]: among the one-to-one assignments that allocate the most tasks,
//!   one of maximum total bid (rectangular matrices allowed; a refusal is no edge), by the
//!   linear assignment solver of [`crate::lap`].
//!
//! For a request over a team ([`allocate_request`]) robots are numbered in the order of their
//! ids (so "ties go to the lower robot id" is the team file's id, compared as text), bids are
//! the robots' own ([`RobotProfile`]), and a failed task names the constraints no robot met
//! and what would fix it.

mod csv;

pub use csv::{CsvError, CsvProblem};

use crate::bid::{Bid, Bidder, RobotProfile, TableBidder};
use crate::id::{AgentId, TaskId};
use crate::initiator::{Answer, Failure, Initiator, InitiatorConfig, InitiatorEvent};
use crate::lap;
use crate::message::Message;
use crate::participant::{Participant, ParticipantConfig};
use crate::task::{Constraint, ConstraintSet, Environment, SpecError, TaskSpec};
use crate::time::Instant;
use armada_mission::{Request, Team, VehicleType};
use serde::Serialize;
use std::collections::VecDeque;
use std::fmt;
use std::str::FromStr;

/// Which allocator: the command line's `--allocator` and the plan's `allocator`, by
/// [`Allocator::name`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Allocator {
    /// The paper's sequential auction.
    Cnp,
    /// The most tasks, then the largest total bid.
    Optimal,
}

impl Allocator {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Allocator::Cnp => "cnp",
            Allocator::Optimal => "optimal",
        }
    }
}

/// A name that is no allocator's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected an allocator cnp or optimal, found \"{found}\"")]
pub struct UnknownAllocator {
    /// The name given, as written.
    pub found: String,
}

impl FromStr for Allocator {
    type Err = UnknownAllocator;
    fn from_str(s: &str) -> Result<Allocator, UnknownAllocator> {
        match s {
            "cnp" => Ok(Allocator::Cnp),
            "optimal" => Ok(Allocator::Optimal),
            _ => Err(UnknownAllocator { found: s.to_string() }),
        }
    }
}

/// A bid matrix is not one: the numbers do not fit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MatrixError {
    /// The number of bids is not tasks x robots.
    #[error("expected {tasks} x {robots} bids, found {found}")]
    Shape {
        /// The rows asked for (or found, for rows of unequal length).
        tasks: usize,
        /// The columns asked for (the first row's length, for rows).
        robots: usize,
        /// How many bids there were in all.
        found: usize,
    },
    /// A bid is not a number from 0 to 1.
    #[error("task {task}, robot {robot}: expected a bid from 0 to 1, found {found}")]
    Bid {
        /// The bid's row, from 0.
        task: usize,
        /// The bid's column, from 0.
        robot: usize,
        /// The bid as Rust writes the number (`1.5`, `NaN`, `-inf`).
        found: String,
    },
}

/// Bids of robots (columns) for tasks (rows, in auction order); 0 is a refusal.
#[derive(Debug, Clone, PartialEq)]
pub struct BidMatrix {
    tasks: usize,
    robots: usize,
    bids: Vec<f64>,
}

impl BidMatrix {
    /// A matrix of `tasks` rows and `robots` columns, row-major. Every bid must be a number
    /// from 0 to 1.
    pub fn new(tasks: usize, robots: usize, bids: Vec<f64>) -> Result<BidMatrix, MatrixError> {
        if tasks.checked_mul(robots) != Some(bids.len()) {
            return Err(MatrixError::Shape { tasks, robots, found: bids.len() });
        }
        if let Some(k) = bids.iter().position(|b| !(0.0..=1.0).contains(b)) {
            return Err(MatrixError::Bid { task: k / robots, robot: k % robots, found: bids[k].to_string() });
        }
        Ok(BidMatrix { tasks, robots, bids })
    }

    /// A matrix of rows, which must all be as long.
    pub fn from_rows(rows: &[Vec<f64>]) -> Result<BidMatrix, MatrixError> {
        let robots = rows.first().map_or(0, Vec::len);
        let bids: Vec<f64> = rows.iter().flatten().copied().collect();
        if rows.iter().any(|r| r.len() != robots) {
            return Err(MatrixError::Shape { tasks: rows.len(), robots, found: bids.len() });
        }
        BidMatrix::new(rows.len(), robots, bids)
    }

    /// Reads CSV: one line per task, comma-separated bids per robot.
    pub fn from_csv(text: &str) -> Result<BidMatrix, CsvError> {
        csv::parse(text)
    }

    /// How many tasks (rows) it has.
    pub fn tasks(&self) -> usize {
        self.tasks
    }

    /// How many robots (columns) it has.
    pub fn robots(&self) -> usize {
        self.robots
    }

    /// The bid of `robot` for `task` (0 is a refusal).
    pub fn get(&self, task: usize, robot: usize) -> f64 {
        self.bids[task * self.robots + robot]
    }

    /// Every robot's bid for `task`, by column.
    pub fn row(&self, task: usize) -> &[f64] {
        &self.bids[task * self.robots..(task + 1) * self.robots]
    }
}

/// One task's award.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Assignment {
    /// The task's row.
    pub task: usize,
    /// The robot's column.
    pub robot: usize,
    /// The winning bid, with its terms.
    pub bid: Bid,
}

/// Why a task got no robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum UnassignedReason {
    /// No robot bid above 0. Each robot's refusal, by column: the constraints it failed (a
    /// robot that held an earlier task in the sequential auction refuses as busy).
    NoBids {
        /// Every robot's refusal, by column.
        refusals: Vec<ColumnRefusal>,
    },
    /// Robots bid, but giving the task one would allocate fewer tasks in all (optimal only).
    Outnumbered {
        /// The robots that bid, by column.
        bidders: Vec<usize>,
    },
}

/// A robot's refusal of a task in a bid matrix: its column and the constraints it failed.
/// Serialised as the pair `[robot, unmet]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnRefusal {
    /// The robot's column.
    pub robot: usize,
    /// What it failed ([`Constraint::Declined`] alone for a bid of 0 from a matrix, which gives
    /// no reason; [`Constraint::Busy`] alone for a robot not asked because it held a task).
    pub unmet: ConstraintSet,
}

impl Serialize for ColumnRefusal {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (self.robot, self.unmet).serialize(s)
    }
}

impl fmt::Display for UnassignedReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnassignedReason::NoBids { refusals } => {
                let busy = refusals.iter().filter(|r| r.unmet.contains(Constraint::Busy)).count();
                if busy > 0 {
                    write!(f, "no robot bids above 0 ({busy} of {} hold earlier tasks)", refusals.len())
                } else {
                    f.write_str("no robot bids above 0")
                }
            }
            UnassignedReason::Outnumbered { bidders } => write!(
                f,
                "the {} robots that bid are needed for other tasks to allocate the most tasks",
                bidders.len()
            ),
        }
    }
}

/// A task left without a robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unassigned {
    /// The task's row.
    pub task: usize,
    /// Why no robot got it.
    pub reason: UnassignedReason,
}

/// An allocation of a bid matrix's tasks to its robots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Allocation {
    /// The awards, by task.
    pub assignments: Vec<Assignment>,
    /// The tasks without a robot, by task.
    pub unassigned: Vec<Unassigned>,
    /// The sum of the winning bids.
    pub total: f64,
}

impl Allocation {
    fn from_parts(mut assignments: Vec<Assignment>, mut unassigned: Vec<Unassigned>) -> Allocation {
        assignments.sort_by_key(|a| a.task);
        unassigned.sort_by_key(|u| u.task);
        let total = assignments.iter().map(|a| a.bid.value).sum();
        Allocation { assignments, unassigned, total }
    }

    /// The robot of a task, if it has one.
    pub fn robot_of(&self, task: usize) -> Option<usize> {
        self.assignments.iter().find(|a| a.task == task).map(|a| a.robot)
    }
}

/// Allocates a bid matrix's tasks with the chosen allocator.
pub fn allocate_matrix(matrix: &BidMatrix, allocator: Allocator) -> Allocation {
    match allocator {
        Allocator::Cnp => cnp_matrix(matrix),
        Allocator::Optimal => optimal(matrix, None),
    }
}

// --- cnp: the sequential auction, through the machines ------------------------------------------

/// The planner's agent id in the pre-mission auctions.
pub const PLANNER: AgentId = AgentId(u32::MAX);

/// What one auction of the sequential allocation gave.
#[derive(Debug, Clone, PartialEq)]
pub enum AuctionResult {
    /// Awarded to this robot (its agent number) with this bid.
    Awarded(usize, Bid),
    /// No robot got the task; the initiator's reason.
    Failed(Failure),
}

/// Runs the paper's pre-mission allocation: one auction per task, in order, each through an
/// [`Initiator`] and the robots' [`Participant`]s, with messages delivered at once and in
/// order. Robot `k` is agent `k`. Each robot holds at most one task: a CFP goes to the robots
/// still available (holding no task), as the paper's planner sends it; one that went to a
/// robot holding a task would be refused as busy.
pub fn run_sequential_auctions<B: Bidder>(tasks: Vec<TaskSpec>, bidders: Vec<B>) -> Vec<AuctionResult> {
    let now = Instant::ZERO;
    let mut participants: Vec<Participant<B>> = bidders
        .into_iter()
        .enumerate()
        .map(|(k, b)| Participant::new(AgentId(k as u32), b, ParticipantConfig::default()))
        .collect();
    let mut available: Vec<AgentId> = (0..participants.len()).map(|k| AgentId(k as u32)).collect();
    let mut results = Vec::with_capacity(tasks.len());
    let mut pending: VecDeque<Message> = VecDeque::new();
    for task in tasks {
        let mut init =
            Initiator::new(PLANNER, task, available.iter().copied(), InitiatorConfig::premission());
        init.start(now);
        let mut now = now;
        let mut result = None;
        loop {
            while let Some(m) = init.poll_transmit() {
                pending.push_back(m);
            }
            while let Some(e) = init.poll_event() {
                match e {
                    InitiatorEvent::Awarded { contractor, bid, .. } => {
                        if let Ok(i) = available.binary_search(&contractor) {
                            available.remove(i);
                        }
                        result = Some(AuctionResult::Awarded(contractor.0 as usize, bid));
                    }
                    InitiatorEvent::Ended(crate::initiator::Outcome::Failed(f)) => {
                        result = Some(AuctionResult::Failed(f));
                    }
                    _ => {}
                }
            }
            let Some(msg) = pending.pop_front() else {
                // Nothing in flight: only time can move the auction on.
                if result.is_some() {
                    break;
                }
                match init.poll_timeout() {
                    Some(t) => {
                        now = now.max(t);
                        init.handle_timeout(now);
                        continue;
                    }
                    None => break,
                }
            };
            for &to in msg.receivers.as_slice() {
                if to == PLANNER {
                    init.handle_message(now, &msg);
                    continue;
                }
                let Some(p) = participants.get_mut(to.0 as usize) else { continue };
                p.handle_message(now, &msg);
                while let Some(reply) = p.poll_transmit() {
                    if reply.receivers.contains(PLANNER) {
                        init.handle_message(now, &reply);
                    }
                }
                while p.poll_event().is_some() {}
            }
        }
        results.push(result.unwrap_or(AuctionResult::Failed(Failure::Cancelled { round: 0 })));
    }
    results
}

fn cnp_matrix(matrix: &BidMatrix) -> Allocation {
    let tasks: Vec<TaskSpec> = (0..matrix.tasks()).map(|t| TaskSpec::new(TaskId(t as u32), "task")).collect();
    let bidders: Vec<TableBidder> = (0..matrix.robots())
        .map(|r| TableBidder { bids: (0..matrix.tasks()).map(|t| matrix.get(t, r)).collect() })
        .collect();
    sequential_allocation(tasks, bidders)
}

/// The paper's allocation: the sequential auctions' results as an allocation, a failed
/// task's reason naming every robot.
fn sequential_allocation<B: Bidder>(tasks: Vec<TaskSpec>, bidders: Vec<B>) -> Allocation {
    let robots = bidders.len();
    let mut assignments = Vec::new();
    let mut unassigned = Vec::new();
    for (task, result) in run_sequential_auctions(tasks, bidders).into_iter().enumerate() {
        match result {
            AuctionResult::Awarded(robot, bid) => assignments.push(Assignment { task, robot, bid }),
            AuctionResult::Failed(f) => {
                unassigned.push(Unassigned { task, reason: no_bids_reason(&f, robots) })
            }
        }
    }
    Allocation::from_parts(assignments, unassigned)
}

/// The reason of a failed sequential auction, with every robot: those not asked held a task.
fn no_bids_reason(f: &Failure, robots: usize) -> UnassignedReason {
    let mut refusals: Vec<ColumnRefusal> = (0..robots)
        .map(|robot| ColumnRefusal { robot, unmet: ConstraintSet::one(Constraint::Busy) })
        .collect();
    if let Failure::NoBids { answers, .. } = f {
        for (a, ans) in answers {
            if let Some(slot) = refusals.get_mut(a.0 as usize) {
                slot.unmet = match ans {
                    Answer::Refused(r) => r.unmet,
                    _ => ConstraintSet::one(Constraint::Declined),
                };
            }
        }
    }
    UnassignedReason::NoBids { refusals }
}

// --- optimal ------------------------------------------------------------------------------------

/// The optimal allocation: the most tasks, then the largest total. `bids` gives the bid
/// with its terms for each positive cell (when the matrix came from robots' own bids).
fn optimal(matrix: &BidMatrix, bids: Option<&[Option<Bid>]>) -> Allocation {
    let (n, m) = (matrix.tasks(), matrix.robots());
    let complete = matrix.bids.iter().all(|b| *b > 0.0);
    // Lifting every edge by more than the largest matching's size makes one more edge worth
    // more than any gain in total; not needed when every robot bids on every task.
    let lift = if complete { 0.0 } else { (n.min(m) + 1) as f64 };
    let cost = |task: usize, robot: usize| {
        let b = matrix.get(task, robot);
        if b > 0.0 { -(lift + b) } else { 0.0 }
    };
    // Each task's robot (or none). A matrix near square is padded square for Jonker-Volgenant
    // (fast, and the padding at most doubles it); a long thin one goes to the rectangular
    // solver with the shorter side as rows (100,000 robots for 2 tasks padded would be 80 GB).
    let side = n.max(m);
    let x: Vec<usize> = if side * side <= 2 * n * m {
        let mut costs = vec![0.0f64; side * side];
        for task in 0..n {
            for robot in 0..m {
                costs[task * side + robot] = cost(task, robot);
            }
        }
        lap::solve(side, &costs)
    } else if n < m {
        let costs: Vec<f64> = (0..n * m).map(|k| cost(k / m, k % m)).collect();
        lap::solve_rectangular(n, m, &costs)
    } else {
        let costs: Vec<f64> = (0..m * n).map(|k| cost(k % n, k / n)).collect();
        let robot_to_task = lap::solve_rectangular(m, n, &costs);
        let mut task_to_robot = vec![usize::MAX; n];
        for (robot, &task) in robot_to_task.iter().enumerate() {
            if let Some(slot) = task_to_robot.get_mut(task) {
                *slot = robot;
            }
        }
        task_to_robot
    };
    let mut assignments = Vec::new();
    let mut unassigned = Vec::new();
    for (task, &robot) in x.iter().enumerate().take(n) {
        if robot < m && matrix.get(task, robot) > 0.0 {
            let value = matrix.get(task, robot);
            let bid = bids
                .and_then(|b| b[task * m + robot])
                .unwrap_or(Bid { value, terms: crate::bid::Terms::External });
            assignments.push(Assignment { task, robot, bid });
        } else {
            let bidders: Vec<usize> = (0..m).filter(|r| matrix.get(task, *r) > 0.0).collect();
            let reason = if bidders.is_empty() {
                UnassignedReason::NoBids {
                    refusals: (0..m)
                        .map(|robot| ColumnRefusal { robot, unmet: ConstraintSet::one(Constraint::Declined) })
                        .collect(),
                }
            } else {
                UnassignedReason::Outnumbered { bidders }
            };
            unassigned.push(Unassigned { task, reason });
        }
    }
    Allocation::from_parts(assignments, unassigned)
}

// --- a request over a team ----------------------------------------------------------------------

/// A task's award, named.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamAssignment {
    /// The task's id in the request.
    pub task_id: u32,
    /// The task's type.
    pub task: String,
    /// The robot's id in the team.
    pub robot: String,
    /// The robot's place in the team file.
    pub robot_index: usize,
    /// The winning bid, with its terms.
    pub bid: Bid,
    /// The bid explained for the operator ([`Bid::explain`]): its value and what it was made of.
    pub explanation: String,
}

/// A task no robot got, with the reason and what would fix it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamFailure {
    /// The task's id in the request.
    pub task_id: u32,
    /// The task's type.
    pub task: String,
    /// Why, in one sentence for the operator.
    pub reason: String,
    /// The task constraints that no robot met.
    pub unmet_by_all: Vec<String>,
    /// Each robot's refusal, in robot id order.
    pub refusals: Vec<RobotRefusal>,
    /// What would fix it: a constraint whose relaxing would let a robot qualify, a robot to
    /// free, or a platform to add.
    pub fixes: Vec<String>,
}

/// A robot's refusal of a request's task: its id and what it failed, each written for the
/// operator (`SONAR (sensor missing)`; a robot that holds another task also names what it
/// would fail once free). Serialised as the pair `[robot, lacks]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotRefusal {
    /// The robot's id in the team.
    pub robot: String,
    /// What it failed, in [`ConstraintSet::iter`] order.
    pub lacks: Vec<String>,
}

impl Serialize for RobotRefusal {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (&self.robot, &self.lacks).serialize(s)
    }
}

/// The allocation of a request's tasks over a team.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamAllocation {
    /// Which allocator made it.
    pub allocator: Allocator,
    /// The awards, in request order.
    pub assignments: Vec<TeamAssignment>,
    /// The tasks no robot got, in request order.
    pub failures: Vec<TeamFailure>,
    /// The sum of the winning bids.
    pub total: f64,
}

impl TeamAllocation {
    /// Whether every task got a robot.
    pub fn is_complete(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Allocates a request's tasks (in request order) over a team, with the chosen allocator.
/// Robots bid with their own [`RobotProfile`]s at mission time 0. A task whose constraints
/// cannot be read is an error naming it.
pub fn allocate_request(
    request: &Request,
    team: &Team,
    allocator: Allocator,
) -> Result<TeamAllocation, SpecError> {
    let tasks: Vec<TaskSpec> = request.tasks.iter().map(TaskSpec::from_task).collect::<Result<_, _>>()?;
    let profiles: Vec<RobotProfile> = team.robots.iter().map(RobotProfile::of).collect();
    Ok(allocate_specs(&tasks, team, &profiles, allocator))
}

/// Allocates tasks over a team whose robots bid with these profiles (one per robot, in team
/// order): the core of [`allocate_request`], for callers that have built the specs and
/// profiles themselves.
pub fn allocate_specs(
    tasks: &[TaskSpec],
    team: &Team,
    profiles: &[RobotProfile],
    allocator: Allocator,
) -> TeamAllocation {
    // Agent k is the robot with the k-th smallest id, so ties go to the lower robot id.
    let mut order: Vec<usize> = (0..team.robots.len().min(profiles.len())).collect();
    order.sort_by(|a, b| team.robots[*a].id.cmp(&team.robots[*b].id).then(a.cmp(b)));
    let agent_profiles: Vec<RobotProfile> = order.iter().map(|&i| profiles[i].clone()).collect();
    let now = Instant::ZERO;
    let allocation = match allocator {
        Allocator::Cnp => sequential_allocation(tasks.to_vec(), agent_profiles.clone()),
        Allocator::Optimal => {
            let m = agent_profiles.len();
            let mut values = Vec::with_capacity(tasks.len() * m);
            let mut bids = Vec::with_capacity(tasks.len() * m);
            let mut refusals: Vec<Vec<ColumnRefusal>> = vec![Vec::new(); tasks.len()];
            for (t, task) in tasks.iter().enumerate() {
                for (k, p) in agent_profiles.iter().enumerate() {
                    match p.evaluate(task, now) {
                        Ok(b) => {
                            values.push(b.value);
                            bids.push(Some(b));
                        }
                        Err(r) => {
                            values.push(0.0);
                            bids.push(None);
                            refusals[t].push(ColumnRefusal { robot: k, unmet: r.unmet });
                        }
                    }
                }
            }
            #[allow(clippy::expect_used)] // Evaluated bids are in (0, 1], refusals 0: always a matrix.
            let matrix = BidMatrix::new(tasks.len(), m, values).expect("bids are in [0, 1]");
            let mut a = optimal(&matrix, Some(&bids));
            for u in &mut a.unassigned {
                if let UnassignedReason::NoBids { refusals: r } = &mut u.reason {
                    *r = std::mem::take(&mut refusals[u.task]);
                }
            }
            a
        }
    };
    let holder: Vec<Option<usize>> = {
        let mut h = vec![None; order.len()];
        for a in &allocation.assignments {
            h[a.robot] = Some(a.task);
        }
        h
    };
    let assignments = allocation
        .assignments
        .iter()
        .map(|a| {
            let robot_index = order[a.robot];
            TeamAssignment {
                task_id: tasks[a.task].id.0,
                task: tasks[a.task].name.clone(),
                robot: team.robots[robot_index].id.clone(),
                robot_index,
                bid: a.bid,
                explanation: a.bid.explain(),
            }
        })
        .collect();
    let failures = allocation
        .unassigned
        .iter()
        .map(|u| explain_failure(&tasks[u.task], &u.reason, team, &order, &agent_profiles, &holder, tasks))
        .collect();
    TeamAllocation { allocator, assignments, failures, total: allocation.total }
}

fn explain_failure(
    task: &TaskSpec,
    reason: &UnassignedReason,
    team: &Team,
    order: &[usize],
    profiles: &[RobotProfile],
    holder: &[Option<usize>],
    tasks: &[TaskSpec],
) -> TeamFailure {
    let name = |k: usize| team.robots[order[k]].id.clone();
    let now = Instant::ZERO;
    let mut fixes = Vec::new();
    let mut refusals_named = Vec::new();
    let mut unmet_by_all = Vec::new();
    let reason_text = match reason {
        UnassignedReason::NoBids { refusals } => {
            // What each robot fails of the task itself (a busy robot is evaluated afresh).
            let mut all: Option<ConstraintSet> = None;
            let mut relax: std::collections::BTreeMap<&str, Vec<String>> = std::collections::BTreeMap::new();
            let mut qualified_but_busy = Vec::new();
            for &ColumnRefusal { robot: k, unmet: set } in refusals {
                let own = if set.contains(Constraint::Busy) {
                    match profiles[k].evaluate(task, now) {
                        Ok(_) => {
                            qualified_but_busy.push(k);
                            ConstraintSet::EMPTY
                        }
                        Err(r) => r.unmet,
                    }
                } else {
                    set
                };
                let task_own = ConstraintSet::from_bits(
                    own.iter()
                        .filter(|c| c.is_task_constraint())
                        .fold(0, |acc, c| acc | ConstraintSet::one(c).bits()),
                )
                .unwrap_or_default();
                all = Some(all.map_or(task_own, |a| a.intersection(task_own)));
                let mut names: Vec<String> = set.iter().map(|c| c.to_string()).collect();
                if set.contains(Constraint::Busy) && !own.is_empty() {
                    names.extend(own.iter().map(|c| c.to_string()));
                }
                refusals_named.push(RobotRefusal { robot: name(k), lacks: names });
                if task_own.len() == 1 && !set.contains(Constraint::Busy) {
                    if let Some(c) = task_own.iter().next() {
                        relax.entry(c.name()).or_default().push(name(k));
                    }
                }
            }
            // The likeliest fix first: a robot that qualifies but is taken.
            for k in qualified_but_busy.iter().take(FIX_NAMES) {
                let held = holder[*k].map(|t| format!("task {} ({})", tasks[t].id.0, tasks[t].name));
                fixes.push(format!(
                    "{} qualifies but holds {}: free it or add a robot like it",
                    name(*k),
                    held.unwrap_or_else(|| "another task".into())
                ));
            }
            if qualified_but_busy.len() > FIX_NAMES {
                fixes.push(format!(
                    "and {} more robots that qualify hold earlier tasks",
                    qualified_but_busy.len() - FIX_NAMES
                ));
            }
            for (constraint, robots) in &relax {
                fixes.push(format!("relax {constraint}: {} would qualify", names_list(robots)));
            }
            let all = all.unwrap_or_default();
            unmet_by_all = all.iter().map(|c| c.to_string()).collect();
            if qualified_but_busy.is_empty() {
                fixes.push(platform_to_add(task));
            }
            if refusals.is_empty() {
                "no robot bid above 0: the team has no robots".to_string()
            } else if let [_] = qualified_but_busy.as_slice() {
                "no robot bid above 0: the one robot that qualifies holds an earlier task".to_string()
            } else if !qualified_but_busy.is_empty() {
                format!(
                    "no robot bid above 0: the {} robots that qualify hold earlier tasks",
                    qualified_but_busy.len()
                )
            } else if all.is_empty() {
                "no robot bid above 0: each robot fails some constraint (see refusals)".to_string()
            } else {
                format!("no robot bid above 0: no robot meets {all}")
            }
        }
        UnassignedReason::Outnumbered { bidders } => {
            let names: Vec<String> = bidders.iter().map(|k| name(*k)).collect();
            fixes.push(format!("add a robot: {} bid but are needed for other tasks", names.join(", ")));
            fixes.push(platform_to_add(task));
            format!("the robots that bid ({}) are all needed to allocate the most tasks", names.join(", "))
        }
    };
    TeamFailure {
        task_id: task.id.0,
        task: task.name.clone(),
        reason: reason_text,
        unmet_by_all,
        refusals: refusals_named,
        fixes,
    }
}

/// How many robots a fix names before it counts the rest.
const FIX_NAMES: usize = 3;

/// "a, b, c and 4 more".
fn names_list(names: &[String]) -> String {
    let shown = names.iter().take(FIX_NAMES).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > FIX_NAMES { format!("{shown} and {} more", names.len() - FIX_NAMES) } else { shown }
}

/// "add a UUV with SONAR, stealthy" for a task's requirements.
fn platform_to_add(task: &TaskSpec) -> String {
    let r = &task.requirements;
    let vehicles: Vec<&str> = match r.environment {
        Some(e) => e.vehicles().into_iter().map(VehicleType::name).collect(),
        None => Environment::Surface
            .vehicles()
            .into_iter()
            .chain([VehicleType::Ugv])
            .map(VehicleType::name)
            .collect(),
    };
    let mut with: Vec<String> = r.sensors.iter().map(|s| s.name().to_string()).collect();
    if let Some([from, to]) = r.window {
        with.push(format!("available from {from} to {to} s"));
    }
    // "a UAV, USV or UUV", "a stealthy UUV"
    let what = match vehicles.as_slice() {
        [] => "robot".to_string(),
        [one] => one.to_string(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    };
    let what = if r.stealthy { format!("stealthy {what}") } else { what };
    if with.is_empty() {
        format!("add a {what} within range of the task")
    } else {
        format!("add a {what} with {} within range of the task", with.join(", "))
    }
}
