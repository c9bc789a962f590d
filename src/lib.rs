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
//! - [`weber`]: Weber's algorithm, eqs. (30)–(45);
//! - [`orbit`]: orbits, their amplitudes and the orbit at a requested forward speed;
//! - [`continuation`]: the branch past Weber's reach (Newton shooting, pseudo-arclength) with
//!   Floquet multipliers, folds and other special points;
//! - [`simulate`]: direct simulation (time series);
//! - [`parallel`]: independent cases on the free cores.

// Index loops mirror the paper's subscripts in the matrix code; iterator rewrites read worse.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

#[cfg(feature = "cli")]
pub mod cli;
pub mod config;
pub mod continuation;
pub mod figures;
pub mod hopf;
pub mod model;
pub mod ode;
pub mod orbit;
pub mod parallel;
pub mod params_file;
#[cfg(feature = "plot")]
pub mod plot;
#[cfg(feature = "ros")]
pub mod ros;
pub mod simulate;
pub mod weber;
