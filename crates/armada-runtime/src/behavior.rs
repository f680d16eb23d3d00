//! Behaviours as motor schemas (Arkin, *Behavior-Based Robotics*): each active schema yields a
//! vector weighted by its gain; the vectors are summed, the sum is capped at length 1 and
//! scaled by the robot's top speed. Aggressiveness shifts weight from avoidance to the goal
//! and shrinks stand-off distances.

use crate::geom::{Vec2, intercept_time};
use crate::memory::{Route, StateMemory, WanderLeg};
use crate::params::{P, Resolved};
use crate::world::{Action, Command, Perception, Seen};
use armada_mission::catalogue::Primitive;
use armada_mission::fsa::Mission;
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
    /// The globals a mission sets (MaxVelocity, Aggressiveness), the neutral ones where it
    /// sets none.
    pub fn of(mission: &Mission) -> Globals {
        let global = |name: &str| mission.globals.get(name).and_then(|v| v.as_f64());
        Globals {
            max_velocity: global("MaxVelocity"),
            aggressiveness: global("Aggressiveness").unwrap_or(Globals::default().aggressiveness),
        }
    }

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
    /// The tick's time, mission seconds.
    pub now: f64,
    /// What the robot perceives this tick (taken before any transition fired).
    pub p: &'a Perception,
    /// The running state's parameters, resolved when its FSA was compiled (and moved to a won
    /// task's place for a task FSA).
    pub args: &'a Resolved,
    /// The mission's MaxVelocity and Aggressiveness.
    pub globals: Globals,
    /// The executor's generator: only a wander draws from it, one draw a leg, so the draws
    /// are in tick order.
    pub rng: &'a mut ChaCha8Rng,
    /// The running state's memory since it was entered.
    pub memory: &'a mut StateMemory,
}

/// The behaviours the runtime runs, resolved from their names once, when an FSA is compiled.
/// Every moving behaviour but Follow, StayWith, Survey, Loiter and AboutFace adds a wander
/// weighted by `wander_gain`, and every one but AboutFace avoids obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BehaviorKind {
    /// GoTo: to `Goal_Location`, stopping within half `Goal_Tolerance` of it.
    GoTo,
    /// MoveForward: along the heading the robot has this tick.
    MoveForward,
    /// MoveAhead: along the compass `heading` (degrees) the state sets.
    MoveAhead,
    /// MoveToward: to the nearest object of the state's classes.
    MoveToward,
    /// MoveAway: away from every object of the state's classes within `avoid_objects_sphere`.
    MoveAway,
    /// Follow: behind the nearest object of the state's classes, `stand_off` away, at its pace.
    Follow,
    /// StayWith: as Follow, with the escort's close default stand-off (5 map units).
    StayWith,
    /// Intercept: to where the nearest object of the state's classes will be met at top speed.
    Intercept,
    /// Wander: a direction drawn at random, held for `wander_persistence` seconds.
    Wander,
    /// LookFor: wanders; its Detect transition ends the search.
    LookFor,
    /// Survey: lawnmower lanes `lane_spacing` apart over the bounding box of `Area`.
    Survey,
    /// Loiter: circles `Center` at `radius`, counter-clockwise.
    Loiter,
    /// PickUp: asks once to pick up the nearest object of the state's classes.
    PickUp,
    /// DropObject: asks once to release what the robot holds.
    DropObject,
    /// PutInEOD: asks once to put the held explosive in the disposal container.
    PutInEOD,
    /// Neutralize: asks once to neutralise the nearest object of the state's classes, taking
    /// `duration` seconds.
    Neutralize,
    /// TerminateObject: asks once to neutralise the nearest object of its class at once.
    TerminateObject,
    /// TestObject: asks once for `test` on the nearest object of the state's classes.
    TestObject,
    /// Alert: raises `alert_subject` and `alert_message` to the operator, once.
    Alert,
    /// Notify: sends `notify_message` to the operator's console, once.
    Notify,
    /// Terminate: ends this robot's mission; in a won task's FSA, only the task's run.
    Terminate,
    /// TerminateMission: ends the whole team's mission; in a won task's FSA, only the task's
    /// run.
    TerminateMission,
    /// AboutFace: turns to the opposite of the heading it was entered with, at a quarter of top
    /// speed.
    AboutFace,
    /// FollowWaypoints: to each point of `Waypoints` in turn, within `Goal_Tolerance`.
    FollowWaypoints,
    /// Stop, Telop, Localize: the robot holds still.
    Still,
    /// NotifyRobots and NotifyRobots_ObjectLocation: a broadcast, sent by the executor.
    Broadcast,
    /// A behaviour the catalogue marks `assemblage` (CNP_ExecuteWonTask, StartSubMission, the
    /// `Run_NAME` task runs): the robot runs its sub-FSA, the state itself holds still.
    Assemblage,
    /// A Contract Net behaviour, carried out by the robot's CNP role (the robot holds still).
    Cnp(CnpBehavior),
}

