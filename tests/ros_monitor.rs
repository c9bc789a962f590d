//! The node's critical speeds and live monitoring (issues 11 and 13) against real rclpy peers
//! (Jazzy + Fast DDS, `tests/peer/monitor.py` and `peer.py`): `~/critical_speeds` equal to the
//! CLI's `critical-speeds --json`, `~/get_orbit` from the flanged branch (both orbits in the
//! bistable range), every flange parameter's refusal over ROS while the node keeps serving, and
//! (issue 13) the hunting state and `/diagnostics` along speed ramps on `~/forward_speed` and
//! `~/odom`. Run inside a loopback-only network namespace:
//! `scripts/netns-run.sh cargo test --release --offline --test suite ros_monitor::`; skipped loudly
//! without the peer or the namespace, a failure under `CI=true`.
#![cfg(feature = "ros")]

use crate::common::*;
use hopf_wheelset::branch::flange::Problem;
use hopf_wheelset::config::Config;
use hopf_wheelset::params_file;
use serde_json::Value;
use std::process::Command;
use std::time::Instant;

/// Runs `monitor.py ARGS` on the node's domain; its JSON (panics with its stderr and the node's
/// log on failure).
fn monitor(node: &NodeProc, args: &[&str]) -> Value {
    monitor_in(node.domain, args).unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()))
}

