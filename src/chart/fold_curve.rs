//! The fold of cycles continued in a second model parameter (issue 12): the curve of
//! limit points of periodic orbits in the plane (forward speed, parameter), by a
//! two-parameter extended system on the one periodic-orbit problem — not a sweep of
//! one-parameter branches.
//!
//! # The extended system
//! Unknowns, scaled: `u = (s/σ, T/T_r, Γ/Γ_r, p/p_r)` (7): the orbit's initial state, period,
//! reciprocal speed Γ and the model parameter `p` ([`OrbitProblem`] with Γ and `p` free, on the
//! graded step mesh of the flange, `σ` the flange clearance `d`; the references are the last
//! point's, so every step is relative). Equations (7):
//! - the problem's five: closure `x(T) − s = 0` and phase `z(0) = 0`;
//! - the **fold condition** `φ(u) = 0`, minimally augmented as in MatCont's LPC and
//!   BifurcationKit's `FoldProblemMinimallyAugmented`: with `A = ∂(closure, phase)/∂(s, T)`
//!   (5×5: `[Φ − I, f(x(T)); e₁ᵀ, 0]`, singular exactly at a fold of cycles) and bordering
//!   vectors `b, c` (the left and right null vectors of `A` at the previous point),
//!   `[A b; cᵀ 0] (v, φ) = (0, 1)`. Its gradient is `∂φ/∂u_k = −wᵀ (∂A/∂u_k) v` with
//!   `[Aᵀ c; bᵀ 0] (w, φ) = (0, 1)`; the second derivatives `(∂A/∂u_k) v` of all seven
//!   columns at once are one central difference of the problem's exact Jacobian along
//!   `(v, 0, 0)` (two more evaluations per Newton iteration; relative step `1e-4`, so the
//!   gradient is good to ~1e-8 and Newton converges quadratically in practice; the solution is
//!   that of the exact `φ`, whatever the gradient's error);
//! - **pseudo-arclength** in the plane `(Γ/Γ_r, p/p_r)` along the curve's tangent (the null
//!   vector of the 6×7 Jacobian of the first six equations); or `p` fixed, for the points at
//!   requested parameter values ([`FoldCurveRequest::samples`]) and the range ends.
//!
//! Each Newton solve is [`crate::periodic::correct_with`] (the one corrector and its convergence rule)
//! on a fixed mesh; as in [`crate::branch::flange`] the mesh is built from the previous orbit and,
//! if the converged orbit's own mesh differs, the point is solved once more on that one.
//!
//! The loop is the engine's ([`crate::engine::trace::trace`], the line predictor, one trace per
//! direction from the start): its unknowns are those above, their references moved to each
//! accepted fold ([`crate::engine::trace::Curve::rescale`]); the steps are capped at
//! [`FoldCurveSettings::max_step`] times `|u|`; the slow-corrector rule is off (the fold
//! system's Newton takes 5 to 7 iterations at any step).
//!
//! The fold of `φ` is the fold of the one-parameter branch (the zero of the Γ component of the
//! branch tangent, [`crate::branch::flange`]): both vanish exactly where `A` is singular, on the
//! same discrete problem. [`fold_at`] gives that one-parameter fold at a fixed value, the
//! independent check.
//!
//! # Ends
//! A direction of the curve ends at the range end (`from` or `to`, solved exactly there), when
//! the fold orbit shrinks to the equilibrium (`max|z|` below [`FoldCurveSettings::bautin_amplitude`]
//! or the corrector failing with `max|z|` falling): the fold meets the Hopf curve at a
//! **Bautin point** (generalised Hopf, `l1 = 0`); its parameter value is extrapolated to zero
//! amplitude (`max|z|²` is linear in `p` there) and checked by the first Lyapunov coefficient of
//! the Hopf point at that value ([`FoldCurveEnd::Bautin`]); where the fold orbit passes the
//! flange's first contact (`max|z| − d` changes sign between two folds) or the corrector keeps
//! failing while it just grazes the flange: the fold set by the contact ends there, at the last
//! fold before ([`FoldCurveEnd::Grazing`]); or at the point cap, on cancel, or when the
//! corrector keeps failing at the smallest step. Each is built from the loop's
//! [`crate::engine::trace::End`].
//!
//! # Use
//! ```no_run
//! use hopf_wheelset::chart::fold_curve::*;
//! let p = hopf_wheelset::model::WheelsetParams::paper(); // e.g. params/flange_worn.yaml
//! let request = FoldCurveRequest { parameter: "p3", from: 1.0e6, to: 3.0e6, samples: &[2.5e6] };
//! let curve = fold_curve(&p, FoldStart::Params, &request, &FoldCurveSettings::default(),
//!                        &mut |_progress| {}, &|| false);
//! ```
//! Progress is reported after every accepted continuation step and every sample through
//! `progress`; `cancelled()` is asked before every step (on cancel the curve computed so far is
//! returned with `complete: false`).

use crate::branch::flange::{self as flange_branch, FlangeBranchError, LocatedPoint, SpecialKind};
use crate::config::BranchSettings;
use crate::control::Control;
use crate::engine::trace::{self, End, Hyperplane};
use crate::hopf::{self, HopfError};
use crate::mesh::{Mesh, MeshSpec};
use crate::model::flange::Flange;
use crate::model::{FromParams, State, WheelsetParams};
use crate::ode::Stats;
use crate::periodic::corrector::{correct_with, Constraint, EquationError, Equations, Solution};
use crate::periodic::orbit::{floquet_multipliers, Extrema};
use crate::periodic::CorrectorError;
use crate::periodic::{Evaluation, ModelParameter, OrbitProblem, Parameter};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64 as C64;
use serde::Serialize;
use std::fmt;

/// Most Newton iterations per solve of the extended system.
const MAX_ITERATIONS: usize = 16;
/// Smallest arclength step before a direction is given up.
const MIN_STEP: f64 = 1e-6;

/// How the fold curve is followed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldCurveSettings {
    /// Radau steps per period away from the flange (the graded mesh's base, as
    /// `continuation_steps_per_period`).
    pub base_steps: usize,
    /// First pseudo-arclength step in `(Γ/Γ_r, p/p_r)` (relative).
    pub initial_step: f64,
    /// Largest pseudo-arclength step, relative to `|u|` (the loop's
    /// [`crate::engine::trace::Settings::step_cap`]).
    pub max_step: f64,
    /// Most continuation points per direction.
    pub max_points: usize,
    /// `max|z|` (nondimensional, `y/b`) below which the fold orbit is taken to have shrunk into
    /// a Bautin point.
    pub bautin_amplitude: f64,
    /// The one-parameter branch that locates the start fold ([`FoldStart::Params`], [`fold_at`]).
    pub branch: BranchSettings,
}

