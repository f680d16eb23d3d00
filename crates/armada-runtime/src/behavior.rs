//! Behaviours as motor schemas (Arkin, *Behavior-Based Robotics*): each active schema yields a
//! vector weighted by its gain; the vectors are summed, the sum is capped at length 1 and
//! scaled by the robot's top speed. Aggressiveness shifts weight from avoidance to the goal
//! and shrinks stand-off distances.

use crate::executor::Local;
use crate::geom::{Vec2, intercept_time};
use crate::params::{P, Resolved};
use crate::world::{Action, Perception};
use rand_chacha::ChaCha8Rng;
use rand_core::RngCore;

/// The mission's global settings that shape behaviours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Globals {
    /// The team's speed cap (MaxVelocity), if the mission sets one.
    pub max_velocity: Option<f64>,
    /// Aggressiveness, 0.1 (cautious) to 1 (bold); 0.5 is neutral.
    pub aggressiveness: f64,
}

impl Default for Globals {
    fn default() -> Self {
        Globals { max_velocity: None, aggressiveness: 0.5 }
    }
}

impl Globals {
    /// The factor on goal-seeking gains: 1 at neutral aggressiveness, up to 1.5.
    pub fn goal_factor(&self) -> f64 {
        0.5 + self.aggressiveness
    }

    /// The factor on avoidance gains and stand-off distances: 1 at neutral, down to 0.5.
    pub fn caution_factor(&self) -> f64 {
        1.5 - self.aggressiveness
    }
}

/// What one behaviour tick needs.
pub struct Ctx<'a> {
    /// The current time.
    pub now: f64,
    /// What the robot perceives.
    pub p: &'a Perception,
    /// The state's parameters.
    pub args: &'a Resolved,
    /// The globals.
    pub globals: Globals,
    /// The robot's random source (wander).
    pub rng: &'a mut ChaCha8Rng,
    /// The state's memory since it was entered.
    pub local: &'a mut Local,
}

/// The behaviours the runtime runs, resolved from their names once, when an FSA is compiled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BehaviorKind {
    /// GoTo.
    GoTo,
    /// MoveForward.
    MoveForward,
    /// MoveAhead.
    MoveAhead,
    /// MoveToward.
    MoveToward,
    /// MoveAway.
    MoveAway,
    /// Follow.
    Follow,
    /// StayWith.
    StayWith,
    /// Intercept.
    Intercept,
    /// Wander.
    Wander,
    /// LookFor.
    LookFor,
    /// Survey.
    Survey,
    /// Loiter.
    Loiter,
    /// PickUp.
    PickUp,
    /// DropObject.
    DropObject,
    /// PutInEOD.
    PutInEOD,
    /// Neutralize.
    Neutralize,
    /// TerminateObject.
    TerminateObject,
    /// TestObject.
    TestObject,
    /// Alert.
    Alert,
    /// Notify.
    Notify,
    /// Terminate.
    Terminate,
    /// TerminateMission.
    TerminateMission,
    /// AboutFace.
    AboutFace,
    /// FollowWaypoints.
    FollowWaypoints,
    /// Stop, Telop, Localize: the robot holds still.
    Still,
    /// NotifyRobots and NotifyRobots_ObjectLocation: a broadcast, sent by the executor.
    Broadcast,
    /// An assemblage that runs a sub-FSA (CNP_ExecuteWonTask, StartSubMission, Run_*Task).
    Assemblage,
    /// A Contract Net behaviour, carried out by the robot's CNP role (the robot holds still).
    Cnp(CnpBehavior),
}

/// The Contract Net behaviours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CnpBehavior {
    /// CNP_BidOnTask: the bid goes out as the call for proposals comes in; the robot waits.
    BidOnTask,
    /// CNP_InjectTask.
    InjectTask,
    /// CNP_NotifyWonTaskStarted: progress reports go out on their own; it marks the start.
    NotifyWonTaskStarted,
    /// CNP_NotifyTaskCompleted.
    NotifyTaskCompleted,
    /// CNP_NotifyTaskReneged.
    NotifyTaskReneged,
    /// CNP_SaveDynConstraints_Track.
    SaveDynConstraintsTrack,
    /// CNP_SaveTargetLocation.
    SaveTargetLocation,
}

