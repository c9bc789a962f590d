//! What the paper did not do: the whole branch of periodic orbits, past where Weber's
//! iteration stops converging, with the stability of every orbit.
//!
//! # Method
//! Newton shooting with pseudo-arclength continuation in `Γ`. Shooting rather than orthogonal
//! collocation because the stiff fast pair (`≈ −9.3·10³ s⁻¹`) is handled by the L-stable Radau
//! IIA integrator already used everywhere, the unknowns stay six (`s`, `T`, `Γ`), and the
//! monodromy matrix — the Floquet multipliers — falls out of the Newton Jacobian exactly (the
//! derivative of the discrete Radau flow, [`crate::ode::integrate_sensitivity`]). Collocation
//! would need a mesh fine enough for the fast boundary layer-free but strongly damped modes and
//! a separate eigen-problem for the multipliers.
//!
//! Unknowns, scaled: `u = (s, T/T0, Γ/Γ0)`. Equations: `x(T; s, Γ) − s = 0`, the phase
//! condition `s1 = z(0) = 0` (Weber's `eᵀs = 0`), and the arclength condition
//! `t·(u − u_pred) = 0` with the unit tangent `t` (null vector of the 5×6 Jacobian).
//! Predictor: the cubic Hermite curve through the last two points and their tangents (error
//! `O(Δs⁴)`). Step size: chosen so that the corrector lands `1e-4·|u|` from the prediction
//! (then two Newton corrections reach the `1e-12` residual), at most twice or half the last
//! one, at most `10·continuation_step·|u|`; halved on failure. Each point's amplitudes come from
//! the very integration that certified it. Folds (a sign change of `dΓ/ds` along the tangent)
//! do not stop it; they are reported as special points, as are multiplier crossings of the
//! unit circle (+1, −1, complex pair). The continuation integrates with
//! `continuation_steps_per_period` (default 100: amplitudes and periods to 1e-5, the accuracy
//! of AUTO-07p's default; tested against 800 steps).
//!
//! # Reference
//! E. Doedel, H. B. Keller, J. P. Kernévez, "Numerical analysis and control of bifurcation
//! problems (II)", Int. J. Bifurcation and Chaos 1 (1991) — pseudo-arclength and shooting.

use crate::config::BranchSettings;
use crate::hopf::HopfPoint;
use crate::model::{Mat4, State, WheelsetParams};
use crate::ode::{self, Stats, Wheelset};
use crate::orbit::{self, floquet_multipliers};
use crate::weber::BranchPoint;
use nalgebra::{SMatrix, SVector};
use num_complex::Complex64 as C64;
use serde::Serialize;

type V6 = SVector<f64, 6>;

/// One orbit on the continued branch.
#[derive(Debug, Clone, Serialize)]
pub struct ContinuationPoint {
    /// Weber's amplitude parameter of this orbit, `ε = pᵀs` (nondimensional).
    pub epsilon: f64,
    /// `μ = Γ − Γ0` (s⁻¹).
    pub mu: f64,
    /// Reciprocal speed Γ (s⁻¹).
    pub gamma: f64,
    /// `Γ/Γ0 = V0/V` (dimensionless).
    pub gamma_ratio: f64,
    /// Forward speed V (m/s).
    pub speed: f64,
    /// Period T (s).
    pub period: f64,
    /// `max|z|` (nondimensional).
    pub lateral_amplitude: f64,
    /// `max|ż|` (s⁻¹).
    pub lateral_velocity_amplitude: f64,
    /// `max|θ|` (rad).
    pub yaw_amplitude: f64,
    /// `max|θ̇|` (rad/s).
    pub yaw_rate_amplitude: f64,
    /// Newton iterations of the corrector.
    pub iterations: usize,
    /// Always true for a reported point.
    pub converged: bool,
    /// Closure `‖x(T; s) − s‖/‖s‖` (dimensionless).
    pub residual: f64,
    /// The non-trivial Floquet multiplier of largest modulus: a number if real, else
    /// `{"re", "im"}` in JSON.
    #[serde(serialize_with = "crate::hopf::serialize_multiplier")]
    pub floquet_multiplier: C64,
    /// All four multipliers, the trivial one (≈ 1) first.
    #[serde(serialize_with = "crate::hopf::serialize_complex4")]
    pub multipliers: [C64; 4],
    /// All non-trivial multipliers inside the unit circle.
    pub stable: bool,
    /// Initial state `s` (`z(0) = 0`).
    pub initial_state: [f64; 4],
    /// Arclength step that led to this point (scaled units).
    pub step: f64,
    /// `dΓ/ds` component of the unit tangent (scaled): its sign change marks a fold.
    pub tangent_gamma: f64,
}

/// Kind of a special point of the periodic branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SpecialKind {
    /// Limit point in Γ (speed): the branch turns back; a multiplier passes +1.
    Fold,
    /// A real multiplier crosses +1 without a fold (branch point).
    BranchPoint,
    /// A real multiplier crosses −1: period doubling.
    PeriodDoubling,
    /// A complex pair crosses the unit circle: torus (Neimark–Sacker) bifurcation.
    NeimarkSacker,
}

