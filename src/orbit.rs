//! Periodic orbits: dense sampling, amplitudes, and the orbit at a requested forward speed.

use crate::model::{State, WheelsetParams};
use crate::ode::{self, OdeError, Stats, System, Wheelset};
use serde::Serialize;

/// Largest absolute values of the four state components over one period.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Amplitudes {
    /// `max|z|` (nondimensional, `y/b`).
    pub lateral_amplitude: f64,
    /// `max|ż|` (s⁻¹).
    pub lateral_velocity_amplitude: f64,
    /// `max|θ|` (rad).
    pub yaw_amplitude: f64,
    /// `max|θ̇|` (rad/s).
    pub yaw_rate_amplitude: f64,
}

/// One sample of an orbit or a time series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time from the start (s).
    pub t: f64,
    /// Lateral displacement `z = y/b` (nondimensional).
    pub z: f64,
    /// `ż` (s⁻¹).
    pub z_dot: f64,
    /// Yaw angle θ (rad).
    pub theta: f64,
    /// Yaw rate θ̇ (rad/s).
    pub theta_dot: f64,
}

impl Sample {
    /// A sample from a state at time `t`.
    pub fn new(t: f64, x: &State) -> Self {
        Self {
            t,
            z: x[0],
            z_dot: x[1],
            theta: x[2],
            theta_dot: x[3],
        }
    }
}

/// The rate of change of component `k` at `x`, given `f = f(x)`: for positions it is a state
/// component, for rates the right-hand side.
#[inline]
fn rate(x: &State, f: &State, k: usize) -> f64 {
    match k {
        0 => x[1],
        2 => x[3],
        _ => f[k],
    }
}

/// The second derivative of component `k` at `x` (`f = f(x)`): `f_{k+1}` for positions,
/// `(J f)_k` for rates.
fn second_rate<S: System>(sys: &S, x: &State, f: &State, k: usize) -> f64 {
    match k {
        0 => f[1],
        2 => f[3],
        _ => (sys.jac(x) * f)[k],
    }
}

/// Extremum of component `k` in the step `[0, h]` from `x` where its rate changes sign from
/// `d0` to `d1`: Newton's method on the rate (second derivative exact), safeguarded by the
/// sign bracket, each iterate a single Radau step from `x` (full order 5, so the extreme value
/// is as accurate as the integrator). The value is flat at the extremum: a time error `δ`
/// changes it by `½|x''|δ²`, so iterating until `δ ≤ 1e-7 h` leaves it exact to round-off.
fn refine_extremum<S: System>(
    sys: &S,
    x: &State,
    h: f64,
    k: usize,
    d0: f64,
    d1: f64,
    stats: &mut Stats,
) -> Result<f64, OdeError> {
    let (mut a, mut b, mut fa) = (0.0, h, d0);
    let mut t = (a * d1 - b * d0) / (d1 - d0);
    if !(t.is_finite() && t > a && t < b) {
        t = 0.5 * (a + b);
    }
    let mut best = f64::NAN;
    for _ in 0..40 {
        let y = ode::step(sys, x, t, stats)?;
        let fy = sys.f(&y);
        stats.f_evals += 1;
        best = y[k];
        let ft = rate(&y, &fy, k);
        if ft == 0.0 {
            break;
        }
        if (ft > 0.0) == (fa > 0.0) {
            a = t;
            fa = ft;
        } else {
            b = t;
        }
        let slope = second_rate(sys, &y, &fy, k);
        let tn = t - ft / slope;
        let tn = if tn.is_finite() && tn > a && tn < b {
            tn
        } else {
            0.5 * (a + b)
        };
        if (tn - t).abs() <= 1e-7 * h || (b - a) <= 1e-12 * h {
            break;
        }
        t = tn;
    }
    Ok(best)
}

