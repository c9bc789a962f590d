//! Stability charts (issue 12): the linear and nonlinear critical speeds against one model
//! parameter, by two-parameter continuation.
//!
//! - [`hopf_curve`]: the Hopf curve (V0, Γ0, T0, l1, criterion (64)) continued in the parameter,
//!   with its Bautin points (`l1 = 0`) located and their second Lyapunov coefficient;
//! - [`fold_curve`]: the fold of cycles continued in the parameter (a two-parameter extended
//!   system on the one periodic-orbit problem), with where it ends;
//! - [`compute_chart`]: the chart at the requested sample values — both curves, each row with
//!   V0 and, where the chart's fold curve crosses its value, the fold of cycles (speed, period,
//!   amplitudes, multipliers) — with progress and cancel per continuation step (a partial chart
//!   on cancel); [`compute_chart_with`] the same with [`ChartSettings`]; [`validate_request`]:
//!   the cheap checks of a request (for accepting a goal).
//!
//! The regime at a parameter value: **supercritical** (`l1 < 0`: the straight run is stable
//! below V0, hunting above: both critical speeds are V0), **subcritical with a fold**
//! (`l1 > 0` and a fold of cycles below V0: bistable between the fold speed, the nonlinear
//! critical speed, and V0), **subcritical** without a known fold (hunting may start below V0;
//! no nonlinear critical speed is known), **degenerate** (`l1 = 0`, a Bautin point).

pub mod fold_curve;
mod fold_phase;
pub mod hopf_curve;

pub use fold_curve::{FoldCurveError, FoldCurvePoint, FoldCurveSettings};
pub use hopf_curve::{BautinPoint, CurveEnd, HopfCurve, HopfCurvePoint};

use crate::config::{self, Group, ParamError, ParamKind, ParamSpec};
use crate::control::Control;
use crate::hopf::HopfError;
use crate::model::{Readable, WheelsetParams};
use serde::{Serialize, Serializer};
use std::fmt;

/// Most sample points of one chart.
pub const MAX_CHART_POINTS: usize = 1000;
/// Fewest sample points of one chart.
pub const MIN_CHART_POINTS: usize = 2;

/// Serialises a value by its `Display` text (errors in JSON).
pub fn serialize_display<T: fmt::Display, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// What to chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChartRequest {
    /// Any real wheelset parameter by its [`config::PARAMS`] name (`p3`, `h3`, `a`, ...).
    pub parameter: String,
    /// First value of the range (the parameter's unit, see [`config::PARAMS`]).
    pub from: f64,
    /// Last value of the range (the parameter's unit); `to < from` runs downwards.
    pub to: f64,
    /// Sample values reported, `MIN_CHART_POINTS..=MAX_CHART_POINTS`, ends included.
    pub points: usize,
    /// Logarithmic spacing of the samples (requires `from, to > 0`).
    pub log: bool,
}

impl ChartRequest {
    /// The sample values: `from` to `to` evenly spaced (or geometrically with `log`), ends exact.
    pub fn samples(&self) -> Vec<f64> {
        let n = self.points;
        (0..n)
            .map(|j| {
                let t = j as f64 / (n - 1) as f64;
                if j == n - 1 {
                    self.to
                } else if self.log {
                    let ratio = self.to / self.from;
                    if ratio.is_finite() && ratio > 0.0 {
                        self.from * ratio.powf(t)
                    } else {
                        // the ratio over- or underflows (a range like 1e-300 to 1e300):
                        // interpolate the logarithms instead
                        (self.from.ln() + (self.to.ln() - self.from.ln()) * t).exp()
                    }
                } else {
                    let width = self.to - self.from;
                    if width.is_finite() {
                        self.from + width * t
                    } else {
                        // the width overflows (ends near ±f64::MAX): weigh the ends instead
                        self.from * (1.0 - t) + self.to * t
                    }
                }
            })
            .collect()
    }
}