/// A bifurcation of the periodic branch, located between two consecutive points.
#[derive(Debug, Clone, Serialize)]
pub struct SpecialPoint {
    /// What happens there.
    pub kind: SpecialKind,
    /// Index of the point after the crossing in `points`.
    pub index: usize,
    /// Estimated forward speed (m/s), linear interpolation between the two points.
    pub speed: f64,
    /// Estimated lateral amplitude `max|z|` there.
    pub lateral_amplitude: f64,
    /// Stability after the crossing.
    pub stable_after: bool,
}

/// Why the continuation ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Reached `max_speed_ratio` (or its reciprocal, on a branch going to lower speeds).
    MaxSpeedRatio,
    /// Reached `max_lateral_amplitude`.
    MaxLateralAmplitude,
    /// Reached `continuation_max_points`.
    MaxPoints,
    /// The step size fell below its minimum: the corrector kept failing.
    StepTooSmall(String),
    /// The caller cancelled the continuation (for instance: a newer parameter set).
    Cancelled,
}

impl std::fmt::Display for EndReason {
    /// The JSON name (`max_speed_ratio`, …), with the reason for `step_too_small`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::MaxSpeedRatio => f.write_str("max_speed_ratio"),
            Self::MaxLateralAmplitude => f.write_str("max_lateral_amplitude"),
            Self::MaxPoints => f.write_str("max_points"),
            Self::StepTooSmall(why) => write!(f, "step_too_small ({why})"),
            Self::Cancelled => f.write_str("cancelled"),
        }
    }
}

/// The continued branch.
#[derive(Debug, Clone, Serialize)]
pub struct ContinuationBranch {
    /// The Hopf point.
    pub hopf: HopfPoint,
    /// The orbits, in order along the branch.
    pub points: Vec<ContinuationPoint>,
    /// Folds and multiplier crossings.
    pub special_points: Vec<SpecialPoint>,
    /// Why it stopped.
    pub end: EndReason,
    /// Predictor–corrector steps tried (accepted and rejected).
    pub steps_tried: usize,
    /// Newton iterations in all.
    pub newton_iterations: usize,
    /// Integrator work.
    #[serde(skip)]
    pub stats: Stats,
}

struct Eval {
    g: SVector<f64, 5>,
    j: SMatrix<f64, 5, 6>,
    phi: Mat4,
}

/// `G(u)` and its Jacobian in the scaled unknowns `u = (s, T/T0, Γ/Γ0)`.
fn evaluate(
    p: &WheelsetParams,
    h: &HopfPoint,
    u: &V6,
    n: usize,
    extrema: &mut orbit::Extrema,
    stats: &mut Stats,
) -> Result<Eval, String> {
    let s = State::new(u[0], u[1], u[2], u[3]);
    let (t, gamma) = (u[4] * h.period0, u[5] * h.gamma0);
    if !(t > 0.0 && gamma > 0.0 && s.iter().all(|v| v.is_finite())) {
        return Err(format!(
            "left the domain: T = {t:e} s, Gamma = {gamma:e} 1/s"
        ));
    }
    let sys = Wheelset { params: p, gamma };
    extrema.start(&sys, &s);
    let (x, d) = ode::integrate_sensitivity_observed(&sys, &s, t, n, stats, |a, b, dt| {
        extrema.step(&sys, a, b, dt)
    })
    .map_err(|e| e.to_string())?;
    let phi: Mat4 = d.fixed_view::<4, 4>(0, 0).into_owned();
    let mut g = SVector::<f64, 5>::zeros();
    g.fixed_rows_mut::<4>(0).copy_from(&(x - s));
    g[4] = s[0];
    let mut j = SMatrix::<f64, 5, 6>::zeros();
    j.fixed_view_mut::<4, 4>(0, 0)
        .copy_from(&(phi - Mat4::identity()));
    j.fixed_view_mut::<4, 1>(0, 4)
        .copy_from(&(ode::System::f(&sys, &x) * h.period0));
    j.fixed_view_mut::<4, 1>(0, 5)
        .copy_from(&(d.column(4) * h.gamma0));
    j[(4, 0)] = 1.0;
    Ok(Eval { g, j, phi })
}

/// Unit tangent: `[J; t_prevᵀ] t = [0; 1]`, normalised, oriented along `t_prev`.
fn tangent(j: &SMatrix<f64, 5, 6>, t_prev: &V6) -> Option<V6> {
    let mut a = SMatrix::<f64, 6, 6>::zeros();
    a.fixed_view_mut::<5, 6>(0, 0).copy_from(j);
    a.set_row(5, &t_prev.transpose());
    let mut b = V6::zeros();
    b[5] = 1.0;
    let t = a.lu().solve(&b)?;
    let t = t / t.norm();
    Some(if t.dot(t_prev) < 0.0 { -t } else { t })
}