fn monitor_in(domain: u16, args: &[&str]) -> Result<Value, String> {
    peer_script_in("monitor.py", domain, args)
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
    // issue 25: Weber's sweep cannot start on this profile; that is a WARN saying what failed
    // (before: an INFO line "0 branch points up to V = NaN m/s"), on stderr and /rosout
    let log = node.log();
    let weber = log
        .lines()
        .find(|l| l.contains("Weber's sweep"))
        .unwrap_or_else(|| panic!("no line about Weber's sweep:\n{log}"));
    let words = "parameter revision 0: Weber's sweep found no orbit (0 of 25)";
    assert!(
        weber.starts_with("[WARN]") && weber.contains(words),
        "{weber}"
    );
    assert!(
        weber.contains("Weber's iteration stopped converging at epsilon = 0.020000: an iterate left the domain")
            && !weber.contains("NaN m/s"),
        "{weber}"
    );
    let rosout = peer_script_in(
        "graph_peer.py",
        71,
        &["rosout", "hopf_wheelset", "--linger", "0.3"],
    )
    .unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()));
    let records = rosout["records"].as_array().unwrap();
    assert!(
        records
            .iter()
            .any(|r| r["level"] == 30 && r["msg"].as_str().is_some_and(|m| m.contains(words))),
        "{records:?}"
    );
    let got = monitor(&node, &["critical", "/hopf_wheelset"]);
    let want = cli_args(&["critical-speeds", "--json", "--params", WORN]);
    let c = &want["critical_speeds"];
    assert_eq!(got["status"]["state"], 1, "{got}");
    assert_eq!(got["parameters_revision"], 0);
    assert_eq!(got["flange"], true);
    // the same computation: the same numbers (to round-off in the JSON's decimal form)
    assert!(rel(f(&got["linear_critical_speed"]), f(&c["linear"])) < 1e-14);
    assert!(rel(f(&got["nonlinear_critical_speed"]), f(&c["nonlinear"])) < 1e-14);
    assert_eq!(
        f(&got["nonlinear_critical_speed_error"]),
        f(&c["nonlinear_error"])
    );
    assert_eq!(got["nonlinear_from"], c["nonlinear_from"]);
    assert_eq!(got["bistable"], true);
    assert!(rel(f(&got["bistable_min_speed"]), f(&c["bistable_range"][0])) < 1e-14);
    assert!(rel(f(&got["bistable_max_speed"]), f(&c["bistable_range"][1])) < 1e-14);
    assert_eq!(got["branch_points"], want["points"]);
    assert!(rel(f(&got["branch_min_speed"]), f(&c["branch_min_speed"])) < 1e-14);
    let (sp, wsp) = (
        got["special_points"].as_array().unwrap(),
        want["special_points"].as_array().unwrap(),
    );
    assert_eq!(sp.len(), wsp.len());
    for (a, b) in sp.iter().zip(wsp) {
        assert_eq!(a["kind"], b["kind"]);
        // the estimates, rounded to their errors as in the JSON
        assert_eq!(f(&a["speed"]), f(&b["speed"]["value"]));
        assert_eq!(f(&a["speed_error"]), f(&b["speed"]["error"]));
        assert_eq!(f(&a["period"]), f(&b["period"]["value"]));
        assert_eq!(f(&a["period_error"]), f(&b["period"]["error"]));
        assert!(rel(f(&a["bisection_speed"]), f(&b["bisection_speed"])) < 1e-14);
        assert_eq!(
            f(&a["lateral_amplitude_m"]),
            f(&b["lateral_amplitude_m"]["value"])
        );
        assert_eq!(f(&a["flange_penetration_m"]), f(&b["flange_penetration_m"]));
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

    // a valid change: the flange off, republished for revision 1 with revision 1's numbers.
    // The flange-free worn profile (p3 = 2e6, strongly subcritical) has only unstable orbits
    // down to V0/3: the nonlinear critical speed is unresolved, as the CLI says
    let got = peer(&node, &["set", "/hopf_wheelset", "flange_stiffness", "0.0"]);
    assert_eq!(got["results"][0]["successful"], true, "{got}");
    let c = monitor(&node, &["critical", "/hopf_wheelset", "--revision", "1"]);
    assert_eq!(c["flange"], false);
    assert_eq!(c["status"]["state"], 1, "{c}");
    let want = cli_args(&[
        "critical-speeds",
        "--json",
        "--params",
        WORN,
        "-p",
        "flange_stiffness=0",
    ]);
    let w = &want["critical_speeds"];
    assert_eq!(c["has_nonlinear_critical_speed"], false, "{c}");
    assert_eq!(c["nonlinear_from"], "unresolved", "{c}");
    assert_eq!(w["nonlinear_from"], "unresolved", "{want}");
    assert!(rel(f(&c["branch_min_speed"]), f(&w["branch_min_speed"])) < 1e-14);
    assert_eq!(c["branch_points"], want["points"]);
    // a second valid change whose branch fails (p3 = 1e9 without a flange: the start leaves
    // the domain even at 1/32 of its amplitude): the CLI fails the same way, and the topic says
    // so for revision 2 instead of keeping revision 1's numbers
    let got = peer(&node, &["set", "/hopf_wheelset", "p3", "1.0e9"]);
    assert_eq!(got["results"][0]["successful"], true, "{got}");
    let c = monitor(&node, &["critical", "/hopf_wheelset", "--revision", "2"]);
    let o = Command::new(BIN)
        .args([
            "critical-speeds",
            "--params",
            WORN,
            "-p",
            "flange_stiffness=0",
            "-p",
            "p3=1e9",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(c["status"]["state"], 2, "{c}");
    let reason = c["status"]["reason"].as_str().unwrap();
    assert!(err.contains(reason), "`{reason}` vs the CLI's `{err}`");
    assert!(c["special_points"].as_array().unwrap().is_empty());
    assert_eq!(c["linear_critical_speed"], "nan");
    assert_eq!(c["branch_min_speed"], "nan");
    let got = peer(&node, &["orbit", "/hopf_wheelset", "0@3.0"]);
    let r = &got["responses"][0];
    assert_eq!(r["source"], "continued_branch", "{r}");
    assert_eq!(r["parameters_revision"], 2, "{r}");
}

// ---- issue 13: live monitoring ---------------------------------------------------------------

/// A float of the peer's JSON (non-finite ones come as Python's repr: "nan", "inf").
fn fl(v: &Value) -> f64 {
    match v {
        Value::String(s) => s.parse().unwrap_or_else(|_| panic!("not a number: {v}")),
        _ => f(v),
    }
}

/// The flanged branch of `file` as the node computes it, and its problem's exact orbits.
struct Core {
    cfg: Config,
    branch: hopf_wheelset::branch::flange::FlangeBranch,
}

impl Core {
    fn new(file: &str) -> Self {
        let cfg = load(file);
        let branch = hopf_wheelset::ros::critical::compute(&cfg, ()).unwrap();
        Self { cfg, branch }
    }

    /// The stable orbit of largest max|y| at `speed` (Newton shooting at exactly that speed on
    /// the contact mesh), if any.
    fn stable_orbit(&self, speed: f64) -> Option<hopf_wheelset::branch::flange::FlangePoint> {
        let prob = Problem::new(
            &self.cfg.wheelset,
            &self.branch.hopf,
            self.cfg.branch.continuation_steps_per_period,
        );
        prob.orbits_at_speed(&self.branch, speed)
            .unwrap()
            .into_iter()
            .filter(|o| o.stable)
            .max_by(|a, b| a.lateral_amplitude_m.total_cmp(&b.lateral_amplitude_m))
    }
}

/// The regime constant expected at `speed` from the critical speeds message `c`.
fn expected_regime(speed: f64, c: &Value) -> u64 {
    let (v0, vn) = (
        fl(&c["linear_critical_speed"]),
        fl(&c["nonlinear_critical_speed"]),
    );
    if speed >= v0 {
        2
    } else if speed >= vn {
        1
    } else {
        0
    }
}

/// `xs` without repeats of the same value in a row.
fn runs<T: PartialEq + Copy>(xs: impl IntoIterator<Item = T>) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for x in xs {
        if out.last() != Some(&x) {
            out.push(x);
        }
    }
    out
}

/// `|got − want| ≤ bound` for the quantity `what` of the state `s`.
fn within_bound(what: &str, s: &Value, got: f64, bound: f64, want: f64) -> f64 {
    let err = (got - want).abs();
    assert!(
        err <= bound,
        "{what} at {} m/s: {got} vs {want}: error {err:e} > bound {bound:e}",
        s["speed"]
    );
    err / bound
}

/// Checks every hunting state of a ramp `out` against the critical speeds `c` and the core's
/// exact orbits, and the get_orbit answers against the states at the same speeds; returns the
/// largest error/bound ratio.
fn check_states(out: &Value, c: &Value, core: &Core, input: &str) -> f64 {
    let published: Vec<f64> = out["published"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| fl(&p["speed"]))
        .collect();
    let states: Vec<&Value> = out["states"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| published.contains(&fl(&s["measured_speed"])))
        .collect();
    // best effort in, on loopback: nearly all arrive (all, on an idle machine)
    assert!(
        states.len() * 10 >= published.len() * 9,
        "{} states for {} samples",
        states.len(),
        published.len()
    );
    let mut worst = 0.0f64;
    for s in &states {
        let v = fl(&s["speed"]);
        assert_eq!(v, fl(&s["measured_speed"]).abs(), "speed is |V|: {s}");
        assert_eq!(s["source"], input);
        assert_eq!(s["regime"].as_u64(), Some(expected_regime(v, c)), "{s}");
        assert_eq!(s["linear_critical_speed"], c["linear_critical_speed"]);
        assert_eq!(s["nonlinear_critical_speed"], c["nonlinear_critical_speed"]);
        assert_eq!(
            fl(&s["margin"]),
            fl(&c["nonlinear_critical_speed"]) - v,
            "{s}"
        );
        assert_eq!(s["parameters_revision"], 0);
        assert_eq!(s["latest_revision"], 0);
        let exact = core.stable_orbit(v);
        assert_eq!(s["has_orbit"].as_bool(), Some(exact.is_some()), "{s}");
        if let Some(x) = exact {
            let q = |k: &str| fl(&s[k]);
            worst = worst
                .max(within_bound(
                    "max|y|",
                    s,
                    q("lateral_amplitude"),
                    q("lateral_amplitude_error"),
                    x.lateral_amplitude_m,
                ))
                .max(within_bound(
                    "max|θ|",
                    s,
                    q("yaw_amplitude"),
                    q("yaw_amplitude_error"),
                    x.yaw_amplitude,
                ))
                .max(within_bound(
                    "period",
                    s,
                    q("period"),
                    q("period_error"),
                    x.period,
                ));
            assert_eq!(q("frequency"), 1.0 / q("period"));
        } else {
            assert!(fl(&s["lateral_amplitude"]).is_nan(), "{s}");
        }
    }
    // the regime sequence of the ramp 0.8 V0 → 1.5 V0
    assert_eq!(
        runs(states.iter().map(|s| s["regime"].as_u64().unwrap())),
        [0, 1, 2]
    );
    // ~/get_orbit at the same speeds: its stable orbit is the state's within the bound
    let orbits = out["orbits"].as_array().unwrap();
    let mut compared = 0;
    for o in orbits {
        let v = fl(&o["speed"]);
        let Some(s) = states.iter().find(|s| fl(&s["speed"]) == v) else {
            continue;
        };
        let stable = o["orbits"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|x| x["stable"] == true)
            .max_by(|a, b| fl(&a["lateral_amplitude_m"]).total_cmp(&fl(&b["lateral_amplitude_m"])));
        assert_eq!(s["has_orbit"].as_bool(), Some(stable.is_some()), "{s}\n{o}");
        if let Some(x) = stable {
            let q = |k: &str| fl(&s[k]);
            within_bound(
                "max|y| vs get_orbit",
                s,
                q("lateral_amplitude"),
                q("lateral_amplitude_error"),
                fl(&x["lateral_amplitude_m"]),
            );
            within_bound(
                "period vs get_orbit",
                s,
                q("period"),
                q("period_error"),
                fl(&x["period"]),
            );
            compared += 1;
        }
    }
    assert!(
        orbits.is_empty() || compared >= 3,
        "{compared} get_orbit answers compared"
    );
    worst
}

/// The value of key `k` in a DiagnosticStatus's key/value pairs.
fn value<'a>(st: &'a Value, k: &str) -> Option<&'a str> {
    st["values"]
        .as_array()
        .unwrap()
        .iter()
        .find(|kv| kv["key"] == k)
        .and_then(|kv| kv["value"].as_str())
}

