//! Stability charts (issue 12): the Hopf curve continued in a parameter against the
//! one-parameter Hopf point at fixed values, the Bautin point for p3 against the paper's bound
//! (76) as h3 moves, request refusals, and cancel (l2 is checked in `hopf::normal_form`); the
//! fold phase: chart rows' folds against folds located one-parameter-wise, the regime
//! sequence of the worn profile over p3, progress and cancel in the fold phase.

use hopf_wheelset::chart::fold_curve::{self, fold_at, FoldCurveSettings};
use hopf_wheelset::chart::{
    compute_chart, compute_chart_with, validate_request, ChartError, ChartPhase, ChartRequest,
    ChartSettings, CurveEnd, FoldCurveEnd, RangeRule, Regime,
};
use hopf_wheelset::config::Config;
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

/// The Hopf curve only (the fold phase off): the tests of the Hopf curve and its Bautin points.
fn hopf_only() -> ChartSettings {
    ChartSettings {
        fold_curve: false,
        ..ChartSettings::default()
    }
}

fn chart(p: &WheelsetParams, r: &ChartRequest) -> hopf_wheelset::chart::Chart {
    let c = compute_chart_with(p, r, &hopf_only(), &mut |_| {}, &|| false).expect("chart");
    assert_eq!(c.fold_curve_ends, vec![FoldCurveEnd::NotComputed]);
    assert!(c.fold_curve.is_empty() && c.points.iter().all(|r| r.fold.is_none()));
    c
}