fn to_u(h: &HopfPoint, s: &[f64; 4], period: f64, gamma: f64) -> V6 {
    V6::from_column_slice(&[s[0], s[1], s[2], s[3], period / h.period0, gamma / h.gamma0])
}

/// Relative distance `|u_corrected − u_predicted| / |u|` the step control aims at. With
/// Newton's quadratic convergence a predictor this close needs two corrections to reach the
/// `1e-12` residual (plus the evaluation that certifies it); measured over the six paper cases
/// 1e-4 gave the fewest evaluations per unit of branch.
const PREDICTOR_TARGET: f64 = 1e-4;

/// The predictor at arclength `step` beyond `u`: the cubic Hermite curve through the previous
/// point and `u` with their unit tangents (error `O(step⁴)`), or the tangent line from `u`
/// when there is no previous point.
fn predict(u: &V6, t: &V6, prev: Option<&(V6, V6)>, step: f64) -> V6 {
    let Some((up, tp)) = prev else {
        return u + t * step;
    };
    let d = (u - up).norm();
    // far beyond the last interval the cubic's extrapolation is worse than the line
    if !(d > 0.0 && step <= 3.0 * d) {
        return u + t * step;
    }
    // parameter s = 0 at the previous point, 1 at u, 1 + step/d at the prediction
    let x = 1.0 + step / d;
    let (x2, x3) = (x * x, x * x * x);
    let h00 = 2.0 * x3 - 3.0 * x2 + 1.0;
    let h10 = x3 - 2.0 * x2 + x;
    let h01 = -2.0 * x3 + 3.0 * x2;
    let h11 = x3 - x2;
    up * h00 + tp * (h10 * d) + u * h01 + t * (h11 * d)
}

/// The sixth equation of the corrector, beside closure and phase: `c·u = value`.
struct Constraint {
    c: V6,
    value: f64,
}

/// Newton's method on `G(u) = 0` with `constraint` from `v`: converged when the relative
/// closure is ≤ 1e-12 and the update ≤ 1e-9·|u| (at most 10 evaluations, the last one the
/// certificate of the point). Returns the point, the evaluations used and the last evaluation.
fn correct(
    p: &WheelsetParams,
    h: &HopfPoint,
    mut v: V6,
    constraint: &Constraint,
    n: usize,
    extrema: &mut orbit::Extrema,
    stats: &mut Stats,
) -> Option<(V6, usize, Eval, f64)> {
    for it in 1..=10 {
        let ev = evaluate(p, h, &v, n, extrema, stats).ok()?;
        let res = ev.g.norm() / v.fixed_rows::<4>(0).norm();
        let mut a = SMatrix::<f64, 6, 6>::zeros();
        a.fixed_view_mut::<5, 6>(0, 0).copy_from(&ev.j);
        a.set_row(5, &constraint.c.transpose());
        let mut rhs = V6::zeros();
        rhs.fixed_rows_mut::<5>(0).copy_from(&(-ev.g));
        rhs[5] = constraint.value - constraint.c.dot(&v);
        let du = a.lu().solve(&rhs)?;
        if !du.iter().all(|x| x.is_finite()) {
            return None;
        }
        if res <= 1e-12 && du.norm() <= 1e-9 * v.norm() {
            return Some((v, it, ev, res));
        }
        v += du;
    }
    None
}

/// The orbit at the converged `v` with its certifying evaluation `ev` (whose integration
/// `extrema` observed).
#[allow(clippy::too_many_arguments)]
fn make_point(
    p: &WheelsetParams,
    h: &HopfPoint,
    v: &V6,
    ev: &Eval,
    iterations: usize,
    residual: f64,
    step: f64,
    tangent_gamma: f64,
    extrema: &orbit::Extrema,
    stats: &mut Stats,
) -> Result<ContinuationPoint, String> {
    let s = State::new(v[0], v[1], v[2], v[3]);
    let (period, gamma) = (v[4] * h.period0, v[5] * h.gamma0);
    let amps = extrema
        .amplitudes(&Wheelset { params: p, gamma }, stats)
        .map_err(|e| e.to_string())?;
    let multipliers = floquet_multipliers(&ev.phi);
    let stable = multipliers[1..].iter().all(|m| m.norm() < 1.0);
    Ok(ContinuationPoint {
        epsilon: h.p.dot(&s),
        mu: gamma - h.gamma0,
        gamma,
        gamma_ratio: v[5],
        speed: p.speed_from_gamma(gamma),
        period,
        lateral_amplitude: amps.lateral_amplitude,
        lateral_velocity_amplitude: amps.lateral_velocity_amplitude,
        yaw_amplitude: amps.yaw_amplitude,
        yaw_rate_amplitude: amps.yaw_rate_amplitude,
        iterations,
        converged: true,
        residual,
        floquet_multiplier: multipliers[1],
        multipliers,
        stable,
        initial_state: [s[0], s[1], s[2], s[3]],
        step,
        tangent_gamma,
    })
}