/// The phase a chart computation is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChartPhase {
    /// Continuing the Hopf curve.
    HopfCurve,
    /// Continuing the fold-of-cycles curve.
    FoldCurve,
    /// Finished (or cancelled).
    Done,
}

impl fmt::Display for ChartPhase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::HopfCurve => "hopf_curve",
            Self::FoldCurve => "fold_curve",
            Self::Done => "done",
        })
    }
}

/// The stability regime at one parameter value (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    /// `l1 < 0`, no fold below V0: stable below V0, hunting above.
    Supercritical,
    /// `l1 > 0` and a fold of cycles below V0: bistable between the fold speed and V0.
    SubcriticalWithFold,
    /// `l1 > 0`, no fold of cycles known below V0.
    Subcritical,
    /// `l1 = 0` exactly (a Bautin point).
    Degenerate,
}

/// One row of the chart at a sample value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChartPoint {
    /// The parameter's value (its unit).
    pub parameter_value: f64,
    /// Linear critical speed V0 (m/s).
    pub linear_critical_speed: f64,
    /// Nonlinear critical speed (m/s): the lowest speed with a stable hunting orbit; V0 when
    /// supercritical, the fold speed when a fold of cycles lies below V0, `None` when unknown.
    pub nonlinear_critical_speed: Option<f64>,
    /// `[nonlinear, linear]` (m/s) where both the straight run and hunting are stable.
    pub bistable_range: Option<[f64; 2]>,
    /// First Lyapunov coefficient l1 (dimensionless).
    pub first_lyapunov: f64,
    /// The regime.
    pub regime: Regime,
    /// The fold of cycles at this value (the lowest in speed where the chart's fold curve
    /// crosses it, solved with the parameter fixed): fold speed (m/s), period (s), amplitudes
    /// (`lateral_amplitude_m` in m, `yaw_amplitude` in rad), Floquet multipliers. Below V0 it
    /// is the nonlinear critical speed. `None`: the fold curve does not reach this value (or
    /// was not computed, see [`Chart::fold_curve_ends`]).
    pub fold: Option<FoldCurvePoint>,
}

impl ChartPoint {
    /// The row with its speeds rounded to the digits their errors support: its fold
    /// ([`FoldCurvePoint::shown`]) and the nonlinear critical speed and bistable range it sets,
    /// V0 to 1e-12 relative (the Hopf point's Newton solve).
    pub fn shown(&self) -> ChartPoint {
        use crate::engine::accuracy::{decimals, round_to};
        let v0 = |v: f64| round_to(v, decimals(crate::branch::flange::HOPF_RELATIVE_ERROR * v));
        let fold = self.fold.as_ref().map(FoldCurvePoint::shown);
        let by_fold = |v: f64| match (&self.fold, &fold) {
            (Some(f), Some(g)) if f.speed == v => g.speed,
            _ => v0(v),
        };
        ChartPoint {
            linear_critical_speed: v0(self.linear_critical_speed),
            nonlinear_critical_speed: self.nonlinear_critical_speed.map(by_fold),
            bistable_range: self.bistable_range.map(|[a, b]| [by_fold(a), v0(b)]),
            fold,
            ..self.clone()
        }
    }

    /// The row from the Hopf curve alone (no fold known).
    pub fn from_hopf(pt: &HopfCurvePoint) -> Self {
        let l1 = pt.first_lyapunov;
        let (regime, nonlinear) = if l1 < 0.0 {
            (Regime::Supercritical, Some(pt.critical_speed))
        } else if l1 > 0.0 {
            (Regime::Subcritical, None)
        } else {
            (Regime::Degenerate, Some(pt.critical_speed))
        };
        Self {
            parameter_value: pt.parameter_value,
            linear_critical_speed: pt.critical_speed,
            nonlinear_critical_speed: nonlinear,
            bistable_range: None,
            first_lyapunov: l1,
            regime,
            fold: None,
        }
    }
}

