//! The harness of the ROS interop tests (`ros_interop.rs`, `ros_reliability.rs`, ...): the node
//! as a child process on its own `ROS_DOMAIN_ID`, the rclpy peer `tests/peer/peer.py`, the
//! CLI's JSON, and the prerequisite checks (peer set up, inside a loopback-only network
//! namespace).
//!
//! All integration tests are modules of one test binary (`tests/suite.rs`), so tests of
//! different files run at the same time in one process: every `ROS_DOMAIN_ID` a test uses is
//! [`claim`]ed, and a domain claimed by two tests fails the second at once (two tests on one
//! domain would see each other's nodes).
#![allow(dead_code)]

use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub const BIN: &str = env!("CARGO_BIN_EXE_hopf-wheelset");
/// Bound on any one wait of a test (discovery is 1–3 s; a default sweep 0.1 s).
pub const TIMEOUT: Duration = Duration::from_secs(40);
/// Bound on one rclpy peer process (a wedged interpreter), far above any command's own waits.
pub const PEER_GUARD: Duration = Duration::from_secs(600);

/// Records that the running test uses `ROS_DOMAIN_ID` `domain`; panics if another test of this
/// process has claimed it. Called by every helper here that starts a DDS process, and by the
/// test files' own ones. Only a test's own thread claims (libtest names it after the test,
/// `module::test`); a thread the test spawned (unnamed, or a tokio worker) is not checked.
pub fn claim(domain: u16) {
    static CLAIMS: Mutex<BTreeMap<u16, String>> = Mutex::new(BTreeMap::new());
    let Some(test) = std::thread::current()
        .name()
        .filter(|n| n.contains("::"))
        .map(str::to_string)
    else {
        return;
    };
    let mut claims = CLAIMS.lock().unwrap_or_else(|e| e.into_inner());
    match claims.get(&domain) {
        Some(owner) if *owner != test => {
            panic!("ROS_DOMAIN_ID {domain} is used by both `{owner}` and `{test}`: give each test its own")
        }
        Some(_) => {}
        None => {
            claims.insert(domain, test);
        }
    }
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Written past the test harness's capture, so a skip is seen even when the tests pass.
pub fn loud(msg: &str) {
    let bar = "!".repeat(78);
    let _ = writeln!(std::io::stderr(), "\n{bar}\n{msg}\n{bar}");
}

/// Why the interop tests cannot run here, if they cannot.
pub fn missing_prerequisite() -> Option<String> {
    let peer = root().join(".peer");
    for need in ["env.sh", "venv/bin/python"] {
        if !peer.join(need).exists() {
            return Some(format!(
                "the rclpy peer is not set up ({} missing): run scripts/setup-peer.sh",
                peer.join(need).display()
            ));
        }
    }
    // /proc/net/dev lists the interfaces of this process's network namespace (/sys/class/net
    // would show the namespace sysfs was mounted in)
    let ifaces: Vec<String> = std::fs::read_to_string("/proc/net/dev")
        .unwrap_or_default()
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(|s| s.trim().to_string())
        .collect();
    if ifaces != ["lo"] {
        return Some(format!(
            "not inside a loopback-only network namespace (interfaces: {ifaces:?}); DDS must not \
             reach a real network: run `scripts/netns-run.sh cargo test --release`"
        ));
    }
    None
}

/// `true` if the test may run; otherwise skips loudly, or fails under `CI=true`.
pub fn ready(test: &str) -> bool {
    match missing_prerequisite() {
        None => true,
        Some(why) => {
            if std::env::var("CI").as_deref() == Ok("true") {
                panic!("{test}: ROS interop test cannot run under CI=true: {why}");
            }
            loud(&format!("SKIPPED ROS interop test `{test}`: {why}"));
            false
        }
    }
}

/// A running node; killed when dropped.
pub struct NodeProc {
    /// The node process.
    pub child: Child,
    lines: Arc<Mutex<Vec<String>>>,
    rx: mpsc::Receiver<String>,
    /// Its `ROS_DOMAIN_ID`.
    pub domain: u16,
    /// When it was started.
    pub started: Instant,
}

impl NodeProc {
    pub fn start(domain: u16, ros_args: &[&str]) -> Self {
        let mut cmd = Command::new(BIN);
        cmd.arg("node").arg("--ros-args").args(ros_args);
        Self::spawn(cmd, domain)
    }

    /// Starts `cmd` (a node, however it is launched) on `ROS_DOMAIN_ID` `domain`.
    pub fn spawn(mut cmd: Command, domain: u16) -> Self {
        claim(domain);
        let mut child = cmd
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the node");
        let started = Instant::now();
        let err = child.stderr.take().unwrap();
        let lines = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::channel();
        let l2 = Arc::clone(&lines);
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                l2.lock().unwrap().push(line.clone());
                let _ = tx.send(line);
            }
        });
        Self {
            child,
            lines,
            rx,
            domain,
            started,
        }
    }

    /// Waits for a log line containing `needle`; returns it.
    pub fn wait_log(&self, needle: &str) -> String {
        let deadline = Instant::now() + TIMEOUT;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(l) if l.contains(needle) => return l,
                Ok(_) => {}
                Err(_) => panic!(
                    "no node log line with `{needle}` after {TIMEOUT:?}; log:\n{}",
                    self.log()
                ),
            }
        }
    }

    pub fn log(&self) -> String {
        self.lines.lock().unwrap().join("\n")
    }
}

