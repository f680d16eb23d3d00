//! The checks of the `server_bodies` fuzz target (fuzz/fuzz_targets/server_bodies.rs) under
//! plain `cargo test`, on its seeds (fuzz/seeds/server_bodies/) and issue 24's hostile bodies:
//! every body parsed and read as its handler does, called directly; never a panic, and every
//! refusal a 4xx. A crash the fuzzer finds becomes a body in this file.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_cbr::MemoryStore;
use armada_cbr::time::Timestamp;
use armada_mission::team::Team;
use armada_server::api::cases::{AddBody, QueryBody, RateBody, case_of};
use armada_server::api::documents::{
    DocumentBody, ExportBody, TeamBody, exported, imported, team_read, validated,
};
use armada_server::api::plan::{AssembleBody, PlanBody, assemble_input, plan_input};
use armada_server::api::repair::{RepairBody, repair_input};
use armada_server::api::simulate::{SimulateBody, simulate_input};
use armada_server::body::parse;
use armada_server::error::ApiError;
use armada_server::library::Library;
use armada_server::state::EXAMPLE_TEAM;
use serde_json::json;
use std::path::Path;

/// How a body fared as one endpoint's: read, or refused with this status.
fn outcome<T>(what: &str, r: Result<T, ApiError>) -> Result<(), u16> {
    match r {
        Ok(_) => Ok(()),
        Err(e) => {
            assert!(e.status.is_client_error(), "{what}: a {} for input: {}", e.status, e.message);
            serde_json::to_string(&e).unwrap();
            Err(e.status.as_u16())
        }
    }
}

/// The fuzz target's body: `data` as every endpoint's body; how each fared, by endpoint.
fn every_endpoint(data: &[u8], library: &Library, example: &Team) -> Vec<(&'static str, Result<(), u16>)> {
    vec![
        ("plan", outcome("plan", parse::<PlanBody>(data).and_then(|b| plan_input(example, &b)))),
        (
            "assemble",
            outcome("assemble", parse::<AssembleBody>(data).and_then(|b| assemble_input(example, b))),
        ),
        ("simulate", outcome("simulate", parse::<SimulateBody>(data).and_then(|b| simulate_input(&b)))),
        ("repair", outcome("repair", parse::<RepairBody>(data).and_then(repair_input))),
        ("validate", outcome("validate", parse::<DocumentBody>(data).and_then(|b| validated(&b)))),
        ("import", outcome("import", parse::<DocumentBody>(data).and_then(|b| imported(&b)))),
        ("export", outcome("export", parse::<ExportBody>(data).and_then(|b| exported(&b)))),
        ("team", outcome("team", parse::<TeamBody>(data).and_then(|b| team_read(&b)))),
        ("cases", outcome("cases", parse::<AddBody>(data).and_then(|b| case_of(&b, library)))),
        ("query", outcome("query", parse::<QueryBody>(data))),
        ("rate", outcome("rate", parse::<RateBody>(data))),
    ]
}

fn fixtures() -> (Library, Team) {
    let store = MemoryStore::with_builtin(Timestamp(0)).unwrap();
    (Library::take(&store).unwrap(), Team::from_toml(EXAMPLE_TEAM).unwrap())
}

fn deep_cdl() -> String {
    let mut text = String::from("instBP $M from movement(\n");
    for i in 0..2_000 {
        text.push_str(&format!("a{i} = B{i}:DRIVE_W_SPIN(\n"));
    }
    text.push_str(&")".repeat(2_001));
    text.push_str(";\n");
    text
}

#[test]
fn every_seed_of_the_fuzz_target_is_read_or_refused_with_a_4xx() {
    let (library, example) = fixtures();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/server_bodies");
    let mut seeds = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let outcomes = every_endpoint(&data, &library, &example);
        // Each seed is a body of the endpoint its name starts with; all but those that give a
        // document that is no plan (on purpose: the refusal past the parse is fuzzed too) read.
        let endpoint = match name.split('-').next().unwrap() {
            "case" => "cases",
            other => other,
        };
        let read = outcomes.iter().find(|(e, _)| *e == endpoint).map(|(_, r)| *r);
        if !["simulate", "repair", "case-from-plan"].contains(&name.as_str()) {
            assert_eq!(read, Some(Ok(())), "{name}: the {endpoint} body reads");
        }
        seeds += 1;
    }
    assert!(seeds >= 10, "the seeds are in {}", dir.display());
}

#[test]
fn issue_24s_hostile_bodies_are_refused_with_a_4xx_or_read() {
    let (library, example) = fixtures();
    let long_id = "u".repeat(70_000);
    let bodies = [
        json!({ "document": deep_cdl(), "name": "deep.cdl" }).to_string().into_bytes(),
        json!({ "team": format!("[[robot]]\nid = \"{long_id}\"\nvehicle = \"USV\"\nposition = [1.0, 2.0]\n") })
            .to_string()
            .into_bytes(),
        json!({ "request": format!("task 1 \"{}\"\ncoordinate 1.0 2.0\n", "n".repeat(3_900_000)) })
            .to_string()
            .into_bytes(),
        b"[".repeat(2_000),
        b"{\"request\": [1, 2,, }".to_vec(),
        b"\xff\xfe\x00".to_vec(),
    ];
    for data in &bodies {
        let outcomes = every_endpoint(data, &library, &example);
        assert!(outcomes.iter().any(|(_, r)| r.is_err()));
    }
    let deep = every_endpoint(&bodies[0], &library, &example);
    assert!(deep.contains(&("validate", Err(422))) && deep.contains(&("import", Err(422))), "{deep:?}");
}
