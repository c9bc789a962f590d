//! **Temporary** stand-in for `crate::chart::compute_chart` (branch `chart`, issue 12), with the
//! same shape as `/work/notes/CHART-API.md`, so that the action `~/compute_stability_chart` has
//! real numbers before the two-parameter continuation lands in main. It is deleted once main has
//! `crate::chart`.
//!
//! What it computes, per parameter value (no two-parameter continuation: each value from
//! scratch): the Hopf point ([`hopf::analyse`]: V0, Γ0, T0, l1, criterion (64)) and, where the
//! Hopf point is subcritical, the flanged branch ([`flange_branch::Problem::branch`]) with its
//! located fold, the fold curve's point. Bautin points: where l1 changes sign between two
//! values, located by bisection on l1 (to 1e-12 relative in the parameter); the adapter does
//! not compute l2 (NaN). Progress is reported after every Hopf point and every branch (the
//! branch itself has no step hook, so a cancel waits for the branch under way).

use crate::config::{self, Config, Group, ParamKind};
use crate::flange_branch::{self, SpecialKind};
use crate::hopf;
use crate::model::WheelsetParams;

/// Most chart points one request may ask for.
pub const MAX_CHART_POINTS: usize = 1000;

/// What to chart.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartRequest {
    /// The model parameter varied, by its [`config::PARAMS`] name.
    pub parameter: String,
    /// Range start, in the parameter's own unit.
    pub from: f64,
    /// Range end, in the parameter's own unit.
    pub to: f64,
    /// Chart points (parameter values), 2..=[`MAX_CHART_POINTS`].
    pub points: usize,
    /// Log spacing (`from`, `to` non-zero, of one sign).
    pub log: bool,
}

/// Which part of the chart is being computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChartPhase {
    /// The Hopf curve.
    HopfCurve,
    /// The fold-of-cycles curve.
    FoldCurve,
    /// Finished.
    Done,
}

impl std::fmt::Display for ChartPhase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::HopfCurve => "hopf_curve",
            Self::FoldCurve => "fold_curve",
            Self::Done => "done",
        })
    }
}

/// One row of the chart.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartPoint {
    /// The parameter value (its own unit).
    pub parameter_value: f64,
    /// V0 (m/s).
    pub linear_critical_speed: f64,
    /// The fold speed below V0 (m/s), if there is one.
    pub nonlinear_critical_speed: Option<f64>,
    /// l1 (dimensionless).
    pub first_lyapunov: f64,
    /// `supercritical`, `subcritical_with_fold`, `subcritical_no_fold` or
    /// `subcritical_branch_failed` (the branch could not be continued there).
    pub regime: &'static str,
}

/// Progress of a chart computation.
#[derive(Debug, Clone, Copy)]
pub struct ChartProgress<'a> {
    /// The phase.
    pub phase: ChartPhase,
    /// Chart points done in this phase.
    pub points_done: usize,
    /// Chart points asked for.
    pub points_total: usize,
    /// The latest chart point.
    pub latest: Option<&'a ChartPoint>,
}

/// A point of the Hopf curve.
#[derive(Debug, Clone, PartialEq)]
pub struct HopfCurvePoint {
    /// The parameter value.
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
}

/// A point of the fold-of-cycles curve.
#[derive(Debug, Clone, PartialEq)]
pub struct FoldCurvePoint {
    /// The parameter value.
    pub parameter_value: f64,
    /// Speed of the fold (m/s).
    pub fold_speed: f64,
    /// Period there (s).
    pub period: f64,
    /// max|z| (dimensionless).
    pub lateral_amplitude: f64,
    /// max|y| (m).
    pub lateral_amplitude_m: f64,
    /// max|θ| (rad).
    pub yaw_amplitude: f64,
}

/// A Bautin point.
#[derive(Debug, Clone, PartialEq)]
pub struct BautinPoint {
    /// The parameter value.
    pub parameter_value: f64,
    /// V0 there (m/s).
    pub critical_speed: f64,
    /// l2 (dimensionless); NaN: not computed (this adapter).
    pub second_lyapunov: f64,
}

