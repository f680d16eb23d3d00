//! Motion: vessels sail their routes; a robot moves as its command says, capped at its top
//! speed, never onto terrain its vehicle cannot be on nor off the map (blocked, it slides
//! along whichever axis is free), burning fuel by distance; a leaking tank empties, and a robot
//! out of fuel is lost.

use super::World;
use super::entities::Status;
use super::outcome::TraceRecord;
use super::{LEAK_RATE, entities::Vessel};
use crate::sensors;
use armada_runtime::Vec2;
use armada_runtime::world::Fault;

impl Vessel {
    /// Sails `dt` seconds along the route (from `depart` on, looping if it loops); its velocity
    /// is then towards its next waypoint.
    fn sail(&mut self, now: f64, dt: f64) {
        if self.stopped || now < self.depart {
            self.velocity = Vec2::ZERO;
            return;
        }
        let mut budget = self.speed * dt;
        while budget > 1e-12 {
            if self.next >= self.route.len() {
                if self.looping && self.route.len() > 1 {
                    self.next = 0;
                } else {
                    break;
                }
            }
            let to = self.route[self.next];
            let d = to.dist(self.position);
            if d <= budget {
                self.position = to;
                budget -= d;
                self.next += 1;
            } else {
                self.position += (to - self.position).unit() * budget;
                budget = 0.0;
            }
        }
        self.velocity = match self.route.get(self.next) {
            Some(to) if self.speed > 0.0 => (*to - self.position).unit() * self.speed,
            _ => Vec2::ZERO,
        };
    }
}

impl World {
    /// The vessels' phase: each sails one step.
    pub(super) fn sail(&mut self) {
        let (now, dt) = (self.time, self.scenario.dt);
        for v in &mut self.vessels {
            v.sail(now, dt);
        }
    }

    /// Whether robot `i`'s vehicle may be at `p`: on the map, on land or water as it may be.
    pub(super) fn can_be_at(&self, i: usize, p: Vec2) -> bool {
        let map = &self.scenario.map;
        if !map.contains(p) {
            return false;
        }
        let v = self.robots[i].vehicle;
        if map.is_land(p) { sensors::allowed_on_land(v) } else { sensors::allowed_on_water(v) }
    }

    /// Moves robot `i` for `dt` seconds at `velocity` (capped at its top speed), if its drive
    /// works, it is not at work and it has fuel; burns fuel by the distance moved.
    pub(super) fn drive(&mut self, i: usize, velocity: Vec2, dt: f64) {
        let r = &self.robots[i];
        let pos = r.position;
        let v = velocity.clamp_len(r.max_speed);
        if !(r.drive_ok() && r.work.is_none() && v.len() > 1e-12 && r.fuel > 0.0) {
            return;
        }
        let target = pos + v * dt;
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

    /// A leak empties robot `i`'s tank a little more; a robot out of fuel is lost. Returns
    /// whether it was lost now.
    pub(super) fn leak_and_run_dry(&mut self, i: usize, dt: f64, trace: &mut Vec<TraceRecord>) -> bool {
        let now = self.time;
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
            return true;
        }
        false
    }
}