/// Checks the `/diagnostics` of a ramp: one status named after the node, OK → WARN → ERROR
/// while the ramp runs (each level that of the regime at the speed it reports), STALE within
/// `timeout` + a period + 1 s after the publisher stopped, published at `rate`.
fn check_diagnostics(out: &Value, c: &Value, rate: f64, timeout: f64) {
    let diags: Vec<&Value> = out["diagnostics"].as_array().unwrap().iter().collect();
    let stopped = fl(&out["stopped_at"]);
    let mut levels = Vec::new();
    for d in &diags {
        let sts = d["status"].as_array().unwrap();
        assert_eq!(sts.len(), 1, "{d}");
        let st = &sts[0];
        assert_eq!(st["name"], "hopf_wheelset");
        // issue 25: not empty, the node's fully qualified name
        assert_eq!(st["hardware_id"], "/hopf_wheelset", "{st}");
        let level = st["level"].as_u64().unwrap();
        let msg = st["message"].as_str().unwrap();
        if let Some(v) = value(st, "speed (m/s)").map(|v| v.parse::<f64>().unwrap()) {
            for k in [
                "linear critical speed V0 (m/s)",
                "nonlinear critical speed (m/s)",
                "margin to the nonlinear critical speed (m/s)",
                "lateral amplitude (m)",
                "yaw amplitude (rad)",
                "period (s)",
                "frequency (Hz)",
                "speed age (s)",
            ] {
                assert!(value(st, k).is_some(), "no `{k}` in {st}");
            }
            if level != 3 {
                let want = expected_regime(v, c);
                assert_eq!(level, want, "{st}");
                let words = [
                    "stable: ",
                    "bistable: flange hunting possible after a disturbance, ",
                    "hunting: ",
                ][want as usize];
                assert!(msg.starts_with(words), "{msg}");
                if want == 1 {
                    assert!(msg.contains("m/s below V0"), "{msg}");
                }
            }
        }
        if levels.last().is_none_or(|(_, l)| *l != level) {
            eprintln!("/diagnostics level {level}: {msg}");
        }
        levels.push((fl(&d["received"]), level));
    }
    let during: Vec<u64> = runs(
        levels
            .iter()
            .filter(|(t, l)| *t < stopped && *l != 3)
            .map(|(_, l)| *l),
    );
    assert_eq!(during, [0, 1, 2], "levels while the ramp ran: {levels:?}");
    let stale = levels
        .iter()
        .find(|(t, l)| *t > stopped && *l == 3)
        .unwrap_or_else(|| panic!("no STALE after the publisher stopped: {levels:?}"));
    let delay = stale.0 - stopped;
    assert!(
        delay > timeout - 0.5 && delay < timeout + 1.0 / rate + 1.0,
        "STALE {delay:.2} s after the last sample (timeout {timeout} s)"
    );
    assert_eq!(levels.last().unwrap().1, 3);
    // the rate: median interval within 20 % of 1/rate
    let mut dt: Vec<f64> = levels.windows(2).map(|w| w[1].0 - w[0].0).collect();
    dt.sort_by(f64::total_cmp);
    let med = dt[dt.len() / 2];
    assert!(
        (med * rate - 1.0).abs() < 0.2,
        "/diagnostics every {med:.3} s, not 1/{rate} s"
    );
}