/// A stability chart.
#[derive(Debug, Clone)]
pub struct Chart {
    /// What was asked.
    pub request: ChartRequest,
    /// The Hopf curve.
    pub hopf_curve: Vec<HopfCurvePoint>,
    /// The fold curve.
    pub fold_curve: Vec<FoldCurvePoint>,
    /// Bautin points.
    pub bautin_points: Vec<BautinPoint>,
    /// Where and why the fold curve ends.
    pub fold_curve_ends: Vec<String>,
    /// The chart rows.
    pub points: Vec<ChartPoint>,
    /// False when cancelled.
    pub complete: bool,
}

/// Why a chart cannot be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum ChartError {
    /// Not a numeric model parameter.
    UnknownParameter {
        /// The name given.
        name: String,
    },
    /// Empty, non-finite or otherwise unusable range.
    BadRange {
        /// Why.
        reason: String,
    },
    /// Too few or too many points.
    TooManyPoints {
        /// Asked for.
        points: usize,
    },
    /// The numerics failed.
    Failed {
        /// Why.
        reason: String,
    },
}

impl std::fmt::Display for ChartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::UnknownParameter { name } => write!(
                f,
                "unknown parameter `{name}`: the chart varies a numeric wheelset parameter ({})",
                chartable().collect::<Vec<_>>().join(", ")
            ),
            Self::BadRange { reason } => f.write_str(reason),
            Self::TooManyPoints { points } => write!(
                f,
                "points = {points}: a chart has 2 to {MAX_CHART_POINTS} points"
            ),
            Self::Failed { reason } => f.write_str(reason),
        }
    }
}

impl std::error::Error for ChartError {}

/// The names of the parameters a chart can vary (the real wheelset parameters).
pub fn chartable() -> impl Iterator<Item = &'static str> {
    config::PARAMS
        .iter()
        .filter(|p| p.group == Group::Wheelset && p.kind == ParamKind::Double)
        .map(|p| p.name)
}

/// Checks `request` against `params` (cheap: for goal acceptance).
pub fn validate_request(params: &WheelsetParams, request: &ChartRequest) -> Result<(), ChartError> {
    let name = request.parameter.as_str();
    if !chartable().any(|n| n == name) {
        return Err(ChartError::UnknownParameter { name: name.into() });
    }
    if !(2..=MAX_CHART_POINTS).contains(&request.points) {
        return Err(ChartError::TooManyPoints {
            points: request.points,
        });
    }
    let (a, b) = (request.from, request.to);
    let bad = |reason: String| Err(ChartError::BadRange { reason });
    if !a.is_finite() || !b.is_finite() {
        return bad(format!(
            "range {a} to {b} of `{name}`: both ends must be finite"
        ));
    }
    if a == b {
        return bad(format!("range {a} to {b} of `{name}` is empty"));
    }
    if request.log && (a * b <= 0.0) {
        return bad(format!(
            "log spacing over {a} to {b} of `{name}`: both ends must be non-zero and of one sign"
        ));
    }
    for v in [a, b] {
        with_value(params, name, v).map_err(|reason| ChartError::BadRange { reason })?;
    }
    Ok(())
}

/// `params` with `name` = `v`, validated as a whole set.
fn with_value(params: &WheelsetParams, name: &str, v: f64) -> Result<WheelsetParams, String> {
    let mut c = Config {
        wheelset: *params,
        ..Config::default()
    };
    c.set(name, v)
        .map_err(|e| format!("`{name}` = {v} in the range: {e}"))?;
    c.wheelset
        .validate_change(&[name])
        .map_err(|e| format!("`{name}` = {v} in the range: {e}"))?;
    Ok(c.wheelset)
}

/// The chart's parameter values.
pub fn values(request: &ChartRequest) -> Vec<f64> {
    let n = request.points.max(2);
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            if i == 0 {
                request.from
            } else if i == n - 1 {
                request.to
            } else if request.log {
                let s = request.from.signum();
                s * ((request.from.abs().ln() * (1.0 - t) + request.to.abs().ln() * t).exp())
            } else {
                request.from + (request.to - request.from) * t
            }
        })
        .collect()
}

