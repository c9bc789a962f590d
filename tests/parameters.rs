//! Parameter validation, parameter files and the CLI's handling of bad input: every rule fires
//! with its message, nothing panics, and the shipped files are the built-in defaults.

use hopf_wheelset::config::{Config, PARAMS};
use hopf_wheelset::hopf::analyse;
use hopf_wheelset::model::WheelsetParams;
use hopf_wheelset::params_file::{self, ParamValue, ParamsFileError};
use std::path::Path;
use std::process::Command;

use crate::common::cli_run as cli;

fn refused(change: impl Fn(&mut WheelsetParams), name: &str, words: &str) {
    let mut p = WheelsetParams::paper();
    change(&mut p);
    let e = p.validate().expect_err(name);
    assert_eq!(e.parameter, name, "{e}");
    let text = e.to_string();
    assert!(text.contains(words), "`{text}` lacks `{words}`");
    assert!(analyse(&p).is_err());
}

#[test]
fn each_validation_rule_fires_with_its_message() {
    for (i, s) in PARAMS.iter().take(13).enumerate() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut c = Config::default();
            c.set(s.name, bad).unwrap();
            let e = c.validate().expect_err(s.name);
            assert_eq!(e.parameter, s.name, "#{i}");
            assert!(e.to_string().contains("finite"), "{e}");
        }
    }
    for name in [
        "mass",
        "creep_coefficient",
        "semi_gauge",
        "wheel_radius",
        "axle_load",
        "a",
        "h1",
        "sigma",
        "k",
    ] {
        for bad in [0.0, -1.0] {
            let mut c = Config::default();
            c.set(name, bad).unwrap();
            let e = c.validate().expect_err(name);
            assert_eq!(e.parameter, name);
            assert!(e.to_string().contains("must be positive"), "{e}");
        }
    }
    refused(|p| p.rho = -0.1, "rho", ">= 0");
    // (53): uniqueness of the equilibrium
    refused(|p| p.p1 = -1.0, "p1", "eq. 53");
    refused(|p| p.p3 = -10.0, "p3", "eq. 53");
    // (55): β² ≤ 0 when ρ p1 ≥ h1 Σ
    refused(|p| p.rho = 0.004, "h1", "eq. 55");
    // (57): Γ0² ≤ 0 — small A with a large ρΣA term: A(p1+ρΣh1)/β² < (…)/(Σ+1)
    refused(
        |p| {
            p.a = 1e-3;
            p.p1 = 1e-6;
            p.rho = 0.0;
            p.p3 = 1.0;
        },
        "a",
        "eq. 57",
    );
}

#[test]
fn criterion_64_reports_an_unstable_bifurcating_orbit_without_refusing_it() {
    // p3 above the bound (76) makes (64) negative: a subcritical Hopf point, reported as such
    let mut p = WheelsetParams::paper();
    p.p3 = 400.0 * p.h3;
    p.validate().unwrap();
    let h = analyse(&p).unwrap();
    assert!(h.criterion_64 < 0.0 && !h.supercritical && h.first_lyapunov > 0.0);
    // the small orbits then exist below V0 (μ > 0): η0 > 0
    assert!(h.eta0 > 0.0);
}

#[test]
fn shipped_parameter_files_are_the_built_in_defaults_and_the_paper_cases() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("params");
    let load = |f: &str| {
        let mut c = Config::default();
        for (n, v) in params_file::load_file(&root.join(f), "/", "hopf_wheelset").unwrap() {
            params_file::apply(&mut c, &n, &v).unwrap();
        }
        c
    };
    assert_eq!(load("hopf_wheelset.yaml"), Config::default());
    for (h, q) in [
        ("0.5", "0"),
        ("1", "0"),
        ("5", "0"),
        ("0.5", "0.2"),
        ("1", "0.2"),
        ("5", "0.2"),
    ] {
        let c = load(&format!("paper_h3-{h}h1_p3-{q}p1.yaml"));
        let want = WheelsetParams::paper_case(h.parse().unwrap(), q.parse().unwrap());
        assert_eq!(c.wheelset, want, "{h} {q}");
    }
}

