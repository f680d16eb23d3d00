//! Perception: what each robot's sensors reach of the mines, vessels, objects and teammates, as
//! far as its FSA's interest asks; the obstacles near it (robots in its medium, land, the map's
//! edge); and its own state. A leader also hears its teammates' contact reports: the mines they
//! have found and the vessels they see.

use super::World;
use super::entities::Status;
use super::{OBSTACLE_RANGE, TEAM_PICTURE};
use crate::sensors::{self, Kind, NAKED_EYE};
use armada_mission::team::VehicleType;
use armada_runtime::Vec2;
use armada_runtime::world::{Body, Command, Interest, Perception, Seen};
use std::sync::Arc;

/// A robot's body for one tick: the world it perceives, the command it gives.
pub(super) struct WorldBody<'w> {
    pub world: &'w World,
    pub robot: usize,
    pub command: Command,
}

impl Body for WorldBody<'_> {
    fn perceive(&mut self, interest: &Interest, into: &mut Perception) {
        self.world.perceive_into(self.robot, interest, into);
    }
    fn act(&mut self, command: &Command) {
        self.command.clone_from(command);
    }
}

/// How far the interest cares for a class, worked out once per class text: objects of a class
/// share its text (one `Arc`, alive while the world is borrowed, so one address is one text),
/// and a perception meets one or two classes many times. Class matching was a tenth of the
/// simulator's profile.
struct ReachMemo<'i> {
    interest: &'i Interest,
    /// The last two classes asked for: (address, length) of the text, and the reach.
    last: [(*const u8, usize, Option<f64>); 2],
}

impl<'i> ReachMemo<'i> {
    fn new(interest: &'i Interest) -> ReachMemo<'i> {
        ReachMemo { interest, last: [(std::ptr::null(), 0, None); 2] }
    }

    fn reach(&mut self, class: &Arc<str>) -> Option<f64> {
        let key = (class.as_ptr(), class.len());
        if let Some(m) = self.last.iter().find(|m| (m.0, m.1) == key) {
            return m.2;
        }
        let want = self.interest.reach(class);
        self.last[1] = self.last[0];
        self.last[0] = (key.0, key.1, want);
        want
    }
}

impl World {
    /// What robot `i` perceives now, of what its mission can use (`interest`), into `p`.
    pub(super) fn perceive_into(&self, i: usize, interest: &Interest, p: &mut Perception) {
        p.objects.clear();
        p.obstacles.clear();
        let mut memo = ReachMemo::new(interest);
        self.perceive_mines(i, interest, &mut p.objects);
        self.perceive_vessels(i, &mut memo, &mut p.objects);
        self.perceive_objects(i, &mut memo, &mut p.objects);
        self.perceive_teammates(i, interest, p);
        let pos = self.robots[i].position;
        // Nearest first, ties by id, so the order never depends on the grid.
        p.objects.sort_by(|a, b| {
            a.position.dist2(pos).total_cmp(&b.position.dist2(pos)).then_with(|| a.id.cmp(&b.id))
        });
        self.perceive_terrain(i, &mut p.obstacles);
        self.perceive_self(i, p);
    }

    fn perceive_mines(&self, i: usize, interest: &Interest, objects: &mut Vec<Seen>) {
        let r = &self.robots[i];
        let pos = r.position;
        let Some(want) = interest.reach(&self.mine_class) else { return };
        let reach = sensors::reach(&r.sensors, Kind::Mine).max(NAKED_EYE).min(want);
        self.mine_grid.near(pos, reach, |k| {
            let m = &self.mines[k];
            if !m.neutralized && m.position.dist2(pos) <= reach * reach {
                objects.push(self.seen_mine(k));
            }
        });
        if r.leader {
            for &k in &r.reported_mines {
                let m = &self.mines[k];
                if !m.neutralized && m.position.dist(pos) <= want && !objects.iter().any(|o| o.id == m.id) {
                    objects.push(self.seen_mine(k));
                }
            }
        }
    }