/// The node on the worn profile with `extra` ros-args, once its critical speeds are computed;
/// with the critical speeds message.
fn monitored_node(domain: u16, extra: &[&str]) -> (NodeProc, Value) {
    let file = root().join(WORN);
    let mut args = vec!["--params-file", file.to_str().unwrap()];
    args.extend_from_slice(extra);
    let node = NodeProc::start(domain, &args);
    node.wait_log("critical speeds:");
    let c = monitor(&node, &["critical", "/hopf_wheelset"]);
    (node, c)
}

#[test]
fn a_speed_ramp_on_forward_speed_gives_regimes_amplitudes_and_diagnostics() {
    if !ready("ros_monitor_forward_speed_ramp") {
        return;
    }
    let (rate, timeout) = (10.0, 1.5);
    let (node, c) = monitored_node(
        73,
        &["-p", "diagnostics_rate:=10.0", "-p", "speed_timeout:=1.5"],
    );
    let core = Core::new(WORN);
    let v0 = fl(&c["linear_critical_speed"]).to_string();
    let out = monitor(
        &node,
        &[
            "ramp",
            "/hopf_wheelset",
            "--v0",
            &v0,
            "--steps",
            "50",
            "--period",
            "0.08",
            "--orbit-every",
            "4",
            "--bad",
            "--linger",
            "3.0",
        ],
    );
    let worst = check_states(&out, &c, &core, "forward_speed");
    eprintln!("forward_speed ramp: largest error/bound {worst:.3}");
    check_diagnostics(&out, &c, rate, timeout);
    // Float64 has no stamp: the state's is the time of receipt
    let s = &out["states"][0];
    assert!(
        s["header"]["stamp"]["sec"].as_u64().unwrap() > 1_000_000_000,
        "{s}"
    );
    // NaN, ±inf and 1e6 m/s were ignored, with one warning (the next is 5 s later at the
    // earliest)
    for s in out["states"].as_array().unwrap() {
        let v = fl(&s["measured_speed"]);
        assert!(v.is_finite() && v.abs() < 1e3, "{s}");
    }
    let log = node.log();
    let warned: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("forward speed sample"))
        .collect();
    assert_eq!(warned.len(), 1, "{log}");
    assert!(
        warned[0].contains("NaN m/s on /hopf_wheelset/forward_speed")
            && warned[0].contains("max_forward_speed = 200 m/s"),
        "{}",
        warned[0]
    );
}