impl Default for FoldCurveSettings {
    fn default() -> Self {
        let branch = BranchSettings::default();
        Self {
            base_steps: branch.continuation_steps_per_period,
            initial_step: 0.02,
            max_step: 0.25,
            max_points: 500,
            bautin_amplitude: 1e-4,
            branch,
        }
    }
}

/// Where the curve starts.
#[derive(Debug, Clone, Copy)]
pub enum FoldStart<'a> {
    /// The fold of lowest speed on the flanged branch of the given parameters (one Hopf point
    /// and one branch, [`flange_branch::Problem::branch`] with [`FoldCurveSettings::branch`]).
    Params,
    /// A fold located on the flanged branch of the given parameters (one of
    /// [`flange_branch::FlangeBranch::special_points`] of kind [`SpecialKind::Fold`]).
    Located(&'a LocatedPoint),
}

/// What to compute.
#[derive(Debug, Clone, Copy)]
pub struct FoldCurveRequest<'a> {
    /// The second parameter: a wheelset parameter by its [`crate::config::PARAMS`] name.
    pub parameter: &'a str,
    /// One end of the range followed (the parameter's unit).
    pub from: f64,
    /// The other end (either order); the start's value must lie in between.
    pub to: f64,
    /// Parameter values at which the fold is solved with the parameter fixed (each crossing of
    /// the curve with the value gives one [`FoldCurve::samples`] entry).
    pub samples: &'a [f64],
}

/// One fold of cycles on the curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoldCurvePoint {
    /// The parameter's value (its unit in [`crate::config::PARAMS`]).
    pub parameter_value: f64,
    /// Fold speed V (m/s).
    pub speed: f64,
    /// Reciprocal speed Γ (s⁻¹).
    pub gamma: f64,
    /// Period T (s).
    pub period: f64,
    /// `max|z|`, `z = y/b` (nondimensional).
    pub lateral_amplitude: f64,
    /// `max|y| = b·max|z|` (m).
    pub lateral_amplitude_m: f64,
    /// Flange penetration `max(max|y| − clearance, 0)` (m); 0 without a flange.
    pub flange_penetration_m: f64,
    /// `max|θ|` (rad).
    pub yaw_amplitude: f64,
    /// The four Floquet multipliers, the trivial one first (two are ≈ 1 at a fold).
    #[serde(serialize_with = "crate::hopf::serialize_complex4")]
    pub multipliers: [C64; 4],
    /// The fold function `φ` there (≈ 0; for [`fold_at`] the one-parameter test function).
    pub fold_test: f64,
    /// Radau steps of its mesh.
    pub steps: usize,
    /// Initial state `s` (`z(0) = 0`).
    pub initial_state: [f64; 4],
    /// For a sample ([`FoldCurve::samples`]): the error estimate of [`Self::speed`] (m/s), from
    /// the fold solved again on its mesh refined ×1, ×2, ×4 (`speed` and `period` are then the
    /// extrapolated values, [`crate::engine::accuracy`]); `None` for the curve's other points and
    /// where the levels did not converge (then `speed` is the mesh's own).
    pub speed_error: Option<f64>,
    /// The same for [`Self::period`] (s).
    pub period_error: Option<f64>,
}

impl FoldCurvePoint {
    /// The point with its speed and period rounded to the digits their errors support (without
    /// an error, a point of the curve on its branch mesh: to 1e-5 relative, the largest error
    /// of that mesh measured, at p3 = 1e7 on the worn profile).
    pub fn shown(&self) -> FoldCurvePoint {
        use crate::engine::accuracy::{decimals, round_error, round_to};
        let at = |v: f64, e: Option<f64>| round_to(v, decimals(e.unwrap_or(1e-5 * v.abs())));
        FoldCurvePoint {
            speed: at(self.speed, self.speed_error),
            period: at(self.period, self.period_error),
            speed_error: self.speed_error.map(round_error),
            period_error: self.period_error.map(round_error),
            ..self.clone()
        }
    }
}

/// Why one direction of the curve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum FoldCurveEnd {
    /// It reached the range end (the last point is solved there).
    RangeEnd {
        /// The range end (parameter unit).
        parameter_value: f64,
    },
    /// The fold orbit shrank to the equilibrium: the fold curve meets the Hopf curve at a
    /// Bautin point.
    Bautin {
        /// The parameter value extrapolated to zero amplitude.
        parameter_value: f64,
        /// V0 of the Hopf point there (m/s).
        speed: f64,
        /// The first Lyapunov coefficient of the Hopf point there (≈ 0; dimensionless, as
        /// [`hopf::HopfPoint::first_lyapunov`]).
        first_lyapunov: f64,
        /// `max|z|` of the last fold orbit (nondimensional).
        last_amplitude: f64,
    },
    /// The fold orbit passes the flange's first contact (`max|z| − d` changes sign between two
    /// folds: this is the last one before), or the corrector kept failing where it just grazes
    /// the flange (`max|z|` within 1e-3 of the clearance, penetration → 0): the fold set by the
    /// flange contact ends there (measured: next to a Bautin point, where its speed has come to
    /// V0).
    Grazing {
        /// The last point's parameter value.
        parameter_value: f64,
        /// Its fold speed (m/s).
        speed: f64,
        /// V0 of the Hopf point there (m/s).
        linear_speed: f64,
        /// The first Lyapunov coefficient there (dimensionless).
        first_lyapunov: f64,
    },
    /// [`FoldCurveSettings::max_points`] reached.
    MaxPoints {
        /// The last point's parameter value.
        parameter_value: f64,
    },
    /// Cancelled.
    Cancelled {
        /// The last point's parameter value.
        parameter_value: f64,
    },
    /// The corrector kept failing down to the smallest step.
    Failed {
        /// The last point's parameter value.
        parameter_value: f64,
        /// The last failure.
        error: CorrectorError,
    },
}

impl fmt::Display for FoldCurveEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::RangeEnd { parameter_value } => {
                write!(f, "reached the range end at {parameter_value}")
            }
            Self::Bautin {
                parameter_value,
                speed,
                first_lyapunov,
                last_amplitude,
            } => write!(
                f,
                "met the Hopf curve at a Bautin point: amplitude -> 0 (last max|z| {last_amplitude:.3e}) at {parameter_value:.9e}, V0 = {speed:.9} m/s, l1 there {first_lyapunov:.2e}"
            ),
            Self::Grazing {
                parameter_value,
                speed,
                linear_speed,
                first_lyapunov,
            } => write!(
                f,
                "the fold orbit grazes the flange at {parameter_value:.9e} (fold {speed:.9} m/s, V0 {linear_speed:.9} m/s, l1 there {first_lyapunov:.2e}): the flange's fold ends"
            ),
            Self::MaxPoints { parameter_value } => {
                write!(f, "point cap reached at {parameter_value}")
            }
            Self::Cancelled { parameter_value } => write!(f, "cancelled at {parameter_value}"),
            Self::Failed {
                parameter_value,
                error,
            } => write!(f, "corrector failed beyond {parameter_value}: {error}"),
        }
    }
}