/// Continues the branch from two converged Weber points (the first two of `start`), or from
/// the Hopf point's leading-order orbit when Weber gave fewer than two. A branch that passes
/// `max_speed_ratio` ends with an orbit solved exactly at `V = max_speed_ratio·V0`.
pub fn continue_branch(
    p: &WheelsetParams,
    h: &HopfPoint,
    start: &[BranchPoint],
    settings: &BranchSettings,
    observe: impl FnMut(&ContinuationPoint),
) -> Result<ContinuationBranch, String> {
    continue_branch_until(p, h, start, settings, observe, &|| false)
}

/// [`continue_branch`], asking `cancelled()` before every predictor–corrector step: once it
/// says so the branch ends with the points so far and [`EndReason::Cancelled`].
pub fn continue_branch_until(
    p: &WheelsetParams,
    h: &HopfPoint,
    start: &[BranchPoint],
    settings: &BranchSettings,
    mut observe: impl FnMut(&ContinuationPoint),
    cancelled: &dyn Fn() -> bool,
) -> Result<ContinuationBranch, String> {
    let n = settings.continuation_steps_per_period;
    let mut stats = Stats::default();
    let (u0, u1) = if start.len() >= 2 {
        (
            to_u(h, &start[0].initial_state, start[0].period, start[0].gamma),
            to_u(h, &start[1].initial_state, start[1].period, start[1].gamma),
        )
    } else {
        let guess = |eps: f64| {
            let s = h.p * eps;
            to_u(
                h,
                &[s[0], s[1], s[2], s[3]],
                h.period0,
                h.gamma0 + h.eta0 * eps * eps,
            )
        };
        (guess(0.02), guess(0.04))
    };
    let mut t_prev = (u1 - u0) / (u1 - u0).norm();
    let mut u = u0;
    // the previous accepted point and its tangent, for the Hermite predictor
    let mut prev: Option<(V6, V6)> = None;
    let mut points: Vec<ContinuationPoint> = Vec::new();
    let mut special = Vec::new();
    let mut extrema = orbit::Extrema::default();
    let mut step = settings.continuation_step.min((u1 - u0).norm().max(1e-3));
    let min_step = 1e-7;
    let mut steps_tried = 0;
    let mut newton_total = 0;
    let mut first = true;
    let end;
    loop {
        if cancelled() {
            end = EndReason::Cancelled;
            break;
        }
        if points.len() >= settings.continuation_max_points {
            end = EndReason::MaxPoints;
            break;
        }
        // steps are bounded relative to the size of u (the lateral velocity in s grows to
        // tens along the branch while T/T0 and Γ/Γ0 stay near 1)
        step = step.min(settings.continuation_step * 10.0 * u.norm().max(1.0));
        let (u_pred, constraint) = if first {
            // fixed amplitude ε = pᵀs (Weber's own parameter): well conditioned even where
            // fixed Γ is not (near onset |1 − μ| is ≈ 1e-7)
            let mut c = V6::zeros();
            c.fixed_rows_mut::<4>(0).copy_from(&h.p);
            let value = c.dot(&u0);
            (u, Constraint { c, value })
        } else {
            let up = predict(&u, &t_prev, prev.as_ref(), step);
            let value = t_prev.dot(&up);
            (up, Constraint { c: t_prev, value })
        };
        steps_tried += 1;
        let corrected = correct(p, h, u_pred, &constraint, n, &mut extrema, &mut stats);
        let Some((mut v, mut iters, mut ev, mut res)) = corrected else {
            if first {
                return Err("the starting orbit did not converge under Newton shooting".into());
            }
            step *= 0.5;
            if step < min_step {
                end = EndReason::StepTooSmall(format!(
                    "the corrector failed with steps down to {min_step:e} at V = {:.6} m/s",
                    p.speed_from_gamma(u[5] * h.gamma0)
                ));
                break;
            }
            continue;
        };
        newton_total += iters;
        let Some(mut t_new) = tangent(&ev.j, &t_prev) else {
            end = EndReason::StepTooSmall("singular tangent system".into());
            break;
        };
        let mut landed = false;
        let ratio_end = 1.0 / settings.max_speed_ratio;
        if !first && (v[5] - ratio_end) * (u[5] - ratio_end) < 0.0 {
            // passed V/V0 = max_speed_ratio: land on it at fixed Γ/Γ0 (well conditioned this
            // far from onset), from the chord between the last two points
            let w = (ratio_end - u[5]) / (v[5] - u[5]);
            let mut c = V6::zeros();
            c[5] = 1.0;
            let fixed = Constraint {
                c,
                value: ratio_end,
            };
            let guess = u + (v - u) * w;
            if let Some((vl, il, el, rl)) =
                correct(p, h, guess, &fixed, n, &mut extrema, &mut stats)
            {
                if let Some(tl) = tangent(&el.j, &t_prev) {
                    newton_total += il;
                    (v, iters, ev, res, t_new) = (vl, il, el, rl, tl);
                    landed = true;
                }
            }
            if !landed {
                // keep the overshooting point, whose integration extrema must observe again
                correct(p, h, v, &constraint, n, &mut extrema, &mut stats);
            }
        }
        let pt = make_point(
            p,
            h,
            &v,
            &ev,
            iters,
            res,
            if first { 0.0 } else { step },
            t_new[5],
            &extrema,
            &mut stats,
        )?;
        if let Some(last) = points.last() {
            if let Some(sp) = classify(last, &pt, points.len()) {
                special.push(sp);
            }
        }
        observe(&pt);
        let (ratio, amp) = (1.0 / pt.gamma_ratio, pt.lateral_amplitude);
        points.push(pt);
        if first {
            // the tangent keeps the orientation of the secant from Weber's first to second
            // point: towards larger amplitude, whichever way the speed goes
            first = false;
        } else {
            // the predictor error is O(step^q): q = 4 for the Hermite curve, 2 for the line
            let q = if prev.is_some() { 4.0 } else { 2.0 };
            let dist = (v - u_pred).norm() / v.norm();
            let mut factor = if dist > 0.0 {
                (PREDICTOR_TARGET / dist).powf(1.0 / q)
            } else {
                2.0
            };
            factor = factor.clamp(0.5, 2.0);
            if iters >= 6 {
                factor = factor.min(0.7);
            }
            step *= factor;
        }
        // (the first point was corrected from u at fixed ε: no previous point yet)
        prev = if points.len() > 1 {
            Some((u, t_prev))
        } else {
            None
        };
        u = v;
        t_prev = t_new;
        if landed || ratio >= settings.max_speed_ratio || ratio <= 1.0 / settings.max_speed_ratio {
            end = EndReason::MaxSpeedRatio;
            break;
        }
        if amp >= settings.max_lateral_amplitude {
            end = EndReason::MaxLateralAmplitude;
            break;
        }
    }
    Ok(ContinuationBranch {
        hopf: h.clone(),
        points,
        special_points: special,
        end,
        steps_tried,
        newton_iterations: newton_total,
        stats,
    })
}

