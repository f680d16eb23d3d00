//! Fuzz target: random operation sequences (deliver, drop, duplicate, advance time, crash,
//! restart, complete, renege, cancel) against the CNP initiators and participants. Panics on
//! the first broken invariant: two contractors for a task, a robot with two tasks, an ended
//! task whose outcome changes, a task that never ends.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|ops: &[u8]| {
    if let Err(violation) = armada_cnp::harness::run_ops(ops) {
        panic!("{violation}");
    }
});