#[test]
fn malformed_empty_and_mislaid_yaml_is_refused_with_the_reason() {
    let bad = [
        ("hopf_wheelset: [1, 2", "malformed YAML"),
        ("", "empty"),
        ("# only a comment\n", "empty"),
        ("- 1\n- 2\n", "top level"),
        ("hopf_wheelset:\n  h3: 1.0\n", "ros__parameters"),
        ("hopf_wheelset: 3\n", "ros__parameters"),
        ("hopf_wheelset:\n  ros__parameters: 7\n", "must be a map"),
    ];
    for (text, words) in bad {
        let e = params_file::parse_ros_params(text, "/", "hopf_wheelset").unwrap_err();
        assert!(e.to_string().contains(words), "{text:?}: {e}");
    }
    // wrong type and unknown name
    let vals = params_file::parse_ros_params(
        "/**:\n  ros__parameters:\n    mass: heavy\n",
        "/",
        "hopf_wheelset",
    )
    .unwrap();
    let mut c = Config::default();
    let e = params_file::apply(&mut c, &vals[0].0, &vals[0].1).unwrap_err();
    assert!(matches!(e, ParamsFileError::Type { .. }), "{e}");
    assert!(e.to_string().contains("`mass` has type double"), "{e}");
    let e = params_file::apply(&mut c, "massive", &ParamValue::Double(1.0)).unwrap_err();
    assert!(e.to_string().contains("unknown parameter `massive`"), "{e}");
    let e = params_file::apply(&mut c, "epsilon_points", &ParamValue::Double(2.5)).unwrap_err();
    assert!(e.to_string().contains("integer"), "{e}");
    // nothing was changed by the refusals
    assert_eq!(c, Config::default());
    // sections for other nodes are ignored; `/**` and the node's own name apply
    let vals = params_file::parse_ros_params(
        "other:\n  ros__parameters:\n    h3: 1.0\n/**:\n  ros__parameters:\n    h3: 2.0\nhopf_wheelset:\n  ros__parameters:\n    p3: 3\n",
        "/",
        "hopf_wheelset",
    )
    .unwrap();
    assert_eq!(
        vals,
        vec![
            ("h3".to_string(), ParamValue::Double(2.0)),
            ("p3".to_string(), ParamValue::Integer(3))
        ]
    );
}

#[test]
fn the_cli_refuses_bad_input_with_the_rule_and_never_panics() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["hopf", "-p", "mass=-907"],
            "invalid parameter `mass` = -907: must be positive",
        ),
        (
            &["hopf", "-p", "h1=nan"],
            "`h1` = NaN: must be a finite number",
        ),
        (
            &["branch", "-p", "h1=.nan"],
            "`h1` = NaN: must be a finite number",
        ),
        (&["hopf", "-p", "p1=-5"], "eq. 53"),
        // found by the property test: V0 = f k/(m Γ0) underflowed to 0 and was printed
        (
            &["hopf", "-p", "mass=1.43e305"],
            "`mass` = 1.43e305: creep_coefficient*k/mass = 1.867e-298 m/s^2",
        ),
        (
            &["hopf", "-p", "creep_coefficient=1e-98"],
            "creep_coefficient*k/mass = 2.205e-101 m/s^2 must be between 1e-100 and 1e100",
        ),
        (&["branch", "-p", "rho=0.004"], "eq. 55"),
        (&["hopf", "-p", "mass=heavy"], "`mass` has type double"),
        (&["hopf", "-p", "nope=1"], "unknown parameter `nope`"),
        (&["hopf", "-p", "mass"], "expected NAME=VALUE"),
        (
            &["branch", "-p", "epsilon_points=100000000"],
            "`epsilon_points`",
        ),
        (
            &["branch", "-p", "steps_per_period=3"],
            "`steps_per_period`",
        ),
        // issue 24: rates the node cannot sleep for (1e-300 Hz panicked its publishing task)
        (
            &["params", "-p", "diagnostics_rate=1e-300"],
            "`diagnostics_rate` = 1e-300",
        ),
        (
            &["params", "-p", "hunting_state_rate=5e-324"],
            "at least one message per 100 s",
        ),
        (
            &["params", "-p", "diagnostics_rate=1e-9"],
            "`diagnostics_rate`",
        ),
        (
            &["hopf", "--params", "/nonexistent/p.yaml"],
            "cannot read parameter file",
        ),
        (&["hopf", "--params", "Cargo.toml"], "parameter file"),
        // huge numbers are echoed in exponent form, not as 301 digits
        (
            &["orbit", "--speed", "1e300"],
            "no orbit known at 1e300 m/s",
        ),
        (
            &["orbit", "--speed", "3.4", "--csv"],
            "orbit --csv writes the samples over one period: give --samples N",
        ),
    ];
    for (args, words) in cases {
        let (code, out, err) = cli(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(words), "{args:?}: `{err}` lacks `{words}`");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?} printed a result: {out}");
    }
}

