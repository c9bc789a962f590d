//! The periodic-orbit problem of the wheelset: the shooting residual and its exact Jacobian.
//!
//! Unknowns, scaled: `u = (s, T/T_ref, p_1/r_1, …, p_k/r_k)`: the initial state `s` (4), the
//! period `T` (s) and the `k` free parameters ([`Parameter`]), each divided by a reference
//! value so that every column of the Jacobian is of order one. Equations: the closure
//! `x(T; s, p) − s = 0` (4) and the phase condition `s1 = z(0) = 0` (Weber's `eᵀs = 0`), five
//! in all; a use adds `k` equations of its own ([`super::corrector::Constraint`]) to make the
//! system square: none for the orbit at a fixed speed (`k = 0`), the pseudo-arclength condition
//! for a branch in one parameter (`k = 1`, Γ), two for a curve in two parameters.
//!
//! The Jacobian is exact for the discrete Radau flow: `[Φ − I | f(x(T))·T_ref | ∂x/∂p_i·r_i]`
//! over `[eᵀ | 0 | 0]`, with the monodromy `Φ` and the parameter derivatives from the
//! variational equations of the stages ([`crate::ode::integrate_sensitivity_observed`]), so
//! Newton's method converges quadratically and the Floquet multipliers come with it.

use super::orbit::{floquet_multipliers, Amplitudes, Extrema};
use crate::model::{Mat4, State, WheelsetParams};
use crate::ode::{self, OdeError, Sensitivity, Stats, System, Wheelset};
use nalgebra::{DMatrix, DVector, SVector};
use num_complex::Complex64 as C64;
use std::fmt;

/// A parameter of the wheelset that a periodic-orbit problem may leave free.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// The reciprocal speed Γ = f k/(m V) (s⁻¹); index 0 of [`System::dparam`] for the
    /// wheelset.
    Gamma,
}

impl Parameter {
    /// The index of `∂f/∂p` in [`System::dparam`] of [`Wheelset`].
    fn index(self) -> usize {
        match self {
            Parameter::Gamma => 0,
        }
    }

    /// Whether `value` is a value the vector field is defined for (Γ > 0).
    fn admissible(self, value: f64) -> bool {
        match self {
            Parameter::Gamma => value > 0.0,
        }
    }
}

/// One parameter of [`System::dparam`] as the system's only parameter (its `f_param`), so that
/// one sensitivity integration gives its derivative.
struct Selected<'a, S> {
    sys: &'a S,
    which: usize,
}

impl<S: System> System for Selected<'_, S> {
    #[inline]
    fn f(&self, x: &State) -> State {
        self.sys.f(x)
    }
    #[inline]
    fn jac(&self, x: &State) -> Mat4 {
        self.sys.jac(x)
    }
    #[inline]
    fn f_param(&self, x: &State) -> State {
        self.sys.dparam(x, self.which)
    }
}

/// Why a point of the problem could not be evaluated.
#[derive(Debug, Clone, PartialEq)]
pub enum EvalError {
    /// The iterate is not one the orbit is defined for: `T ≤ 0`, a parameter out of its
    /// range, a non-finite state, or the trivial orbit `|s| < 1e-14`.
    OutOfDomain {
        /// Period (s).
        period: f64,
        /// Γ (s⁻¹).
        gamma: f64,
        /// `|s|`.
        state_norm: f64,
    },
    /// The integration over the period failed.
    Integration {
        /// Γ (s⁻¹).
        gamma: f64,
        /// The integrator's error (with the time reached).
        source: OdeError,
    },
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::OutOfDomain {
                period,
                gamma,
                state_norm,
            } => write!(
                f,
                "left the domain (T = {period:e} s, Gamma = {gamma:e} 1/s, |s| = {state_norm:e})"
            ),
            EvalError::Integration { gamma, source } => {
                write!(f, "integration at Gamma = {gamma:.6} 1/s: {source}")
            }
        }
    }
}

impl std::error::Error for EvalError {}

