//! The Hopf curve: the Hopf point of the straight run `x = 0` continued in one model parameter
//! `λ` (any real wheelset parameter of [`crate::config::PARAMS`], by name), with its Bautin
//! (generalised Hopf) points located.
//!
//! `x = 0` is an equilibrium for every parameter value, so the Hopf curve is the solution set of
//! the bordered eigen-system `(A(Γ; λ) − iβI) v = 0, v_k = 1` in `(λ, Γ, β, v)`. It is followed
//! by the engine's loop ([`crate::engine::trace::trace`]): the tangent from the system's
//! Jacobian (`∂A/∂λ` by a central difference; exact for the laws here, where `A` is affine in
//! each parameter), the line predictor, and Newton on the bordered system at the predicted `λ`
//! as the corrector ([`crate::hopf::analyse_from`]: the same code as the one-parameter Hopf
//! point, from the predictor instead of a scan of the spectrum). The curve is a graph over `λ`
//! (the closed form (57) gives one Γ0 per parameter set), so each step's section holds `λ` fixed
//! (natural parameter) and a step that would pass the next sample value ends on it; it ends
//! where the Hopf point ceases to exist (a rule of the parameter table fails, or the corrector
//! loses it, at the loop's smallest step).
//!
//! **Bautin points**: where `l1` changes sign between two accepted points, the engine's
//! location ([`crate::engine::trace::locate`]: the Illinois method on the sections of fixed `λ`
//! between them, each corrected from the chord) locates `l1 = 0` to 1e-13 relative in `λ`, and
//! Kuznetsov's second Lyapunov coefficient is evaluated there ([`crate::hopf::second_lyapunov`]).

use crate::config::{Config, ParamError, ParamSpec};
use crate::control::Control;
use crate::engine::roots::Tolerances;
use crate::engine::trace::{self, End, Hyperplane, V};
use crate::hopf::{self, CVec4, HopfError, HopfPoint};
use crate::model::{Mat4, Readable, VectorField, WheelsetParams};
use nalgebra::DMatrix;
use num_complex::Complex64 as C64;
use serde::Serialize;
use std::fmt;

/// One point of the Hopf curve.
#[derive(Debug, Clone, Serialize)]
pub struct HopfCurvePoint {
    /// The continued parameter's value (its unit in [`crate::config::PARAMS`]).
    pub parameter_value: f64,
    /// Linear critical speed V0 (m/s).
    pub critical_speed: f64,
    /// Reciprocal speed at the Hopf point Γ0 (s⁻¹).
    pub gamma0: f64,
    /// Angular frequency of the critical pair β (rad/s).
    pub beta: f64,
    /// Period of the linear oscillation T0 = 2π/β (s).
    pub period0: f64,
    /// First Lyapunov coefficient l1 (dimensionless, `|q| = 1`); negative: supercritical.
    pub first_lyapunov: f64,
    /// The paper's criterion (64) (s⁻²; > 0 stable). It applies to every model here: the laws
    /// other than the cubic profiles vanish near `z = 0`.
    pub criterion_64: f64,
    /// The bound (76) there: `p3 < p3_bound_ratio·h3` (dimensionless).
    pub p3_bound_ratio: f64,
    /// `l1 < 0`.
    pub supercritical: bool,
    /// Whether this is one of the requested sample values (else an intermediate step).
    pub sample: bool,
    /// The full Hopf point.
    #[serde(skip)]
    pub hopf: HopfPoint,
}

/// A located Bautin (generalised Hopf) point: `l1 = 0` on the Hopf curve.
#[derive(Debug, Clone, Serialize)]
pub struct BautinPoint {
    /// Parameter value where `l1 = 0` (located to 1e-12 relative).
    pub parameter_value: f64,
    /// Linear critical speed V0 there (m/s).
    pub critical_speed: f64,
    /// Γ0 there (s⁻¹).
    pub gamma0: f64,
    /// β there (rad/s).
    pub beta: f64,
    /// First Lyapunov coefficient there (zero to round-off).
    pub first_lyapunov: f64,
    /// Second Lyapunov coefficient l2 (dimensionless, `|q| = 1`; Kuznetsov's `Re c2/β`).
    pub second_lyapunov: f64,
    /// `Im c1` there (s⁻¹): the frequency shift of the small cycles.
    pub c1_imag: f64,
    /// The bound (76) ratio there (dimensionless): for `p3`, `p3 = p3_bound_ratio·h3` here.
    pub p3_bound_ratio: f64,
    /// Secant iterations used.
    pub iterations: usize,
    /// The Hopf point there.
    #[serde(skip)]
    pub hopf: HopfPoint,
}

