//! What a state remembers from the tick it is entered until it is left, grouped by who keeps
//! each part: the [`Track`] of the robot's movement (kept by the executor, read by triggers),
//! the state's [`OneAct`] (taken by the executor or the behaviour, read by triggers), and the
//! [`BehaviorMemory`] its behaviour keeps between ticks (some of it read by triggers).
//!
//! Every frame of the executor's state stack holds one [`StateMemory`], new on each entry. It
//! must not hold anything that outlives the state: what does (a survey left part-way, a task
//! run's progress) is the executor's.

use crate::geom::Vec2;
use std::collections::VecDeque;

/// What a state remembers since it was entered.
#[derive(Debug, Clone)]
pub struct StateMemory {
    /// How the robot has moved since entry; the executor advances it at the start of each tick,
    /// before any trigger is tried.
    pub track: Track,
    /// Whether the state's one act has been taken in this entry.
    pub act: OneAct,
    /// What the state's behaviour keeps from one tick to the next.
    pub behavior: BehaviorMemory,
}

impl StateMemory {
    /// The memory of a state entered at `now` (mission seconds) with the robot at `position`.
    pub fn new(now: f64, position: Vec2) -> StateMemory {
        StateMemory {
            track: Track::new(now, position),
            act: OneAct::default(),
            behavior: BehaviorMemory::default(),
        }
    }
}

/// How the robot has moved since its state was entered, for Wait, MovedDistance and NoProgress.
#[derive(Debug, Clone)]
pub struct Track {
    entered_at: f64,
    /// The path length since entry, the sum of the straight steps between ticks (map units).
    travelled: f64,
    last_position: Vec2,
    /// Positions at past ticks, oldest first: the entry position, then (only for a state with
    /// a NoProgress window) each tick's, dropping those no window looks back to.
    history: VecDeque<Sample>,
}

/// Where the robot was at one tick.
#[derive(Debug, Clone, Copy)]
struct Sample {
    /// When, mission seconds.
    at: f64,
    position: Vec2,
}

impl Track {
    fn new(now: f64, position: Vec2) -> Track {
        Track {
            entered_at: now,
            travelled: 0.0,
            last_position: position,
            history: VecDeque::from([Sample { at: now, position }]),
        }
    }

    /// When the state was entered (mission seconds).
    pub fn entered_at(&self) -> f64 {
        self.entered_at
    }

    /// The path length travelled since entry (map units).
    pub fn travelled(&self) -> f64 {
        self.travelled
    }

    /// Moves the track on to the robot's `position` at `now`. With a `window` (seconds, the
    /// longest a NoProgress transition of the state looks back), the position is remembered and
    /// positions older than the newest one at least `window` old are forgotten.
    pub fn advance(&mut self, now: f64, position: Vec2, window: Option<f64>) {
        self.travelled += self.last_position.dist(position);
        self.last_position = position;
        if let Some(window) = window {
            self.history.push_back(Sample { at: now, position });
            while self.history.len() > 1 && self.history[1].at <= now - window {
                self.history.pop_front();
            }
        }
    }

    /// Where the robot was at the latest remembered tick no later than `t` (mission seconds),
    /// if one is remembered.
    pub fn position_at_or_before(&self, t: f64) -> Option<Vec2> {
        self.history.iter().rev().find(|s| s.at <= t).map(|s| s.position)
    }
}

/// A state's one act (a message sent, an alert raised, an auction opened, an object picked
/// up): taken at most once per entry, and MessageSent and Alerted hold once it is.
#[derive(Debug, Clone, Default)]
pub struct OneAct {
    taken: bool,
}

impl OneAct {
    /// Marks the act taken; true if it had not been yet in this entry (the caller acts now).
    pub fn take(&mut self) -> bool {
        !std::mem::replace(&mut self.taken, true)
    }

    /// Whether the act has been taken since the state was entered.
    pub fn is_taken(&self) -> bool {
        self.taken
    }
}

