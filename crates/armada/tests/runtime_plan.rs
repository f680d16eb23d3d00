//! A plan written by `armada assemble` rehearses from every front end alike: `armada simulate`
//! gives what the server's `/api/simulate` gives for it, and `armada run --processes` what
//! `simulate` gives; a plan whose robots cannot stand in its mission type's world is refused,
//! saying which robot and why.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-runtime-plan-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn armada(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(args)
        .current_dir(root())
        .env("ARMADA_DB", dir.join("cases.db"))
        .output()
        .unwrap()
}

fn ok(dir: &Path, args: &[&str]) -> String {
    let out = armada(dir, args);
    assert!(out.status.success(), "armada {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The README's runtime interception: assembled for its team, deployed and capped.
fn assembled_intercept(dir: &Path) -> String {
    let plan = dir.join("intercept-plan.json").display().to_string();
    ok(
        dir,
        &[
            "assemble",
            "--mission-type",
            "intercept",
            "--team",
            "examples/scenarios/runtime-intercept.team.toml",
            "--deploy",
            "usv2=320,150",
            "--global",
            "MaxVelocity=15",
            "-o",
            &plan,
        ],
    );
    plan
}

/// A POST of a JSON body over a new connection; the answer's body.
fn post(addr: &str, path: &str, body: &str) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let (head, body) = out.split_once("\r\n\r\n").unwrap();
    assert!(head.starts_with("HTTP/1.1 200"), "{head}\n{body}");
    body.to_string()
}

#[test]
fn an_assembled_plan_rehearses_under_simulate_as_under_the_server() {
    let dir = scratch("serve");
    let plan = assembled_intercept(&dir);
    let simulated: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["simulate", &plan, "--json"])).unwrap();
    assert_eq!(simulated["success"], true, "{simulated:#}");
    assert!(simulated["auctions"].as_array().is_some_and(|a| !a.is_empty()), "{simulated:#}");

    let mut server = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db"])
        .arg(dir.join("cases.db"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(server.stdout.take().unwrap()).read_line(&mut first).unwrap();
    let addr = first
        .strip_prefix("armada serve: the mission wizard is at http://")
        .and_then(|r| r.trim_end().strip_suffix('/'))
        .unwrap_or_else(|| panic!("the first line names the address: {first:?}"))
        .to_string();
    let body = format!("{{\"plan\": {}}}", std::fs::read_to_string(&plan).unwrap());
    let answer = post(&addr, "/api/simulate", &body);
    server.kill().unwrap();
    server.wait().unwrap();
    let served: serde_json::Value = serde_json::from_str(&answer).unwrap();
    assert_eq!(served["metrics"], simulated);
}

#[test]
fn armada_run_processes_rehearses_an_assembled_plan_as_simulate_does() {
    let dir = scratch("run");
    let plan = assembled_intercept(&dir);
    let simulated = ok(&dir, &["simulate", &plan, "--json"]);
    let mission = format!("runtime-plan-{}", std::process::id());
    let run = ok(&dir, &["run", &plan, "--processes", "--json", "--mission", &mission, "--timeout", "120"]);
    assert_eq!(run, simulated);
}

#[test]
fn an_assembled_plan_whose_robot_cannot_be_in_its_world_is_refused_naming_it() {
    let dir = scratch("refused");
    let plan = dir.join("nmc.json").display().to_string();
    ok(&dir, &["assemble", "--mission-type", "nmc", "--team", "examples/team.toml", "-o", &plan]);
    let out = armada(&dir, &["simulate", &plan]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        format!(
            "armada: {plan}: cannot be rehearsed in the nmc world: robot \"ugv1\" is a UGV and starts on water at (680, 262)\n"
        )
    );
}
