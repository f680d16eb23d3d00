//! A small W3C WebDriver client for the browser tests: it starts `chromedriver` on a free port,
//! opens a headless Chromium session, and speaks the protocol's JSON over the support module's
//! HTTP client (no TLS stack, no client crate). Only the commands the tests use.

use super::request;
use serde_json::{Value, json};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

/// Where Chromium and its driver are: `ARMADA_CHROMIUM` and `ARMADA_CHROMEDRIVER`, else
/// Debian's `/usr/bin/chromium` and `/usr/bin/chromedriver`. None if either is missing.
pub fn browser() -> Option<(PathBuf, PathBuf)> {
    let pick = |var: &str, default: &str| {
        let p = std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| PathBuf::from(default));
        p.exists().then_some(p)
    };
    Some((
        pick("ARMADA_CHROMIUM", "/usr/bin/chromium")?,
        pick("ARMADA_CHROMEDRIVER", "/usr/bin/chromedriver")?,
    ))
}

/// The browser, or a note that the test is skipped; with `CI` set, a missing browser fails.
pub fn browser_or_skip(test: &str) -> Option<(PathBuf, PathBuf)> {
    match browser() {
        Some(b) => Some(b),
        None if std::env::var_os("CI").is_some() => {
            panic!(
                "{test}: CI is set but Chromium or chromedriver is missing (.ci/run installs chromium and chromium-driver)"
            )
        }
        None => {
            eprintln!(
                "{test}: skipped: no Chromium (/usr/bin/chromium) and chromedriver (/usr/bin/chromedriver); apt-get install chromium chromium-driver, or set CI to make it fail"
            );
            None
        }
    }
}

/// A browser session.
pub struct Driver {
    child: Child,
    addr: SocketAddr,
    session: String,
}

impl Driver {
    /// Starts chromedriver and a headless Chromium of this window size.
    pub fn start(chromium: &Path, chromedriver: &Path, width: u32, height: u32) -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let child = Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {}: {e}", chromedriver.display()));
        let addr: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            if std::net::TcpStream::connect(addr).is_ok() {
                let r = request(addr, "GET", "/status", &[], None);
                if r.status == 200 && r.json()["value"]["ready"] == true {
                    break;
                }
            }
            assert!(Instant::now() < deadline, "chromedriver did not start on {addr}");
            std::thread::sleep(Duration::from_millis(100));
        }
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium.display().to_string(),
                "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                         "--no-first-run", "--disable-extensions", format!("--window-size={width},{height}")],
            },
        }}});
        let mut d = Driver { child, addr, session: String::new() };
        let v = d.raw("POST", "/session", Some(caps));
        d.session = v["sessionId"].as_str().unwrap_or_else(|| panic!("no session: {v}")).to_string();
        d
    }

    fn raw(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let text = body.map(|b| serde_json::to_vec(&b).unwrap());
        let r = request(
            self.addr,
            method,
            path,
            &[("Content-Type", "application/json; charset=utf-8")],
            text.as_deref().or(if method == "POST" { Some(b"{}".as_slice()) } else { None }),
        );
        let v = r.json();
        if r.status != 200 {
            panic!("WebDriver {method} {path}: {} {}", r.status, v["value"]);
        }
        v["value"].clone()
    }

    fn cmd(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        self.raw(method, &format!("/session/{}{path}", self.session), body)
    }

    pub fn goto(&self, url: &str) {
        self.cmd("POST", "/url", Some(json!({ "url": url })));
    }

    pub fn find_all(&self, css: &str) -> Vec<String> {
        let v = self.cmd("POST", "/elements", Some(json!({"using": "css selector", "value": css})));
        v.as_array().unwrap().iter().map(|e| e[ELEMENT].as_str().unwrap().to_string()).collect()
    }

    pub fn find(&self, css: &str) -> String {
        self.wait_until(&format!("an element {css}"), Duration::from_secs(20), || {
            self.find_all(css).into_iter().next()
        })
    }

    pub fn click(&self, css: &str) {
        let e = self.find(css);
        self.cmd("POST", &format!("/element/{e}/click"), Some(json!({})));
    }

    pub fn type_into(&self, css: &str, text: &str) {
        let e = self.find(css);
        self.cmd("POST", &format!("/element/{e}/clear"), Some(json!({})));
        self.cmd("POST", &format!("/element/{e}/value"), Some(json!({ "text": text })));
    }

    /// Gives a file input a file, as a user's choice in the file dialog does.
    pub fn choose_file(&self, css: &str, path: &Path) {
        let e = self.find(css);
        self.cmd("POST", &format!("/element/{e}/value"), Some(json!({ "text": path.display().to_string() })));
    }

    /// Clicks inside an element at an offset from its centre, as a user's mouse does.
    pub fn click_at(&self, css: &str, dx: i64, dy: i64) {
        let e = self.find(css);
        self.cmd(
            "POST",
            "/actions",
            Some(json!({"actions": [{"type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"}, "actions": [
                {"type": "pointerMove", "duration": 0, "origin": {ELEMENT: e}, "x": dx, "y": dy},
                {"type": "pointerDown", "button": 0},
                {"type": "pointerUp", "button": 0},
            ]}]})),
        );
        self.cmd("DELETE", "/actions", None);
    }

    /// Runs a script in the page (its `return` value comes back).
    pub fn exec(&self, script: &str, args: Value) -> Value {
        self.cmd("POST", "/execute/sync", Some(json!({ "script": script, "args": args })))
    }

    /// Sets a select's value as a user's choice does (with a change event).
    pub fn choose(&self, css: &str, value: &str) {
        self.find(css);
        let ok = self.exec(
            "const e = document.querySelector(arguments[0]); if (!e) return false; e.value = arguments[1]; e.dispatchEvent(new Event('change', {bubbles: true})); return e.value === arguments[1];",
            json!([css, value]),
        );
        assert_eq!(ok, true, "{css} has no option {value}");
    }

    pub fn text(&self, css: &str) -> String {
        self.exec(
            "const e = document.querySelector(arguments[0]); return e ? e.textContent : null;",
            json!([css]),
        )
        .as_str()
        .unwrap_or("")
        .to_string()
    }

    /// Waits until `f` gives something, failing after `timeout` with what was awaited.
    pub fn wait_until<T>(&self, what: &str, timeout: Duration, mut f: impl FnMut() -> Option<T>) -> T {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(v) = f() {
                return v;
            }
            if Instant::now() > deadline {
                let status = self.text("#status");
                let errors = self.exec("return window.__armadaErrors || [];", json!([]));
                panic!(
                    "waited {timeout:?} for {what}; the page's status: {status:?}; its script errors: {errors}"
                );
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Waits until a script returns a truthy value, and gives it.
    pub fn wait_for(&self, what: &str, script: &str) -> Value {
        self.wait_until(what, Duration::from_secs(60), || {
            let v = self.exec(script, json!([]));
            let truthy = !(v.is_null() || v == false || v == 0 || v == "");
            truthy.then_some(v)
        })
    }

    /// A PNG of the window.
    pub fn screenshot(&self) -> Vec<u8> {
        let v = self.cmd("GET", "/screenshot", None);
        base64_decode(v.as_str().unwrap())
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        if !self.session.is_empty() {
            let _ = request(self.addr, "DELETE", &format!("/session/{}", self.session), &[], None);
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let mut acc = 0u32;
    let mut bits = 0;
    for c in s.bytes().filter_map(val) {
        acc = (acc << 6) | u32::from(c);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}
