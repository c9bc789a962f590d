//! The continued branch (Newton shooting + pseudo-arclength) on the paper's six cases: agreement
//! with Weber, closure, Floquet multipliers, direct simulation, and the near-invariants of the
//! conical wheel.

use hopf_wheelset::branch::at_speed::orbits_at_speed;
use hopf_wheelset::config::Config;
use hopf_wheelset::continuation::continued_branch;
use hopf_wheelset::continuation::{ContinuationBranch, EndReason};
use hopf_wheelset::hopf::analyse;
use hopf_wheelset::model::{State, WheelsetParams};
use hopf_wheelset::ode::{self, Stats, Wheelset};
use hopf_wheelset::simulate::simulate_from;
use hopf_wheelset::weber;

const CASES: [(f64, f64); 6] = WheelsetParams::PAPER_CASES;

/// The branch of a paper case at the *tight* discretisation (the continuation at the same
/// 400 steps per period as Weber's sweep): these tests check the mathematics of the continuous
/// problem, which the fast default (100 steps) meets only to its stated accuracy (see
/// `the_fast_default_branch_agrees_with_a_tight_run_to_its_stated_accuracy`).
fn setup(h3r: f64, p3r: f64) -> (Config, ContinuationBranch) {
    let mut c = Config {
        wheelset: WheelsetParams::paper_case(h3r, p3r),
        ..Config::default()
    };
    c.branch.continuation_steps_per_period = c.branch.steps_per_period;
    let h = analyse(&c.wheelset).unwrap();
    let b = continued_branch(&c, &h, ()).unwrap();
    (c, b)
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn continuation_and_weber_agree_where_both_converge() {
    for (h3r, p3r) in [(1.0, 0.0), (5.0, 0.2), (0.5, 0.0)] {
        let (c, b) = setup(h3r, p3r);
        let h = &b.hopf;
        let w = weber::sweep(&c.wheelset, h, &c.branch, ()).unwrap();
        let vmax = w.points.last().unwrap().speed;
        let mats = weber::weber_matrices(&c.wheelset, h).unwrap();
        let mut checked = 0;
        for pt in b.points.iter().filter(|p| p.speed <= vmax) {
            // Weber at the same amplitude parameter ε = pᵀs is the same orbit (same phase
            // condition z(0) = 0); both converge to 1e-11, so Γ and T agree to ≤ 1e-8 (the
            // issue's bound); measured ≈ 1e-13.
            let mut st = Stats::default();
            let wp =
                weber::solve_epsilon(&c.wheelset, h, &mats, pt.epsilon, &c.branch, &mut st, &())
                    .unwrap();
            assert!(
                rel(wp.gamma, pt.gamma) < 1e-8,
                "Gamma at eps {}",
                pt.epsilon
            );
            assert!(rel(wp.period, pt.period) < 1e-8, "T at eps {}", pt.epsilon);
            assert!(rel(wp.lateral_amplitude, pt.lateral_amplitude) < 1e-8);
            assert!(rel(wp.yaw_amplitude, pt.yaw_amplitude) < 1e-8);
            checked += 1;
        }
        assert!(
            checked >= 5,
            "case {h3r}/{p3r}: only {checked} common points"
        );
    }
}

#[test]
fn every_point_closes_and_its_trivial_multiplier_is_one() {
    for (h3r, p3r) in CASES {
        let (c, b) = setup(h3r, p3r);
        let v0 = b.hopf.critical_speed;
        let last = b.points.last().unwrap();
        match b.end {
            // the last orbit is solved at exactly V = max_speed_ratio·V0 (to round-off)
            EndReason::MaxSpeedRatio => assert!(
                (last.speed / v0 - c.branch.max_speed_ratio).abs() < 1e-12,
                "ends at V/V0 = {}",
                last.speed / v0
            ),
            EndReason::MaxLateralAmplitude => {
                assert!(last.lateral_amplitude >= c.branch.max_lateral_amplitude)
            }
            ref e => panic!("case {h3r}/{p3r} ended early: {e:?}"),
        }
        for pt in &b.points {
            let s = State::from_row_slice(&pt.initial_state);
            let sys = Wheelset {
                params: &c.wheelset,
                gamma: pt.gamma,
            };
            // 4× finer steps: independent of the discretisation the point was solved with
            let mut st = Stats::default();
            let fine = ode::integrate(&sys, &s, pt.period, 4 * c.branch.steps_per_period, &mut st)
                .unwrap();
            assert!(
                (fine - s).norm() < 1e-9 * s.norm(),
                "closure at V = {}",
                pt.speed
            );
            // the trivial multiplier (the orbit's own direction) is 1
            assert!(
                (pt.multipliers[0] - 1.0).norm() < 1e-8,
                "trivial multiplier {} at V = {}",
                pt.multipliers[0],
                pt.speed
            );
            assert!(pt.converged && pt.residual < 1e-12);
        }
        // the paper's six cases are stable all along (no special points)
        assert!(b.points.iter().all(|p| p.stable), "case {h3r}/{p3r}");
        assert!(b.special_points.is_empty());
    }
}

#[test]
fn near_onset_the_amplitude_follows_l1() {
    let (_c, b) = setup(1.0, 0.0);
    for pt in b.points.iter().take(3) {
        let pred = b.hopf.predicted_lateral_amplitude(pt.speed).unwrap();
        // leading order: relative error O(ε²) ≈ O(μ/η0); at ε ≤ 0.035 below 1e-3
        assert!(
            rel(pt.lateral_amplitude, pred) < 1e-3,
            "{} vs {}",
            pt.lateral_amplitude,
            pred
        );
    }
}

/// Period (mean spacing of upward zero crossings of z over the last `k` periods) and
/// `max|z|` over the last period of a time series.
fn settled(samples: &[hopf_wheelset::orbit::Sample], k: usize) -> (f64, f64) {
    let mut ups = Vec::new();
    for w in samples.windows(2) {
        if w[0].z < 0.0 && w[1].z >= 0.0 {
            let f = w[0].z / (w[0].z - w[1].z);
            ups.push(w[0].t + f * (w[1].t - w[0].t));
        }
    }
    let n = ups.len();
    let period = (ups[n - 1] - ups[n - 1 - k]) / k as f64;
    let t_last = ups[n - 2];
    let amp = samples
        .iter()
        .filter(|s| s.t >= t_last)
        .map(|s| s.z.abs())
        .fold(0.0, f64::max);
    (period, amp)
}

#[test]
fn long_simulation_settles_on_the_stable_orbit() {
    let (c, b) = setup(1.0, 0.0);
    let v0 = b.hopf.critical_speed;
    for ratio in [2.0, 2.8] {
        let v = ratio * v0;
        let o = &orbits_at_speed(&b, v, 0).unwrap()[0];
        assert!(o.stable);
        // start at 70 % of the orbit and run until |μ|^N < 1e-7
        let m = o.floquet_multiplier.norm();
        let periods = ((1e-7f64).ln() / m.ln()).ceil();
        let duration = periods * o.period;
        let x0 = State::from_row_slice(&o.initial_state) * 0.7;
        // 2000 samples per period: linear interpolation of crossings good to 1e-8 of T,
        // the sampled maximum to (π/2000)²/2 ≈ 1.2e-6 of the amplitude
        let n = (periods as usize) * 2000;
        let ts = simulate_from(&c, &x0, v, duration, n + 1, ()).unwrap();
        let (t, a) = settled(&ts.samples, 10);
        assert!(rel(t, o.period) < 1e-4, "T {t} vs {}", o.period);
        assert!(
            rel(a, o.lateral_amplitude) < 1e-4,
            "amp {a} vs {}",
            o.lateral_amplitude
        );
    }
}

#[test]
fn conical_wheel_branches_keep_the_hunting_wavelength_and_the_describing_function_law() {
    // For p3 = 0 the creep forces make the motion nearly kinematic (ẏ ≈ Vθ, θ̇ ≈ p(z)/(ΓΣ))
    // and p(z) is linear, so ω ∝ V: the hunting wavelength V·T is nearly constant along the
    // branch. The amplitude is set by the rail stiffness: equivalent linearisation
    // h1 → h1 + ¾ h3 ẑ² moves the Hopf point to V when (V/V0)² = β_eff²/β², i.e.
    // ẑ² h3 / ((V/V0)² − 1) = (4/3)(h1 Σ − ρ p1)/Σ.
    for h3r in [0.5, 1.0, 5.0] {
        let (c, b) = setup(h3r, 0.0);
        let w = &c.wheelset;
        let v0 = b.hopf.critical_speed;
        let vt: Vec<f64> = b.points.iter().map(|p| p.speed * p.period).collect();
        let (lo, hi) = vt
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, u), &x| (l.min(x), u.max(x)));
        let spread_vt = (hi - lo) / lo;
        let law = 4.0 / 3.0 * (w.h1 * w.sigma - w.rho * w.p1) / w.sigma;
        let inv: Vec<f64> = b
            .points
            .iter()
            .map(|p| p.lateral_amplitude.powi(2) * w.h3 / ((p.speed / v0).powi(2) - 1.0))
            .collect();
        let worst = inv.iter().map(|x| rel(*x, law)).fold(0.0, f64::max);
        // Measured along the whole branch (V/V0 up to 3, max|z| up to 1.8): V·T = 16.0222 m
        // with a spread of 3.0e-6, the amplitude law within 1.2e-5. Both are corrections of
        // relative order h1/A and β²/Γ² to the kinematic limit (≈ 2.5e-4 and below); the bounds
        // leave a factor 3–4 over the measured values.
        assert!(spread_vt < 1e-5, "V·T spread {spread_vt} ({lo}..{hi} m)");
        assert!(worst < 5e-5, "amplitude law deviation {worst} from {law}");
    }
}

