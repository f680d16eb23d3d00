//! The JSON API on a real listener (port 0), as a client sees it: every endpoint's good path,
//! and bad, oversized and hostile input answered with a JSON 4xx that names the field; the
//! token and the loopback rule; the case store under concurrent writes; repair, with its
//! complaints (a zone among them); a plan and a repair that answer while another request holds
//! the case store's lock (they read the server's copy of the library).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

mod support;

use armada_cbr::case::{Case, Rating, Verdict};
use armada_cbr::{CaseIndex, CaseStore, CaseSummary, Match, Query, StoreError, Timestamp};
use serde_json::{Value, json};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use support::{Server, example, raw, request};

fn shore_patrol() -> Value {
    json!(example("shore-patrol.feature.data"))
}

/// A request with one task no robot of the example team can take: airborne, stealthy, with SAR.
fn impossible() -> Value {
    json!(
        "overlay shore_ovl\ncnp CNP_MODE_PREMISSION\n\
task 1 \"SARTask\"\ncoordinate 300.00 500.00\n\
task-constraints 1 3 \"SARTask\"\n\
task-constraint 0 0.00 4 0 \"ENVIRONMENT\"\noption 0 \"AIR\"\noption 1 \"SURFACE\"\noption 2 \"UNDERWATER\"\noption 3 \"GROUND\"\n\
task-constraint 1 0.00 2 0 \"MISSION_STEALTHINESS\"\noption 0 \"STEALTHY\"\noption 1 \"NOT_STEALTHY\"\n\
task-constraint 5 0.00 2 0 \"SAR\"\noption 0 \"True\"\noption 1 \"False\"\n"
    )
}

fn assert_error(r: &support::Response, status: u16, field: Option<&str>) -> Value {
    assert_eq!(r.status, status, "{}", r.text());
    assert!(r.header("content-type").unwrap_or("").starts_with("application/json"), "{:?}", r.headers);
    let v = r.json();
    assert_eq!(v["status"], status);
    assert!(v["message"].as_str().is_some_and(|m| !m.is_empty()), "{v}");
    assert_eq!(v["field"].as_str(), field, "{v}");
    v
}

#[test]
fn the_reference_endpoints_describe_what_the_page_builds_from() {
    let s = Server::start();
    let info = s.get("/api/info").json();
    assert_eq!(info["cases"], 39);
    assert_eq!(info["token_required"], false);
    let v = s.get("/api/vocabulary").json();
    assert!(v["task"].as_array().unwrap().iter().any(|t| t["name"] == "InterceptTask"));
    let p = s.get("/api/primitives").json();
    assert!(p["behaviors"].as_array().unwrap().iter().any(|b| b["name"] == "GoTo"));
    let maps = s.get("/api/maps").json();
    assert_eq!(maps["maps"].as_array().unwrap().len(), 2);
    let shore = s.get("/api/maps/shore_ovl").json();
    assert_eq!(shore["name"], "shore");
    assert_eq!(shore["map"]["width"], 800.0);
    let sea = s.get("/api/maps/sea-mines").json();
    assert_eq!(sea["mines"].as_array().unwrap().len(), 9);
    let e = assert_error(&s.get("/api/maps/shroe"), 404, None);
    assert!(e["message"].as_str().unwrap().contains("did you mean \"shore\"?"), "{e}");
    let worlds = s.get("/api/worlds").json();
    let names: Vec<&str> =
        worlds["worlds"].as_array().unwrap().iter().map(|w| w["mission_type"].as_str().unwrap()).collect();
    assert_eq!(names, ["nmc", "intercept", "track", "inspect"]);
    assert_eq!(s.get("/api/team/example").json()["robot"].as_array().unwrap().len(), 8);
    let page = s.get("/");
    assert_eq!(page.status, 200);
    assert!(page.text().contains("<svg id=\"pre-map-svg\""));
    assert_eq!(s.get("/js/app.js").status, 200);
    assert_eq!(s.get("/nothing-here").status, 404);
}

