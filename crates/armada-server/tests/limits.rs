//! The server's limits, as a hostile client meets them on a real listener (port 0): 1,100 idle
//! connections and 100 half-sent requests leave it answering others; a connection over the
//! cap is answered 503 at once; a client without the token is refused before it sends its
//! body; a heavy request past its budget is given up (503) while light ones are answered, as
//! they are while two validations of 3,000 chained sub-FSAs run; and
//! every input issue 24 names (CDL nested 2,000 deep, a 70,000-character id, a 3.9 MB task
//! name, malformed JSON, two `Host` headers, an oversized body, no token, path traversal) is
//! answered with its documented status, the server still up after each.
//!
//! No assertion here is on timing but the hang guards (an answer within 20 s, where a
//! working server answers in milliseconds); the latencies are printed.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stderr)] // tests fail loudly by design

mod support;

use armada_server::listen;
use armada_server::state::DEFAULT_MAX_CONNECTIONS;
use serde_json::{Value, json};
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};
use support::{Response, Server, example, raw, request};

/// Past this, a request a working server answers in milliseconds is taken to hang.
const HANG_GUARD: Duration = Duration::from_secs(20);

/// `GET /api/info` from a thread of its own, and how long its answer took; fails the test if
/// none comes within [`HANG_GUARD`].
fn info_within_guard(addr: SocketAddr) -> (Response, Duration) {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let started = Instant::now();
        let r = request(addr, "GET", "/api/info", &[], None);
        let _ = tx.send((r, started.elapsed()));
    });
    rx.recv_timeout(HANG_GUARD).unwrap_or_else(|_| panic!("GET /api/info: no answer within {HANG_GUARD:?}"))
}

/// A connection that sent part of a request's head and nothing more.
fn half_head(addr: SocketAddr) -> TcpStream {
    let mut s = TcpStream::connect(addr).unwrap();
    s.write_all(format!("POST /api/validate HTTP/1.1\r\nHost: {addr}\r\nContent-Ty").as_bytes()).unwrap();
    s
}

/// A connection that sent a whole head and 14 of the 1,000 bytes of body it declares.
fn half_body(addr: SocketAddr) -> TcpStream {
    let mut s = TcpStream::connect(addr).unwrap();
    let head = format!(
        "POST /api/validate HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n"
    );
    s.write_all(head.as_bytes()).unwrap();
    s.write_all(b"{\"document\": \"").unwrap();
    s
}

/// Past this, a connection the server should have closed by one of its timeouts (30 s at
/// most, by default) is taken to be held for ever.
const HOLD_GUARD: Duration = Duration::from_secs(90);

/// What a held connection got, and when, counted from `since`: its bytes until the server
/// closed it (or [`HOLD_GUARD`] after `since`, which fails the test).
fn read_until_closed(mut s: TcpStream, since: Instant) -> (Vec<u8>, Duration) {
    s.set_read_timeout(Some(HOLD_GUARD)).unwrap();
    let mut got = Vec::new();
    let mut chunk = [0u8; 4096];
    loop {
        match s.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => got.extend_from_slice(&chunk[..n]),
            Err(e) if e.kind() == ErrorKind::ConnectionReset => break,
            Err(e) => panic!("a held connection, after {:?}: {e}", since.elapsed()),
        }
    }
    (got, since.elapsed())
}

/// Whether the server holds `s` open without having answered or closed it.
fn still_held(s: &TcpStream) -> bool {
    s.set_nonblocking(true).unwrap();
    let mut byte = [0u8; 1];
    let held = matches!((&*s).read(&mut byte), Err(e) if e.kind() == ErrorKind::WouldBlock);
    s.set_nonblocking(false).unwrap();
    held
}