#[test]
fn orbits_at_speed_answers_on_the_branch_and_refuses_off_it() {
    let (c, b) = setup(1.0, 0.0);
    let v0 = b.hopf.critical_speed;
    // beyond Weber's reach (V/V0 ≈ 1.2), up to 3 V0
    let o = &orbits_at_speed(&b, 2.5 * v0, 16).unwrap();
    assert_eq!(o.len(), 1);
    assert!(o[0].stable && o[0].samples.len() == 16 && o[0].residual < 1e-12);
    for (v, words) in [
        (0.9 * v0, "equilibrium is stable"),
        (3.5 * v0, "continued branch covers"),
        (f64::NAN, "positive finite"),
    ] {
        let e = orbits_at_speed(&b, v, 0).unwrap_err().to_string();
        assert!(e.contains(words), "{v}: {e}");
    }
    // a subcritical wheelset (p3 beyond the bound (76)): unstable orbits below V0
    let mut sub = c;
    sub.wheelset.p3 = 4000.0;
    let h = analyse(&sub.wheelset).unwrap();
    assert!(!h.supercritical);
    let bs = continued_branch(&sub, &h, ()).unwrap();
    let o = &orbits_at_speed(&bs, 0.9 * v0, 0).unwrap()[0];
    assert!(!o.stable && o.floquet_multiplier.re > 1.0);
}