/// Progress of a fold curve.
#[derive(Debug, Clone, Copy)]
pub struct FoldCurveProgress<'a> {
    /// Points computed so far (continuation points and samples).
    pub points_done: usize,
    /// The latest.
    pub latest: &'a FoldCurvePoint,
}

/// The fold curve.
#[derive(Debug, Clone)]
pub struct FoldCurve {
    /// The parameter's name.
    pub parameter: String,
    /// Its unit.
    pub unit: &'static str,
    /// The start fold, solved on the extended system.
    pub start: FoldCurvePoint,
    /// The points in order along the curve, from the end towards `from` to the end towards
    /// `to` (the start among them).
    pub points: Vec<FoldCurvePoint>,
    /// The folds at the requested values (parameter fixed), in the order found.
    pub samples: Vec<FoldCurvePoint>,
    /// Why each direction ended: `[towards from, towards to]`.
    pub ends: Vec<FoldCurveEnd>,
    /// `false` when cancelled.
    pub complete: bool,
    /// Integrator work.
    pub stats: Stats,
}

/// Why no fold curve was computed.
#[derive(Debug, Clone, PartialEq)]
pub enum FoldCurveError {
    /// No parameter of that name.
    UnknownParameter {
        /// The name given.
        name: String,
    },
    /// The range is empty or not finite.
    BadRange {
        /// One end.
        from: f64,
        /// The other.
        to: f64,
    },
    /// The start's value is outside the range.
    StartOutsideRange {
        /// The start's value.
        value: f64,
        /// One end.
        from: f64,
        /// The other.
        to: f64,
    },
    /// The flanged branch at the start has no fold.
    NoFold {
        /// The parameter's value there.
        parameter_value: f64,
    },
    /// The Hopf point failed.
    Hopf(HopfError),
    /// The one-parameter branch failed.
    Branch(FlangeBranchError),
    /// The start fold did not solve on the extended system.
    Start(CorrectorError),
}

impl fmt::Display for FoldCurveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownParameter { name } => write!(
                f,
                "unknown parameter `{name}`: the fold curve takes a real wheelset parameter of the table (p3, h3, p1, creep_coefficient, flange_stiffness, ...)"
            ),
            Self::BadRange { from, to } => {
                write!(f, "range {from} to {to}: must be finite and not empty")
            }
            Self::StartOutsideRange { value, from, to } => {
                write!(f, "the start fold's value {value} lies outside {from} to {to}")
            }
            Self::NoFold { parameter_value } => write!(
                f,
                "no fold of cycles on the computed flanged branch at {parameter_value} to start from"
            ),
            Self::Hopf(e) => write!(f, "Hopf point: {e}"),
            Self::Branch(e) => write!(f, "flanged branch: {e}"),
            Self::Start(e) => write!(f, "start fold on the extended system: {e}"),
        }
    }
}

impl std::error::Error for FoldCurveError {}

/// A converged fold in absolute terms, with what the next step needs.
#[derive(Debug, Clone)]
struct Node {
    s: State,
    period: f64,
    gamma: f64,
    value: f64,
    mesh: Mesh,
    nodes: Vec<(f64, f64)>,
    /// Bordering vectors `(b, c)`: left and right null vectors of `A` here (unit).
    border: (DVector<f64>, DVector<f64>),
    /// Unit tangent in absolute terms `(ds, dT, dΓ, dp)` scaled by this node's references.
    tangent: DVector<f64>,
    point: FoldCurvePoint,
    /// The samples strictly between the fold before and this one (reported before it).
    samples: Vec<FoldCurvePoint>,
    /// This fold's own sample, if it is at a sample value (not reported).
    own_sample: Option<FoldCurvePoint>,
    /// The direction ends before this fold (which is not kept): its landing on the range end
    /// or a sample after it failed, or it lies beyond the grazing point.
    stop: Option<FoldCurveEnd>,
}

/// A corrected fold (a step of the loop, a sample, a landing, the start): its unknowns scaled
/// by `of.refs`, `[J; ∇φ]` there (the shooting Jacobian and the fold condition's gradient), the
/// Newton iterations (of both solves if the mesh was rebuilt), and its node (the tangent not yet
/// set).
type Step = trace::Solve<Fixed>;

/// What the fold curve keeps of a corrected fold.
struct Fixed {
    node: Node,
    /// The references `(T, Γ, p)` of the scaling.
    refs: (f64, f64, f64),
}

/// `(φ, v, w)`: the fold function and the bordered systems' solutions at an iterate.
type Fold = (f64, DVector<f64>, DVector<f64>);

/// A converged solve of the fold system.
struct Solved {
    sol: Solution,
    /// The certified orbit's extrema.
    extrema: Extrema,
    /// `∇φ` at the solution.
    grad: DVector<f64>,
    fold: Fold,
}

/// The fold curve's context: the parameters besides the free one.
struct Curve<'a> {
    base: &'a WheelsetParams,
    model: ModelParameter,
    spec: MeshSpec,
    scale: f64,
}

/// The added equations of the fold system: the fold condition (re-linearised at every
/// iterate) and one linear equation (arclength or fixed parameter).
struct FoldEquations<'p, 'a> {
    problem: &'p OrbitProblem<'a>,
    border: (DVector<f64>, DVector<f64>),
    last: Constraint,
    rows: Vec<Constraint>,
    /// `(φ, v, w)` at the latest iterate.
    fold: Fold,
}

/// `[A b; cᵀ 0] (v, φ) = (0, 1)` and `[Aᵀ c; bᵀ 0] (w, φ) = (0, 1)` for `A` the first five
/// columns of `jacobian`: `(φ, v, w)`.
fn bordered(
    jacobian: &DMatrix<f64>,
    (b, c): &(DVector<f64>, DVector<f64>),
) -> Option<(f64, DVector<f64>, DVector<f64>)> {
    let mut m = DMatrix::zeros(6, 6);
    m.view_mut((0, 0), (5, 5))
        .copy_from(&jacobian.view((0, 0), (5, 5)));
    m.view_mut((0, 5), (5, 1)).copy_from(b);
    m.view_mut((5, 0), (1, 5)).copy_from(&c.transpose());
    let mut e = DVector::zeros(6);
    e[5] = 1.0;
    let x = m.clone().lu().solve(&e)?;
    let y = m.transpose().lu().solve(&e)?;
    Some((x[5], x.rows(0, 5).into_owned(), y.rows(0, 5).into_owned()))
}