/// A step of the grid in which the rate of one component changes sign.
#[derive(Debug, Clone, Copy)]
struct SignChange {
    k: usize,
    x: State,
    h: f64,
    d0: f64,
    d1: f64,
    /// The larger of `|x_k|` at the two ends of the step.
    coarse: f64,
}

/// The amplitudes of a trajectory integrated in equal steps, observed step by step: the grid
/// maxima of `|x_k|`, and the steps where a rate changes sign. [`Extrema::amplitudes`] then
/// refines only the extrema that can matter (those whose grid value is at least half the grid
/// maximum: within one step an extremum exceeds its grid neighbours by `O(h²)`, far less).
#[derive(Debug, Clone, Default)]
pub(crate) struct Extrema {
    grid: [f64; 4],
    rate: [f64; 4],
    changes: Vec<SignChange>,
}

impl Extrema {
    /// Starts (or restarts, keeping the allocation) at the initial state `x0`.
    pub(crate) fn start<S: System>(&mut self, sys: &S, x0: &State) {
        let f = sys.f(x0);
        for k in 0..4 {
            self.grid[k] = x0[k].abs();
            self.rate[k] = rate(x0, &f, k);
        }
        self.changes.clear();
    }

    /// Observes the step of size `h` from `x` to `y`.
    pub(crate) fn step<S: System>(&mut self, sys: &S, x: &State, y: &State, h: f64) {
        let f = sys.f(y);
        for k in 0..4 {
            self.grid[k] = self.grid[k].max(y[k].abs());
            let (d0, d1) = (self.rate[k], rate(y, &f, k));
            if (d0 > 0.0 && d1 <= 0.0) || (d0 < 0.0 && d1 >= 0.0) {
                self.changes.push(SignChange {
                    k,
                    x: *x,
                    h,
                    d0,
                    d1,
                    coarse: x[k].abs().max(y[k].abs()),
                });
            }
            self.rate[k] = d1;
        }
    }

    /// The amplitudes: grid maxima raised to the refined extrema.
    pub(crate) fn amplitudes<S: System>(
        &self,
        sys: &S,
        stats: &mut Stats,
    ) -> Result<Amplitudes, OdeError> {
        let mut amax = self.grid;
        for c in &self.changes {
            if c.coarse >= 0.5 * self.grid[c.k] {
                let e = refine_extremum(sys, &c.x, c.h, c.k, c.d0, c.d1, stats)?;
                amax[c.k] = amax[c.k].max(e.abs());
            }
        }
        Ok(Amplitudes {
            lateral_amplitude: amax[0],
            lateral_velocity_amplitude: amax[1],
            yaw_amplitude: amax[2],
            yaw_rate_amplitude: amax[3],
        })
    }
}

/// Integrates one period `period` (s) from `s` in `n` steps, returning the end state, the
/// amplitudes (grid maxima refined to the exact extrema) and, if `keep`, the `n + 1` grid states.
pub fn sample_period(
    params: &WheelsetParams,
    gamma: f64,
    s: &State,
    period: f64,
    n: usize,
    keep: bool,
    stats: &mut Stats,
) -> Result<(State, Amplitudes, Vec<State>), OdeError> {
    let sys = Wheelset { params, gamma };
    let h = period / n as f64;
    let mut states = Vec::with_capacity(if keep { n + 1 } else { 0 });
    if keep {
        states.push(*s);
    }
    let mut ex = Extrema::default();
    ex.start(&sys, s);
    let mut x = *s;
    for i in 0..n {
        let y = ode::step(&sys, &x, h, stats).map_err(|e| e.at(i as f64 * h))?;
        ex.step(&sys, &x, &y, h);
        if keep {
            states.push(y);
        }
        x = y;
    }
    Ok((x, ex.amplitudes(&sys, stats)?, states))
}