impl BehaviorKind {
    /// Whether the behaviour's work is one act on entering its state (a message sent, an
    /// alert raised, an auction opened): such a state is never passed through within a tick.
    pub fn acts_once(self) -> bool {
        matches!(
            self,
            BehaviorKind::Broadcast | BehaviorKind::Alert | BehaviorKind::Notify | BehaviorKind::Cnp(_)
        )
    }

    /// The kind of a catalogue behaviour, if the runtime runs it.
    pub fn of(name: &str) -> Option<BehaviorKind> {
        use BehaviorKind as B;
        Some(match name {
            "GoTo" => B::GoTo,
            "MoveForward" => B::MoveForward,
            "MoveAhead" => B::MoveAhead,
            "MoveToward" => B::MoveToward,
            "MoveAway" => B::MoveAway,
            "Follow" => B::Follow,
            "StayWith" => B::StayWith,
            "Intercept" => B::Intercept,
            "Wander" => B::Wander,
            "LookFor" => B::LookFor,
            "Survey" => B::Survey,
            "Loiter" => B::Loiter,
            "PickUp" => B::PickUp,
            "DropObject" => B::DropObject,
            "PutInEOD" => B::PutInEOD,
            "Neutralize" => B::Neutralize,
            "TerminateObject" => B::TerminateObject,
            "TestObject" => B::TestObject,
            "Alert" => B::Alert,
            "Notify" => B::Notify,
            "Terminate" => B::Terminate,
            "TerminateMission" => B::TerminateMission,
            "AboutFace" => B::AboutFace,
            "FollowWaypoints" => B::FollowWaypoints,
            "Stop" | "Telop" | "Localize" => B::Still,
            "NotifyRobots" | "NotifyRobots_ObjectLocation" => B::Broadcast,
            "CNP_ExecuteWonTask" | "StartSubMission" | "Run_EODTask" | "Run_InspectTask"
            | "Run_InterceptTask" | "Run_ObserveTask" | "Run_TrackTask" => B::Assemblage,
            "CNP_BidOnTask" => B::Cnp(CnpBehavior::BidOnTask),
            "CNP_InjectTask" => B::Cnp(CnpBehavior::InjectTask),
            "CNP_NotifyWonTaskStarted" => B::Cnp(CnpBehavior::NotifyWonTaskStarted),
            "CNP_NotifyTaskCompleted" => B::Cnp(CnpBehavior::NotifyTaskCompleted),
            "CNP_NotifyTaskReneged" => B::Cnp(CnpBehavior::NotifyTaskReneged),
            "CNP_SaveDynConstraints_Track" => B::Cnp(CnpBehavior::SaveDynConstraintsTrack),
            "CNP_SaveTargetLocation" => B::Cnp(CnpBehavior::SaveTargetLocation),
            _ => return None,
        })
    }
}

/// A uniform draw in [0, 1).
pub fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

impl Ctx<'_> {
    fn speed(&self) -> f64 {
        let s = self.p.max_speed;
        match self.globals.max_velocity {
            Some(cap) => s.min(cap),
            None => s,
        }
    }

    /// Toward `target` with `gain`, slowing so as not to overshoot within a tick.
    fn move_to(&self, target: Vec2, gain: f64) -> Vec2 {
        let d = target - self.p.position;
        let dist = d.len();
        let step = (self.speed() * self.p.dt).max(1e-9);
        d.unit() * (gain * self.globals.goal_factor() * (dist / step).min(1.0))
    }

    /// Away from every obstacle within `sphere`, strongest inside `margin`.
    fn avoid_obstacles(&self) -> Vec2 {
        let gain = self.args.num(P::AvoidObstacleGain) * self.globals.caution_factor();
        let sphere = self.args.num(P::AvoidObstacleSphere);
        let margin = self.args.num(P::AvoidObstacleSafetyMargin).min(sphere);
        let mut v = Vec2::ZERO;
        for (c, r) in &self.p.obstacles {
            let away = self.p.position - *c;
            let d = away.len() - r;
            v += away.unit() * repulsion(d, sphere, margin, gain);
        }
        v
    }

    fn wander(&mut self) -> Vec2 {
        let gain = self.args.num(P::WanderGain);
        if gain == 0.0 {
            return Vec2::ZERO;
        }
        let persistence = self.args.num(P::WanderPersistence).max(self.p.dt);
        if self.now >= self.local.wander_until || self.local.wander_dir == Vec2::ZERO {
            let angle = uniform(self.rng) * 360.0;
            self.local.wander_dir = Vec2::from_heading(angle);
            self.local.wander_until = self.now + persistence;
        }
        self.local.wander_dir * gain
    }

    fn velocity(&self, sum: Vec2) -> Vec2 {
        sum.clamp_len(1.0) * self.speed()
    }

    fn nearest(&self) -> Option<crate::world::Seen> {
        self.p.nearest(&self.args.objects).cloned()
    }
}

