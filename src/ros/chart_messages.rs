//! Serde mirrors of the stability-chart interfaces of `msg/`: the messages `ChartPoint`,
//! `HopfCurvePoint`, `FoldCurvePoint`, `BautinPoint`, `Chart` and the parts of the action
//! `StabilityChart` (goal, result, feedback), field for field and in the same order (CDR is
//! positional; `tests/msg_layout.rs` checks each against its file). SI units (REP-103).

use super::messages::{cx, Complex, Header, ParamsId};
use crate::chart::{self, CurveEnd, Regime};
use ros2_client::Message;
use serde::{Deserialize, Serialize};

/// `hopf_wheelset_msgs/ChartPoint`: one row of a chart.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "ChartPoint")]
pub struct ChartPoint {
    /// The parameter value (its own unit).
    pub parameter_value: f64,
    /// V0 (m/s).
    pub linear_critical_speed: f64,
    /// The lowest speed with a stable hunting orbit (m/s); NaN: not known.
    pub nonlinear_critical_speed: f64,
    /// l1 (dimensionless).
    pub first_lyapunov: f64,
    /// `supercritical`, `subcritical_with_fold`, `subcritical` or `degenerate`.
    pub regime: String,
    /// Whether the fold curve crosses this value (the `fold_*` fields).
    pub has_fold: bool,
    /// Speed of the fold of cycles here (m/s); NaN: none.
    pub fold_speed_mps: f64,
    /// Period of the orbit at the fold (s); NaN: none.
    pub fold_period_s: f64,
    /// Its max|y| (m); NaN: none.
    pub fold_lateral_amplitude_m: f64,
    /// Its max|θ| (rad); NaN: none.
    pub fold_yaw_amplitude_rad: f64,
    /// Its flange penetration (m); NaN: none.
    pub fold_flange_penetration_m: f64,
    /// Its Floquet multipliers (dimensionless); zeros: none.
    pub fold_multipliers: [Complex; 4],
    /// Bistable range, from (m/s); NaN: none.
    pub bistable_from_mps: f64,
    /// Bistable range, to (m/s); NaN: none.
    pub bistable_to_mps: f64,
    /// The error estimate of `fold_speed_mps` (m/s); NaN: none.
    pub fold_speed_error_mps: f64,
    /// The error estimate of `fold_period_s` (s); NaN: none.
    pub fold_period_error_s: f64,
}
impl Message for ChartPoint {}

impl From<&chart::ChartPoint> for ChartPoint {
    fn from(p: &chart::ChartPoint) -> Self {
        let p = &p.shown();
        let fold = |get: fn(&chart::FoldCurvePoint) -> f64| p.fold.as_ref().map_or(f64::NAN, get);
        Self {
            parameter_value: p.parameter_value,
            linear_critical_speed: p.linear_critical_speed,
            nonlinear_critical_speed: p.nonlinear_critical_speed.unwrap_or(f64::NAN),
            first_lyapunov: p.first_lyapunov,
            regime: match p.regime {
                Regime::Supercritical => "supercritical",
                Regime::SubcriticalWithFold => "subcritical_with_fold",
                Regime::Subcritical => "subcritical",
                Regime::Degenerate => "degenerate",
            }
            .to_string(),
            has_fold: p.fold.is_some(),
            fold_speed_mps: fold(|f| f.speed),
            fold_period_s: fold(|f| f.period),
            fold_lateral_amplitude_m: fold(|f| f.lateral_amplitude_m),
            fold_yaw_amplitude_rad: fold(|f| f.yaw_amplitude),
            fold_flange_penetration_m: fold(|f| f.flange_penetration_m),
            fold_multipliers: p
                .fold
                .as_ref()
                .map_or_else(Default::default, |f| f.multipliers.map(cx)),
            bistable_from_mps: p.bistable_range.map_or(f64::NAN, |r| r[0]),
            bistable_to_mps: p.bistable_range.map_or(f64::NAN, |r| r[1]),
            fold_speed_error_mps: p
                .fold
                .as_ref()
                .and_then(|f| f.speed_error)
                .unwrap_or(f64::NAN),
            fold_period_error_s: p
                .fold
                .as_ref()
                .and_then(|f| f.period_error)
                .unwrap_or(f64::NAN),
        }
    }
}

/// `hopf_wheelset_msgs/HopfCurvePoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "HopfCurvePoint")]
pub struct HopfCurvePoint {
    /// The parameter value (its own unit).
    pub parameter_value: f64,
    /// V0 (m/s).
    pub critical_speed: f64,
    /// Γ0 (s⁻¹).
    pub gamma0: f64,
    /// T0 (s).
    pub period0: f64,
    /// l1 (dimensionless).
    pub first_lyapunov: f64,
    /// The paper's expression (64).
    pub criterion_64: f64,
    /// At one of the chart's sample values.
    pub sample: bool,
}

