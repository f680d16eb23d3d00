//! The built-in expert library (`cases/` at the repository root): every file reads, every FSA
//! validates clean with `armada_mission::validate_mission`, every task type and runtime mission
//! type has its case, and the runtime cases keep the shape of MissionLab's CDL files.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cbr::case::{Case, CaseKind, IndexValue};
use armada_cbr::{Timestamp, builtin};
use armada_mission::fsa::Fsa;
use armada_mission::validate_mission;
use armada_mission::vocabulary::vocabulary;
use std::collections::BTreeSet;
use std::path::PathBuf;

fn cases_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases"))
}

fn missionlab(file: &str) -> String {
    let path = format!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/missionlab/{}"), file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn library() -> Vec<Case> {
    builtin::cases(Timestamp(0)).unwrap()
}

#[test]
fn every_file_in_cases_reads_and_validates_clean() {
    let mut names: Vec<String> = std::fs::read_dir(cases_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.iter().all(|n| n.ends_with(".toml")), "only case files in cases/: {names:?}");
    for name in &names {
        let text = std::fs::read_to_string(cases_dir().join(name)).unwrap();
        let case = Case::from_toml(&text, Timestamp(0)).unwrap_or_else(|e| panic!("cases/{name}:{e}"));
        assert_eq!(format!("{}.toml", case.id), *name, "a case file is named for its id");
        let mission_diagnostics = validate_mission(&case.mission);
        assert!(mission_diagnostics.is_empty(), "cases/{name}: {mission_diagnostics:#?}");
        let diagnostics = case.validate();
        assert!(diagnostics.is_empty(), "cases/{name}: {diagnostics:#?}");
        assert_eq!(case.mission.name, case.id, "cases/{name}: the mission is named for the case");
    }
    // The compiled-in library is exactly the directory.
    let compiled: Vec<String> = builtin::files().iter().map(|(n, _)| n.to_string()).collect();
    assert_eq!(compiled, names);
}

#[test]
fn every_task_type_of_the_vocabulary_has_a_task_case() {
    let lib = library();
    let covered: BTreeSet<&str> = lib
        .iter()
        .filter(|c| c.kind == CaseKind::Task)
        .filter_map(|c| c.index.get("Task").and_then(IndexValue::as_symbol))
        .collect();
    let missing: Vec<&str> =
        vocabulary().task.iter().map(|t| t.name.as_str()).filter(|t| !covered.contains(t)).collect();
    assert!(missing.is_empty(), "task types without a case: {missing:?}");
}

#[test]
fn variants_differ_by_environment_or_stealth() {
    let lib = library();
    for task in ["InterceptTask", "TrackTask", "ObserveTask", "InspectTask", "EODTask", "MineOceanTask"] {
        let variants: Vec<&Case> =
            lib.iter().filter(|c| c.index.get("Task") == Some(&IndexValue::symbol(task))).collect();
        assert!(variants.len() >= 2, "{task} has variants");
        let keys: BTreeSet<String> = variants
            .iter()
            .map(|c| format!("{:?}/{:?}", c.index.get("ENVIRONMENT"), c.index.get("MISSION_STEALTHINESS")))
            .collect();
        assert_eq!(keys.len(), variants.len(), "{task}: each variant has its own environment or stealth");
    }
}

#[test]
fn every_runtime_mission_type_has_a_leader_and_there_is_one_bidder() {
    let lib = library();
    for mt in &vocabulary().mission_type {
        let leaders: Vec<&str> = lib
            .iter()
            .filter(|c| {
                c.kind == CaseKind::RuntimeLeader
                    && c.index.get("MISSION") == Some(&IndexValue::symbol(&mt.name))
            })
            .map(|c| c.id.as_str())
            .collect();
        assert_eq!(leaders.len(), 1, "{}: {leaders:?}", mt.name);
    }
    let bidders: Vec<&Case> = lib.iter().filter(|c| c.kind == CaseKind::RuntimeBidder).collect();
    assert_eq!(bidders.len(), 1);
    assert_eq!(
        bidders[0].index.get("MISSION"),
        Some(&IndexValue::Any),
        "the bidder serves every mission type"
    );
}

/// Every transition of the CDL FSA is in the case's FSA, between the states that came from
/// the same CDL states (the case keeps each CDL state's name as its editor source). With
/// `deploys`, the case goes from its start to a deployment (GoTo, then AtGoal) before the
/// state the CDL's start leads to: the one difference the paper allows between bidders.
fn assert_keeps_cdl_shape(what: &str, cdl: &Fsa, ours: &Fsa, deploys: bool) {
    assert_keeps_cdl_shape_but(what, cdl, ours, deploys, &[]);
}

