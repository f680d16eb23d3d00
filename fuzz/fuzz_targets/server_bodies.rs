//! Fuzz target: the JSON bodies of armada serve's endpoints, each parsed as the handlers parse
//! it (armada-server's `body::parse`) and then read and checked as they do (`plan_input`,
//! `assemble_input`, `simulate_input`, `repair_input`, `validated`, `imported`, `exported`,
//! `team_read`, `case_of`), called directly, no sockets; planning and rehearsals are left out
//! (their inputs are what is fuzzed here). Never a panic, and every refusal a client can meet
//! is a 4xx (a 5xx says the server failed, never the input) whose JSON can be written.

#![no_main]

use armada_cbr::MemoryStore;
use armada_cbr::time::Timestamp;
use armada_mission::team::Team;
use armada_server::api::cases::{AddBody, QueryBody, RateBody, case_of};
use armada_server::api::documents::{DocumentBody, ExportBody, TeamBody, exported, imported, team_read, validated};
use armada_server::api::plan::{AssembleBody, PlanBody, assemble_input, plan_input};
use armada_server::api::repair::{RepairBody, repair_input};
use armada_server::api::simulate::{SimulateBody, simulate_input};
use armada_server::body::parse;
use armada_server::error::ApiError;
use armada_server::library::Library;
use armada_server::state::EXAMPLE_TEAM;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

/// The built-in case library and the example team, made once.
fn fixtures() -> &'static (Library, Team) {
    static FIXTURES: OnceLock<(Library, Team)> = OnceLock::new();
    FIXTURES.get_or_init(|| {
        // The built-in cases and examples/team.toml, compiled in and read by the crates'
        // own tests: a failure here is a broken build, not a find.
        let store = MemoryStore::with_builtin(Timestamp(0)).expect("the built-in cases read");
        let library = Library::take(&store).expect("a memory store copies");
        let team = Team::from_toml(EXAMPLE_TEAM).expect("examples/team.toml reads");
        (library, team)
    })
}

/// A refusal is the client's (4xx), and its JSON can be written.
fn check<T>(what: &str, r: Result<T, ApiError>) {
    if let Err(e) = r {
        assert!(e.status.is_client_error(), "{what}: a {} for input: {}", e.status, e.message);
        serde_json::to_string(&e).expect("an error's JSON");
    }
}

fuzz_target!(|data: &[u8]| {
    let (library, example) = fixtures();
    check("plan", parse::<PlanBody>(data).and_then(|b| plan_input(example, &b)));
    check("assemble", parse::<AssembleBody>(data).and_then(|b| assemble_input(example, b)));
    check("simulate", parse::<SimulateBody>(data).and_then(|b| simulate_input(&b)));
    check("repair", parse::<RepairBody>(data).and_then(repair_input));
    check("validate", parse::<DocumentBody>(data).and_then(|b| validated(&b)));
    check("import", parse::<DocumentBody>(data).and_then(|b| imported(&b)));
    check("export", parse::<ExportBody>(data).and_then(|b| exported(&b)));
    check("team", parse::<TeamBody>(data).and_then(|b| team_read(&b)));
    check("cases", parse::<AddBody>(data).and_then(|b| case_of(&b, library)));
    check("query", parse::<QueryBody>(data));
    check("rate", parse::<RateBody>(data));
});
