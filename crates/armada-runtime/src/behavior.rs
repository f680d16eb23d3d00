//! Behaviours as motor schemas (Arkin, *Behavior-Based Robotics*): each active schema yields a
//! vector weighted by its gain; the vectors are summed, the sum is capped at length 1 and
//! scaled by the robot's top speed. Aggressiveness shifts weight from avoidance to the goal
//! and shrinks stand-off distances.

use crate::args::Args;
use crate::executor::Local;
use crate::geom::{Vec2, intercept_time};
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
    pub args: Args<'a>,
    /// The globals.
    pub globals: Globals,
    /// The robot's random source (wander).
    pub rng: &'a mut ChaCha8Rng,
    /// The state's memory since it was entered.
    pub local: &'a mut Local,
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
        let gain = self.args.num("avoid_obstacle_gain") * self.globals.caution_factor();
        let sphere = self.args.num("avoid_obstacle_sphere");
        let margin = self.args.num("avoid_obstacle_safety_margin").min(sphere);
        let mut v = Vec2::ZERO;
        for (c, r) in &self.p.obstacles {
            let away = self.p.position - *c;
            let d = away.len() - r;
            v += away.unit() * repulsion(d, sphere, margin, gain);
        }
        v
    }

    fn wander(&mut self) -> Vec2 {
        let gain = self.args.num("wander_gain");
        if gain == 0.0 {
            return Vec2::ZERO;
        }
        let persistence = self.args.num("wander_persistence").max(self.p.dt);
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

    fn nearest(&self, param: &str) -> Option<crate::world::Seen> {
        self.p.nearest(&self.args.classes(param)).cloned()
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
pub fn run(name: &str, cx: &mut Ctx<'_>) -> (Vec2, Vec<Action>) {
    let mut actions = Vec::new();
    let once = |cx: &mut Ctx<'_>, actions: &mut Vec<Action>, a: Action| {
        if !cx.local.acted {
            cx.local.acted = true;
            cx.local.acted_at = cx.now;
            actions.push(a);
        }
    };
    let v = match name {
        "GoTo" => {
            let goal = cx.args.point("Goal_Location").unwrap_or(cx.p.position);
            let tol = cx.args.num("Goal_Tolerance");
            let to_goal = if goal.dist(cx.p.position) <= tol * 0.5 {
                Vec2::ZERO
            } else {
                cx.move_to(goal, cx.args.num("move_to_location_gain"))
            };
            let sum = to_goal + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        "MoveForward" | "MoveAhead" => {
            let heading = if name == "MoveAhead" { cx.args.num("heading") } else { cx.p.heading };
            let ahead =
                Vec2::from_heading(heading) * (cx.args.num("move_forward_gain") * cx.globals.goal_factor());
            let sum = ahead + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        "MoveToward" => {
            let toward = match cx.nearest("Objects") {
                Some(o) => cx.move_to(o.position, cx.args.num("move_to_object_gain")),
                None => Vec2::ZERO,
            };
            let sum = toward + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        "MoveAway" => {
            let sphere = cx.args.num("avoid_objects_sphere") * cx.globals.caution_factor();
            let margin = cx.args.num("avoid_objects_safety_margin").min(sphere);
            let gain = cx.args.num("move_away_object_gain");
            let classes = cx.args.classes("Objects");
            let mut away = Vec2::ZERO;
            for o in cx.p.objects.iter().filter(|o| classes.matches(&o.class)) {
                let d = cx.p.position - o.position;
                away += d.unit() * repulsion(d.len(), sphere, margin, gain);
            }
            let sum = away + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        "Follow" | "StayWith" => {
            let stand_off = cx.args.num("stand_off") * cx.globals.caution_factor();
            let follow = match cx.nearest("Objects") {
                Some(o) => {
                    let d = o.position - cx.p.position;
                    let gap = d.len() - stand_off;
                    // Hold the gap: close it when too far, open it when too near, and keep
                    // the object's pace.
                    let pace = o.velocity * (1.0 / cx.speed().max(1e-9));
                    let step = (cx.speed() * cx.p.dt).max(1e-9);
                    d.unit() * (cx.args.num("follow_gain") * (gap / step).clamp(-1.0, 1.0)) + pace
                }
                None => Vec2::ZERO,
            };
            let sum = follow + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        "Intercept" => {
            let chase = match cx.nearest("Objects") {
                Some(o) => {
                    let aim = match intercept_time(cx.p.position, cx.speed(), o.position, o.velocity) {
                        Some(t) => o.position + o.velocity * t,
                        None => o.position,
                    };
                    cx.move_to(aim, cx.args.num("intercept_gain"))
                }
                None => Vec2::ZERO,
            };
            let sum = chase + cx.avoid_obstacles() + cx.wander();
            cx.velocity(sum)
        }
        "Wander" | "LookFor" => {
            let sum = cx.wander() + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        "Survey" => {
            if cx.local.waypoints.is_none() {
                let area = cx.args.points("Area");
                cx.local.waypoints =
                    Some(survey_waypoints(&area, cx.args.num("lane_spacing"), cx.p.position));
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
                    let sum = cx.move_to(*wp, cx.args.num("survey_gain")) + cx.avoid_obstacles();
                    cx.velocity(sum)
                }
                None => Vec2::ZERO,
            }
        }
        "Loiter" => {
            let center = cx.args.point("Center").unwrap_or(cx.p.position);
            let radius = cx.args.num("radius");
            let out = cx.p.position - center;
            let r = out.len();
            let radial = -out.unit() * ((r - radius) / radius.max(1.0)).clamp(-1.0, 1.0);
            let tangent = if r < 1e-9 { Vec2::new(1.0, 0.0) } else { out.unit().perp() };
            let gain = cx.args.num("move_to_location_gain") * cx.globals.goal_factor();
            let sum = (tangent + radial * 2.0).unit() * gain + cx.avoid_obstacles();
            cx.velocity(sum)
        }
        "PickUp" => {
            if let Some(o) = cx.nearest("Objects") {
                once(cx, &mut actions, Action::PickUp { object: o.id });
            }
            Vec2::ZERO
        }
        "DropObject" => {
            once(cx, &mut actions, Action::Drop);
            Vec2::ZERO
        }
        "PutInEOD" => {
            once(cx, &mut actions, Action::PutInEod);
            Vec2::ZERO
        }
        "Neutralize" => {
            if let Some(o) = cx.nearest("Objects") {
                let duration = cx.args.num("duration");
                once(cx, &mut actions, Action::Neutralize { object: o.id, duration });
            }
            Vec2::ZERO
        }
        "TerminateObject" => {
            if let Some(o) = cx.nearest("Object") {
                once(cx, &mut actions, Action::Neutralize { object: o.id, duration: 0.0 });
            }
            Vec2::ZERO
        }
        "TestObject" => {
            if let Some(o) = cx.nearest("Objects") {
                cx.local.tested = Some(o.id.clone());
                let test = cx.args.text("test").to_string();
                once(cx, &mut actions, Action::Test { object: o.id, test });
            }
            Vec2::ZERO
        }
        "Alert" => {
            let a = Action::Alert {
                subject: cx.args.text("alert_subject").to_string(),
                message: cx.args.text("alert_message").to_string(),
            };
            once(cx, &mut actions, a);
            Vec2::ZERO
        }
        "Notify" => {
            once(
                cx,
                &mut actions,
                Action::NotifyOperator { message: cx.args.text("notify_message").to_string() },
            );
            Vec2::ZERO
        }
        "Terminate" => {
            once(cx, &mut actions, Action::TerminateRobot);
            Vec2::ZERO
        }
        "TerminateMission" => {
            once(cx, &mut actions, Action::TerminateMission);
            Vec2::ZERO
        }
        "AboutFace" => {
            if cx.local.about_face.is_none() {
                cx.local.about_face = Some((cx.p.heading + 180.0) % 360.0);
            }
            let h = cx.local.about_face.unwrap_or(cx.p.heading);
            Vec2::from_heading(h) * cx.speed() * 0.25
        }
        // Stop, Telop (the operator drives; nothing moves the robot by itself), Localize, and
        // the broadcast behaviours (their messages go out through the radio, see the executor).
        _ => Vec2::ZERO,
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