#[test]
fn a_disturbance_decays_below_v0_and_grows_above_it() {
    // The growth rate of the linear mode is α'μ ≈ ∓3e-5 1/s at 0.9 and 1.1 V0 (α' = −3.6e-8),
    // so the envelope changes over hours: over 5000 s by e^{∓0.15..0.19}.
    let c = Config::default();
    let h = analyse(&c.wheelset).unwrap();
    let envelope = |ts: &hopf_wheelset::simulate::TimeSeries, from: f64, to: f64| {
        ts.samples
            .iter()
            .filter(|s| s.t >= from && s.t <= to)
            .map(|s| s.z.abs())
            .fold(0.0, f64::max)
    };
    for (ratio, grows) in [(0.9, false), (1.1, true)] {
        let v = ratio * h.critical_speed;
        let ts =
            simulate_from(&c, &State::new(0.05, 0.0, 0.0, 0.0), v, 5000.0, 50_001, ()).unwrap();
        let (start, end) = (envelope(&ts, 0.0, 20.0), envelope(&ts, 4980.0, 5000.0));
        let mu = h.mu_at_speed(v);
        let predicted = (h.alpha_prime * mu * 4980.0).exp();
        assert_eq!(end > start, grows, "{ratio} V0: {start} -> {end}");
        // the linear rate predicts the envelope ratio to a few percent at this amplitude
        assert!(
            ((end / start) / predicted - 1.0).abs() < 0.05,
            "{ratio} V0: ratio {} vs e^(α'μt) = {predicted}",
            end / start
        );
    }
}