/// A fold or multiplier crossing between consecutive points `a` and `b` (`b` at `index`).
fn classify(a: &ContinuationPoint, b: &ContinuationPoint, index: usize) -> Option<SpecialPoint> {
    let (kind, w) = if a.tangent_gamma.signum() != b.tangent_gamma.signum() {
        (
            SpecialKind::Fold,
            a.tangent_gamma / (a.tangent_gamma - b.tangent_gamma),
        )
    } else if a.stable != b.stable {
        let (ma, mb) = (a.floquet_multiplier.norm(), b.floquet_multiplier.norm());
        // the multiplier on the unstable side says how it crossed
        let m = if b.stable {
            a.floquet_multiplier
        } else {
            b.floquet_multiplier
        };
        let kind = if m.im.abs() > 1e-9 * m.norm() {
            SpecialKind::NeimarkSacker
        } else if m.re < 0.0 {
            SpecialKind::PeriodDoubling
        } else {
            SpecialKind::BranchPoint
        };
        (kind, (ma - 1.0) / (ma - mb))
    } else {
        return None;
    };
    let w = if w.is_finite() {
        w.clamp(0.0, 1.0)
    } else {
        0.5
    };
    Some(SpecialPoint {
        kind,
        index,
        speed: a.speed + (b.speed - a.speed) * w,
        lateral_amplitude: a.lateral_amplitude + (b.lateral_amplitude - a.lateral_amplitude) * w,
        stable_after: b.stable,
    })
}

/// The continued branch from Weber's first two converged points (a short sweep near onset).
pub fn continued_branch(
    cfg: &crate::config::Config,
    h: &HopfPoint,
) -> Result<ContinuationBranch, String> {
    continued_branch_observed(cfg, h, |_| {})
}

/// [`continued_branch`], calling `observe` on each point as it is computed.
pub fn continued_branch_observed(
    cfg: &crate::config::Config,
    h: &HopfPoint,
    observe: impl FnMut(&ContinuationPoint),
) -> Result<ContinuationBranch, String> {
    continued_branch_until(cfg, h, observe, &|| false)
}

/// [`continued_branch_observed`], asking `cancelled()` between steps (of the short start-up
/// sweep too); a cancelled branch ends with [`EndReason::Cancelled`].
pub fn continued_branch_until(
    cfg: &crate::config::Config,
    h: &HopfPoint,
    observe: impl FnMut(&ContinuationPoint),
    cancelled: &dyn Fn() -> bool,
) -> Result<ContinuationBranch, String> {
    let mut near = cfg.branch;
    near.epsilon_max = 0.02;
    near.epsilon_points = 2;
    near.steps_per_period = cfg.branch.continuation_steps_per_period;
    let start = crate::weber::sweep_until(&cfg.wheelset, h, &near, |_| {}, cancelled)?;
    continue_branch_until(
        &cfg.wheelset,
        h,
        &start.points,
        &cfg.branch,
        observe,
        cancelled,
    )
}

