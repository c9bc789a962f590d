//! The action `~/compute_stability_chart` against rclpy's `ActionClient` (ROS 2 Jazzy, Fast DDS,
//! `tests/peer/chart_peer.py`): feedback, the result and the latched `~/stability_chart`, a
//! cancel mid-way, bad goals rejected with the reason on `/rosout`, two clients at once (the
//! second queued), and a late GetResult. Same harness and rules as `ros_interop.rs`: only inside
//! a loopback-only network namespace (`scripts/netns-run.sh`), each test on its own domain.
//!
//! The charts are small (a few values of p3 on `params/flange_worn.yaml`, one flanged branch of
//! about 0.4 s per value), so each test takes a few seconds.
#![cfg(feature = "ros")]

mod common;

use common::*;
use serde_json::Value;
use std::process::{Command, Stdio};

/// `GoalStatus` codes (action_msgs/msg/GoalStatus).
const ACCEPTED: u64 = 1;
const EXECUTING: u64 = 2;
const SUCCEEDED: u64 = 4;
const CANCELED: u64 = 5;

/// Runs `chart_peer.py ARGS` on the node's domain; its JSON.
fn chart_peer(node: &NodeProc, args: &[&str]) -> Value {
    let out = Command::new("bash")
        .arg("-c")
        .arg(r#". "$0" && exec timeout 150 python "$@""#)
        .arg(root().join(".peer/env.sh"))
        .arg(root().join("tests/peer/chart_peer.py"))
        .arg("--timeout")
        .arg(TIMEOUT.as_secs().to_string())
        .args(args)
        .env("ROS_DOMAIN_ID", node.domain.to_string())
        .stdin(Stdio::null())
        .output()
        .expect("start the rclpy peer");
    assert!(
        out.status.success(),
        "peer {args:?} failed: {}\nnode log:\n{}",
        String::from_utf8_lossy(&out.stderr),
        node.log()
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "peer printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

fn worn_node(domain: u16) -> NodeProc {
    let node = NodeProc::start(domain, &["--params-file", "params/flange_worn.yaml"]);
    node.wait_log("compute_stability_chart");
    node
}

fn arr(v: &Value) -> &Vec<Value> {
    v.as_array().unwrap_or_else(|| panic!("not an array: {v}"))
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

#[test]
fn feedback_arrives_and_the_result_is_the_chart_also_latched() {
    if !ready("action_feedback") {
        return;
    }
    let node = worn_node(61);
    let got = chart_peer(
        &node,
        &["goal", "/hopf_wheelset", "p3", "2e4", "2e6", "4", "--log"],
    );
    assert_eq!(got["accepted"], Value::Bool(true), "{got}");
    assert_eq!(u(&got["status"]), SUCCEEDED, "{got}");
    let r = &got["result"];
    assert_eq!(r["complete"], Value::Bool(true));
    assert!(
        r["status_text"].as_str().unwrap().starts_with("done"),
        "{r}"
    );
    let statuses: Vec<u64> = arr(&got["statuses"])
        .iter()
        .map(|s| u(&s["status"]))
        .collect();
    assert!(statuses.contains(&EXECUTING), "{statuses:?}");

    // feedback: both phases in order, counts rising within a phase, at least one per flanged
    // branch (each about 0.4 s, far longer than the 50 ms pacing). The node's last feedback
    // (`done`) goes out just before the result; rclpy drops a goal's feedback that it handles
    // after the result (its feedback callback is gone), so it may or may not be seen here.
    let fb = arr(&got["feedback"]);
    let phases: Vec<&str> = fb.iter().map(|f| f["phase"].as_str().unwrap()).collect();
    assert_eq!(phases.first(), Some(&"hopf_curve"), "{phases:?}");
    let rank = |p: &str| {
        ["hopf_curve", "fold_curve", "done"]
            .iter()
            .position(|q| *q == p)
    };
    assert!(
        phases
            .windows(2)
            .all(|w| rank(w[0]) <= rank(w[1]) && rank(w[1]).is_some()),
        "{phases:?}"
    );
    let folds: Vec<&Value> = fb.iter().filter(|f| f["phase"] == "fold_curve").collect();
    assert!(folds.len() >= 4, "one feedback per branch: {phases:?}");
    assert_eq!(u(&folds.last().unwrap()["points_done"]), 4);
    for w in folds.windows(2) {
        assert!(u(&w[1]["points_done"]) > u(&w[0]["points_done"]));
    }
    assert!(fb.iter().all(|f| u(&f["points_total"]) == 4));
    let last_fold = folds.last().unwrap();
    assert_eq!(last_fold["has_latest"], Value::Bool(true));
    // paced: no more than one per 50 ms over the computation
    let span = f(&fb.last().unwrap()["t"]) - f(&fb[0]["t"]);
    assert!(
        (fb.len() as f64) <= span / 0.05 + 3.0,
        "{} feedback messages in {span} s",
        fb.len()
    );

    // the numbers: as `hopf-wheelset critical-speeds` at each p3 (same parameters)
    let hopf = arr(&r["hopf_curve"]);
    let points = arr(&r["points"]);
    assert_eq!((hopf.len(), points.len()), (4, 4));
    let p3: Vec<f64> = hopf.iter().map(|h| f(&h["parameter_value"])).collect();
    assert_eq!((p3[0], p3[3]), (2e4, 2e6), "{p3:?}");
    for (i, v) in p3.iter().enumerate() {
        let want = cli_args(&[
            "critical-speeds",
            "--json",
            "--params",
            "params/flange_worn.yaml",
            "-p",
            &format!("p3={v}"),
        ]);
        let cs = &want["critical_speeds"];
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(f(&hopf[i]["critical_speed"]), f(&cs["linear"])) < 1e-12);
        assert!(rel(f(&points[i]["linear_critical_speed"]), f(&cs["linear"])) < 1e-12);
        let nl = f(&cs["nonlinear"]);
        assert!(
            rel(f(&points[i]["nonlinear_critical_speed"]), nl) < 1e-8,
            "p3 = {v}: {} vs {nl}",
            points[i]
        );
        assert_eq!(points[i]["regime"], "subcritical_with_fold");
    }
    assert_eq!(arr(&r["fold_curve"]).len(), 4);
    // the latched topic carries the same chart
    assert_eq!(got["latched"], *r);
}

#[test]
fn a_cancel_mid_way_gives_a_partial_result_within_one_step() {
    if !ready("action_cancel") {
        return;
    }
    let node = worn_node(62);
    let got = chart_peer(
        &node,
        &[
            "goal",
            "/hopf_wheelset",
            "p3",
            "2e4",
            "2e6",
            "12",
            "--log",
            "--cancel-after-phase",
            "fold_curve",
        ],
    );
    assert_eq!(u(&got["status"]), CANCELED, "{got}");
    assert_eq!(u(&got["cancel"]["return_code"]), 0, "{got}");
    assert_eq!(u(&got["cancel"]["goals_canceling"]), 1);
    let r = &got["result"];
    assert_eq!(r["complete"], Value::Bool(false));
    assert!(
        r["status_text"].as_str().unwrap().contains("cancelled"),
        "{r}"
    );
    // the partial chart: the whole Hopf curve, part of the fold phase
    assert_eq!(arr(&r["hopf_curve"]).len(), 12);
    let done = arr(&r["points"]).len();
    assert!((1..12).contains(&done), "{done} chart points");
    assert_eq!(arr(&r["fold_curve"]).len(), done);
    // within one step (one flanged branch, about 0.4 s; bound 3 s for a loaded machine)
    let waited = f(&got["result_t"]) - f(&got["cancel"]["sent_t"]);
    assert!(waited < 3.0, "result {waited} s after the cancel");
    // nothing partial is latched
    assert!(got["latched"].is_null(), "{}", got["latched"]);
}

#[test]
fn bad_goals_are_rejected_with_the_reason_on_rosout() {
    if !ready("action_bad") {
        return;
    }
    let node = worn_node(63);
    let got = chart_peer(&node, &["bad", "/hopf_wheelset"]);
    let logs: Vec<&str> = arr(&got["rosout"])
        .iter()
        .map(|l| l["msg"].as_str().unwrap())
        .collect();
    for (case, says) in [
        ("unknown_parameter", "unknown parameter `p33`"),
        (
            "not_a_model_parameter",
            "unknown parameter `epsilon_points`",
        ),
        ("empty_range", "is empty"),
        ("nan_range", "must be finite"),
        ("infinite_range", "must be finite"),
        ("too_many_points", "points = 100000"),
        ("too_few_points", "points = 1:"),
        ("log_across_zero", "log spacing over -5000 to 6000"),
        ("invalid_value_in_range", "`mass` = -1"),
    ] {
        assert_eq!(got[case]["accepted"], Value::Bool(false), "{case}: {got}");
        assert!(
            logs.iter()
                .any(|l| l.contains("rejected") && l.contains(says)),
            "{case}: no /rosout line saying `{says}`: {logs:#?}"
        );
    }
    // and a good goal is still served afterwards
    let ok = chart_peer(&node, &["goal", "/hopf_wheelset", "p3", "2e4", "2e5", "2"]);
    assert_eq!(u(&ok["status"]), SUCCEEDED, "{ok}");
}

#[test]
fn two_clients_at_once_the_second_goal_waits_for_the_first() {
    if !ready("action_two") {
        return;
    }
    let node = worn_node(64);
    let got = chart_peer(
        &node,
        &["two", "/hopf_wheelset", "p3", "2e4", "2e6", "3", "--log"],
    );
    let runs = arr(&got["runs"]);
    assert!(
        runs.iter().all(|r| r["accepted"] == Value::Bool(true)),
        "{got}"
    );
    assert!(runs.iter().all(|r| u(&r["status"]) == SUCCEEDED), "{got}");
    let (first, second) = if f(&runs[0]["result_t"]) < f(&runs[1]["result_t"]) {
        (&runs[0], &runs[1])
    } else {
        (&runs[1], &runs[0])
    };
    // the second was accepted and waited (ACCEPTED) while the first ran, then executed
    let st = |r: &Value, code: u64| {
        arr(&r["statuses"])
            .iter()
            .find(|s| u(&s["status"]) == code)
            .map(|s| f(&s["t"]))
    };
    assert!(st(second, ACCEPTED).is_some(), "{second}");
    let second_ran = st(second, EXECUTING).expect("the second goal executed");
    let first_done = st(first, SUCCEEDED).unwrap_or(f(&first["result_t"]));
    assert!(
        second_ran >= first_done - 0.1,
        "the second goal started at {second_ran} s, the first ended at {first_done} s"
    );
    // its feedback only once it ran
    assert!(!arr(&second["feedback"]).is_empty());
    // the same goal, the same chart
    let strip = |r: &Value| {
        let mut r = r["result"].clone();
        r["compute_time"] = Value::Null;
        r["status_text"] = Value::Null;
        r
    };
    assert_eq!(strip(first), strip(second));
}

#[test]
fn a_late_get_result_gets_the_kept_result() {
    if !ready("action_late") {
        return;
    }
    let node = worn_node(65);
    let got = chart_peer(
        &node,
        &[
            "goal",
            "/hopf_wheelset",
            "p3",
            "2e4",
            "2e6",
            "2",
            "--log",
            "--late-result",
        ],
    );
    assert_eq!(u(&got["status"]), SUCCEEDED, "{got}");
    let r = &got["result"];
    assert_eq!(r["complete"], Value::Bool(true));
    assert_eq!(arr(&r["points"]).len(), 2);
    // the GetResult went out after the goal had ended (a second after its terminal status)
    let ended = arr(&got["statuses"])
        .iter()
        .find(|s| u(&s["status"]) == SUCCEEDED)
        .map(|s| f(&s["t"]))
        .expect("the status topic showed SUCCEEDED");
    assert!(f(&got["result_t"]) > ended + 0.9, "{got}");
}
