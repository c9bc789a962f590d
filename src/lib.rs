//! # hopf-wheelset
//!
//! Hopf bifurcation (the onset of *hunting*) of a railway wheelset, after R. R. Huilgol,
//! R. Janus, M. A. Lohe and T. W. Sag, "On the application of a numerical algorithm for Hopf
//! bifurcation to the hunting of a wheelset", J. Austral. Math. Soc. Ser. B 25 (1984).
//!
//! The numerical core has no I/O and no ROS:
//! - [`model`]: parameters (eq. 48), validation, the vector field of eq. (50) and its Jacobian;
//! - [`config`]: the full named parameter set (wheelset + algorithm settings);
//! - [`params_file`]: ROS 2 style YAML parameter files;
//! - [`hopf`]: the Hopf point, closed forms (55)–(66) beside the numeric eigen-analysis, and the
//!   first Lyapunov coefficient;
//! - [`ode`]: the stiff integrator (Radau IIA, order 5) used everywhere;
//! - [`periodic`]: the periodic-orbit problem of any model ([`periodic::Family`], a state of
//!   any size: shooting residual, exact Jacobian, free parameters), its Newton corrector, the orbit record, amplitudes and Floquet multipliers;
//! - [`branch`]: Weber's algorithm (eqs. 30–45), the continued branch (pseudo-arclength, folds
//!   and other special points) and the orbit at a requested forward speed on either
//!   (re-exported as [`weber`], [`continuation`]; [`orbit`] is [`periodic::orbit`]);
//! - [`control`]: observing progress and cancelling long computations;
//! - [`engine`]: the pieces every continuation shares (the one root finder);
//! - [`model::flange`]: the flange contact force φ(z) of issue 11 (a force law of the model);
//! - [`model::bogie`]: the Cooperrider bogie (issue 21), the second vehicle model: 14 states,
//!   saturated creep, the flange dead band; [`hopf::bogie`] its linear critical speed,
//!   [`periodic::bogie`] its periodic-orbit family;
//! - [`mesh`]: step meshes that resolve the flange contact, fixed per Newton solve;
//! - [`branch::flange`]: the flanged branch, located folds and multiplier crossings, critical speeds;
//! - [`hunting`]: the hunting state (regime, amplitudes with error bounds) at a live forward speed,
//!   read off a computed branch;
//! - [`chart`]: stability charts: the Hopf curve in one parameter, Bautin points, critical speeds;
//! - [`simulate`]: direct simulation (time series);
//! - [`parallel`]: independent cases on the free cores;
//! - [`study`]: stability studies: the critical speeds over a grid or a sample of parameters,
//!   point by point, deterministic per point (issue 23);
//! - [`test_models`]: models with closed-form periodic orbits (Stuart–Landau, a fold of
//!   cycles), checked through the same problem and corrector.

// Index loops mirror the paper's subscripts in the matrix code; iterator rewrites read worse.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod branch;
pub mod chart;
#[cfg(feature = "cli")]
pub mod cli;
pub mod config;
pub mod control;
pub mod engine;
pub mod figures;
pub mod hopf;
pub mod hunting;
pub mod mesh;
pub mod model;
pub mod ode;
pub mod parallel;
pub mod params_file;
pub mod periodic;
#[cfg(feature = "plot")]
pub mod plot;
#[cfg(feature = "ros")]
pub mod ros;
pub mod simulate;
pub mod study;
pub mod test_models;

pub use branch::{continuation, weber};
pub use periodic::orbit;