#[test]
fn a_backward_ramp_on_odom_from_a_best_effort_publisher_is_monitored() {
    if !ready("ros_monitor_odom_ramp") {
        return;
    }
    // odom only: the decoy speeds on ~/forward_speed must not count; the default 1 Hz
    let (rate, timeout) = (1.0, 2.0);
    let (node, c) = monitored_node(74, &["-p", "speed_source:=1", "-p", "speed_timeout:=2.0"]);
    let core = Core::new(WORN);
    let v0 = fl(&c["linear_critical_speed"]).to_string();
    let out = monitor(
        &node,
        &[
            "ramp",
            "/hopf_wheelset",
            "--v0",
            &v0,
            "--topic",
            "odom",
            "--best-effort",
            "--negative",
            "--decoy",
            "0.5",
            "--steps",
            "100",
            "--period",
            "0.1",
            "--linger",
            "3.5",
        ],
    );
    let worst = check_states(&out, &c, &core, "odom");
    eprintln!("odom ramp: largest error/bound {worst:.3}");
    check_diagnostics(&out, &c, rate, timeout);
    let published = out["published"].as_array().unwrap();
    for s in out["states"].as_array().unwrap() {
        assert!(fl(&s["measured_speed"]) < 0.0, "running backwards: {s}");
        assert_ne!(
            fl(&s["speed"]),
            0.5,
            "a decoy on ~/forward_speed counted: {s}"
        );
        // the stamp is the Odometry's: 1000 + the sample's number, 7 ns
        let stamp = &s["header"]["stamp"];
        let k = stamp["sec"].as_u64().unwrap() - 1000;
        assert_eq!(stamp["nanosec"], 7);
        assert_eq!(s["header"]["frame_id"], "odom");
        if k > 0 {
            assert_eq!(
                published[k as usize - 1]["speed"],
                s["measured_speed"],
                "{s}"
            );
        }
    }
}

