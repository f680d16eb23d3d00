//! Bids: how fit a robot says it is for a task, `0 < b <= 1`, and why.
//!
//! A robot's [`RobotProfile`] is matched against a task's hard constraints first
//! (ENVIRONMENT against its vehicle type as MissionLab matches them, MISSION_STEALTHINESS,
//! required sensors, MISSION_OCCURANCE_TIME against its available time and its arrival, range
//! left on its fuel, the least speed, and for a moving target whether it can catch it). A
//! robot that fails any refuses and names every one it fails. Otherwise heuristics grade the
//! bid: the time to reach the task (distance over speed, or the time to intercept a moving
//! target) and the fuel left on arrival. Every [`Bid`] carries its [`Terms`], so it can
//! explain itself to an operator.

use crate::id::TaskId;
use crate::task::{Constraint, ConstraintSet, Refusal, SensorSet, TaskSpec};
use crate::time::Instant;
use armada_mission::{Point, Robot, VehicleType};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A bid: its value in (0, 1] and the terms it was made on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bid {
    /// How fit the bidder says it is, `0 < value <= 1`; the highest wins.
    pub value: f64,
    /// What the value was made of.
    pub terms: Terms,
}

/// What a bid's value was made of.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Terms {
    /// The value came from outside (a bid matrix): no terms to show.
    External,
    /// The value was computed from the robot's state and the task.
    Computed(BidTerms),
}

/// The terms of a computed bid: `value = time_weight x time_score + (1 - time_weight) x
/// fuel_on_arrival`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BidTerms {
    /// The distance the robot travels to the task (to the intercept point for a moving
    /// target), in map units.
    pub distance: f64,
    /// The time to reach the task (or to intercept), in seconds, at the robot's top speed.
    pub time: f64,
    /// Whether the task is a moving target (the time is a time to intercept).
    pub intercept: bool,
    /// The fuel left on arrival, as a fraction of a full tank: the fuel term, in [0, 1].
    pub fuel_on_arrival: f64,
    /// The time term, `1 / (1 + time / time_scale)`, in (0, 1].
    pub time_score: f64,
    /// The weight of the time term (the fuel term's is `1 - time_weight`).
    pub time_weight: f64,
}

impl BidTerms {
    /// The speed the time was reckoned at (distance over time), if the robot travels at all.
    pub fn speed(&self) -> Option<f64> {
        (self.time > 0.0).then(|| self.distance / self.time)
    }
}

impl Bid {
    /// A bid of that value from outside, if it is in (0, 1].
    pub fn external(value: f64) -> Option<Bid> {
        let b = Bid { value, terms: Terms::External };
        b.is_sound().then_some(b)
    }

    /// Whether the value is in (0, 1] and every term is a finite number.
    pub fn is_sound(&self) -> bool {
        let value_ok = self.value.is_finite() && self.value > 0.0 && self.value <= 1.0;
        let terms_ok = match &self.terms {
            Terms::External => true,
            Terms::Computed(t) => [t.distance, t.time, t.fuel_on_arrival, t.time_score, t.time_weight]
                .iter()
                .all(|x| x.is_finite()),
        };
        value_ok && terms_ok
    }

    /// The bid explained for an operator.
    pub fn explain(&self) -> String {
        match &self.terms {
            Terms::External => format!("bid {} (given)", round3(self.value)),
            Terms::Computed(t) => {
                let how = if t.intercept { "to intercept" } else { "to reach" };
                let at = t.speed().map(|v| format!(" at {}/s", round3(v))).unwrap_or_default();
                format!(
                    "bid {} = {} x time {} ({} s {how}: {} units{at}) + {} x fuel {} (of a full tank left on arrival)",
                    round3(self.value),
                    round3(t.time_weight),
                    round3(t.time_score),
                    round3(t.time),
                    round3(t.distance),
                    round3(1.0 - t.time_weight),
                    round3(t.fuel_on_arrival),
                )
            }
        }
    }
}

impl fmt::Display for Bid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.explain())
    }
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// How the heuristics weigh against each other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BidWeights {
    /// The weight of the time term, in [0, 1]; the fuel term gets the rest.
    pub time_weight: f64,
    /// The time, in seconds, at which the time term is one half.
    pub time_scale: f64,
}

