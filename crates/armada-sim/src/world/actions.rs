//! Actions: what a robot's command does to the world besides moving it: neutralising a mine
//! (at once, or as work that keeps it still for a duration), picking up, dropping, testing and
//! disposing of objects, terminating the mission. Each reaches only what is within its reach
//! of the robot.

use super::World;
use super::entities::Work;
use super::outcome::TraceRecord;
use crate::sensors::{DESTROY_REACH, REACH};
use armada_runtime::world::{Action, Command};

impl World {
    /// Applies robot `i`'s command for a step of `dt` seconds: it moves, burns and leaks fuel
    /// (lost when dry, and then nothing else), finishes work under way, acts, and carries what
    /// it holds.
    pub(super) fn apply(&mut self, i: usize, command: &Command, dt: f64, trace: &mut Vec<TraceRecord>) {
        self.drive(i, command.velocity, dt);
        if self.leak_and_run_dry(i, dt, trace) {
            return;
        }
        self.finish_work(i, trace);
        for a in &command.actions {
            self.act(i, a, trace);
        }
        if let Some(o) = self.robots[i].holding {
            self.objects[o].position = self.robots[i].position;
        }
    }

    /// Work under way (neutralising a mine) finishes when its time comes.
    fn finish_work(&mut self, i: usize, trace: &mut Vec<TraceRecord>) {
        let now = self.time;
        let Some(Work { mine, until }) = self.robots[i].work else { return };
        if now + 1e-9 < until {
            return;
        }
        self.robots[i].work = None;
        if !self.mines[mine].neutralized {
            self.neutralize(mine, i, trace);
        }
    }

    fn neutralize(&mut self, mine: usize, by: usize, trace: &mut Vec<TraceRecord>) {
        self.mines[mine].neutralized = true;
        self.mines[mine].neutralized_by = Some(by);
        trace.push(TraceRecord::World {
            t: self.time,
            what: format!("neutralized: {} by {}", self.mines[mine].id, self.robots[by].id),
        });
    }

    fn act(&mut self, i: usize, action: &Action, trace: &mut Vec<TraceRecord>) {
        let now = self.time;
        let pos = self.robots[i].position;
        match action {
            Action::Neutralize { object, duration } => {
                let reach = if *duration <= 0.0 { DESTROY_REACH } else { REACH };
                let mine = self
                    .mines
                    .iter()
                    .position(|m| *m.id == **object && !m.neutralized && m.position.dist(pos) <= reach);
                match mine {
                    Some(m) if *duration <= 0.0 => self.neutralize(m, i, trace),
                    Some(m) => self.robots[i].work = Some(Work { mine: m, until: now + duration }),
                    None => {}
                }
            }
            Action::PickUp { object } => {
                if self.robots[i].holding.is_some() {
                    return;
                }
                let found = self.objects.iter().position(|o| {
                    *o.id == **object && o.held_by.is_none() && !o.disposed && o.position.dist(pos) <= REACH
                });
                if let Some(o) = found {
                    self.objects[o].held_by = Some(i);
                    self.robots[i].holding = Some(o);
                    trace.push(TraceRecord::World {
                        t: now,
                        what: format!("picked up: {} by {}", object, self.robots[i].id),
                    });
                }
            }
            Action::Drop => {
                if let Some(o) = self.robots[i].holding.take() {
                    self.objects[o].held_by = None;
                    self.objects[o].position = pos;
                }
            }
            Action::PutInEod => {
                if let Some(o) = self.robots[i].holding.take() {
                    self.objects[o].held_by = None;
                    self.objects[o].disposed = true;
                    self.objects[o].disposed_by = Some(i);
                    trace.push(TraceRecord::World {
                        t: now,
                        what: format!("disposed: {} by {}", self.objects[o].id, self.robots[i].id),
                    });
                }
            }
            Action::Test { object, .. } => {
                let result = self
                    .objects
                    .iter()
                    .find(|o| *o.id == **object && o.position.dist(pos) <= REACH)
                    .map(|o| o.tests_positive)
                    .or_else(|| {
                        self.mines
                            .iter()
                            .any(|m| *m.id == **object && m.position.dist(pos) <= REACH)
                            .then_some(true)
                    });
                if let Some(r) = result {
                    self.robots[i].tests.push((object.clone(), r));
                }
            }
            Action::TerminateMission => {
                self.terminated = true;
                trace.push(TraceRecord::World {
                    t: now,
                    what: format!("mission terminated by {}", self.robots[i].id),
                });
            }
            Action::Alert { .. } | Action::NotifyOperator { .. } | Action::TerminateRobot => {}
        }
    }
}
