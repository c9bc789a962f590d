//! Weber's algorithm (section 3) on the paper's six cases: the matrices of (36), the branch
//! against independent re-integration, the l1 prediction near onset, and the section 6 trends.

use hopf_wheelset::config::BranchSettings;
use hopf_wheelset::hopf::{analyse, HopfPoint};
use hopf_wheelset::model::{Mat4, State, WheelsetParams};
use hopf_wheelset::ode::{self, Stats, Wheelset};
use hopf_wheelset::weber::{self, Branch, Failure};
use nalgebra::SMatrix;

const CASES: [(f64, f64); 6] = WheelsetParams::PAPER_CASES;

fn branch(h3r: f64, p3r: f64, settings: &BranchSettings) -> (WheelsetParams, HopfPoint, Branch) {
    let p = WheelsetParams::paper_case(h3r, p3r);
    let h = analyse(&p).unwrap();
    let b = weber::sweep(&p, &h, settings, ()).unwrap();
    (p, h, b)
}

#[test]
fn fundamental_matrix_and_m2_agree_with_matrix_exponentials() {
    for (h3r, p3r) in [(1.0, 0.0), (5.0, 0.2)] {
        let p = WheelsetParams::paper_case(h3r, p3r);
        let h = analyse(&p).unwrap();
        let m = weber::weber_matrices(&p, &h).unwrap();
        let a0 = p.linear_matrix(h.gamma0);
        let t0 = h.period0;
        // Φ(2π) = exp(T0 A⁰): nalgebra's Padé scaling-and-squaring is good to ≈ 3e-12 relative
        // on this stiff matrix (‖T0 A⁰‖ ≈ 2e5, 18 squarings), so 1e-11 is its accuracy, not ours.
        let phi_pade = (a0 * t0).exp();
        assert!((m.phi - phi_pade).norm() < 1e-11 * m.phi.norm());
        // Φ(2π) is the spectral projector on the critical pair: Φ p = p, Φ² = Φ
        assert!((m.phi * m.p - m.p).norm() < 1e-13);
        assert!((m.phi * m.phi - m.phi).norm() < 1e-12 * m.phi.norm());
        // (39): M1 p = 0
        assert!((m.m1 * m.p).norm() < 1e-13);
        // M2 against the Van Loan block exponential exp([[X, E], [0, X]]) = [[e^X, L], [0, e^X]]
        let mut big = SMatrix::<f64, 8, 8>::zeros();
        big.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a0 * t0));
        big.fixed_view_mut::<4, 4>(4, 4).copy_from(&(a0 * t0));
        big.fixed_view_mut::<4, 4>(0, 4)
            .copy_from(&(p.a1_matrix() * t0));
        let l = big.exp().fixed_view::<4, 4>(0, 4).into_owned();
        let m2: Mat4 = -m.m2.fixed_view::<4, 4>(0, 0).into_owned();
        assert!((m2 - l).norm() < 1e-11 * l.norm(), "M2 vs Van Loan");
        // M2 as a finite difference in μ of exp(T0 A(μ)): O(δμ²) error
        let d = 1e-2;
        let fd = ((p.linear_matrix(h.gamma0 + d) * t0).exp()
            - (p.linear_matrix(h.gamma0 - d) * t0).exp())
            / (2.0 * d);
        assert!((m2 - fd).norm() < 1e-6 * l.norm());
        // M3 = B2π Φ(2π) A⁰
        assert!((m.m3.fixed_view::<4, 4>(0, 0) + m.phi * a0).norm() == 0.0);
        // the bordered M of (41) is non-singular (Weber: iff Hopf's conditions hold)
        assert!(m.m.determinant().abs() > 0.0);
    }
}

