//! The orbit at a requested forward speed (Newton shooting with the exact monodromy of the
//! discrete Radau flow) against Weber's branch — two methods for the same orbit — and the
//! refusals of requests outside the branch.

use hopf_wheelset::branch::at_speed::orbits_at_speed;
use hopf_wheelset::config::Config;
use hopf_wheelset::hopf::analyse;
use hopf_wheelset::model::{Mat4, State, WheelsetParams};
use hopf_wheelset::ode::{self, Stats, Wheelset};
use hopf_wheelset::orbit::{floquet_multipliers, Orbit};
use hopf_wheelset::weber::{self, Branch};

/// The orbit at `speed` (m/s) from Weber's branch (the first, if several), or the refusal as text.
fn orbit_at_speed(b: &Branch, speed: f64, samples: usize) -> Result<Orbit, String> {
    orbits_at_speed(b, speed, samples)
        .map(|o| o.into_iter().next().expect("an answer has an orbit"))
        .map_err(|e| e.to_string())
}

fn setup(h3r: f64, p3r: f64) -> (Config, Branch) {
    let c = Config {
        wheelset: WheelsetParams::paper_case(h3r, p3r),
        ..Config::default()
    };
    let h = analyse(&c.wheelset).unwrap();
    let b = weber::sweep(&c.wheelset, &h, &c.branch, ()).unwrap();
    (c, b)
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn shooting_at_a_weber_speed_reproduces_weber_s_orbit() {
    for (h3r, p3r) in [(1.0, 0.0), (5.0, 0.2), (0.5, 0.0)] {
        let (c, b) = setup(h3r, p3r);
        for pt in b.points.iter().step_by(4) {
            let o = orbit_at_speed(&b, pt.speed, 0).unwrap();
            // Same Γ by construction (to the round-off of V ↔ Γ). Both solve the same discrete
            // problem; Weber stops when closure and update are below 1e-11; measured ≤ 1e-13
            // on T. At fixed Γ the amplitude is ill-conditioned near onset (max|z|² ∝ μ):
            // Weber's μ, known to tol·Γ0, moves the amplitude by ≈ tol·Γ0/(2|μ|) relative.
            assert!(rel(o.gamma, pt.gamma) < 1e-14);
            assert!(
                rel(o.period, pt.period) < 1e-12,
                "T {} {}",
                o.period,
                pt.period
            );
            let amp_tol = 1e-9f64.max(c.branch.weber_tolerance * b.hopf.gamma0 / pt.mu.abs());
            assert!(rel(o.lateral_amplitude, pt.lateral_amplitude) < amp_tol);
            assert!(rel(o.yaw_amplitude, pt.yaw_amplitude) < amp_tol);
            assert!(rel(o.yaw_rate_amplitude, pt.yaw_rate_amplitude) < amp_tol);
            assert!(rel(o.epsilon, pt.epsilon) < amp_tol);
            assert!(o.residual < 1e-12);
            // trivial multiplier 1 (the orbit's own direction), the rest inside: stable
            assert!(
                (o.multipliers[0] - 1.0).norm() < 1e-8,
                "{}",
                o.multipliers[0]
            );
            assert!(o.stable && o.floquet_multiplier.norm() < 1.0);
            // Weber's point carries its own multipliers (one variational integration after
            // convergence): the same orbit, so the same multipliers, to the amplitude's
            // uncertainty (the multiplier moves with the orbit by O(1) per unit amplitude)
            assert_eq!(pt.stable, o.stable);
            for (a, b) in pt.multipliers.iter().zip(&o.multipliers) {
                assert!((a - b).norm() < amp_tol, "multiplier {a} vs {b}");
            }
            assert!((pt.floquet_multiplier - o.floquet_multiplier).norm() < amp_tol);
        }
    }
}

#[test]
fn monodromy_of_the_discrete_flow_matches_finite_differences() {
    let p = WheelsetParams::paper_case(5.0, 0.2);
    let sys = Wheelset {
        params: &p,
        gamma: 8000.0,
    };
    let x0 = State::new(0.1, 0.2, 0.03, -0.01);
    let mut st = Stats::default();
    let (x, phi) = ode::integrate_variational(&sys, &x0, 4.0, 400, &mut st).unwrap();
    assert_eq!(x, ode::integrate(&sys, &x0, 4.0, 400, &mut st).unwrap());
    let mut fd = Mat4::zeros();
    for k in 0..4 {
        let d = 1e-6;
        let mut a = x0;
        a[k] += d;
        let mut b = x0;
        b[k] -= d;
        let col = (ode::integrate(&sys, &a, 4.0, 400, &mut st).unwrap()
            - ode::integrate(&sys, &b, 4.0, 400, &mut st).unwrap())
            / (2.0 * d);
        fd.set_column(k, &col);
    }
    // central differences: O(d²) truncation ≈ 1e-12, round-off ≈ 1e-16/1e-6 · ‖Φ‖
    assert!(
        (phi - fd).norm() < 1e-8 * phi.norm(),
        "{}",
        (phi - fd).norm()
    );
    // at the equilibrium the monodromy over T0 is Φ(2π), eigenvalues 1, 1 and ≈ 0, 0
    let h = analyse(&p).unwrap();
    let sys0 = Wheelset {
        params: &p,
        gamma: h.gamma0,
    };
    let (_, phi0) =
        ode::integrate_variational(&sys0, &State::zeros(), h.period0, 800, &mut st).unwrap();
    let m = floquet_multipliers(&phi0);
    assert!((m[0] - 1.0).norm() < 1e-10 && (m[1] - 1.0).norm() < 1e-6);
    assert!(m[2].norm() < 1e-10 && m[3].norm() < 1e-10);
}

#[test]
fn samples_cover_one_period_from_the_initial_state() {
    let (_, b) = setup(1.0, 0.0);
    let o = orbit_at_speed(&b, 3.4, 64).unwrap();
    assert_eq!(o.samples.len(), 64);
    assert_eq!(o.samples[0].z, o.initial_state[0]);
    let dt = o.period / 64.0;
    for (i, s) in o.samples.iter().enumerate() {
        assert!((s.t - i as f64 * dt).abs() < 1e-12);
        assert!(s.z.abs() <= o.lateral_amplitude * (1.0 + 1e-12));
        assert!(s.theta.abs() <= o.yaw_amplitude * (1.0 + 1e-12));
    }
    // half a period later the orbit is the mirror image (the equations are odd in x)
    let half = &o.samples[32];
    assert!((half.z_dot + o.samples[0].z_dot).abs() < 1e-9);
    assert!((half.theta + o.samples[0].theta).abs() < 1e-9);
}

#[test]
fn requests_outside_the_branch_are_refused_with_the_reason() {
    let (_, b) = setup(1.0, 0.0);
    let v0 = b.hopf.critical_speed;
    let vmax = b.points.last().unwrap().speed;
    let cases: [(f64, usize, &str); 9] = [
        (f64::NAN, 10, "positive finite"),
        (f64::INFINITY, 10, "positive finite"),
        (-3.5, 10, "positive finite"),
        (0.0, 10, "positive finite"),
        (0.5 * v0, 10, "equilibrium is stable"),
        (v0, 10, "equilibrium is stable"),
        (vmax * 1.01, 10, "computed branch covers"),
        (3.4, 1, "samples"),
        (3.4, 10_000_000, "samples"),
    ];
    for (v, n, words) in cases {
        let e = orbit_at_speed(&b, v, n).unwrap_err();
        assert!(e.contains(words), "{v} m/s, {n}: {e}");
    }
    // just above V0 and at the last point: answered
    assert!(orbit_at_speed(&b, v0 * 1.0001, 0).is_ok());
    assert!(orbit_at_speed(&b, vmax, 0).is_ok());
}

#[test]
fn refined_amplitudes_equal_the_maxima_of_a_dense_sampling() {
    // The amplitudes come from the integration grid, with only the extrema that can matter
    // refined (Newton on the rate). Check all four against the maxima of 40 000 samples of
    // the same orbit, each sample a full-order Radau value: a sampled maximum lies below the
    // true one by at most (π/40000)²/2 ≈ 3e-9 relative for a near-harmonic component, and
    // never above it (so it may only undershoot, by that bound plus the sample's own error).
    for (h3r, p3r) in [(1.0, 0.0), (5.0, 0.2), (0.5, 0.2)] {
        let (c, b) = setup(h3r, p3r);
        let pt = b.points.last().unwrap();
        let s = State::from_row_slice(&pt.initial_state);
        let n = c.branch.steps_per_period;
        let (_, a, _) = hopf_wheelset::orbit::sample_period(
            &c.wheelset,
            pt.gamma,
            &s,
            pt.period,
            n,
            false,
            &mut Stats::default(),
        )
        .unwrap();
        let dense = hopf_wheelset::orbit::orbit_samples(
            &c.wheelset,
            pt.gamma,
            &s,
            pt.period,
            40_000,
            n,
            &mut Stats::default(),
        )
        .unwrap();
        let mx = |f: fn(&hopf_wheelset::orbit::Sample) -> f64| {
            dense.iter().map(|q| f(q).abs()).fold(0.0, f64::max)
        };
        for (got, want, what) in [
            (a.lateral_amplitude, mx(|q| q.z), "z"),
            (a.lateral_velocity_amplitude, mx(|q| q.z_dot), "z_dot"),
            (a.yaw_amplitude, mx(|q| q.theta), "theta"),
            (a.yaw_rate_amplitude, mx(|q| q.theta_dot), "theta_dot"),
        ] {
            let d = (got - want) / want;
            assert!(
                (-1e-11..1e-8).contains(&d),
                "h3={h3r} p3={p3r} {what}: refined {got} vs dense {want} (rel {d:e})"
            );
        }
    }
}

#[test]
fn near_onset_shooting_from_weber_s_branch_agrees_with_the_continued_branch() {
    // Within 1e-4 of V0 the non-trivial multiplier is within 1e-7 of 1 and the fixed-speed
    // Newton step stalls at amplified round-off above 1e-9; shooting accepts the orbit once its
    // step stops shrinking. Two routes to the same orbit: fixed-speed shooting from Weber's
    // points, and the continued branch (from the Hopf point, fixed-ε sections). At a relative
    // distance r from V0 a relative miss δ in Γ moves the amplitude by δ/(2r); both routes
    // resolve Γ to about 1e-12, hence 3e-12/r (plus 1e-8 for the rest).
    use hopf_wheelset::continuation::continued_branch;
    for p3 in [0.0, 4000.0] {
        let mut c = Config::default();
        c.wheelset.p3 = p3;
        let h = analyse(&c.wheelset).unwrap();
        let wb = weber::sweep(&c.wheelset, &h, &c.branch, ()).unwrap();
        let cb = continued_branch(&c, &h, ()).unwrap();
        let side = if h.supercritical { 1.0 } else { -1.0 };
        for r in [1e-6, 1e-5, 1e-4] {
            let v = h.critical_speed * (1.0 + side * r);
            let a = orbit_at_speed(&wb, v, 0).unwrap_or_else(|e| panic!("p3 {p3} r {r}: {e}"));
            let b = &orbits_at_speed(&cb, v, 0).unwrap()[0];
            let tol = 3e-12 / r + 1e-8;
            assert!(
                rel(a.lateral_amplitude, b.lateral_amplitude) < tol,
                "p3 {p3} r {r}: {} vs {} (tolerance {tol:.1e})",
                a.lateral_amplitude,
                b.lateral_amplitude
            );
            assert!(rel(a.period, b.period) < 1e-10 && a.residual < 1e-12);
        }
    }
}
