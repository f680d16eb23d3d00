//! The radio: who hears whom (range, working radios), the messages in flight with their
//! latency, and the loss model. Notices and Contract Net messages travel alike: one
//! transmission per receiver in range, each lost or delayed on its own, the loss drawn from the
//! world's random stream in receiver order (so a run never depends on the grid's order).

use super::World;
use super::entities::Status;
use crate::remote::Carried;
use armada_cnp::{AgentId, Message};
use armada_runtime::world::Notice;

/// A message on its way to one receiver.
#[derive(Debug, Clone)]
struct Arrival<T> {
    /// World time it arrives at.
    at: f64,
    /// The receiving robot, by index.
    to: usize,
    message: Carried<T>,
}

/// Messages of one kind on their way, in the order they were sent.
#[derive(Debug, Clone)]
pub(super) struct InFlight<T> {
    queue: Vec<Arrival<T>>,
}

impl<T> Default for InFlight<T> {
    fn default() -> Self {
        InFlight { queue: Vec::new() }
    }
}

impl<T> InFlight<T> {
    pub(super) fn push(&mut self, at: f64, to: usize, message: Carried<T>) {
        self.queue.push(Arrival { at, to, message });
    }

    /// Hands every message due by `now` to `deliver`, in the order they were sent; keeps the
    /// rest, in order.
    pub(super) fn deliver_due(&mut self, now: f64, mut deliver: impl FnMut(usize, Carried<T>)) {
        let mut waiting = Vec::new();
        for a in std::mem::take(&mut self.queue) {
            if a.at <= now + 1e-9 {
                deliver(a.to, a.message);
            } else {
                waiting.push(a);
            }
        }
        self.queue = waiting;
    }

    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.queue.len()
    }
}

/// The radio's state: what is in flight, and the counts the metrics report.
#[derive(Debug, Clone, Default)]
pub(super) struct Radio {
    pub notices: InFlight<Notice>,
    pub cnp: InFlight<Message>,
    /// Transmissions, one per receiver.
    pub sent: usize,
    /// Of those, lost.
    pub lost: usize,
}

impl World {
    /// Delivery: every message whose latency has passed reaches its receiver's inbox.
    pub(super) fn deliver_due(&mut self) {
        let now = self.time;
        let robots = &mut self.robots;
        self.radio.notices.deliver_due(now, |to, n| match n {
            Carried::Here(n) => robots[to].inbox.push(n),
            Carried::Remote(tag) => robots[to].remote_inbox.notices.push(tag),
        });
        self.radio.cnp.deliver_due(now, |to, m| match m {
            Carried::Here(m) => robots[to].cnp_inbox.push(m),
            Carried::Remote(tag) => robots[to].remote_inbox.cnp.push(tag),
        });
    }

    /// Whether a transmission is lost, counting it: one draw from the world's stream.
    fn transmit_lost(&mut self) -> bool {
        self.radio.sent += 1;
        let lost = super::uniform(&mut self.rng) < self.scenario.comms.loss;
        if lost {
            self.radio.lost += 1;
        }
        lost
    }

    /// Queues a notice from robot `from` to every robot its radio reaches.
    pub(super) fn send(&mut self, from: usize, notice: Carried<Notice>) {
        let (pos, range, ok) = {
            let r = &self.robots[from];
            (r.position, r.comms_range, r.radio_ok())
        };
        if !ok {
            return;
        }
        let latency = self.scenario.comms.latency;
        let mut receivers: Vec<usize> = Vec::new();
        match range {
            Some(c) => self.robot_grid.near(pos, c, |j| receivers.push(j)),
            None => receivers.extend(0..self.robots.len()),
        }
        // In robot order, so the draws of the loss model do not depend on the grid.
        receivers.sort_unstable();
        for j in receivers {
            if j == from || self.robots[j].status != Status::Active || !self.robots[j].radio_ok() {
                continue;
            }
            if range.is_some_and(|c| self.robots[j].position.dist(pos) > c) {
                continue;
            }
            if self.transmit_lost() {
                continue;
            }
            self.radio.notices.push(self.time + latency, j, notice.clone());
        }
    }

    /// Whether robot `j` hears robot `from`: both radios work, `j` is running, and `j` is
    /// within `from`'s radio reach.
    pub(super) fn hears(&self, from: usize, j: usize) -> bool {
        let (a, b) = (&self.robots[from], &self.robots[j]);
        j != from
            && a.radio_ok()
            && b.radio_ok()
            && b.status == Status::Active
            && a.comms_range.is_none_or(|c| a.position.dist(b.position) <= c)
    }

    /// The robots of a Contract Net message's receivers, in the message's order.
    pub(super) fn cnp_receivers(&self, receivers: &[AgentId]) -> Vec<usize> {
        receivers.iter().filter_map(|a| self.agent_robot.get(a.0 as usize).copied().flatten()).collect()
    }

    /// Queues a Contract Net message from robot `from` to each of its receivers (`to`, in the
    /// message's order) its radio reaches.
    pub(super) fn send_cnp(&mut self, from: usize, to: &[usize], m: Carried<Message>) {
        let latency = self.scenario.comms.latency;
        for &j in to {
            if !self.hears(from, j) {
                continue;
            }
            if self.transmit_lost() {
                continue;
            }
            self.radio.cnp.push(self.time + latency, j, m.clone());
        }
    }
}
