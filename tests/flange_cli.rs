//! `hopf-wheelset critical-speeds` and the flange parameters' refusals from the CLI (issue 11).

use crate::common::cli_run as cli;

#[test]
fn critical_speeds_of_the_worn_profile_in_json_and_text() {
    let (code, out, err) = cli(&[
        "critical-speeds",
        "--params",
        "params/flange_worn.yaml",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let c = &v["critical_speeds"];
    // the fold confirmed in tests/flange.rs (the_worn_fold_is_right_to_its_error_estimate),
    // printed to the digits its error estimate supports: 2.775425528 ± 2e-9 m/s, nine
    // decimals, nothing more (the JSON number's shortest form has no more digits)
    let nl = c["nonlinear"].as_f64().unwrap();
    assert_eq!(nl.to_string(), "2.775425528");
    assert_eq!(c["nonlinear_error"].as_f64().unwrap(), 2e-9);
    assert_eq!(c["nonlinear_from"], "fold");
    assert_eq!(c["linear"].as_f64().unwrap(), 3.178455989685);
    assert_eq!(c["linear_error"].as_f64().unwrap(), 4e-12);
    assert_eq!(c["bistable_range"][0].as_f64().unwrap(), nl);
    let fold = &v["special_points"][0];
    assert_eq!(fold["kind"], "fold");
    assert_eq!(fold["speed"]["value"].as_f64().unwrap(), nl);
    assert_eq!(fold["speed"]["basis"], "extrapolated");
    assert_eq!(fold["speed"]["levels"].as_array().unwrap().len(), 3);
    assert_eq!(fold["refinement"], 4);
    assert_eq!(fold["within_tolerance"], true);
    assert_eq!(v["discarded"].as_array().unwrap().len(), 0);
    let pen = fold["flange_penetration_m"].as_f64().unwrap();
    assert!(pen > 0.0 && pen < 5e-5, "{pen}");
    let (code, out, err) = cli(&["critical-speeds", "--params", "params/flange_worn.yaml"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("nonlinear critical speed      2.775425528 ± 2e-9 m/s (set by: fold)"),
        "{out}"
    );
    assert!(
        out.contains("bistable range                2.775425528 to 3.178455990 m/s"),
        "{out}"
    );
    assert!(
        out.contains("fold             V = 2.775425528 ± 2e-9 m/s, T = 5.564501647 ± 4e-9 s"),
        "{out}"
    );
    // the paper's wheelset without a flange: supercritical, both speeds V0
    let (code, out, _) = cli(&["critical-speeds"]);
    assert_eq!(code, 0);
    assert!(out.contains("(set by: hopf)") && out.contains("bistable range                none"));
}

#[test]
fn flange_parameters_are_refused_with_the_rule() {
    for (set, want) in [
        ("flange_stiffness=-1", "invalid parameter `flange_stiffness` = -1: must be >= 0 N/m"),
        ("flange_stiffness=inf", "invalid parameter `flange_stiffness` = inf: must be a finite number"),
        ("flange_clearance=0", "invalid parameter `flange_clearance` = 0: must be positive"),
        ("flange_clearance=-0.01", "invalid parameter `flange_clearance` = -0.01: must be positive"),
        ("flange_smoothing=0", "invalid parameter `flange_smoothing` = 0: must be positive"),
        (
            "flange_smoothing=0.0091",
            "invalid parameter `flange_smoothing` = 0.0091: flange_smoothing/flange_clearance = 1.000000: the smoothing must be below the clearance",
        ),
    ] {
        let (code, out, err) = cli(&["critical-speeds", "-p", set]);
        assert_ne!(code, 0, "{set} accepted: {out}");
        assert!(err.contains(want), "{set}: {err}");
        assert!(out.is_empty());
    }
    // the same rule when the clearance shrinks below the smoothing: it names the clearance
    let (code, _, err) = cli(&["hopf", "-p", "flange_clearance=0.0004"]);
    assert_ne!(code, 0);
    assert!(
        err.contains("`flange_clearance` = 0.0004") && err.contains("below the clearance"),
        "{err}"
    );
}

/// Issue 25: `orbit --json` lists the orbits at a speed by increasing max|z|, as `~/get_orbit`
/// does from the flanged branch (`ros_monitor`: `[false, true]` at 2.95 m/s): on the worn
/// profile at 2.95 m/s (bistable range) the unstable orbit, max|y| = max|z|·b = 6.858 mm, then
/// the stable one, 9.187 mm, although the continued branch reaches the stable one first (it
/// starts from a flange-contact orbit: Weber's sweep finds none there).
#[test]
fn orbit_lists_the_orbits_at_a_speed_by_increasing_amplitude() {
    let (code, out, err) = cli(&[
        "orbit",
        "--speed",
        "2.95",
        "--params",
        "params/flange_worn.yaml",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let b = v["config"]["wheelset"]["semi_gauge"].as_f64().unwrap();
    let orbits: Vec<(bool, f64)> = v["orbits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            let mm = o["lateral_amplitude"].as_f64().unwrap() * b * 1e3;
            (o["stable"].as_bool().unwrap(), (mm * 1e3).round() / 1e3)
        })
        .collect();
    assert_eq!(orbits, [(false, 6.858), (true, 9.187)], "{out}");
}