    fn seen_mine(&self, k: usize) -> Seen {
        let m = &self.mines[k];
        Seen { class: self.mine_class.clone(), id: m.id.clone(), position: m.position, velocity: Vec2::ZERO }
    }

    fn perceive_vessels(&self, i: usize, memo: &mut ReachMemo<'_>, objects: &mut Vec<Seen>) {
        let r = &self.robots[i];
        let pos = r.position;
        let vessel_reach = sensors::reach(&r.sensors, Kind::Vessel).max(NAKED_EYE * 4.0);
        for v in &self.vessels {
            let Some(want) = memo.reach(&v.class) else { continue };
            let reach = vessel_reach.min(want);
            // A leader also sees what its teammates within radio reach see.
            let reported = r.leader
                && v.position.dist(pos) <= want
                && (0..self.robots.len()).any(|j| {
                    let t = &self.robots[j];
                    self.hears(j, i)
                        && !t.is_lost()
                        && v.position.dist(t.position) <= sensors::reach(&t.sensors, Kind::Vessel)
                });
            if v.position.dist2(pos) <= reach * reach || reported {
                objects.push(Seen {
                    class: v.class.clone(),
                    id: v.id.clone(),
                    position: v.position,
                    velocity: v.velocity,
                });
            }
        }
    }

    fn perceive_objects(&self, i: usize, memo: &mut ReachMemo<'_>, objects: &mut Vec<Seen>) {
        let r = &self.robots[i];
        let pos = r.position;
        let object_reach = sensors::reach(&r.sensors, Kind::Object).max(NAKED_EYE);
        for o in self.objects.iter().filter(|o| !o.disposed && o.held_by.is_none()) {
            let Some(want) = memo.reach(&o.class) else { continue };
            let reach = object_reach.min(want);
            if o.position.dist2(pos) <= reach * reach {
                objects.push(Seen {
                    class: o.class.clone(),
                    id: o.id.clone(),
                    position: o.position,
                    velocity: Vec2::ZERO,
                });
            }
        }
    }

    /// Teammates: seen in the team picture their radios' position reports give (as far as
    /// `TEAM_PICTURE`, the radio's reach and the interest allow), obstacles when close and in
    /// the same medium (air, or on and under water and land).
    fn perceive_teammates(&self, i: usize, interest: &Interest, p: &mut Perception) {
        let r = &self.robots[i];
        let pos = r.position;
        let picture = match r.comms_range {
            Some(c) => c.min(TEAM_PICTURE),
            None => TEAM_PICTURE,
        };
        let picture = if r.radio_ok() {
            interest.reach(&self.robot_class).map_or(0.0, |w| w.min(picture))
        } else {
            0.0
        };
        let (objects, obstacles) = (&mut p.objects, &mut p.obstacles);
        self.robot_grid.near(pos, picture.max(OBSTACLE_RANGE), |j| {
            let o = &self.robots[j];
            if j == i {
                return;
            }
            let d2 = o.position.dist2(pos);
            if d2 <= picture * picture && o.radio_ok() {
                objects.push(Seen {
                    class: self.robot_class.clone(),
                    id: o.id.clone(),
                    position: o.position,
                    velocity: Vec2::ZERO,
                });
            }
            let same_medium = (o.vehicle == VehicleType::Uav) == (r.vehicle == VehicleType::Uav);
            if same_medium && d2 <= OBSTACLE_RANGE * OBSTACLE_RANGE {
                obstacles.push((o.position, 1.0));
            }
        });
    }

    /// Land (for all but aircraft) and the map's edges within `OBSTACLE_RANGE`.
    fn perceive_terrain(&self, i: usize, obstacles: &mut Vec<(Vec2, f64)>) {
        let r = &self.robots[i];
        let pos = r.position;
        if r.vehicle != VehicleType::Uav {
            for land in &self.scenario.map.land {
                let (q, d) = land.nearest_edge(pos);
                if d <= OBSTACLE_RANGE {
                    obstacles.push((q, 0.0));
                }
            }
        }
        let m = &self.scenario.map;
        for q in [
            Vec2::new(m.origin.x, pos.y),
            Vec2::new(m.origin.x + m.width, pos.y),
            Vec2::new(pos.x, m.origin.y),
            Vec2::new(pos.x, m.origin.y + m.height),
        ] {
            if q.dist2(pos) <= OBSTACLE_RANGE * OBSTACLE_RANGE {
                obstacles.push((q, 0.0));
            }
        }
    }