/// Progress of a chart computation, reported at least once per continuation step.
#[derive(Debug, Clone, Copy)]
pub struct ChartProgress<'a> {
    /// Current phase.
    pub phase: ChartPhase,
    /// Sample values done in this phase.
    pub points_done: usize,
    /// Sample values in all.
    pub points_total: usize,
    /// The latest chart row, if one is done.
    pub latest: Option<&'a ChartPoint>,
}

/// Where and why the chart's fold-of-cycles curve ends, or why there is none. `Display` gives
/// the status text (`not_computed: ...`, `ended: ...`, ...); JSON carries that text.
#[derive(Debug, Clone, PartialEq)]
pub enum FoldCurveEnd {
    /// The fold phase was switched off ([`ChartSettings::fold_curve`] `false`): the chart holds
    /// the Hopf curve and the Bautin points only, no nonlinear critical speed on the
    /// subcritical side.
    NotComputed,
    /// One direction of the computed curve ended, for this reason: a Bautin point, the range
    /// end, the fold orbit grazing the flange, the point cap, cancel, a failing corrector.
    Ended(fold_curve::FoldCurveEnd),
    /// No sample is subcritical (`l1 > 0`): no fold of cycles is born from the Hopf curve in
    /// the range.
    NoSubcriticalSample,
    /// The flanged branches at these subcritical sample values (tried as the curve's start)
    /// have no fold of cycles.
    NoFold {
        /// The values tried (the parameter's unit).
        parameter_values: Vec<f64>,
    },
    /// The fold curve could not be started at this sample value.
    Failed {
        /// The value (the parameter's unit).
        parameter_value: f64,
        /// Why.
        error: FoldCurveError,
    },
    /// Cancelled before the fold curve was started.
    Cancelled,
}

impl fmt::Display for FoldCurveEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotComputed => {
                f.write_str("not_computed: the fold phase was switched off for this chart")
            }
            Self::Ended(e) => write!(f, "ended: {e}"),
            Self::NoSubcriticalSample => f.write_str(
                "no_subcritical_sample: l1 < 0 at every sample, no fold of cycles is born in the range",
            ),
            Self::NoFold { parameter_values } => {
                f.write_str("no_fold: no fold of cycles on the computed flanged branch at")?;
                for v in parameter_values {
                    write!(f, " {}", Readable(*v))?;
                }
                Ok(())
            }
            Self::Failed {
                parameter_value,
                error,
            } => write!(
                f,
                "failed: fold curve not started at {}: {error}",
                Readable(*parameter_value)
            ),
            Self::Cancelled => f.write_str("cancelled: before the fold curve was started"),
        }
    }
}

impl Serialize for FoldCurveEnd {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// How a chart is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartSettings {
    /// Run the fold phase (the fold-of-cycles curve) after the Hopf curve; `false`: the Hopf
    /// curve only (fast: no periodic orbits).
    pub fold_curve: bool,
    /// How the fold curve and the flanged branch that locates its start are computed.
    pub fold: FoldCurveSettings,
}

impl ChartSettings {
    /// Both curves, the fold curve and its start branch with `branch` (a parameter file's
    /// continuation settings: `continuation_steps_per_period` as the base mesh).
    pub fn from_branch(branch: &crate::config::BranchSettings) -> Self {
        Self {
            fold_curve: true,
            fold: FoldCurveSettings {
                base_steps: branch.continuation_steps_per_period,
                branch: *branch,
                ..FoldCurveSettings::default()
            },
        }
    }
}

impl Default for ChartSettings {
    fn default() -> Self {
        Self {
            fold_curve: true,
            fold: FoldCurveSettings::default(),
        }
    }
}

