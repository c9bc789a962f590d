//! One study point: the flanged branch of its parameter set
//! ([`crate::branch::flange::critical_branch`], what `hopf-wheelset critical-speeds` computes)
//! reduced to a row: the critical speeds, the bistable range, the regime at each operating
//! speed, the fold orbit, each value with the digits its error estimate supports (as the
//! `critical-speeds --json` output gives them) and its error; or why the point failed.

use crate::branch::flange::{self, CriticalBranchError, FlangeBranch, SpecialKind};
use crate::config::{Config, ParamError};
use crate::engine::accuracy::{round_error, Estimate};
use crate::hunting::{self, Regime};
use serde::{Deserialize, Serialize};

/// A value and its error estimate, as shown: the value rounded to the digits the error
/// supports, the error rounded up to one significant digit (both in the quantity's unit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shown {
    /// The value.
    pub value: f64,
    /// Its error estimate (≥ 0).
    pub error: f64,
}

impl From<&Estimate> for Shown {
    fn from(e: &Estimate) -> Self {
        Self {
            value: e.shown(),
            error: e.shown_error(),
        }
    }
}

/// The fold of cycles of a point's branch: the located fold with the lowest speed (the one
/// that sets the nonlinear critical speed when a fold sets it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fold {
    /// Its forward speed (m/s).
    pub speed: Shown,
    /// The fold orbit's max|y| (m).
    pub lateral_amplitude_m: Shown,
    /// The fold orbit's period (s).
    pub period: Shown,
}

/// What a point's branch gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// Linear critical speed V0 (m/s), to the Hopf point's digits.
    pub linear: Shown,
    /// Nonlinear critical speed (m/s): the lowest speed with a stable hunting orbit; `None`
    /// when unresolved ([`flange::CriticalSpeeds::nonlinear`]).
    pub nonlinear: Option<f64>,
    /// Its error estimate (m/s), when a located point or the Hopf point sets it.
    pub nonlinear_error: Option<f64>,
    /// What sets it: `hopf`, `fold`, another special kind, `point` (a computed orbit) or
    /// `unresolved`.
    pub nonlinear_from: String,
    /// `[nonlinear, linear]` (m/s) where bistable.
    pub bistable_range: Option<[f64; 2]>,
    /// The regime at each operating speed (`stable`, `bistable`, `hunting`, `unresolved`).
    pub regimes: Vec<String>,
    /// The lowest fold, if the branch has one.
    pub fold: Option<Fold>,
    /// Why the branch ended (`max_speed_ratio`, `max_lateral_amplitude`, …).
    pub end: String,
}

/// Why a point failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointError {
    /// Its parameter set breaks a rule.
    #[error("{0}")]
    Invalid(ParamError),
    /// No Hopf point, or the branch failed.
    #[error("{0}")]
    Branch(CriticalBranchError),
}

/// A point's result or why it failed (the failure as text: it is data of the table).
pub type Outcome = Result<Results, String>;

/// One row of a study's table: the point's index, its varied parameters' values (in
/// [`super::Spec::names`] order, each in its unit) and its outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The point's index in the study.
    pub index: usize,
    /// The varied parameters' values.
    pub values: Vec<f64>,
    /// Its results, or why it failed.
    pub outcome: Outcome,
}

/// Point `index` of `points`: its values, parameter set and outcome (a failure as its text).
pub fn row(points: &super::Points<'_>, index: usize) -> Row {
    let values = points.values(index);
    let outcome =
        evaluate(points.config(&values), points.operating_speeds()).map_err(|e| e.to_string());
    Row {
        index,
        values,
        outcome,
    }
}

/// A regime's name in the table.
pub fn regime_name(r: Regime) -> &'static str {
    match r {
        Regime::Stable => "stable",
        Regime::Bistable => "bistable",
        Regime::Hunting => "hunting",
        Regime::Unresolved => "unresolved",
    }
}

/// The row of the branch `b` at the operating speeds `speeds` (m/s).
pub fn results(b: &FlangeBranch, speeds: &[f64]) -> Results {
    let crit = b.critical_speeds();
    let shown = crit.shown();
    let fold = b
        .special_points
        .iter()
        .filter(|sp| sp.kind == SpecialKind::Fold)
        .min_by(|a, c| a.speed.value.total_cmp(&c.speed.value))
        .map(|sp| Fold {
            speed: Shown::from(&sp.speed),
            lateral_amplitude_m: Shown::from(&sp.lateral_amplitude_m),
            period: Shown::from(&sp.period),
        });
    Results {
        linear: Shown {
            value: shown.linear,
            error: round_error(flange::HOPF_RELATIVE_ERROR * crit.linear),
        },
        nonlinear: shown.nonlinear,
        nonlinear_error: shown.nonlinear_error,
        nonlinear_from: shown.nonlinear_from.clone(),
        bistable_range: shown.bistable_range,
        regimes: speeds
            .iter()
            .map(|&v| regime_name(hunting::regime(v, &crit)).to_string())
            .collect(),
        fold,
        end: b.end.name().to_string(),
    }
}

/// The point with parameter set `cfg` (or the refusal of its set): its branch, reduced to
/// [`Results`] at `speeds` (m/s).
pub fn evaluate(cfg: Result<Config, ParamError>, speeds: &[f64]) -> Result<Results, PointError> {
    let cfg = cfg.map_err(PointError::Invalid)?;
    let b = flange::critical_branch(&cfg, ()).map_err(PointError::Branch)?;
    Ok(results(&b, speeds))
}