#[test]
fn a_plan_from_feature_data_allocates_every_task_and_is_the_cli_plan_document() {
    let s = Server::start();
    let r = s.post("/api/plan", &json!({ "request": shore_patrol() }));
    assert_eq!(r.status, 200, "{}", r.text());
    let plan = r.json();
    assert_eq!(plan["kind"], "plan");
    assert_eq!(plan["status"], "ok");
    let assignments: Vec<(String, String)> = plan["assignments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| (a["task"].as_str().unwrap().to_string(), a["robot"].as_str().unwrap().to_string()))
        .collect();
    assert_eq!(assignments.len(), 7);
    assert_eq!(assignments[0], ("InterceptTask".to_string(), "usv1".to_string()));
    for a in plan["assignments"].as_array().unwrap() {
        assert!(a["bid"].as_f64().unwrap() > 0.0 && !a["why"].as_str().unwrap().is_empty());
    }
    // The same request as JSON, with the team given as its file's text, plans the same.
    let again = s.post(
        "/api/plan",
        &json!({ "request": plan["request"], "team": example("team.toml"), "allocator": "cnp" }),
    );
    assert_eq!(again.status, 200, "{}", again.text());
    assert_eq!(again.json()["assignments"], plan["assignments"]);
    // The optimal allocator and the hybrid design.
    let opt = s.post("/api/plan", &json!({ "request": shore_patrol(), "allocator": "optimal" })).json();
    assert_eq!(opt["allocator"], "optimal");
    let hybrid = s.post("/api/plan", &json!({ "request": shore_patrol(), "hybrid": true })).json();
    assert_eq!(hybrid["design"], "hybrid");
}

#[test]
fn a_plan_that_cannot_be_made_says_why_and_what_would_fix_it() {
    let s = Server::start();
    let r = s.post("/api/plan", &json!({ "request": impossible() }));
    assert_eq!(r.status, 200, "{}", r.text());
    let plan = r.json();
    assert_eq!(plan["status"], "failed");
    let f = &plan["failures"][0];
    assert_eq!(f["task_id"], 1);
    assert!(!f["reason"].as_str().unwrap().is_empty());
    assert!(!f["fixes"].as_array().unwrap().is_empty(), "{f}");
}

#[test]
fn bad_bodies_get_a_json_4xx_naming_the_field() {
    let s = Server::start();
    // Not JSON.
    let r = request(
        s.addr,
        "POST",
        "/api/plan",
        &[("Content-Type", "application/json")],
        Some(b"{\"request\": "),
    );
    let v = assert_error(&r, 400, Some("request"));
    assert_eq!(v["line"], 1);
    // Not declared JSON.
    let r = request(s.addr, "POST", "/api/plan", &[("Content-Type", "text/plain")], Some(b"{}"));
    assert_error(&r, 415, None);
    let r = request(s.addr, "POST", "/api/plan", &[], Some(b"{}"));
    assert_error(&r, 415, None);
    // A field missing, unknown, or of the wrong type.
    assert_error(&s.post("/api/plan", &json!({})), 400, Some("request"));
    assert_error(&s.post("/api/plan", &json!({"request": shore_patrol(), "tem": {}})), 400, Some("tem"));
    assert_error(
        &s.post("/api/plan", &json!({"request": shore_patrol(), "allocator": "best"})),
        400,
        Some("allocator"),
    );
    assert_error(&s.post("/api/plan", &json!({"request": 7})), 422, Some("request"));
    // A request that does not parse names its line and column.
    let v = assert_error(
        &s.post("/api/plan", &json!({"request": "overlay shore_ovl\ntask x \"InterceptTask\"\n"})),
        422,
        Some("request"),
    );
    assert_eq!((v["line"].as_u64(), v["column"].as_u64()), (Some(2), Some(6)));
    // A team with a robot at fault.
    let team = json!({"robot": [{"id": "a", "vehicle": "USV", "position": [1, 2], "fuel": 1.5}]});
    let v = assert_error(
        &s.post("/api/plan", &json!({"request": shore_patrol(), "team": team})),
        422,
        Some("team"),
    );
    assert!(v["message"].as_str().unwrap().contains("robot \"a\""), "{v}");
    let team = json!({"robot": [{"id": "a", "vehicle": "BOAT", "position": [1, 2]}]});
    assert_error(
        &s.post("/api/plan", &json!({"request": shore_patrol(), "team": team})),
        422,
        Some("team.robot[0].vehicle"),
    );
    // A request that reads but is not valid lists every diagnostic.
    let mut req = s.post("/api/plan", &json!({ "request": shore_patrol() })).json()["request"].clone();
    req["tasks"][1]["id"] = req["tasks"][0]["id"].clone();
    let v = assert_error(&s.post("/api/plan", &json!({"request": req})), 422, Some("request"));
    assert!(!v["diagnostics"].as_array().unwrap().is_empty());
    // Unknown paths and methods under /api are JSON too.
    assert_error(&s.get("/api/plans/42"), 404, None);
    assert_error(&s.get("/api"), 404, None);
    assert_error(&request(s.addr, "DELETE", "/api/plan", &[], None), 405, None);
}

#[test]
fn oversized_bodies_are_refused_before_they_are_read() {
    let s = Server::start_with(|mut c| {
        c.body_limit = 64 * 1024;
        c
    });
    let big = format!("{{\"request\": \"{}\"}}", "x".repeat(100 * 1024));
    let r =
        request(s.addr, "POST", "/api/plan", &[("Content-Type", "application/json")], Some(big.as_bytes()));
    let v = assert_error(&r, 413, None);
    assert!(v["message"].as_str().unwrap().contains("at most 65536 bytes"), "{v}");
    // A body that does not say its length is cut off at the limit too.
    let head = format!(
        "POST /api/plan HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n",
        s.addr
    );
    let mut chunks = Vec::new();
    for _ in 0..40 {
        let piece = "y".repeat(4096);
        chunks.extend_from_slice(format!("{:x}\r\n{piece}\r\n", piece.len()).as_bytes());
    }
    chunks.extend_from_slice(b"0\r\n\r\n");
    let r = raw(s.addr, head.as_bytes(), &chunks);
    assert_error(&r, 413, None);
    // The server is still there.
    assert_eq!(s.get("/api/info").status, 200);
}

#[test]
fn no_input_brings_the_server_down() {
    let s = Server::start();
    let valid = json!({ "request": shore_patrol() }).to_string();
    let mut bodies: Vec<Vec<u8>> = Vec::new();
    for cut in [1, 10, 100, valid.len() / 2, valid.len() - 1] {
        bodies.push(valid.as_bytes()[..cut].to_vec());
    }
    bodies.push(b"[".repeat(10_000));
    bodies.push(b"\xff\xfe\x00garbage".to_vec());
    bodies.push(b"null".to_vec());
    bodies.push(br#"{"request": {"kind": "request", "version": 99}}"#.to_vec());
    bodies.push(br#"{"plan": {"kind": "plan"}, "seed": -1}"#.to_vec());
    bodies.push(br#"{"plan": "kind = \"plan\"\nversion = 1\n"}"#.to_vec());
    bodies.push(br#"{"mission_type": "nmc", "deploy": {"usv1": [1e308, 1e308]}}"#.to_vec());
    bodies.push(br#"{"document": "robot = 5", "name": "x.toml"}"#.to_vec());
    bodies.push(
        br#"{"request": {"tasks": [{"id": 1, "name": "InterceptTask", "location": [1e308, 0]}]}}"#.to_vec(),
    );
    bodies.push(br#"{"request": {"tasks": []}, "team": {"robot": [{"id": "a", "vehicle": "USV", "position": [-1e300, 5]}]}}"#.to_vec());
    bodies.push(br#"{"document": "bindArch AuRA.naval; instBP 1 x", "name": "x.cdl"}"#.to_vec());
    bodies.push(br#"{"features": {"ENVIRONMENT": [1, 2]}, "top": 0}"#.to_vec());
    bodies.push(br#"{"plan": {"kind": "plan"}, "complaints": ["zone:1,1;nan,2;3,3"], "apply": 0}"#.to_vec());
    for path in [
        "/api/plan",
        "/api/assemble",
        "/api/simulate",
        "/api/repair",
        "/api/validate",
        "/api/export",
        "/api/import",
        "/api/cases",
        "/api/cases/query",
        "/api/team",
    ] {
        for b in &bodies {
            let r = request(s.addr, "POST", path, &[("Content-Type", "application/json")], Some(b));
            assert!(
                (400..500).contains(&r.status),
                "{path} {:?}: {} {}",
                String::from_utf8_lossy(&b[..b.len().min(60)]),
                r.status,
                r.text()
            );
            assert!(r.json()["message"].is_string());
        }
    }
    assert_eq!(s.get("/api/info").status, 200);
}

#[test]
fn assemble_builds_the_runtime_design_and_names_what_is_wrong() {
    let s = Server::start();
    for mt in ["nmc", "intercept", "track", "inspect"] {
        let r = s.post("/api/assemble", &json!({ "mission_type": mt }));
        assert_eq!(r.status, 200, "{mt}: {}", r.text());
        let p = r.json();
        assert_eq!(p["design"], "runtime");
        assert_eq!(p["mission_type"], mt);
        assert_eq!(p["provenance"]["leader"]["role"], "leader");
    }
    let r = s.post(
        "/api/assemble",
        &json!({ "mission_type": "intercept", "deploy": {"usv1": [400, 300]}, "globals": {"MaxVelocity": 8, "Aggressiveness": 0.7} }),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["globals"]["MaxVelocity"], 8);
    assert_error(&s.post("/api/assemble", &json!({ "mission_type": "patrol" })), 422, Some("mission_type"));
    assert_error(
        &s.post("/api/assemble", &json!({ "mission_type": "nmc", "deploy": {"usv9": [1, 2]} })),
        422,
        Some("deploy"),
    );
    let v = assert_error(
        &s.post("/api/assemble", &json!({ "mission_type": "nmc", "globals": {"Aggressiveness": 7} })),
        422,
        Some("globals.Aggressiveness"),
    );
    assert!(v["message"].as_str().unwrap().contains("expected"), "{v}");
    assert_error(
        &s.post("/api/assemble", &json!({ "mission_type": "nmc", "team": {"robot": []} })),
        422,
        Some("team"),
    );
}

#[test]
fn a_rehearsal_plays_back_with_frames_events_and_metrics() {
    let s = Server::start();
    let plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    let r = s.post("/api/simulate", &json!({ "plan": plan }));
    assert_eq!(r.status, 200, "{}", r.text());
    let reh = r.json();
    assert_eq!(reh["metrics"]["success"], true, "{}", reh["metrics"]);
    assert_eq!(reh["metrics"]["tasks_done"], 7);
    let frames = reh["frames"].as_array().unwrap();
    assert!(frames.len() > 10);
    assert_eq!(frames[0]["t"], 0.0);
    assert_eq!(frames.last().unwrap()["t"], reh["metrics"]["time"]);
    assert_eq!(frames[0]["robots"].as_array().unwrap().len(), reh["robots"].as_array().unwrap().len());
    assert!(!reh["events"].as_array().unwrap().is_empty());
    assert!(!reh["states"].as_array().unwrap().is_empty());
    // Same plan and seed, same rehearsal.
    let again = s.post("/api/simulate", &json!({ "plan": plan })).json();
    assert_eq!(again["frames"], reh["frames"]);
    // A fault given before the run strikes in it.
    let faulted = s
        .post(
            "/api/simulate",
            &json!({ "plan": plan, "faults": [{"robot": "uuv1", "kind": "drive", "at": 5}] }),
        )
        .json();
    assert!(
        faulted["events"].as_array().unwrap().iter().any(|e| e["what"] == "fault: uuv1 drive"),
        "{}",
        faulted["events"]
    );
    // Bad faults and limits are named.
    assert_error(
        &s.post(
            "/api/simulate",
            &json!({ "plan": plan, "faults": [{"robot": "uuv1", "kind": "melt", "at": 5}] }),
        ),
        422,
        Some("faults[0].kind"),
    );
    assert_error(
        &s.post(
            "/api/simulate",
            &json!({ "plan": plan, "faults": [{"robot": "nobody", "kind": "drive", "at": 5}] }),
        ),
        422,
        Some("faults[0].robot"),
    );
    assert_error(
        &s.post("/api/simulate", &json!({ "plan": plan, "faults": [{"robot": "uuv1", "kind": "drive"}] })),
        400,
        Some("faults[0].at"),
    );
    assert_error(
        &s.post("/api/simulate", &json!({ "plan": plan, "time_limit": 1e9 })),
        422,
        Some("time_limit"),
    );
    // An edited plan that does not validate is not rehearsed.
    let mut bad = plan.clone();
    bad["robots"]["usv1"]["start"] = json!("Nowhere");
    let v = assert_error(&s.post("/api/simulate", &json!({ "plan": bad })), 422, Some("plan"));
    assert!(!v["diagnostics"].as_array().unwrap().is_empty());
    // A runtime plan is rehearsed in its mission type's world.
    let rt = s.post("/api/assemble", &json!({ "mission_type": "intercept" })).json();
    let reh = s.post("/api/simulate", &json!({ "plan": rt })).json();
    assert_eq!(reh["metrics"]["success"], true, "{}", reh["metrics"]);
    assert_eq!(reh["vessels"][0]["id"], "v1");
    assert_eq!(reh["map"]["name"], "shore");
}

#[test]
fn documents_validate_export_and_import() {
    let s = Server::start();
    let plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    let v = s.post("/api/validate", &json!({ "document": plan })).json();
    assert_eq!((v["kind"].as_str(), v["errors"].as_u64()), (Some("plan"), Some(0)));
    let mut bad = plan.clone();
    bad["robots"]["usv1"]["state"][1]["params"]["Goal_Tolerance"] = json!("fast");
    let v = s.post("/api/validate", &json!({ "document": bad })).json();
    assert!(v["errors"].as_u64().unwrap() >= 1, "{v}");
    let d = &v["diagnostics"].as_array().unwrap()[0];
    assert_eq!(d["place"][0], json!({"part": "robot", "id": "usv1"}));
    for (format, needle) in [
        ("toml", "kind = \"plan\""),
        ("dot", "digraph"),
        ("scxml", "<scxml"),
        ("feature-data", "task 1 \"InterceptTask\""),
        ("json", "\"kind\": \"plan\""),
    ] {
        let r = s.post("/api/export", &json!({ "document": plan, "format": format }));
        assert_eq!(r.status, 200, "{format}: {}", r.text());
        let out = r.json();
        assert!(out["text"].as_str().unwrap().contains(needle), "{format}");
        assert!(out["filename"].as_str().unwrap().starts_with("plan-for-shore_ovl."), "{}", out["filename"]);
    }
    assert_error(&s.post("/api/export", &json!({ "document": plan, "format": "pdf" })), 422, Some("format"));
    assert_error(
        &s.post("/api/export", &json!({ "document": bad, "format": "toml" })),
        422,
        Some("document"),
    );
    let team = json!(example("team.toml"));
    assert_error(&s.post("/api/export", &json!({ "document": team, "format": "dot" })), 422, Some("format"));
    // Import: a request, a plan's text, a team, a MissionLab CDL mission.
    let r = s
        .post(
            "/api/import",
            &json!({ "document": example("fig8.feature.data"), "name": "fig8.feature.data" }),
        )
        .json();
    assert_eq!(r["kind"], "request");
    assert_eq!(r["document"]["tasks"][0]["name"], "InterceptTask");
    let toml = s.post("/api/export", &json!({ "document": plan, "format": "toml" })).json()["text"].clone();
    let r = s.post("/api/import", &json!({ "document": toml, "name": "plan.toml" })).json();
    assert_eq!(r["kind"], "plan");
    assert_eq!(r["document"]["assignments"], plan["assignments"]);
    assert_eq!(s.post("/api/import", &json!({ "document": example("team.toml") })).json()["kind"], "team");
    let cdl_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/missionlab/sample-type-I-bidder.cdl");
    if let Ok(cdl) = std::fs::read_to_string(&cdl_path) {
        let r = s.post("/api/import", &json!({ "document": cdl, "name": "sample-type-I-bidder.cdl" })).json();
        assert_eq!(r["kind"], "mission");
        assert!(!r["document"]["robot"].as_array().unwrap().is_empty());
    }
    let v = assert_error(
        &s.post(
            "/api/import",
            &json!({ "document": "task 1 \"X\"\ncoordinate a b\n", "name": "x.feature.data" }),
        ),
        422,
        Some("document"),
    );
    assert_eq!(v["line"], 2);
    // A team read and checked.
    let t = s.post("/api/team", &json!({ "team": example("team.toml") })).json();
    assert_eq!(t["team"]["robot"].as_array().unwrap().len(), 8);
}

#[test]
fn the_case_library_lists_searches_shows_rates_and_saves_a_plan_fsa() {
    let s = Server::start();
    assert_eq!(s.get("/api/cases").json()["cases"].as_array().unwrap().len(), 39);
    let found = s.get("/api/cases?q=intercept%20surface").json();
    let ids: Vec<&str> =
        found["cases"].as_array().unwrap().iter().map(|c| c["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["intercept-surface"]);
    let leaders = s.get("/api/cases?kind=runtime-leader").json();
    assert_eq!(leaders["cases"].as_array().unwrap().len(), 4);
    assert_error(&s.get("/api/cases?kind=boss"), 422, Some("kind"));
    let c = s.get("/api/cases/intercept-surface").json();
    assert_eq!(c["case"]["id"], "intercept-surface");
    assert!(c["toml"].as_str().unwrap().contains("kind = \"case\""));
    let v = assert_error(&s.get("/api/cases/intercept-surfac"), 404, None);
    assert!(v["message"].as_str().unwrap().contains("did you mean"), "{v}");
    let r = s.post("/api/cases/intercept-surface/rate", &json!({ "verdict": "good" })).json();
    assert_eq!((r["good"].as_u64(), r["bad"].as_u64()), (Some(1), Some(0)));
    assert_error(
        &s.post("/api/cases/intercept-surface/rate", &json!({ "verdict": "meh" })),
        422,
        Some("verdict"),
    );
    let q = s
        .post(
            "/api/cases/query",
            &json!({ "features": {"Task": "InterceptTask", "ENVIRONMENT": "AIR"}, "top": 2 }),
        )
        .json();
    assert_eq!(q["matches"][0]["case_id"], "intercept-air");
    assert_error(
        &s.post("/api/cases/query", &json!({ "features": {"ENVIRONMNT": "AIR"} })),
        422,
        Some("features.ENVIRONMNT"),
    );

    // A plan's FSA, saved as a new case: found by what its task asked, its slots kept.
    let plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    let r = s.post(
        "/api/cases",
        &json!({ "plan": plan, "robot": "usv1", "id": "intercept-pier", "name": "Intercept off the pier" }),
    );
    assert_eq!(r.status, 201, "{}", r.text());
    let saved = r.json();
    assert_eq!(saved["case"]["index"]["Task"], "InterceptTask");
    assert_eq!(saved["case"]["case_kind"], "task");
    assert!(!saved["case"]["slot"].as_array().unwrap().is_empty(), "{}", saved["case"]);
    assert_eq!(s.get("/api/cases/intercept-pier").json()["case"]["name"], "Intercept off the pier");
    assert_eq!(s.get("/api/info").json()["cases"], 40);
    // The same id again, a bad id, a robot without a task.
    assert_error(
        &s.post("/api/cases", &json!({ "plan": plan, "robot": "usv1", "id": "intercept-pier", "name": "x" })),
        409,
        Some("id"),
    );
    assert_error(
        &s.post("/api/cases", &json!({ "plan": plan, "robot": "usv1", "id": "no spaces", "name": "x" })),
        422,
        Some("id"),
    );
    assert_error(
        &s.post("/api/cases", &json!({ "plan": plan, "robot": "uuv2", "id": "idle", "name": "x" })),
        422,
        Some("robot"),
    );
    assert_error(
        &s.post("/api/cases", &json!({ "plan": plan, "robot": "usv1", "id": "x" })),
        422,
        Some("name"),
    );
    assert_error(&s.post("/api/cases", &json!({})), 422, Some("case"));
    // A case document as TOML.
    let doc = s.get("/api/cases/intercept-surface").json()["toml"]
        .as_str()
        .unwrap()
        .replace("id = \"intercept-surface\"", "id = \"intercept-copy\"");
    assert_eq!(s.post("/api/cases", &json!({ "case": doc })).status, 201);
    // A runtime plan's bidder saves as a bidder case.
    let rt = s.post("/api/assemble", &json!({ "mission_type": "nmc" })).json();
    let r = s
        .post("/api/cases", &json!({ "plan": rt, "robot": "usv2", "id": "bidder-copy", "name": "A bidder" }))
        .json();
    assert_eq!(r["case"]["case_kind"], "runtime-bidder");
}

#[test]
fn concurrent_writes_and_plans_leave_the_case_store_whole() {
    let s = Server::start();
    let plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    let addr = s.addr;
    let threads: Vec<_> = (0..8)
        .map(|t| {
            let plan = plan.clone();
            std::thread::spawn(move || {
                let post = |path: &str, body: &Value| {
                    let text = serde_json::to_vec(body).unwrap();
                    request(addr, "POST", path, &[("Content-Type", "application/json")], Some(&text))
                };
                for i in 0..5 {
                    let id = format!("saved-{t}-{i}");
                    let r = post("/api/cases", &json!({ "plan": plan, "robot": "usv1", "id": id, "name": "saved" }));
                    assert_eq!(r.status, 201, "{}", r.text());
                    let r = post("/api/cases/intercept-surface/rate", &json!({ "verdict": if i % 2 == 0 { "good" } else { "bad" } }));
                    assert_eq!(r.status, 200, "{}", r.text());
                    let r = post("/api/plan", &json!({ "request": shore_patrol() }));
                    assert_eq!(r.status, 200);
                    // Everyone races for one id: exactly one wins.
                    let r = post("/api/cases", &json!({ "plan": plan, "robot": "usv1", "id": format!("contested-{i}"), "name": "x" }));
                    assert!(r.status == 201 || r.status == 409, "{}", r.text());
                }
            })
        })
        .collect();
    for t in threads {
        t.join().unwrap();
    }
    let list = s.get("/api/cases").json();
    assert_eq!(list["cases"].as_array().unwrap().len(), 39 + 40 + 5);
    let rated = s.get("/api/cases/intercept-surface").json();
    assert_eq!((rated["case"]["good"].as_u64(), rated["case"]["bad"].as_u64()), (Some(24), Some(16)));
    // The file on disk holds the same when opened afresh.
    let db = s.dir.0.join("cases.db");
    let store = armada_cbr::store::sqlite::SqliteStore::open(&db).unwrap();
    assert_eq!(store.integrity_check().unwrap(), "ok");
    assert_eq!(armada_cbr::CaseStore::len(&store), 84);
}

#[test]
fn with_a_token_every_request_must_carry_it() {
    let token = "a-long-test-token-0123";
    let s = Server::start_with(|mut c| {
        c.token = Some(token.to_string());
        c
    });
    assert_error(&s.get("/api/info"), 401, None);
    assert_eq!(s.get("/").status, 401);
    let bearer = format!("Bearer {token}");
    assert_eq!(request(s.addr, "GET", "/api/info", &[("Authorization", &bearer)], None).status, 200);
    assert_error(&request(s.addr, "GET", "/api/info", &[("Authorization", "Bearer wrong")], None), 401, None);
    let page = s.get(&format!("/?token={token}"));
    assert_eq!(page.status, 200);
    let cookie = page.header("set-cookie").unwrap().split(';').next().unwrap().to_string();
    assert!(cookie.starts_with("armada_token="), "{cookie}");
    assert_eq!(request(s.addr, "GET", "/js/app.js", &[("Cookie", &cookie)], None).status, 200);
    assert_eq!(s.get("/api/info?token=wrong").status, 401);
    // With a token the Host does not matter (it is the token that lets a client in).
    assert_eq!(
        request(
            s.addr,
            "GET",
            "/api/info",
            &[("Authorization", &bearer), ("Host", "armada.example:8080")],
            None
        )
        .status,
        200
    );
}

#[test]
fn without_a_token_only_loopback_hosts_are_answered() {
    let s = Server::start();
    let head = "GET /api/info HTTP/1.1\r\nHost: attacker.example\r\nConnection: close\r\n\r\n";
    assert_error(&raw(s.addr, head.as_bytes(), b""), 403, None);
    let head = "GET /api/info HTTP/1.1\r\nHost: localhost:8080\r\nConnection: close\r\n\r\n";
    assert_eq!(raw(s.addr, head.as_bytes(), b"").status, 200);
}

#[test]
fn repair_finds_the_problems_ranks_repairs_and_applies_one_on_the_same_seed() {
    let s = Server::start();
    let mut plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    // A clean plan: nothing to repair.
    let clean = s.post("/api/repair", &json!({ "plan": plan, "seed": 4 }));
    assert_eq!(clean.status, 200, "{}", clean.text());
    let clean = clean.json();
    assert_eq!((clean["problems"].clone(), clean["repairs"].clone()), (json!([]), json!([])));
    assert_eq!(clean["seed"], 4);

    // Every robot capped at 1 m/s in a mission of five minutes: the interception is not done.
    plan["globals"]["MaxVelocity"] = json!(1.0);
    plan["globals"]["MissionTime"] = json!(300.0);
    let report = s.post("/api/repair", &json!({ "plan": plan })).json();
    assert_eq!(report["before"]["success"], false, "{report:#}");
    let problems = report["problems"].as_array().unwrap();
    let k = problems.iter().position(|p| p["kind"] == "task_not_done" && p["task_id"] == 1).unwrap();
    assert_eq!(problems[k]["robot"], "usv1");
    assert!(problems[k]["state"].is_string() && problems[k]["time"].is_number(), "{:#}", problems[k]);
    let best = report["repairs"].as_array().unwrap().iter().find(|r| r["problem"] == k).unwrap();
    assert_eq!((best["edit"].as_str(), best["fixed"].as_bool()), (Some("set_global"), Some(true)));
    assert!(best["reason"].as_str().unwrap().contains("caps every robot at 1"), "{best:#}");
    // The same body, the same report.
    assert_eq!(s.post("/api/repair", &json!({ "plan": plan })).json(), report);

    // Applying it gives the fixed plan, and its rehearsal on the same seed shows it fixed.
    let n = best["number"].as_u64().unwrap();
    let applied = s.post("/api/repair", &json!({ "plan": plan, "apply": n })).json();
    let a = &applied["applied"];
    assert_eq!((a["number"].as_u64(), a["fixed"].as_bool()), (Some(n), Some(true)));
    assert_eq!(a["before"], report["before"]);
    assert_eq!(a["after"]["success"], true, "{a:#}");
    let fixed = a["plan"].clone();
    assert_eq!(fixed["globals"]["MaxVelocity"], best["to"]);
    let rerun = s.post("/api/simulate", &json!({ "plan": fixed, "seed": 1 })).json();
    assert_eq!(rerun["metrics"]["success"], true);
    assert_eq!(rerun["metrics"]["time"], a["after"]["time"]);

    // The operator's complaints, as the page makes them by clicking a robot or a point.
    let plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    let goal = plan["robots"]["usv2"]["state"]
        .as_array()
        .unwrap()
        .iter()
        .find_map(|st| st["params"]["Goal_Location"].as_array().cloned())
        .unwrap();
    let near = format!("point:usv2:{},{}", goal[0], goal[1]);
    let r = s.post("/api/repair", &json!({ "plan": plan, "complaints": ["robot:usv1", near] })).json();
    let said: Vec<&str> = r["problems"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["kind"] == "complaint")
        .map(|p| p["robot"].as_str().unwrap())
        .collect();
    assert_eq!(said, ["usv1", "usv2"], "{r:#}");
    assert!(
        r["repairs"].as_array().unwrap().iter().any(|x| x["problem"] == 0),
        "repairs for the robot: {r:#}"
    );

    // What is wrong is named.
    let bad = |body: Value, field: &str| {
        assert_error(&s.post("/api/repair", &body), 422, Some(field));
    };
    bad(json!({ "plan": plan, "complaints": ["speed:usv1"] }), "complaints[0]");
    bad(json!({ "plan": plan, "complaints": ["task:1", "robot:nobody"] }), "complaints[1]");
    bad(json!({ "plan": plan, "complaints": ["point:usv1:1e300,0"] }), "complaints[0]");
    bad(
        json!({ "plan": plan, "faults": [{ "robot": "nobody", "kind": "drive", "at": 1 }] }),
        "faults[0].robot",
    );
    bad(json!({ "plan": plan, "faults": [{ "robot": "usv1", "kind": "warp", "at": 1 }] }), "faults[0].kind");
    bad(json!({ "plan": plan, "apply": 1 }), "apply");
    bad(json!({ "plan": plan, "time_limit": -5 }), "time_limit");
    bad(json!({ "plan": "kind = \"team\"" }), "plan");
    let runtime = s.post("/api/assemble", &json!({ "mission_type": "intercept" })).json();
    bad(json!({ "plan": runtime }), "plan");
    assert_error(&s.post("/api/repair", &json!({ "plan": plan, "complain": [] })), 400, Some("complain"));
    assert_error(&s.post("/api/repair", &json!({ "plan": plan, "seed": "one" })), 400, Some("seed"));
}

#[test]
fn a_zone_complaint_names_the_robots_that_entered_it_when_and_in_which_state() {
    let s = Server::start();
    let plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    // A box across uav1's way to its radar imaging.
    let zone = "zone:40,300;260,300;260,420;40,420";
    let r = s.post("/api/repair", &json!({ "plan": plan, "complaints": [zone] }));
    assert_eq!(r.status, 200, "{}", r.text());
    let r = r.json();
    let problems = r["problems"].as_array().unwrap();
    let k = problems
        .iter()
        .position(|p| p["kind"] == "zone_entered" && p["zone"] == "forbidden" && p["robot"] == "uav1")
        .unwrap_or_else(|| panic!("uav1 enters the zone: {r:#}"));
    let p = &problems[k];
    assert_eq!(p["number"], 1);
    assert!(p["state"].as_str().is_some_and(|st| !st.is_empty()), "{p:#}");
    let t = p["time"].as_f64().unwrap();
    assert!(t > 0.0, "{p:#}");
    let message = p["message"].as_str().unwrap();
    assert!(message.starts_with("uav1 entered forbidden zone 1 at ("), "{message}");
    assert!(message.ends_with(&format!("in state {}", p["state"].as_str().unwrap())), "{message}");
    // Where it entered is inside the box.
    let at = p["at"].as_array().unwrap();
    let (x, y) = (at[0].as_f64().unwrap(), at[1].as_f64().unwrap());
    assert!((40.0..=260.0).contains(&x) && (300.0..=420.0).contains(&y), "{p:#}");
    // Its repairs go round the zone, and the best one keeps uav1 out.
    let best = r["repairs"].as_array().unwrap().iter().find(|x| x["problem"] == k).unwrap();
    assert_eq!(best["fixed"], true, "{best:#}");
    assert!(best["reason"].as_str().unwrap().contains("round the forbidden zone"), "{best:#}");
    let applied =
        s.post("/api/repair", &json!({ "plan": plan, "complaints": [zone], "apply": best["number"] })).json();
    let again =
        s.post("/api/repair", &json!({ "plan": applied["applied"]["plan"], "complaints": [zone] })).json();
    assert!(
        !again["problems"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p["kind"] == "zone_entered" && p["robot"] == "uav1"),
        "{again:#}"
    );

    // A zone that does not read, or that lies off any map, is named.
    for (bad, field) in [
        (json!(["task:1", "zone:0,0;10,0"]), "complaints[1]"),
        (json!(["zone:0,0;10,zero;10,10"]), "complaints[0]"),
        (json!(["zone:0,0;1e300,0;10,10"]), "complaints[0]"),
    ] {
        let v = assert_error(
            &s.post("/api/repair", &json!({ "plan": plan, "complaints": bad })),
            422,
            Some(field),
        );
        assert!(v["message"].as_str().unwrap().starts_with(&format!("{field}: ")), "{v}");
    }
}

/// A store call held inside the case store (so inside the server's lock on it) until the test
/// lets it go.
struct Gate {
    /// Whether the next `list` (a listing of the library) waits inside the store.
    armed: AtomicBool,
    held: Mutex<Sender<()>>,
    release: Mutex<Receiver<()>>,
}

/// A case store whose `list` a [`Gate`] may hold.
struct Gated {
    inner: Box<dyn CaseStore + Send>,
    gate: Arc<Gate>,
}

impl CaseStore for Gated {
    fn index(&self) -> &CaseIndex {
        self.inner.index()
    }
    fn get(&self, id: &str) -> Result<Case, StoreError> {
        self.inner.get(id)
    }
    fn list(&self) -> Result<Vec<CaseSummary>, StoreError> {
        if self.gate.armed.swap(false, Ordering::SeqCst) {
            self.gate.held.lock().unwrap().send(()).unwrap();
            self.gate.release.lock().unwrap().recv().unwrap();
        }
        self.inner.list()
    }
    fn insert(&mut self, case: Case) -> Result<(), StoreError> {
        self.inner.insert(case)
    }
    fn insert_all(&mut self, cases: Vec<Case>) -> Result<(), StoreError> {
        self.inner.insert_all(cases)
    }
    fn remove(&mut self, id: &str) -> Result<Case, StoreError> {
        self.inner.remove(id)
    }
    fn rate(&mut self, id: &str, verdict: Verdict, now: Timestamp) -> Result<Rating, StoreError> {
        self.inner.rate(id, verdict, now)
    }
    fn retrieve(&self, query: &Query, n: usize) -> Vec<Match> {
        self.inner.retrieve(query, n)
    }
    fn best(&self, query: &Query) -> Result<Option<(Match, Case)>, StoreError> {
        self.inner.best(query)
    }
}

#[test]
fn a_plan_and_a_repair_answer_while_another_request_holds_the_case_store() {
    let (held_tx, held) = channel();
    let (release, release_rx) = channel();
    let gate = Arc::new(Gate {
        armed: AtomicBool::new(false),
        held: Mutex::new(held_tx),
        release: Mutex::new(release_rx),
    });
    let s = Server::start_with({
        let gate = gate.clone();
        move |mut c| {
            let inner = std::mem::replace(&mut c.store, Box::new(armada_cbr::MemoryStore::new()));
            c.store = Box::new(Gated { inner, gate });
            c
        }
    });
    // With nothing else running: the plan, and the repair of a slowed copy of it.
    let plan = s.post("/api/plan", &json!({ "request": shore_patrol() })).json();
    let mut slow = plan.clone();
    slow["globals"]["MaxVelocity"] = json!(1.0);
    slow["globals"]["MissionTime"] = json!(300.0);
    let expected = s.post("/api/repair", &json!({ "plan": slow })).json();
    assert!(
        expected["repairs"].as_array().unwrap().iter().any(|r| r["edit"] == "use_case"),
        "the repair reads the library: {expected:#}"
    );

    // A listing takes the store's lock and keeps it, held inside the store. The order of
    // events, not their timing, is the evidence: the plan and the repair answer before the
    // listing is let go, so neither waited for the lock. A deadlock is turned into a failure
    // after a bound no passing run comes near.
    gate.armed.store(true, Ordering::SeqCst);
    let addr = s.addr;
    let listing = std::thread::spawn(move || request(addr, "GET", "/api/cases", &[], None));
    held.recv().unwrap();
    let (answered_tx, answered) = channel();
    let post = |path: &'static str, body: Value| {
        let answered_tx = answered_tx.clone();
        std::thread::spawn(move || {
            let body = serde_json::to_vec(&body).unwrap();
            let r = request(addr, "POST", path, &[("Content-Type", "application/json")], Some(&body));
            answered_tx.send(path).unwrap();
            r
        })
    };
    let planning = post("/api/plan", json!({ "request": shore_patrol() }));
    let repairing = post("/api/repair", json!({ "plan": slow }));
    for _ in 0..2 {
        if answered.recv_timeout(std::time::Duration::from_secs(600)).is_err() {
            release.send(()).unwrap();
            panic!("a plan or repair request waited for the case store held by a listing");
        }
    }
    release.send(()).unwrap();
    assert_eq!(listing.join().unwrap().status, 200);
    let planned = planning.join().unwrap();
    assert_eq!(planned.status, 200, "{}", planned.text());
    assert_eq!(
        planned.json()["assignments"],
        plan["assignments"],
        "the same plan as with nothing else running"
    );
    let repaired = repairing.join().unwrap();
    assert_eq!(repaired.status, 200, "{}", repaired.text());
    assert_eq!(repaired.json(), expected, "the same report as with nothing else running");
}