/// Why the Hopf curve ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CurveEnd {
    /// It reached the end of the range.
    RangeEnd,
    /// Cancelled by the caller.
    Cancelled,
    /// At this parameter value the parameter set breaks a rule of the table.
    Invalid {
        /// Parameter value (its unit).
        value: f64,
        /// The rule broken.
        #[serde(serialize_with = "crate::chart::serialize_display")]
        error: ParamError,
    },
    /// The corrector lost the Hopf point (no convergence even at the smallest step).
    Lost {
        /// Last parameter value tried (its unit).
        value: f64,
        /// Why.
        #[serde(serialize_with = "crate::chart::serialize_display")]
        error: HopfError,
    },
    /// The curve took [`MAX_POINTS_PER_SAMPLE`] points per sample value without reaching the
    /// last one (a bound that does not rely on floating-point progress).
    PointCap {
        /// The last accepted point's parameter value (its unit).
        value: f64,
        /// The points taken.
        points: usize,
    },
}

impl fmt::Display for CurveEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::RangeEnd => f.write_str("at the range's last value"),
            Self::Cancelled => f.write_str("cancelled"),
            Self::Invalid { value, error } => {
                write!(
                    f,
                    "at {}: the parameter set breaks a rule: {error}",
                    Readable(*value)
                )
            }
            Self::Lost { value, error } => {
                write!(f, "lost at {}: {error}", Readable(*value))
            }
            Self::PointCap { value, points } => write!(
                f,
                "at {}: {points} points without reaching the range's last value (at most \
                 {MAX_POINTS_PER_SAMPLE} per sample value)",
                Readable(*value)
            ),
        }
    }
}

/// The continued Hopf curve.
#[derive(Debug, Clone, Serialize)]
pub struct HopfCurve {
    /// Accepted points in order along the parameter (samples and intermediate steps).
    pub points: Vec<HopfCurvePoint>,
    /// Located Bautin points, in order.
    pub bautin_points: Vec<BautinPoint>,
    /// Why it ended.
    pub end: CurveEnd,
}

/// The parameter set `base` with the parameter of `spec` at `value` (the table's setter).
pub fn with_value(base: &WheelsetParams, spec: &ParamSpec, value: f64) -> WheelsetParams {
    let mut c = Config {
        wheelset: *base,
        ..Config::default()
    };
    // a real wheelset parameter: the setter stores any value (rules are checked by validate)
    let _ = spec.set(&mut c, value);
    c.wheelset
}

/// Newton's relative change of (Γ, β) from the predictor above which a step is halved (the
/// corrector may have jumped to another eigenpair).
const MAX_PREDICTOR_ERROR: f64 = 0.05;
/// Most halvings of one step before the curve is declared lost: the loop's smallest step is
/// the first one over `2^MAX_HALVINGS`.
const MAX_HALVINGS: i32 = 30;
/// Most accepted points of the curve per sample value of the chart: the curve's steps grow
/// by the engine's factor up to the next sample, so a chart takes a few per sample (a range
/// over 600 decades once took the tracer into overflowing coordinates, adding points without
/// end); the cap ends it ([`CurveEnd::PointCap`]).
pub const MAX_POINTS_PER_SAMPLE: usize = 64;

/// The continuation in one parameter as a curve of the engine's loop ([`trace::trace`]).
/// Unknowns `u = (λ/λ_s, Γ/Γ_s, β/β_s, Re v_j, Im v_j)` (9) of the bordered eigen-system
/// `(A(Γ; λ) − iβ)v = 0`, `v_k = 1` (`j ≠ k`, `k` the largest component of the start's
/// eigenvector; `λ_s` a power of two, so that `λ = u_0·λ_s` is exact; `Γ_s`, `β_s` the start's).
/// The curve is a graph over `λ`: each step's section holds `λ` fixed at the prediction's value
/// and ends a step on the next sample value exactly ([`trace::Curve::section`]), and the
/// correction at fixed `λ` is [`hopf::analyse_from`] from the prediction.
struct Tracer<'a> {
    base: &'a WheelsetParams,
    spec: &'static ParamSpec,
    /// The sample values, in order.
    samples: &'a [f64],
    /// The index of the next sample to reach.
    next: usize,
    /// `k`: the eigenvector's normalisation `v_k = 1`.
    k: usize,
    /// `(λ_s, Γ_s, β_s)`.
    scales: (f64, f64, f64),
}

/// An accepted point of the Hopf curve with its unknowns.
#[derive(Debug, Clone)]
struct Node {
    point: HopfCurvePoint,
    u: V,
}

