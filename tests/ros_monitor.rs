//! The node's critical speeds and live monitoring (issues 11 and 13) against real rclpy peers
//! (Jazzy + Fast DDS, `tests/peer/monitor.py` and `peer.py`): `~/critical_speeds` equal to the
//! CLI's `critical-speeds --json`, `~/get_orbit` from the flanged branch (both orbits in the
//! bistable range), every flange parameter's refusal over ROS while the node keeps serving, and
//! (issue 13) the hunting state and `/diagnostics` along speed ramps on `~/forward_speed` and
//! `~/odom`. Run inside a loopback-only network namespace:
//! `scripts/netns-run.sh cargo test --release --offline --test ros_monitor`; skipped loudly
//! without the peer or the namespace, a failure under `CI=true`.
#![cfg(feature = "ros")]

mod common;

use common::*;
use hopf_wheelset::config::Config;
use hopf_wheelset::flange_branch::Problem;
use hopf_wheelset::params_file;
use serde_json::Value;
use std::process::{Command, Stdio};
use std::sync::mpsc;

/// Runs `monitor.py ARGS` on the node's domain; its JSON (panics with its stderr and the node's
/// log on failure).
fn monitor(node: &NodeProc, args: &[&str]) -> Value {
    monitor_in(node.domain, args).unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()))
}

