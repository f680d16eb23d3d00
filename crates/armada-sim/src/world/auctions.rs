//! Auctions as the world follows them: from the Contract Net events the leader and the
//! contractors report (injected, awarded, reallocated, ended), each auction's outcome for the
//! metrics; and the contracts the robots hold now, for the invariant that no task has two.

use super::World;
use super::entities::Status;
use super::outcome::AuctionOutcome;
use armada_runtime::CnpEvent;
use std::collections::BTreeMap;

/// An auction as the world follows it.
#[derive(Debug, Clone)]
pub(super) struct Auction {
    pub outcome: AuctionOutcome,
    /// Whether its initiator has ended it (done or failed).
    pub ended: bool,
}

impl Auction {
    /// An auction the world starts following at `now`: injected, or adopted by a leader that
    /// took over (then its place is not told).
    fn opened(task: u32, name: &str, at: Option<[f64; 2]>, now: f64) -> Auction {
        let outcome = AuctionOutcome {
            task,
            name: name.to_string(),
            at,
            injected: now,
            contractors: Vec::new(),
            reallocated: Vec::new(),
            done: false,
            detail: String::new(),
        };
        Auction { outcome, ended: false }
    }
}

impl World {
    /// Follows an auction from what its leader and contractors tell.
    pub(super) fn follow_auction(&mut self, now: f64, e: &CnpEvent) {
        match e {
            CnpEvent::Injected { task, name, at } => {
                self.auctions.insert(*task, Auction::opened(*task, name, *at, now));
            }
            CnpEvent::Awarded { task, robot, .. } => {
                if let Some(a) = self.auctions.get_mut(task) {
                    a.outcome.contractors.push(robot.clone());
                }
            }
            CnpEvent::Reallocated { task, after, .. } => {
                self.reallocations += 1;
                if let Some(a) = self.auctions.get_mut(task) {
                    a.outcome.reallocated.push(after.clone());
                }
            }
            CnpEvent::Ended { task, done, detail, .. } => {
                if let Some(a) = self.auctions.get_mut(task) {
                    a.outcome.done = *done;
                    a.outcome.detail = detail.clone();
                    a.ended = true;
                }
            }
            CnpEvent::Adopted { task, name, .. } => {
                // A task of the lost leader is followed on; one the world never saw injected
                // starts here.
                if !self.auctions.contains_key(task) {
                    self.auctions.insert(*task, Auction::opened(*task, name, None, now));
                }
            }
            CnpEvent::Won { .. }
            | CnpEvent::TookOver { .. }
            | CnpEvent::HandedOver { .. }
            | CnpEvent::Reneged { .. }
            | CnpEvent::Yielded { .. }
            | CnpEvent::Bid { .. } => {}
        }
    }

    /// The contracts the robots hold now, by task: never more than one robot each (the
    /// invariant the runtime design keeps).
    pub fn contractors(&self) -> BTreeMap<u32, Vec<String>> {
        let mut held: BTreeMap<u32, Vec<String>> = BTreeMap::new();
        let now = armada_runtime::cnp_role::instant(self.time);
        for r in &self.robots {
            if let Some(role) = r.exec.as_ref().and_then(|e| e.cnp_role()) {
                for task in role.contracts(now) {
                    held.entry(task).or_default().push(r.id.to_string());
                }
            } else if r.remote && r.status == Status::Active {
                for &task in &r.remote_report.contracts {
                    held.entry(task).or_default().push(r.id.to_string());
                }
            }
        }
        held
    }

    /// The auctions so far, each with whether it has ended.
    pub fn auctions(&self) -> impl Iterator<Item = (&AuctionOutcome, bool)> {
        self.auctions.values().map(|a| (&a.outcome, a.ended))
    }
}
