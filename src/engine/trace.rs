//! The one continuation loop: pseudo-arclength along any curve `F(u) = 0` of `n − 1`
//! equations in `n` unknowns, in the style of argmin's `Executor`: [`trace`] owns the
//! iteration, the observer and cancel ([`Control`]) and the termination ([`End`]); a use says
//! what its curve is ([`Curve`]: how to correct a prediction, what a point is, where it must
//! stop).
//!
//! One step: the step length is capped at [`Settings::step_cap`]`·max(|u|, 1)`; the predictor
//! is the cubic Hermite curve through the last two points with their unit tangents (error
//! `O(step⁴)`), the tangent line when there is one point only; the prediction is corrected on
//! the hyperplane normal to the last tangent through it (or on the curve's own section,
//! [`Curve::section`]: the Hopf curve holds its parameter fixed); the tangent at the new point is
//! [`super::tangent::tangent`] of the curve's Jacobian; the next step is
//! [`super::step::factor`] of the predictor's relative error (at the predictor's order), or
//! half the step after a failed correction, the trace ending below [`Settings::min_step`].
//! The first point is corrected on the use's start hyperplane (for a periodic branch: fixed
//! amplitude), not on an arclength condition. A curve may move its coordinates after each
//! accepted point ([`Curve::rescale`]: the fold curve scales its unknowns by the point's own
//! values).

use super::step::{self, PredictorOrder, SLOW_NEWTON};
use super::tangent::tangent;
use crate::control::Control;
use nalgebra::{DMatrix, DVector};
use std::fmt;

/// Unknowns and tangents (scaled, nondimensional in every use).
pub type V = DVector<f64>;

/// One added linear equation `c·u = value`: the arclength hyperplane, or a use's start or
/// landing condition.
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperplane {
    /// Coefficients on the unknowns.
    pub c: V,
    /// Right-hand side.
    pub value: f64,
}

impl Hyperplane {
    /// `u_index = value`: one unknown held fixed (`dim` unknowns).
    pub fn fixed(dim: usize, index: usize, value: f64) -> Self {
        let mut c = V::zeros(dim);
        c[index] = 1.0;
        Self { c, value }
    }

    /// The hyperplane normal to `normal` through `point`.
    pub fn through(normal: &V, point: &V) -> Self {
        Self {
            c: normal.clone(),
            value: normal.dot(point),
        }
    }
}

/// A corrected point as the loop needs it.
pub trait Corrected {
    /// The converged unknowns.
    fn u(&self) -> &V;
    /// The `(n − 1) × n` Jacobian of the curve's equations at [`Corrected::u`].
    fn rows(&self) -> &DMatrix<f64>;
    /// Corrector iterations used.
    fn iterations(&self) -> usize;
}

/// A corrected point as most uses give it to the loop: the three quantities of [`Corrected`]
/// and the use's own record of the solve.
#[derive(Debug, Clone)]
pub struct Solve<T> {
    /// The converged unknowns.
    pub u: V,
    /// The `(n − 1) × n` Jacobian of the curve's equations at `u`.
    pub rows: DMatrix<f64>,
    /// Corrector iterations used.
    pub iterations: usize,
    /// What the use keeps of the solve.
    pub of: T,
}

impl<T> Corrected for Solve<T> {
    fn u(&self) -> &V {
        &self.u
    }
    fn rows(&self) -> &DMatrix<f64> {
        &self.rows
    }
    fn iterations(&self) -> usize {
        self.iterations
    }
}

/// A curve as the loop follows it.
pub trait Curve {
    /// A corrected point (the unknowns, the Jacobian, and what the use keeps of the solve).
    type Solved: Corrected;
    /// The use's record of an accepted point.
    type Point;
    /// A special point between two accepted points.
    type Special;
    /// Why one correction failed (the step is then halved).
    type Failure;
    /// Why the trace cannot go on at all (its start failed, or a point could not be recorded).
    type Error;
    /// The use's bounds (for a branch: a speed ratio, an amplitude).
    type Bound;

    /// Corrects `guess` on the curve, with `plane` as the added equation.
    fn correct(&mut self, guess: V, plane: &Hyperplane) -> Result<Self::Solved, Self::Failure>;

    /// The error the trace ends with when the start point cannot be corrected.
    fn start_failed(&mut self, cause: Self::Failure) -> Self::Error;