impl FoldEquations<'_, '_> {
    /// `∇φ = −wᵀ (∂A/∂u) v`: the Jacobian's central difference along `(v, 0, 0)`.
    fn gradient(
        &self,
        u: &DVector<f64>,
        v: &DVector<f64>,
        w: &DVector<f64>,
        stats: &mut Stats,
    ) -> Result<DVector<f64>, EquationError> {
        let n = u.len();
        let mut dir = DVector::zeros(n);
        dir.rows_mut(0, 5).copy_from(&(v / v.norm()));
        let h = 1e-4 * u.rows(0, 4).norm();
        let at = |x: DVector<f64>, stats: &mut Stats| {
            self.problem
                .evaluate(&x, None, stats)
                .map(|e| e.jacobian)
                .map_err(EquationError::Evaluation)
        };
        let plus = at(u + &dir * h, stats)?;
        let minus = at(u - &dir * h, stats)?;
        let d = (plus - minus) / (2.0 * h);
        Ok(-(d.transpose() * w) * v.norm())
    }
}

impl Equations for FoldEquations<'_, '_> {
    fn rows(
        &mut self,
        u: &DVector<f64>,
        eval: &Evaluation,
        stats: &mut Stats,
    ) -> Result<&[Constraint], EquationError> {
        let (phi, v, w) = bordered(&eval.jacobian, &self.border).ok_or(EquationError::Singular)?;
        let grad = self.gradient(u, &v, &w, stats)?;
        let value = grad.dot(u) - phi;
        self.rows = vec![Constraint { c: grad, value }, self.last.clone()];
        self.fold = (phi, v, w);
        Ok(&self.rows)
    }
}

/// The left and right singular vectors of the smallest singular value of `A` (the first five
/// columns of `jacobian`): the first bordering vectors.
fn null_vectors(jacobian: &DMatrix<f64>) -> Option<(DVector<f64>, DVector<f64>)> {
    let a = jacobian.view((0, 0), (5, 5)).into_owned();
    let svd = a.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let k = svd.singular_values.imin();
    Some((u.column(k).into_owned(), vt.row(k).transpose().into_owned()))
}

/// The curve's Jacobian `[J; ∇φ]`: the shooting Jacobian and the fold condition's gradient.
fn rows(jacobian: &DMatrix<f64>, grad: &DVector<f64>) -> DMatrix<f64> {
    let n = jacobian.ncols();
    let mut rows = DMatrix::zeros(n - 1, n);
    rows.view_mut((0, 0), (n - 2, n)).copy_from(jacobian);
    rows.set_row(n - 2, &grad.transpose());
    rows
}

impl<'a> Curve<'a> {
    /// The periodic-orbit problem with Γ and the parameter free, the references those of
    /// `refs` (period, Γ, value), on `mesh`.
    fn problem(&self, refs: (f64, f64, f64), mesh: &Mesh) -> OrbitProblem<'a> {
        let (period, gamma, value) = refs;
        OrbitProblem::new(self.base, gamma, period, mesh.steps())
            .with_free(Parameter::Gamma, gamma)
            .with_free(Parameter::Model(self.model), value_ref(value))
            .with_state_scale(self.scale)
            .with_mesh(mesh.clone())
    }

    /// The flange at parameter value `value`.
    fn flange(&self, value: f64) -> Flange {
        Flange::from_params(&self.model.with(self.base, value))
    }

    /// One solve of the fold system on `mesh` from `u0` with `last` as the seventh equation.
    fn solve_on(
        &self,
        problem: &OrbitProblem<'_>,
        u0: DVector<f64>,
        last: &Constraint,
        border: &(DVector<f64>, DVector<f64>),
        stats: &mut Stats,
    ) -> Result<Solved, CorrectorError> {
        let mut eq = FoldEquations {
            problem,
            border: border.clone(),
            last: last.clone(),
            rows: Vec::new(),
            fold: (f64::NAN, DVector::zeros(0), DVector::zeros(0)),
        };
        let mut ex = Extrema::default();
        let sol = correct_with(problem, u0, &mut eq, MAX_ITERATIONS, Some(&mut ex), stats)?;
        let grad = eq.rows[0].c.clone();
        Ok(Solved {
            sol,
            extrema: ex,
            grad,
            fold: eq.fold,
        })
    }
}

impl<'a> Curve<'a> {
    /// The fold point of a converged solve.
    fn point(
        &self,
        problem: &OrbitProblem<'_>,
        sol: &Solution,
        ex: &Extrema,
        phi: f64,
        stats: &mut Stats,
    ) -> Result<FoldCurvePoint, CorrectorError> {
        let u = &sol.u;
        let (p, sys) = (problem.params_at(u), problem.system(u));
        let value = self.model.get(&p);
        let gamma = problem.gamma(u);
        let amps = ex
            .amplitudes(&sys, stats)
            .map_err(|source| CorrectorError::Evaluation {
                iteration: sol.iterations,
                source: crate::periodic::EvalError::Integration { gamma, source },
            })?;
        let flange = Flange::from_params(&p);
        let b = p.semi_gauge;
        let s = problem.state(u);
        Ok(FoldCurvePoint {
            parameter_value: value,
            speed: p.speed_from_gamma(gamma),
            gamma,
            period: problem.period(u),
            lateral_amplitude: amps.lateral_amplitude,
            lateral_amplitude_m: amps.lateral_amplitude * b,
            flange_penetration_m: if flange.is_none() {
                0.0
            } else {
                (amps.lateral_amplitude - flange.d).max(0.0) * b
            },
            yaw_amplitude: amps.yaw_amplitude,
            multipliers: floquet_multipliers(&sol.eval.monodromy),
            fold_test: phi,
            steps: problem.steps(),
            initial_state: [s[0], s[1], s[2], s[3]],
            speed_error: None,
            period_error: None,
        })
    }

