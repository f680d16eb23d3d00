//! `armada run --processes --transport tls`: the vessel interception of `net.rs`, its world,
//! leader and five agents talking over mutual TLS on localhost, reports what `armada simulate`
//! reports; and bad TLS arguments say what was expected. Built with the tls feature only
//! (`cargo test -p armada --features tls --test net_tls`); the certificates are made by
//! armada-net's `tests/data/make-certs.sh` with the `openssl` command.

#![cfg(feature = "tls")]
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armada-net-tls-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn make_certs(dir: &Path, args: &[&str]) {
    let script = root().join("crates/armada-net/tests/data/make-certs.sh");
    let out = Command::new("sh").arg(script).arg(dir).args(args).output().expect("sh and openssl");
    assert!(out.status.success(), "make-certs.sh {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// A mission CA, one certificate for the processes (all on localhost), the zenoh file that
/// names them with mutual TLS, and the network settings file that names it.
fn tls_settings(dir: &Path) -> PathBuf {
    make_certs(dir, &["ca", "mission-ca"]);
    make_certs(dir, &["cert", "robots", "mission-ca"]);
    let p = |f: &str| dir.join(f).to_str().unwrap().to_string();
    let zenoh = format!(
        r#"{{ transport: {{ link: {{ tls: {{
            root_ca_certificate: "{}",
            listen_certificate: "{}", listen_private_key: "{}",
            connect_certificate: "{}", connect_private_key: "{}",
            enable_mtls: true,
        }} }} }} }}"#,
        p("mission-ca.pem"),
        p("robots.pem"),
        p("robots-key.pem"),
        p("robots.pem"),
        p("robots-key.pem")
    );
    std::fs::write(dir.join("zenoh.json5"), zenoh).unwrap();
    std::fs::write(dir.join("net.toml"), "zenoh_config = \"zenoh.json5\"\n").unwrap();
    dir.join("net.toml")
}

fn armada(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armada")).args(args).current_dir(root()).output().unwrap()
}

#[test]
fn a_run_over_mutual_tls_reports_what_simulate_reports() {
    let dir = scratch("run");
    let net = tls_settings(&dir);
    let file = "crates/armada/tests/data/net/intercept5.toml";
    let mission = format!("test-tls-{}", std::process::id());
    let run = armada(&[
        "run",
        file,
        "--processes",
        "--transport",
        "tls",
        "--net",
        net.to_str().unwrap(),
        "--mission",
        &mission,
        "--json",
        "--timeout",
        "120",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "armada run: {}; {stderr}", run.status);
    assert!(stderr.contains("robot process(es) on tls/localhost:"), "{stderr}");
    let simulate = armada(&["simulate", file, "--json"]);
    assert!(simulate.status.success());
    let got: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let want: serde_json::Value = serde_json::from_slice(&simulate.stdout).unwrap();
    assert_eq!(got, want, "the outcome over TLS is simulate's");
    assert_eq!(got["success"], true);
}

#[test]
fn tls_without_certificates_says_what_it_expected() {
    let out =
        armada(&["run", "crates/armada/tests/data/net/intercept5.toml", "--processes", "--transport", "tls"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "armada: armada run --transport tls: expected --net FILE whose zenoh_config names the certificates (crates/armada-net/README.md, TLS), found no zenoh_config\n"
    );
}