#[test]
fn remapped_monitor_names_are_followed() {
    if !ready("ros_monitor_remapped") {
        return;
    }
    // absolute and relative targets (a relative TO is in the node's namespace, here /), a
    // relative FROM (`hopf_wheelset/odom` is the node's ~/odom in namespace /)
    let (node, c) = monitored_node(
        75,
        &[
            "-r",
            "~/forward_speed:=/vehicle/speed",
            "-r",
            "~/hunting_state:=vehicle/hunting",
            "-r",
            "/diagnostics:=/vehicle/diagnostics",
            "-r",
            "hopf_wheelset/odom:=/vehicle/odom",
            "-p",
            "diagnostics_rate:=10.0",
        ],
    );
    let log = node.log();
    let line = log.lines().find(|l| l.contains("monitoring:")).unwrap();
    assert!(
        line.contains(
            "forward speed from /vehicle/speed and /vehicle/odom, publishing /vehicle/hunting and /vehicle/diagnostics"
        ),
        "{line}"
    );
    let v0 = fl(&c["linear_critical_speed"]).to_string();
    for (topic, speed_topic) in [
        ("forward_speed", "/vehicle/speed"),
        ("odom", "/vehicle/odom"),
    ] {
        let out = monitor(
            &node,
            &[
                "ramp",
                "/hopf_wheelset",
                "--v0",
                &v0,
                "--topic",
                topic,
                "--from",
                "1.1",
                "--to",
                "1.2",
                "--steps",
                "5",
                "--period",
                "0.1",
                "--speed-topic",
                speed_topic,
                "--state-topic",
                "/vehicle/hunting",
                "--diag-topic",
                "/vehicle/diagnostics",
            ],
        );
        let states = out["states"].as_array().unwrap();
        assert!(states.len() >= 5, "{topic}: {out}");
        assert!(states
            .iter()
            .all(|s| s["regime"] == 2 && s["source"] == topic));
        let d = out["diagnostics"].as_array().unwrap();
        assert!(
            d.iter().any(|d| d["status"][0]["level"] == 2),
            "{topic}: no ERROR on /vehicle/diagnostics: {d:?}"
        );
    }
}

#[test]
fn a_burst_of_ten_thousand_speeds_leaves_the_node_responsive_and_its_memory_flat() {
    if !ready("ros_monitor_burst") {
        return;
    }
    let (node, c) = monitored_node(76, &[]);
    let v0 = fl(&c["linear_critical_speed"]).to_string();
    // run-time settings: refused out of range with the rule, accepted without a new revision
    // (issue 24: 1e-300 Hz and 1e-9 Hz used to be taken, and 1e-300 panicked the publishing
    // task; the rule is now at least 0.01 Hz)
    let positive = "invalid parameter `hunting_state_rate` = 0: must be positive".to_string();
    let floor = |v: &str| {
        format!(
            "invalid parameter `hunting_state_rate` = {v}: must be >= 0.01 Hz (at least one \
             message per 100 s)"
        )
    };
    for (value, want) in [
        ("0.0", positive),
        ("1e-300", floor("1e-300")),
        ("1e-9", floor("1e-9")),
    ] {
        let got = peer(
            &node,
            &["set", "/hopf_wheelset", "hunting_state_rate", value],
        );
        let r = &got["results"][0];
        assert_eq!(r["successful"], false, "{got}");
        assert!(r["reason"].as_str().unwrap().contains(&want), "{got}");
    }
    let got = peer(
        &node,
        &["set", "/hopf_wheelset", "hunting_state_rate", "20.0"],
    );
    assert_eq!(got["results"][0]["successful"], true, "{got}");
    // a warm-up burst (the DDS caches and the allocator settle), then the measured one
    let burst = || {
        monitor(
            &node,
            &[
                "burst",
                "/hopf_wheelset",
                "--v0",
                &v0,
                "--count",
                "10000",
                "--seconds",
                "1.0",
            ],
        )
    };
    burst();
    let rss0 = node.rss_kb();
    let out = burst();
    let rss1 = node.rss_kb();
    let sent_in = fl(&out["sent_in"]);
    let states = out["states_during"].as_u64().unwrap();
    let answer = &out["answer"];
    let trip = fl(&answer["round_trip"]);
    eprintln!(
        "burst: 10000 samples in {sent_in:.2} s, {states} states, get_orbit answered in {:.1} ms after it, VmRSS {rss0} -> {rss1} kB",
        trip * 1e3
    );
    assert_eq!(answer["success"], true, "{answer}");
    // responsive: the service call right after the burst is answered within 1 s (it takes
    // 10–50 ms: Newton shooting on the contact mesh)
    assert!(trip < 1.0, "get_orbit took {trip:.2} s after the burst");
    // the rate limit (20 Hz now) holds during the burst, and the node kept publishing
    assert!(
        (states as f64) <= 20.0 * (sent_in + 0.6) + 2.0,
        "{states} states in {sent_in:.2} s at 20 Hz"
    );
    assert!(states >= 5, "{states} states during the burst");
    // flat memory: within 2 MB over 10 000 samples
    assert!(
        rss1 <= rss0 + 2048,
        "VmRSS {rss0} kB -> {rss1} kB over a burst of 10000 samples"
    );
    assert!(
        !node.log().contains("parameter revision 1"),
        "a monitor setting made a new revision:\n{}",
        node.log()
    );
}