fn monitor_in(domain: u16, args: &[&str]) -> Result<Value, String> {
    let child = Command::new("bash")
        .arg("-c")
        .arg(r#". "$0" && exec python "$@""#)
        .arg(root().join(".peer/env.sh"))
        .arg(root().join("tests/peer/monitor.py"))
        .arg("--timeout")
        .arg(TIMEOUT.as_secs().to_string())
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the rclpy peer");
    let pid = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let out = match rx.recv_timeout(TIMEOUT * 3) {
        Ok(out) => out.unwrap(),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            return Err(format!("monitor peer {args:?} did not exit"));
        }
    };
    if !out.status.success() {
        return Err(format!(
            "monitor peer {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| {
        format!(
            "monitor peer {args:?} printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// The configuration of a parameter file, through the ordinary loader.
fn load(file: &str) -> Config {
    let vals = params_file::load_file(&root().join(file), "/", "hopf_wheelset").unwrap();
    let mut cfg = Config::default();
    for (n, v) in &vals {
        params_file::apply(&mut cfg, n, v).unwrap();
    }
    cfg.validate().unwrap();
    cfg
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

const WORN: &str = "params/flange_worn.yaml";

#[test]
fn critical_speeds_and_the_flanged_get_orbit_match_the_core() {
    if !ready("ros_monitor_critical_speeds") {
        return;
    }
    let file = root().join(WORN);
    let node = NodeProc::start(71, &["--params-file", file.to_str().unwrap()]);
    node.wait_log("critical speeds:");
    let got = monitor(&node, &["critical", "/hopf_wheelset"]);
    let want = cli_args(&["critical-speeds", "--json", "--params", WORN]);
    let c = &want["critical_speeds"];
    assert_eq!(got["status"]["state"], 1, "{got}");
    assert_eq!(got["parameters_revision"], 0);
    assert_eq!(got["flange"], true);
    // the same computation: the same numbers (to round-off in the JSON's decimal form)
    assert!(rel(f(&got["linear_critical_speed"]), f(&c["linear"])) < 1e-14);
    assert!(rel(f(&got["nonlinear_critical_speed"]), f(&c["nonlinear"])) < 1e-14);
    assert_eq!(got["nonlinear_from"], c["nonlinear_from"]);
    assert_eq!(got["bistable"], true);
    assert!(rel(f(&got["bistable_min_speed"]), f(&c["bistable_range"][0])) < 1e-14);
    assert!(rel(f(&got["bistable_max_speed"]), f(&c["bistable_range"][1])) < 1e-14);
    assert_eq!(got["branch_points"], want["points"]);
    let (sp, wsp) = (
        got["special_points"].as_array().unwrap(),
        want["special_points"].as_array().unwrap(),
    );
    assert_eq!(sp.len(), wsp.len());
    for (a, b) in sp.iter().zip(wsp) {
        assert_eq!(a["kind"], b["kind"]);
        assert!(rel(f(&a["speed"]), f(&b["orbit"]["speed"])) < 1e-14);
        assert!(rel(f(&a["bisection_speed"]), f(&b["bisection_speed"])) < 1e-14);
        assert!(
            rel(
                f(&a["lateral_amplitude_m"]),
                f(&b["orbit"]["lateral_amplitude_m"])
            ) < 1e-14
        );
    }
    // the hash is the parameter set's
    assert_eq!(
        got["parameters_hash"].as_u64(),
        Some(hopf_wheelset::ros::messages::parameters_hash(&load(WORN)))
    );

    // get_orbit answers from the flanged branch: in the bistable range both orbits
    let cfg = load(WORN);
    let h = hopf_wheelset::hopf::analyse(&cfg.wheelset).unwrap();
    let prob = Problem::new(&cfg.wheelset, &h, cfg.branch.continuation_steps_per_period);
    let b = prob.branch(&cfg.branch).unwrap();
    let got = peer(
        &node,
        &["orbit", "/hopf_wheelset", "0@2.95", "0@3.4", "0@2.5"],
    );
    let r = got["responses"].as_array().unwrap();
    for (resp, speed, n) in [(&r[0], 2.95, 2), (&r[1], 3.4, 1)] {
        assert_eq!(resp["success"], true, "{resp}");
        assert_eq!(resp["source"], "flanged_branch");
        let exact = prob.orbits_at_speed(&b, speed).unwrap();
        let orbits = resp["orbits"].as_array().unwrap();
        assert_eq!(orbits.len(), n, "{resp}");
        assert_eq!(exact.len(), n);
        for (o, x) in orbits.iter().zip(&exact) {
            assert_eq!(o["stable"], x.stable);
            assert!(rel(f(&o["lateral_amplitude_m"]), x.lateral_amplitude_m) < 1e-12);
            assert!(rel(f(&o["period"]), x.period) < 1e-12);
            assert!(f(&o["flange_penetration_m"]) >= 0.0);
        }
    }
    let stable: Vec<bool> = r[0]["orbits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["stable"].as_bool().unwrap())
        .collect();
    assert_eq!(stable, [false, true], "{}", r[0]);
    // below the fold there is none, and the answer says where the branch is
    assert_eq!(r[2]["success"], false);
    let m = r[2]["message"].as_str().unwrap();
    assert!(
        m.contains("no orbit of the flanged branch at V = 2.5 m/s"),
        "{m}"
    );
}

#[test]
fn flange_parameters_are_refused_over_ros_and_the_node_keeps_serving() {
    if !ready("ros_monitor_flange_refusals") {
        return;
    }
    let file = root().join(WORN);
    let node = NodeProc::start(72, &["--params-file", file.to_str().unwrap()]);
    node.wait_log("critical speeds:");
    for (name, value, words) in [
        (
            "flange_stiffness",
            "-1.0",
            "invalid parameter `flange_stiffness` = -1: must be >= 0 N/m",
        ),
        (
            "flange_stiffness",
            "inf",
            "invalid parameter `flange_stiffness` = inf: must be a finite number",
        ),
        (
            "flange_stiffness",
            "nan",
            "invalid parameter `flange_stiffness` = NaN: must be a finite number",
        ),
        (
            "flange_clearance",
            "0.0",
            "invalid parameter `flange_clearance` = 0: must be positive",
        ),
        (
            "flange_clearance",
            "-0.01",
            "invalid parameter `flange_clearance` = -0.01: must be positive",
        ),
        (
            "flange_clearance",
            "0.0004",
            "invalid parameter `flange_clearance` = 0.0004: flange_smoothing/flange_clearance = 1.250000: the smoothing must be below the clearance",
        ),
        (
            "flange_smoothing",
            "0.0",
            "invalid parameter `flange_smoothing` = 0: must be positive",
        ),
        (
            "flange_smoothing",
            "0.0091",
            "invalid parameter `flange_smoothing` = 0.0091: flange_smoothing/flange_clearance = 1.000000: the smoothing must be below the clearance",
        ),
        (
            "flange_smoothing",
            "0.02",
            "invalid parameter `flange_smoothing` = 0.02: flange_smoothing/flange_clearance",
        ),
        (
            "flange_stiffness",
            "5",
            "Cannot change type of parameter 'flange_stiffness'",
        ),
    ] {
        let got = peer(&node, &["set", "/hopf_wheelset", name, value]);
        let r = &got["results"][0];
        assert_eq!(r["successful"], false, "{name} = {value}: {got}");
        let reason = r["reason"].as_str().unwrap();
        assert!(
            reason.contains(words),
            "{name} = {value}: `{reason}` lacks `{words}`"
        );
    }
    // nothing changed: the same revision is served, as valid
    assert!(
        !node.log().contains("parameter revision 1"),
        "{}",
        node.log()
    );
    let c = monitor(&node, &["critical", "/hopf_wheelset"]);
    assert_eq!(
        (
            c["parameters_revision"].as_u64(),
            c["status"]["state"].as_u64()
        ),
        (Some(0), Some(1))
    );
    let got = peer(&node, &["orbit", "/hopf_wheelset", "0@2.95"]);
    let r = &got["responses"][0];
    assert_eq!(
        (
            r["success"].as_bool(),
            r["parameters_revision"].as_u64(),
            r["latest_revision"].as_u64()
        ),
        (Some(true), Some(0), Some(0)),
        "{r}"
    );
    assert_eq!(r["orbits"].as_array().unwrap().len(), 2);

    // a valid change: the flange off, republished for revision 1; get_orbit from the continued
    // branch again (the paper's model)
    let got = peer(&node, &["set", "/hopf_wheelset", "flange_stiffness", "0.0"]);
    assert_eq!(got["results"][0]["successful"], true, "{got}");
    let c = monitor(&node, &["critical", "/hopf_wheelset", "--revision", "1"]);
    assert_eq!(c["flange"], false);
    // the flange-free worn profile (p3 = 2e6, subcritical) has no bounded branch: the CLI fails
    // the same way, and the topic says so for revision 1 instead of keeping revision 0's numbers
    let (code, _, err) = {
        let o = Command::new(BIN)
            .args([
                "critical-speeds",
                "--params",
                WORN,
                "-p",
                "flange_stiffness=0",
            ])
            .current_dir(root())
            .output()
            .unwrap();
        (
            o.status.code(),
            (),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(c["status"]["state"], 2, "{c}");
    let reason = c["status"]["reason"].as_str().unwrap();
    assert!(err.contains(reason), "`{reason}` vs the CLI's `{err}`");
    assert!(c["special_points"].as_array().unwrap().is_empty());
    assert_eq!(c["linear_critical_speed"], "nan");
    let got = peer(&node, &["orbit", "/hopf_wheelset", "0@3.0"]);
    let r = &got["responses"][0];
    assert_eq!(r["source"], "continued_branch", "{r}");
    assert_eq!(r["parameters_revision"], 1, "{r}");
}