#[test]
fn idle_connections_and_half_sent_requests_leave_the_server_answering_others() {
    // Server and clients share this process: two descriptors a connection, and room to
    // spare. The limit is raised as `armada serve` raises it.
    let needed = 2_600;
    match listen::raise_open_files_limit() {
        Some(n) if n < needed => {
            eprintln!("skipped: this process may open {n} files (its hard limit), the test needs {needed}");
            return;
        }
        _ => {}
    }
    let cap = listen::effective_cap(DEFAULT_MAX_CONNECTIONS, listen::open_files_limit());
    assert!(cap > 1_201, "the default cap ({cap}) holds every connection this test opens and one more");
    let s = Server::start();
    let opened = Instant::now();
    let idle: Vec<TcpStream> = (0..1_100).map(|_| TcpStream::connect(s.addr).unwrap()).collect();
    let heads_opened = Instant::now();
    let heads: Vec<TcpStream> = (0..50).map(|_| half_head(s.addr)).collect();
    let bodies_opened = Instant::now();
    let bodies: Vec<TcpStream> = (0..50).map(|_| half_body(s.addr)).collect();
    let sent = opened.elapsed();

    let (info, latency) = info_within_guard(s.addr);
    assert_eq!(info.status, 200, "{}", info.text());
    eprintln!(
        "with 1,100 idle connections and 100 half-sent requests open ({sent:?} to open them): GET /api/info answered in {latency:?}"
    );
    // They were all taken and are held (the cap was not reached), not refused.
    for s in idle.iter().step_by(100).chain(heads.iter().step_by(10)).chain(bodies.iter().step_by(10)) {
        assert!(still_held(s), "a connection within the cap is held open, not answered");
    }

    // How long each kind is held, from its connection's opening: an idle or half-sent head
    // until the header timeout, a half-sent body until the body timeout (then a 408).
    let mut heads = heads.into_iter();
    let mut bodies = bodies.into_iter();
    let head = heads.next().unwrap();
    let body = bodies.next().unwrap();
    let idle_one = idle.into_iter().next().unwrap();
    let head = std::thread::spawn(move || read_until_closed(head, heads_opened));
    let idle_one = std::thread::spawn(move || read_until_closed(idle_one, opened));
    let (answer, held) = read_until_closed(body, bodies_opened);
    let answer = String::from_utf8_lossy(&answer).into_owned();
    assert!(answer.starts_with("HTTP/1.1 408 "), "a half-sent body is answered 408: {answer:?}");
    eprintln!("a half-sent body: answered 408 and closed after {held:?}");
    let (got, held) = head.join().unwrap();
    eprintln!("a half-sent head: closed after {held:?} ({} bytes sent back)", got.len());
    let (got, held) = idle_one.join().unwrap();
    eprintln!("an idle connection: closed after {held:?} ({} bytes sent back)", got.len());
    let (info, _) = info_within_guard(s.addr);
    assert_eq!(info.status, 200);
}