#[test]
fn the_cli_prints_json_with_the_documented_keys() {
    // exactly the keys the README's "JSON keys" lists, in each output
    fn keys(v: &serde_json::Value) -> Vec<String> {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    }
    fn documented(k: &[&str]) -> Vec<String> {
        let mut k: Vec<String> = k.iter().map(|s| s.to_string()).collect();
        k.sort();
        k
    }
    const AMPLITUDES: [&str; 4] = [
        "lateral_amplitude",
        "lateral_velocity_amplitude",
        "yaw_amplitude",
        "yaw_rate_amplitude",
    ];
    let (code, out, err) = cli(&["hopf", "--json"]);
    assert_eq!(code, 0, "{err}");
    let hopf: serde_json::Value = serde_json::from_str(&out).unwrap();
    let hopf_keys = [
        "gamma0",
        "beta",
        "period0",
        "critical_speed",
        "alpha_prime",
        "beta_prime",
        "eigenvalues",
        "c1",
        "criterion_64",
        "p3_bound_ratio",
        "p3_bound_upper",
        "first_lyapunov",
        "supercritical",
        "eta0",
        "lateral_amplitude_per_epsilon",
        "params",
    ];
    assert_eq!(keys(&hopf), documented(&hopf_keys));
    let (code, out, err) = cli(&[
        "branch",
        "--json",
        "--params",
        "params/paper_h3-5h1_p3-0p1.yaml",
        "-p",
        "epsilon_points=5",
        "-p",
        "epsilon_max=0.2",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        keys(&v),
        documented(&["hopf", "points", "stopped", "config"])
    );
    assert_eq!(keys(&v["hopf"]), documented(&hopf_keys));
    assert!(v["hopf"]["critical_speed"].as_f64().unwrap() > 3.0);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 5);
    let common = [
        "epsilon",
        "mu",
        "gamma",
        "gamma_ratio",
        "speed",
        "period",
        "iterations",
        "converged",
        "residual",
        "floquet_multiplier",
        "multipliers",
        "stable",
        "initial_state",
    ];
    let weber: Vec<&str> = common
        .iter()
        .chain(&AMPLITUDES)
        .chain(&["contraction_rate", "w", "eta", "p_correction"])
        .copied()
        .collect();
    assert_eq!(keys(&pts[0]), documented(&weber));
    let (code, out, err) = cli(&["branch", "--method", "continuation", "--json"]);
    assert_eq!(code, 0, "{err}");
    let c: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        keys(&c),
        documented(&[
            "hopf",
            "points",
            "special_points",
            "end",
            "steps_tried",
            "newton_iterations",
            "config"
        ])
    );
    let continued: Vec<&str> = common
        .iter()
        .chain(&AMPLITUDES)
        .chain(&["step", "tangent_gamma"])
        .copied()
        .collect();
    assert_eq!(keys(&c["points"][0]), documented(&continued));
    let (code, out, err) = cli(&["orbit", "--speed", "3.4", "--samples", "4", "--json"]);
    assert_eq!(code, 0, "{err}");
    let o: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(keys(&o), documented(&["hopf", "orbits", "config"]));
    let orbit: Vec<&str> = [
        "speed",
        "gamma",
        "gamma_ratio",
        "epsilon",
        "period",
        "floquet_multiplier",
        "multipliers",
        "stable",
        "initial_state",
        "iterations",
        "residual",
        "samples",
    ]
    .iter()
    .chain(&AMPLITUDES)
    .copied()
    .collect();
    assert_eq!(keys(&o["orbits"][0]), documented(&orbit));
    assert_eq!(
        keys(&o["orbits"][0]["samples"][0]),
        documented(&["t", "z", "z_dot", "theta", "theta_dot"])
    );
    // a real multiplier is a number in every output, the four multipliers always {re, im}
    for m in [
        &pts[0]["floquet_multiplier"],
        &c["points"][0]["floquet_multiplier"],
        &o["orbits"][0]["floquet_multiplier"],
    ] {
        assert!(m.is_number(), "{m}");
    }
    assert_eq!(
        keys(&o["orbits"][0]["multipliers"][0]),
        documented(&["re", "im"])
    );
    // the JSON numbers are the library's numbers
    let p = WheelsetParams::paper_case(5.0, 0.0);
    let h = analyse(&p).unwrap();
    assert_eq!(v["hopf"]["gamma0"].as_f64().unwrap(), h.gamma0);
    // CSV has the same keys as its header
    let (code, out, _) = cli(&[
        "branch",
        "--csv",
        "-p",
        "epsilon_points=3",
        "-p",
        "epsilon_max=0.1",
    ]);
    assert_eq!(code, 0);
    let mut lines = out.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("epsilon,mu,gamma,gamma_ratio,speed,period,"));
    assert_eq!(lines.count(), 3);
}