impl Default for BidWeights {
    /// Time 0.7 (proximity and speed matter most), fuel 0.3; a minute to get there halves the
    /// time term.
    fn default() -> Self {
        BidWeights { time_weight: 0.7, time_scale: 60.0 }
    }
}

/// What a robot knows of itself when it bids: a snapshot the runtime updates as the robot
/// moves and burns fuel. Places are map coordinates, speeds map units per second.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    /// Matched against a task's ENVIRONMENT as MissionLab matches them.
    pub vehicle: VehicleType,
    /// Where it is now: the distance it would travel is reckoned from here.
    pub position: Point,
    /// Its top speed, in map units per second.
    pub speed: f64,
    /// How far it can still go on its fuel, in map units.
    pub range: f64,
    /// How far it goes on a full tank, in map units: the fuel term is the range left on
    /// arrival over this.
    pub full_range: f64,
    /// The sensors it carries, matched against a task's required ones.
    pub sensors: SensorSet,
    /// Whether it can work unseen.
    pub stealthy: bool,
    /// The mission time window `[from, to]` in seconds when it is available; none means always.
    pub available: Option<[f64; 2]>,
    /// How it grades bids.
    pub weights: BidWeights,
}

impl RobotProfile {
    /// A team robot's profile, with the default weights.
    pub fn of(robot: &Robot) -> RobotProfile {
        let efficiency = robot.fuel_efficiency.unwrap_or_else(|| robot.vehicle.default_fuel_efficiency());
        RobotProfile {
            vehicle: robot.vehicle,
            position: robot.position,
            speed: robot.speed(),
            range: robot.range(),
            full_range: efficiency * 1000.0,
            sensors: SensorSet::of(&robot.sensors),
            stealthy: robot.stealthy,
            available: robot.available,
            weights: BidWeights::default(),
        }
    }

