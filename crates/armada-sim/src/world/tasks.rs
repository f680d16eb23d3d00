//! Tasks: each step, every open task is checked against its goal: a mine neutralised, a vessel
//! come within reach (and stopped), a target watched for its duration by one robot, a point
//! reached, an object disposed of. Only the robot a task names counts, when it names one; a
//! lost robot never does.

use super::World;
use super::entities::{TaskStatus, Watch};
use super::outcome::TraceRecord;
use crate::scenario::TaskGoal;
use armada_runtime::Vec2;

impl World {
    /// The tasks' phase: each open task done now is marked done, by the robot that did it.
    pub(super) fn check_tasks(&mut self, trace: &mut Vec<TraceRecord>) {
        let now = self.time;
        for t in 0..self.tasks.len() {
            if self.tasks[t].status != TaskStatus::Open {
                continue;
            }
            // The robot that must do it, if one must (a task naming a robot not in the team is
            // never done).
            let by: Option<usize> = match &self.tasks[t].by {
                Some(id) => match self.robots.iter().position(|r| *r.id == **id) {
                    Some(i) => Some(i),
                    None => continue,
                },
                None => None,
            };
            let Some(r) = self.doer(t, by) else { continue };
            let robot = self.robots.get(r).map(|r| r.id.clone()).unwrap_or_default();
            trace.push(TraceRecord::World {
                t: now,
                what: format!("task done: {} by {}", self.tasks[t].id, robot),
            });
            self.tasks[t].status = TaskStatus::Done { at: now, robot: robot.to_string() };
        }
    }

    /// The robot that has done task `t` now, if one has (`by`: the only robot that counts).
    fn doer(&mut self, t: usize, by: Option<usize>) -> Option<usize> {
        let counts = |i: usize| by.is_none_or(|b| b == i);
        match self.tasks[t].goal.clone() {
            TaskGoal::Neutralize { mine } => {
                let m = self.mines.iter().find(|m| *m.id == *mine);
                m.filter(|m| m.neutralized).and_then(|m| m.neutralized_by).filter(|i| counts(*i))
            }
            TaskGoal::Intercept { vessel, distance } => {
                let v = self.vessels.iter().position(|v| *v.id == *vessel)?;
                let r = self.nearby(self.vessels[v].position, distance, by)?;
                self.vessels[v].stopped = true;
                Some(r)
            }
            TaskGoal::Track { vessel, distance, duration }
            | TaskGoal::Inspect { target: vessel, distance, duration } => {
                self.watched(t, &vessel, distance, duration, by)
            }
            TaskGoal::Reach { point, radius, robot } => {
                let p = Vec2::from_point(point);
                match robot {
                    Some(id) => self
                        .robots
                        .iter()
                        .position(|r| *r.id == *id && r.position.dist(p) <= radius)
                        .filter(|i| counts(*i)),
                    None => self.nearby(p, radius, by),
                }
            }
            TaskGoal::Dispose { object } => {
                let o = self.objects.iter().find(|o| *o.id == *object);
                o.filter(|o| o.disposed).and_then(|o| o.disposed_by).filter(|i| counts(*i))
            }
        }
    }

    /// The first robot of the team (that counts, and is not lost) within `d` of `p`.
    fn nearby(&self, p: Vec2, d: f64, by: Option<usize>) -> Option<usize> {
        self.robots
            .iter()
            .enumerate()
            .position(|(i, r)| by.is_none_or(|b| b == i) && !r.is_lost() && r.position.dist(p) <= d)
    }

    /// A watch over task `t`'s target (a vessel, object or mine): the robot that has kept
    /// within `distance` of it for `duration`, if one has. The robot already keeping watch
    /// goes on holding it while it stays close, though another comes closer or earlier in the
    /// team.
    fn watched(
        &mut self,
        t: usize,
        target: &str,
        distance: f64,
        duration: f64,
        by: Option<usize>,
    ) -> Option<usize> {
        let now = self.time;
        let p = self
            .vessels
            .iter()
            .find(|v| *v.id == *target)
            .map(|v| v.position)
            .or_else(|| self.objects.iter().find(|o| *o.id == *target).map(|o| o.position))
            .or_else(|| self.mines.iter().find(|m| *m.id == *target).map(|m| m.position));
        let keeper = |p: Vec2| {
            self.tasks[t].watch.map(|w| w.robot).filter(|&i| {
                let r = &self.robots[i];
                by.is_none_or(|b| b == i) && !r.is_lost() && r.position.dist(p) <= distance
            })
        };
        match p.and_then(|p| keeper(p).or_else(|| self.nearby(p, distance, by))) {
            Some(r) => {
                let since = match self.tasks[t].watch {
                    Some(w) if w.robot == r => w.since,
                    _ => {
                        self.tasks[t].watch = Some(Watch { since: now, robot: r });
                        now
                    }
                };
                (now - since >= duration - 1e-9).then_some(r)
            }
            None => {
                self.tasks[t].watch = None;
                None
            }
        }
    }
}