/// The wheelset (flange included) of a parameter file, through the ordinary loader.
fn load(file: &str) -> WheelsetParams {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let vals = hopf_wheelset::params_file::load_file(&path, "/", "hopf_wheelset").unwrap();
    let mut cfg = Config::default();
    for (n, v) in &vals {
        hopf_wheelset::params_file::apply(&mut cfg, n, v).unwrap();
    }
    cfg.validate().unwrap();
    cfg.wheelset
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
    let c = compute_chart_with(
        &p,
        &r,
        &hopf_only(),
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

/// Short one-parameter branches (to 1.2 V0: past the fold at 0.87 V0 and back) at 400 base
/// steps per period: the fold's discretisation error is 6e-10 there (docs/decisions/
/// flange-mesh.md), so the fold curve and a located fold, solved on meshes graded from
/// different reference orbits, agree to ~1e-9 (docs/decisions/fold-curve.md: ≤ 3.2e-10
/// measured); at the default 100 steps they differ by a few 1e-8, inside that
/// discretisation's 6e-7, so 1e-8 is asserted at 400.
fn fine() -> ChartSettings {
    let mut fold = FoldCurveSettings {
        base_steps: 400,
        ..FoldCurveSettings::default()
    };
    fold.branch.max_speed_ratio = 1.2;
    ChartSettings {
        fold_curve: true,
        fold,
    }
}

/// The chart's rows get their fold of cycles from the fold curve (the two-parameter extended
/// system solved with p3 fixed at the row's value); re-solved one-parameter-wise (Hopf point,
/// flanged branch at that p3, located fold: `fold_at`) it agrees to 1e-8 in speed and period.
#[test]
fn chart_rows_fold_speeds_agree_with_folds_located_one_parameter_wise() {
    let p = load("params/flange_worn.yaml");
    let s = fine();
    let r = request("p3", 1.6e6, 2.5e6, 4, false);
    let c = compute_chart_with(&p, &r, &s, &mut |_| {}, &|| false).unwrap();
    assert!(c.complete, "{:?}", c.fold_curve_ends);
    assert_eq!(
        c.fold_curve_ends,
        vec![
            FoldCurveEnd::Ended(fold_curve::FoldCurveEnd::RangeEnd {
                parameter_value: 1.6e6
            }),
            FoldCurveEnd::Ended(fold_curve::FoldCurveEnd::RangeEnd {
                parameter_value: 2.5e6
            })
        ]
    );
    assert!(c.fold_curve.len() >= r.points);
    for row in &c.points {
        assert_eq!(row.regime, Regime::SubcriticalWithFold, "{row:?}");
        let f = row.fold.as_ref().expect("a fold at every row");
        assert_eq!(row.nonlinear_critical_speed, Some(f.speed));
        assert_eq!(
            row.bistable_range,
            Some([f.speed, row.linear_critical_speed])
        );
        assert!(f.speed < row.linear_critical_speed);
    }
    // rows away from the start (p3 = 1.9e6, nearest the file's 2e6) and the start itself
    for k in [0, 1, 3] {
        let row = &c.points[k];
        let f = row.fold.as_ref().unwrap();
        let one = fold_at(&p, "p3", row.parameter_value, &s.fold)
            .unwrap()
            .unwrap();
        let what = format!("p3 = {}", row.parameter_value);
        assert!(
            rel(f.speed, one.speed) < 1e-8,
            "{what}: chart {:.12} vs one-parameter {:.12} m/s",
            f.speed,
            one.speed
        );
        assert!(rel(f.period, one.period) < 1e-8, "{what}: period");
        assert!(
            rel(f.lateral_amplitude_m, one.lateral_amplitude_m) < 1e-7,
            "{what}: amplitude"
        );
        assert!(
            rel(f.yaw_amplitude, one.yaw_amplitude) < 1e-7,
            "{what}: yaw"
        );
        // a fold of cycles: the multiplier through +1 beside the trivial one
        let near1 = f
            .multipliers
            .iter()
            .filter(|m| (*m - 1.0).norm() < 1e-3)
            .count();
        assert_eq!(near1, 2, "{what}: {:?}", f.multipliers);
    }
}

/// The worn profile over p3 across the bound (76): supercritical below the Bautin point
/// (p3 = 311.0145 h3 = 3219.0), subcritical with the flange's fold above, bistable between
/// the fold and V0 up to the range end; the fold curve ends towards the Bautin point where its
/// orbit only grazes the flange (it does not shrink into it: docs/decisions/fold-curve.md) and
/// at the range end. Progress came in the fold phase, once per step of the curve at least.
#[test]
fn regime_sequence_of_the_worn_profile_over_p3() {
    let p = load("params/flange_worn.yaml");
    let r = request("p3", 1000.0, 5.0e6, 8, true);
    let mut fold_reports = 0;
    let mut done = Vec::new();
    let c = compute_chart(
        &p,
        &r,
        &mut |pr| {
            if pr.phase == ChartPhase::FoldCurve {
                fold_reports += 1;
                done.push(pr.points_done);
                assert_eq!(pr.points_total, 8);
            }
        },
        &|| false,
    )
    .unwrap();
    assert!(c.complete);
    let regimes: Vec<Regime> = c.points.iter().map(|r| r.regime).collect();
    let mut want = vec![Regime::Supercritical];
    want.extend([Regime::SubcriticalWithFold; 7]);
    assert_eq!(regimes, want, "{:?}", c.fold_curve_ends);
    assert_eq!(c.bautin_points.len(), 1);
    let bautin = c.bautin_points[0].parameter_value;
    assert!(rel(bautin, 311.0145 * 10.35) < 1e-7);
    for row in &c.points[1..] {
        let [lo, hi] = row.bistable_range.unwrap();
        assert!(lo < hi && hi == row.linear_critical_speed, "{row:?}");
        let f = row.fold.as_ref().unwrap();
        // the fold orbit runs in the flange: max|y| above the clearance 9.1 mm
        assert!(
            f.flange_penetration_m > 0.0 && f.lateral_amplitude_m > 0.0091,
            "{f:?}"
        );
    }
    // the fold speed falls with p3 (3.18 m/s near the bound, 2.15 m/s at 5e6)
    for w in c.points[1..].windows(2) {
        assert!(w[1].nonlinear_critical_speed < w[0].nonlinear_critical_speed);
    }
    match &c.fold_curve_ends[..] {
        [FoldCurveEnd::Ended(fold_curve::FoldCurveEnd::Grazing {
            parameter_value,
            speed,
            linear_speed,
            ..
        }), FoldCurveEnd::Ended(fold_curve::FoldCurveEnd::RangeEnd {
            parameter_value: end,
        })] => {
            // within 1 % of the Bautin point, the fold's speed come to V0 (1e-4 relative)
            assert!(rel(*parameter_value, bautin) < 1e-2, "{parameter_value}");
            assert!(
                rel(*speed, *linear_speed) < 1e-4,
                "{speed} vs {linear_speed}"
            );
            assert_eq!(*end, 5.0e6);
        }
        e => panic!("fold curve ends {e:?}"),
    }
    assert!(fold_reports >= c.fold_curve.len(), "{fold_reports}");
    assert!(done.windows(2).all(|w| w[0] <= w[1]) && done.last() == Some(&7));
}

/// Cancel during the fold phase: a partial chart (`complete = false`), every Hopf row there,
/// the folds solved so far kept (each equal to the full chart's), the curve's end saying
/// cancelled; progress came in the fold phase and the last report is `Done`.
#[test]
fn cancel_in_the_fold_phase_returns_a_partial_chart() {
    let p = load("params/flange_worn.yaml");
    let r = request("p3", 1.0e6, 3.0e6, 5, false);
    let full = compute_chart(&p, &r, &mut |_| {}, &|| false).unwrap();
    assert!(full.complete && full.points.iter().all(|r| r.fold.is_some()));
    let fold_steps = Cell::new(0usize);
    let mut phases = Vec::new();
    let c = compute_chart(
        &p,
        &r,
        &mut |pr| {
            if pr.phase == ChartPhase::FoldCurve {
                fold_steps.set(fold_steps.get() + 1);
            }
            phases.push(pr.phase);
        },
        &|| fold_steps.get() >= 3,
    )
    .unwrap();
    assert!(!c.complete);
    assert_eq!(c.hopf_curve_end, CurveEnd::RangeEnd);
    assert_eq!(c.points.len(), r.points);
    assert!(
        c.fold_curve_ends.iter().any(|e| matches!(
            e,
            FoldCurveEnd::Ended(fold_curve::FoldCurveEnd::Cancelled { .. })
        )),
        "{:?}",
        c.fold_curve_ends
    );
    let with_fold = c.points.iter().filter(|r| r.fold.is_some()).count();
    assert!(with_fold >= 1 && with_fold < r.points, "{with_fold}");
    for (a, b) in c.points.iter().zip(&full.points) {
        assert_eq!(a.linear_critical_speed, b.linear_critical_speed);
        if let Some(f) = &a.fold {
            assert_eq!(f.speed, b.fold.as_ref().unwrap().speed);
        }
    }
    assert!(c.fold_curve.len() < full.fold_curve.len());
    assert_eq!(phases.last(), Some(&ChartPhase::Done));
    // cancelled within one step: no fold-phase report after the third but the one that
    // returned the partial curve
    assert!(fold_steps.get() <= 4, "{}", fold_steps.get());
}
