//! The command lines of README.md and docs/ros.md work when pasted into bash (issue 25). Every
//! line of their fenced ```bash and ```sh blocks ([`doc_command_lines`]) is word-split by bash
//! itself ([`bash_words`]) and
//! - no `-r` / `--remap` argument begins with a `~` bash expanded (an unquoted
//!   `-r ~/forward_speed:=…` reaches a node as `-r /root/forward_speed:=…`, a rule that renames
//!   nothing);
//! - every line that runs the program without `node` (`./target/release/hopf-wheelset ARGS`,
//!   `cargo run --release -- ARGS`) is run with the built binary and those words, in a scratch
//!   directory with the repository's `params/` (so `> b.json` and `plot --out figs` write
//!   there), and must succeed: exit 0, `--json` output that parses, `--out DIR` filled;
//! - the node lines (`… node …`) are started by `ros_graph::the_node_lines_of_the_docs_start_with_every_remap_rule_used`
//!   (DDS: in the namespace);
//! - every other line is one of the kinds listed in [`NOT_RUN`], with why it is not run here; a
//!   line of another kind fails the test until it is run or listed.

use crate::common::*;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// The doc lines not run here, by how they start, and why.
pub const NOT_RUN: &[(&str, &str)] = &[
    (
        "ros2 ",
        "the ROS 2 CLI: ros2cli has no PyPI wheels, so it is not installed here; the interop tests do the same operations through rclpy",
    ),
    (
        "cargo build --release",
        "the build `cargo test --release` itself made (the tests run its binary)",
    ),
    (
        "cargo bench",
        "the benchmarks (minutes; benches/README.md, run by .ci/run in short mode)",
    ),
    ("scripts/test.sh", "the test command that runs this test"),
    (
        "source ",
        "the colcon workspace steps: tests/msg_colcon_build.rs builds such a workspace of its own against the Jazzy wheels (no /opt/ros here)",
    ),
    ("pip install ", "as `source `: installs into the user's Python"),
    ("mkdir -p ~/hopf_ws", "as `source `: the user's workspace"),
    ("ln -s /path/to/", "as `source `: the user's checkout"),
    (
        "colcon build",
        "as `source `: tests/msg_colcon_build.rs runs it in its own workspace",
    ),
];

/// Why `line` is not run, if it is of a listed kind.
fn not_run_because(line: &str) -> Option<&'static str> {
    NOT_RUN
        .iter()
        .find(|(start, _)| line.trim_start().starts_with(start))
        .map(|(_, why)| *why)
}

/// Runs the binary with `args` and `env` in `dir`, bounded: (exit code, stdout, stderr).
fn run_bounded(
    args: &[String],
    env: &[(String, String)],
    dir: &std::path::Path,
) -> (Option<i32>, Vec<u8>, String) {
    let child = Command::new(BIN)
        .args(args)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(Duration::from_secs(600)) {
        Ok(out) => {
            let out = out.unwrap();
            (
                out.status.code(),
                out.stdout,
                String::from_utf8_lossy(&out.stderr).into_owned(),
            )
        }
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!("`{args:?}` did not finish in 600 s");
        }
    }
}

#[test]
fn every_remap_rule_of_the_docs_survives_bash_and_every_cli_line_runs() {
    let lines = doc_command_lines();
    assert!(lines.len() > 40, "{} lines: {lines:#?}", lines.len());
    let scratch = std::env::temp_dir().join(format!("hopf-doclines-{}", std::process::id()));
    let (mut rules, mut tilde_rules, mut run, mut nodes) = (0, 0, 0, 0);
    for line in &lines {
        let words = bash_words(&line.text);
        assert!(!words.is_empty(), "{line}: no words");
        // `-r` is a remap rule only among the ROS arguments (`ros2 topic pub -r 20` is a rate)
        let ros_args = words
            .iter()
            .position(|w| w == "--ros-args")
            .map_or(0, |i| i + 1);
        for pair in words[ros_args.min(words.len())..].windows(2) {
            if ros_args > 0 && (pair[0] == "-r" || pair[0] == "--remap") {
                rules += 1;
                assert!(
                    !pair[1].starts_with(DOCS_HOME),
                    "{line}: bash expanded the `~` of the remap rule to `{}`: quote the rule",
                    pair[1]
                );
                tilde_rules += usize::from(pair[1].contains("~/"));
            }
        }
        match program_args(&words) {
            Some((_, args)) if args.first().is_some_and(|a| a == "node") => nodes += 1,
            Some((env, args)) => {
                // a fresh directory per line, with the repository's parameter files and docs
                let _ = std::fs::remove_dir_all(&scratch);
                std::fs::create_dir_all(&scratch).unwrap();
                std::os::unix::fs::symlink(root().join("params"), scratch.join("params")).unwrap();
                // the study files the docs' study lines name (only those: a line writing
                // figures under docs/ must write into the scratch directory)
                std::fs::create_dir_all(scratch.join("docs")).unwrap();
                std::os::unix::fs::symlink(
                    root().join("docs/studies"),
                    scratch.join("docs/studies"),
                )
                .unwrap();
                let (code, stdout, stderr) = run_bounded(&args, &env, &scratch);
                assert_eq!(code, Some(0), "{line}: {stderr}");
                if args.iter().any(|a| a == "--json") {
                    serde_json::from_slice::<serde_json::Value>(&stdout)
                        .unwrap_or_else(|e| panic!("{line}: not JSON: {e}"));
                }
                match args.iter().position(|a| a == "--out") {
                    Some(i) => {
                        let dir = scratch.join(&args[i + 1]);
                        let files = std::fs::read_dir(&dir)
                            .unwrap_or_else(|e| panic!("{line}: {}: {e}", dir.display()))
                            .count();
                        assert!(files > 0, "{line}: nothing written to {}", dir.display());
                    }
                    None => assert!(!stdout.is_empty(), "{line}: printed nothing"),
                }
                run += 1;
            }
            None => assert!(
                not_run_because(&line.text).is_some(),
                "{line}: neither run nor listed in docs_commands::NOT_RUN (words {words:?})"
            ),
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    // the lines of both files were seen: the CLI lines of README.md, the node lines and their
    // quoted `~/` rules of both
    assert!(run >= 10, "{run} CLI lines run");
    assert!(nodes >= 7, "{nodes} node lines");
    assert!(
        rules >= 10 && tilde_rules >= 4,
        "{rules} remap rules, {tilde_rules} with `~/`"
    );
}
