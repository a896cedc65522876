//! Just enough of the W3C WebDriver protocol to drive Debian's headless Chromium through
//! `chromedriver` in a test: a session, a page, a script's result, a screenshot. The HTTP is
//! one request per connection, JSON in and out.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::{json, Value};

/// Chromium's and chromedriver's paths, or `None` after saying loudly why the test skips. Under
/// CI (`CI=true`) or `REQUIRE_SHARED=1` a missing browser fails the test instead: `.ci/run`
/// installs both.
pub fn browser() -> Option<(PathBuf, PathBuf)> {
    let find = |name: &str| {
        std::env::var_os("PATH")
            .into_iter()
            .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
            .map(|dir| dir.join(name))
            .find(|p| p.is_file())
    };
    match (find("chromium"), find("chromedriver")) {
        (Some(chromium), Some(driver)) => Some((chromium, driver)),
        _ => {
            let required = std::env::var_os("REQUIRE_SHARED").is_some_and(|v| v == "1")
                || std::env::var_os("CI").is_some_and(|v| v == "true");
            assert!(
                !required,
                "chromium and chromedriver are needed (apt-get install chromium chromium-driver; .ci/run does)"
            );
            eprintln!(
                "SKIPPED: chromium or chromedriver is not installed; this test checked nothing"
            );
            None
        }
    }
}

/// The flags of a quiet, self-contained headless Chromium, with its own empty profile.
pub fn chromium_args(profile: &Path) -> Vec<String> {
    [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1400,1000",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("--user-data-dir={}", profile.display())])
    .collect()
}

/// One WebDriver session.
pub struct Session {
    driver: String,
    id: String,
}

impl Session {
    /// Opens a session of `chromium` on the chromedriver listening at `driver`.
    pub fn start(driver: &str, chromium: &Path, args: Vec<String>) -> Self {
        let capabilities = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": chromium, "args": args},
        }}});
        let reply = request(driver, "POST", "/session", Some(&capabilities));
        let id = reply["value"]["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no session: {reply}"))
            .to_owned();
        Self {
            driver: driver.to_owned(),
            id,
        }
    }

    pub fn navigate(&self, url: &str) {
        self.call("POST", "url", Some(&json!({ "url": url })));
    }

    /// The value `script` (a function body, which `return`s) gives in the page.
    pub fn run(&self, script: &str) -> Value {
        let body = json!({ "script": script, "args": [] });
        self.call("POST", "execute/sync", Some(&body))["value"].take()
    }

    /// The page as it looks now, PNG bytes.
    pub fn screenshot(&self) -> Vec<u8> {
        let reply = self.call("GET", "screenshot", None);
        decode_base64(reply["value"].as_str().expect("base64 PNG"))
    }

    fn call(&self, method: &str, command: &str, body: Option<&Value>) -> Value {
        let reply = request(
            &self.driver,
            method,
            &format!("/session/{}/{command}", self.id),
            body,
        );
        assert!(
            reply["value"].get("error").is_none(),
            "WebDriver {command}: {reply}"
        );
        reply
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let _ = std::panic::catch_unwind(|| {
            request(
                &self.driver,
                "DELETE",
                &format!("/session/{}", self.id),
                None,
            )
        });
    }
}

fn request(address: &str, method: &str, path: &str, body: Option<&Value>) -> Value {
    let mut stream = TcpStream::connect(address).expect("chromedriver");
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    let body = body.map(Value::to_string).unwrap_or_default();
    write!(
        stream,
        "{method} {path} HTTP/1.1\r\nHost: {address}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    // chromedriver keeps the connection open: read the head, then Content-Length bytes.
    let mut reply = Vec::new();
    let mut byte = [0u8; 1];
    while !reply.ends_with(b"\r\n\r\n") {
        stream
            .read_exact(&mut byte)
            .expect("chromedriver's reply head");
        reply.push(byte[0]);
    }
    let head = String::from_utf8_lossy(&reply).to_ascii_lowercase();
    let length: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("{method} {path}: no Content-Length in {head}"));
    let mut json = vec![0; length];
    stream
        .read_exact(&mut json)
        .expect("chromedriver's reply body");
    serde_json::from_slice(&json)
        .unwrap_or_else(|e| panic!("{method} {path}: {e}: {}", String::from_utf8_lossy(&json)))
}

/// Standard base64 (RFC 4648, with padding), as WebDriver sends screenshots.
fn decode_base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let digits: Vec<u8> = text.bytes().filter(|&c| c != b'=').map(value).collect();
    let mut bytes = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        let bits = chunk
            .iter()
            .enumerate()
            .fold(0u32, |acc, (k, &d)| acc | u32::from(d) << (18 - 6 * k));
        bytes.extend(&bits.to_be_bytes()[1..chunk.len()]);
    }
    bytes
}