/// The chart.
#[derive(Debug, Clone, Serialize)]
pub struct Chart {
    /// What was asked.
    pub request: ChartRequest,
    /// The Hopf curve (every accepted continuation point, samples marked).
    pub hopf_curve: Vec<HopfCurvePoint>,
    /// Why the Hopf curve ended.
    pub hopf_curve_end: CurveEnd,
    /// Bautin points on the Hopf curve.
    pub bautin_points: Vec<BautinPoint>,
    /// The fold-of-cycles curve: every accepted continuation point in order along the curve
    /// (from its end towards `from` to its end towards `to`); empty when none was computed.
    pub fold_curve: Vec<FoldCurvePoint>,
    /// Where and why the fold curve ends (one entry per direction), or why it is missing.
    pub fold_curve_ends: Vec<FoldCurveEnd>,
    /// The chart at the sample values (as many as were reached).
    pub points: Vec<ChartPoint>,
    /// `false` for a partial chart: cancelled, or the Hopf curve ended before the range's
    /// last value ([`Chart::hopf_curve_end`] says where and why).
    pub complete: bool,
    /// The wheelset the chart was computed for (the charted parameter at its own value here;
    /// each row sets it to the row's value); serialised with it.
    pub params: WheelsetParams,
}

impl Chart {
    /// The chart with its speeds rounded to the digits their errors support: each row's fold
    /// ([`FoldCurvePoint::shown`]) and the nonlinear critical speed and bistable range it sets,
    /// V0 to 1e-12 relative (the Hopf point's Newton solve), the curve's points to its mesh.
    /// What the CLI's JSON and CSV and the action's result show.
    pub fn shown(&self) -> Chart {
        Chart {
            fold_curve: self.fold_curve.iter().map(FoldCurvePoint::shown).collect(),
            points: self.points.iter().map(ChartPoint::shown).collect(),
            ..self.clone()
        }
    }
}

/// Why a range is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangeRule {
    /// An end is NaN or infinite.
    NotFinite,
    /// `from == to`: an empty range.
    Empty,
    /// A log range with an end ≤ 0.
    LogNonPositive,
    /// Two neighbouring sample values closer than [`MIN_SAMPLE_SPACING`] relative: the Hopf
    /// curve's steps could not resolve them (a range one or two floating-point steps wide
    /// once made the tracer add points until memory ran out).
    TooNarrow,
    /// The smallest spacing of neighbouring sample values is below [`MIN_SPACING_OF_LARGEST`]
    /// of the largest `|value|`: the Hopf curve's coordinates (the parameter over a power of
    /// two near the largest value) could not represent the first steps (a range from 1e-300 to
    /// 1e300 once made its first step 0 and the tracer halve it forever).
    TooWide,
}

/// Smallest ratio of the smallest spacing of neighbouring chart samples to the largest
/// `|value|` (nondimensional).
pub const MIN_SPACING_OF_LARGEST: f64 = 1e-200;

/// Smallest relative spacing `|v[i+1] − v[i]| / max(|v[i]|, |v[i+1]|)` of neighbouring chart
/// samples (nondimensional).
pub const MIN_SAMPLE_SPACING: f64 = 1e-9;

/// Why a chart could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum ChartError {
    /// No real wheelset parameter of that name.
    UnknownParameter {
        /// The name given.
        name: String,
    },
    /// The range breaks a rule.
    BadRange {
        /// First value given.
        from: f64,
        /// Last value given.
        to: f64,
        /// The rule.
        rule: RangeRule,
    },
    /// More sample values than [`MAX_CHART_POINTS`].
    TooManyPoints {
        /// The number given.
        points: usize,
        /// The limit.
        max: usize,
    },
    /// Fewer sample values than [`MIN_CHART_POINTS`].
    TooFewPoints {
        /// The number given.
        points: usize,
        /// The limit.
        min: usize,
    },
    /// The base parameter set, or the set at an end of the range, breaks a rule of the table.
    Params(ParamError),
    /// No Hopf point at the start of the range.
    Hopf(HopfError),
}