    /// A step that crossed a bound from the point `from` lands on it, if the use can: the
    /// landed point and its tangent, and the bound; otherwise `solved` and `tangent` back and
    /// `None`. The default never lands.
    fn land(
        &mut self,
        from: &V,
        solved: Self::Solved,
        tangent: V,
        (t_prev, plane): (&V, &Hyperplane),
    ) -> (Self::Solved, V, Option<Self::Bound>) {
        let _ = (from, t_prev, plane);
        (solved, tangent, None)
    }

    /// The step's section: the prediction `predicted` (along `direction` from `from`: the unit
    /// tangent; in [`locate`] the chord) and the hyperplane it is corrected on. The default is
    /// the prediction and the hyperplane through it normal to `direction` (arclength). A curve
    /// that is a graph over one unknown may hold that unknown fixed instead (natural
    /// parameter), and end a step on a value it wants reached exactly (the Hopf curve's
    /// samples).
    fn section(&mut self, from: &V, direction: &V, predicted: V) -> (V, Hyperplane) {
        let _ = from;
        let plane = Hyperplane::through(direction, &predicted);
        (predicted, plane)
    }

    /// The slow-corrector rule of the step length ([`super::step::factor`]): by default
    /// [`SLOW_NEWTON`].
    fn slow_newton(&self) -> Option<(usize, f64)> {
        SLOW_NEWTON
    }

    /// New coordinates after the accepted `solved` (its step factor taken): the factors by
    /// which every unknown is multiplied from now on (the loop's point, tangents and its
    /// previous point alike, tangents normalised again), or `None` to keep them (the default).
    /// For a curve whose unknowns are scaled by references it moves to each accepted point
    /// (the fold curve: the point's own period, Γ and parameter value).
    fn rescale(&mut self, solved: &Self::Solved) -> Option<V> {
        let _ = solved;
        None
    }

    /// The record of the accepted `solved`, reached with arclength `step` (0 for the start),
    /// with unit `tangent`.
    fn point(
        &mut self,
        solved: &Self::Solved,
        tangent: &V,
        step: f64,
    ) -> Result<Self::Point, Self::Error>;

    /// A bound the accepted `point` reached, if any: the trace ends with it.
    fn bound(&self, point: &Self::Point) -> Option<Self::Bound>;

    /// A special point between consecutive accepted points `a` and `b` (`b` at `index`).
    fn detect(&mut self, a: &Self::Point, b: &Self::Point, index: usize) -> Option<Self::Special>;
}

/// The predictor of every step after the first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Predictor {
    /// The cubic Hermite curve through the last two points (error `O(step⁴)`), the line
    /// where there is one point only; the step factor at order 4 (2 on the line).
    Hermite,
    /// The tangent line always (error `O(step²)`), the factor by [`PredictorOrder::Line`]:
    /// for curves whose unknowns change discretisation between points (the flanged branch's
    /// meshes), where the cubic through two points on different meshes is no better.
    Line,
}

/// Where a trace starts.
#[derive(Debug, Clone)]
pub enum Start<P> {
    /// Correct `guess` on `plane` (for a periodic branch: fixed amplitude), then continue
    /// along `direction` (unit).
    Correct {
        /// The first point's guess.
        guess: V,
        /// Its added equation.
        plane: Hyperplane,
        /// The orientation of the first tangent.
        direction: V,
    },
    /// Points the use has already accepted (for instance two solved at fixed amplitude),
    /// the last at `u` with unit `tangent`.
    Accepted {
        /// The records, in order.
        points: Vec<P>,
        /// The unknowns of the last one.
        u: V,
        /// Its unit tangent.
        tangent: V,
    },
}

/// The loop's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The predictor.
    pub predictor: Predictor,
    /// The first arclength step.
    pub first_step: f64,
    /// The step is at most `step_cap·max(|u|, 1)` (relative to the size of `u`).
    pub step_cap: f64,
    /// The trace ends when a failed correction halves the step below this (or after
    /// [`MAX_REJECTIONS`] failed corrections in a row, whatever the steps' values).
    pub min_step: f64,
    /// Accepted points at most.
    pub max_points: usize,
}

/// Failed corrections in a row after which a trace ends [`End::StepTooSmall`] whatever
/// [`Settings::min_step`] is: the bound of the halving loop that does not rely on the step's
/// floating-point value (a step of 0, or a `min_step` of 0, once made it halve forever).
pub const MAX_REJECTIONS: usize = 100;