    /// Solves the fold system from `guess` (absolute `(s, T, Γ, p)`) with the references of
    /// `refs`, on the mesh built from `reference` (its nodes), with the seventh equation `last`
    /// (in the scaled unknowns of those references), then once more on the converged orbit's
    /// own mesh if that differs.
    fn solve(
        &self,
        refs: (f64, f64, f64),
        reference: (&Mesh, &[(f64, f64)]),
        guess: &DVector<f64>,
        last: &Constraint,
        border: &(DVector<f64>, DVector<f64>),
        stats: &mut Stats,
    ) -> Result<Step, CorrectorError> {
        let flange = self.flange(guess[6]);
        let mut mesh = match reference.1.len() {
            0 => reference.0.clone(),
            _ => Mesh::graded(&flange, reference.1, &self.spec),
        };
        let mut problem = self.problem(refs, &mesh);
        let u0 = self.scaled(refs, guess);
        let mut out = self.solve_on(&problem, u0, last, border, stats)?;
        let mut iterations = out.sol.iterations;
        let value = problem.free_value(&out.sol.u, 1);
        let own = Mesh::graded(&self.flange(value), &out.sol.eval.nodes, &self.spec);
        if own != mesh {
            mesh = own;
            problem = self.problem(refs, &mesh);
            let u1 = out.sol.u.clone();
            out = self.solve_on(&problem, u1, last, border, stats)?;
            iterations += out.sol.iterations;
        }
        let Solved {
            sol,
            extrema: ex,
            grad,
            fold: (phi, v, w),
        } = out;
        let point = self.point(&problem, &sol, &ex, phi, stats)?;
        let node = Node {
            s: problem.state(&sol.u),
            period: point.period,
            gamma: point.gamma,
            value: point.parameter_value,
            nodes: sol.eval.nodes.clone(),
            mesh,
            border: (&w / w.norm(), &v / v.norm()),
            tangent: DVector::zeros(7),
            point,
            samples: Vec::new(),
            own_sample: None,
            stop: None,
        };
        Ok(Step {
            rows: rows(&sol.eval.jacobian, &grad),
            u: sol.u,
            iterations,
            of: Fixed { node, refs },
        })
    }

    /// The unit tangent of `step` ([`crate::engine::tangent::tangent`] of its rows), oriented
    /// along `t_prev` (scaled as `step`).
    fn tangent(&self, step: &Step, t_prev: &DVector<f64>) -> Result<DVector<f64>, CorrectorError> {
        crate::engine::tangent::tangent(&step.rows, t_prev).ok_or(CorrectorError::Singular {
            iteration: step.iterations,
            gamma: step.of.node.gamma,
        })
    }

    /// `step` with its unit tangent oriented along `t_prev` (scaled as `step`), as a node.
    fn oriented(&self, step: Step, t_prev: &DVector<f64>) -> Result<Node, CorrectorError> {
        let t = self.tangent(&step, t_prev)?;
        let mut node = step.of.node;
        node.tangent = self.absolute(step.of.refs, &t);
        Ok(node)
    }

    /// The factors of the scaled unknowns with the references `refs` (period, Γ, value):
    /// `x_k = u_k·f_k` in absolute terms `(s, T, Γ, p)` (the problem's own scaling).
    fn factors(&self, (period, gamma, value): (f64, f64, f64)) -> DVector<f64> {
        let s = self.scale;
        DVector::from_column_slice(&[s, s, s, s, period, gamma, value_ref(value)])
    }

    /// The scaled unknowns of absolute `x = (s, T, Γ, p)` with the references `refs`.
    fn scaled(&self, refs: (f64, f64, f64), x: &DVector<f64>) -> DVector<f64> {
        x.component_div(&self.factors(refs))
    }

    /// The absolute `(s, T, Γ, p)` of scaled `u` (or of a scaled direction: the map is
    /// linear) with the references `refs`.
    fn absolute(&self, refs: (f64, f64, f64), u: &DVector<f64>) -> DVector<f64> {
        u.component_mul(&self.factors(refs))
    }
}

/// The reference of a parameter value (itself, or 1 at 0).
fn value_ref(value: f64) -> f64 {
    if value != 0.0 {
        value
    } else {
        1.0
    }
}

impl Node {
    /// `(s, T, Γ, p)` of this node.
    fn x(&self) -> DVector<f64> {
        DVector::from_column_slice(&[
            self.s[0],
            self.s[1],
            self.s[2],
            self.s[3],
            self.period,
            self.gamma,
            self.value,
        ])
    }

    /// The references of a problem around this node.
    fn refs(&self) -> (f64, f64, f64) {
        (self.period, self.gamma, self.value)
    }
}

/// What a run of the curve reports to and asks of its caller: the control of its traces
/// (each accepted fold reported after the samples solved on its step; cancel asked before
/// every step).
struct Run<'r> {
    progress: &'r mut dyn FnMut(&FoldCurveProgress<'_>),
    cancelled: &'r dyn Fn() -> bool,
    points_done: usize,
}

impl Run<'_> {
    fn report(&mut self, latest: &FoldCurvePoint) {
        self.points_done += 1;
        (self.progress)(&FoldCurveProgress {
            points_done: self.points_done,
            latest,
        });
    }
}

impl Control<Node> for &mut Run<'_> {
    fn cancelled(&self) -> bool {
        (self.cancelled)()
    }
    fn observe(&mut self, node: &Node) {
        for sample in &node.samples {
            self.report(sample);
        }
        if node.stop.is_none() {
            self.report(&node.point);
        }
    }
}

/// What the curve is asked for besides its start: the range and the sample values.
#[derive(Clone, Copy)]
struct Wanted<'r> {
    settings: &'r FoldCurveSettings,
    range: (f64, f64),
    samples: &'r [f64],
}

/// One direction of the curve: its nodes in order from the start, the samples on it, its end.
struct Direction {
    nodes: Vec<Node>,
    samples: Vec<FoldCurvePoint>,
    end: FoldCurveEnd,
}

/// One direction of the fold curve as a curve of the engine's loop ([`trace::trace`], the
/// line predictor: each step's mesh is built from the last fold's nodes). Its unknowns are
/// scaled by the last accepted fold's own period, Γ and parameter value, moved to each new
/// fold ([`trace::Curve::rescale`]), so that every step is relative; the fold condition is
/// re-linearised per iterate inside each correction.
struct Tracer<'c, 'a> {
    curve: &'c Curve<'a>,
    wanted: Wanted<'c>,
    /// The last accepted fold (the start first) and the one before it.
    last: Node,
    prev: Option<Node>,
    /// The largest `max|z|` so far.
    largest: f64,
    stats: &'c mut Stats,
}

impl trace::Curve for Tracer<'_, '_> {
    type Solved = Step;
    type Point = Node;
    type Special = ();
    type Failure = CorrectorError;
    type Error = CorrectorError;
    type Bound = FoldCurveEnd;

    /// The fold system from `guess` with `plane`, on the mesh graded from the last fold.
    fn correct(&mut self, guess: DVector<f64>, plane: &Hyperplane) -> Result<Step, CorrectorError> {
        let n = &self.last;
        let refs = n.refs();
        let guess = self.curve.absolute(refs, &guess);
        let reference = (&n.mesh, n.nodes.as_slice());
        self.curve
            .solve(refs, reference, &guess, plane, &n.border, self.stats)
    }

    fn start_failed(&mut self, cause: CorrectorError) -> CorrectorError {
        cause
    }