/// Amplitudes and the four Floquet multipliers (trivial first) of the orbit from `s` with
/// period `period` (s) at `gamma` (s⁻¹), from one variational integration with the settings'
/// `steps_per_period`.
pub fn amplitudes_and_multipliers(
    params: &WheelsetParams,
    gamma: f64,
    s: &State,
    period: f64,
    settings: &crate::config::BranchSettings,
    stats: &mut Stats,
) -> Result<(Amplitudes, [num_complex::Complex64; 4]), OdeError> {
    let sys = Wheelset { params, gamma };
    let mut ex = Extrema::default();
    ex.start(&sys, s);
    let (_, d) = ode::integrate_sensitivity_observed(
        &sys,
        s,
        period,
        settings.steps_per_period,
        stats,
        |a, b, h| ex.step(&sys, a, b, h),
    )?;
    let phi: crate::model::Mat4 = d.fixed_view::<4, 4>(0, 0).into_owned();
    Ok((ex.amplitudes(&sys, stats)?, floquet_multipliers(&phi)))
}

/// `samples` equally spaced states over one period starting at `s` (the last sample is at
/// `T·(samples−1)/samples`), each computed with `substeps` Radau steps between samples.
pub fn orbit_samples(
    params: &WheelsetParams,
    gamma: f64,
    s: &State,
    period: f64,
    samples: usize,
    steps_per_period: usize,
    stats: &mut Stats,
) -> Result<Vec<Sample>, OdeError> {
    let sys = Wheelset { params, gamma };
    let dt = period / samples as f64;
    let sub = steps_per_period.div_ceil(samples).max(1);
    let mut out = Vec::with_capacity(samples);
    let mut x = *s;
    out.push(Sample::new(0.0, &x));
    for i in 1..samples {
        x = ode::integrate(&sys, &x, dt, sub, stats)?;
        out.push(Sample::new(i as f64 * dt, &x));
    }
    Ok(out)
}

/// A periodic orbit at a fixed reciprocal speed, solved by Newton shooting.
#[derive(Debug, Clone, Serialize)]
pub struct Orbit {
    /// Forward speed V (m/s).
    pub speed: f64,
    /// Reciprocal speed Γ = f k/(m V) (s⁻¹).
    pub gamma: f64,
    /// `Γ/Γ0 = V0/V` (dimensionless).
    pub gamma_ratio: f64,
    /// Weber's amplitude parameter of this orbit, `ε = pᵀs` (nondimensional; `s = εp + ε³w`,
    /// `pᵀw = 0`).
    pub epsilon: f64,
    /// Period T (s).
    pub period: f64,
    /// `max|z|` (nondimensional, `y/b`).
    pub lateral_amplitude: f64,
    /// `max|ż|` (s⁻¹).
    pub lateral_velocity_amplitude: f64,
    /// `max|θ|` (rad).
    pub yaw_amplitude: f64,
    /// `max|θ̇|` (rad/s).
    pub yaw_rate_amplitude: f64,
    /// The non-trivial Floquet multiplier with the largest modulus (dimensionless): a number
    /// if real, else `{"re", "im"}` in JSON (as on the branches).
    #[serde(serialize_with = "crate::hopf::serialize_multiplier")]
    pub floquet_multiplier: num_complex::Complex64,
    /// All four Floquet multipliers (eigenvalues of the monodromy matrix), trivial one first.
    #[serde(serialize_with = "crate::hopf::serialize_complex4")]
    pub multipliers: [num_complex::Complex64; 4],
    /// All non-trivial multipliers inside the unit circle: a wheelset settles on this orbit.
    pub stable: bool,
    /// Initial state `s` (z(0) = 0: the phase condition eᵀs = 0 of eq. 24).
    pub initial_state: [f64; 4],
    /// Newton iterations of the shooting.
    pub iterations: usize,
    /// Closure `‖x(T; s) − s‖/‖s‖` (dimensionless).
    pub residual: f64,
    /// Samples over one period (empty unless asked for).
    pub samples: Vec<Sample>,
}