/// Why a trace ended: one type for every curve, the use's bounds as a parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum End<B, F> {
    /// A bound of the use was reached.
    Bound(B),
    /// [`Settings::max_points`] accepted points.
    MaxPoints,
    /// The corrector kept failing down to [`Settings::min_step`]: its last failure, at the
    /// last accepted unknowns.
    StepTooSmall {
        /// The smallest step.
        min_step: f64,
        /// The last accepted point's unknowns.
        at: V,
        /// The last failure.
        cause: F,
    },
    /// The tangent's bordered system was singular (a branch point of the curve).
    SingularTangent,
    /// The control cancelled the trace.
    Cancelled,
}

impl<B: fmt::Display, F: fmt::Display> fmt::Display for End<B, F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Bound(b) => write!(f, "{b}"),
            Self::MaxPoints => f.write_str("max_points"),
            Self::StepTooSmall {
                min_step, cause, ..
            } => write!(
                f,
                "step_too_small (the corrector failed with steps down to {min_step:e}: {cause})"
            ),
            Self::SingularTangent => f.write_str("step_too_small (singular tangent system)"),
            Self::Cancelled => f.write_str("cancelled"),
        }
    }
}

/// A followed curve.
#[derive(Debug, Clone)]
pub struct Trace<P, S, B, F> {
    /// The accepted points in order.
    pub points: Vec<P>,
    /// The special points detected between them.
    pub special: Vec<S>,
    /// Why it ended.
    pub end: End<B, F>,
    /// Predictor–corrector steps tried (accepted and rejected).
    pub steps_tried: usize,
    /// Corrector iterations of the accepted points (and of landings).
    pub iterations: usize,
}

/// The trace of a [`Curve`] `C`.
pub type TraceOf<C> =
    Trace<<C as Curve>::Point, <C as Curve>::Special, <C as Curve>::Bound, <C as Curve>::Failure>;

/// The trace's state between steps.
struct Walker<C: Curve> {
    u: V,
    t_prev: V,
    /// The previous accepted point and its tangent, for the Hermite predictor.
    prev: Option<(V, V)>,
    start: Option<Hyperplane>,
    step: f64,
    /// Failed corrections since the last accepted point.
    rejections: usize,
    points: Vec<C::Point>,
    special: Vec<C::Special>,
    steps_tried: usize,
    iterations: usize,
}

/// What one predictor–corrector step did.
enum Step<B, F> {
    Rejected,
    Accepted(Option<B>),
    End(End<B, F>),
}

/// Follows `curve` from `start`, showing `control` each accepted point and asking it before
/// every step.
pub fn trace<C: Curve>(
    curve: &mut C,
    start: Start<C::Point>,
    settings: &Settings,
    mut control: impl Control<C::Point>,
) -> Result<TraceOf<C>, C::Error> {
    let (u, t_prev, start, points) = match start {
        Start::Correct {
            guess,
            plane,
            direction,
        } => (guess, direction, Some(plane), Vec::new()),
        Start::Accepted { points, u, tangent } => (u, tangent, None, points),
    };
    let mut w = Walker::<C> {
        u,
        t_prev,
        prev: None,
        start,
        step: settings.first_step,
        rejections: 0,
        points,
        special: Vec::new(),
        steps_tried: 0,
        iterations: 0,
    };
    let end = loop {
        if control.cancelled() {
            break End::Cancelled;
        }
        if w.points.len() >= settings.max_points {
            break End::MaxPoints;
        }
        match w.step(curve, settings)? {
            Step::Rejected => {}
            Step::End(end) => break end,
            Step::Accepted(bound) => {
                if let Some(pt) = w.points.last() {
                    control.observe(pt);
                }
                if let Some(b) = bound {
                    break End::Bound(b);
                }
            }
        }
    };
    Ok(Trace {
        points: w.points,
        special: w.special,
        end,
        steps_tried: w.steps_tried,
        iterations: w.iterations,
    })
}

impl<C: Curve> Walker<C> {
    /// The prediction and its hyperplane: the start's, or the curve's section of the step
    /// ([`Curve::section`], by default the arclength one).
    fn predictor(&self, curve: &mut C, kind: Predictor) -> (V, Hyperplane) {
        if let Some(plane) = &self.start {
            return (self.u.clone(), plane.clone());
        }
        let prev = match kind {
            Predictor::Hermite => self.prev.as_ref(),
            Predictor::Line => None,
        };
        let up = predict(&self.u, &self.t_prev, prev, self.step);
        curve.section(&self.u, &self.t_prev, up)
    }