/// As [`assert_keeps_cdl_shape`], but the CDL transitions named in `redirected` (from the state
/// of that source, on that trigger) may lead elsewhere in ours: an amendment the case's notes
/// explain.
fn assert_keeps_cdl_shape_but(what: &str, cdl: &Fsa, ours: &Fsa, deploys: bool, redirected: &[(&str, &str)]) {
    let source_of =
        |fsa: &Fsa, id: &str| fsa.state(id).and_then(|s| s.editor.source.clone()).unwrap_or_default();
    for t in &cdl.transitions {
        let (from, to) = (source_of(cdl, &t.from), source_of(cdl, &t.to));
        let via_deployment = deploys
            && t.from == cdl.start
            && ours.transitions.iter().any(|u| {
                u.from == ours.start
                    && u.trigger == "Immediate"
                    && ours.state(&u.to).is_some_and(|d| d.behavior == "GoTo")
                    && ours
                        .transitions
                        .iter()
                        .any(|v| v.from == u.to && v.trigger == "AtGoal" && source_of(ours, &v.to) == to)
            });
        let redirect = redirected.contains(&(from.as_str(), t.trigger.as_str()))
            && ours
                .transitions
                .iter()
                .any(|u| u.trigger == t.trigger && u.params == t.params && source_of(ours, &u.from) == from);
        let found = via_deployment
            || redirect
            || ours.transitions.iter().any(|u| {
                u.trigger == t.trigger
                    && u.params == t.params
                    && source_of(ours, &u.from) == from
                    && source_of(ours, &u.to) == to
            });
        assert!(found, "{what}: the CDL transition {from} -{}-> {to} {:?} is missing", t.trigger, t.params);
    }
    for s in &cdl.states {
        let source = s.editor.source.clone().unwrap_or_default();
        let ours_state = ours.states.iter().find(|o| o.editor.source.as_deref() == Some(source.as_str()));
        let ours_state = ours_state.unwrap_or_else(|| panic!("{what}: the CDL state {source} is missing"));
        assert_eq!(ours_state.behavior, s.behavior, "{what}: state {source}");
        assert_eq!(ours_state.params, s.params, "{what}: state {source}");
    }
}

#[test]
fn the_bidder_is_missionlabs_bidder_with_its_won_task_sub_fsa() {
    let lib = library();
    let bidder = lib.iter().find(|c| c.kind == CaseKind::RuntimeBidder).unwrap();
    let cdl = armada_mission::cdl::import("bidder", &missionlab("sample-type-I-bidder.cdl")).unwrap();
    assert_keeps_cdl_shape("bidder", &cdl.robots[0].fsa, &bidder.mission.robots[0].fsa, true);
    let sub = armada_mission::cdl::import("sub", &missionlab("subfsa_run_won_task.cdl")).unwrap();
    let (_, sub_fsa) = sub.sub_fsas.iter().next().unwrap();
    assert_keeps_cdl_shape(
        "CNP_ExecuteWonTask",
        sub_fsa,
        &bidder.mission.sub_fsas["CNP_ExecuteWonTask"],
        false,
    );
    let exec =
        bidder.mission.robots[0].fsa.states.iter().find(|s| s.behavior == "CNP_ExecuteWonTask").unwrap();
    assert_eq!(exec.run.as_deref(), Some("CNP_ExecuteWonTask"));
}

#[test]
fn the_nmc_leader_is_robot_1_of_missionlabs_nmc_mission() {
    let lib = library();
    let leader = lib.iter().find(|c| c.id == "leader-nmc").unwrap();
    let cdl = armada_mission::cdl::import("nmc", &missionlab("sample-type-I-nmc.cdl")).unwrap();
    let robot1 = cdl
        .robots
        .iter()
        .find(|r| r.fsa.states.iter().any(|s| s.behavior == "CNP_InjectTask"))
        .expect("the NMC mission has a leader");
    // Fig. 12 ends the mission when no mine is in view; ours looks on until the survey is
    // reported complete (the case's notes say why).
    let check = leader.mission.robots[0].fsa.state("Check").and_then(|s| s.editor.source.clone()).unwrap();
    assert_keeps_cdl_shape_but(
        "leader-nmc",
        &robot1.fsa,
        &leader.mission.robots[0].fsa,
        true,
        &[(check.as_str(), "NotDetected")],
    );
}