/// The problem's value and exact Jacobian at one point `u`.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// `[x(T) − s; s1]` (5).
    pub g: SVector<f64, 5>,
    /// `∂g/∂u` in the scaled unknowns: 5 rows, `5 + k` columns.
    pub jacobian: DMatrix<f64>,
    /// The monodromy matrix `Φ = ∂x(T)/∂s` of the discrete flow.
    pub monodromy: Mat4,
    /// `f(x(T))`: `∂x(T)/∂T` (unscaled, s⁻¹ per component).
    pub f_end: State,
    /// `∂x(T)/∂p_i` of each free parameter (unscaled).
    pub dparams: Vec<State>,
}

impl Evaluation {
    /// Closure relative to the size of the state, `‖x(T) − s‖/‖s‖`.
    pub fn closure(&self, s: &State) -> f64 {
        self.g.fixed_rows::<4>(0).norm() / s.norm()
    }

    /// The Floquet multipliers (trivial first, then by decreasing modulus).
    pub fn multipliers(&self) -> [C64; 4] {
        floquet_multipliers(&self.monodromy)
    }
}

/// The periodic-orbit problem of the wheelset with `k` free parameters (see the module
/// documentation for the unknowns and equations).
#[derive(Debug, Clone)]
pub struct OrbitProblem<'a> {
    params: &'a WheelsetParams,
    /// Γ (s⁻¹) while it is not free.
    gamma: f64,
    /// The free parameters with their reference values.
    free: Vec<(Parameter, f64)>,
    period_ref: f64,
    steps: usize,
}

impl<'a> OrbitProblem<'a> {
    /// The problem at fixed Γ = `gamma` (s⁻¹), no free parameter, the period scaled by
    /// `period_ref` (s), each period integrated in `steps` Radau steps.
    pub fn new(params: &'a WheelsetParams, gamma: f64, period_ref: f64, steps: usize) -> Self {
        Self {
            params,
            gamma,
            free: Vec::new(),
            period_ref,
            steps,
        }
    }

    /// The same problem with `parameter` free, scaled by `reference`.
    pub fn with_free(mut self, parameter: Parameter, reference: f64) -> Self {
        self.free.push((parameter, reference));
        self
    }

    /// Number of unknowns, `5 + k`.
    pub fn dim(&self) -> usize {
        5 + self.free.len()
    }