    fn step(
        &mut self,
        curve: &mut C,
        settings: &Settings,
    ) -> Result<Step<C::Bound, C::Failure>, C::Error> {
        self.step = self.step.min(settings.step_cap * self.u.norm().max(1.0));
        let (u_pred, plane) = self.predictor(curve, settings.predictor);
        self.steps_tried += 1;
        let first = self.start.is_some();
        let solved = match curve.correct(u_pred.clone(), &plane) {
            Ok(s) => s,
            Err(e) if first => return Err(curve.start_failed(e)),
            Err(cause) => return Ok(self.reject(cause, settings)),
        };
        self.iterations += solved.iterations();
        let Some(t_new) = tangent(solved.rows(), &self.t_prev) else {
            return Ok(Step::End(End::SingularTangent));
        };
        let (solved, t_new, landed) = if first {
            (solved, t_new, None)
        } else {
            let out = curve.land(&self.u, solved, t_new, (&self.t_prev, &plane));
            if out.2.is_some() {
                self.iterations += out.0.iterations();
            }
            out
        };
        let step = if first { 0.0 } else { self.step };
        let pt = curve.point(&solved, &t_new, step)?;
        if let Some(sp) = self
            .points
            .last()
            .and_then(|last| curve.detect(last, &pt, self.points.len()))
        {
            self.special.push(sp);
        }
        let bound = landed.or_else(|| curve.bound(&pt));
        self.rejections = 0;
        self.points.push(pt);
        self.advance(curve, &solved, u_pred, t_new, settings.predictor);
        Ok(Step::Accepted(bound))
    }

    /// After a failed correction: halve the step, or end below the smallest one.
    fn reject(&mut self, cause: C::Failure, settings: &Settings) -> Step<C::Bound, C::Failure> {
        self.step *= 0.5;
        self.rejections += 1;
        if self.step >= settings.min_step && self.rejections < MAX_REJECTIONS {
            return Step::Rejected;
        }
        Step::End(End::StepTooSmall {
            min_step: settings.min_step,
            at: self.u.clone(),
            cause,
        })
    }

    /// Moves to the accepted `solved` with tangent `t_new`, adapting the step (and the
    /// coordinates, if the curve moves them: [`Curve::rescale`]).
    fn advance(
        &mut self,
        curve: &mut C,
        solved: &C::Solved,
        u_pred: V,
        mut t_new: V,
        kind: Predictor,
    ) {
        let mut v = solved.u().clone();
        if self.start.take().is_none() {
            // the predictor error is O(step^q): q = 4 for the Hermite curve, 2 for the line
            let order = match kind {
                Predictor::Hermite if self.prev.is_some() => PredictorOrder::Root(4.0),
                Predictor::Hermite => PredictorOrder::Root(2.0),
                Predictor::Line => PredictorOrder::Line,
            };
            let dist = (&v - &u_pred).norm() / v.norm();
            self.step *= step::factor(dist, order, solved.iterations(), curve.slow_newton());
        }
        // (the start was corrected on its own hyperplane: no previous point yet)
        if let Some(r) = curve.rescale(solved) {
            let unit = |t: V| &t / t.norm();
            v.component_mul_assign(&r);
            t_new = unit(t_new.component_mul(&r));
            self.u.component_mul_assign(&r);
            self.t_prev = unit(self.t_prev.component_mul(&r));
        }
        let u = std::mem::replace(&mut self.u, v);
        let t_prev = std::mem::replace(&mut self.t_prev, t_new);
        self.prev = (self.points.len() > 1).then_some((u, t_prev));
    }
}

/// The predictor at arclength `step` beyond `u`: the cubic Hermite curve through the previous
/// point and `u` with their unit tangents (error `O(step⁴)`), or the tangent line from `u`
/// when there is no previous point or the step reaches beyond three times the last interval
/// (where the cubic extrapolates worse than the line).
pub fn predict(u: &V, t: &V, prev: Option<&(V, V)>, step: f64) -> V {
    let Some((up, tp)) = prev else {
        return u + t * step;
    };
    let d = (u - up).norm();
    if !(d > 0.0 && step <= 3.0 * d) {
        return u + t * step;
    }
    // parameter s = 0 at the previous point, 1 at u, 1 + step/d at the prediction
    let x = 1.0 + step / d;
    let (x2, x3) = (x * x, x * x * x);
    let h00 = 2.0 * x3 - 3.0 * x2 + 1.0;
    let h10 = x3 - 2.0 * x2 + x;
    let h01 = -2.0 * x3 + 3.0 * x2;
    let h11 = x3 - x2;
    up * h00 + tp * (h10 * d) + u * h01 + t * (h11 * d)
}