/// What a behaviour keeps between ticks. Each part is `None` until the behaviour that uses it
/// first runs in this entry.
#[derive(Debug, Clone, Default)]
pub struct BehaviorMemory {
    /// The wander leg the robot is on (Wander, LookFor, and the behaviours with a
    /// `wander_gain`).
    pub wander: Option<WanderLeg>,
    /// A Survey's lanes or a FollowWaypoints path, with the next point to reach (the executor
    /// sets it on entry to resume a survey left part-way); SurveyComplete and PathComplete read
    /// it.
    pub route: Option<Route>,
    /// The world id of the object a TestObject state asked to test; TestPositive and
    /// TestNegative look for its result.
    pub tested: Option<String>,
    /// The compass heading (degrees) an AboutFace fixed on its first tick: the heading it was
    /// entered with, turned half round.
    pub about_face: Option<f64>,
}

/// One leg of a wander: a direction held until a time, then drawn again.
#[derive(Debug, Clone, Copy)]
pub struct WanderLeg {
    /// The unit vector of the leg's direction.
    pub direction: Vec2,
    /// When (mission seconds) the next leg is drawn: the draw's time plus `wander_persistence`.
    pub until: f64,
}

/// Points to visit in order, with the next one to reach.
#[derive(Debug, Clone)]
pub struct Route {
    points: Vec<Vec2>,
    /// The index in `points` of the next point to reach; `points.len()` when all are reached.
    next: usize,
}

impl Route {
    /// A route over `points`, none of them reached yet.
    pub fn new(points: Vec<Vec2>) -> Route {
        Route { points, next: 0 }
    }

    /// Counts as reached every next point within `reach` of `position` (map units), in order,
    /// and gives the point to head for next, or `None` once all are reached.
    pub fn next_beyond(&mut self, position: Vec2, reach: f64) -> Option<Vec2> {
        while self.next < self.points.len() && self.points[self.next].dist(position) <= reach {
            self.next += 1;
        }
        self.points.get(self.next).copied()
    }

    /// Whether every point has been reached.
    pub fn is_done(&self) -> bool {
        self.next >= self.points.len()
    }

    /// The route still to go from `position`: `position` itself, then the points not reached;
    /// empty once all are reached.
    pub fn rest_from(&self, position: Vec2) -> Vec<Vec2> {
        if self.is_done() {
            return Vec::new();
        }
        let mut rest = Vec::with_capacity(self.points.len() - self.next + 1);
        rest.push(position);
        rest.extend_from_slice(&self.points[self.next..]);
        rest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_track_forgets_positions_older_than_its_window_needs() {
        let mut track = Track::new(0.0, Vec2::ZERO);
        for k in 1..=10 {
            track.advance(f64::from(k), Vec2::new(f64::from(k), 0.0), Some(3.0));
        }
        assert_eq!(track.travelled(), 10.0);
        assert_eq!(track.position_at_or_before(7.0), Some(Vec2::new(7.0, 0.0)));
        assert_eq!(track.position_at_or_before(6.5), None, "older than the window: forgotten");
    }

    #[test]
    fn a_track_without_a_window_keeps_only_the_entry() {
        let mut track = Track::new(2.0, Vec2::new(1.0, 1.0));
        track.advance(3.0, Vec2::new(4.0, 5.0), None);
        assert_eq!(track.travelled(), 5.0);
        assert_eq!(track.position_at_or_before(3.0), Some(Vec2::new(1.0, 1.0)));
    }

    #[test]
    fn the_one_act_is_taken_once() {
        let mut act = OneAct::default();
        assert!(!act.is_taken());
        assert!(act.take());
        assert!(!act.take() && act.is_taken());
    }

    #[test]
    fn a_route_passes_points_within_reach_and_keeps_the_rest() {
        let mut route = Route::new(vec![Vec2::new(1.0, 0.0), Vec2::new(2.0, 0.0), Vec2::new(9.0, 0.0)]);
        assert_eq!(route.next_beyond(Vec2::ZERO, 2.5), Some(Vec2::new(9.0, 0.0)));
        assert_eq!(route.rest_from(Vec2::new(3.0, 0.0)), [Vec2::new(3.0, 0.0), Vec2::new(9.0, 0.0)]);
        assert_eq!(route.next_beyond(Vec2::new(8.0, 0.0), 1.0), None);
        assert!(route.is_done() && route.rest_from(Vec2::ZERO).is_empty());
    }
}