impl fmt::Display for ChartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownParameter { name } => {
                write!(
                    f,
                    "unknown chart parameter `{name}`: must be a real wheelset parameter ("
                )?;
                for (i, s) in chartable().enumerate() {
                    write!(f, "{}{}", if i > 0 { ", " } else { "" }, s.name)?;
                }
                write!(f, ")")
            }
            Self::BadRange { from, to, rule } => {
                let why = match rule {
                    RangeRule::NotFinite => "both ends must be finite numbers",
                    RangeRule::Empty => "the range is empty (from = to)",
                    RangeRule::LogNonPositive => "a log range needs from > 0 and to > 0",
                    RangeRule::TooNarrow => {
                        "neighbouring sample values must differ by at least 1e-9 relative \
                         (fewer points or a wider range)"
                    }
                    RangeRule::TooWide => {
                        "the smallest spacing of neighbouring sample values must be at least \
                         1e-200 of the largest |value| (a narrower range)"
                    }
                };
                write!(
                    f,
                    "chart range from {} to {}: {why}",
                    Readable(*from),
                    Readable(*to)
                )
            }
            Self::TooManyPoints { points, max } => {
                write!(f, "chart points = {points}: at most {max}")
            }
            Self::TooFewPoints { points, min } => {
                write!(f, "chart points = {points}: at least {min}")
            }
            Self::Params(e) => write!(f, "{e}"),
            Self::Hopf(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ChartError {}

/// The parameters a chart can run over: the real wheelset parameters of the table.
pub fn chartable() -> impl Iterator<Item = &'static ParamSpec> {
    config::PARAMS
        .iter()
        .filter(|s| s.group == Group::Wheelset && s.kind == ParamKind::Double)
}

/// Checks a request without computing anything (for accepting a goal): a known parameter, a
/// finite non-empty range (positive ends for a log one), `MIN_CHART_POINTS..=MAX_CHART_POINTS`
/// samples, and a valid parameter set at both ends of the range. Returns the parameter's spec.
pub fn validate_request(
    params: &WheelsetParams,
    request: &ChartRequest,
) -> Result<&'static ParamSpec, ChartError> {
    let spec = chartable()
        .find(|s| s.name == request.parameter)
        .ok_or_else(|| ChartError::UnknownParameter {
            name: request.parameter.clone(),
        })?;
    let (from, to) = (request.from, request.to);
    let bad = |rule| ChartError::BadRange { from, to, rule };
    if !(from.is_finite() && to.is_finite()) {
        return Err(bad(RangeRule::NotFinite));
    }
    if from == to {
        return Err(bad(RangeRule::Empty));
    }
    if request.log && !(from > 0.0 && to > 0.0) {
        return Err(bad(RangeRule::LogNonPositive));
    }
    let resolved =
        |w: &[f64]| (w[1] - w[0]).abs() >= MIN_SAMPLE_SPACING * w[0].abs().max(w[1].abs());
    if request.points >= 2 && request.points <= MAX_CHART_POINTS {
        let samples = request.samples();
        if !samples.windows(2).all(resolved) {
            return Err(bad(RangeRule::TooNarrow));
        }
        let largest = samples.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let spacing = samples
            .windows(2)
            .fold(f64::INFINITY, |m, w| m.min((w[1] - w[0]).abs()));
        if spacing.is_finite() && spacing < MIN_SPACING_OF_LARGEST * largest {
            return Err(bad(RangeRule::TooWide));
        }
    }
    if request.points > MAX_CHART_POINTS {
        return Err(ChartError::TooManyPoints {
            points: request.points,
            max: MAX_CHART_POINTS,
        });
    }
    if request.points < MIN_CHART_POINTS {
        return Err(ChartError::TooFewPoints {
            points: request.points,
            min: MIN_CHART_POINTS,
        });
    }
    params.validate().map_err(ChartError::Params)?;
    for v in [from, to] {
        hopf_curve::with_value(params, spec, v)
            .validate_change(&[spec.name])
            .map_err(ChartError::Params)?;
    }
    Ok(spec)
}