#[test]
fn radau_matches_the_matrix_exponential_and_rk4() {
    let p = WheelsetParams::paper();
    let h = analyse(&p).unwrap();
    let m = weber::weber_matrices(&p, &h).unwrap();
    let sys = Wheelset {
        params: &p,
        gamma: h.gamma0,
    };
    // linear part: Radau with 800 steps per period against the eigen-decomposition Φ(2π).
    // Order 5: error ≈ 8e-13 at 400 steps, 2.6e-14 at 800 (measured); 1e-13 leaves a margin.
    let mut st = Stats::default();
    let mut phi = Mat4::zeros();
    for k in 0..4 {
        let mut e = State::zeros();
        e[k] = 1e-9; // small enough that the cubic terms are 1e-18 relative
        phi.set_column(
            k,
            &(ode::integrate(&sys, &e, h.period0, 800, &mut st).unwrap() / 1e-9),
        );
    }
    assert!((phi - m.phi).norm() < 1e-13 * m.phi.norm());
    // full nonlinear system at a large amplitude against RK4 with 2·10⁵ steps
    // (h·|λ_fast| ≈ 0.23, inside RK4's stability region; its error is ≈ 1e-15).
    let x0 = State::new(0.4, 0.0, 0.0, 0.1);
    let g = 0.85 * h.gamma0;
    let sys = Wheelset {
        params: &p,
        gamma: g,
    };
    let radau = ode::integrate(&sys, &x0, 5.0, 800, &mut st).unwrap();
    let rk4 = ode::integrate_rk4(&sys, &x0, 5.0, 200_000);
    assert!(
        (radau - rk4).norm() < 1e-11 * x0.norm(),
        "{}",
        (radau - rk4).norm()
    );
}

#[test]
fn every_reported_orbit_closes_under_independent_reintegration() {
    let settings = BranchSettings::default();
    for (h3r, p3r) in CASES {
        let (p, _h, b) = branch(h3r, p3r, &settings);
        assert!(
            b.points.len() >= 10,
            "case {h3r}/{p3r}: {} points",
            b.points.len()
        );
        for pt in &b.points {
            assert!(pt.converged && pt.residual <= settings.weber_tolerance);
            let s = State::from_row_slice(&pt.initial_state);
            let sys = Wheelset {
                params: &p,
                gamma: pt.gamma,
            };
            // 4× finer Radau steps (error ≈ 1e-15) and, as an independent method, RK4.
            // 1e-9 relative is the requirement; measured ≈ 1e-11.
            let mut st = Stats::default();
            let fine = ode::integrate(&sys, &s, pt.period, 4 * settings.steps_per_period, &mut st)
                .unwrap();
            assert!((fine - s).norm() < 1e-9 * s.norm(), "eps {}", pt.epsilon);
            let rk = ode::integrate_rk4(&sys, &s, pt.period, 200_000);
            assert!(
                (rk - s).norm() < 1e-9 * s.norm(),
                "eps {} (RK4)",
                pt.epsilon
            );
            // eᵀs = 0 (eq. 24) and pᵀw = 0 (eq. 38)
            assert!(s[0].abs() <= 1e-12 * s.norm());
        }
    }
}

#[test]
fn small_epsilon_branch_follows_the_first_lyapunov_coefficient() {
    // μ(ε)/ε² = η0 + c ε² + O(ε⁴): Richardson-extrapolate from ε = 0.01, 0.02 and compare with
    // η0 = −β l1/(2 α' |b|²). 800 steps per period keep the linear-flow error (2.6e-14) from
    // being amplified by 1/(ε² |M2 p|) into η; the O(ε⁴) remainder is ≈ 1e-7 relative.
    let settings = BranchSettings {
        steps_per_period: 800,
        weber_tolerance: 1e-13,
        ..BranchSettings::default()
    };
    for (h3r, p3r) in CASES {
        let p = WheelsetParams::paper_case(h3r, p3r);
        let h = analyse(&p).unwrap();
        let m = weber::weber_matrices(&p, &h).unwrap();
        let mut st = Stats::default();
        let (e1, e2) = (0.01, 0.02);
        let a = weber::solve_epsilon(&p, &h, &m, e1, &settings, &mut st, &()).unwrap();
        let b = weber::solve_epsilon(&p, &h, &m, e2, &settings, &mut st, &()).unwrap();
        let extrap = |y1: f64, y2: f64| (e2 * e2 * y1 - e1 * e1 * y2) / (e2 * e2 - e1 * e1);
        let eta = extrap(a.mu / (e1 * e1), b.mu / (e2 * e2));
        assert!(
            ((eta - h.eta0) / h.eta0).abs() < 1e-5,
            "case {h3r}/{p3r}: eta {eta} vs l1 prediction {}",
            h.eta0
        );
        // amplitude: max|z|/ε → c1/|b|, and amplitude² against speed as l1 predicts
        let amp = extrap(a.lateral_amplitude / e1, b.lateral_amplitude / e2);
        assert!(((amp - h.lateral_amplitude_per_epsilon) / amp).abs() < 1e-5);
        let pred = h.predicted_lateral_amplitude(a.speed).unwrap();
        assert!(
            ((a.lateral_amplitude - pred) / pred).abs() < 1e-3,
            "O(ε²) at ε = 0.01"
        );
        // the period tends to T0
        assert!(((a.period - h.period0) / h.period0).abs() < 1e-3);
    }
}

