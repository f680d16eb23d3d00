//! `armada serve` as the README's first command runs it: it prints the address to open, the
//! address answers (the page and the API), and an address beyond loopback without a token, or
//! a weak token, is refused with exit status 2 before anything listens. The token from a file
//! or the environment (an unreadable or empty file named in the error), and the limits' flags
//! in `--help`.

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
        .env_remove("ARMADA_TOKEN")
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
            .env_remove("ARMADA_TOKEN")
            .output()
            .unwrap()
    };
    let out = run(&["--addr", "0.0.0.0:0"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "armada: --addr 0.0.0.0:0: expected a loopback address (127.0.0.1, ::1) or a token (--token-file, $ARMADA_TOKEN or --token), found a non-loopback address without one: every request must then carry the token\n"
    );
    let out = run(&["--addr", "0.0.0.0:0", "--token", "short"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("--token: expected at least 16 characters"));
    let out = run(&["--addr", "no-such-host.invalid:80"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().starts_with("armada: --addr: expected HOST:PORT"));
}

/// `armada serve ARGS` with `env` set (and `$ARMADA_TOKEN` only if `env` sets it).
fn serve(dir: &std::path::Path, args: &[&str], env: &[(&str, &str)]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armada"));
    c.arg("serve").args(args).arg("--db").arg(dir.join("cases.db")).env_remove("ARMADA_TOKEN");
    for (k, v) in env {
        c.env(k, v);
    }
    c
}

fn refused(mut c: Command) -> String {
    let out = c.output().unwrap();
    let e = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{e}");
    e
}

#[test]
fn the_token_comes_from_a_file_or_the_environment_and_a_bad_file_is_named() {
    let dir = scratch("token");
    let missing = dir.join("no-such-token");
    let e = refused(serve(&dir, &["--addr", "0.0.0.0:0", "--token-file", missing.to_str().unwrap()], &[]));
    assert!(
        e.starts_with(&format!(
            "armada: --token-file {}: expected a file holding the token, found ",
            missing.display()
        )),
        "{e}"
    );
    let empty = dir.join("empty");
    std::fs::write(&empty, "\n  \n").unwrap();
    let e = refused(serve(&dir, &["--addr", "0.0.0.0:0", "--token-file", empty.to_str().unwrap()], &[]));
    assert_eq!(
        e,
        format!(
            "armada: --token-file {}: expected the token (16 or more letters, digits, - _ . ~), found an empty file\n",
            empty.display()
        )
    );
    let short = dir.join("short");
    std::fs::write(&short, "short\n").unwrap();
    let e = refused(serve(&dir, &["--addr", "0.0.0.0:0", "--token-file", short.to_str().unwrap()], &[]));
    assert!(
        e.starts_with(&format!("armada: --token-file {}: expected at least 16 characters", short.display())),
        "{e}"
    );
    let e = refused(serve(&dir, &["--addr", "0.0.0.0:0"], &[("ARMADA_TOKEN", "short")]));
    assert!(e.starts_with("armada: $ARMADA_TOKEN: expected at least 16 characters"), "{e}");
    let e = refused(serve(&dir, &["--addr", "0.0.0.0:0"], &[("ARMADA_TOKEN", " ")]));
    assert!(e.starts_with("armada: $ARMADA_TOKEN: expected the token"), "{e}");
    // Both flags at once are refused by the parser.
    let good = dir.join("good");
    std::fs::write(&good, "a-long-file-token-0123\n").unwrap();
    let out =
        serve(&dir, &["--token", "a-long-test-token-0123", "--token-file", good.to_str().unwrap()], &[])
            .output()
            .unwrap();
    assert_eq!(out.status.code(), Some(2));

    // A token from the file (its newline dropped) and one from the environment each guard the
    // server they start.
    for (args, env, token) in [
        (vec!["--token-file", good.to_str().unwrap()], vec![], "a-long-file-token-0123"),
        (vec![], vec![("ARMADA_TOKEN", "a-long-env-token-0123")], "a-long-env-token-0123"),
    ] {
        let mut all = vec!["--addr", "127.0.0.1:0"];
        all.extend(args);
        let mut child =
            serve(&dir, &all, &env).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
        let addr = first
            .strip_prefix("armada serve: the mission wizard is at http://")
            .and_then(|r| r.split('/').next())
            .unwrap_or_else(|| panic!("the first line names the address: {first:?}"))
            .to_string();
        let without = get(&addr, "/api/info");
        let with = get(&addr, &format!("/api/info?token={token}"));
        child.kill().unwrap();
        child.wait().unwrap();
        assert!(first.trim_end().ends_with(&format!("/?token={token}")), "{first}");
        assert!(without.starts_with("HTTP/1.1 401"), "{without}");
        assert!(with.starts_with("HTTP/1.1 200"), "{with}");
    }
}

#[test]
fn the_help_names_the_token_sources_and_every_limit() {
    let out = Command::new(env!("CARGO_BIN_EXE_armada")).args(["serve", "--help"]).output().unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    for flag in [
        "--token-file",
        "$ARMADA_TOKEN",
        "--header-timeout",
        "--body-timeout",
        "--max-connections",
        "--budget",
    ] {
        assert!(help.contains(flag), "{flag} in:\n{help}");
    }
}
