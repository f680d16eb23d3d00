//! zenoh's TLS transport under armada's bus, with mutual authentication (the `tls` feature;
//! `cargo test -p armada-net --features tls --test tls`): a robot that holds a certificate of
//! the mission's CA receives the world's signed messages over `tls/localhost`; one whose
//! certificate another CA signed never joins. The certificates are made for the test by
//! `tests/data/make-certs.sh` with the `openssl` command (an EC P-256 key per process, signed by
//! a fresh CA), in a scratch directory.

#![cfg(feature = "tls")]
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_net::auth::MissionKey;
use armada_net::bus::{Bus, Incoming};
use armada_net::config::FileText;
use armada_net::wire::Kind;
use armada_net::{Log, NetConfig, Part};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-net-tls-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `tests/data/make-certs.sh DIR ARGS...` (the openssl command does the work).
fn make_certs(dir: &Path, args: &[&str]) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/make-certs.sh");
    let out = Command::new("sh").arg(script).arg(dir).args(args).output().expect("sh and openssl");
    assert!(out.status.success(), "make-certs.sh {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// A CA: `NAME.pem` and its key `NAME-key.pem`.
fn ca(dir: &Path, name: &str) {
    make_certs(dir, &["ca", name]);
}

/// A certificate for localhost signed by CA `ca`: `NAME.pem` and its key `NAME-key.pem`.
fn certificate(dir: &Path, name: &str, ca: &str) {
    make_certs(dir, &["cert", name, ca]);
}

/// A zenoh configuration (JSON5) for mutual TLS: trust `ca`, present `name`'s certificate.
fn zenoh_tls(dir: &Path, ca: &str, name: &str) -> FileText {
    let p = |f: String| dir.join(f).to_str().unwrap().to_string();
    let (cert, key, ca) = (p(format!("{name}.pem")), p(format!("{name}-key.pem")), p(format!("{ca}.pem")));
    let text = format!(
        r#"{{ transport: {{ link: {{ tls: {{
            root_ca_certificate: "{ca}",
            listen_certificate: "{cert}", listen_private_key: "{key}",
            connect_certificate: "{cert}", connect_private_key: "{key}",
            enable_mtls: true,
        }} }} }} }}"#
    );
    FileText { shown: format!("{name}.json5"), text }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn config(part: Part, zenoh: FileText, listen: Vec<String>, connect: Vec<String>) -> NetConfig {
    NetConfig {
        mission: "tlstest".into(),
        listen,
        connect,
        key: Some(MissionKey::new("a test mission key of enough length").unwrap()),
        zenoh: Some(zenoh),
        ..NetConfig::defaults(part)
    }
}

/// Publishes on uav1's inbox from the world until uav1 has it or `wait` has passed: whether
/// it came, checked and from the world.
fn delivered(world: &mut Bus, uav1: &mut Bus, wait: Duration) -> bool {
    let inbox = world.keys().inbox("uav1");
    uav1.subscribe(&inbox).unwrap();
    let end = Instant::now() + wait;
    while Instant::now() < end {
        world.publish(&inbox, Kind::Notice, b"{}".to_vec()).unwrap();
        if let Some(Incoming::Message(m)) = uav1.next(Instant::now() + Duration::from_millis(200)) {
            return m.env.sender == "world" && m.key == inbox;
        }
    }
    false
}

/// The world listening on `tls/localhost:PORT` with its certificate from `mission-ca`.
fn world(dir: &Path) -> (Bus, String) {
    let endpoint = format!("tls/localhost:{}", free_port());
    let settings = config(Part::World, zenoh_tls(dir, "mission-ca", "world"), vec![endpoint.clone()], vec![]);
    (Bus::open(&settings, "world", Log::quiet("world")).unwrap(), endpoint)
}

#[test]
fn peers_with_the_missions_certificates_talk_over_mutual_tls() {
    let dir = scratch("ok");
    ca(&dir, "mission-ca");
    certificate(&dir, "world", "mission-ca");
    certificate(&dir, "uav1", "mission-ca");
    let (mut world, endpoint) = world(&dir);
    let settings = config(Part::Robot, zenoh_tls(&dir, "mission-ca", "uav1"), vec![], vec![endpoint]);
    let mut uav1 = Bus::open(&settings, "uav1", Log::quiet("uav1")).unwrap();
    assert!(delivered(&mut world, &mut uav1, Duration::from_secs(30)), "no message came over TLS");
}

#[test]
fn a_peer_whose_certificate_another_ca_signed_never_joins() {
    let dir = scratch("stranger");
    ca(&dir, "mission-ca");
    ca(&dir, "other-ca");
    certificate(&dir, "world", "mission-ca");
    certificate(&dir, "stranger", "other-ca");
    let (mut world, endpoint) = world(&dir);
    // The stranger trusts the mission's CA (so it would accept the world) but presents a
    // certificate another CA signed: the world refuses the handshake.
    let settings = config(Part::Robot, zenoh_tls(&dir, "mission-ca", "stranger"), vec![], vec![endpoint]);
    match Bus::open(&settings, "uav1", Log::quiet("stranger")) {
        // zenoh may refuse to open a session whose only endpoint will not connect ...
        Err(_) => {}
        // ... or open it and keep trying: then nothing the world sends may reach it.
        Ok(mut stranger) => {
            assert!(
                !delivered(&mut world, &mut stranger, Duration::from_secs(5)),
                "a stranger got a message"
            );
        }
    }
}
