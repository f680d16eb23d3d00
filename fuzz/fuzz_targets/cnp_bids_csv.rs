//! Fuzz target: reading bid matrices from CSV, then allocating them both ways. Never a
//! panic; both allocations one-to-one.

#![no_main]

use armada_cnp::{Allocator, BidMatrix, allocate_matrix};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(m) = BidMatrix::from_csv(text) else { return };
    if m.tasks() * m.robots() > 4096 {
        return;
    }
    let cnp = allocate_matrix(&m, Allocator::Cnp);
    let opt = allocate_matrix(&m, Allocator::Optimal);
    assert!(opt.assignments.len() >= cnp.assignments.len());
    for a in [&cnp, &opt] {
        let mut robots: Vec<usize> = a.assignments.iter().map(|x| x.robot).collect();
        robots.sort_unstable();
        robots.dedup();
        assert_eq!(robots.len(), a.assignments.len(), "a robot holds two tasks");
    }
});
