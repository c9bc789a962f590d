//! The fold-of-cycles curve (issue 12): the two-parameter extended system against folds located
//! one-parameter-wise (Hopf point, flanged branch, located fold at a fixed parameter value),
//! the parameter column of the problem's Jacobian against a difference of residuals, refusals,
//! and cancel. Longer runs (a curve over decades, to the Bautin point): `benches/core.rs`.

use hopf_wheelset::chart::fold_curve::{
    fold_at, fold_curve, FoldCurveEnd, FoldCurveError, FoldCurveRequest, FoldCurveSettings,
    FoldStart,
};
use hopf_wheelset::config::Config;
use hopf_wheelset::mesh::Mesh;
use hopf_wheelset::model::{State, WheelsetParams};
use hopf_wheelset::ode::Stats;
use hopf_wheelset::params_file;
use hopf_wheelset::periodic::{ModelParameter, OrbitProblem, Parameter};

/// The wheelset (flange included) of a parameter file, through the ordinary loader.
fn load(file: &str) -> WheelsetParams {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let vals = params_file::load_file(&path, "/", "hopf_wheelset").unwrap();
    let mut cfg = Config::default();
    for (n, v) in &vals {
        params_file::apply(&mut cfg, n, v).unwrap();
    }
    cfg.validate().unwrap();
    cfg.wheelset
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Short one-parameter branches (to 1.2 V0: past the fold at 0.87 V0 and back).
fn settings() -> FoldCurveSettings {
    let mut s = FoldCurveSettings::default();
    s.branch.max_speed_ratio = 1.2;
    s
}

/// [`settings`] at 400 base steps per period: the fold's discretisation error is 6e-10 there
/// (docs/decisions/flange-mesh.md), so two solves on differently graded meshes agree to ~1e-9.
fn fine() -> FoldCurveSettings {
    FoldCurveSettings {
        base_steps: 400,
        ..settings()
    }
}

#[test]
fn fold_curve_in_p3_agrees_with_folds_located_one_parameter_wise() {
    let p = load("params/flange_worn.yaml");
    let s = fine();
    let samples = [1.8e6, 2.3e6];
    let request = FoldCurveRequest {
        parameter: "p3",
        from: 1.6e6,
        to: 2.5e6,
        samples: &samples,
    };
    let mut reported = 0;
    let curve = fold_curve(
        &p,
        FoldStart::Params,
        &request,
        &s,
        &mut |_| reported += 1,
        &|| false,
    )
    .unwrap();
    assert!(curve.complete);
    assert_eq!(curve.parameter, "p3");
    assert_eq!(
        curve.ends,
        vec![
            FoldCurveEnd::RangeEnd {
                parameter_value: 1.6e6
            },
            FoldCurveEnd::RangeEnd {
                parameter_value: 2.5e6
            }
        ]
    );
    // the start: the located fold of params/flange_worn.yaml at 400 base steps (tests/flange.rs)
    assert!(
        rel(curve.start.speed, 2.775425529296) < 1e-8,
        "{}",
        curve.start.speed
    );
    assert_eq!(curve.points.first().unwrap().parameter_value, 1.6e6);
    assert_eq!(curve.points.last().unwrap().parameter_value, 2.5e6);
    assert_eq!(reported, curve.points.len() + curve.samples.len());
    assert_eq!(curve.samples.len(), samples.len());
    for q in &curve.points {
        // a fold of cycles: the multiplier through +1 beside the trivial one (a Jordan block,
        // split by O(sqrt(eps))), the fast pair far inside
        let near1 = q
            .multipliers
            .iter()
            .filter(|m| (*m - 1.0).norm() < 1e-3)
            .count();
        assert_eq!(near1, 2, "{q:?}");
        assert!(q.fold_test.abs() < 1e-9, "{q:?}");
    }
    for q in &curve.samples {
        let one = fold_at(&p, "p3", q.parameter_value, &s).unwrap().unwrap();
        // the same equations, a second method (branch + located test-function zero) on meshes
        // graded from other reference orbits: at 400 base steps each is within 6e-10 of the
        // converged fold, so 1e-8 leaves a margin of 8 (at 100 base steps the two differ by
        // 2e-8, inside that discretisation's 6e-7)
        assert!(
            rel(q.speed, one.speed) < 1e-8,
            "p3 = {}: curve {:.12} vs one-parameter {:.12}",
            q.parameter_value,
            q.speed,
            one.speed
        );
        assert!(rel(q.period, one.period) < 1e-8);
        assert!(rel(q.lateral_amplitude, one.lateral_amplitude) < 1e-7);
    }
}

#[test]
fn the_model_parameter_column_of_the_jacobian_is_the_derivative_of_the_residual() {
    let p = load("params/flange_worn.yaml");
    let h = hopf_wheelset::hopf::analyse(&p).unwrap();
    let m = ModelParameter::by_name("p3").unwrap();
    let pr = OrbitProblem::new(&p, h.gamma0, h.period0, 100)
        .with_free(Parameter::Gamma, h.gamma0)
        .with_free(Parameter::Model(m), 2.0e6)
        .with_state_scale(0.0128)
        .with_mesh(Mesh::Uniform(120));
    let s = State::new(0.0, 0.05, 0.002, 0.01);
    let u = pr.unknowns(&s, h.period0 * 1.1, &[h.gamma0 * 1.05, 2.0e6]);
    let mut st = Stats::default();
    let ev = pr.evaluate(&u, None, &mut st).unwrap();
    for k in [5, 6] {
        let d = 1e-5;
        let (mut a, mut b) = (u.clone(), u.clone());
        a[k] += d;
        b[k] -= d;
        let fd =
            (pr.residual(&a, &mut st).unwrap() - pr.residual(&b, &mut st).unwrap()) / (2.0 * d);
        let col = ev.jacobian.column(k);
        let err = (fd.rows(0, 4) - col.rows(0, 4)).norm() / col.norm();
        assert!(err < 1e-7, "column {k}: {err:e}");
    }
    assert_eq!(m.name(), "p3");
    assert!(ModelParameter::by_name("continuation_step").is_none());
}

#[test]
fn bad_requests_are_refused_naming_what_was_given() {
    let p = load("params/flange_worn.yaml");
    let s = settings();
    let go = |parameter: &str, from: f64, to: f64| {
        let r = FoldCurveRequest {
            parameter,
            from,
            to,
            samples: &[],
        };
        fold_curve(&p, FoldStart::Params, &r, &s, &mut |_| {}, &|| false).unwrap_err()
    };
    let e = go("p9", 1.0, 2.0);
    assert_eq!(e, FoldCurveError::UnknownParameter { name: "p9".into() });
    assert!(e.to_string().contains("`p9`"));
    assert!(matches!(
        go("continuation_step", 1.0, 2.0),
        FoldCurveError::UnknownParameter { .. }
    ));
    assert!(matches!(
        go("p3", f64::NAN, 2.0),
        FoldCurveError::BadRange { .. }
    ));
    assert!(matches!(
        go("p3", 3.0e6, 3.0e6),
        FoldCurveError::BadRange { .. }
    ));
    let e = go("p3", 3.0e6, 4.0e6);
    assert_eq!(
        e,
        FoldCurveError::StartOutsideRange {
            value: 2.0e6,
            from: 3.0e6,
            to: 4.0e6
        }
    );
}

#[test]
fn cancel_between_steps_returns_the_partial_curve() {
    let p = load("params/flange_worn.yaml");
    let s = settings();
    let request = FoldCurveRequest {
        parameter: "h3",
        from: 1.0,
        to: 100.0,
        samples: &[],
    };
    let done = std::cell::Cell::new(0);
    let curve = fold_curve(
        &p,
        FoldStart::Params,
        &request,
        &s,
        &mut |_| done.set(done.get() + 1),
        &|| done.get() >= 3,
    )
    .unwrap();
    assert!(!curve.complete);
    assert!(curve
        .ends
        .iter()
        .all(|e| matches!(e, FoldCurveEnd::Cancelled { .. })));
    assert_eq!(curve.points.len(), 3);
}

#[test]
fn in_h3_the_flange_fold_runs_to_the_bautin_point_and_ends_grazing_the_flange() {
    // The fold of params/flange_worn.yaml is set by the flange contact (max|z| at the
    // clearance); as h3 rises towards the Bautin point of the bound (76), h3 = p3/311.0145, the
    // Hopf point turns supercritical, the fold's speed comes to V0 and the fold orbit only grazes
    // the flange: the curve ends there (measured at h3 = 6430.465, 1.7e-5 below the bound, fold
    // 1.4e-6 below V0), not at zero amplitude.
    let p = load("params/flange_worn.yaml");
    let request = FoldCurveRequest {
        parameter: "h3",
        from: 5.0,
        to: 1.0e4,
        samples: &[],
    };
    let curve = fold_curve(
        &p,
        FoldStart::Params,
        &request,
        &settings(),
        &mut |_| {},
        &|| false,
    )
    .unwrap();
    assert_eq!(
        curve.ends[0],
        FoldCurveEnd::RangeEnd {
            parameter_value: 5.0
        }
    );
    let bound = p.p3 / 311.0145;
    match curve.ends[1] {
        FoldCurveEnd::Grazing {
            parameter_value,
            speed,
            linear_speed,
            first_lyapunov,
        } => {
            assert!(
                rel(parameter_value, bound) < 1e-4,
                "{parameter_value} vs {bound}"
            );
            assert!(
                rel(speed, linear_speed) < 1e-5,
                "{speed} vs V0 {linear_speed}"
            );
            assert!(first_lyapunov.abs() < 1e-4, "{first_lyapunov}");
        }
        ref e => panic!("{e}"),
    }
    let d = p.flange_clearance / p.semi_gauge;
    // along the curve the fold orbit stays at the flange (the band is 0.5 mm = 0.055 d wide)
    assert!(curve
        .points
        .iter()
        .all(|q| q.lateral_amplitude > d && q.lateral_amplitude < 1.01 * d));
    // and the fold speed rises monotonically to V0 as h3 grows
    assert!(curve.points.windows(2).all(|w| w[1].speed >= w[0].speed));
}