#[test]
fn a_sweep_or_simulation_that_blows_up_stops_with_a_clear_status() {
    // a strongly softening rail (h3 < 0, kept unique by p3 > -ρΣh3): orbits of moderate size
    // escape, so the initial-value problem (45) fails inside Weber's iteration
    let mut c = Config::default();
    c.wheelset.h3 = -1000.0;
    c.wheelset.p3 = 300.0;
    c.branch.epsilon_max = 2.0;
    c.branch.epsilon_points = 20;
    c.validate().unwrap();
    let h = analyse(&c.wheelset).unwrap();
    assert!(!h.supercritical, "softening rail: subcritical");
    let b = hopf_wheelset::weber::sweep(&c.wheelset, &h, &c.branch, ()).unwrap();
    let stop = b.stopped.expect("the sweep must stop");
    assert!(
        matches!(stop.reason, hopf_wheelset::weber::Failure::Integration(_)),
        "{stop}"
    );
    assert!(
        stop.to_string()
            .contains("initial-value problem (45) failed"),
        "{stop}"
    );
    assert!(b.points.iter().all(|p| p.converged));
    // the same parameters simulated from a large disturbance: an error that says when
    let e = hopf_wheelset::simulate::simulate_from(
        &c,
        &hopf_wheelset::model::State::new(2.0, 0.0, 0.0, 0.0),
        3.0,
        100.0,
        101,
        (),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("failed after t ="), "{e}");
    // and through the CLI: exit 0 with the points that converged (none here), the reason as
    // the table's last line, and for JSON as `stopped` with a note on stderr
    let softening = [
        "-p",
        "h3=-1000",
        "-p",
        "p3=300",
        "-p",
        "epsilon_max=2",
        "-p",
        "epsilon_points=20",
    ];
    let (code, out, err) = cli(&[&["branch"], &softening[..]].concat());
    assert_eq!(code, 0);
    let last = out.lines().last().unwrap_or_default();
    assert!(last.contains("initial-value problem (45) failed"), "{out}");
    assert!(
        !err.contains("panicked") && !err.contains("(45) failed"),
        "{err}"
    );
    let (code, out, err) = cli(&[&["branch", "--json"], &softening[..]].concat());
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let stopped = &v["stopped"];
    assert_eq!(stopped["epsilon"].as_f64(), Some(0.1), "{stopped}");
    let why = stopped["reason"]["integration"]
        .as_str()
        .unwrap_or_default();
    assert!(why.contains("Radau IIA"), "{stopped}");
    assert!(
        err.contains("note: ") && err.contains("(45) failed"),
        "{err}"
    );
    // an absurd ε range stops at once, and says where in readable form
    let (code, out, _) = cli(&["branch", "-p", "epsilon_max=1e300"]);
    assert_eq!(code, 0);
    let last = out.lines().last().unwrap_or_default();
    assert!(last.contains("at epsilon = 4.000000e298:"), "{last}");
}

