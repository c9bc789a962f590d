//! Stability charts (issue 12): the Hopf curve continued in a parameter against the
//! one-parameter Hopf point at fixed values, the Bautin point for p3 against the paper's bound
//! (76) as h3 moves, request refusals, and cancel (l2 is checked in `hopf::normal_form`).

use hopf_wheelset::chart::{
    compute_chart, validate_request, ChartError, ChartPhase, ChartRequest, CurveEnd, RangeRule,
    Regime,
};
use hopf_wheelset::hopf;
use hopf_wheelset::model::WheelsetParams;
use std::cell::Cell;

fn request(parameter: &str, from: f64, to: f64, points: usize, log: bool) -> ChartRequest {
    ChartRequest {
        parameter: parameter.into(),
        from,
        to,
        points,
        log,
    }
}

fn chart(p: &WheelsetParams, r: &ChartRequest) -> hopf_wheelset::chart::Chart {
    compute_chart(p, r, &mut |_| {}, &|| false).expect("chart")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Points of the continued Hopf curve equal the Hopf point solved from scratch (scan of the
/// spectrum + Newton) at the same parameter value: both are Newton on the same bordered system
/// converged to round-off, so they agree to ~1e-14; 1e-8 is the bar.
#[test]
fn hopf_curve_points_equal_the_one_parameter_hopf_point() {
    let base = WheelsetParams::paper_case(1.0, 0.2);
    let cases = [
        request("a", 2.0e4, 8.0e4, 7, true),
        request("h1", 8.0, 20.0, 6, false),
        request("p1", 2000.0, 4400.0, 6, false),
        request("rho", 0.0, 0.003, 5, false),
        request("sigma", 0.8, 2.0, 5, false),
        request("p3", 100.0, 5.0e6, 9, true),
        request("mass", 700.0, 1200.0, 4, false),
    ];
    for r in &cases {
        let c = chart(&base, r);
        assert!(
            c.complete && c.hopf_curve_end == CurveEnd::RangeEnd,
            "{r:?}: {:?}",
            c.hopf_curve_end
        );
        assert_eq!(c.points.len(), r.points);
        for (k, row) in c.points.iter().enumerate() {
            let mut p = base;
            let spec = hopf_wheelset::config::spec(&r.parameter).unwrap();
            p = hopf_wheelset::chart::hopf_curve::with_value(&p, spec, row.parameter_value);
            let h = hopf::analyse(&p).unwrap();
            let pt = c
                .hopf_curve
                .iter()
                .find(|q| q.sample && q.parameter_value == row.parameter_value)
                .unwrap();
            let what = format!("{} = {} (sample {k})", r.parameter, row.parameter_value);
            assert!(
                rel(row.linear_critical_speed, h.critical_speed) < 1e-8,
                "{what}: V0"
            );
            assert!(rel(pt.gamma0, h.gamma0) < 1e-8, "{what}: Gamma0");
            assert!(rel(pt.beta, h.beta) < 1e-8, "{what}: beta");
            assert!(rel(pt.period0, h.period0) < 1e-8, "{what}: T0");
            // l1 and (64) go through the eigenvectors: round-off 1e-12 relative to their terms
            assert!(
                (pt.first_lyapunov - h.first_lyapunov).abs()
                    < 1e-8 * h.first_lyapunov.abs().max(1e-12),
                "{what}: l1 {} vs {}",
                pt.first_lyapunov,
                h.first_lyapunov
            );
            assert!(
                rel(pt.criterion_64, h.criterion_64) < 1e-8 || h.criterion_64 == 0.0,
                "{what}: (64)"
            );
        }
    }
}

/// The Bautin point in p3 is the paper's bound (76), p3 = 311.0145·h3 (the bound's ratio
/// printed to 7 digits; ours 311.014502…), for several h3: it moves with h3 as the bound says.
/// Located to 1e-12 relative: l1 has opposite signs 1e-9 (relative) on either side.
#[test]
fn bautin_point_in_p3_is_the_papers_bound_and_moves_with_h3() {
    for h3r in [0.5, 1.0, 5.0, 20.0] {
        let base = WheelsetParams::paper_case(h3r, 0.0);
        let h3 = base.h3;
        let c = chart(&base, &request("p3", 10.0 * h3, 1000.0 * h3, 12, true));
        assert_eq!(c.bautin_points.len(), 1, "h3 = {h3}");
        let b = &c.bautin_points[0];
        let want = 311.0145 * h3;
        assert!(
            rel(b.parameter_value, want) < 1e-7,
            "h3 = {h3}: Bautin at p3 = {}",
            b.parameter_value
        );
        assert!(rel(b.parameter_value, b.p3_bound_ratio * h3) < 1e-12);
        for (side, sign) in [(1.0 - 1e-9, -1.0), (1.0 + 1e-9, 1.0)] {
            let mut p = base;
            p.p3 = b.parameter_value * side;
            let l1 = hopf::analyse(&p).unwrap().first_lyapunov;
            assert_eq!(
                l1.signum(),
                sign,
                "h3 = {h3}: l1 = {l1:e} at {side} x Bautin"
            );
        }
        // the regimes on either side
        assert_eq!(c.points[0].regime, Regime::Supercritical);
        assert_eq!(c.points.last().unwrap().regime, Regime::Subcritical);
    }
}

#[test]
fn refused_requests_name_the_value_and_the_rule() {
    let p = WheelsetParams::paper();
    let e = validate_request(&p, &request("p4", 1.0, 2.0, 5, false)).unwrap_err();
    assert!(matches!(e, ChartError::UnknownParameter { ref name } if name == "p4"));
    assert!(
        e.to_string().contains("`p4`") && e.to_string().contains("p3"),
        "{e}"
    );
    // a setting is not a model parameter
    assert!(matches!(
        validate_request(&p, &request("epsilon_max", 0.1, 0.2, 5, false)),
        Err(ChartError::UnknownParameter { .. })
    ));
    let e = validate_request(&p, &request("p3", 1.0, f64::NAN, 5, false)).unwrap_err();
    assert!(
        matches!(
            e,
            ChartError::BadRange {
                rule: RangeRule::NotFinite,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("NaN"), "{e}");
    let e = validate_request(&p, &request("p3", 3.0, 3.0, 5, false)).unwrap_err();
    assert!(matches!(
        e,
        ChartError::BadRange {
            rule: RangeRule::Empty,
            ..
        }
    ));
    let e = validate_request(&p, &request("p3", -1.0, 3.0, 5, true)).unwrap_err();
    assert!(matches!(
        e,
        ChartError::BadRange {
            rule: RangeRule::LogNonPositive,
            ..
        }
    ));
    assert!(
        e.to_string().contains("-1") && e.to_string().contains("log"),
        "{e}"
    );
    let e = validate_request(&p, &request("p3", 1.0, 3.0, 1001, false)).unwrap_err();
    assert_eq!(
        e,
        ChartError::TooManyPoints {
            points: 1001,
            max: 1000
        }
    );
    assert!(e.to_string().contains("1001") && e.to_string().contains("1000"));
    let e = validate_request(&p, &request("p3", 1.0, 3.0, 1, false)).unwrap_err();
    assert_eq!(e, ChartError::TooFewPoints { points: 1, min: 2 });
    // an end where the parameter breaks its own rule: mass must be positive
    let e = validate_request(&p, &request("mass", -5.0, 900.0, 5, false)).unwrap_err();
    assert!(
        matches!(e, ChartError::Params(ref pe) if pe.parameter == "mass" && pe.value == -5.0),
        "{e}"
    );
    assert!(validate_request(&p, &request("p3", 3300.0, 5e6, 50, true)).is_ok());
}

/// Cancel after a few steps: a partial chart, `complete = false`, its rows a prefix of the
/// full chart's; progress came once per step with the phase.
#[test]
fn cancel_returns_a_partial_chart() {
    let p = WheelsetParams::paper();
    let r = request("a", 2.0e4, 8.0e4, 20, false);
    let full = chart(&p, &r);
    let steps = Cell::new(0usize);
    let mut phases = Vec::new();
    let c = compute_chart(
        &p,
        &r,
        &mut |pr| {
            steps.set(steps.get() + 1);
            phases.push(pr.phase);
        },
        &|| steps.get() >= 5,
    )
    .unwrap();
    assert!(!c.complete);
    assert_eq!(c.hopf_curve_end, CurveEnd::Cancelled);
    assert!(!c.points.is_empty() && c.points.len() < r.points);
    assert_eq!(c.points[..], full.points[..c.points.len()]);
    assert_eq!(phases.last(), Some(&ChartPhase::Done));
    assert!(
        phases
            .iter()
            .filter(|p| **p == ChartPhase::HopfCurve)
            .count()
            >= c.points.len()
    );
}
