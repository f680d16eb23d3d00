//! The mission on the network, as processes on loopback (free ports; nothing addressed outside
//! 127.0.0.1): `armada run --processes` gives `armada simulate`'s outcome; an agent killed
//! holding a contract has its task re-awarded and done, and rejoins and bids again when it
//! restarts; a forged award (without the mission key, with a wrong one, or from a teammate
//! that is not the leader) is dropped and logged and the mission still completes; SIGTERM
//! stops `armada run` and all its children.
//!
//! Every wait is bounded, and every process a test starts is killed when the test ends,
//! passing or not. No timing is asserted.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stderr)] // tests fail loudly by design

use armada_cnp::{AgentId, Body, ConversationId, Message, Receivers, TaskId, TaskSpec, codec};
use armada_net::bus::Bus;
use armada_net::wire::Kind;
use armada_net::{Log, NetConfig, Part};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// One multi-process test at a time: the machine has two cores.
static SERIAL: Mutex<()> = Mutex::new(());

const KEY: &str = "a mission key for the tests, long enough";

fn armada() -> &'static str {
    env!("CARGO_BIN_EXE_armada")
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/net").join(name).display().to_string()
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios").join(name).display().to_string()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// A process a test started: its stderr lines as they come, its stdout at the end.
struct Proc {
    name: String,
    child: Child,
    lines: mpsc::Receiver<String>,
    seen: Arc<Mutex<Vec<String>>>,
    stdout: Arc<Mutex<String>>,
}