    /// A step beyond the range lands on its end (solved there with the parameter fixed); if
    /// that fails, the direction ends without the step.
    fn land(
        &mut self,
        _: &DVector<f64>,
        mut solved: Step,
        tangent: DVector<f64>,
        _: (&DVector<f64>, &Hyperplane),
    ) -> (Step, DVector<f64>, Option<FoldCurveEnd>) {
        let (lo, hi) = self.wanted.range;
        let value = solved.of.node.value;
        let bound = match value {
            v if v > hi => hi,
            v if v < lo => lo,
            _ => return (solved, tangent, None),
        };
        solved.of.node.tangent = self.curve.absolute(solved.of.refs, &tangent);
        match self
            .curve
            .at_value(&self.last, &solved.of.node, bound, self.stats)
        {
            Ok((landed, t)) => {
                let end = FoldCurveEnd::RangeEnd {
                    parameter_value: bound,
                };
                (landed, t, Some(end))
            }
            Err(error) => {
                let end = self.failed(error);
                solved.of.node.stop = Some(end.clone());
                (solved, tangent, Some(end))
            }
        }
    }

    /// The accepted fold with its tangent and the samples solved between the last one and it;
    /// a fold beyond the flange's first contact ends the direction at the last one, grazing.
    fn point(&mut self, s: &Step, t: &DVector<f64>, _: f64) -> Result<Node, CorrectorError> {
        let mut node = s.of.node.clone();
        node.tangent = self.curve.absolute(s.of.refs, t);
        if node.stop.is_none() && self.curve.passes_contact(&self.last, &node) {
            node.stop = Some(self.curve.grazing_end(&self.last));
        }
        if node.stop.is_none() {
            if let Err(error) = self.samples_between(&mut node) {
                node.stop = Some(self.failed(error));
            }
        }
        self.largest = self.largest.max(node.point.lateral_amplitude);
        self.prev = Some(std::mem::replace(&mut self.last, node.clone()));
        Ok(node)
    }

    /// A failed follow-up solve, or the Bautin end once the fold orbit has shrunk below
    /// [`FoldCurveSettings::bautin_amplitude`].
    fn bound(&self, node: &Node) -> Option<FoldCurveEnd> {
        if node.stop.is_some() {
            return node.stop.clone();
        }
        let prev = self.prev.as_ref()?;
        let tiny = node.point.lateral_amplitude < self.wanted.settings.bautin_amplitude;
        (tiny && Curve::shrinking(Some(prev), node, self.largest))
            .then(|| self.curve.bautin(prev, node))
    }

    fn detect(&mut self, _: &Node, _: &Node, _: usize) -> Option<()> {
        None
    }

    /// None: the fold system's Newton takes 5 to 7 iterations at any step (its fold condition's
    /// gradient is a difference, good to ~1e-8), so the iteration count says nothing of the
    /// step (with the rule, the steps near the bound (76) shrank to 1e-5 and stayed there).
    fn slow_newton(&self) -> Option<(usize, f64)> {
        None
    }

    /// The references move to the fold just accepted.
    fn rescale(&mut self, s: &Step) -> Option<DVector<f64>> {
        let to = self.curve.factors(self.last.refs());
        Some(self.curve.factors(s.of.refs).component_div(&to))
    }
}

impl Tracer<'_, '_> {
    /// The direction's end when a follow-up solve of the last step failed.
    fn failed(&self, error: CorrectorError) -> FoldCurveEnd {
        FoldCurveEnd::Failed {
            parameter_value: self.last.value,
            error,
        }
    }

    /// The direction's end from the loop's.
    fn end(&self, end: End<FoldCurveEnd, CorrectorError>) -> FoldCurveEnd {
        let parameter_value = self.last.value;
        match end {
            End::Bound(e) => e,
            End::MaxPoints => FoldCurveEnd::MaxPoints { parameter_value },
            End::Cancelled => FoldCurveEnd::Cancelled { parameter_value },
            End::StepTooSmall { cause, .. } => self.gave_up(cause),
            End::SingularTangent => self.gave_up(CorrectorError::Singular {
                iteration: 0,
                gamma: self.last.gamma,
            }),
        }
    }

    /// Where the corrector kept failing: a Bautin point if the fold orbit was shrinking, the
    /// grazing end if it just grazes the flange, else a failure.
    fn gave_up(&self, error: CorrectorError) -> FoldCurveEnd {
        let last = &self.last;
        match &self.prev {
            Some(p) if Curve::shrinking(Some(p), last, self.largest) => self.curve.bautin(p, last),
            _ if self.curve.grazing(last) => self.curve.grazing_end(last),
            _ => self.failed(error),
        }
    }

    /// The samples strictly between the last fold's value and `b`'s, solved with the
    /// parameter fixed and confirmed (into `b.samples`), then `b`'s own if it is at one.
    fn samples_between(&mut self, b: &mut Node) -> Result<(), CorrectorError> {
        let a = &self.last;
        let mut wanted: Vec<f64> = self
            .wanted
            .samples
            .iter()
            .copied()
            .filter(|v| (v - a.value) * (v - b.value) < 0.0)
            .collect();
        // in the order the curve passes them
        wanted.sort_by(|x, y| ((x - a.value).abs()).total_cmp(&(y - a.value).abs()));
        for v in wanted {
            let (n, _) = self.curve.at_value(a, b, v, self.stats)?;
            b.samples.push(self.curve.confirmed(&n.of.node, self.stats));
        }
        if self.wanted.samples.contains(&b.value) {
            b.own_sample = Some(self.curve.confirmed(b, self.stats));
        }
        Ok(())
    }
}