/// `hopf_wheelset_msgs/FoldCurvePoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "FoldCurvePoint")]
pub struct FoldCurvePoint {
    /// The parameter value (its own unit).
    pub parameter_value: f64,
    /// Speed of the fold (m/s).
    pub fold_speed: f64,
    /// Period of the orbit there (s).
    pub period: f64,
    /// max|z| (dimensionless).
    pub lateral_amplitude: f64,
    /// max|y| (m).
    pub lateral_amplitude_m: f64,
    /// max|θ| (rad).
    pub yaw_amplitude: f64,
    /// Flange penetration (m).
    pub flange_penetration_m: f64,
    /// Floquet multipliers (dimensionless).
    pub multipliers: [Complex; 4],
    /// The error estimate of `fold_speed` (m/s); NaN: not estimated (a point of the curve
    /// between samples).
    pub fold_speed_error: f64,
    /// The error estimate of `period` (s); NaN: not estimated.
    pub period_error: f64,
}

impl From<&chart::FoldCurvePoint> for FoldCurvePoint {
    fn from(f: &chart::FoldCurvePoint) -> Self {
        let f = &f.shown();
        Self {
            parameter_value: f.parameter_value,
            fold_speed: f.speed,
            period: f.period,
            lateral_amplitude: f.lateral_amplitude,
            lateral_amplitude_m: f.lateral_amplitude_m,
            yaw_amplitude: f.yaw_amplitude,
            flange_penetration_m: f.flange_penetration_m,
            multipliers: f.multipliers.map(cx),
            fold_speed_error: f.speed_error.unwrap_or(f64::NAN),
            period_error: f.period_error.unwrap_or(f64::NAN),
        }
    }
}

/// `hopf_wheelset_msgs/BautinPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BautinPoint")]
pub struct BautinPoint {
    /// The parameter value (its own unit).
    pub parameter_value: f64,
    /// V0 there (m/s).
    pub critical_speed: f64,
    /// l2 (dimensionless); NaN: not computed.
    pub second_lyapunov: f64,
}

/// The chart's fields, shared by `Chart` (the latched topic) and `StabilityChart_Result` (the
/// action's result): one list, so the two cannot drift apart.
macro_rules! chart_struct {
    ($name:ident, $ros:literal, $doc:literal) => {
        #[doc = $doc]
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        #[serde(rename = $ros)]
        pub struct $name {
            /// When the chart was finished (or cancelled).
            pub header: Header,
            /// The parameter varied.
            pub parameter: String,
            /// Range start (the parameter's unit).
            pub from_value: f64,
            /// Range end (the parameter's unit).
            pub to_value: f64,
            /// Log spacing.
            pub log_spacing: bool,
            /// The node's parameter revision the chart was computed from.
            pub parameters_revision: u32,
            /// Hash of that parameter set.
            pub parameters_hash: u64,
            /// The Hopf curve (every accepted continuation point).
            pub hopf_curve: Vec<HopfCurvePoint>,
            /// Why the Hopf curve ended.
            pub hopf_curve_end: String,
            /// The fold-of-cycles curve.
            pub fold_curve: Vec<FoldCurvePoint>,
            /// Bautin points.
            pub bautin_points: Vec<BautinPoint>,
            /// Where and why the fold curve ends.
            pub fold_curve_ends: Vec<String>,
            /// The chart rows.
            pub points: Vec<ChartPoint>,
            /// False: cancelled or failed part way.
            pub complete: bool,
            /// What happened.
            pub status_text: String,
            /// Wall-clock time of the computation (s).
            pub compute_time: f64,
        }
        impl Message for $name {}
    };
}

chart_struct!(
    Chart,
    "Chart",
    "`hopf_wheelset_msgs/Chart`: what `~/stability_chart` latches."
);
chart_struct!(
    StabilityChartResult,
    "StabilityChart_Result",
    "`hopf_wheelset_msgs/action/StabilityChart` result: the fields of `Chart`."
);

impl From<Chart> for StabilityChartResult {
    fn from(c: Chart) -> Self {
        Self {
            header: c.header,
            parameter: c.parameter,
            from_value: c.from_value,
            to_value: c.to_value,
            log_spacing: c.log_spacing,
            parameters_revision: c.parameters_revision,
            parameters_hash: c.parameters_hash,
            hopf_curve: c.hopf_curve,
            hopf_curve_end: c.hopf_curve_end,
            fold_curve: c.fold_curve,
            bautin_points: c.bautin_points,
            fold_curve_ends: c.fold_curve_ends,
            points: c.points,
            complete: c.complete,
            status_text: c.status_text,
            compute_time: c.compute_time,
        }
    }
}