    /// The robot's own state: what it holds, where it is, how fast it may go, its fuel, tests
    /// and faults.
    fn perceive_self(&self, i: usize, p: &mut Perception) {
        let r = &self.robots[i];
        let pos = r.position;
        p.holding = r.holding.map(|o| {
            let o = &self.objects[o];
            Seen { class: o.class.clone(), id: o.id.clone(), position: pos, velocity: Vec2::ZERO }
        });
        p.dt = self.scenario.dt;
        p.position = pos;
        p.heading = r.heading;
        p.max_speed = if r.drive_ok() && r.work.is_none() { r.max_speed } else { 0.0 };
        p.fuel = r.fuel;
        p.test_results.clone_from(&r.tests);
        p.faults.clone_from(&r.faults);
    }

    /// A robot that took over as leader: from now on it hears contact reports, and the
    /// teammates within radio reach report to it every mine they have sensed so far (and not
    /// seen neutralised): the lost leader's picture is rebuilt from theirs.
    pub(super) fn take_lead(&mut self, l: usize) {
        let mut known = self.robots[l].contacts.clone();
        for j in 0..self.robots.len() {
            if self.hears(j, l) && !self.robots[j].is_lost() {
                known.extend(self.robots[j].contacts.iter().copied());
            }
        }
        known.sort_unstable();
        known.dedup();
        let mines = &self.mines;
        known.retain(|&k| !mines[k].neutralized);
        let r = &mut self.robots[l];
        r.leader = true;
        r.reported_mines = known;
    }

    /// Every running robot's own contacts, for a leader that takes over (only in a world with
    /// leader failover: nothing else reads them).
    fn log_contacts(&mut self) {
        for i in 0..self.robots.len() {
            let r = &self.robots[i];
            let reach = sensors::reach(&r.sensors, Kind::Mine);
            if r.status != Status::Active || reach <= 0.0 {
                continue;
            }
            let pos = r.position;
            let mut found = Vec::new();
            self.mine_grid.near(pos, reach, |k| {
                if !self.mines[k].neutralized && self.mines[k].position.dist2(pos) <= reach * reach {
                    found.push(k);
                }
            });
            let mines = &self.mines;
            let contacts = &mut self.robots[i].contacts;
            contacts.extend(found);
            contacts.sort_unstable();
            contacts.dedup();
            contacts.retain(|&k| !mines[k].neutralized);
        }
    }

    /// Contact reports: a leader hears of the mines its teammates within radio reach sense,
    /// and keeps them in its picture until they are neutralised.
    pub(super) fn gather_reports(&mut self) {
        if self.failover {
            self.log_contacts();
        }
        for l in 0..self.robots.len() {
            if !self.robots[l].leader || self.robots[l].status != Status::Active {
                continue;
            }
            let mut found = Vec::new();
            for j in 0..self.robots.len() {
                if !self.hears(j, l) || self.robots[j].is_lost() {
                    continue;
                }
                let r = &self.robots[j];
                let reach = sensors::reach(&r.sensors, Kind::Mine);
                if reach <= 0.0 {
                    continue;
                }
                let pos = r.position;
                self.mine_grid.near(pos, reach, |k| {
                    if !self.mines[k].neutralized && self.mines[k].position.dist2(pos) <= reach * reach {
                        found.push(k);
                    }
                });
            }
            let known = &mut self.robots[l].reported_mines;
            known.extend(found);
            known.sort_unstable();
            known.dedup();
            let mines = &self.mines;
            known.retain(|&k| !mines[k].neutralized);
        }
    }
}
