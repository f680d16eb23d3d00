//! `armada serve` as the README's first command runs it: it prints the address to open, the
//! address answers (the page and the API), and an address beyond loopback without a token, or
//! a weak token, is refused with exit status 2 before anything listens.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("armada-serve-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A GET over a new connection; the whole answer, head and body.
fn get(addr: &str, path: &str) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n").unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

#[test]
fn serve_prints_the_address_and_answers_there() {
    let dir = scratch("up");
    let mut child = Command::new(env!("CARGO_BIN_EXE_armada"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db"])
        .arg(dir.join("cases.db"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    let addr = first
        .strip_prefix("armada serve: the mission wizard is at http://")
        .and_then(|r| r.trim_end().strip_suffix('/'))
        .unwrap_or_else(|| panic!("the first line names the address: {first:?}"))
        .to_string();
    let info = get(&addr, "/api/info");
    let page = get(&addr, "/");
    let missing = get(&addr, "/api/nothing");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(info.starts_with("HTTP/1.1 200"), "{info}");
    assert!(info.contains("\"cases\":39"), "{info}");
    assert!(page.starts_with("HTTP/1.1 200") && page.contains("<svg id=\"pre-map-svg\""), "{page}");
    assert!(missing.starts_with("HTTP/1.1 404") && missing.contains("\"status\":404"), "{missing}");
}

#[test]
fn serve_beyond_loopback_needs_a_token() {
    let dir = scratch("exposed");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_armada"))
            .arg("serve")
            .args(args)
            .arg("--db")
            .arg(dir.join("cases.db"))
            .output()
            .unwrap()
    };
    let out = run(&["--addr", "0.0.0.0:0"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "armada: --addr 0.0.0.0:0: expected a loopback address (127.0.0.1, ::1) or a --token, found a non-loopback address without one: every request must then carry the token\n"
    );
    let out = run(&["--addr", "0.0.0.0:0", "--token", "short"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("--token: expected at least 16 characters"));
    let out = run(&["--addr", "no-such-host.invalid:80"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().starts_with("armada: --addr: expected HOST:PORT"));
}
