//! Faults: those the scenario schedules strike at their time; at a fault rate, each active
//! robot is struck at random (drive, radio, a fuel leak or its first sensor), drawn from the
//! world's random stream in robot order. A fault strikes a robot once; a sensor fault takes the
//! sensor out. A robot killed (scheduled only) is lost at once, and every other robot learns
//! that its liveliness went at its next tick.

use super::World;
use super::entities::Status;
use super::outcome::TraceRecord;
use crate::fault::{FaultKind, fault_name, parse_fault};
use armada_mission::team::Sensor;
use armada_runtime::world::Fault;
use rand_core::RngCore;

impl World {
    /// The faults phase: the scheduled faults due now, then the random ones.
    pub(super) fn strike_faults(&mut self, trace: &mut Vec<TraceRecord>) {
        self.strike_scheduled(trace);
        if self.scenario.fault_rate > 0.0 {
            self.strike_at_random(trace);
        }
    }

    fn strike_scheduled(&mut self, trace: &mut Vec<TraceRecord>) {
        let now = self.time;
        while let Some(f) = self.scenario.faults.get(self.fault_next) {
            if f.at > now + 1e-9 {
                break;
            }
            let (robot, kind) = (f.robot.clone(), f.kind.clone());
            self.fault_next += 1;
            match (self.robots.iter().position(|r| *r.id == *robot), parse_fault(&kind)) {
                (Some(i), Ok(FaultKind::Robot(fault))) => self.strike(i, fault, trace),
                (Some(i), Ok(FaultKind::Killed)) => self.kill(i, trace),
                _ => {}
            }
        }
    }

    fn strike_at_random(&mut self, trace: &mut Vec<TraceRecord>) {
        let dt = self.scenario.dt;
        for i in 0..self.robots.len() {
            if self.robots[i].status == Status::Active
                && super::uniform(&mut self.rng) < self.scenario.fault_rate * dt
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

    /// Robot `robot` is destroyed: lost, and its liveliness gone for every other robot.
    fn kill(&mut self, robot: usize, trace: &mut Vec<TraceRecord>) {
        if self.robots[robot].is_lost() {
            return;
        }
        let id = self.robots[robot].id.clone();
        self.robots[robot].status = Status::Lost { reason: "killed".into() };
        self.robots[robot].work = None;
        trace.push(TraceRecord::World { t: self.time, what: format!("lost: {id} (killed)") });
        for (j, r) in self.robots.iter_mut().enumerate() {
            if j != robot && r.status == Status::Active {
                r.lost_news.push(id.to_string());
            }
        }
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
}