#[test]
fn cases_run_in_parallel_and_equal_the_single_case_branch() {
    // Two files on two threads: each case's continued branch is bit-identical to
    // `branch --method continuation` for the same file (the parallel map only schedules).
    let files = [
        "params/paper_h3-5h1_p3-0.2p1.yaml",
        "params/paper_h3-0.5h1_p3-0p1.yaml",
    ];
    let (code, out, err) = cli(&["cases", files[0], files[1], "--threads", "2", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let arr = v.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    for (case, file) in arr.iter().zip(files) {
        assert_eq!(case["label"], file);
        assert!(case["solver_time_s"].as_f64().unwrap() > 0.0);
        let (code, single, err) = cli(&[
            "branch",
            "--params",
            file,
            "--method",
            "continuation",
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let single: serde_json::Value = serde_json::from_str(&single).unwrap();
        assert_eq!(case["branch"], single, "{file}");
    }
    // the default: the paper's six cases, one row each, all reaching V/V0 = 3 or max|z| = 5
    let (code, out, err) = cli(&["cases"]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = out.lines().filter(|l| l.starts_with("h3 = ")).collect();
    assert_eq!(rows.len(), 6, "{out}");
    // a bad case is refused before anything runs, naming the parameter
    let (code, out, err) = cli(&["cases", files[0], "-p", "mass=-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("`mass`") && out.is_empty(), "{err}");
}

#[test]
fn a_ros2_param_dump_of_the_node_is_a_cli_parameter_file() {
    // what `ros2 param dump /hopf_wheelset` writes: the node's full name, and `use_sim_time`
    // (every ROS 2 node has it; the node and the CLI both skip it)
    let dir = std::env::temp_dir().join(format!("hopf-dump-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dump = dir.join("dump.yaml");
    std::fs::write(
        &dump,
        "/hopf_wheelset:\n  ros__parameters:\n    h3: 20.7\n    epsilon_points: 7\n    use_sim_time: false\n",
    )
    .unwrap();
    let (code, from_file, err) = cli(&["hopf", "--json", "--params", dump.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, from_p, err) = cli(&["hopf", "--json", "-p", "h3=20.7"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(from_file, from_p);
    let (_, default, _) = cli(&["hopf", "--json"]);
    assert_ne!(from_file, default, "h3 from the file was not applied");
    // a misspelt name is still refused with the name
    std::fs::write(
        &dump,
        "/hopf_wheelset:\n  ros__parameters:\n    use_sim_tme: false\n",
    )
    .unwrap();
    let (code, _, err) = cli(&["hopf", "--params", dump.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("use_sim_tme"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_readme_parameter_table_is_the_parameter_table() {
    // the README's table is made from config::PARAMS: every row, in order, with unit, ROS type,
    // default, rule and meaning (regenerate it with config::markdown_table())
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let table = hopf_wheelset::config::markdown_table();
    assert!(
        readme.contains(&table),
        "README.md's parameter table differs from config::PARAMS; it should read:\n{table}"
    );
    assert_eq!(
        table.lines().take_while(|l| l.starts_with("|")).count(),
        PARAMS.len() + 2
    );
}

/// A scratch folder of this test process.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hopf-params-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the CLI and kills it after `bound`: `None` if it had to be killed.
fn cli_within(args: &[&str], bound: std::time::Duration) -> Option<(i32, String, String)> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hopf-wheelset"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    while t.elapsed() < bound {
        if child.try_wait().unwrap().is_some() {
            let out = child.wait_with_output().unwrap();
            return Some((
                out.status.code().unwrap_or(-1),
                String::from_utf8_lossy(&out.stdout).into_owned(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            ));
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// A few hundred bytes of nested anchors that expand to 9^20 nodes.
fn alias_bomb() -> String {
    let mut s = String::from("/**:\n  ros__parameters:\n    a0: &a0 [x, x, x, x, x, x, x, x, x]\n");
    for i in 1..20 {
        let p = format!("*a{}", i - 1);
        let items = [p.as_str(); 9].join(", ");
        s += &format!("    a{i}: &a{i} [{items}]\n");
    }
    s
}

#[test]
fn hostile_parameter_files_are_refused_quickly_naming_the_file() {
    let dir = scratch("hostile");
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let second = std::time::Duration::from_secs(1);
    // an alias bomb: refused in the event pass, before any alias is expanded
    std::fs::write(path("bomb.yaml"), alias_bomb()).unwrap();
    assert!(alias_bomb().len() < 2000);
    let t = std::time::Instant::now();
    let e = params_file::load_file(&dir.join("bomb.yaml"), "/", "hopf_wheelset").unwrap_err();
    assert!(t.elapsed() < second, "{:?}", t.elapsed());
    assert!(e.to_string().contains("alias bomb"), "{e}");
    // ... by the CLI too, in under a second, with its address space capped at 1 GB (the bomb
    // expands to 9^20 nodes: tens of GB before this check)
    let bomb = path("bomb.yaml");
    let t = std::time::Instant::now();
    let out = Command::new("bash")
        .args([
            "-c",
            &format!(
                "ulimit -v 1000000; exec {} hopf --params {bomb}",
                env!("CARGO_BIN_EXE_hopf-wheelset")
            ),
        ])
        .output()
        .unwrap();
    assert!(t.elapsed() < second, "{:?}", t.elapsed());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("parameter file {bomb}: YAML refused: more than 100000 YAML nodes after expanding aliases")),
        "{err}"
    );
    // deep nesting, which would overflow the parser's recursion, is refused the same way
    let deep = format!(
        "/**:\n  ros__parameters:\n    x: {}{}\n",
        "[".repeat(100),
        "]".repeat(100)
    );
    std::fs::write(path("deep.yaml"), deep).unwrap();
    let (code, _, err) = cli(&["hopf", "--params", &path("deep.yaml")]);
    assert_eq!(code, 2);
    assert!(err.contains("nested more than 64 levels deep"), "{err}");
    // a small anchor and alias is still fine
    std::fs::write(
        path("alias.yaml"),
        "/**:\n  ros__parameters:\n    h3: &v 20.7\n    h1: *v\n",
    )
    .unwrap();
    let (code, out, err) = cli(&["params", "--json", "--params", &path("alias.yaml")]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["wheelset"]["h1"].as_f64(), Some(20.7));

    // not regular files: refused without blocking (a FIFO with no writer blocked for ever)
    let fifo = path("fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    for (file, words) in [
        (fifo.as_str(), "not a regular file"),
        ("/dev/zero", "not a regular file"),
        (dir.to_str().unwrap(), "is a directory"),
    ] {
        let (code, out, err) = cli_within(&["hopf", "--params", file], second)
            .unwrap_or_else(|| panic!("hopf --params {file} blocked"));
        assert_eq!(code, 2, "{file}: {err}");
        assert!(
            err.contains(&format!("parameter file {file} refused: it is")) && err.contains(words),
            "{file}: {err}"
        );
        assert!(out.is_empty());
    }
    // too large
    let mut big = String::from("/**:\n  ros__parameters:\n    h3: 20.7\n");
    big += &"#".repeat(1 << 20);
    std::fs::write(path("big.yaml"), big).unwrap();
    let (code, _, err) = cli(&["hopf", "--params", &path("big.yaml")]);
    assert_eq!(code, 2);
    assert!(err.contains("refused: larger than 1048576 bytes"), "{err}");
    // NUL: refused where it is, rather than everything after it dropped
    std::fs::write(
        path("nul.yaml"),
        "/**:\n  ros__parameters:\n    h3: 20.7\n\0    mass: -1.0\n",
    )
    .unwrap();
    let (code, _, err) = cli(&["hopf", "--params", &path("nul.yaml")]);
    assert_eq!(code, 2);
    assert!(
        err.contains("nul.yaml refused: NUL byte at offset 37 (line 4)"),
        "{err}"
    );
    // a UTF-8 byte-order mark is skipped: the section is found and applied
    let bom = b"\xEF\xBB\xBFhopf_wheelset:\n  ros__parameters:\n    h3: 20.7\n".to_vec();
    std::fs::write(path("bom.yaml"), &bom).unwrap();
    let (code, from_file, err) = cli(&["hopf", "--json", "--params", &path("bom.yaml")]);
    assert_eq!(code, 0, "{err}");
    let (_, from_p, _) = cli(&["hopf", "--json", "-p", "h3=20.7"]);
    assert_eq!(from_file, from_p, "the BOM file's h3 was not applied");
    // malformed YAML and bad values name the file: `cases a.yaml b.yaml` is unambiguous
    std::fs::write(
        path("good.yaml"),
        "/**:\n  ros__parameters:\n    h3: 20.7\n",
    )
    .unwrap();
    std::fs::write(path("bad.yaml"), "/**:\n  ros__parameters:\n    h3: [1\n").unwrap();
    let (code, _, err) = cli(&["cases", &path("good.yaml"), &path("bad.yaml")]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!(
            "parameter file {}: malformed YAML",
            path("bad.yaml")
        )),
        "{err}"
    );
    std::fs::write(
        path("bad.yaml"),
        "/**:\n  ros__parameters:\n    mass: -1.0\n",
    )
    .unwrap();
    let (code, _, err) = cli(&["cases", &path("good.yaml"), &path("bad.yaml")]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!(
            "parameter file {}: invalid parameter `mass` = -1: must be positive",
            path("bad.yaml")
        )),
        "{err}"
    );
    std::fs::write(
        path("bad.yaml"),
        "/**:\n  ros__parameters:\n    mass: .inf\n",
    )
    .unwrap();
    let (_, _, err) = cli(&["cases", &path("good.yaml"), &path("bad.yaml")]);
    assert!(
        err.contains(&format!(
            "{}: invalid parameter `mass` = inf",
            path("bad.yaml")
        )),
        "{err}"
    );
    // a whole-set refusal of a file's set names the file even when no value of it is blamed
    std::fs::write(
        path("bad.yaml"),
        "/**:\n  ros__parameters:\n    rho: 0.004\n",
    )
    .unwrap();
    let (_, _, err) = cli(&["cases", &path("good.yaml"), &path("bad.yaml")]);
    assert!(
        err.contains(&format!(
            "{}: invalid parameter `rho` = 0.004",
            path("bad.yaml")
        )),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A parameter file of `bytes` bytes whose one long string is aliased over `levels` levels of
/// ten-item lists: 10^levels copies of the string after expansion, yet about 1.1 * 10^(levels-1)
/// nodes, under the node-count bound (issue 24: 4 levels of a 500 kB string, about 11 000 nodes).
pub fn string_alias_bomb(bytes: usize, levels: usize) -> String {
    let mut tail = String::new();
    for i in 1..=levels {
        let items = vec![format!("*l{}", i - 1); 10].join(", ");
        let anchor = if i < levels {
            format!("&l{i} ")
        } else {
            String::new()
        };
        tail += &format!("    l{i}: {anchor}[{items}]\n");
    }
    let head = "/**:\n  ros__parameters:\n    l0: &l0 \"";
    let long = bytes - head.len() - tail.len() - 2;
    format!("{head}{}\"\n{tail}", "x".repeat(long))
}

/// Issue 24, "the alias-bomb guard counts nodes, not bytes": a 500 kB file with one 500 kB
/// string aliased over 3 levels (1000 copies, 500 MB expanded; before: 1.09 GB peak before the
/// refusal) and 4 levels (5 GB; before: aborted under a 1 GB limit) is refused by the CLI by its
/// expanded bytes, in the event pass, naming the file and the rule. Each run is capped at 1 GB of
/// address space (so the old code aborts instead of taking the machine's memory) and its peak
/// RSS measured (GNU time): it must stay under 64 MB (the CLI's own few MB, the 0.5 MB text and
/// its 0.5 MB scalar read once; one expansion of the string to 1000 copies is 500 MB).
#[test]
fn a_long_string_aliased_over_levels_is_refused_by_its_bytes_in_bounded_memory() {
    const PEAK_KB: u64 = 64 * 1024;
    let dir = scratch("string-bomb");
    for levels in [3, 4] {
        let path = dir.join(format!("bomb{levels}.yaml"));
        let text = string_alias_bomb(500_000, levels);
        assert_eq!(text.len(), 500_000);
        std::fs::write(&path, &text).unwrap();
        let shown = path.display().to_string();
        let run = crate::common::run_measured(Command::new("bash").args([
            "-c",
            &format!(
                "ulimit -v 1000000; exec {} {} hopf --params {shown}",
                crate::common::MEASURE,
                env!("CARGO_BIN_EXE_hopf-wheelset")
            ),
        ]));
        eprintln!(
            "MEASURED {levels} levels of a 500 kB string: CLI peak RSS {} kB",
            run.max_rss_kb
        );
        assert_eq!(run.code, Some(2), "{levels} levels: {run:?}");
        assert!(
            run.stderr.contains(&format!(
                "parameter file {shown}: YAML refused: more than 2097152 bytes of keys and values after expanding aliases"
            )) && run.stderr.contains("at most twice the largest file read"),
            "{}",
            run.stderr
        );
        assert!(
            run.max_rss_kb < PEAK_KB,
            "{levels} levels: peak RSS {} kB",
            run.max_rss_kb
        );
        // the library refuses it the same way
        let e = params_file::load_file(&path, "/", "hopf_wheelset").unwrap_err();
        assert!(e.to_string().contains("bytes of keys and values"), "{e}");
    }
    // one level (ten copies, 5 MB) is over the bound too; the same string unaliased is a
    // string-typed value, refused by its type, not its size
    let one = string_alias_bomb(500_000, 1);
    assert!(matches!(
        params_file::parse_sections(&one),
        Err(ParamsFileError::TooLarge(_))
    ));
    let plain = &one[..one.find("\n    l1:").unwrap()];
    assert!(params_file::parse_sections(plain).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A file whose sections address other nodes is not applied by the CLI, as the node does not
/// apply it (`--params-file`, rcl's rule): a warning names the keys. Issue 24: the CLI applied a
/// file's only, foreign section (`other_node:`) while the node ignored it.
#[test]
fn node_keys_of_other_nodes_are_ignored_with_a_warning_as_the_node_ignores_them() {
    let dir = scratch("keys");
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let (_, default, _) = cli(&["hopf", "--json"]);
    let (_, from_p, _) = cli(&["hopf", "--json", "-p", "h3=20.7"]);
    // one foreign section (a dump of a renamed node, `other_node:`): not applied, said so
    for key in ["/rig/front", "other_node"] {
        std::fs::write(
            path("one.yaml"),
            format!("{key}:\n  ros__parameters:\n    h3: 20.7\n    use_sim_time: false\n"),
        )
        .unwrap();
        let (code, out, err) = cli(&["hopf", "--json", "--params", &path("one.yaml")]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(out, default, "{key}: the foreign section was applied");
        assert!(
            err.contains(&format!(
                "warning: parameter file {}: no section for `hopf_wheelset` or `/**`, only for `{key}`; nothing applied, so the defaults apply (the node ignores it too; key the section `/**:` or `hopf_wheelset:` to use it)",
                path("one.yaml")
            )),
            "{err}"
        );
    }
    // several other nodes' sections: none is used, the warning names them
    std::fs::write(
        path("two.yaml"),
        "left:\n  ros__parameters:\n    h3: 1.0\n/rig/right:\n  ros__parameters:\n    h3: 2.0\n",
    )
    .unwrap();
    let (code, out, err) = cli(&["hopf", "--json", "--params", &path("two.yaml")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out, default);
    assert!(
        err.contains("warning: parameter file")
            && err.contains("only for `left`, `/rig/right`; nothing applied"),
        "{err}"
    );
    // our own section wins without a word
    std::fs::write(
        path("mixed.yaml"),
        "left:\n  ros__parameters:\n    h3: 1.0\nhopf_wheelset:\n  ros__parameters:\n    h3: 20.7\n",
    )
    .unwrap();
    let (code, out, err) = cli(&["hopf", "--json", "--params", &path("mixed.yaml")]);
    assert_eq!((code, err.as_str()), (0, ""));
    assert_eq!(out, from_p);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shipped_parameter_files_are_keyed_for_any_node_name_and_written_from_the_table() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("params");
    for f in std::fs::read_dir(&root).unwrap() {
        let f = f.unwrap().path();
        let sections = params_file::load_sections(&f).unwrap();
        assert_eq!(sections.len(), 1, "{}", f.display());
        assert_eq!(sections[0].key, "/**", "{}", f.display());
        // so a renamed node reads them too
        let vals = params_file::load_file(&f, "/rig", "front").unwrap();
        assert_eq!(vals.len(), PARAMS.len(), "{}", f.display());
    }
    // the defaults file is what `params --yaml` writes from the parameter table
    let text = std::fs::read_to_string(root.join("hopf_wheelset.yaml")).unwrap();
    let body: String = text
        .lines()
        .skip_while(|l| l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(body, params_file::to_ros_yaml(&Config::default(), "/**"));
    let (code, out, _) = cli(&["params", "--yaml"]);
    assert_eq!(code, 0);
    assert_eq!(out, body);
    // the listing: one line per row of the table, with its rule
    let (code, out, _) = cli(&["params"]);
    assert_eq!(code, 0);
    for p in PARAMS {
        let line = out
            .lines()
            .find(|l| l.split_whitespace().next() == Some(p.name))
            .unwrap_or_else(|| panic!("{} not listed:\n{out}", p.name));
        assert!(
            line.ends_with(&format!("{}; {}", p.description, p.rule.describe(p.unit))),
            "{line}"
        );
    }
    assert!(out.contains("wheelset mass m; > 0 kg"), "{out}");
    assert!(
        out.contains("  eq. 55: beta^2 = (h1*sigma - rho*p1)/(sigma + 1) > 0"),
        "{out}"
    );
}

#[test]
fn refusals_say_the_rule_and_blame_what_the_user_changed() {
    let cases: &[(&[&str], &str)] = &[
        // a negative count: the rule and its range, not "has type integer, got integer -1"
        (
            &["hopf", "-p", "epsilon_points=-1"],
            "-p epsilon_points=-1: invalid parameter `epsilon_points` = -1: must be between 1 and 10000",
        ),
        (
            &["hopf", "-p", "continuation_max_points=-5"],
            "must be between 2 and 100000",
        ),
        // issue 24: a count past what an integer parameter can hold broke its range too
        (
            &["hopf", "-p", "epsilon_points=9223372036854775807"],
            "-p epsilon_points=9223372036854775807: invalid parameter `epsilon_points` = 9.223372036854776e18: must be between 1 and 10000",
        ),
        (
            &["hopf", "-p", "branch_method=-9223372036854775808"],
            "-p branch_method=-9223372036854775808: invalid parameter `branch_method` = -9.223372036854776e18: must be 0 (Weber) or 1 (continuation)",
        ),
        (
            &["hopf", "-p", "epsilon_points=2.5"],
            "`epsilon_points` has type integer (an integer from 1 to 10000), got double value 2.5",
        ),
        // a whole-set rule names the parameter that was changed (h3), not the rule's first (p3)
        (
            &["hopf", "-p", "h3=-0.0"],
            "-p h3=-0.0: invalid parameter `h3` = -0: p3 + rho*sigma*h3 = ",
        ),
        (
            &["hopf", "-p", "rho=0.004"],
            "-p rho=0.004: invalid parameter `rho` = 0.004: beta^2 = ",
        ),
        (
            &["hopf", "-p", "creep_coefficient=1e-98"],
            "invalid parameter `creep_coefficient` = 1e-98: creep_coefficient*k/mass",
        ),
        // use_sim_time is a bool, not an unknown name
        (
            &["hopf", "-p", "use_sim_time=yes"],
            "-p use_sim_time=yes: parameter `use_sim_time` has type bool, got string value \"yes\"",
        ),
        // a non-finite speed is the orbit request's refusal, not a clap parse error
        (
            &["orbit", "--speed", "-inf"],
            "requested speed -inf m/s: must be a positive finite number",
        ),
        // a continuation step below the continuation's smallest step made identical points
        (
            &["branch", "-p", "continuation_step=5e-324"],
            "invalid parameter `continuation_step` = 5e-324: must be >= 1e-7 (in scaled units, from the continuation's smallest step 1e-7 to 1)",
        ),
    ];
    for (args, words) in cases {
        let (code, out, err) = cli(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(words), "{args:?}: `{err}` lacks `{words}`");
        assert!(out.is_empty(), "{args:?}: {out}");
    }
    let (code, _, err) = cli(&["hopf", "-p", "h3=-0.0"]);
    assert!(code == 2 && !err.contains("`p3` ="), "{err}");
    // the floor itself is accepted
    let (code, _, err) = cli(&[
        "params",
        "-p",
        "continuation_step=1e-7",
        "-p",
        "use_sim_time=true",
    ]);
    assert_eq!(code, 0, "{err}");
    // many unknown names: one message with the first few and a count
    let dir = scratch("unknown");
    let file = dir.join("many.yaml");
    let mut text = String::from("/**:\n  ros__parameters:\n");
    for i in 0..30_000 {
        text += &format!("    k{i}: 1\n");
    }
    std::fs::write(&file, text).unwrap();
    let (code, _, err) = cli(&["hopf", "--params", file.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("30000 unknown parameters: `k0`, `k1`, `k2`, `k3`, `k4` and 29995 more"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