/// The Contract Net behaviours, each carried out once on entering its state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CnpBehavior {
    /// CNP_BidOnTask: the bid goes out as the call for proposals comes in; the robot waits.
    BidOnTask,
    /// CNP_InjectTask: the leader opens an auction (or, for a hybrid plan's pre-mission task,
    /// starts it awarded to `awarded_to`).
    InjectTask,
    /// CNP_NotifyWonTaskStarted: progress reports go out on their own; it marks the start.
    NotifyWonTaskStarted,
    /// CNP_NotifyTaskCompleted: the contractor tells its leader the won task is done.
    NotifyTaskCompleted,
    /// CNP_NotifyTaskReneged: the contractor gives the won task up, saying what a successor
    /// needs.
    NotifyTaskReneged,
    /// CNP_SaveDynConstraints_Track: the contractor notes the tracked target's place and
    /// motion, for its renege.
    SaveDynConstraintsTrack,
    /// CNP_SaveTargetLocation: the leader notes the nearest target's place and motion, for the
    /// next task it injects.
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
    pub fn of(behavior: &Primitive) -> Option<BehaviorKind> {
        use BehaviorKind as B;
        if behavior.assemblage {
            return Some(B::Assemblage);
        }
        Some(match behavior.name.as_str() {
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
        if self.memory.behavior.wander.is_none_or(|leg| self.now >= leg.until) {
            let angle = uniform(self.rng) * 360.0;
            let leg = WanderLeg { direction: Vec2::from_heading(angle), until: self.now + persistence };
            self.memory.behavior.wander = Some(leg);
        }
        self.memory.behavior.wander.map_or(Vec2::ZERO, |leg| leg.direction * gain)
    }

    /// The next point of the state's route, first planned by `plan` from the parameters and
    /// the robot's position; points within `reach` of the robot count as reached.
    fn next_on_route(&mut self, reach: f64, plan: impl FnOnce(&Resolved, Vec2) -> Vec<Vec2>) -> Option<Vec2> {
        let position = self.p.position;
        let args = self.args;
        let route = self.memory.behavior.route.get_or_insert_with(|| Route::new(plan(args, position)));
        route.next_beyond(position, reach)
    }

    fn velocity(&self, sum: Vec2) -> Vec2 {
        sum.clamp_len(1.0) * self.speed()
    }

    fn nearest(&self) -> Option<Seen> {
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

/// Runs the behaviour `kind` for one tick: the velocity to move at (within the top speed,
/// unless the perception holds non-finite numbers) and the actions to take.
pub fn run(kind: BehaviorKind, cx: &mut Ctx<'_>) -> Command {
    use BehaviorKind as B;
    let velocity = match kind {
        B::GoTo => go_to(cx),
        B::MoveForward => {
            let heading = cx.p.heading;
            move_ahead(cx, heading)
        }
        B::MoveAhead => {
            let heading = cx.args.num(P::Heading);
            move_ahead(cx, heading)
        }
        B::MoveToward => move_toward(cx),
        B::MoveAway => move_away(cx),
        B::Follow | B::StayWith => follow(cx),
        B::Intercept => intercept(cx),
        B::Wander | B::LookFor => {
            let sum = cx.wander() + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        B::Survey => survey(cx),
        B::FollowWaypoints => follow_waypoints(cx),
        B::Loiter => loiter(cx),
        B::AboutFace => about_face(cx),
        B::PickUp => {
            let pick = cx.nearest().map(|o| Action::PickUp { object: o.id.to_string() });
            return act_once(cx, pick);
        }
        B::DropObject => return act_once(cx, Some(Action::Drop)),
        B::PutInEOD => return act_once(cx, Some(Action::PutInEod)),
        B::Neutralize => {
            let duration = cx.args.num(P::Duration);
            let neutralize = cx.nearest().map(|o| Action::Neutralize { object: o.id.to_string(), duration });
            return act_once(cx, neutralize);
        }
        B::TerminateObject => {
            let destroy =
                cx.nearest().map(|o| Action::Neutralize { object: o.id.to_string(), duration: 0.0 });
            return act_once(cx, destroy);
        }
        B::TestObject => {
            let test = test_object(cx);
            return act_once(cx, test);
        }
        B::Alert => {
            let alert = Action::Alert {
                subject: cx.args.text("alert_subject").to_string(),
                message: cx.args.text("alert_message").to_string(),
            };
            return act_once(cx, Some(alert));
        }
        B::Notify => {
            let notify = Action::NotifyOperator { message: cx.args.text("notify_message").to_string() };
            return act_once(cx, Some(notify));
        }
        B::Terminate => return act_once(cx, Some(Action::TerminateRobot)),
        B::TerminateMission => return act_once(cx, Some(Action::TerminateMission)),
        // Stop, Telop (the operator drives; nothing moves the robot by itself), Localize, the
        // broadcast behaviours (their messages go out through the radio, see the executor), and
        // the assemblages (their sub-FSA's innermost state runs instead).
        B::Still | B::Broadcast | B::Assemblage | B::Cnp(_) => Vec2::ZERO,
    };
    Command { velocity, actions: Vec::new() }
}

/// The command of a behaviour whose work is one action: the action, the first tick it is ready
/// in this entry of the state (never again until the state is entered anew), the robot holding
/// still.
fn act_once(cx: &mut Ctx<'_>, action: Option<Action>) -> Command {
    let actions = match action {
        Some(a) if cx.memory.act.take() => vec![a],
        _ => Vec::new(),
    };
    Command { velocity: Vec2::ZERO, actions }
}

/// GoTo: to `Goal_Location` (the robot's own place when it has none), still within half the
/// goal tolerance.
fn go_to(cx: &mut Ctx<'_>) -> Vec2 {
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

/// MoveForward and MoveAhead: along a compass `heading` (degrees).
fn move_ahead(cx: &mut Ctx<'_>, heading: f64) -> Vec2 {
    let ahead = Vec2::from_heading(heading) * (cx.args.num(P::MoveForwardGain) * cx.globals.goal_factor());
    let sum = ahead + cx.avoid_obstacles() + cx.wander();
    cx.velocity(sum)
}

/// MoveToward: to the nearest object of the state's classes.
fn move_toward(cx: &mut Ctx<'_>) -> Vec2 {
    let toward = match cx.nearest() {
        Some(o) => cx.move_to(o.position, cx.args.num(P::MoveToObjectGain)),
        None => Vec2::ZERO,
    };
    let sum = toward + cx.avoid_obstacles() + cx.wander();
    cx.velocity(sum)
}

/// MoveAway: away from every object of the state's classes within the (caution-scaled)
/// avoidance sphere.
fn move_away(cx: &mut Ctx<'_>) -> Vec2 {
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

/// Follow and StayWith: hold the (caution-scaled) stand-off from the nearest object of the
/// state's classes, at its pace.
fn follow(cx: &mut Ctx<'_>) -> Vec2 {
    let stand_off = cx.args.num(P::StandOff) * cx.globals.caution_factor();
    let follow = match cx.nearest() {
        Some(o) => {
            let d = o.position - cx.p.position;
            let gap = d.len() - stand_off;
            // Hold the gap: close it when too far, open it when too near, and keep the
            // object's pace.
            let pace = o.velocity * (1.0 / cx.speed().max(1e-9));
            let step = (cx.speed() * cx.p.dt).max(1e-9);
            d.unit() * (cx.args.num(P::FollowGain) * (gap / step).clamp(-1.0, 1.0)) + pace
        }
        None => Vec2::ZERO,
    };
    let sum = follow + cx.avoid_obstacles();
    cx.velocity(sum)
}

/// Intercept: to where the nearest object of the state's classes will be met at top speed (to
/// where it is, if it cannot be met).
fn intercept(cx: &mut Ctx<'_>) -> Vec2 {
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

/// Survey: along lawnmower lanes over the state's area, planned from where the robot is on its
/// first tick; a lane's end counts as reached within a tick's travel (at least 1 map unit).
fn survey(cx: &mut Ctx<'_>) -> Vec2 {
    let reach = (cx.speed() * cx.p.dt).max(1.0);
    let spacing = cx.args.num(P::LaneSpacing);
    let next = cx.next_on_route(reach, |args, from| survey_waypoints(&args.area, spacing, from));
    match next {
        Some(wp) => {
            let sum = cx.move_to(wp, cx.args.num(P::SurveyGain)) + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        None => Vec2::ZERO,
    }
}

/// FollowWaypoints: to each of the state's waypoints in turn, each reached within the goal
/// tolerance (or half a tick's travel, if more).
fn follow_waypoints(cx: &mut Ctx<'_>) -> Vec2 {
    let tol = cx.args.num(P::GoalTolerance).max(cx.speed() * cx.p.dt * 0.5);
    let next = cx.next_on_route(tol, |args, _| args.area.clone());
    match next {
        Some(wp) => {
            let sum = cx.move_to(wp, cx.args.num(P::MoveToLocationGain)) + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        None => Vec2::ZERO,
    }
}

/// Loiter: round the state's centre (the robot's own place when it has none) at its radius,
/// counter-clockwise, pulled back to the circle from inside or out.
fn loiter(cx: &mut Ctx<'_>) -> Vec2 {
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

/// AboutFace: at a quarter of top speed along the heading it was entered with, turned half
/// round.
fn about_face(cx: &mut Ctx<'_>) -> Vec2 {
    let heading = *cx.memory.behavior.about_face.get_or_insert((cx.p.heading + 180.0) % 360.0);
    Vec2::from_heading(heading) * cx.speed() * 0.25
}

/// TestObject: asks for a test of the nearest object of the state's classes, remembering which
/// object it was (every tick one is in view, so the triggers read the latest).
fn test_object(cx: &mut Ctx<'_>) -> Option<Action> {
    let o = cx.nearest()?;
    cx.memory.behavior.tested = Some(o.id.to_string());
    Some(Action::Test { object: o.id.to_string(), test: cx.args.text("test").to_string() })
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
    fn every_catalogue_assemblage_runs_its_sub_fsa_and_every_task_run_is_one() {
        let cat = armada_mission::catalogue::catalogue();
        for b in &cat.behaviors {
            let kind = BehaviorKind::of(b);
            assert_eq!(kind == Some(BehaviorKind::Assemblage), b.assemblage, "{}", b.name);
            if armada_mission::names::RunTask::task_of(&b.name).is_some() {
                assert_eq!(kind, Some(BehaviorKind::Assemblage), "{}", b.name);
            }
        }
        let go_to = cat.behavior("GoTo").unwrap();
        assert_eq!(BehaviorKind::of(go_to), Some(BehaviorKind::GoTo));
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