/// Locates a zero of the test function `test` between two accepted points `a` and `b` of
/// `curve` (their unknowns and test values of opposite sign) by [`super::roots::illinois`] on
/// sections normal to their chord: the section at `θ ∈ (0, 1)` is the hyperplane through
/// `a + θ(b − a)` normal to `b − a` ([`Curve::section`] with the chord as the direction: a
/// curve with sections of its own uses those), corrected from that interpolation (one fixed
/// discretisation: the curve's own), and `test` is evaluated at the corrected point with its
/// unit tangent oriented along the chord. `Ok(None)` if the values do not bracket a zero; the
/// root's `point` is `None` only if an end was best.
#[allow(clippy::type_complexity)]
pub fn locate<C: Curve>(
    curve: &mut C,
    (a, fa): (&V, f64),
    (b, fb): (&V, f64),
    tol: &super::roots::Tolerances,
    test: impl Fn(&C::Solved, &V) -> f64,
) -> Result<Option<super::roots::Root<Option<C::Solved>>>, C::Failure>
where
    C::Solved: Clone,
{
    use super::roots::{illinois, Sample};
    let chord = b - a;
    let lo = Sample {
        x: 0.0,
        f: fa,
        point: None,
    };
    let hi = Sample {
        x: 1.0,
        f: fb,
        point: None,
    };
    illinois(lo, hi, tol, |theta, _, _| {
        let (at, plane) = curve.section(a, &chord, a + &chord * theta);
        let solved = curve.correct(at, &plane)?;
        let f = match tangent(solved.rows(), &chord) {
            Some(t) => test(&solved, &t),
            None => f64::NAN,
        };
        Ok((f, Some(solved)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit circle `x² + y² = 1`, whose corrector fails after `good` solves.
    struct Circle {
        good: usize,
        corrections: usize,
    }

    impl Curve for Circle {
        type Solved = Solve<()>;
        type Point = V;
        type Special = ();
        type Failure = &'static str;
        type Error = &'static str;
        type Bound = ();

        fn correct(&mut self, guess: V, plane: &Hyperplane) -> Result<Solve<()>, &'static str> {
            self.corrections += 1;
            if self.corrections > self.good {
                return Err("fails");
            }
            // on the circle where the plane cuts it nearest the guess: project radially
            let _ = plane;
            let u = &guess / guess.norm();
            let rows = DMatrix::from_row_slice(1, 2, &[2.0 * u[0], 2.0 * u[1]]);
            Ok(Solve {
                u,
                rows,
                iterations: 1,
                of: (),
            })
        }
        fn start_failed(&mut self, cause: &'static str) -> &'static str {
            cause
        }
        fn point(&mut self, s: &Solve<()>, _: &V, _: f64) -> Result<V, &'static str> {
            Ok(s.u.clone())
        }
        fn bound(&self, _: &V) -> Option<()> {
            None
        }
        fn detect(&mut self, _: &V, _: &V, _: usize) -> Option<()> {
            None
        }
    }

    /// A minimum step of 0 (and a first step of 0) cannot keep the loop halving forever: it
    /// ends after [`MAX_REJECTIONS`] failed corrections in a row (issue 24: a chart range of
    /// 600 decades once made the Hopf curve's first step 0).
    #[test]
    fn failed_corrections_end_the_trace_whatever_the_minimum_step() {
        for first_step in [0.0, 0.1] {
            let mut c = Circle {
                good: 3,
                corrections: 0,
            };
            let settings = Settings {
                predictor: Predictor::Line,
                first_step,
                step_cap: f64::INFINITY,
                min_step: 0.0,
                max_points: 1000,
            };
            let start = Start::Accepted {
                points: vec![V::from_vec(vec![1.0, 0.0])],
                u: V::from_vec(vec![1.0, 0.0]),
                tangent: V::from_vec(vec![0.0, 1.0]),
            };
            let t = trace(&mut c, start, &settings, ()).unwrap();
            assert!(
                matches!(t.end, End::StepTooSmall { cause: "fails", .. }),
                "{:?}",
                t.end
            );
            // 3 accepted points after the start, then MAX_REJECTIONS failures
            assert_eq!(t.points.len(), 4);
            assert_eq!(t.steps_tried, 3 + MAX_REJECTIONS);
        }
    }
}