#[test]
fn the_fast_default_branch_agrees_with_a_tight_run_to_its_stated_accuracy() {
    // The default continues with 100 Radau steps per period; its stated accuracy is AUTO-07p's,
    // 1e-5 relative in amplitudes and period. Each default point is checked against the same
    // orbit solved with 800 steps (Newton shooting from the point itself):
    // - at V ≥ 1.05 V0, at the same speed: amplitudes and period within 1e-5 (measured 4.6e-6
    //   and 2.1e-6, both largest for p3 = 0.2 p1; the period of p3 = 0 to 3e-12);
    // - nearer onset the amplitude at a fixed speed is ill-conditioned (max|z|² ∝ V − V0): the
    //   discrete flow's damping error O(h⁶) moves its Hopf point, and with α' ≈ −3.6e-8 that is
    //   5e-7 of Γ0. So there the comparison is at the same ε, with Newton-Weber at 800 steps:
    //   Γ within 1e-6 (measured 5.05e-7 in every case), amplitudes within 1e-5 (measured 4.8e-7).
    // Also: every default point closes, re-integrated with 1600 steps, to 1e-5 (measured
    // ≤ 1.1e-8), the trivial multiplier is 1 to 1e-6, and the stability verdict is the tight one.
    for (h3r, p3r) in CASES {
        let c = Config {
            wheelset: WheelsetParams::paper_case(h3r, p3r),
            ..Config::default()
        };
        assert_eq!(c.branch.continuation_steps_per_period, 100);
        let h = analyse(&c.wheelset).unwrap();
        let b = continued_branch(&c, &h, ()).unwrap();
        let mut tight = c;
        tight.branch.steps_per_period = 800;
        // Newton on (44): the chord iteration from M alone does not reach ε ≈ 0.4 cold
        tight.branch.weber_acceleration = hopf_wheelset::config::WeberAcceleration::Newton;
        let mats = weber::weber_matrices(&c.wheelset, &h).unwrap();
        let (mut worst_far, mut worst_near, mut worst_gamma, mut worst_close) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut worst_t = 0.0f64;
        for pt in &b.points {
            let s = State::from_row_slice(&pt.initial_state);
            let sys = Wheelset {
                params: &c.wheelset,
                gamma: pt.gamma,
            };
            let fine = ode::integrate(&sys, &s, pt.period, 1600, &mut Stats::default()).unwrap();
            worst_close = worst_close.max((fine - s).norm() / s.norm());
            assert!((pt.multipliers[0] - 1.0).norm() < 1e-6);
            if pt.speed >= 1.05 * h.critical_speed {
                let o = hopf_wheelset::periodic::solve_orbit(
                    &tight, &h, pt.gamma, pt.speed, &s, pt.period, 0,
                )
                .unwrap();
                worst_far = worst_far
                    .max(rel(pt.lateral_amplitude, o.lateral_amplitude))
                    .max(rel(pt.yaw_amplitude, o.yaw_amplitude));
                worst_t = worst_t.max(rel(pt.period, o.period));
                assert_eq!(pt.stable, o.stable);
            } else {
                let w = weber::solve_epsilon(
                    &c.wheelset,
                    &h,
                    &mats,
                    pt.epsilon,
                    &tight.branch,
                    &mut Stats::default(),
                    &(),
                )
                .unwrap();
                worst_gamma = worst_gamma.max(rel(pt.gamma, w.gamma));
                worst_near = worst_near
                    .max(rel(pt.lateral_amplitude, w.lateral_amplitude))
                    .max(rel(pt.yaw_amplitude, w.yaw_amplitude));
            }
        }
        eprintln!(
            "case {h3r}/{p3r}: {} points; amplitude error {worst_far:.2e} (V >= 1.05 V0), \
             {worst_near:.2e} at fixed eps (Gamma {worst_gamma:.2e}); period {worst_t:.2e}; \
             closure {worst_close:.2e}",
            b.points.len()
        );
        assert!(
            worst_far < 1e-5,
            "case {h3r}/{p3r}: amplitude {worst_far:e}"
        );
        assert!(worst_t < 1e-5, "case {h3r}/{p3r}: period {worst_t:e}");
        assert!(
            worst_near < 1e-5,
            "case {h3r}/{p3r}: amplitude near onset {worst_near:e}"
        );
        assert!(
            worst_gamma < 1e-6,
            "case {h3r}/{p3r}: Gamma near onset {worst_gamma:e}"
        );
        assert!(
            worst_close < 1e-5,
            "case {h3r}/{p3r}: closure {worst_close:e}"
        );
    }
}