/// The chart (see the module documentation); `cancelled()` is asked between points, and a
/// cancel returns what was computed with `complete: false`.
pub fn compute_chart(
    params: &WheelsetParams,
    request: &ChartRequest,
    progress: &mut dyn FnMut(&ChartProgress),
    cancelled: &dyn Fn() -> bool,
) -> Result<Chart, ChartError> {
    validate_request(params, request)?;
    let mut chart = Chart {
        request: request.clone(),
        hopf_curve: vec![],
        fold_curve: vec![],
        bautin_points: vec![],
        fold_curve_ends: vec![],
        points: vec![],
        complete: false,
    };
    let vals = values(request);
    let total = vals.len();
    let mut hopfs = Vec::with_capacity(total);
    for (i, &v) in vals.iter().enumerate() {
        if cancelled() {
            return Ok(chart);
        }
        let p = with_value(params, &request.parameter, v).map_err(fail)?;
        let h = hopf::analyse(&p).map_err(|e| fail(format!("{} = {v}: {e}", request.parameter)))?;
        chart.hopf_curve.push(hopf_point(v, &h));
        hopfs.push((p, h));
        progress(&ChartProgress {
            phase: ChartPhase::HopfCurve,
            points_done: i + 1,
            points_total: total,
            latest: None,
        });
    }
    chart.bautin_points = bautin_points(params, request, &chart.hopf_curve).map_err(fail)?;
    for (i, (p, h)) in hopfs.iter().enumerate() {
        if cancelled() {
            return Ok(chart);
        }
        let row = fold_row(&mut chart, vals[i], p, h);
        chart.points.push(row);
        progress(&ChartProgress {
            phase: ChartPhase::FoldCurve,
            points_done: i + 1,
            points_total: total,
            latest: chart.points.last(),
        });
    }
    let ends = fold_curve_ends(&chart);
    chart.fold_curve_ends.extend(ends);
    chart.complete = true;
    progress(&ChartProgress {
        phase: ChartPhase::Done,
        points_done: total,
        points_total: total,
        latest: chart.points.last(),
    });
    Ok(chart)
}

fn fail(reason: String) -> ChartError {
    ChartError::Failed { reason }
}

fn hopf_point(v: f64, h: &hopf::HopfPoint) -> HopfCurvePoint {
    HopfCurvePoint {
        parameter_value: v,
        critical_speed: h.critical_speed,
        gamma0: h.gamma0,
        period0: h.period0,
        first_lyapunov: h.first_lyapunov,
        criterion_64: h.criterion_64,
    }
}

/// The chart row at `v`; a subcritical Hopf point's branch fold goes on the fold curve.
fn fold_row(chart: &mut Chart, v: f64, p: &WheelsetParams, h: &hopf::HopfPoint) -> ChartPoint {
    let mut row = ChartPoint {
        parameter_value: v,
        linear_critical_speed: h.critical_speed,
        nonlinear_critical_speed: None,
        first_lyapunov: h.first_lyapunov,
        regime: "supercritical",
    };
    if h.supercritical {
        return row;
    }
    let settings = Config::default().branch;
    let prob = flange_branch::Problem::new(p, h, settings.continuation_steps_per_period);
    let b = match prob.branch(&settings) {
        Ok(b) => b,
        Err(e) => {
            // no fold known there: said so, the rest of the chart goes on
            row.regime = "subcritical_branch_failed";
            chart.fold_curve_ends.push(format!(
                "no branch at {} = {v}: {e}",
                chart.request.parameter
            ));
            return row;
        }
    };
    let fold = b
        .special_points
        .iter()
        .filter(|s| s.kind == SpecialKind::Fold && s.orbit.speed < h.critical_speed)
        .min_by(|a, b| a.orbit.speed.total_cmp(&b.orbit.speed));
    row.regime = "subcritical_no_fold";
    if let Some(f) = fold {
        row.regime = "subcritical_with_fold";
        row.nonlinear_critical_speed = Some(f.orbit.speed);
        chart.fold_curve.push(FoldCurvePoint {
            parameter_value: v,
            fold_speed: f.orbit.speed,
            period: f.orbit.period,
            lateral_amplitude: f.orbit.lateral_amplitude,
            lateral_amplitude_m: f.orbit.lateral_amplitude_m,
            yaw_amplitude: f.orbit.yaw_amplitude,
        });
    }
    row
}