/// Where `u` lies along the chord from `ua` to `ub`: `(θ, distance from the chord)`, both in
/// units of the chord's length.
fn along_chord(u: &V6, ua: &V6, ub: &V6) -> (f64, f64) {
    let d = ub - ua;
    let len2 = d.norm_squared();
    let theta = (u - ua).dot(&d) / len2;
    let off = (u - ua - d * theta).norm() / len2.sqrt();
    (theta, off)
}

/// The orbit at `Γ = gamma` between the neighbouring branch points `a` and `b`, or between the
/// Hopf point itself (`a = None`, the orbit of zero amplitude at Γ0) and the first point `b`.
///
/// First Newton shooting at fixed Γ from the interpolation of the two ends (near the Hopf point
/// with `s ∝ √(Γ − Γ0)`): one solve, enough almost everywhere. Near onset that problem is
/// ill-conditioned (the non-trivial multiplier is within 1e-5 of 1): Newton can wander off, on
/// unstable (subcritical) branches even to the trivial solution, or stall at its round-off;
/// so its answer is kept only if it lies on the segment. Otherwise the branch itself is
/// followed between the ends, on sections of it that keep the continuation's corrector well
/// conditioned: hyperplanes normal to the chord `a`–`b`, or from the Hopf point sections of
/// fixed amplitude `ε = pᵀs` (as in Weber's algorithm), with the section found by the Illinois
/// method so that `Γ = gamma` to 1e-14; that orbit is the answer (its closure measured again at
/// the requested Γ).
#[allow(clippy::too_many_arguments)]
fn orbit_between(
    config: &crate::config::Config,
    h: &HopfPoint,
    a: Option<&ContinuationPoint>,
    b: &ContinuationPoint,
    gamma: f64,
    speed: f64,
    samples: usize,
) -> Result<orbit::Orbit, String> {
    let p = &config.wheelset;
    let target = gamma / h.gamma0;
    let hopf_u = V6::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 1.0, 1.0]);
    let ua = a.map_or(hopf_u, |a| to_u(h, &a.initial_state, a.period, a.gamma));
    let ub = to_u(h, &b.initial_state, b.period, b.gamma);
    let chord = ub - ua;
    if chord.norm() == 0.0 || chord.norm().is_nan() {
        return Err(format!(
            "no orbit found at {} m/s: the branch points at {:.6} and {:.6} m/s coincide",
            crate::model::Readable(speed),
            a.map_or(h.critical_speed, |a| a.speed),
            b.speed
        ));
    }
    // the family of sections, x ∈ [0, 1] from a to b, and a starting point on each
    let (c, eps_b) = match a {
        Some(_) => (chord / chord.norm(), 0.0),
        None => {
            let mut c = V6::zeros();
            c.fixed_rows_mut::<4>(0).copy_from(&h.p);
            (c, c.dot(&ub))
        }
    };
    let value = |x: f64| match a {
        Some(_) => c.dot(&(ua + chord * x)),
        None => eps_b * x.max(0.0).sqrt(),
    };
    let start = |x: f64, lo: &(f64, V6), hi: &(f64, V6)| match a {
        Some(_) => lo.1 + (hi.1 - lo.1) * ((x - lo.0) / (hi.0 - lo.0)),
        // Γ − Γ0 and T − T0 grow like ε², the state like ε
        None => {
            let mut u = ub * x.max(0.0).sqrt();
            u[4] = 1.0 + (ub[4] - 1.0) * x;
            u[5] = 1.0 + (ub[5] - 1.0) * x;
            u
        }
    };
    let (ends_lo, ends_hi) = ((0.0, ua), (1.0, ub));
    let x0 = match a {
        Some(a) => (gamma - a.gamma) / (b.gamma - a.gamma),
        None => (target - 1.0) / (ub[5] - 1.0),
    }
    .clamp(0.0, 1.0);
    // equal Γ at both ends (a turning point between them): start halfway
    let x0 = if x0.is_finite() { x0 } else { 0.5 };
    let guess = start(x0, &ends_lo, &ends_hi);
    let state = |u: &V6| State::new(u[0], u[1], u[2], u[3]);
    let first = orbit::solve_orbit(
        config,
        h,
        gamma,
        speed,
        &state(&guess),
        guess[4] * h.period0,
        samples,
    );
    if let Ok(o) = &first {
        let (theta, off) = along_chord(&to_u(h, &o.initial_state, o.period, o.gamma), &ua, &ub);
        if (-0.25..=1.25).contains(&theta) && off <= 0.25 {
            return first;
        }
    }
    let n = config.branch.steps_per_period;
    let mut extrema = orbit::Extrema::default();
    let mut stats = Stats::default();
    // a section's orbit, with the corrector's last update applied (the corrector returns the
    // point its certifying evaluation was made at, one update short of its best accuracy)
    let mut section = |x: f64, from: &V6| {
        let constraint = Constraint { c, value: value(x) };
        let (v, _, ev, _) = correct(p, h, *from, &constraint, n, &mut extrema, &mut stats)?;
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<5, 6>(0, 0).copy_from(&ev.j);
        m.set_row(5, &c.transpose());
        let mut rhs = V6::zeros();
        rhs.fixed_rows_mut::<5>(0).copy_from(&(-ev.g));
        rhs[5] = constraint.value - c.dot(&v);
        Some(v + m.lu().solve(&rhs)?)
    };
    let from_speed = a.map_or(h.critical_speed, |a| a.speed);
    let failed = |why: &str| {
        let first = first
            .as_ref()
            .err()
            .cloned()
            .unwrap_or_else(|| "an orbit off the branch".into());
        format!(
            "no orbit found at {speed} m/s between the branch points at {from_speed:.6} and \
             {:.6} m/s: fixed-speed shooting gave {first}; following the branch {why}",
            b.speed,
            speed = crate::model::Readable(speed)
        )
    };
    // the orbit at a section's solution, re-measured at the requested Γ: it must close as a
    // shooting answer must (1e-9), else it is no answer
    let finish = |u: &V6| -> Result<orbit::Orbit, String> {
        let o = orbit::orbit_at_state(
            config,
            h,
            gamma,
            speed,
            &state(u),
            u[4] * h.period0,
            samples,
        )?;
        if o.residual.is_nan() || o.residual > 1e-9 {
            return Err(failed(&format!(
                "ended on a state that does not close (closure {:.1e})",
                o.residual
            )));
        }
        Ok(o)
    };
    // the Hopf point needs no solve (and has none but the trivial one)
    let mut lo = match a {
        Some(_) => (
            0.0,
            section(0.0, &ua).ok_or_else(|| failed("failed at its start"))?,
        ),
        None => (0.0, hopf_u),
    };
    let mut hi = (
        1.0f64,
        section(1.0, &ub).ok_or_else(|| failed("failed at its end"))?,
    );
    let (mut flo, mut fhi) = (lo.1[5] - target, hi.1[5] - target);
    // an end already at the speed (to the tolerance below) is the answer, on whichever side of
    // it the re-corrected end landed
    let at_end = [(flo, lo.1), (fhi, hi.1)]
        .into_iter()
        .find(|(f, u)| f.abs() <= 1e-12 * target && u.fixed_rows::<4>(0).norm() > 0.0);
    if let Some((_, u)) = at_end {
        return finish(&u);
    }
    if flo * fhi > 0.0 {
        return Err(failed("did not bracket the speed"));
    }
    // Illinois: regula falsi that halves the weight of the end it keeps
    let (mut best, mut fbest) = if flo.abs() <= fhi.abs() {
        (lo.1, flo.abs())
    } else {
        (hi.1, fhi.abs())
    };
    for _ in 0..60 {
        // Γ to 1e-14, or as close as the sections resolve (near onset α' ≈ −3.6e-8 makes Γ
        // weakly determined by the orbit)
        if fbest <= 1e-14 * target || (hi.0 - lo.0).abs() <= 1e-15 {
            break;
        }
        let x = (lo.0 * fhi - hi.0 * flo) / (fhi - flo);
        let u =
            section(x, &start(x, &lo, &hi)).ok_or_else(|| failed("failed inside the segment"))?;
        let f = u[5] - target;
        if f.abs() < fbest {
            (best, fbest) = (u, f.abs());
        }
        if f * fhi < 0.0 {
            (lo, flo) = (hi, fhi);
        } else {
            flo *= 0.5;
        }
        (hi, fhi) = ((x, u), f);
    }
    // a miss of 1e-12 in Γ moves the closure at the requested Γ by about 1e-15 (the flow
    // depends on Γ only through α'), which `orbit_at_state` measures and reports
    if fbest > 1e-12 * target || best.fixed_rows::<4>(0).norm() == 0.0 {
        return Err(failed("did not reach the speed"));
    }
    finish(&best)
}