/// The repulsion of an obstacle at surface distance `d`: none beyond `sphere`, rising linearly
/// to `gain` at `margin`, and overwhelming inside it.
pub fn repulsion(d: f64, sphere: f64, margin: f64, gain: f64) -> f64 {
    if d > sphere {
        0.0
    } else if d > margin && sphere > margin {
        gain * (sphere - d) / (sphere - margin)
    } else {
        gain * 10.0
    }
}

/// The lanes of a lawnmower survey over the bounding box of `area`, `spacing` apart, starting
/// at the corner nearest `from`.
pub fn survey_waypoints(area: &[Vec2], spacing: f64, from: Vec2) -> Vec<Vec2> {
    if area.is_empty() {
        return Vec::new();
    }
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in area {
        x0 = x0.min(p.x);
        x1 = x1.max(p.x);
        y0 = y0.min(p.y);
        y1 = y1.max(p.y);
    }
    // As many lanes as cover the width at the spacing, evenly spread, each half a spacing
    // (or less) from its neighbours' swaths.
    let width = x1 - x0;
    let lanes = ((width / spacing.max(1.0)).ceil() as usize).clamp(1, 10_000);
    let mut xs: Vec<f64> = (0..lanes).map(|i| x0 + (i as f64 + 0.5) * width / lanes as f64).collect();
    if (from.x - x0).abs() > (from.x - x1).abs() {
        xs.reverse();
    }
    let mut up = (from.y - y0).abs() <= (from.y - y1).abs();
    let mut out = Vec::with_capacity(xs.len() * 2);
    for x in xs {
        let (a, b) = if up { (y0, y1) } else { (y1, y0) };
        out.push(Vec2::new(x, a));
        out.push(Vec2::new(x, b));
        up = !up;
    }
    out
}

