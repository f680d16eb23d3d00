//! Import of MissionLab's own case library, ../shared/missionlab/cbr-demo.cbl: its plans become
//! cases that validate clean, and its decision tree answers queries.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cbr::case::{CaseKind, IndexValue};
use armada_cbr::{Branch, CaseStore, MemoryStore, Query, Timestamp, cbl, render};
use armada_mission::validate_mission;
use armada_mission::value::Value;

fn demo() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/missionlab/cbr-demo.cbl");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn imported() -> cbl::CblImport {
    cbl::import("cbr-demo", &demo(), Timestamp(0)).unwrap()
}

#[test]
fn every_plan_becomes_a_case_that_validates_clean() {
    let lib = imported();
    let ids: Vec<&str> = lib.cases.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(
        ids,
        ["cbr-demo-inspecttask", "cbr-demo-intercepttask", "cbr-demo-observetask", "cbr-demo-eodtask"]
    );
    assert_eq!(lib.levels, ["Task"]);
    assert!(lib.notes.is_empty(), "{:?}", lib.notes);
    for c in &lib.cases {
        assert_eq!(c.kind, CaseKind::Task);
        assert_eq!(c.mission.architecture.as_deref(), Some("AuRA.naval"));
        let d = validate_mission(&c.mission);
        assert!(d.is_empty(), "{}: {d:#?}", c.id);
        let d = c.validate();
        assert!(d.is_empty(), "{}: {d:#?}", c.id);
    }
}

#[test]
fn the_trees_paths_and_other_features_become_the_index_in_armadas_vocabulary() {
    let lib = imported();
    let index: Vec<String> = lib.cases[2].index.iter().map(|(k, v)| format!("{k}={v}")).collect();
    assert_eq!(
        index,
        [
            "ENVIRONMENT=UNDERWATER",
            "HandlesEnemy=True",
            "Localization=UseMaps",
            "NumberOfRobots=1",
            "Task=ObserveTask"
        ]
    );
    assert_eq!(lib.cases[0].index["ENVIRONMENT"], IndexValue::symbol("SURFACE"));
    assert_eq!(lib.cases[0].index["NumberOfRobots"], IndexValue::Number(1.0));
}

#[test]
fn operators_become_states_and_effects_transitions() {
    let lib = imported();
    let fsa = &lib.cases[1].mission.robots[0].fsa;
    let lines: Vec<String> = fsa
        .transitions
        .iter()
        .map(|t| {
            let params: Vec<String> = t.params.iter().map(|(k, v)| format!("{k}={v}")).collect();
            format!("{} -{}({})-> {}", t.from, t.trigger, params.join(", "), t.to)
        })
        .collect();
    assert_eq!(
        lines,
        [
            "Start -Immediate()-> State1",
            "State1 -Notified(notify_message=\"Intercept.\")-> State2",
            "State2 -Near(Distance=25, Objects=\"Enemies\")-> State3",
            "State3 -MessageSent()-> State4",
        ]
    );
    let intercept = fsa.state("State2").unwrap();
    assert_eq!(intercept.behavior, "Intercept");
    assert_eq!(intercept.params["intercept_gain"], Value::Float(1.0));
    assert_eq!(intercept.editor.source.as_deref(), Some("$AN_2358"));
    assert_eq!(fsa.state("State3").unwrap().params["notify_message"], Value::Text("Enemy stop.".into()));
    // The EOD plan: the TerminateObject operator, and MoveAway's two object classes.
    let eod = &lib.cases[3].mission.robots[0].fsa;
    assert_eq!(eod.state("State5").unwrap().params["Object"], Value::Text("Mine".into()));
    assert_eq!(eod.state("State7").unwrap().params["Objects"], Value::Text("Mines | Friendly_Robots".into()));
    assert_eq!(
        eod.transitions[0].to, "State1",
        "the start goes to the operator with the Immediate precondition"
    );
}

#[test]
fn the_imported_tree_answers_queries() {
    let mut s = MemoryStore::new();
    s.insert_all(imported().cases).unwrap();
    let ask = |pairs: &[&str], n: usize| {
        let q = Query::from_pairs(Some(CaseKind::Task), pairs.iter().copied()).unwrap();
        let found = s.retrieve(&q, n);
        assert_eq!(found, s.index().retrieve_by_scan(&q, n));
        found
    };
    let found = ask(&["Task=InterceptTask"], 1);
    assert_eq!((found[0].case_id.as_str(), &found[0].branch), ("cbr-demo-intercepttask", &Branch::Exact));
    let found = ask(&["Task=ObserveTask", "Environment=Underwater"], 1);
    assert_eq!((found[0].case_id.as_str(), &found[0].branch), ("cbr-demo-observetask", &Branch::Exact));
    // No underwater intercept: the walk keeps the task and takes the nearest environment.
    let found = ask(&["Task=InterceptTask", "ENVIRONMENT=UNDERWATER"], 2);
    assert_eq!(found[0].case_id, "cbr-demo-intercepttask");
    assert_eq!(found[0].branch, Branch::Nearest { at: "ENVIRONMENT".into() });
    // No track branch at all: the walk backtracks, and the underwater case is nearest.
    let q = Query::from_pairs(
        Some(CaseKind::Task),
        ["Task=TrackTask", "ENVIRONMENT=UNDERWATER", "NumberOfRobots=1"],
    )
    .unwrap();
    insta::assert_snapshot!(
        "cbr_demo_track_underwater",
        format!("query {}\n{}", q.describe(), render::matches(&s.retrieve(&q, 4)))
    );
}