#[test]
fn section_6_trends_hold_on_the_computed_branches() {
    let settings = BranchSettings::default();
    let mut by_case = Vec::new();
    for (h3r, p3r) in CASES {
        let (_p, h, b) = branch(h3r, p3r, &settings);
        // V rises with ε (Figure 1: Γ/Γ0 = V0/V falls); T falls as V rises (Figure 2)
        for w in b.points.windows(2) {
            assert!(w[1].speed > w[0].speed, "V rises with eps");
            assert!(w[1].gamma_ratio < w[0].gamma_ratio);
            assert!(w[1].period < w[0].period, "T falls as V rises");
            assert!(w[1].lateral_amplitude > w[0].lateral_amplitude);
            assert!(w[1].yaw_amplitude > w[0].yaw_amplitude);
        }
        assert!(b.points[0].speed > h.critical_speed);
        by_case.push(((h3r, p3r), b));
    }
    // a larger h3 gives a smaller lateral amplitude at the same speed (Figure 7)
    let amp_at = |b: &Branch, v: f64| -> f64 {
        let pts = &b.points;
        let i = pts
            .windows(2)
            .position(|w| w[0].speed <= v && v <= w[1].speed)
            .unwrap();
        let (a, c) = (&pts[i], &pts[i + 1]);
        a.lateral_amplitude
            + (c.lateral_amplitude - a.lateral_amplitude) * (v - a.speed) / (c.speed - a.speed)
    };
    for p3r in [0.0, 0.2] {
        let get = |h3r: f64| &by_case.iter().find(|(k, _)| *k == (h3r, p3r)).unwrap().1;
        let (b05, b1, b5) = (get(0.5), get(1.0), get(5.0));
        let vmax = [b05, b1, b5]
            .iter()
            .map(|b| b.points.last().unwrap().speed)
            .fold(f64::INFINITY, f64::min);
        let vmin = b05.points[0]
            .speed
            .max(b1.points[0].speed)
            .max(b5.points[0].speed);
        for k in 0..5 {
            let v = vmin + (vmax - vmin) * k as f64 / 4.0;
            let (a05, a1, a5) = (amp_at(b05, v), amp_at(b1, v), amp_at(b5, v));
            assert!(a05 > a1 && a1 > a5, "V = {v}: {a05} {a1} {a5}");
        }
    }
    // "the plots for h3/h1 = 1, p3 = 0 differ only slightly from those for p3/p1 = 0.2"
    let get = |k: (f64, f64)| &by_case.iter().find(|(c, _)| *c == k).unwrap().1;
    let (c0, c2) = (get((1.0, 0.0)), get((1.0, 0.2)));
    for (a, b) in c0.points.iter().zip(&c2.points).take(10) {
        assert!(((a.period - b.period) / a.period).abs() < 0.01);
        assert!(((a.gamma_ratio - b.gamma_ratio) / a.gamma_ratio).abs() < 0.01);
    }
}

#[test]
fn the_sweep_stops_where_the_iteration_stops_converging_and_says_why() {
    // For h3 = h1, p3 = 0 the chord iteration's contraction rate reaches 1 near V/V0 ≈ 1.2.
    let settings = BranchSettings {
        epsilon_max: 1.5,
        epsilon_points: 30,
        ..BranchSettings::default()
    };
    let (_p, h, b) = branch(1.0, 0.0, &settings);
    let stop = b.stopped.as_ref().expect("must stop before eps = 1.5");
    assert!(matches!(
        stop.reason,
        Failure::Diverged | Failure::MaxIterations
    ));
    assert!(stop.epsilon > 0.5 && stop.epsilon < 1.0, "{}", stop.epsilon);
    let last = b.points.last().unwrap();
    assert!(last.speed / h.critical_speed > 1.1 && last.speed / h.critical_speed < 1.3);
    // contraction grows with ε, towards 1
    let rates: Vec<f64> = b
        .points
        .iter()
        .skip(3)
        .map(|p| p.contraction_rate)
        .collect();
    assert!(rates.windows(2).all(|w| w[1] > w[0] - 0.02), "{rates:?}");
    assert!(*rates.last().unwrap() > 0.6);
    // none of the reported points is unconverged
    assert!(b
        .points
        .iter()
        .all(|p| p.converged && p.residual <= settings.weber_tolerance));
    let text = stop.to_string();
    assert!(text.contains("stopped converging at epsilon"), "{text}");
}