/// Runs the behaviour `name` for one tick: the velocity to move at and the actions to take.
pub fn run(kind: BehaviorKind, cx: &mut Ctx<'_>) -> (Vec2, Vec<Action>) {
    let mut actions = Vec::new();
    let once = |cx: &mut Ctx<'_>, actions: &mut Vec<Action>, a: Action| {
        if !cx.local.acted {
            cx.local.acted = true;
            cx.local.acted_at = cx.now;
            actions.push(a);
        }
    };
    use BehaviorKind as B;
    let v = match kind {
        B::GoTo => {
            let goal = cx.args.point.unwrap_or(cx.p.position);
            let tol = cx.args.num(P::GoalTolerance);
            let to_goal = if goal.dist(cx.p.position) <= tol * 0.5 {
                Vec2::ZERO
            } else {
                cx.move_to(goal, cx.args.num(P::MoveToLocationGain))
            };
            let sum = to_goal + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        B::MoveForward | B::MoveAhead => {
            let heading = if kind == B::MoveAhead { cx.args.num(P::Heading) } else { cx.p.heading };
            let ahead =
                Vec2::from_heading(heading) * (cx.args.num(P::MoveForwardGain) * cx.globals.goal_factor());
            let sum = ahead + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        B::MoveToward => {
            let toward = match cx.nearest() {
                Some(o) => cx.move_to(o.position, cx.args.num(P::MoveToObjectGain)),
                None => Vec2::ZERO,
            };
            let sum = toward + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        B::MoveAway => {
            let sphere = cx.args.num(P::AvoidObjectsSphere) * cx.globals.caution_factor();
            let margin = cx.args.num(P::AvoidObjectsSafetyMargin).min(sphere);
            let gain = cx.args.num(P::MoveAwayObjectGain);
            let classes = &cx.args.objects;
            let mut away = Vec2::ZERO;
            for o in classes.select(&cx.p.objects) {
                let d = cx.p.position - o.position;
                away += d.unit() * repulsion(d.len(), sphere, margin, gain);
            }
            let sum = away + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        B::Follow | B::StayWith => {
            let stand_off = cx.args.num(P::StandOff) * cx.globals.caution_factor();
            let follow = match cx.nearest() {
                Some(o) => {
                    let d = o.position - cx.p.position;
                    let gap = d.len() - stand_off;
                    // Hold the gap: close it when too far, open it when too near, and keep
                    // the object's pace.
                    let pace = o.velocity * (1.0 / cx.speed().max(1e-9));
                    let step = (cx.speed() * cx.p.dt).max(1e-9);
                    d.unit() * (cx.args.num(P::FollowGain) * (gap / step).clamp(-1.0, 1.0)) + pace
                }
                None => Vec2::ZERO,
            };
            let sum = follow + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        B::Intercept => {
            let chase = match cx.nearest() {
                Some(o) => {
                    let aim = match intercept_time(cx.p.position, cx.speed(), o.position, o.velocity) {
                        Some(t) => o.position + o.velocity * t,
                        None => o.position,
                    };
                    cx.move_to(aim, cx.args.num(P::InterceptGain))
                }
                None => Vec2::ZERO,
            };
            let sum = chase + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        B::Wander | B::LookFor => {
            let sum = cx.wander() + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        B::Survey => {
            if cx.local.waypoints.is_none() {
                let area = cx.args.area.clone();
                cx.local.waypoints =
                    Some(survey_waypoints(&area, cx.args.num(P::LaneSpacing), cx.p.position));
                cx.local.next_waypoint = 0;
            }
            let wps = cx.local.waypoints.clone().unwrap_or_default();
            let reach = (cx.speed() * cx.p.dt).max(1.0);
            while cx.local.next_waypoint < wps.len()
                && wps[cx.local.next_waypoint].dist(cx.p.position) <= reach
            {
                cx.local.next_waypoint += 1;
            }
            match wps.get(cx.local.next_waypoint) {
                Some(wp) => {
                    let sum = cx.move_to(*wp, cx.args.num(P::SurveyGain)) + cx.avoid_obstacles();
                    cx.velocity(sum)
                }
                None => Vec2::ZERO,
            }
        }
        B::FollowWaypoints => {
            if cx.local.waypoints.is_none() {
                cx.local.waypoints = Some(cx.args.area.clone());
                cx.local.next_waypoint = 0;
            }
            let tol = cx.args.num(P::GoalTolerance).max(cx.speed() * cx.p.dt * 0.5);
            let n = cx.local.waypoints.as_ref().map_or(0, Vec::len);
            while cx.local.next_waypoint < n
                && cx
                    .local
                    .waypoints
                    .as_ref()
                    .is_some_and(|w| w[cx.local.next_waypoint].dist(cx.p.position) <= tol)
            {
                cx.local.next_waypoint += 1;
            }
            match cx.local.waypoints.as_ref().and_then(|w| w.get(cx.local.next_waypoint)).copied() {
                Some(wp) => {
                    let sum = cx.move_to(wp, cx.args.num(P::MoveToLocationGain))
                        + cx.avoid_obstacles()
                        + cx.wander();
                    cx.velocity(sum)
                }
                None => Vec2::ZERO,
            }
        }
        B::Loiter => {
            let center = cx.args.point.unwrap_or(cx.p.position);
            let radius = cx.args.num(P::Radius);
            let out = cx.p.position - center;
            let r = out.len();
            let radial = -out.unit() * ((r - radius) / radius.max(1.0)).clamp(-1.0, 1.0);
            let tangent = if r < 1e-9 { Vec2::new(1.0, 0.0) } else { out.unit().perp() };
            let gain = cx.args.num(P::MoveToLocationGain) * cx.globals.goal_factor();
            let sum = (tangent + radial * 2.0).unit() * gain + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        B::PickUp => {
            if let Some(o) = cx.nearest() {
                once(cx, &mut actions, Action::PickUp { object: o.id.to_string() });
            }
            Vec2::ZERO
        }
        B::DropObject => {
            once(cx, &mut actions, Action::Drop);
            Vec2::ZERO
        }
        B::PutInEOD => {
            once(cx, &mut actions, Action::PutInEod);
            Vec2::ZERO
        }
        B::Neutralize => {
            if let Some(o) = cx.nearest() {
                let duration = cx.args.num(P::Duration);
                once(cx, &mut actions, Action::Neutralize { object: o.id.to_string(), duration });
            }
            Vec2::ZERO
        }
        B::TerminateObject => {
            if let Some(o) = cx.nearest() {
                once(cx, &mut actions, Action::Neutralize { object: o.id.to_string(), duration: 0.0 });
            }
            Vec2::ZERO
        }
        B::TestObject => {
            if let Some(o) = cx.nearest() {
                cx.local.tested = Some(o.id.to_string());
                let test = cx.args.text("test").to_string();
                once(cx, &mut actions, Action::Test { object: o.id.to_string(), test });
            }
            Vec2::ZERO
        }
        B::Alert => {
            let a = Action::Alert {
                subject: cx.args.text("alert_subject").to_string(),
                message: cx.args.text("alert_message").to_string(),
            };
            once(cx, &mut actions, a);
            Vec2::ZERO
        }
        B::Notify => {
            once(
                cx,
                &mut actions,
                Action::NotifyOperator { message: cx.args.text("notify_message").to_string() },
            );
            Vec2::ZERO
        }
        B::Terminate => {
            once(cx, &mut actions, Action::TerminateRobot);
            Vec2::ZERO
        }
        B::TerminateMission => {
            once(cx, &mut actions, Action::TerminateMission);
            Vec2::ZERO
        }
        B::AboutFace => {
            if cx.local.about_face.is_none() {
                cx.local.about_face = Some((cx.p.heading + 180.0) % 360.0);
            }
            let h = cx.local.about_face.unwrap_or(cx.p.heading);
            Vec2::from_heading(h) * cx.speed() * 0.25
        }
        // Stop, Telop (the operator drives; nothing moves the robot by itself), Localize, the
        // broadcast behaviours (their messages go out through the radio, see the executor), and
        // the assemblages (their sub-FSA's innermost state runs instead).
        B::Still | B::Broadcast | B::Assemblage | B::Cnp(_) => Vec2::ZERO,
    };
    (v, actions)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repulsion_rises_toward_the_margin() {
        assert_eq!(repulsion(11.0, 10.0, 2.0, 1.0), 0.0);
        assert!((repulsion(6.0, 10.0, 2.0, 1.0) - 0.5).abs() < 1e-12);
        assert_eq!(repulsion(1.0, 10.0, 2.0, 1.0), 10.0);
    }

    #[test]
    fn a_survey_sweeps_lanes_from_the_nearest_corner() {
        let area = [Vec2::new(0.0, 0.0), Vec2::new(100.0, 0.0), Vec2::new(100.0, 50.0), Vec2::new(0.0, 50.0)];
        let wps = survey_waypoints(&area, 40.0, Vec2::new(110.0, 60.0));
        let xs: Vec<String> = wps.iter().map(|w| format!("{:.1}", w.x)).collect();
        assert_eq!(xs, ["83.3", "83.3", "50.0", "50.0", "16.7", "16.7"]);
        let ys: Vec<f64> = wps.iter().map(|w| w.y).collect();
        assert_eq!(ys, [50.0, 0.0, 0.0, 50.0, 50.0, 0.0], "starts at the top, nearest the robot");
    }
}
