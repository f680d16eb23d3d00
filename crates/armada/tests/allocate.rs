//! `armada allocate` run on bid matrices under tests/data/allocate: exact stdout, stderr and
//! exit status for both allocators, the JSON form, and bad CSV (exit 2, naming file, line and
//! column).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::process::Command;

/// Runs armada in this crate's directory: (exit status, stdout, stderr).
fn armada(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

const DATA: &str = "tests/data/allocate";

fn file(name: &str) -> String {
    format!("{DATA}/{name}")
}

#[test]
fn cnp_allocates_in_task_order_and_prints_each_award() {
    let (code, out, err) = armada(&["allocate", "--bids", &file("paper.csv")]);
    assert_eq!((code, err.as_str()), (0, ""));
    assert_eq!(
        out,
        "task 0 -> robot 1 (bid 0.9)\n\
         task 1 -> robot 0 (bid 0.8)\n\
         task 2 -> robot 2 (bid 0.4)\n\
         total 2.1 (3 of 3 tasks allocated by cnp)\n"
    );
}

#[test]
fn the_json_form_lists_assignments_unassigned_and_total() {
    let (code, out, err) = armada(&["allocate", "--bids", &file("paper.csv"), "--json"]);
    assert_eq!((code, err.as_str()), (0, ""));
    assert_eq!(
        out,
        r#"{
  "assignments": [
    {"task": 0, "robot": 1, "bid": 0.9},
    {"task": 1, "robot": 0, "bid": 0.8},
    {"task": 2, "robot": 2, "bid": 0.4}
  ],
  "unassigned": [],
  "total": 2.1
}
"#
    );
}

#[test]
fn ties_go_to_the_lower_column() {
    let (code, out, _) = armada(&["allocate", "--bids", &file("ties.csv"), "--json"]);
    assert_eq!(code, 0);
    assert!(out.contains(r#"{"task": 0, "robot": 0, "bid": 0.7}"#), "{out}");
}

#[test]
fn an_unassigned_task_exits_3_with_the_reason_on_stderr() {
    let (code, out, err) = armada(&["allocate", "--bids", &file("greedy.csv")]);
    assert_eq!(code, 3);
    assert_eq!(
        out,
        "task 0 -> robot 0 (bid 0.9)\n\
         task 1: unassigned (no robot bids above 0 (1 of 2 hold earlier tasks))\n\
         total 0.9 (1 of 2 tasks allocated by cnp)\n"
    );
    assert_eq!(
        err,
        "armada: tests/data/allocate/greedy.csv: task 1 is unassigned: no robot bids above 0 (1 of 2 hold earlier tasks)\n"
    );
    let (code, out, _) = armada(&["allocate", "--bids", &file("greedy.csv"), "--json"]);
    assert_eq!(code, 3);
    assert_eq!(
        out,
        "{\n  \"assignments\": [\n    {\"task\": 0, \"robot\": 0, \"bid\": 0.9}\n  ],\n  \"unassigned\": [1],\n  \"total\": 0.9\n}\n"
    );
}

#[test]
fn optimal_allocates_the_most_tasks_then_the_largest_total() {
    let (code, out, err) = armada(&["allocate", "--bids", &file("greedy.csv"), "--allocator", "optimal"]);
    assert_eq!((code, err.as_str()), (0, ""));
    assert_eq!(
        out,
        "task 0 -> robot 1 (bid 0.8)\n\
         task 1 -> robot 0 (bid 0.5)\n\
         total 1.3 (2 of 2 tasks allocated by optimal)\n"
    );
    // More tasks than robots: the task left out is named.
    let (code, out, err) =
        armada(&["allocate", "--bids", &file("more-tasks.csv"), "--allocator", "optimal", "--json"]);
    assert_eq!(code, 3);
    assert_eq!(
        out,
        "{\n  \"assignments\": [\n    {\"task\": 0, \"robot\": 1, \"bid\": 0.6},\n    {\"task\": 2, \"robot\": 0, \"bid\": 0.9}\n  ],\n  \"unassigned\": [1],\n  \"total\": 1.5\n}\n"
    );
    assert_eq!(
        err,
        "armada: tests/data/allocate/more-tasks.csv: task 1 is unassigned: the 2 robots that bid are needed for other tasks to allocate the most tasks\n"
    );
}

#[test]
fn bad_csv_exits_2_naming_file_line_and_column() {
    let cases = [
        ("bad-cell.csv", "2:6: expected a bid from 0 to 1, found `abc`"),
        ("ragged.csv", "2:9: expected 2 bids as on line 1, found more"),
        ("out-of-range.csv", "1:5: expected a bid from 0 to 1, found 1.5"),
    ];
    for (name, what) in cases {
        let (code, out, err) = armada(&["allocate", "--bids", &file(name)]);
        assert_eq!(code, 2, "{name}");
        assert_eq!(out, "");
        assert_eq!(err, format!("armada: tests/data/allocate/{name}:{what}\n"));
    }
    let (code, _, err) = armada(&["allocate", "--bids", &file("missing.csv")]);
    assert_eq!(code, 2);
    assert_eq!(err, "armada: tests/data/allocate/missing.csv: cannot read: no such file\n");
}

#[test]
fn an_unknown_allocator_is_refused() {
    let (code, _, err) = armada(&["allocate", "--bids", &file("paper.csv"), "--allocator", "greedy"]);
    assert_eq!(code, 2);
    assert!(err.contains("invalid value 'greedy'"), "{err}");
}
