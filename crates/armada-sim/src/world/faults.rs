//! Faults: those the scenario schedules strike at their time; at a fault rate, each active
//! robot is struck at random (drive, radio, a fuel leak or its first sensor), drawn from the
//! world's random stream in robot order. A fault strikes a robot once; a sensor fault takes the
//! sensor out.

use super::World;
use super::entities::Status;
use super::outcome::TraceRecord;
use crate::fault::{fault_name, parse_fault};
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
            if let (Some(i), Ok(fault)) =
                (self.robots.iter().position(|r| *r.id == *robot), parse_fault(&kind))
            {
                self.strike(i, fault, trace);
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
