//! Periodic orbits of the wheelset: one problem, one corrector, one record.
//!
//! - [`problem`]: the periodic-orbit problem — shooting residual (closure and phase), its exact
//!   Jacobian (monodromy, `∂x/∂T`, the derivatives in the free parameters) and the Floquet
//!   multipliers; the free parameters are a list ([`problem::Parameter`]);
//! - [`corrector`]: Newton's method on it with one convergence rule, the extra equations (one
//!   per free parameter) given by the use;
//! - [`orbit`]: the orbit's record ([`orbit::OrbitSummary`], built in one place), samples,
//!   amplitudes, multipliers;
//! - [`shooting`]: the orbit at a fixed speed (no free parameter).
//!
//! Uses: Weber's Newton variant and the certification of its points, the continuation (Γ
//! free, pseudo-arclength), the orbit at a speed (fixed Γ, and sections of the branch). A
//! curve in two parameters is a further use with two free parameters.

pub mod corrector;
pub mod orbit;
pub mod problem;
pub mod shooting;

pub use corrector::{
    correct, correct_with, Constraint, CorrectorError, EquationError, Equations, Solution,
};
pub use problem::{EvalError, Evaluation, ModelParameter, OrbitProblem, Parameter, ProblemField};
pub use shooting::{orbit_at_state, shoot, solve_orbit, OrbitError, Shot};