impl Curve<'_> {
    /// Follows the curve from `start` with the parameter moving in the direction of `sign`.
    fn direction(
        &self,
        start: &Node,
        sign: f64,
        wanted: Wanted<'_>,
        run: &mut Run<'_>,
        stats: &mut Stats,
    ) -> Direction {
        let mut node = start.clone();
        if node.tangent[6] * sign < 0.0 {
            node.tangent = -&node.tangent;
        }
        let refs = node.refs();
        let u = self.scaled(refs, &node.x());
        let t = self.scaled(refs, &node.tangent);
        let tangent = &t / t.norm();
        let settings = trace::Settings {
            predictor: trace::Predictor::Line,
            first_step: wanted.settings.initial_step,
            step_cap: wanted.settings.max_step,
            min_step: MIN_STEP,
            // the start is the first point
            max_points: wanted.settings.max_points.saturating_add(1),
        };
        let mut tracer = Tracer {
            curve: self,
            wanted,
            last: node.clone(),
            prev: None,
            largest: node.point.lateral_amplitude,
            stats,
        };
        let start = trace::Start::Accepted {
            points: vec![node],
            u,
            tangent,
        };
        let (mut nodes, end) = match trace::trace(&mut tracer, start, &settings, run) {
            Ok(out) => (out.points, tracer.end(out.end)),
            Err(error) => (Vec::new(), tracer.failed(error)),
        };
        nodes.retain(|n| n.stop.is_none());
        nodes.drain(..nodes.len().min(1));
        let samples = nodes
            .iter_mut()
            .flat_map(|n| {
                std::mem::take(&mut n.samples)
                    .into_iter()
                    .chain(n.own_sample.take())
            })
            .collect();
        Direction {
            nodes,
            samples,
            end,
        }
    }

    /// The start fold: `located` re-solved on the extended system with the parameter fixed at
    /// its value in the base parameters.
    fn start(&self, located: &LocatedPoint, stats: &mut Stats) -> Result<Node, CorrectorError> {
        let o = &located.orbit;
        let value = self.model.get(self.base);
        let s = o.initial_state;
        let x = DVector::from_column_slice(&[s[0], s[1], s[2], s[3], o.period, o.gamma, value]);
        let refs = (o.period, o.gamma, value);
        let problem = self.problem(refs, &o.mesh);
        let ev = problem
            .evaluate(&self.scaled(refs, &x), None, stats)
            .map_err(|source| CorrectorError::Evaluation {
                iteration: 0,
                source,
            })?;
        let singular = CorrectorError::Singular {
            iteration: 0,
            gamma: o.gamma,
        };
        let border = null_vectors(&ev.jacobian).ok_or(singular)?;
        let last = Constraint::fixed(7, 6, value / value_ref(value));
        let mut towards_larger = DVector::zeros(7);
        towards_larger[6] = 1.0;
        let reference = (&o.mesh, o.nodes.as_slice());
        let step = self.solve(refs, reference, &x, &last, &border, stats)?;
        self.oriented(step, &towards_larger)
    }

    /// The fold at parameter value `value` between nodes `a` and `b` (the parameter fixed), and
    /// its unit tangent (scaled as the fold, oriented as the nearer node's).
    fn at_value(
        &self,
        a: &Node,
        b: &Node,
        value: f64,
        stats: &mut Stats,
    ) -> Result<(Step, DVector<f64>), CorrectorError> {
        let x = (value - a.value) / (b.value - a.value);
        let guess = a.x() + (b.x() - a.x()) * x;
        let near = if x < 0.5 { a } else { b };
        // the parameter's reference is the value itself: u_p = 1 gives it exactly
        let refs = (near.period, near.gamma, value);
        let last = Constraint::fixed(7, 6, value / value_ref(value));
        let reference = (&near.mesh, near.nodes.as_slice());
        let step = self.solve(refs, reference, &guess, &last, &near.border, stats)?;
        let t = self.tangent(&step, &self.scaled(refs, &near.tangent))?;
        Ok((step, t))
    }

    /// The fold of `n` (solved with the parameter fixed) solved again with the parameter fixed
    /// on its mesh refined ×1, ×2 and ×4, the speed and period extrapolated with their errors
    /// ([`flange_branch::estimate`]); `n`'s own point, without errors, if a level
    /// fails or the levels do not converge.
    fn confirmed(&self, n: &Node, stats: &mut Stats) -> FoldCurvePoint {
        let refs = (n.period, n.gamma, n.value);
        let last = Constraint::fixed(7, 6, n.value / value_ref(n.value));
        let mut x = n.x();
        let mut levels = [(0.0, 0.0); 3];
        for (i, r) in flange_branch::LEVELS.into_iter().enumerate() {
            let mesh = n.mesh.refined(r);
            let problem = self.problem(refs, &mesh);
            let u0 = self.scaled(refs, &x);
            let Ok(out) = self.solve_on(&problem, u0, &last, &n.border, stats) else {
                return n.point.clone();
            };
            // the accepted iterate's last update applied (its Γ is otherwise up to 1e-9 off,
            // which no refinement removes)
            let u = &out.sol.u + &out.sol.update;
            let speed = problem.params_at(&u).speed_from_gamma(problem.gamma(&u));
            levels[i] = (speed, problem.period(&u));
            x = self.absolute(refs, &u);
        }
        let (Ok(speed), Ok(period)) = (
            flange_branch::estimate(levels.map(|l| l.0)),
            flange_branch::estimate(levels.map(|l| l.1)),
        ) else {
            return n.point.clone();
        };
        let p = self.model.with(self.base, n.value);
        FoldCurvePoint {
            speed: speed.value,
            gamma: p.gamma_from_speed(speed.value),
            period: period.value,
            speed_error: Some(speed.error),
            period_error: Some(period.error),
            ..n.point.clone()
        }
    }

    /// The Bautin end after `prev` and `last` (whose amplitudes fall): `max|z|²` extrapolated
    /// linearly in the parameter to 0, and the Hopf point there.
    fn bautin(&self, prev: &Node, last: &Node) -> FoldCurveEnd {
        let (a1, a2) = (
            prev.point.lateral_amplitude.powi(2),
            last.point.lateral_amplitude.powi(2),
        );
        let value = last.value - a2 * (last.value - prev.value) / (a2 - a1);
        let hopf = hopf::analyse(&self.model.with(self.base, value));
        let (speed, first_lyapunov) = hopf.map_or((f64::NAN, f64::NAN), |h| {
            (h.critical_speed, h.first_lyapunov)
        });
        FoldCurveEnd::Bautin {
            parameter_value: value,
            speed,
            first_lyapunov,
            last_amplitude: last.point.lateral_amplitude,
        }
    }

    /// Whether the fold orbit of `node` just grazes the flange (`max|z|` within 1e-3 of `d`).
    fn grazing(&self, node: &Node) -> bool {
        let f = self.flange(node.value);
        !f.is_none() && (node.point.lateral_amplitude / f.d - 1.0).abs() < 1e-3
    }

    /// Whether the fold orbit passes the flange's first contact from `a` to `b` (`max|z| − d`
    /// changes sign): the fold set by the contact ends where its orbit grazes the flange
    /// (passing the grazing point is left open, `docs/decisions/fold-curve.md`).
    fn passes_contact(&self, a: &Node, b: &Node) -> bool {
        let (fa, fb) = (self.flange(a.value), self.flange(b.value));
        !fa.is_none()
            && !fb.is_none()
            && (a.point.lateral_amplitude - fa.d) * (b.point.lateral_amplitude - fb.d) < 0.0
    }

    /// The grazing end at `node`, with the Hopf point there.
    fn grazing_end(&self, node: &Node) -> FoldCurveEnd {
        let hopf = hopf::analyse(&self.model.with(self.base, node.value));
        let (linear_speed, first_lyapunov) = hopf.map_or((f64::NAN, f64::NAN), |h| {
            (h.critical_speed, h.first_lyapunov)
        });
        FoldCurveEnd::Grazing {
            parameter_value: node.value,
            speed: node.point.speed,
            linear_speed,
            first_lyapunov,
        }
    }

    /// Whether the fold orbit is shrinking towards the equilibrium at `last` (after `prev`).
    fn shrinking(prev: Option<&Node>, last: &Node, largest: f64) -> bool {
        prev.is_some_and(|p| {
            last.point.lateral_amplitude < p.point.lateral_amplitude
                && last.point.lateral_amplitude < 0.1 * largest
        })
    }
}