/// Bautin points: sign changes of l1 between neighbouring values, bisected.
fn bautin_points(
    params: &WheelsetParams,
    request: &ChartRequest,
    curve: &[HopfCurvePoint],
) -> Result<Vec<BautinPoint>, String> {
    let l1 = |v: f64| -> Result<hopf::HopfPoint, String> {
        let p = with_value(params, &request.parameter, v)?;
        hopf::analyse(&p).map_err(|e| format!("{} = {v}: {e}", request.parameter))
    };
    let mut out = vec![];
    for w in curve.windows(2) {
        let (mut a, mut b) = (w[0].parameter_value, w[1].parameter_value);
        let (mut fa, fb) = (w[0].first_lyapunov, w[1].first_lyapunov);
        if fa * fb >= 0.0 {
            continue;
        }
        let mut h = l1(a)?;
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            h = l1(m)?;
            if (h.first_lyapunov > 0.0) == (fa > 0.0) {
                (a, fa) = (m, h.first_lyapunov);
            } else {
                b = m;
            }
            if (b - a).abs() <= 1e-12 * m.abs().max(f64::MIN_POSITIVE) {
                break;
            }
        }
        out.push(BautinPoint {
            parameter_value: 0.5 * (a + b),
            critical_speed: h.critical_speed,
            second_lyapunov: f64::NAN,
        });
    }
    Ok(out)
}

fn fold_curve_ends(chart: &Chart) -> Vec<String> {
    let mut ends = vec![];
    for b in &chart.bautin_points {
        ends.push(format!(
            "at the Bautin point {} = {} (the fold curve meets the Hopf curve)",
            chart.request.parameter, b.parameter_value
        ));
    }
    if let (Some(first), Some(last)) = (chart.fold_curve.first(), chart.fold_curve.last()) {
        for (v, end) in [
            (first.parameter_value, "start"),
            (last.parameter_value, "end"),
        ] {
            if v == chart.request.from || v == chart.request.to {
                ends.push(format!(
                    "at the range {end} {} = {v}",
                    chart.request.parameter
                ));
            }
        }
    }
    ends
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(parameter: &str, from: f64, to: f64, points: usize, log: bool) -> ChartRequest {
        ChartRequest {
            parameter: parameter.into(),
            from,
            to,
            points,
            log,
        }
    }

    #[test]
    fn bad_requests_are_refused_naming_what_was_given() {
        let p = Config::default().wheelset;
        let e = validate_request(&p, &req("p33", 1.0, 2.0, 5, false)).unwrap_err();
        assert!(e.to_string().contains("`p33`"), "{e}");
        let e = validate_request(&p, &req("epsilon_points", 1.0, 2.0, 5, false)).unwrap_err();
        assert!(matches!(e, ChartError::UnknownParameter { .. }), "{e}");
        let e = validate_request(&p, &req("p3", 1.0, 1.0, 5, false)).unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
        let e = validate_request(&p, &req("p3", 1.0, f64::NAN, 5, false)).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
        let e = validate_request(&p, &req("p3", 1.0, 2.0, 1001, false)).unwrap_err();
        assert!(e.to_string().contains("1001"), "{e}");
        let e = validate_request(&p, &req("p3", -1.0, 2.0, 5, true)).unwrap_err();
        assert!(e.to_string().contains("log"), "{e}");
        let e = validate_request(&p, &req("mass", -1.0, 2.0, 5, false)).unwrap_err();
        assert!(e.to_string().contains("mass"), "{e}");
        validate_request(&p, &req("p3", 100.0, 1e6, 5, true)).unwrap();
    }

    #[test]
    fn log_values_span_the_range() {
        let v = values(&req("p3", 10.0, 1000.0, 3, true));
        assert_eq!(v.len(), 3);
        assert!((v[1] - 100.0).abs() < 1e-9, "{v:?}");
        assert_eq!(v[0], 10.0);
        assert!((v[2] - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn the_bautin_point_of_p3_is_the_papers_bound() {
        // (76): p3 < 311.0145 h3 is where l1 changes sign (the paper's own bound)
        let p = Config::default().wheelset;
        let r = req("p3", 0.5 * 311.0 * p.h3, 2.0 * 311.0 * p.h3, 3, false);
        let mut n = 0;
        let c = compute_chart(&p, &r, &mut |_| n += 1, &|| false);
        // the Hopf curve alone (cancel before the fold phase) is enough here
        let c = c.unwrap();
        assert!(n >= 3);
        assert_eq!(c.bautin_points.len(), 1, "{:?}", c.bautin_points);
        let h = hopf::analyse(&p).unwrap();
        let want = h.p3_bound_ratio * p.h3;
        let got = c.bautin_points[0].parameter_value;
        assert!(
            (got - want).abs() <= 1e-7 * want,
            "Bautin p3 {got}, bound (76) {want}"
        );
    }
}