#[test]
fn every_speed_of_a_subcritical_branch_has_its_orbit_and_it_is_weber_s() {
    // Near onset the orbit at a fixed speed is ill-conditioned (non-trivial multiplier within
    // 1e-5 of 1); on this unstable branch plain Newton shooting from the interpolated
    // neighbours fell to the trivial solution at 3.168–3.133 and 3.098–3.083 m/s (found
    // sweeping the speeds). The answer must be found at every speed the branch covers.
    let mut c = Config::default();
    c.wheelset.p3 = 4000.0; // beyond the bound (76): subcritical
    let h = analyse(&c.wheelset).unwrap();
    assert!(!h.supercritical);
    let b = continued_branch(&c, &h, ()).unwrap();
    let (lo, hi) = (b.points.last().unwrap().speed, b.points[0].speed);
    assert!(
        lo < 0.7 * h.critical_speed,
        "the branch runs to lower speeds"
    );
    for k in 1..200 {
        let v = hi + (lo - hi) * k as f64 / 200.0;
        let o = orbits_at_speed(&b, v, 0).unwrap_or_else(|e| panic!("{v} m/s: {e}"));
        assert_eq!(o.len(), 1, "{v} m/s: one orbit (the branch has no fold)");
        let o = &o[0];
        assert!(rel(o.gamma, c.wheelset.gamma_from_speed(v)) < 1e-14);
        assert!(o.residual < 1e-12 && !o.stable, "{v} m/s");
        // on the branch: its amplitude between those of the neighbouring points, which are
        // computed at 100 steps per period (so within their 1e-5 accuracy)
        let w = b
            .points
            .windows(2)
            .find(|w| (w[0].speed - v) * (w[1].speed - v) <= 0.0);
        let w = w.unwrap();
        let (a1, a2) = (w[0].lateral_amplitude, w[1].lateral_amplitude);
        assert!(
            o.lateral_amplitude >= a1.min(a2) * (1.0 - 1e-5)
                && o.lateral_amplitude <= a1.max(a2) * (1.0 + 1e-5),
            "{v} m/s: max|z| {} outside [{a1}, {a2}]",
            o.lateral_amplitude
        );
    }
    // exactly at a branch point both neighbouring segments are tried: one orbit, that point's
    for pt in &b.points[1..b.points.len() - 1] {
        let o = orbits_at_speed(&b, pt.speed, 0).unwrap_or_else(|e| panic!("{}: {e}", pt.speed));
        assert_eq!(o.len(), 1, "at the branch point {} m/s", pt.speed);
        // the branch points come from 100 steps per period, whose Hopf point lies 5.05e-7·Γ0
        // from the 400-step one (measured, benches/README.md): at a relative distance r from
        // Γ0 the amplitude at a fixed speed differs by that over 2r (this law matches to 2 %
        // near onset), plus the 100-step error, which on this branch grows to 5.2e-5 at
        // max|z| = 5, T = 1.8 s (measured; the stated 1e-5 is for the paper's cases)
        let r = (pt.gamma_ratio - 1.0).abs();
        let tol = 5.05e-7 / (2.0 * r) * 1.2 + 1e-4;
        let e = rel(o[0].lateral_amplitude, pt.lateral_amplitude);
        assert!(e < tol, "at {} m/s: {e:.1e} > {tol:.1e}", pt.speed);
    }
    // a second method for the same orbits: Weber's points (converged up to ε ≈ 0.12 here), to
    // the conditioning tol·Γ0/|μ| of the fixed-speed problem (as for the supercritical cases)
    let wb = weber::sweep(&c.wheelset, &h, &c.branch, ()).unwrap();
    assert!(wb.points.len() >= 2);
    for pt in &wb.points {
        let o = &orbits_at_speed(&b, pt.speed, 0).unwrap()[0];
        let tol = 1e-9f64.max(c.branch.weber_tolerance * h.gamma0 / pt.mu.abs());
        // T − T0 ∝ amplitude² at a fixed speed: the period inherits twice the amplitude's
        // relative uncertainty, times its own relative change |T − T0|/T0
        let tol_t = 1e-12f64.max(2.0 * tol * rel(pt.period, h.period0));
        assert!(
            rel(o.period, pt.period) < tol_t,
            "T {} vs Weber {} (tolerance {tol_t:.1e})",
            o.period,
            pt.period
        );
        assert!(
            rel(o.lateral_amplitude, pt.lateral_amplitude) < tol,
            "{} vs Weber {}",
            o.lateral_amplitude,
            pt.lateral_amplitude
        );
    }
}