#[test]
fn a_connection_over_the_cap_is_answered_503_at_once() {
    let s = Server::start_with(|mut c| {
        c.max_connections = 8;
        c
    });
    let held: Vec<TcpStream> = (0..8).map(|_| TcpStream::connect(s.addr).unwrap()).collect();
    // The server accepts in order: by the time it takes the ninth, the eight hold every slot.
    for h in &held {
        assert!(still_held(h));
    }
    let (tx, rx) = channel();
    let addr = s.addr;
    std::thread::spawn(move || {
        let _ = tx.send(request(addr, "GET", "/api/info", &[], None));
    });
    let r = rx.recv_timeout(HANG_GUARD).expect("the connection over the cap is answered");
    assert_eq!(r.status, 503, "{}", r.text());
    assert_eq!(r.header("retry-after"), Some("1"));
    assert!(r.json()["message"].as_str().unwrap().contains("most connections at once (8"), "{}", r.text());
    // A slot freed is a client served again.
    drop(held);
    let deadline = Instant::now() + HANG_GUARD;
    loop {
        let (r, _) = info_within_guard(s.addr);
        if r.status == 200 {
            break;
        }
        assert!(Instant::now() < deadline, "the server answers again once connections close");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_client_without_the_token_is_refused_before_it_sends_the_body() {
    let s = Server::start_with(|mut c| {
        c.token = Some("a-long-test-token-0123".into());
        c
    });
    let mut c = TcpStream::connect(s.addr).unwrap();
    let head = format!(
        "POST /api/plan HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: 3000000\r\n\r\n",
        s.addr
    );
    let started = Instant::now();
    c.write_all(head.as_bytes()).unwrap();
    // No body is ever sent: the answer comes anyway, and the connection is closed.
    let (got, after) = read_until_closed(c, started);
    let text = String::from_utf8_lossy(&got);
    assert!(text.starts_with("HTTP/1.1 401 "), "{text}");
    eprintln!("no token, body never sent: 401 after {after:?}");
    let token = "Bearer a-long-test-token-0123";
    assert_eq!(request(s.addr, "GET", "/api/info", &[("Authorization", token)], None).status, 200);
}

/// The example team twenty times over (160 robots, each copy's ids suffixed `_k`).
fn large_team() -> String {
    let one = example("team.toml");
    let mut team = String::new();
    for k in 0..20 {
        for line in one.lines() {
            match line.strip_prefix("id = \"").and_then(|rest| rest.split_once('"')) {
                Some((id, _)) => team.push_str(&format!("id = \"{id}_{k}\"\n")),
                None => {
                    team.push_str(line);
                    team.push('\n');
                }
            }
        }
    }
    team
}

/// A plan of a large team whose robots crawl, so its rehearsal is long.
fn crawling_plan(s: &Server) -> Value {
    let r = s
        .post("/api/plan", &json!({ "request": example("shore-patrol.feature.data"), "team": large_team() }));
    assert_eq!(r.status, 200, "{}", &r.text()[..r.text().len().min(400)]);
    let mut plan = r.json();
    plan["globals"]["MaxVelocity"] = json!(0.1);
    plan
}

fn simulate(addr: SocketAddr, plan: &Value) -> Response {
    let body = serde_json::to_vec(&json!({ "plan": plan, "time_limit": 14_400.0 })).unwrap();
    request(addr, "POST", "/api/simulate", &[("Content-Type", "application/json")], Some(&body))
}

#[test]
fn a_heavy_request_past_its_budget_is_given_up_while_light_ones_are_answered() {
    // A rehearsal of 160 crawling robots (over a second in a debug build, alone on two cores)
    // on servers with ever smaller budgets, from half a second, until one gives it up: with
    // 1 ms every rehearsal is past its budget. Each attempt's rehearsal is the window in which
    // light requests are shown answered: hundreds of times what one takes.
    let planner = Server::start();
    let plan = crawling_plan(&planner);
    drop(planner);
    let mut budget = Duration::from_millis(500);
    let mut light = Vec::new();
    loop {
        let s = Server::start_with(|mut c| {
            c.budget = budget;
            c.heavy_jobs = 1;
            c
        });
        let addr = s.addr;
        let started = Instant::now();
        let heavy = {
            let plan = plan.clone();
            std::thread::spawn(move || (simulate(addr, &plan), started.elapsed()))
        };
        while !heavy.is_finished() && started.elapsed() < HANG_GUARD {
            let (r, took) = info_within_guard(addr);
            assert_eq!(r.status, 200, "{}", r.text());
            light.push(took);
            std::thread::sleep(Duration::from_millis(10));
        }
        let (r, after) = heavy.join().unwrap();
        if r.status == 200 && budget > Duration::from_millis(1) {
            eprintln!(
                "a rehearsal within a budget of {budget:?}: answered after {after:?}; a smaller budget"
            );
            budget = (budget / 4).max(Duration::from_millis(1));
            continue;
        }
        assert_eq!(r.status, 503, "{}", &r.text()[..r.text().len().min(400)]);
        let message = r.json()["message"].as_str().unwrap().to_string();
        assert!(message.contains("budget of"), "{message}");
        eprintln!("a rehearsal past its budget of {budget:?}: 503 after {after:?}");
        break;
    }
    assert!(!light.is_empty(), "light requests were answered while the heavy ones ran");
    eprintln!(
        "meanwhile {} GET /api/info answered, the slowest in {:?}",
        light.len(),
        light.iter().max().unwrap()
    );
}

/// A CDL mission whose bindings nest 2,000 deep.
fn deep_cdl() -> String {
    let mut text = String::from("instBP $M from movement(\n");
    for i in 0..2_000 {
        text.push_str(&format!("a{i} = B{i}:DRIVE_W_SPIN(\n"));
    }
    text.push_str(&")".repeat(2_001));
    text.push_str(";\n");
    text
}

/// A request with one task whose name is 3.9 MB long.
fn huge_task_name() -> String {
    format!(
        "overlay shore_ovl\ncnp CNP_MODE_PREMISSION\ntask 1 \"{}\"\ncoordinate 300.00 500.00\n",
        "n".repeat(3_900_000)
    )
}

fn post_raw(addr: SocketAddr, path: &str, body: &[u8]) -> Response {
    request(addr, "POST", path, &[("Content-Type", "application/json")], Some(body))
}

fn status_and_message(r: &Response) -> (u16, String) {
    let message = serde_json::from_slice::<Value>(&r.body)
        .ok()
        .and_then(|v| v["message"].as_str().map(str::to_string))
        .unwrap_or_else(|| r.text());
    (r.status, message)
}

/// A hostile input, the status docs/api.md gives it, and words its message holds.
struct Hostile {
    what: &'static str,
    send: Box<dyn Fn() -> Response>,
    status: u16,
    says: &'static str,
}

// One piece: the list of hostile inputs, each sent and checked in turn on one server.
#[test]
fn hostile_inputs_get_their_documented_status_and_the_server_stays_up() {
    let s = Server::start_with(|mut c| {
        c.body_limit = 4 * 1024 * 1024;
        c
    });
    let addr = s.addr;
    let long_id = "u".repeat(70_000);
    let long_team = format!("[[robot]]\nid = \"{long_id}\"\nvehicle = \"USV\"\nposition = [100.0, 100.0]\n");
    let cases: Vec<Hostile> = vec![
        Hostile {
            what: "CDL nested 2,000 deep to /api/import",
            send: Box::new(move || {
                let b = json!({ "document": deep_cdl(), "name": "deep.cdl" });
                post_raw(addr, "/api/import", &serde_json::to_vec(&b).unwrap())
            }),
            status: 422,
            says: "nested at most 64 deep",
        },
        Hostile {
            what: "CDL nested 2,000 deep to /api/validate",
            send: Box::new(move || {
                let b = json!({ "document": deep_cdl(), "name": "deep.cdl" });
                post_raw(addr, "/api/validate", &serde_json::to_vec(&b).unwrap())
            }),
            status: 422,
            says: "nested at most 64 deep",
        },
        Hostile {
            what: "JSON nested 2,000 deep",
            send: Box::new(move || post_raw(addr, "/api/validate", &b"[".repeat(2_000))),
            status: 400,
            says: "",
        },
        Hostile {
            what: "a case id of 70,000 characters in the path",
            send: Box::new({
                let id = long_id.clone();
                move || request(addr, "GET", &format!("/api/cases/{id}"), &[], None)
            }),
            status: 414,
            says: "",
        },
        Hostile {
            what: "a robot id of 70,000 characters to /api/team",
            send: Box::new({
                let team = long_team.clone();
                move || post_raw(addr, "/api/team", &serde_json::to_vec(&json!({ "team": team })).unwrap())
            }),
            status: 422,
            says: "expected a robot id of at most 255 bytes",
        },
        Hostile {
            what: "a robot id of 70,000 characters to /api/plan",
            send: Box::new({
                let team = long_team.clone();
                move || {
                    let b = json!({ "request": example("fig8.feature.data"), "team": team });
                    post_raw(addr, "/api/plan", &serde_json::to_vec(&b).unwrap())
                }
            }),
            status: 422,
            says: "expected a robot id of at most 255 bytes",
        },
        Hostile {
            what: "a 3.9 MB task name to /api/plan",
            send: Box::new(move || {
                let b = json!({ "request": huge_task_name() });
                post_raw(addr, "/api/plan", &serde_json::to_vec(&b).unwrap())
            }),
            status: 200,
            says: "",
        },
        Hostile {
            what: "a 3.9 MB task name to /api/validate",
            send: Box::new(move || {
                let b = json!({ "document": huge_task_name(), "name": "r.feature.data" });
                post_raw(addr, "/api/validate", &serde_json::to_vec(&b).unwrap())
            }),
            status: 200,
            says: "",
        },
        Hostile {
            what: "malformed JSON",
            send: Box::new(move || post_raw(addr, "/api/plan", b"{\"request\": [1, 2,, }")),
            status: 400,
            says: "",
        },
        Hostile {
            what: "two Host headers",
            send: Box::new(move || {
                let head = format!(
                    "GET /api/info HTTP/1.1\r\nHost: {addr}\r\nHost: attacker.example\r\nConnection: close\r\n\r\n"
                );
                raw(addr, head.as_bytes(), b"")
            }),
            status: 400,
            says: "expected one, found 2",
        },
        Hostile {
            what: "a body over the limit",
            send: Box::new(move || post_raw(addr, "/api/validate", &vec![b' '; 5 * 1024 * 1024])),
            status: 413,
            says: "",
        },
        Hostile {
            what: "path traversal",
            send: Box::new(move || request(addr, "GET", "/js/../../../Cargo.toml", &[], None)),
            status: 404,
            says: "",
        },
        Hostile {
            what: "path traversal, percent-encoded",
            send: Box::new(move || request(addr, "GET", "/%2e%2e/%2e%2e/etc/passwd", &[], None)),
            status: 404,
            says: "",
        },
        Hostile {
            what: "path traversal under /api",
            send: Box::new(move || request(addr, "GET", "/api/maps/..%2f..%2fCargo.toml", &[], None)),
            status: 404,
            says: "",
        },
    ];
    for Hostile { what, send, status, says } in &cases {
        let started = Instant::now();
        let (got, message) = status_and_message(&send());
        eprintln!("{what}: {got} in {:?}", started.elapsed());
        assert_eq!(got, *status, "{what}: {}", &message[..message.len().min(400)]);
        assert!(message.contains(says), "{what}: {}", &message[..message.len().min(400)]);
        let (info, _) = info_within_guard(addr);
        assert_eq!(info.status, 200, "after {what}");
    }

    // And with a token, a request without it.
    let t = Server::start_with(|mut c| {
        c.token = Some("a-long-test-token-0123".into());
        c
    });
    let r = post_raw(t.addr, "/api/plan", b"{}");
    assert_eq!(r.status, 401, "{}", r.text());
    let bearer = [("Authorization", "Bearer a-long-test-token-0123")];
    assert_eq!(request(t.addr, "GET", "/api/info", &bearer, None).status, 200);
}

/// A mission whose robot runs sub-FSA `S0`, which runs `S1`, ... up to `S{n-1}`: the input
/// whose cycle check once took the server's async threads for seconds.
fn chained_sub_fsas(n: usize) -> String {
    let mut m = String::from(
        "kind = \"mission\"\nname = \"chain\"\n\n[[robot]]\nid = \"usv1\"\n\n[robot.fsa]\nstart = \"Start\"\n\n\
[[robot.fsa.state]]\nid = \"Start\"\nbehavior = \"StartSubMission\"\nrun = \"S0\"\n\n\
[[robot.fsa.transition]]\nfrom = \"Start\"\nto = \"Start\"\ntrigger = \"Never\"\n",
    );
    for i in 0..n {
        let (behavior, run) = if i + 1 < n {
            ("StartSubMission", format!("run = \"S{}\"\n", i + 1))
        } else {
            ("Stop", String::new())
        };
        m.push_str(&format!(
            "\n[sub_fsa.S{i}]\nstart = \"A\"\n\n[[sub_fsa.S{i}.state]]\nid = \"A\"\nbehavior = \"{behavior}\"\n{run}\n\
[[sub_fsa.S{i}.transition]]\nfrom = \"A\"\nto = \"A\"\ntrigger = \"Never\"\n"
        ));
    }
    m
}

#[test]
fn validations_of_long_sub_fsa_chains_leave_light_requests_answered() {
    let s = Server::start();
    let body =
        serde_json::to_vec(&json!({ "document": chained_sub_fsas(3_000), "name": "chain.toml" })).unwrap();
    let addr = s.addr;
    let started = Instant::now();
    let heavy: Vec<_> = (0..2)
        .map(|_| {
            let body = body.clone();
            std::thread::spawn(move || (post_raw(addr, "/api/validate", &body), started.elapsed()))
        })
        .collect();
    let mut light = Vec::new();
    while heavy.iter().any(|h| !h.is_finished()) && started.elapsed() < HOLD_GUARD {
        let (r, took) = info_within_guard(addr);
        assert_eq!(r.status, 200, "{}", r.text());
        light.push(took);
    }
    for h in heavy {
        let (r, after) = h.join().unwrap();
        assert_eq!(r.status, 200, "{}", &r.text()[..r.text().len().min(400)]);
        assert_eq!(r.json()["errors"], 0, "{}", &r.text()[..r.text().len().min(400)]);
        eprintln!("a validation of 3,000 chained sub-FSAs: answered after {after:?}");
    }
    eprintln!(
        "meanwhile {} GET /api/info answered, the slowest in {:?}",
        light.len(),
        light.iter().max().copied().unwrap_or_default()
    );
}