impl Proc {
    fn start(name: &str, args: &[String], key: Option<&str>) -> Proc {
        let mut cmd = Command::new(armada());
        cmd.args(args).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
        cmd.env_remove("ARMADA_MISSION_KEY");
        if let Some(k) = key {
            cmd.env("ARMADA_MISSION_KEY", k);
        }
        let mut child = cmd.spawn().unwrap();
        let (tx, lines) = mpsc::channel();
        let seen = Arc::new(Mutex::new(Vec::new()));
        let stderr = child.stderr.take().unwrap();
        let s = seen.clone();
        let tag = name.to_string();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                eprintln!("[{tag}] {line}");
                s.lock().unwrap().push(line.clone());
                let _ = tx.send(line);
            }
        });
        let stdout = Arc::new(Mutex::new(String::new()));
        let mut out = child.stdout.take().unwrap();
        let o = stdout.clone();
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = out.read_to_string(&mut text);
            *o.lock().unwrap() = text;
        });
        Proc { name: name.to_string(), child, lines, seen, stdout }
    }

    /// Waits (at most `within`) for a stderr line that `want` takes.
    fn wait_line(&self, within: Duration, want: impl Fn(&str) -> bool) -> String {
        let until = Instant::now() + within;
        loop {
            let left = until.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(l) if want(&l) => return l,
                Ok(_) => {}
                Err(_) => {
                    panic!("{}: no such line within {within:?}; its lines: {:#?}", self.name, self.seen())
                }
            }
        }
    }

    fn seen(&self) -> Vec<String> {
        self.seen.lock().unwrap().clone()
    }

    fn wait_exit(&mut self, within: Duration) -> ExitStatus {
        let until = Instant::now() + within;
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                // Let the readers finish.
                std::thread::sleep(Duration::from_millis(50));
                return s;
            }
            assert!(
                Instant::now() < until,
                "{} did not end within {within:?}; its lines: {:#?}",
                self.name,
                self.seen()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn stdout(&self) -> String {
        self.stdout.lock().unwrap().clone()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The world, the leader and an agent per robot, started by the test itself.
struct Mission {
    file: String,
    mission: String,
    port: u16,
    key: Option<String>,
    world: Proc,
    robots: Vec<Proc>,
}

impl Mission {
    fn start(file: &str, robots: &[&str], leader: &str, key: Option<&str>, world_extra: &[&str]) -> Mission {
        let port = free_port();
        let mission = format!("test-{}-{port}", std::process::id());
        let mut args: Vec<String> =
            ["world", file, "--json", "--listen", &format!("tcp/127.0.0.1:{port}"), "--mission", &mission]
                .iter()
                .map(|s| s.to_string())
                .collect();
        args.extend(world_extra.iter().map(|s| s.to_string()));
        let world = Proc::start("world", &args, key);
        let mut m = Mission {
            file: file.into(),
            mission,
            port,
            key: key.map(str::to_string),
            world,
            robots: Vec::new(),
        };
        for r in robots {
            let p = m.robot(r, *r == leader);
            m.robots.push(p);
        }
        m
    }

    fn robot(&self, robot: &str, leader: bool) -> Proc {
        let mut args: Vec<String> = if leader {
            vec!["lead".into(), "--plan".into(), self.file.clone()]
        } else {
            vec!["agent".into(), "--plan".into(), self.file.clone(), "--robot".into(), robot.into()]
        };
        for a in [
            "--mission",
            &self.mission,
            "--connect",
            &format!("tcp/127.0.0.1:{}", self.port),
            "--listen",
            "tcp/127.0.0.1:0",
        ] {
            args.push(a.to_string());
        }
        Proc::start(robot, &args, self.key.as_deref())
    }

    fn proc(&self, robot: &str) -> &Proc {
        self.robots.iter().find(|p| p.name == robot).unwrap()
    }

    /// A process of the test's own on the mission's network, as `sender`.
    fn join(&self, sender: &str, key: Option<&str>) -> Bus {
        let mut c = NetConfig::defaults(Part::Tool);
        c.mission = self.mission.clone();
        c.connect = vec![format!("tcp/127.0.0.1:{}", self.port)];
        c.key = key.map(|k| armada_net::auth::MissionKey::new(k).unwrap());
        Bus::open(&c, sender, Log::new(format!("test as {sender}"))).unwrap()
    }
}

fn simulate_json(file: &str, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(armada()).args(["simulate", file, "--json"]).args(extra).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The processes whose command line names `needle`.
fn processes_naming(needle: &str) -> Vec<String> {
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let path: PathBuf = e.path().join("cmdline");
        if let Ok(bytes) = std::fs::read(&path) {
            let line = String::from_utf8_lossy(&bytes).replace('\0', " ");
            if line.contains(needle) {
                found.push(line);
            }
        }
    }
    found
}

#[test]
fn a_vessel_interception_with_a_leader_five_agents_and_the_world_completes_as_simulate_says() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = data("intercept5.toml");
    let mission = format!("test-run-{}", std::process::id());
    let mut run = Proc::start(
        "run",
        &["run", &file, "--processes", "--json", "--mission", &mission, "--timeout", "120"].map(String::from),
        None,
    );
    let status = run.wait_exit(Duration::from_secs(150));
    assert!(status.success(), "armada run: {status}; {:#?}", run.seen());
    let got: serde_json::Value = serde_json::from_str(&run.stdout()).unwrap();
    assert_eq!(got, simulate_json(&file, &[]), "the outcome over the network is simulate's");
    assert_eq!(got["success"], true);
    let lines = run.seen();
    for r in ["usv1", "usv2", "usv3", "usv4", "usv5"] {
        assert!(lines.iter().any(|l| l == &format!("armada world: {r} is ready")), "{r}: {lines:#?}");
    }
    assert!(lines.iter().any(|l| l.starts_with("armada lead c2: the leader of mission")), "{lines:#?}");
    assert!(lines.iter().any(|l| l.contains("authenticated with the mission key")), "run makes a key");
    assert!(processes_naming(&mission).is_empty(), "no orphans: {:#?}", processes_naming(&mission));
}

#[test]
fn an_agent_killed_holding_a_contract_has_its_task_re_awarded_and_done_and_rejoins_and_bids_again() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = example("runtime-nmc.toml");
    let trace = std::env::temp_dir().join(format!("armada-net-test-{}.jsonl", std::process::id()));
    let trace_arg = trace.display().to_string();
    let mut m = Mission::start(
        &file,
        &["c2", "eod1", "eod2", "eod3", "survey1"],
        "c2",
        Some(KEY),
        &["--pace", "40", "--trace", &trace_arg],
    );
    let long = Duration::from_secs(60);
    let award = m.world.wait_line(long, |l| l.contains("task 1 awarded to"));
    let holder = award.split("awarded to ").nth(1).unwrap().split(' ').next().unwrap().to_string();
    // Let the award reach it (a few steps), then kill it: SIGKILL, no goodbye.
    std::thread::sleep(Duration::from_millis(150));
    let i = m.robots.iter().position(|p| p.name == holder).unwrap();
    m.robots[i].child.kill().unwrap();
    let _ = m.robots[i].child.wait();
    m.world.wait_line(long, |l| l.contains(&format!("{holder} left the network")));
    let again = m.world.wait_line(long, |l| l.contains("task 1 awarded to") && l.contains("round 1"));
    assert!(!again.contains(&format!("awarded to {holder} ")), "{again}");
    // It restarts: it rejoins where it stopped and bids on the tasks found later.
    let restarted = m.robot(&holder, false);
    m.robots[i] = restarted;
    m.world.wait_line(long, |l| l.contains(&format!("{holder} rejoined")));
    let status = m.world.wait_exit(Duration::from_secs(120));
    assert!(status.success(), "world: {status}");
    let metrics: serde_json::Value = serde_json::from_str(&m.world.stdout()).unwrap();
    assert_eq!(metrics["success"], true, "{metrics:#}");
    let first = &metrics["auctions"][0];
    assert_eq!(first["contractors"][0], holder.as_str(), "{first:#}");
    assert_ne!(first["contractors"][1], holder.as_str(), "{first:#}");
    assert_eq!(first["done"], true, "{first:#}");
    let leader = m.proc("c2").seen();
    assert!(
        leader.iter().any(|l| l.contains(&format!("{holder} left the network holding task 1"))),
        "the leader saw it leave: {leader:#?}"
    );
    let text = std::fs::read_to_string(&trace).unwrap();
    let _ = std::fs::remove_file(&trace);
    let records: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let rejoined = records
        .iter()
        .find(|r| r["what"] == format!("rejoined: {holder}"))
        .and_then(|r| r["t"].as_f64())
        .unwrap();
    let bids_after = records.iter().any(|r| {
        r["robot"] == holder.as_str() && r["cnp"] == "bid" && r["t"].as_f64().is_some_and(|t| t > rejoined)
    });
    assert!(bids_after, "{holder} answered a later call for proposals after it rejoined at {rejoined} s");
    for p in &mut m.robots {
        assert!(p.wait_exit(Duration::from_secs(20)).success(), "{}: {:#?}", p.name, p.seen());
    }
}

