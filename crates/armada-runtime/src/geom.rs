//! Plane geometry for the runtime: vectors in map units.

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A vector (or point) on the map, in map units; x east, y north.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vec2 {
    /// Map units east of the map's origin (for a velocity, map units per second eastward).
    pub x: f64,
    /// Map units north of the map's origin (for a velocity, map units per second northward).
    pub y: f64,
}

impl Vec2 {
    /// No motion, or the map's origin.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// The vector `x` east and `y` north.
    pub const fn new(x: f64, y: f64) -> Vec2 {
        Vec2 { x, y }
    }

    /// From a map point `[x, y]`.
    pub fn from_point(p: [f64; 2]) -> Vec2 {
        Vec2 { x: p[0], y: p[1] }
    }

    /// As a map point `[x, y]`.
    pub fn point(self) -> [f64; 2] {
        [self.x, self.y]
    }

    /// Its length. (Not `f64::hypot`: its care for overflow costs several times a square
    /// root, and map coordinates never come near overflowing.)
    pub fn len(self) -> f64 {
        (self.x * self.x + self.y * self.y).sqrt()
    }

    /// The square of the distance to another point (cheaper to compare than the distance).
    pub fn dist2(self, o: Vec2) -> f64 {
        let d = self - o;
        d.x * d.x + d.y * d.y
    }

    /// The straight-line distance to another point, map units.
    pub fn dist(self, o: Vec2) -> f64 {
        (self - o).len()
    }

    /// The dot product: the lengths' product times the cosine of the angle between them.
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// The unit vector in its direction, or zero for the zero vector.
    pub fn unit(self) -> Vec2 {
        let l = self.len();
        if l > 1e-12 { self * (1.0 / l) } else { Vec2::ZERO }
    }

    /// The vector scaled down to at most `max` long.
    pub fn clamp_len(self, max: f64) -> Vec2 {
        let l = self.len();
        if l > max && l > 0.0 { self * (max / l) } else { self }
    }

    /// Turned a quarter turn counter-clockwise (east becomes north).
    pub fn perp(self) -> Vec2 {
        Vec2 { x: -self.y, y: self.x }
    }

    /// The unit vector of a compass heading in degrees (0 north, 90 east).
    pub fn from_heading(deg: f64) -> Vec2 {
        let r = deg.to_radians();
        Vec2 { x: r.sin(), y: r.cos() }
    }

    /// Its compass heading in degrees, from 0 to 360 (0 for the zero vector).
    pub fn heading(self) -> f64 {
        if self.len() < 1e-12 {
            return 0.0;
        }
        let h = self.x.atan2(self.y).to_degrees();
        if h < 0.0 { h + 360.0 } else { h }
    }

    /// Whether both coordinates are finite (neither NaN nor infinite).
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2 { x: self.x + o.x, y: self.y + o.y }
    }
}

impl AddAssign for Vec2 {
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2 { x: self.x - o.x, y: self.y - o.y }
    }
}

impl Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, k: f64) -> Vec2 {
        Vec2 { x: self.x * k, y: self.y * k }
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    fn neg(self) -> Vec2 {
        Vec2 { x: -self.x, y: -self.y }
    }
}

/// The time at which a pursuer at `from` moving at `speed` first meets a target at `target`
/// moving with constant `velocity`, if it can.
pub fn intercept_time(from: Vec2, speed: f64, target: Vec2, velocity: Vec2) -> Option<f64> {
    // |target + velocity t - from| = speed t  =>  a t^2 + b t + c = 0
    let d = target - from;
    let a = velocity.dot(velocity) - speed * speed;
    let b = 2.0 * d.dot(velocity);
    let c = d.dot(d);
    if c < 1e-12 {
        return Some(0.0);
    }
    if a.abs() < 1e-12 {
        // Equal speeds: linear.
        return if b < 0.0 { Some(-c / b) } else { None };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let (t1, t2) = ((-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a));
    let t = [t1, t2].into_iter().filter(|t| *t >= 0.0).fold(f64::INFINITY, f64::min);
    t.is_finite().then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_are_compass_bearings() {
        assert!((Vec2::from_heading(90.0) - Vec2::new(1.0, 0.0)).len() < 1e-12);
        assert!((Vec2::new(0.0, -1.0).heading() - 180.0).abs() < 1e-9);
        assert!((Vec2::new(-1.0, 0.0).heading() - 270.0).abs() < 1e-9);
    }

    #[test]
    fn a_faster_pursuer_meets_a_crossing_target() {
        // Target 100 north, moving east at 3; pursuer at the origin at 5: 3-4-5 triangle.
        let t = intercept_time(Vec2::ZERO, 5.0, Vec2::new(0.0, 100.0), Vec2::new(3.0, 0.0)).unwrap();
        assert!((t - 25.0).abs() < 1e-9, "{t}");
        // A slower pursuer behind a fleeing target never meets it.
        assert_eq!(intercept_time(Vec2::ZERO, 1.0, Vec2::new(0.0, 10.0), Vec2::new(0.0, 2.0)), None);
    }
}