/// A corrected point: its node and the Jacobian of the eigen-system there.
#[derive(Debug, Clone)]
struct Solved {
    node: Node,
    rows: DMatrix<f64>,
}

impl trace::Corrected for Solved {
    fn u(&self) -> &V {
        &self.node.u
    }
    fn rows(&self) -> &DMatrix<f64> {
        &self.rows
    }
    /// One corrector call ([`hopf::analyse_from`] does not report its Newton iterations).
    fn iterations(&self) -> usize {
        1
    }
}

impl<'a> Tracer<'a> {
    /// The tracer of the curve through `samples` from the Hopf point `h` at the first one.
    fn new(
        base: &'a WheelsetParams,
        spec: &'static ParamSpec,
        samples: &'a [f64],
        h: &HopfPoint,
    ) -> Self {
        let largest = samples.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        Tracer {
            base,
            spec,
            samples,
            next: 1,
            k: h.c.icamax(),
            scales: (2f64.powi(largest.log2().ceil() as i32), h.gamma0, h.beta),
        }
    }

    fn params(&self, value: f64) -> WheelsetParams {
        with_value(self.base, self.spec, value)
    }

    /// The unknowns of the Hopf point `h` at `lambda_s = λ/λ_s`.
    fn unknowns(&self, lambda_s: f64, h: &HopfPoint) -> V {
        let (_, gs, bs) = self.scales;
        let v = h.c / h.c[self.k];
        let mut u = V::zeros(9);
        u[0] = lambda_s;
        u[1] = h.gamma0 / gs;
        u[2] = h.beta / bs;
        for (n, j) in (0..4).filter(|&j| j != self.k).enumerate() {
            u[3 + 2 * n] = v[j].re;
            u[4 + 2 * n] = v[j].im;
        }
        u
    }

    /// The Hopf point at `lambda_s = λ/λ_s` from the guess `guess` (its `(Γ, β, v)`).
    fn solve(&self, lambda_s: f64, guess: &V) -> Result<Solved, CurveEnd> {
        let (ls, gs, bs) = self.scales;
        let value = lambda_s * ls;
        let p = self.params(value);
        p.validate()
            .map_err(|error| CurveEnd::Invalid { value, error })?;
        let (gamma, beta) = (guess[1] * gs, guess[2] * bs);
        let mut vp = CVec4::zeros();
        vp[self.k] = C64::new(1.0, 0.0);
        for (n, j) in (0..4).filter(|&j| j != self.k).enumerate() {
            vp[j] = C64::new(guess[3 + 2 * n], guess[4 + 2 * n]);
        }
        let lost = |error| CurveEnd::Lost { value, error };
        let h = hopf::analyse_from(&p, &VectorField::new(&p), gamma, beta, &vp).map_err(lost)?;
        let err = ((h.gamma0 - gamma) / gamma)
            .abs()
            .max(((h.beta - beta) / beta).abs());
        if err.is_nan() || err > MAX_PREDICTOR_ERROR || residual(&h) > 1e-10 {
            return Err(lost(HopfError::NotConverged(format!(
                "the corrector moved {err:e} (relative) from the predictor"
            ))));
        }
        let u = self.unknowns(lambda_s, &h);
        let rows = self.rows(value, &h);
        Ok(Solved {
            node: Node {
                point: point(value, h, false),
                u,
            },
            rows,
        })
    }
}

impl trace::Curve for Tracer<'_> {
    type Solved = Solved;
    type Point = Node;
    type Special = BautinPoint;
    type Failure = CurveEnd;
    type Error = CurveEnd;
    type Bound = CurveEnd;

    /// At the fixed `λ` of `plane` (the curve's own section).
    fn correct(&mut self, guess: V, plane: &Hyperplane) -> Result<Solved, CurveEnd> {
        self.solve(plane.value / plane.c[0], &guess)
    }

    fn start_failed(&mut self, cause: CurveEnd) -> CurveEnd {
        cause
    }

    /// `λ` held at the prediction's value; a step that would pass the next sample is
    /// shortened to end on it.
    fn section(&mut self, from: &V, direction: &V, predicted: V) -> (V, Hyperplane) {
        let mut predicted = predicted;
        if let Some(&target) = self.samples.get(self.next) {
            let t = target / self.scales.0;
            let sign = (t - from[0]).signum();
            if (predicted[0] - t) * sign >= 0.0 {
                predicted = from + direction * ((t - from[0]) / direction[0]);
                predicted[0] = t;
            }
        }
        let plane = Hyperplane::fixed(predicted.len(), 0, predicted[0]);
        (predicted, plane)
    }

    fn point(&mut self, s: &Solved, _: &V, _: f64) -> Result<Node, CurveEnd> {
        let mut node = s.node.clone();
        if self.samples.get(self.next) == Some(&node.point.parameter_value) {
            node.point.sample = true;
            self.next += 1;
        }
        Ok(node)
    }

    /// The last sample reached.
    fn bound(&self, node: &Node) -> Option<CurveEnd> {
        (node.point.sample && self.next >= self.samples.len()).then_some(CurveEnd::RangeEnd)
    }

    /// The Bautin point between `a` and `b` if `l1` changes sign there.
    fn detect(&mut self, a: &Node, b: &Node, _: usize) -> Option<BautinPoint> {
        self.locate_bautin(a, b)
    }

    /// None: the step doubles after every success unless the predictor was poor.
    fn slow_newton(&self) -> Option<(usize, f64)> {
        None
    }
}