/// The Hopf phase's control: chart rows for the samples, progress per step, cancel.
struct HopfPhase<'a, 'b> {
    progress: &'a mut dyn FnMut(&ChartProgress),
    cancelled: &'b dyn Fn() -> bool,
    rows: Vec<ChartPoint>,
    total: usize,
}

impl Control<HopfCurvePoint> for HopfPhase<'_, '_> {
    fn cancelled(&self) -> bool {
        (self.cancelled)()
    }
    fn observe(&mut self, pt: &HopfCurvePoint) {
        if pt.sample {
            self.rows.push(ChartPoint::from_hopf(pt));
        }
        (self.progress)(&ChartProgress {
            phase: ChartPhase::HopfCurve,
            points_done: self.rows.len(),
            points_total: self.total,
            latest: self.rows.last(),
        });
    }
}

/// Computes the chart of `request` for the parameter set `params` with the default
/// [`ChartSettings`] (both curves); see [`compute_chart_with`].
pub fn compute_chart(
    params: &WheelsetParams,
    request: &ChartRequest,
    progress: &mut dyn FnMut(&ChartProgress),
    cancelled: &dyn Fn() -> bool,
) -> Result<Chart, ChartError> {
    compute_chart_with(
        params,
        request,
        &ChartSettings::default(),
        progress,
        cancelled,
    )
}

/// Computes the chart of `request` for the parameter set `params`: the Hopf curve, then (with
/// [`ChartSettings::fold_curve`]) the fold phase — the fold-of-cycles curve started from the
/// flanged branch at the subcritical sample nearest the set's own value (up to three samples
/// are tried), its folds at the sample values set into the rows.
///
/// Progress is reported at least once per continuation step of either curve through
/// `progress` (phase [`ChartPhase::HopfCurve`], then [`ChartPhase::FoldCurve`], last
/// [`ChartPhase::Done`]); `cancelled()` is asked between steps; on cancel it returns
/// `Ok(Chart { complete: false, .. })` with what was computed so far. Errors: a refused request
/// ([`validate_request`]) or no Hopf point at the first value of the range; a fold curve that
/// cannot be computed is not an error but a [`FoldCurveEnd`] saying why.
pub fn compute_chart_with(
    params: &WheelsetParams,
    request: &ChartRequest,
    settings: &ChartSettings,
    progress: &mut dyn FnMut(&ChartProgress),
    cancelled: &dyn Fn() -> bool,
) -> Result<Chart, ChartError> {
    let spec = validate_request(params, request)?;
    let samples = request.samples();
    let mut phase = HopfPhase {
        progress,
        cancelled,
        rows: Vec::with_capacity(samples.len()),
        total: samples.len(),
    };
    let curve =
        hopf_curve::continue_curve(params, spec, &samples, &mut phase).map_err(ChartError::Hopf)?;
    let HopfPhase {
        progress, mut rows, ..
    } = phase;
    let fold = if curve.end == CurveEnd::Cancelled {
        fold_phase::FoldPhase {
            points: Vec::new(),
            ends: vec![FoldCurveEnd::Cancelled],
            complete: false,
        }
    } else if settings.fold_curve {
        let input = fold_phase::Inputs {
            params,
            spec,
            request,
            settings: &settings.fold,
        };
        fold_phase::run(&input, &mut rows, progress, cancelled)
    } else {
        fold_phase::FoldPhase {
            points: Vec::new(),
            ends: vec![FoldCurveEnd::NotComputed],
            complete: true,
        }
    };
    let reached_end = curve.end == CurveEnd::RangeEnd;
    progress(&ChartProgress {
        phase: ChartPhase::Done,
        points_done: rows.len(),
        points_total: samples.len(),
        latest: rows.last(),
    });
    Ok(Chart {
        request: request.clone(),
        hopf_curve: curve.points,
        hopf_curve_end: curve.end,
        bautin_points: curve.bautin_points,
        fold_curve: fold.points,
        fold_curve_ends: fold.ends,
        points: rows,
        complete: fold.complete && reached_end,
        params: *params,
    })
}