/// A subcritical wheelset whose default branch (to V0/3) ends before its fold (p3 = 1e7 s⁻² on
/// the worn profile; the fold is at 0.79 m/s, `tests/flange.rs`): `~/critical_speeds` says the
/// nonlinear critical speed is unresolved, with a warning naming the branch's lowest speed;
/// below V0 `~/hunting_state` is UNRESOLVED (not STABLE: unstable hunting orbits exist there),
/// with the branch's unstable orbit as the threshold where the branch reaches, and
/// `/diagnostics` WARNs in those words; at and above V0 it is HUNTING.
#[test]
fn an_unresolved_nonlinear_critical_speed_is_said_not_shown_as_stable() {
    if !ready("ros_monitor_unresolved") {
        return;
    }
    let (node, c) = monitored_node(77, &["-p", "p3:=1.0e7", "-p", "diagnostics_rate:=10.0"]);
    assert_eq!(c["status"]["state"], 1, "{c}");
    assert_eq!(c["has_nonlinear_critical_speed"], false, "{c}");
    assert_eq!(c["nonlinear_from"], "unresolved", "{c}");
    assert_eq!(c["bistable"], false, "{c}");
    assert_eq!(c["end"], "max_speed_ratio", "{c}");
    let v0 = fl(&c["linear_critical_speed"]);
    // the core's branch: its lowest speed is in the node's warning
    let mut cfg = load(WORN);
    cfg.wheelset.p3 = 1.0e7;
    let h = hopf_wheelset::hopf::analyse(&cfg.wheelset).unwrap();
    let b = Problem::new(&cfg.wheelset, &h, cfg.branch.continuation_steps_per_period)
        .branch(&cfg.branch)
        .unwrap();
    // to the digits it has: a computed orbit's speed, 1e-6 relative
    let lowest = b.critical_speeds().branch_min_speed;
    assert!(rel(fl(&c["branch_min_speed"]), lowest) < 1e-6, "{c}");
    assert_eq!(
        fl(&c["branch_min_speed"]),
        b.critical_speeds().shown().branch_min_speed
    );
    let log = node.log();
    assert!(
        log.contains("nonlinear critical speed unresolved")
            && log.contains(&format!("down to {lowest:.6} m/s"))
            && log.contains("raise max_speed_ratio"),
        "{log}"
    );
    let out = monitor(
        &node,
        &[
            "ramp",
            "/hopf_wheelset",
            "--v0",
            &v0.to_string(),
            "--from",
            "0.2",
            "--to",
            "1.3",
            "--steps",
            "23",
            "--period",
            "0.1",
            "--linger",
            "0.5",
        ],
    );
    let mut seen = Vec::new();
    for s in out["states"].as_array().unwrap() {
        let v = fl(&s["speed"]);
        let regime = s["regime"].as_u64().unwrap();
        let threshold = fl(&s["threshold_lateral_amplitude"]);
        assert!(fl(&s["nonlinear_critical_speed"]).is_nan(), "{s}");
        assert!(fl(&s["margin"]).is_nan(), "{s}");
        if v < v0 {
            assert_eq!(regime, 4, "UNRESOLVED below V0: {s}");
            assert_eq!(s["has_orbit"], false, "{s}");
            // the branch's unstable orbit where the branch reaches (not below its lowest speed)
            assert_eq!(threshold.is_finite(), v >= lowest, "{s}");
            if threshold.is_finite() {
                assert!(threshold > 0.0, "{s}");
            }
        } else {
            assert_eq!(regime, 2, "{s}");
        }
        if seen.last() != Some(&regime) {
            seen.push(regime);
        }
    }
    assert_eq!(seen, [4, 2], "regimes along the ramp");
    let mut unresolved = 0;
    for d in out["diagnostics"].as_array().unwrap() {
        let st = &d["status"][0];
        let Some(v) = value(st, "speed (m/s)").map(|v| v.parse::<f64>().unwrap()) else {
            continue;
        };
        let (level, msg) = (
            st["level"].as_u64().unwrap(),
            st["message"].as_str().unwrap(),
        );
        if level == 3 {
            continue;
        }
        if v < v0 {
            assert_eq!(level, 1, "WARN, not OK: {st}");
            assert!(msg.starts_with("unresolved: "), "{msg}");
            assert!(msg.contains("is not known"), "{msg}");
            assert_eq!(value(st, "regime"), Some("unresolved"), "{st}");
            unresolved += 1;
        } else {
            assert_eq!(level, 2, "{st}");
        }
    }
    assert!(unresolved > 0, "no /diagnostics during the ramp below V0");
}