impl Tracer<'_> {
    /// The Jacobian of the eigen-system's 8 real equations in the 9 scaled unknowns at the
    /// Hopf point `h` at `value`: `[(∂A/∂λ)v·λ_s, A¹v·Γ_s, −iv·β_s, (A − iβ)_{·j}, i(A − iβ)_{·j}]`
    /// (`∂A/∂λ` by a central difference; exact for the laws here, where `A` is affine in each
    /// parameter).
    fn rows(&self, value: f64, h: &HopfPoint) -> DMatrix<f64> {
        let (ls, gs, bs) = self.scales;
        let k = self.k;
        let v = h.c / h.c[k];
        let dl = 1e-4 * value.abs().max(self.spec.default_value().abs()).max(1e-8);
        let a_at = |x: f64| VectorField::new(&self.params(x)).linear_matrix(h.gamma0);
        let da: Mat4 = (a_at(value + dl) - a_at(value - dl)) / (2.0 * dl);
        let field = VectorField::new(&h.params);
        let cm = |m: &Mat4| m.map(|x| C64::new(x, 0.0));
        let am = cm(&field.linear_matrix(h.gamma0))
            - nalgebra::Matrix4::identity() * C64::new(0.0, h.beta);
        let i = C64::i();
        let mut cols: Vec<CVec4> = vec![
            cm(&da) * v * C64::new(ls, 0.0),
            cm(&field.a1_matrix()) * v * C64::new(gs, 0.0),
            -v * i * C64::new(bs, 0.0),
        ];
        for j in (0..4).filter(|&j| j != k) {
            cols.push(am.column(j).into());
            cols.push(am.column(j) * i);
        }
        let mut rows = DMatrix::zeros(8, 9);
        for (c, col) in cols.iter().enumerate() {
            for r in 0..4 {
                rows[(r, c)] = col[r].re;
                rows[(r + 4, c)] = col[r].im;
            }
        }
        rows
    }
}

/// `‖(A − iβ)c‖/(‖A‖‖c‖)` at a Hopf point.
fn residual(h: &HopfPoint) -> f64 {
    let a = VectorField::new(&h.params).linear_matrix(h.gamma0);
    let ac = a.map(|x| C64::new(x, 0.0));
    let r = ac * h.c - h.c * C64::new(0.0, h.beta);
    r.norm() / (a.norm() * h.c.norm())
}

/// The curve point of a Hopf point.
fn point(value: f64, h: HopfPoint, sample: bool) -> HopfCurvePoint {
    HopfCurvePoint {
        parameter_value: value,
        critical_speed: h.critical_speed,
        gamma0: h.gamma0,
        beta: h.beta,
        period0: h.period0,
        first_lyapunov: h.first_lyapunov,
        criterion_64: h.criterion_64,
        p3_bound_ratio: h.p3_bound_ratio,
        supercritical: h.supercritical,
        sample,
        hopf: h,
    }
}