#[test]
fn forged_awards_are_dropped_and_logged_and_the_mission_completes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = data("intercept5.toml");
    let robots = ["c2", "usv1", "usv2", "usv3", "usv4", "usv5"];
    // Paced (about 18 s of wall-clock time) so that the forgeries arrive while it runs.
    let mut m = Mission::start(&file, &robots, "c2", Some(KEY), &["--pace", "1"]);
    m.world.wait_line(Duration::from_secs(60), |l| l.contains("put task 1"));
    // Agent ids are the robots in id order: c2 is 0, usv1 1 ...
    let award = |receiver: u32| Message {
        sender: AgentId(0),
        receivers: Receivers::One(AgentId(receiver)),
        conversation: ConversationId { initiator: AgentId(0), task: TaskId(1), round: 0 },
        reply_with: None,
        in_reply_to: None,
        reply_by: None,
        body: Body::AcceptProposal(Arc::new(TaskSpec::new(TaskId(1), "InterceptTask"))),
    };
    let keys = armada_net::keys::Keys::new(&m.mission);
    // Without the mission key, claiming to be the leader.
    let mut plain = m.join("c2", None);
    // With a key that is not the mission's.
    let mut wrong = m.join("c2", Some("some other key, not the mission's"));
    // With the mission key, but as a teammate: a bidder takes awards only from the leader.
    let mut teammate = m.join("usv2", Some(KEY));
    // Sent again until each robot has logged its drop: a new peer's messages reach a
    // subscriber only once zenoh has told it of the subscription.
    let dropped = |robot: &str, want: &str| {
        m.proc(robot).seen().iter().any(|l| l.contains("dropped a message on") && l.contains(want))
    };
    let (to_usv1, to_usv3, to_usv5) = (
        "from \"c2\": not authenticated",
        "from \"c2\": its tag does not hold",
        "from \"usv2\": a bidder takes Contract Net messages only from the plan's leader (\"c2\")",
    );
    let until = Instant::now() + Duration::from_secs(60);
    while !(dropped("usv1", to_usv1) && dropped("usv3", to_usv3) && dropped("usv5", to_usv5)) {
        assert!(
            Instant::now() < until,
            "the forgeries were not all dropped and logged; usv1: {:#?}\nusv3: {:#?}\nusv5: {:#?}",
            m.proc("usv1").seen(),
            m.proc("usv3").seen(),
            m.proc("usv5").seen()
        );
        plain.publish(&keys.inbox("usv1"), Kind::Cnp, codec::encode(&award(1))).unwrap();
        wrong.publish(&keys.inbox("usv3"), Kind::Cnp, codec::encode(&award(3))).unwrap();
        let mut from_teammate = award(5);
        from_teammate.sender = AgentId(2);
        teammate.publish(&keys.inbox("usv5"), Kind::Cnp, codec::encode(&from_teammate)).unwrap();
        std::thread::sleep(Duration::from_millis(200));
    }
    plain.close();
    wrong.close();
    teammate.close();
    let status = m.world.wait_exit(Duration::from_secs(120));
    assert!(status.success(), "world: {status}");
    let got: serde_json::Value = serde_json::from_str(&m.world.stdout()).unwrap();
    assert_eq!(got, simulate_json(&file, &[]), "no forged message changed the outcome");
    for p in &mut m.robots {
        assert!(p.wait_exit(Duration::from_secs(20)).success(), "{}: {:#?}", p.name, p.seen());
    }
}