    /// Radau steps per period.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The wheelset parameters.
    pub fn params(&self) -> &'a WheelsetParams {
        self.params
    }

    /// The scaled unknowns of the orbit through `s` with period `period` (s) at the free
    /// parameters' `values` (in the order they were freed).
    pub fn unknowns(&self, s: &State, period: f64, values: &[f64]) -> DVector<f64> {
        let mut u = DVector::zeros(self.dim());
        u.rows_mut(0, 4).copy_from(s);
        u[4] = period / self.period_ref;
        for (i, ((_, r), v)) in self.free.iter().zip(values).enumerate() {
            u[5 + i] = v / r;
        }
        u
    }

    /// The initial state of `u`.
    pub fn state(&self, u: &DVector<f64>) -> State {
        State::new(u[0], u[1], u[2], u[3])
    }

    /// The period of `u` (s).
    pub fn period(&self, u: &DVector<f64>) -> f64 {
        u[4] * self.period_ref
    }

    /// Γ at `u` (s⁻¹): the free value if Γ is free, else the problem's.
    pub fn gamma(&self, u: &DVector<f64>) -> f64 {
        self.free
            .iter()
            .position(|(p, _)| *p == Parameter::Gamma)
            .map_or(self.gamma, |i| u[5 + i] * self.free[i].1)
    }

    /// The vector field at the parameters of `u`.
    pub fn system(&self, u: &DVector<f64>) -> Wheelset<'a> {
        Wheelset {
            params: self.params,
            gamma: self.gamma(u),
        }
    }

    fn check_domain(&self, u: &DVector<f64>) -> Result<(), EvalError> {
        let s = self.state(u);
        let period = self.period(u);
        let params_ok = self
            .free
            .iter()
            .enumerate()
            .all(|(i, (p, r))| p.admissible(u[5 + i] * r));
        if period > 0.0 && params_ok && s.iter().all(|v| v.is_finite()) && s.norm() >= 1e-14 {
            Ok(())
        } else {
            Err(EvalError::OutOfDomain {
                period,
                gamma: self.gamma(u),
                state_norm: s.norm(),
            })
        }
    }

    /// The residual and exact Jacobian at `u`, `extrema` (if given) observing the integration
    /// step by step (for the amplitudes of the orbit certified by this evaluation).
    pub fn evaluate(
        &self,
        u: &DVector<f64>,
        extrema: Option<&mut Extrema>,
        stats: &mut Stats,
    ) -> Result<Evaluation, EvalError> {
        self.check_domain(u)?;
        let s = self.state(u);
        let (t, sys) = (self.period(u), self.system(u));
        let fail = |source| EvalError::Integration {
            gamma: sys.gamma,
            source,
        };
        let first = self.free.first().map_or(0, |(p, _)| p.index());
        let main = Selected {
            sys: &sys,
            which: first,
        };
        let (x, d) = match extrema {
            Some(ex) => {
                ex.start(&sys, &s);
                ode::integrate_sensitivity_observed(&main, &s, t, self.steps, stats, |a, b, h| {
                    ex.step(&sys, a, b, h)
                })
            }
            None => ode::integrate_sensitivity(&main, &s, t, self.steps, stats),
        }
        .map_err(fail)?;
        let monodromy: Mat4 = d.fixed_view::<4, 4>(0, 0).into_owned();
        let mut dparams = Vec::with_capacity(self.free.len());
        for (i, (p, _)) in self.free.iter().enumerate() {
            dparams.push(if i == 0 {
                d.column(4).into_owned()
            } else {
                self.parameter_derivative(&sys, &s, t, p.index(), stats)
                    .map_err(fail)?
            });
        }
        let f_end = sys.f(&x);
        let mut g = SVector::<f64, 5>::zeros();
        g.fixed_rows_mut::<4>(0).copy_from(&(x - s));
        g[4] = s[0];
        let mut jacobian = DMatrix::zeros(5, self.dim());
        jacobian
            .view_mut((0, 0), (4, 4))
            .copy_from(&(monodromy - Mat4::identity()));
        jacobian
            .view_mut((0, 4), (4, 1))
            .copy_from(&(f_end * self.period_ref));
        for (i, (dp, (_, r))) in dparams.iter().zip(&self.free).enumerate() {
            jacobian.view_mut((0, 5 + i), (4, 1)).copy_from(&(dp * *r));
        }
        jacobian[(4, 0)] = 1.0;
        Ok(Evaluation {
            g,
            jacobian,
            monodromy,
            f_end,
            dparams,
        })
    }

    /// The evaluation at `u` and the amplitudes of its orbit (extrema refined), from one
    /// integration: how a solved orbit is measured.
    pub fn measure(
        &self,
        u: &DVector<f64>,
        stats: &mut Stats,
    ) -> Result<(Evaluation, Amplitudes), EvalError> {
        let mut ex = Extrema::default();
        let ev = self.evaluate(u, Some(&mut ex), stats)?;
        let sys = self.system(u);
        let amps = ex
            .amplitudes(&sys, stats)
            .map_err(|source| EvalError::Integration {
                gamma: sys.gamma,
                source,
            })?;
        Ok((ev, amps))
    }

    /// `∂x(T)/∂p` of a further free parameter: one more sensitivity integration (the first
    /// free parameter comes with the monodromy's).
    fn parameter_derivative(
        &self,
        sys: &Wheelset<'_>,
        s: &State,
        t: f64,
        which: usize,
        stats: &mut Stats,
    ) -> Result<State, OdeError> {
        let (_, d): (State, Sensitivity) =
            ode::integrate_sensitivity(&Selected { sys, which }, s, t, self.steps, stats)?;
        Ok(d.column(4).into_owned())
    }

    /// `[x(T) − s; s1]` at `u` by one plain integration (no derivatives).
    pub fn residual(
        &self,
        u: &DVector<f64>,
        stats: &mut Stats,
    ) -> Result<SVector<f64, 5>, OdeError> {
        let s = self.state(u);
        let x = ode::integrate(&self.system(u), &s, self.period(u), self.steps, stats)?;
        let mut g = SVector::<f64, 5>::zeros();
        g.fixed_rows_mut::<4>(0).copy_from(&(x - s));
        g[4] = s[0];
        Ok(g)
    }
}
