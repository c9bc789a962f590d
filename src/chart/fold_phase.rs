//! The fold-of-cycles phase of a chart: the fold curve of [`super::fold_curve`] (a
//! two-parameter extended system on the one periodic-orbit problem, not a sweep of branches),
//! started from the flanged branch at a subcritical sample, and the chart rows it sets.

use super::fold_curve::{self, FoldCurveError, FoldCurvePoint, FoldCurveProgress, FoldStart};
use super::hopf_curve::with_value;
use super::{ChartPhase, ChartPoint, ChartProgress, ChartRequest, FoldCurveEnd, Regime};
use crate::config::{Config, ParamSpec};
use crate::model::WheelsetParams;

/// Most subcritical samples tried as the start of the fold curve (each try is one Hopf point
/// and one flanged branch).
const MAX_START_TRIES: usize = 3;

/// What the fold phase produced.
pub(super) struct FoldPhase {
    /// The curve's continuation points (empty without a curve).
    pub points: Vec<FoldCurvePoint>,
    /// Why it ended, or why there is none.
    pub ends: Vec<FoldCurveEnd>,
    /// `false` when cancelled.
    pub complete: bool,
}

/// Sets `row.fold` from `fold` if it is the row's lowest so far; below V0 it is the nonlinear
/// critical speed and opens the bistable range, and a subcritical row becomes
/// [`Regime::SubcriticalWithFold`]. (A fold at or above V0, or on a supercritical row, is
/// recorded in `fold` only: the regime follows l1 and the critical speeds stay V0's.)
pub(super) fn apply_fold(row: &mut ChartPoint, fold: &FoldCurvePoint) {
    if fold.parameter_value != row.parameter_value
        || row.fold.as_ref().is_some_and(|f| f.speed <= fold.speed)
    {
        return;
    }
    row.fold = Some(fold.clone());
    let v0 = row.linear_critical_speed;
    if fold.speed < v0
        && matches!(
            row.regime,
            Regime::Subcritical | Regime::SubcriticalWithFold
        )
    {
        row.nonlinear_critical_speed = Some(fold.speed);
        row.bistable_range = Some([fold.speed, v0]);
        row.regime = Regime::SubcriticalWithFold;
    }
}

/// The subcritical rows to start from, in the order tried: the one nearest the parameter set's
/// own value first (the configuration the parameter file describes), then by distance from it
/// (in `log` for a log chart).
fn start_candidates(rows: &[ChartPoint], own: f64, log: bool) -> Vec<f64> {
    let dist = |v: f64| {
        if log && own > 0.0 {
            (v / own).ln().abs()
        } else {
            (v - own).abs()
        }
    };
    let mut c: Vec<f64> = rows
        .iter()
        .filter(|r| r.regime == Regime::Subcritical && r.first_lyapunov > 0.0)
        .map(|r| r.parameter_value)
        .collect();
    c.sort_by(|a, b| dist(*a).total_cmp(&dist(*b)));
    c.truncate(MAX_START_TRIES);
    c
}

/// The phase's inputs besides the rows.
pub(super) struct Inputs<'a> {
    pub params: &'a WheelsetParams,
    pub spec: &'static ParamSpec,
    pub request: &'a ChartRequest,
    pub settings: &'a fold_curve::FoldCurveSettings,
}

/// Reports one fold-phase progress: `done` rows have a fold so far.
fn report(progress: &mut dyn FnMut(&ChartProgress), rows: &[ChartPoint], latest: Option<usize>) {
    (progress)(&ChartProgress {
        phase: ChartPhase::FoldCurve,
        points_done: rows.iter().filter(|r| r.fold.is_some()).count(),
        points_total: rows.len(),
        latest: latest.map(|i| &rows[i]),
    });
}

/// The fold phase: the curve (from the first subcritical candidate whose flanged branch has a
/// fold) and why it ended; `rows` get their folds as they are solved. Progress once before each
/// start try (the flanged branch locating the start fold is one step) and after every step of
/// the curve; `cancelled()` asked before each try and each step.
pub(super) fn run(
    input: &Inputs<'_>,
    rows: &mut [ChartPoint],
    progress: &mut dyn FnMut(&ChartProgress),
    cancelled: &dyn Fn() -> bool,
) -> FoldPhase {
    let end = |e: FoldCurveEnd, complete| FoldPhase {
        points: Vec::new(),
        ends: vec![e],
        complete,
    };
    let own = input.spec.get(&Config {
        wheelset: *input.params,
        ..Config::default()
    });
    let candidates = start_candidates(rows, own, input.request.log);
    if candidates.is_empty() {
        return end(FoldCurveEnd::NoSubcriticalSample, true);
    }
    let samples: Vec<f64> = rows.iter().map(|r| r.parameter_value).collect();
    let fr = fold_curve::FoldCurveRequest {
        parameter: input.spec.name,
        from: input.request.from,
        to: input.request.to,
        samples: &samples,
    };
    for &value in &candidates {
        report(progress, rows, None);
        if cancelled() {
            return end(FoldCurveEnd::Cancelled, false);
        }
        let start = with_value(input.params, input.spec, value);
        let mut observe = |fp: &FoldCurveProgress<'_>| {
            let i = rows
                .iter()
                .position(|r| r.parameter_value == fp.latest.parameter_value);
            if let Some(i) = i {
                apply_fold(&mut rows[i], fp.latest);
            }
            report(progress, rows, i);
        };
        let curve = fold_curve::fold_curve(
            &start,
            FoldStart::Params,
            &fr,
            input.settings,
            &mut observe,
            cancelled,
        );
        match curve {
            Ok(c) => {
                for f in &c.samples {
                    for row in rows.iter_mut() {
                        apply_fold(row, f);
                    }
                }
                return FoldPhase {
                    points: c.points,
                    ends: c.ends.into_iter().map(FoldCurveEnd::Ended).collect(),
                    complete: c.complete,
                };
            }
            Err(FoldCurveError::NoFold { .. }) => continue,
            Err(error) => {
                let e = FoldCurveEnd::Failed {
                    parameter_value: value,
                    error,
                };
                return end(e, true);
            }
        }
    }
    end(
        FoldCurveEnd::NoFold {
            parameter_values: candidates,
        },
        true,
    )
}