#[test]
fn sigterm_stops_armada_run_and_every_process_it_started() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = data("intercept5.toml");
    let mission = format!("test-term-{}", std::process::id());
    let mut run = Proc::start(
        "run",
        &["run", &file, "--processes", "--pace", "1", "--mission", &mission, "--timeout", "120"]
            .map(String::from),
        None,
    );
    run.wait_line(Duration::from_secs(60), |l| l.contains("every robot process is ready: stepping"));
    assert_eq!(processes_naming(&mission).len(), 8, "run, the world and six robots");
    let pid = run.child.id().to_string();
    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let status = run.wait_exit(Duration::from_secs(30));
    assert!(!status.success(), "stopped before the end: {status}");
    let lines = run.seen();
    assert!(lines.iter().any(|l| l.contains("stopped by a signal")), "{lines:#?}");
    assert!(processes_naming(&mission).is_empty(), "no orphans: {:#?}", processes_naming(&mission));
}

fn signal(p: &Proc, name: &str) {
    let pid = p.child.id().to_string();
    assert!(Command::new("kill").args([name, &pid]).status().unwrap().success(), "kill {name} {}", p.name);
}

#[test]
fn sigint_stops_an_agent_and_the_world_cleanly_and_the_robots_leave_with_it() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = data("intercept5.toml");
    let robots = ["c2", "usv1", "usv2", "usv3", "usv4", "usv5"];
    let mut m = Mission::start(&file, &robots, "c2", None, &["--pace", "2"]);
    let long = Duration::from_secs(60);
    m.world.wait_line(long, |l| l.contains("every robot process is ready: stepping"));
    // An agent stopped by SIGINT leaves the network and ends well; the world sees it go.
    let i = m.robots.iter().position(|p| p.name == "usv5").unwrap();
    signal(&m.robots[i], "-INT");
    let status = m.robots[i].wait_exit(Duration::from_secs(20));
    assert!(status.success(), "usv5 stopped by SIGINT: {status}; {:#?}", m.robots[i].seen());
    assert!(m.robots[i].seen().iter().any(|l| l.contains("stopped by SIGINT")), "{:#?}", m.robots[i].seen());
    m.world.wait_line(long, |l| l.contains("usv5 left the network"));
    // The world stopped by SIGINT says the run is over, reports, and says it was stopped.
    signal(&m.world, "-INT");
    let status = m.world.wait_exit(Duration::from_secs(20));
    assert_eq!(status.code(), Some(1), "stopped before the mission's end: {status}");
    let metrics: serde_json::Value = serde_json::from_str(&m.world.stdout()).unwrap();
    assert_eq!(metrics["robots_lost"], 1, "{metrics:#}");
    assert!(m.world.seen().iter().any(|l| l.contains("over: stopped by SIGINT")), "{:#?}", m.world.seen());
    for p in m.robots.iter_mut().filter(|p| p.name != "usv5") {
        assert!(p.wait_exit(Duration::from_secs(20)).success(), "{}: {:#?}", p.name, p.seen());
        assert!(
            p.seen().iter().any(|l| l.contains("the mission is over: stopped by SIGINT")),
            "{}: {:#?}",
            p.name,
            p.seen()
        );
    }
}