/// The located folds of the flanged branch at `params`, lowest speed first.
fn located_folds(
    params: &WheelsetParams,
    settings: &FoldCurveSettings,
) -> Result<Vec<LocatedPoint>, FoldCurveError> {
    let h = hopf::analyse(params).map_err(FoldCurveError::Hopf)?;
    let prob = flange_branch::Problem::new(params, &h, settings.base_steps);
    let b = prob
        .branch(&settings.branch)
        .map_err(FoldCurveError::Branch)?;
    let mut folds: Vec<LocatedPoint> = b
        .special_points
        .into_iter()
        .filter(|s| s.kind == SpecialKind::Fold)
        .collect();
    folds.sort_by(|a, b| a.orbit.speed.total_cmp(&b.orbit.speed));
    Ok(folds)
}

/// The located fold to start from: the given one (it must be a fold), or the lowest of the
/// flanged branch at `params`; `value` is the parameter's value there.
fn start_fold(
    params: &WheelsetParams,
    start: FoldStart<'_>,
    settings: &FoldCurveSettings,
    value: f64,
) -> Result<LocatedPoint, FoldCurveError> {
    let none = FoldCurveError::NoFold {
        parameter_value: value,
    };
    match start {
        FoldStart::Located(l) if l.kind == SpecialKind::Fold => Ok(l.clone()),
        FoldStart::Located(_) => Err(none),
        FoldStart::Params => located_folds(params, settings)?
            .into_iter()
            .next()
            .ok_or(none),
    }
}

/// The model parameter called `name`.
fn model_parameter(name: &str) -> Result<ModelParameter, FoldCurveError> {
    ModelParameter::by_name(name).ok_or_else(|| FoldCurveError::UnknownParameter {
        name: name.to_string(),
    })
}

/// The fold of lowest speed of the flanged branch with `parameter` (a
/// [`crate::config::PARAMS`] name) set to `value` in `params`, located one-parameter-wise
/// (Hopf point, flanged branch with [`FoldCurveSettings::branch`] and
/// [`FoldCurveSettings::base_steps`], located fold, confirmed on refined meshes: its speed and
/// period are the estimates): the independent check of the curve.
/// `None` if that branch has no fold.
pub fn fold_at(
    params: &WheelsetParams,
    parameter: &str,
    value: f64,
    settings: &FoldCurveSettings,
) -> Result<Option<FoldCurvePoint>, FoldCurveError> {
    let model = model_parameter(parameter)?;
    let p = model.with(params, value);
    let Some(f) = located_folds(&p, settings)?.into_iter().next() else {
        return Ok(None);
    };
    let o = &f.orbit;
    Ok(Some(FoldCurvePoint {
        parameter_value: value,
        speed: f.speed.value,
        gamma: p.gamma_from_speed(f.speed.value),
        period: f.period.value,
        lateral_amplitude: o.lateral_amplitude,
        lateral_amplitude_m: o.lateral_amplitude_m,
        flange_penetration_m: o.flange_penetration_m,
        yaw_amplitude: o.yaw_amplitude,
        multipliers: o.multipliers,
        fold_test: f.test_function,
        steps: o.steps,
        initial_state: o.initial_state,
        speed_error: Some(f.speed.error),
        period_error: Some(f.period.error),
    }))
}

/// The fold-of-cycles curve in `request.parameter` over `[from, to]` from `start` at `params`
/// (see the module documentation for the system, the ends and the progress and cancel
/// protocol).
pub fn fold_curve(
    params: &WheelsetParams,
    start: FoldStart<'_>,
    request: &FoldCurveRequest<'_>,
    settings: &FoldCurveSettings,
    progress: &mut dyn FnMut(&FoldCurveProgress<'_>),
    cancelled: &dyn Fn() -> bool,
) -> Result<FoldCurve, FoldCurveError> {
    let model = model_parameter(request.parameter)?;
    let (from, to) = (request.from, request.to);
    if !(from.is_finite() && to.is_finite() && from != to) {
        return Err(FoldCurveError::BadRange { from, to });
    }
    let value = model.get(params);
    let range = (from.min(to), from.max(to));
    if !(range.0..=range.1).contains(&value) {
        return Err(FoldCurveError::StartOutsideRange { value, from, to });
    }
    let located = start_fold(params, start, settings, value)?;
    let flange = Flange::from_params(params);
    let curve = Curve {
        base: params,
        model,
        spec: MeshSpec::with_base(settings.base_steps),
        scale: if flange.is_none() { 1.0 } else { flange.d },
    };
    let mut run = Run {
        progress,
        cancelled,
        points_done: 0,
    };
    let wanted = Wanted {
        settings,
        range,
        samples: request.samples,
    };
    let mut stats = Stats::default();
    let start = curve
        .start(&located, &mut stats)
        .map_err(FoldCurveError::Start)?;
    run.report(&start.point);
    // the start at a sample value is a sample: confirmed like the others
    let start_sample = request
        .samples
        .contains(&start.value)
        .then(|| curve.confirmed(&start, &mut stats));
    let towards_from = if from < to { -1.0 } else { 1.0 };
    let a = curve.direction(&start, towards_from, wanted, &mut run, &mut stats);
    let b = curve.direction(&start, -towards_from, wanted, &mut run, &mut stats);
    Ok(assemble(model, (start, start_sample), a, b, stats))
}

/// The curve from its two directions (`a` towards `from`, `b` towards `to`) and its start (with
/// its confirmed point if it is at a sample value).
fn assemble(
    model: ModelParameter,
    (start, start_sample): (Node, Option<FoldCurvePoint>),
    a: Direction,
    b: Direction,
    stats: Stats,
) -> FoldCurve {
    let mut points: Vec<FoldCurvePoint> = a.nodes.into_iter().rev().map(|n| n.point).collect();
    points.push(start.point.clone());
    points.extend(b.nodes.into_iter().map(|n| n.point));
    let mut samples = Vec::new();
    samples.extend(start_sample);
    samples.extend(a.samples);
    samples.extend(b.samples);
    let complete = ![&a.end, &b.end]
        .iter()
        .any(|e| matches!(e, FoldCurveEnd::Cancelled { .. }));
    FoldCurve {
        parameter: model.name().to_string(),
        unit: model.unit(),
        start: start.point,
        points,
        samples,
        ends: vec![a.end, b.end],
        complete,
        stats,
    }
}