/// Continues the Hopf curve of `base` in the parameter `spec` through the sample values
/// `samples` (in order; the first is where it starts, by [`hopf::analyse`]), showing `control`
/// every accepted point and asking it before every step. Bautin points between accepted points
/// are located. Returns the first point's error if there is no Hopf point to start from.
pub fn continue_curve(
    base: &WheelsetParams,
    spec: &'static ParamSpec,
    samples: &[f64],
    control: &mut dyn Control<HopfCurvePoint>,
) -> Result<HopfCurve, HopfError> {
    let first = with_value(base, spec, samples[0]);
    let h0 = hopf::analyse(&first)?;
    let start = point(samples[0], h0, true);
    control.observe(&start);
    let alone = |start: HopfCurvePoint, end| HopfCurve {
        points: vec![start],
        bautin_points: Vec::new(),
        end,
    };
    let Some(second) = samples.get(1) else {
        return Ok(alone(start, CurveEnd::RangeEnd));
    };
    let mut tracer = Tracer::new(base, spec, samples, &start.hopf);
    let ls = tracer.scales.0;
    let u = tracer.unknowns(samples[0] / ls, &start.hopf);
    let rows = tracer.rows(samples[0], &start.hopf);
    let towards = V::from_fn(9, |i, _| if i == 0 { second - samples[0] } else { 0.0 });
    let Some(tangent) = crate::engine::tangent::tangent(&rows, &towards) else {
        let end = lost(samples[0], "singular tangent system at the start");
        return Ok(alone(start, end));
    };
    let first_step = samples
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min)
        / ls;
    let settings = trace::Settings {
        predictor: trace::Predictor::Line,
        first_step,
        step_cap: f64::INFINITY,
        min_step: first_step * 2f64.powi(-MAX_HALVINGS),
        max_points: MAX_POINTS_PER_SAMPLE.saturating_mul(samples.len()),
    };
    let value = start.parameter_value;
    let start = trace::Start::Accepted {
        points: vec![Node {
            point: start,
            u: u.clone(),
        }],
        u,
        tangent,
    };
    Ok(
        match trace::trace(&mut tracer, start, &settings, Observed(control)) {
            Ok(t) => {
                let value = t.points.last().map_or(value, |n| n.point.parameter_value);
                let end = match t.end {
                    End::Bound(e) => e,
                    End::Cancelled => CurveEnd::Cancelled,
                    End::StepTooSmall { cause, .. } => cause,
                    End::SingularTangent => lost(value, "singular tangent system"),
                    End::MaxPoints => CurveEnd::PointCap {
                        value,
                        points: t.points.len(),
                    },
                };
                HopfCurve {
                    points: t.points.into_iter().map(|n| n.point).collect(),
                    bautin_points: t.special,
                    end,
                }
            }
            Err(end) => HopfCurve {
                points: Vec::new(),
                bautin_points: Vec::new(),
                end,
            },
        },
    )
}

/// The end of a curve lost at `value`, for the reason `why`.
fn lost(value: f64, why: &str) -> CurveEnd {
    CurveEnd::Lost {
        value,
        error: HopfError::NotConverged(why.into()),
    }
}

/// The chart's control of the curve's points, shown the [`HopfCurvePoint`] of each node.
struct Observed<'c>(&'c mut dyn Control<HopfCurvePoint>);

impl Control<Node> for Observed<'_> {
    fn cancelled(&self) -> bool {
        self.0.cancelled()
    }
    fn observe(&mut self, node: &Node) {
        self.0.observe(&node.point)
    }
}

impl Tracer<'_> {
    /// The Bautin point between two neighbouring curve points if `l1` changes sign there: the
    /// zero of `l1` on the sections of fixed `λ` between them ([`trace::locate`]), to 1e-13
    /// relative in `λ`; a correction that fails drops the point.
    fn locate_bautin(&mut self, a: &Node, b: &Node) -> Option<BautinPoint> {
        let (fa, fb) = (a.point.first_lyapunov, b.point.first_lyapunov);
        if fa * fb >= 0.0 || (fa * fb).is_nan() {
            return None;
        }
        let (la, lb) = (a.point.parameter_value, b.point.parameter_value);
        let tol = Tolerances {
            f: 0.0,
            x: 1e-13 * la.abs().max(lb.abs()) / (lb - la).abs(),
            max_iterations: 80,
        };
        let root = trace::locate(self, (&a.u, fa), (&b.u, fb), &tol, |s, _| {
            s.node.point.first_lyapunov
        })
        .ok()??;
        let pt = match root.best.point {
            Some(s) => s.node.point,
            None if root.best.x < 0.5 => a.point.clone(),
            None => b.point.clone(),
        };
        Some(bautin(pt, root.evaluations))
    }
}

/// The Bautin point record at a located curve point.
fn bautin(pt: HopfCurvePoint, iterations: usize) -> BautinPoint {
    let h = pt.hopf;
    let field = VectorField::new(&h.params);
    let a0 = field.linear_matrix(h.gamma0);
    let nf = hopf::second_lyapunov(&field, &a0, h.beta, &h.c, &h.cl);
    BautinPoint {
        parameter_value: pt.parameter_value,
        critical_speed: h.critical_speed,
        gamma0: h.gamma0,
        beta: h.beta,
        first_lyapunov: h.first_lyapunov,
        second_lyapunov: nf.l2,
        c1_imag: nf.c1.im,
        p3_bound_ratio: h.p3_bound_ratio,
        iterations,
        hopf: h,
    }
}