/// Floquet multipliers of a monodromy matrix, the one closest to 1 (the trivial one) first,
/// the rest by decreasing modulus.
pub fn floquet_multipliers(monodromy: &crate::model::Mat4) -> [num_complex::Complex64; 4] {
    let ev = monodromy.complex_eigenvalues();
    let mut v: Vec<num_complex::Complex64> = ev.iter().copied().collect();
    let k = (0..4)
        .min_by(|&a, &b| {
            (v[a] - 1.0)
                .norm()
                .partial_cmp(&(v[b] - 1.0).norm())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or(0);
    let trivial = v.remove(k);
    v.sort_by(|a, b| {
        b.norm()
            .partial_cmp(&a.norm())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    [trivial, v[0], v[1], v[2]]
}

/// Newton shooting for the periodic orbit at reciprocal speed `gamma` (s⁻¹) from a guess
/// `(s, T)`: unknowns `s` (4) and `T`, equations `x(T; s) − s = 0` and the phase condition
/// `s1 = 0`; the Jacobian `[[Φ − I, f(x(T))], [e1ᵀ, 0]]` uses the exact monodromy `Φ` of the
/// discrete Radau flow, so convergence is quadratic.
pub fn shoot(
    params: &WheelsetParams,
    gamma: f64,
    s0: &State,
    period0: f64,
    steps_per_period: usize,
    stats: &mut Stats,
) -> Result<(State, f64, crate::model::Mat4, usize, f64), String> {
    let sys = Wheelset { params, gamma };
    let mut s = *s0;
    s[0] = 0.0;
    let mut t = period0;
    let mut prev_step = f64::INFINITY;
    for it in 1..=30 {
        let (x, phi) = ode::integrate_variational(&sys, &s, t, steps_per_period, stats)
            .map_err(|e| format!("shooting at Gamma = {gamma:.6} 1/s: {e}"))?;
        let r = x - s;
        let res = r.norm() / s.norm();
        let mut jm = nalgebra::SMatrix::<f64, 5, 5>::zeros();
        jm.fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&(phi - crate::model::Mat4::identity()));
        jm.fixed_view_mut::<4, 1>(0, 4).copy_from(&sys.f(&x));
        jm[(4, 0)] = 1.0;
        let mut rhs = nalgebra::SVector::<f64, 5>::zeros();
        rhs.fixed_rows_mut::<4>(0).copy_from(&(-r));
        rhs[4] = -s[0];
        let d = jm
            .lu()
            .solve(&rhs)
            .ok_or_else(|| format!("singular shooting Jacobian at Gamma = {gamma:.6} 1/s"))?;
        let ds = d.fixed_rows::<4>(0).norm();
        s += d.fixed_rows::<4>(0);
        t += d[4];
        if !(t > 0.0 && s.iter().all(|v| v.is_finite())) || s.norm() < 1e-14 {
            return Err(format!(
                "shooting at Gamma = {gamma:.6} 1/s left the domain (T = {t:e} s, |s| = {:e})",
                s.norm()
            ));
        }
        // Converged when the closure is at round-off and the Newton step is negligible. The
        // non-trivial multiplier is close to 1 near onset (|1 − μ| ≈ 4e-4 at V/V0 = 1.1), which
        // amplifies round-off in the step by 1/|1 − μ|, hence the looser test on the step.
        let step_rel = (ds / s.norm()).max(d[4].abs() / t);
        // Very near onset (|1 − μ| ≲ 1e-7) the step's round-off, amplified by 1/|1 − μ|, stays
        // above 1e-9: once the closure is met, the non-trivial multiplier is that close to 1
        // and the step no longer shrinks (ratio above 0.9: noise, not Newton's linear
        // convergence at a fold, whose ratio is 1/2), the orbit is as well determined as the
        // fixed-speed problem allows.
        let stalled = res <= 1e-12
            && it >= 3
            && step_rel <= 1e-6
            && step_rel > 0.9 * prev_step
            && (floquet_multipliers(&phi)[1] - 1.0).norm() <= 1e-5;
        prev_step = step_rel;
        if res <= 1e-12 && (step_rel <= 1e-9 || stalled) {
            let (x, phi) = ode::integrate_variational(&sys, &s, t, steps_per_period, stats)
                .map_err(|e| format!("shooting at Gamma = {gamma:.6} 1/s: {e}"))?;
            return Ok((s, t, phi, it, (x - s).norm() / s.norm()));
        }
    }
    Err(format!(
        "Newton shooting did not converge in 30 iterations at Gamma = {gamma:.6} 1/s"
    ))
}

/// The periodic orbit at forward speed `speed` (m/s), solved exactly at `Γ = f k/(m V)` by
/// Newton shooting from the neighbouring points of `branch` (never by interpolating the table),
/// with amplitudes, Floquet multipliers and `samples` samples over one period.
///
/// Refused with the reason: a speed that is not a positive finite number; a sample count
/// outside `[2, MAX_SAMPLES]` (0 is allowed: no samples); a speed where the computed branch
/// has no orbit (below V0 on a supercritical branch: "the equilibrium is stable"; beyond the
/// last converged point).
pub fn orbit_at_speed(
    config: &crate::config::Config,
    branch: &crate::weber::Branch,
    speed: f64,
    samples: usize,
) -> Result<Orbit, String> {
    let p = &config.wheelset;
    let h = &branch.hopf;
    check_request(h, speed, samples)?;
    let v0 = h.critical_speed;
    let gamma = p.gamma_from_speed(speed);
    let mu = gamma - h.gamma0;
    let pts = &branch.points;
    let last = pts.last().ok_or_else(|| {
        "the branch has no converged points: no orbit is known at any speed".to_string()
    })?;
    // bracket Γ between consecutive points, the Hopf point being the point ε = 0
    // (an end point counts as inside to the round-off of V ↔ Γ)
    let near = |a: f64| (a - gamma).abs() <= 1e-12 * gamma;
    let inside = |a: f64, b: f64| (a - gamma) * (b - gamma) <= 0.0 || near(a) || near(b);
    let (s_guess, t_guess) = if inside(h.gamma0, pts[0].gamma) {
        let eps = (mu / h.eta0).max(0.0).sqrt();
        let s0 = State::from_row_slice(&pts[0].initial_state);
        let w = eps / pts[0].epsilon;
        (s0 * w, h.period0 + (pts[0].period - h.period0) * w * w)
    } else if let Some(i) = pts.windows(2).position(|w| inside(w[0].gamma, w[1].gamma)) {
        let (a, b) = (&pts[i], &pts[i + 1]);
        let w = (gamma - a.gamma) / (b.gamma - a.gamma);
        let sa = State::from_row_slice(&a.initial_state);
        let sb = State::from_row_slice(&b.initial_state);
        (sa + (sb - sa) * w, a.period + (b.period - a.period) * w)
    } else {
        let mut msg = format!(
            "no orbit known at {speed} m/s: the computed branch covers {v0:.6} to {:.6} m/s",
            last.speed,
            speed = crate::model::Readable(speed)
        );
        if let Some(stop) = &branch.stopped {
            msg += &format!(" ({stop})");
        }
        return Err(msg);
    };
    solve_orbit(config, h, gamma, speed, &s_guess, t_guess, samples)
}

/// Checks an orbit request: a positive finite speed, a sample count of 0 or in
/// `[2, MAX_SAMPLES]`, and a speed on the side of V0 where the Hopf point has orbits.
pub fn check_request(h: &crate::hopf::HopfPoint, speed: f64, samples: usize) -> Result<(), String> {
    use crate::config::limits::MAX_SAMPLES;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(format!(
            "requested speed {speed} m/s: must be a positive finite number",
            speed = crate::model::Readable(speed)
        ));
    }
    if samples == 1 || samples > MAX_SAMPLES {
        return Err(format!(
            "requested {samples} samples: allowed are 0 (none) or 2 to {MAX_SAMPLES}"
        ));
    }
    let v0 = h.critical_speed;
    if h.supercritical && speed <= v0 {
        return Err(format!(
            "no orbit at {speed} m/s: below the critical speed V0 = {v0:.6} m/s the equilibrium is stable (supercritical Hopf point)", speed = crate::model::Readable(speed)));
    }
    Ok(())
}

/// Newton shooting at `gamma` from a guess, then amplitudes, multipliers and samples.
pub fn solve_orbit(
    config: &crate::config::Config,
    h: &crate::hopf::HopfPoint,
    gamma: f64,
    speed: f64,
    s_guess: &State,
    t_guess: f64,
    samples: usize,
) -> Result<Orbit, String> {
    let mut stats = Stats::default();
    let n = config.branch.steps_per_period;
    let (s, period, phi, iterations, residual) =
        shoot(&config.wheelset, gamma, s_guess, t_guess, n, &mut stats)?;
    orbit_from(
        config,
        h,
        (gamma, speed),
        (&s, period, &phi),
        iterations,
        residual,
        samples,
        &mut stats,
    )
}

/// The orbit through `s` with period `period` (s) at `gamma` (1/s), already solved by the caller
/// (to its closure, which is measured here), with amplitudes, multipliers and samples: one
/// variational integration over the period, no Newton step.
pub fn orbit_at_state(
    config: &crate::config::Config,
    h: &crate::hopf::HopfPoint,
    gamma: f64,
    speed: f64,
    s: &State,
    period: f64,
    samples: usize,
) -> Result<Orbit, String> {
    let mut stats = Stats::default();
    let sys = Wheelset {
        params: &config.wheelset,
        gamma,
    };
    let (x, phi) =
        ode::integrate_variational(&sys, s, period, config.branch.steps_per_period, &mut stats)
            .map_err(|e| format!("orbit at Gamma = {gamma:.6} 1/s: {e}"))?;
    let residual = (x - s).norm() / s.norm();
    orbit_from(
        config,
        h,
        (gamma, speed),
        (s, period, &phi),
        0,
        residual,
        samples,
        &mut stats,
    )
}

/// Amplitudes, multipliers and samples of the orbit `(s, period, monodromy)` at
/// `(gamma, speed)`.
#[allow(clippy::too_many_arguments)]
fn orbit_from(
    config: &crate::config::Config,
    h: &crate::hopf::HopfPoint,
    (gamma, speed): (f64, f64),
    (s, period, phi): (&State, f64, &crate::model::Mat4),
    iterations: usize,
    residual: f64,
    samples: usize,
    stats: &mut Stats,
) -> Result<Orbit, String> {
    let p = &config.wheelset;
    let n = config.branch.steps_per_period;
    let (_, amps, _) =
        sample_period(p, gamma, s, period, n, false, stats).map_err(|e| e.to_string())?;
    let multipliers = floquet_multipliers(phi);
    let stable = multipliers[1..].iter().all(|m| m.norm() < 1.0);
    let samples = if samples == 0 {
        Vec::new()
    } else {
        orbit_samples(p, gamma, s, period, samples, n, stats).map_err(|e| e.to_string())?
    };
    Ok(Orbit {
        speed,
        gamma,
        gamma_ratio: gamma / h.gamma0,
        epsilon: h.p.dot(s),
        period,
        lateral_amplitude: amps.lateral_amplitude,
        lateral_velocity_amplitude: amps.lateral_velocity_amplitude,
        yaw_amplitude: amps.yaw_amplitude,
        yaw_rate_amplitude: amps.yaw_rate_amplitude,
        floquet_multiplier: multipliers[1],
        multipliers,
        stable,
        initial_state: [s[0], s[1], s[2], s[3]],
        iterations,
        residual,
        samples,
    })
}