impl Chart {
    /// A chart message with no curves (yet): `goal`'s request, `status_text`.
    pub fn empty(goal: &StabilityChartGoal, id: ParamsId, status_text: String) -> Self {
        Self {
            header: Header::now(),
            parameter: goal.parameter.clone(),
            from_value: goal.from_value,
            to_value: goal.to_value,
            log_spacing: goal.log_spacing,
            parameters_revision: id.revision,
            parameters_hash: id.hash,
            status_text,
            ..Default::default()
        }
    }

    /// The message of a computed (possibly partial) chart.
    pub fn from_chart(
        goal: &StabilityChartGoal,
        id: ParamsId,
        c: &chart::Chart,
        status_text: String,
        compute_time: f64,
    ) -> Self {
        Self {
            hopf_curve: c.hopf_curve.iter().map(hopf_point).collect(),
            hopf_curve_end: curve_end(&c.hopf_curve_end),
            fold_curve: c.fold_curve.iter().map(FoldCurvePoint::from).collect(),
            bautin_points: c
                .bautin_points
                .iter()
                .map(|b| BautinPoint {
                    parameter_value: b.parameter_value,
                    critical_speed: b.critical_speed,
                    second_lyapunov: b.second_lyapunov,
                })
                .collect(),
            fold_curve_ends: c.fold_curve_ends.iter().map(ToString::to_string).collect(),
            points: c.points.iter().map(ChartPoint::from).collect(),
            complete: c.complete,
            compute_time,
            ..Self::empty(goal, id, status_text)
        }
    }
}

fn hopf_point(h: &chart::HopfCurvePoint) -> HopfCurvePoint {
    HopfCurvePoint {
        parameter_value: h.parameter_value,
        critical_speed: h.critical_speed,
        gamma0: h.gamma0,
        period0: h.period0,
        first_lyapunov: h.first_lyapunov,
        criterion_64: h.criterion_64,
        sample: h.sample,
    }
}

/// `range_end`, `cancelled`, `invalid at VALUE: why`, `lost at VALUE: why` or
/// `point_cap at VALUE: N points`.
pub fn curve_end(e: &CurveEnd) -> String {
    match e {
        CurveEnd::RangeEnd => "range_end".into(),
        CurveEnd::Cancelled => "cancelled".into(),
        CurveEnd::Invalid { value, error } => format!("invalid at {value}: {error}"),
        CurveEnd::Lost { value, error } => format!("lost at {value}: {error}"),
        CurveEnd::PointCap { value, points } => {
            format!("point_cap at {value}: {points} points")
        }
    }
}

/// `hopf_wheelset_msgs/action/StabilityChart` goal.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "StabilityChart_Goal")]
pub struct StabilityChartGoal {
    /// The model parameter to vary, by name.
    pub parameter: String,
    /// Range start (the parameter's unit).
    pub from_value: f64,
    /// Range end (the parameter's unit).
    pub to_value: f64,
    /// Chart points, 2..=1000.
    pub points: u32,
    /// Log spacing.
    pub log_spacing: bool,
}
impl Message for StabilityChartGoal {}

impl StabilityChartGoal {
    /// The library's request for this goal.
    pub fn request(&self) -> chart::ChartRequest {
        chart::ChartRequest {
            parameter: self.parameter.clone(),
            from: self.from_value,
            to: self.to_value,
            points: usize::try_from(self.points).unwrap_or(usize::MAX),
            log: self.log_spacing,
        }
    }
}

/// `hopf_wheelset_msgs/action/StabilityChart` feedback.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "StabilityChart_Feedback")]
pub struct StabilityChartFeedback {
    /// Chart points computed so far (in the current phase).
    pub points_done: u32,
    /// Chart points asked for.
    pub points_total: u32,
    /// Whether `latest` holds a point.
    pub has_latest: bool,
    /// The latest chart point.
    pub latest: ChartPoint,
    /// `queued`, `hopf_curve`, `fold_curve` or `done`.
    pub phase: String,
}
impl Message for StabilityChartFeedback {}

impl From<&chart::ChartProgress<'_>> for StabilityChartFeedback {
    fn from(p: &chart::ChartProgress<'_>) -> Self {
        let n = |x: usize| u32::try_from(x).unwrap_or(u32::MAX);
        Self {
            points_done: n(p.points_done),
            points_total: n(p.points_total),
            has_latest: p.latest.is_some(),
            latest: p.latest.map(ChartPoint::from).unwrap_or_default(),
            phase: p.phase.to_string(),
        }
    }
}