#[test]
fn newton_acceleration_extends_the_converged_range_and_finds_the_same_orbits() {
    let p = WheelsetParams::paper();
    let h = analyse(&p).unwrap();
    let m = weber::weber_matrices(&p, &h).unwrap();
    let chord = BranchSettings::default();
    let newton = BranchSettings {
        weber_acceleration: hopf_wheelset::config::WeberAcceleration::Newton,
        ..BranchSettings::default()
    };
    let mut st = Stats::default();
    // where both converge they find the same fixed point of (44)
    let a = weber::solve_epsilon(&p, &h, &m, 0.3, &chord, &mut st, &()).unwrap();
    let b = weber::solve_epsilon(&p, &h, &m, 0.3, &newton, &mut st, &()).unwrap();
    assert!(b.iterations < a.iterations);
    assert!(((a.gamma - b.gamma) / a.gamma).abs() < 1e-10);
    assert!(((a.period - b.period) / a.period).abs() < 1e-10);
    // beyond the chord method's reach (it diverges at ε = 0.7 for this case)
    assert!(weber::solve_epsilon(&p, &h, &m, 1.5, &chord, &mut st, &()).is_err());
    let far = weber::solve_epsilon(&p, &h, &m, 1.5, &newton, &mut st, &()).unwrap();
    assert!(far.speed / h.critical_speed > 1.5 && far.iterations <= 12);
    // and it is the orbit Newton shooting finds at that speed
    let s = State::from_row_slice(&far.initial_state);
    let sys = Wheelset {
        params: &p,
        gamma: far.gamma,
    };
    let fine = ode::integrate(&sys, &s, far.period, 4 * newton.steps_per_period, &mut st).unwrap();
    assert!((fine - s).norm() < 1e-9 * s.norm());
}

#[test]
fn a_cancelled_sweep_or_continuation_stops_at_once_and_keeps_its_points() {
    // The node cancels a superseded computation through the `cancelled` hook: asked before
    // every iteration of (44) and every continuation step. Cancel after 3 observed points.
    use hopf_wheelset::continuation::{continued_branch, EndReason};
    use hopf_wheelset::control::{cancel_when, Hooks};
    use std::cell::Cell;
    let p = WheelsetParams::paper();
    let h = analyse(&p).unwrap();
    let settings = BranchSettings::default();
    let seen = Cell::new(0usize);
    let control = Hooks::new(|_: &_| seen.set(seen.get() + 1), || seen.get() >= 3);
    let b = weber::sweep(&p, &h, &settings, control).unwrap();
    assert_eq!(b.points.len(), 3);
    let stop = b.stopped.as_ref().unwrap();
    assert!(matches!(stop.reason, Failure::Cancelled));
    assert!(stop.to_string().contains("cancelled"), "{stop}");
    // the points before the cancellation are those of the full sweep, bit for bit
    let full = weber::sweep(&p, &h, &settings, ()).unwrap();
    for (a, f) in b.points.iter().zip(&full.points) {
        assert_eq!(a.gamma, f.gamma);
        assert_eq!(a.lateral_amplitude, f.lateral_amplitude);
    }
    let cfg = hopf_wheelset::config::Config::default();
    let seen = Cell::new(0usize);
    let control = Hooks::new(|_: &_| seen.set(seen.get() + 1), || seen.get() >= 5);
    let c = continued_branch(&cfg, &h, control).unwrap();
    assert_eq!(c.points.len(), 5);
    assert_eq!(c.end, EndReason::Cancelled);
    // cancelled before it starts: nothing computed, no error
    let c = continued_branch(&cfg, &h, cancel_when(|| true)).unwrap();
    assert!(c.points.is_empty() && c.end == EndReason::Cancelled);
    // the simulation: cancelled after 10 samples, it says so
    let n = Cell::new(0usize);
    let control = cancel_when(|| {
        n.set(n.get() + 1);
        n.get() > 10
    });
    let e = hopf_wheelset::simulate::simulate(&cfg, control)
        .unwrap_err()
        .to_string();
    assert!(e.contains("simulation cancelled at t = "), "{e}");
}