impl Drop for NodeProc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs `peer.py ARGS` on the node's domain; returns its JSON (panics with its stderr on
/// failure).
pub fn peer(node: &NodeProc, args: &[&str]) -> Value {
    peer_in(node.domain, args).unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()))
}

/// [`peer`] on `ROS_DOMAIN_ID` `domain`, with the failure as an error (for peers run from
/// several threads at once, which cannot share the node's handle).
pub fn peer_in(domain: u16, args: &[&str]) -> Result<Value, String> {
    peer_script_in("peer.py", domain, args)
}

/// Runs the rclpy peer script `tests/peer/SCRIPT ARGS` (`--timeout` [`TIMEOUT`] first) on
/// `ROS_DOMAIN_ID` `domain`; its JSON, or the failure as an error naming the script.
pub fn peer_script_in(script: &str, domain: u16, args: &[&str]) -> Result<Value, String> {
    claim(domain);
    let name = script;
    let script = root().join("tests/peer").join(script);
    let env_sh = root().join(".peer/env.sh");
    let child = Command::new("bash")
        .arg("-c")
        .arg(r#". "$0" && exec python "$@""#)
        .arg(&env_sh)
        .arg(&script)
        .arg("--timeout")
        .arg(TIMEOUT.as_secs().to_string())
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the rclpy peer");
    // the peer bounds each of its own waits by --timeout; this guard only catches a wedged
    // interpreter, so it must outlast a command made of many waits (`burst` of 60 changes waits
    // for 30 full recomputations in turn: 36 s idle, over 120 s on a loaded 2-core machine,
    // where the old guard of 3 x TIMEOUT killed a working peer). Output is drained while
    // waiting (a full pipe would block the peer).
    let pid = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let out = match rx.recv_timeout(PEER_GUARD) {
        Ok(out) => out.unwrap(),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            return Err(format!("{name} {args:?} did not exit"));
        }
    };
    if !out.status.success() {
        return Err(format!(
            "{name} {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| {
        format!(
            "{name} {args:?} printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// `hopf-wheelset ARGS…` run in the repository's root: its exit code (−1 if killed by a
/// signal), stdout and stderr.
pub fn cli_run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The CLI's JSON for `hopf-wheelset ARGS…`.
pub fn cli_args(args: &[&str]) -> Value {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The CLI's JSON for `hopf-wheelset SUB --json -p …`.
pub fn cli(sub: &str, params: &[(&str, &str)]) -> Value {
    let mut cmd = Command::new(BIN);
    cmd.arg(sub).arg("--json");
    for (n, v) in params {
        cmd.arg("-p").arg(format!("{n}={v}"));
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The keys under which a CLI result carries its parameter set (issue 20, S14).
pub const PARAMETER_SET_KEYS: [&str; 2] = ["params", "config"];

/// Every key of the CLI's object is in the message with the same value (numbers bit for bit:
/// the node runs the same deterministic code, and both sides print shortest round-trip
/// decimals). Keys the message spells differently are listed in `skip`; the parameter set a
/// CLI result carries (`params`, `config`: [`PARAMETER_SET_KEYS`]) is always skipped, the
/// messages carry theirs as `parameter_names`/`parameter_values` and the hash.
pub fn assert_same(path: &str, cli: &Value, msg: &Value, skip: &[&str]) {
    match (cli, msg) {
        (Value::Object(c), Value::Object(m)) => {
            for (k, cv) in c {
                if skip.contains(&k.as_str()) || PARAMETER_SET_KEYS.contains(&k.as_str()) {
                    continue;
                }
                let mv = m.get(k).unwrap_or_else(|| {
                    panic!("{path}.{k}: in the CLI JSON but not in the message")
                });
                assert_same(&format!("{path}.{k}"), cv, mv, skip);
            }
        }
        (Value::Array(c), Value::Array(m)) => {
            assert_eq!(c.len(), m.len(), "{path}: lengths");
            for (i, (cv, mv)) in c.iter().zip(m).enumerate() {
                assert_same(&format!("{path}[{i}]"), cv, mv, skip);
            }
        }
        (Value::Number(c), Value::Number(m)) => {
            assert_eq!(c.as_f64(), m.as_f64(), "{path}");
        }
        // the CLI writes a real complex number (a continuation point's multiplier) as a number
        (Value::Number(c), Value::Object(m)) if m.contains_key("re") && m.contains_key("im") => {
            assert_eq!(c.as_f64(), m["re"].as_f64(), "{path}.re");
            assert_eq!(m["im"].as_f64(), Some(0.0), "{path}.im");
        }
        (c, m) => assert_eq!(c, m, "{path}"),
    }
}

pub fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// When a goal run of `tests/peer/chart_peer.py` (its JSON `statuses`: `{t, status}` in order
/// of arrival) first showed GoalStatus `code`, in the peer's seconds; `None` if it never did.
pub fn status_time(run: &Value, code: u64) -> Option<f64> {
    run["statuses"]
        .as_array()
        .unwrap_or_else(|| panic!("no statuses in {run}"))
        .iter()
        .find(|s| {
            s["status"]
                .as_u64()
                .unwrap_or_else(|| panic!("not a status: {s}"))
                == code
        })
        .map(|s| f(&s["t"]))
}

impl NodeProc {
    /// The node's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends signal `sig` (`"INT"`, `"TERM"`, `"KILL"`) to the node.
    pub fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .arg(format!("-{sig}"))
            .arg(self.pid().to_string())
            .status()
            .expect("run kill")
            .success();
        assert!(ok, "kill -{sig} {} failed", self.pid());
    }

    /// Waits up to `bound` for the node to exit; its exit status, or `None` if it is still
    /// running.
    pub fn wait_exit(&mut self, bound: Duration) -> Option<std::process::ExitStatus> {
        let deadline = Instant::now() + bound;
        loop {
            if let Some(s) = self.child.try_wait().expect("try_wait") {
                return Some(s);
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The node's resident memory (VmRSS, kB).
    pub fn rss_kb(&self) -> u64 {
        vm_rss_kb(self.pid())
    }
}

/// VmRSS (kB) of process `pid`, from `/proc/PID/status`.
pub fn vm_rss_kb(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("read /proc status");
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no VmRSS in /proc/{pid}/status"))
}

/// A long-running peer (`peer.py … hold`) that prints one JSON object per line; killed
/// (SIGKILL) when dropped.
pub struct PeerProc {
    child: Child,
    rx: mpsc::Receiver<Value>,
    stderr: Arc<Mutex<String>>,
    /// Every event received so far, in order.
    pub events: Vec<Value>,
}

impl PeerProc {
    /// Starts `peer.py ARGS` on `domain`.
    pub fn start(domain: u16, args: &[&str]) -> Self {
        claim(domain);
        let mut child = Command::new("bash")
            .arg("-c")
            .arg(r#". "$0" && exec python "$@""#)
            .arg(root().join(".peer/env.sh"))
            .arg(root().join("tests/peer/peer.py"))
            .arg("--timeout")
            .arg(TIMEOUT.as_secs().to_string())
            .args(args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the rclpy peer");
        let out = child.stdout.take().unwrap();
        let err = child.stderr.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if let Ok(v) = serde_json::from_str::<Value>(&line) {
                    let _ = tx.send(v);
                }
            }
        });
        let stderr = Arc::new(Mutex::new(String::new()));
        let e2 = Arc::clone(&stderr);
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                let mut e = e2.lock().unwrap();
                e.push_str(&line);
                e.push('\n');
            }
        });
        Self {
            child,
            rx,
            stderr,
            events: Vec::new(),
        }
    }

    /// Waits (up to [`TIMEOUT`]) for an event for which `pred` holds, or one already seen.
    pub fn wait_event(&mut self, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
        self.wait_event_from(0, what, pred)
    }

    /// As [`Self::wait_event`], among the events from number `from` on.
    pub fn wait_event_from(
        &mut self,
        from: usize,
        what: &str,
        pred: impl Fn(&Value) -> bool,
    ) -> Value {
        self.wait_event_within(from, what, pred, TIMEOUT)
    }

    /// As [`Self::wait_event_from`], waiting up to `timeout` (for a wait whose length the
    /// test itself bounds, such as a run of calls).
    pub fn wait_event_within(
        &mut self,
        from: usize,
        what: &str,
        pred: impl Fn(&Value) -> bool,
        timeout: Duration,
    ) -> Value {
        if let Some(e) = self.events.iter().skip(from).find(|e| pred(e)) {
            return e.clone();
        }
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(e) => {
                    self.events.push(e.clone());
                    if pred(&e) {
                        return e;
                    }
                }
                Err(_) => panic!(
                    "peer: no {what} after {timeout:?}; events {:?}; stderr:\n{}",
                    self.events,
                    self.stderr.lock().unwrap()
                ),
            }
        }
    }

    /// Takes in the events that have arrived meanwhile.
    pub fn drain(&mut self) {
        while let Ok(e) = self.rx.try_recv() {
            self.events.push(e);
        }
    }

    /// Writes one line to the peer's stdin.
    pub fn send_line(&mut self, line: &str) {
        let stdin = self.child.stdin.as_mut().expect("peer stdin");
        writeln!(stdin, "{line}").expect("write to the peer");
        stdin.flush().expect("flush to the peer");
    }

    /// The peer's stderr so far.
    pub fn stderr(&self) -> String {
        self.stderr.lock().unwrap().clone()
    }

    /// The peer's process id (the Python interpreter: the shell `exec`s it).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL: the peer vanishes without saying goodbye (no DDS participant disposal).
    pub fn kill9(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for PeerProc {
    fn drop(&mut self) {
        self.kill9();
    }
}

/// The `p`-quantile (0 ≤ p ≤ 1) of sorted values, nearest rank.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let i = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// What [`run_measured`] saw of a process: its exit code, its output, and its peak resident
/// memory.
#[derive(Debug)]
pub struct Measured {
    /// The exit code (128 + the signal's number if a signal ended it, as GNU time reports it).
    pub code: Option<i32>,
    /// Its stdout.
    pub stdout: String,
    /// Its stderr (without GNU time's line).
    pub stderr: String,
    /// Its peak resident set size (kB), as GNU time measured it.
    pub max_rss_kb: u64,
}

/// Put before a command in `bash -c` (`exec {MEASURE} BIN …`) so that [`run_measured`] gets
/// that command's own peak RSS: GNU time forks it from its own small process and reports its
/// `ru_maxrss`. (wait4 on a child spawned by the test process itself is no use: posix_spawn
/// shares the test process's memory until exec, and the kernel counts that memory's peak, a few
/// hundred MB while the whole suite runs, into the child's `ru_maxrss`.)
pub const MEASURE: &str = "/usr/bin/time -q -f 'hopf-test peak RSS: %M kB'";

/// Runs `cmd` (a `bash -c` line using [`MEASURE`]) to its end; its exit code, output and peak
/// resident memory.
pub fn run_measured(cmd: &mut Command) -> Measured {
    assert!(
        std::path::Path::new("/usr/bin/time").exists(),
        "GNU time (/usr/bin/time, Debian package `time`) is needed to measure a command's peak RSS"
    );
    let out = cmd
        .stdin(Stdio::null())
        .output()
        .expect("start the command");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let (max_rss_kb, rest): (Vec<&str>, Vec<&str>) = stderr
        .lines()
        .partition(|l| l.starts_with("hopf-test peak RSS: "));
    let max_rss_kb = max_rss_kb
        .last()
        .and_then(|l| {
            l["hopf-test peak RSS: ".len()..]
                .strip_suffix(" kB")?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no peak RSS from GNU time (was MEASURE used?): {stderr}"));
    Measured {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: rest.join("\n"),
        max_rss_kb,
    }
}

/// The home directory the doc lines are word-split with ([`bash_words`]): a `~` bash expanded
/// shows as this prefix.
pub const DOCS_HOME: &str = "/docs-test-home";

/// One command line of a fenced ```bash or ```sh block of a doc file.
#[derive(Debug, Clone)]
pub struct DocLine {
    /// `README.md`, `docs/ros.md`.
    pub file: &'static str,
    /// The line number of its first line.
    pub line: usize,
    /// The command as bash reads it: continuations (`\` at the end) joined.
    pub text: String,
}

impl std::fmt::Display for DocLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.line, self.text)
    }
}

/// Every command line of the fenced ```bash and ```sh blocks of README.md and docs/ros.md, in
/// order: continuations joined, blank lines and lines that are only a comment dropped
/// (a comment after a command stays: bash drops it).
pub fn doc_command_lines() -> Vec<DocLine> {
    let mut out = Vec::new();
    for file in ["README.md", "docs/ros.md"] {
        let text = std::fs::read_to_string(root().join(file)).unwrap();
        let mut in_block = false;
        let mut cur: Option<DocLine> = None;
        for (i, l) in text.lines().enumerate() {
            if let Some(lang) = l.strip_prefix("```") {
                in_block = !in_block && (lang == "bash" || lang == "sh");
                continue;
            }
            if !in_block {
                continue;
            }
            let c = cur.get_or_insert_with(|| DocLine {
                file,
                line: i + 1,
                text: String::new(),
            });
            if c.text.is_empty() && (l.trim().is_empty() || l.trim_start().starts_with('#')) {
                cur = None;
                continue;
            }
            match l.strip_suffix('\\') {
                Some(head) => c.text.push_str(head),
                None => {
                    c.text.push_str(l);
                    out.extend(cur.take());
                }
            }
        }
        assert!(
            cur.is_none() && !in_block,
            "{file}: an unclosed block or continuation"
        );
    }
    out
}

/// The words bash makes of the first command of `line` (word splitting, quote removal, tilde
/// expansion with `HOME` = [`DOCS_HOME`]; no globbing), from bash itself: `eval "set -- LINE"`
/// in a scratch directory with no `PATH`, so that nothing but bash's builtins could run (a
/// redirection creates its file there). A line with a command substitution is refused.
pub fn bash_words(line: &str) -> Vec<String> {
    let code = without_comment(line);
    assert!(
        !code.contains('`') && !code.contains("$("),
        "a doc line with a command substitution, not word-split here: {line}"
    );
    let scratch = std::env::temp_dir().join(format!("hopf-docwords-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            r#"HOME={DOCS_HOME}; PATH=/nonexistent; set -f; eval "set -- $1" 2>/dev/null; printf '%s\0' "$@""#
        ))
        .arg("bash")
        .arg(line)
        .current_dir(&scratch)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    std::fs::remove_dir_all(&scratch).ok();
    String::from_utf8(out.stdout)
        .unwrap()
        .split_terminator('\0')
        .map(str::to_string)
        .collect()
}

/// `line` up to its comment: an unquoted `#` at the start of a word (a guard's view of bash's
/// rule; bash itself does the splitting).
fn without_comment(line: &str) -> &str {
    let (mut single, mut double, mut prev) = (false, false, ' ');
    for (i, c) in line.char_indices() {
        match c {
            '\'' if !double => single = !single,
            '"' if !single && prev != '\\' => double = !double,
            '#' if !single && !double && prev.is_whitespace() => return &line[..i],
            _ => {}
        }
        prev = c;
    }
    line
}

/// The environment assignments of a command line (`NAME=VALUE` before the program).
pub type Assignments = Vec<(String, String)>;

/// How a doc line runs the program, if it does: the environment assignments before it and the
/// arguments after `./target/release/hopf-wheelset` or `cargo run --release --`.
pub fn program_args(words: &[String]) -> Option<(Assignments, Vec<String>)> {
    let assignments = words
        .iter()
        .take_while(|w| {
            w.split_once('=').is_some_and(|(k, _)| {
                !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            })
        })
        .count();
    let env = words[..assignments]
        .iter()
        .map(|w| {
            let (k, v) = w.split_once('=').unwrap();
            (k.to_string(), v.to_string())
        })
        .collect();
    let rest = &words[assignments..];
    let args = match rest {
        [p, args @ ..] if p == "./target/release/hopf-wheelset" => args,
        [c, r, rel, dd, args @ ..]
            if c == "cargo" && r == "run" && rel == "--release" && dd == "--" =>
        {
            args
        }
        _ => return None,
    };
    Some((env, args.to_vec()))
}