#[test]
fn a_robot_process_runs_on_its_own_drivers_frames_without_a_world() {
    use armada_net::bus::Incoming;
    use armada_net::wire::{Frame, Uplink};
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = data("intercept5.toml");
    let port = free_port();
    let mission = format!("test-drivers-{}-{port}", std::process::id());
    let args = [
        "agent",
        "--plan",
        &file,
        "--robot",
        "usv1",
        "--mission",
        &mission,
        "--listen",
        &format!("tcp/127.0.0.1:{port}"),
        "--connect",
        &format!("tcp/127.0.0.1:{}", free_port()),
    ]
    .map(String::from);
    let mut agent = Proc::start("usv1", &args, Some(KEY));
    agent.wait_line(Duration::from_secs(30), |l| l.contains("waiting for the world"));
    // The robot's drivers: they publish its perception as `usv1@drivers` and apply the
    // command it answers with.
    let mut c = NetConfig::defaults(Part::Tool);
    c.mission = mission.clone();
    c.connect = vec![format!("tcp/127.0.0.1:{port}")];
    c.key = Some(armada_net::auth::MissionKey::new(KEY).unwrap());
    let mut drivers = Bus::open(&c, "usv1@drivers", Log::new("test as usv1@drivers")).unwrap();
    let keys = armada_net::keys::Keys::new(&mission);
    drivers.subscribe(&keys.command("usv1")).unwrap();
    let mut perception =
        armada_net::wire::Perception { dt: 0.5, max_speed: 18.0, fuel: 1.0, ..Default::default() };
    perception.position.x = 250.0;
    perception.position.y = 400.0;
    let until = Instant::now() + Duration::from_secs(30);
    let mut answered = Vec::new();
    let mut step = 1;
    while answered.len() < 3 {
        assert!(
            Instant::now() < until,
            "no answers to the drivers' frames; the agent's lines: {:#?}",
            agent.seen()
        );
        let frame = Frame { step, t: step as f64 * 0.5, perception: perception.clone(), lockstep: None };
        drivers.publish(&keys.perception("usv1"), Kind::Frame, serde_json::to_vec(&frame).unwrap()).unwrap();
        let wait = Instant::now() + Duration::from_millis(300);
        while let Some(Incoming::Message(r)) = drivers.next(wait) {
            if let Ok(Uplink::Tick(report)) = serde_json::from_slice::<Uplink>(&r.env.payload) {
                if report.step == step && !answered.contains(&step) {
                    assert!(!report.state.is_empty(), "{report:?}");
                    answered.push(step);
                    step += 1;
                    break;
                }
            }
        }
    }
    drivers.close();
    signal(&agent, "-TERM");
    assert!(agent.wait_exit(Duration::from_secs(20)).success(), "{:#?}", agent.seen());
}

