//! Branches of periodic orbits from the Hopf point, and the orbit at a speed on them.
//!
//! - [`weber`]: Weber's algorithm, eqs. (30)–(45) of the paper (amplitude ε as parameter);
//! - [`continuation`]: the branch past Weber's reach (pseudo-arclength in Γ, Newton shooting),
//!   with folds and multiplier crossings;
//! - [`at_speed`]: the orbit(s) at a requested forward speed from either branch.
//!
//! All three solve orbits through [`crate::periodic`] (one problem, one corrector, one record).

pub mod at_speed;
pub mod continuation;
pub mod weber;

use crate::config::{BranchSettings, Config};
use crate::model::WheelsetParams;

/// The configuration a branch result carries: `params` and `settings` (the defaults for any
/// other part of `Config`, which the branch does not use).
#[allow(clippy::field_reassign_with_default)]
fn config_of(params: &WheelsetParams, settings: &BranchSettings) -> Config {
    let mut c = Config::default();
    c.wheelset = *params;
    c.branch = *settings;
    c
}