    /// The hard constraints of `task` this robot fails, and where it fails none, the terms it
    /// would bid on. `now` is the mission clock (arrival is checked against the task's window).
    pub fn evaluate(&self, task: &TaskSpec, now: Instant) -> Result<Bid, Refusal> {
        let r = &task.requirements;
        let mut unmet = ConstraintSet::EMPTY;
        if let Some(env) = r.environment {
            if !env.admits(self.vehicle) {
                unmet.insert(Constraint::Environment);
            }
        }
        if r.stealthy && !self.stealthy {
            unmet.insert(Constraint::Stealth);
        }
        let missing = r.sensors.missing_from(self.sensors);
        if !missing.is_empty() {
            for s in missing.iter() {
                unmet.insert(Constraint::Sensor(s));
            }
        }
        let speed_ok = self.speed.is_finite() && self.speed > 0.0;
        if !speed_ok || r.min_speed.is_some_and(|m| self.speed < m) {
            unmet.insert(Constraint::Speed);
        }
        let (distance, time, intercept) = match (task.location, speed_ok) {
            (None, _) | (_, false) => (0.0, 0.0, false),
            (Some(at), true) => {
                let d = [at[0] - self.position[0], at[1] - self.position[1]];
                match task.velocity {
                    None => {
                        let dist = d[0].hypot(d[1]);
                        (dist, dist / self.speed, false)
                    }
                    Some(v) => match time_to_intercept(d, v, self.speed) {
                        Some(t) => (self.speed * t, t, true),
                        None => {
                            unmet.insert(Constraint::Intercept);
                            (0.0, 0.0, true)
                        }
                    },
                }
            }
        };
        let keep = r.min_range.unwrap_or(0.0);
        // Written so that a NaN range fails too.
        let fits = distance + keep <= self.range;
        if !fits {
            unmet.insert(Constraint::Range);
        }
        if let Some([from, to]) = r.window {
            if let Some([a, b]) = self.available {
                if a > from || b < to {
                    unmet.insert(Constraint::Availability);
                }
            }
            if now.as_secs_f64() + time > to {
                unmet.insert(Constraint::Arrival);
            }
        }
        if !unmet.is_empty() {
            return Err(Refusal { unmet });
        }
        let w = self.weights.time_weight.clamp(0.0, 1.0);
        let scale = if self.weights.time_scale > 0.0 { self.weights.time_scale } else { 1.0 };
        let time_score = 1.0 / (1.0 + time / scale);
        let fuel_on_arrival = if self.full_range > 0.0 {
            ((self.range - distance) / self.full_range).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let value = (w * time_score + (1.0 - w) * fuel_on_arrival).clamp(f64::MIN_POSITIVE, 1.0);
        Ok(Bid {
            value,
            terms: Terms::Computed(BidTerms {
                distance,
                time,
                intercept,
                fuel_on_arrival,
                time_score,
                time_weight: w,
            }),
        })
    }
}

/// The least `t >= 0` with `|d + v t| = s t`: when a robot at the origin moving at speed `s`
/// meets a target at `d` moving with velocity `v`. None if it never can.
pub fn time_to_intercept(d: Point, v: Point, s: f64) -> Option<f64> {
    let c = d[0] * d[0] + d[1] * d[1];
    if c == 0.0 {
        return Some(0.0);
    }
    let a = v[0] * v[0] + v[1] * v[1] - s * s;
    let b = 2.0 * (d[0] * v[0] + d[1] * v[1]);
    let t = if a.abs() < 1e-12 {
        if b < 0.0 { -c / b } else { return None }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        let (t1, t2) = ((-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a));
        let (lo, hi) = if t1 <= t2 { (t1, t2) } else { (t2, t1) };
        if lo >= 0.0 {
            lo
        } else if hi >= 0.0 {
            hi
        } else {
            return None;
        }
    };
    (t.is_finite() && t >= 0.0).then_some(t)
}

/// How a participant answers a CFP: a bid, or a refusal naming the constraints it fails.
///
/// The participant itself refuses tasks it is excluded from or has no room for; the bidder
/// sees only the rest.
pub trait Bidder {
    /// The answer to a CFP for `task` at `now`.
    fn bid(&mut self, task: &TaskSpec, now: Instant) -> Result<Bid, Refusal>;
}

impl Bidder for RobotProfile {
    fn bid(&mut self, task: &TaskSpec, now: Instant) -> Result<Bid, Refusal> {
        self.evaluate(task, now)
    }
}

/// A bidder whose bids are given: one robot's column of a bid matrix, indexed by task id
/// (0 = refuse).
#[derive(Debug, Clone, PartialEq)]
pub struct TableBidder {
    /// The bid for each task id.
    pub bids: Vec<f64>,
}

impl Bidder for TableBidder {
    fn bid(&mut self, task: &TaskSpec, _now: Instant) -> Result<Bid, Refusal> {
        let TaskId(id) = task.id;
        self.bids
            .get(id as usize)
            .and_then(|b| Bid::external(*b))
            .ok_or(Refusal::because(Constraint::Declined))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::{Environment, Requirements};
    use armada_mission::Sensor;

    fn uav() -> RobotProfile {
        RobotProfile::of(&Robot {
            sensors: vec![Sensor::EoIr],
            ..Robot::new("uav1", VehicleType::Uav, [0.0, 0.0])
        })
    }

    #[test]
    fn a_robot_that_fails_hard_constraints_refuses_and_names_each() {
        let task = TaskSpec::new(TaskId(1), "SearchUUVTask").at([100.0, 0.0]).requiring(Requirements {
            environment: Some(Environment::Underwater),
            stealthy: true,
            sensors: SensorSet::of(&[Sensor::Sonar, Sensor::EoIr]),
            ..Default::default()
        });
        let refusal = uav().evaluate(&task, Instant::ZERO).unwrap_err();
        let unmet: Vec<Constraint> = refusal.unmet.iter().collect();
        assert_eq!(
            unmet,
            vec![Constraint::Environment, Constraint::Stealth, Constraint::Sensor(Sensor::Sonar)]
        );
    }

    #[test]
    fn a_bid_is_in_the_unit_interval_and_explains_itself() {
        let task = TaskSpec::new(TaskId(1), "ObserveTask").at([1200.0, 0.0]);
        let bid = uav().evaluate(&task, Instant::ZERO).unwrap();
        assert!(bid.value > 0.0 && bid.value <= 1.0);
        let Terms::Computed(t) = bid.terms else { panic!("computed terms") };
        assert_eq!(t.distance, 1200.0);
        assert_eq!(t.speed(), Some(20.0));
        assert_eq!(t.time, 60.0, "1200 units at the UAV's 20/s");
        assert_eq!(t.time_score, 0.5);
        assert!((t.fuel_on_arrival - (144_000.0 - 1200.0) / 144_000.0).abs() < 1e-12);
        assert_eq!(
            bid.explain(),
            "bid 0.648 = 0.7 x time 0.5 (60 s to reach: 1200 units at 20/s) + 0.3 x fuel 0.992 (of a full tank left on arrival)"
        );
    }

    #[test]
    fn nearer_robots_bid_higher() {
        let task = TaskSpec::new(TaskId(1), "ObserveTask").at([0.0, 0.0]);
        let mut near = uav();
        near.position = [10.0, 0.0];
        let mut far = uav();
        far.position = [500.0, 0.0];
        assert!(
            near.evaluate(&task, Instant::ZERO).unwrap().value
                > far.evaluate(&task, Instant::ZERO).unwrap().value
        );
    }

    #[test]
    fn range_and_time_windows_are_hard_constraints() {
        let mut low = uav();
        low.range = 50.0;
        let task = TaskSpec::new(TaskId(1), "ObserveTask").at([100.0, 0.0]);
        assert_eq!(low.evaluate(&task, Instant::ZERO).unwrap_err(), Refusal::because(Constraint::Range));
        let timed = task.clone().requiring(Requirements { window: Some([0.0, 2.0]), ..Default::default() });
        assert_eq!(uav().evaluate(&timed, Instant::ZERO).unwrap_err(), Refusal::because(Constraint::Arrival));
        let mut busy_later = uav();
        busy_later.available = Some([10.0, 20.0]);
        let timed = task.requiring(Requirements { window: Some([0.0, 100.0]), ..Default::default() });
        assert_eq!(
            busy_later.evaluate(&timed, Instant::ZERO).unwrap_err(),
            Refusal::because(Constraint::Availability)
        );
    }

    #[test]
    fn a_moving_target_is_bid_on_by_time_to_intercept() {
        // Target 100 units east, fleeing east at 10/s; the UAV does 20/s: it closes at 10/s.
        let mut task = TaskSpec::new(TaskId(1), "InterceptTask").at([100.0, 0.0]);
        task.velocity = Some([10.0, 0.0]);
        let bid = uav().evaluate(&task, Instant::ZERO).unwrap();
        let Terms::Computed(t) = bid.terms else { panic!() };
        assert!(t.intercept);
        assert!((t.time - 10.0).abs() < 1e-9);
        assert!((t.distance - 200.0).abs() < 1e-9);
        // A target faster than the robot and fleeing cannot be caught.
        task.velocity = Some([30.0, 0.0]);
        assert_eq!(
            uav().evaluate(&task, Instant::ZERO).unwrap_err(),
            Refusal::because(Constraint::Intercept)
        );
    }

    #[test]
    fn intercept_time_solves_the_pursuit_equation() {
        assert_eq!(time_to_intercept([0.0, 0.0], [5.0, 0.0], 1.0), Some(0.0));
        // Target approaching head-on at 10/s, robot at 10/s: they meet halfway after 5 s.
        let t = time_to_intercept([100.0, 0.0], [-10.0, 0.0], 10.0).unwrap();
        assert!((t - 5.0).abs() < 1e-9);
        assert_eq!(time_to_intercept([100.0, 0.0], [10.0, 0.0], 10.0), None);
    }

    #[test]
    fn a_table_bidder_refuses_its_zeros() {
        let mut t = TableBidder { bids: vec![0.5, 0.0] };
        assert_eq!(t.bid(&TaskSpec::new(TaskId(0), "x"), Instant::ZERO).unwrap().value, 0.5);
        assert_eq!(
            t.bid(&TaskSpec::new(TaskId(1), "x"), Instant::ZERO),
            Err(Refusal::because(Constraint::Declined))
        );
        assert!(t.bid(&TaskSpec::new(TaskId(7), "x"), Instant::ZERO).is_err());
    }
}