#[test]
fn orbits_between_v0_and_the_first_branch_point_follow_l1() {
    // The continued branch starts at V/V0 ≈ 1 + 8e-5; closer to V0 the orbit is solved from
    // the Hopf point itself (sections of fixed amplitude ε). Its amplitude must tend to the
    // first Lyapunov coefficient's max|z| = k·sqrt(μ/η0). Tolerance: the truncation of that
    // law, O(ε²) (10 ε²), plus the shift of the discrete flow's Hopf point, δ ≈ 5e-10·Γ0 at 400
    // steps per period (5e-7 at 100 steps, O(h⁵)), which moves the amplitude by δ/(2|μ|)
    // relative (4e-10/r allows for it).
    for p3 in [0.0, 4000.0] {
        let mut c = Config::default();
        c.wheelset.p3 = p3;
        let h = analyse(&c.wheelset).unwrap();
        let b = continued_branch(&c, &h, ()).unwrap();
        let side = if h.supercritical { 1.0 } else { -1.0 };
        let first = (b.points[0].speed / h.critical_speed - 1.0).abs();
        for r in [3e-8, 1e-7, 1e-6, 1e-5] {
            assert!(
                r < first,
                "{r} is before the first branch point ({first:e})"
            );
            let v = h.critical_speed * (1.0 + side * r);
            let o = orbits_at_speed(&b, v, 0).unwrap_or_else(|e| panic!("p3 {p3} r {r}: {e}"));
            let o = &o[0];
            let mu = o.gamma - h.gamma0;
            let est = h.lateral_amplitude_per_epsilon * (mu / h.eta0).sqrt();
            let tol = 4e-10 / r + 10.0 * o.epsilon * o.epsilon;
            assert!(
                rel(o.lateral_amplitude, est) < tol,
                "p3 {p3} r {r}: max|z| {} vs l1 {est} (tolerance {tol:.1e})",
                o.lateral_amplitude
            );
            assert!(o.residual < 1e-12 && o.stable == h.supercritical);
        }
        // within 1e-8 of V0 the answer is a refusal with the l1 estimate, not a wrong orbit
        let v = h.critical_speed * (1.0 + side * 3e-9);
        let e = orbits_at_speed(&b, v, 0).unwrap_err().to_string();
        assert!(
            e.contains("too small to resolve") && e.contains("estimate"),
            "{e}"
        );
    }
}
