//! Every built-in task case runs on the executor: each behaviour and trigger the expert
//! library uses is implemented. (The runtime design's bidder and leader cases take part in
//! Contract Net auctions and need the CNP role; the executor refuses them with that reason.)

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cbr::{Adaptation, CaseKind, RobotSlot, Timestamp, adapt, builtin};
use armada_runtime::{Executor, RuntimeError};

#[test]
fn every_builtin_task_case_runs_and_cnp_cases_say_what_they_need() {
    let cases = builtin::cases(Timestamp(0)).unwrap();
    let mut task_cases = 0;
    for case in &cases {
        let robots = (0..case.mission.robots.len().max(1))
            .map(|i| RobotSlot::at(format!("r{i}"), [100.0 + i as f64, 100.0]))
            .collect();
        let a = Adaptation { task_location: Some([400.0, 400.0]), robots, ..Adaptation::default() };
        let adapted = adapt(case, &a).unwrap_or_else(|e| panic!("{}: {e}", case.id));
        for r in &adapted.mission.robots {
            match (case.kind, Executor::new(&adapted.mission, &r.id, 1)) {
                (CaseKind::Task, Ok(_)) => {}
                (CaseKind::Task, Err(e)) => panic!("case {}: {e}", case.id),
                (_, Err(RuntimeError::Unsupported { reason, .. })) => {
                    assert!(reason.contains("CNP role"), "{}: {reason}", case.id)
                }
                (_, other) => {
                    panic!("case {}: expected the CNP role to be asked for, found {:?}", case.id, other.err())
                }
            }
        }
        task_cases += usize::from(case.kind == CaseKind::Task);
    }
    assert!(task_cases >= 23, "a task case for every task type: {task_cases}");
}