/// Issue 24, "odometry frame ids copied unbounded into ~/hunting_state" and the 302-character
/// speed on `/diagnostics`: an rclpy publisher sends `nav_msgs/Odometry` with a 1 MiB
/// `header.frame_id` at 1e-300 m/s. Every hunting state carries the first 256 bytes of the frame
/// id (the documented cap, `monitor::MAX_FRAME_ID_BYTES`; before: the whole 1 MiB), the node
/// says so in a warning naming the topic and the cap, at most one per 5 s
/// (`monitor::WARN_INTERVAL`), and `/diagnostics` prints the speed as `1e-300` (before: 302
/// characters of `0.000…1`).
#[test]
fn long_odometry_frame_ids_are_cut_and_a_tiny_speed_is_printed_short() {
    if !ready("ros_monitor_frame_id") {
        return;
    }
    const CAP: usize = 256;
    let (node, _) = monitored_node(
        78,
        &["-p", "speed_source:=1", "-p", "diagnostics_rate:=10.0"],
    );
    let t = Instant::now();
    let out = monitor(
        &node,
        &[
            "ramp",
            "/hopf_wheelset",
            "--v0",
            "1e-300",
            "--from",
            "1",
            "--to",
            "1",
            "--steps",
            "5",
            "--topic",
            "odom",
            "--frame-id-bytes",
            "1048576",
            "--linger",
            "1.0",
        ],
    );
    let elapsed = t.elapsed().as_secs_f64();
    let states = out["states"].as_array().unwrap();
    assert!(states.len() >= 5, "{} states", states.len());
    for s in states {
        let id = s["header"]["frame_id"].as_str().unwrap();
        assert_eq!(id.len(), CAP, "a frame id of {} bytes was copied", id.len());
        assert!(id.bytes().all(|b| b == b'f'));
        assert_eq!(fl(&s["measured_speed"]), 1e-300);
    }
    let log = node.log();
    let cut: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("header.frame_id"))
        .collect();
    assert!(
        !cut.is_empty() && cut.len() as f64 <= 1.0 + elapsed / 5.0,
        "{} warnings in {elapsed:.1} s: {cut:?}",
        cut.len()
    );
    assert!(
        cut[0].contains("[WARN]")
            && cut[0].contains("(this one: 1048576 bytes on /hopf_wheelset/odom)")
            && cut[0].contains("copies at most 256 bytes of an input's frame id"),
        "{}",
        cut[0]
    );
    // /diagnostics: the speed to its digits, not 302 characters
    let speeds: Vec<&str> = out["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|d| value(&d["status"][0], "speed (m/s)"))
        .collect();
    assert!(speeds.contains(&"1e-300"), "{speeds:?}");
    assert!(speeds.iter().all(|v| v.len() <= 24), "{speeds:?}");
}