/// All periodic orbits of the continued branch at forward speed `speed` (m/s), each solved
/// exactly at `Γ = f k/(m V)` by Newton shooting from the bracketing pair of branch points (past
/// a fold there are several; where shooting alone wanders off near onset, the branch is followed
/// between the pair first, see `orbit_between`), with multipliers, stability and `samples`
/// samples per period.
pub fn orbits_at_speed(
    config: &crate::config::Config,
    branch: &ContinuationBranch,
    speed: f64,
    samples: usize,
) -> Result<Vec<orbit::Orbit>, String> {
    let p = &config.wheelset;
    let h = &branch.hopf;
    orbit::check_request(h, speed, samples)?;
    let gamma = p.gamma_from_speed(speed);
    let near = |a: f64| (a - gamma).abs() <= 1e-12 * gamma;
    let pts = &branch.points;
    let mut out: Vec<orbit::Orbit> = Vec::new();
    // why a segment that brackets the speed gave no orbit: reported only if none did (past a
    // fold another segment may have the orbit; at a branch point both neighbours are tried)
    let mut failures: Vec<String> = Vec::new();
    // the segments of the branch, the first one from the Hopf point (ε = 0) to its first point
    let segments = pts
        .first()
        .map(|b| (None, b))
        .into_iter()
        .chain(pts.windows(2).map(|w| (Some(&w[0]), &w[1])));
    for (a, b) in segments {
        let ga = a.map_or(h.gamma0, |a| a.gamma);
        if !((ga - gamma) * (b.gamma - gamma) <= 0.0 || near(ga) || near(b.gamma)) {
            continue;
        }
        // within 1e-8 of V0 (measured: shooting resolves the orbit at V/V0 − 1 = 1e-8, ε ≈ 1e-4,
        // not at 3e-9) the orbit is below what the discrete problem resolves: say so, with
        // the first Lyapunov coefficient's estimate
        let mu = gamma - h.gamma0;
        if a.is_none() && mu.abs() < 1e-8 * h.gamma0 {
            let est = h.lateral_amplitude_per_epsilon * (mu / h.eta0).max(0.0).sqrt();
            failures.push(format!(
                "no orbit computed at {speed} m/s: within 1e-8 of the critical speed V0 = {:.9} m/s \
                 the orbit is too small to resolve (first Lyapunov coefficient estimate: max|z| = {est:.3e})",
                h.critical_speed, speed = crate::model::Readable(speed)));
            continue;
        }
        let o = match orbit_between(config, h, a, b, gamma, speed, samples) {
            Ok(o) => o,
            Err(e) => {
                failures.push(e);
                continue;
            }
        };
        if !out.iter().any(|q| {
            (q.lateral_amplitude - o.lateral_amplitude).abs() <= 1e-8 * o.lateral_amplitude
        }) {
            out.push(o);
        }
    }
    if out.is_empty() && !failures.is_empty() {
        return Err(failures.join("; "));
    }
    if out.is_empty() {
        // from V0 (the Hopf point starts the branch) to its farthest point
        let v0 = h.critical_speed;
        let (lo, hi) = pts
            .iter()
            .fold((v0, v0), |(l, u), q| (l.min(q.speed), u.max(q.speed)));
        return Err(format!(
            "no orbit known at {speed} m/s: the continued branch covers {lo:.6} to {hi:.6} m/s (ended: {})",
            branch.end, speed = crate::model::Readable(speed)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(speed: f64, tangent_gamma: f64, m: C64) -> ContinuationPoint {
        let stable = m.norm() < 1.0;
        ContinuationPoint {
            epsilon: 0.1,
            mu: 0.0,
            gamma: 1.0,
            gamma_ratio: 1.0,
            speed,
            period: 1.0,
            lateral_amplitude: speed,
            lateral_velocity_amplitude: 0.0,
            yaw_amplitude: 0.0,
            yaw_rate_amplitude: 0.0,
            iterations: 1,
            converged: true,
            residual: 0.0,
            floquet_multiplier: m,
            multipliers: [
                C64::new(1.0, 0.0),
                m,
                C64::new(0.0, 0.0),
                C64::new(0.0, 0.0),
            ],
            stable,
            initial_state: [0.0; 4],
            step: 0.1,
            tangent_gamma,
        }
    }

    #[test]
    fn special_points_are_classified_and_located() {
        let r = |x: f64| C64::new(x, 0.0);
        // fold: dΓ/ds changes sign; located where it vanishes (a quarter of the way)
        let sp = classify(&pt(1.0, -0.1, r(0.99)), &pt(2.0, 0.3, r(1.01)), 5).unwrap();
        assert_eq!(sp.kind, SpecialKind::Fold);
        assert!((sp.speed - 1.25).abs() < 1e-12 && sp.index == 5 && !sp.stable_after);
        // a real multiplier through +1 without a fold
        let sp = classify(&pt(1.0, -0.1, r(0.99)), &pt(2.0, -0.1, r(1.03)), 1).unwrap();
        assert_eq!(sp.kind, SpecialKind::BranchPoint);
        assert!((sp.speed - 1.25).abs() < 1e-12);
        // through −1: period doubling
        let sp = classify(&pt(1.0, -0.1, r(-0.98)), &pt(2.0, -0.1, r(-1.02)), 1).unwrap();
        assert_eq!(sp.kind, SpecialKind::PeriodDoubling);
        // a complex pair: Neimark–Sacker, and back to stable
        let sp = classify(
            &pt(1.0, -0.1, C64::new(0.3, 1.02)),
            &pt(2.0, -0.1, C64::new(0.3, 0.9)),
            1,
        )
        .unwrap();
        assert_eq!(sp.kind, SpecialKind::NeimarkSacker);
        assert!(sp.stable_after);
        // nothing happens
        assert!(classify(&pt(1.0, -0.1, r(0.9)), &pt(2.0, -0.2, r(0.95)), 1).is_none());
    }
}