/// The pid of the process of `mission` whose command line holds `needle`.
fn pid_of(mission: &str, needle: &str, what: &str) -> String {
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .find_map(|e| {
            let line =
                String::from_utf8_lossy(&std::fs::read(e.path().join("cmdline")).ok()?).replace('\0', " ");
            (line.contains(mission) && line.contains(needle))
                .then(|| e.file_name().to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| panic!("{what} of mission {mission}"))
}

#[test]
fn armada_run_goes_on_when_a_contractor_is_killed_and_its_task_is_done_by_another() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = example("runtime-nmc.toml");
    let mission = format!("test-run-kill-{}", std::process::id());
    let mut run = Proc::start(
        "run",
        &["run", &file, "--processes", "--json", "--pace", "40", "--mission", &mission, "--timeout", "120"]
            .map(String::from),
        None,
    );
    let award = run.wait_line(Duration::from_secs(60), |l| l.contains("task 1 awarded to"));
    let holder = award.split("awarded to ").nth(1).unwrap().split(' ').next().unwrap().to_string();
    let pid = pid_of(&mission, &format!("--robot {holder} "), "the contractor's process");
    assert!(Command::new("kill").args(["-KILL", &pid]).status().unwrap().success());
    let status = run.wait_exit(Duration::from_secs(150));
    assert!(status.success(), "armada run: {status}; {:#?}", run.seen());
    let lines = run.seen();
    assert!(
        lines.iter().any(|l| l.contains(&format!("{holder}'s process was killed (signal 9)"))),
        "{lines:#?}"
    );
    assert!(
        lines.iter().any(|l| l.contains(&format!("{holder} left the network holding task 1"))),
        "{lines:#?}"
    );
    let metrics: serde_json::Value = serde_json::from_str(&run.stdout()).unwrap();
    assert_eq!(metrics["success"], true, "{metrics:#}");
    assert_eq!(metrics["robots_lost"], 1, "{metrics:#}");
    let first = &metrics["auctions"][0];
    assert_eq!(first["contractors"][0], holder.as_str(), "{first:#}");
    assert_ne!(first["contractors"][1], holder.as_str(), "{first:#}");
    assert_eq!(first["done"], true, "{first:#}");
    assert!(processes_naming(&mission).is_empty(), "no orphans: {:#?}", processes_naming(&mission));
}

#[test]
fn armada_run_goes_on_when_the_leader_is_killed_and_a_successor_finishes_the_mission() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let file = example("runtime-nmc.toml");
    let mission = format!("test-run-kill-leader-{}", std::process::id());
    let mut run = Proc::start(
        "run",
        &["run", &file, "--processes", "--json", "--pace", "40", "--mission", &mission, "--timeout", "150"]
            .map(String::from),
        None,
    );
    run.wait_line(Duration::from_secs(60), |l| l.contains("task 2 awarded to"));
    let pid = pid_of(&mission, " lead ", "the leader's process");
    assert!(Command::new("kill").args(["-KILL", &pid]).status().unwrap().success());
    let status = run.wait_exit(Duration::from_secs(180));
    assert!(status.success(), "armada run: {status}; {:#?}", run.seen());
    let lines = run.seen();
    assert!(lines.iter().any(|l| l.contains("c2's process was killed (signal 9)")), "{lines:#?}");
    assert!(lines.iter().any(|l| l.contains("eod1 took over as the leader after c2 was lost")), "{lines:#?}");
    let metrics: serde_json::Value = serde_json::from_str(&run.stdout()).unwrap();
    assert_eq!(metrics["success"], true, "{metrics:#}");
    assert_eq!(metrics["robots_lost"], 1, "{metrics:#}");
    assert!(processes_naming(&mission).is_empty(), "no orphans: {:#?}", processes_naming(&mission));
}
