//! The periodic orbit(s) at a requested forward speed, from a computed branch — Weber's or the
//! continued one, through [`Source`] — each solved exactly at `Γ = f k/(m V)` (never
//! interpolated from the table): Newton shooting from the bracketing pair of branch points
//! (past a fold there are several), and where shooting alone wanders off near onset, the branch
//! followed between the pair (see [`orbit_between`]), with multipliers, stability and samples.

use super::continuation::{self, ContinuationBranch, EndReason, V};
use super::weber::{Branch, StopInfo};
use crate::config::Config;
use crate::engine::roots::{self, Sample, Tolerances};
use crate::hopf::HopfPoint;
use crate::ode::Stats;
use crate::periodic::corrector::{self, Constraint, CorrectorError};
use crate::periodic::orbit::{Extrema, Orbit, OrbitSummary};
use crate::periodic::shooting::{orbit_at_state, solve_orbit, OrbitError};
use crate::periodic::OrbitProblem;
use std::fmt;

/// A computed branch the orbit at a speed is solved from.
pub trait Source {
    /// The Hopf point the branch starts from (its orbit of zero amplitude).
    fn hopf(&self) -> &HopfPoint;
    /// The parameters and settings the branch was computed for.
    fn config(&self) -> &Config;
    /// The branch's orbits, in order along it.
    fn nodes(&self) -> Vec<&OrbitSummary>;
    /// How far the branch reaches, for the refusal of a speed it does not cover.
    fn coverage(&self) -> Coverage;
}

/// How far a branch reaches, and why it ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Coverage {
    /// Weber's branch: from V0 to its last point, stopped early or not.
    Weber {
        /// V0 (m/s).
        from: f64,
        /// Speed of the last point (m/s); `None` if no point converged.
        to: Option<f64>,
        /// The failed attempt that ended the sweep.
        stopped: Option<StopInfo>,
    },
    /// The continued branch: the range of its speeds (V0 included) and its end.
    Continued {
        /// Lowest speed (m/s).
        lo: f64,
        /// Highest speed (m/s).
        hi: f64,
        /// Why it ended.
        end: EndReason,
    },
}

/// The parts of [`Source`] both branch types have alike: `hopf`, `config`, `points`.
macro_rules! branch_parts {
    () => {
        fn hopf(&self) -> &HopfPoint {
            &self.hopf
        }
        fn config(&self) -> &Config {
            &self.config
        }
        fn nodes(&self) -> Vec<&OrbitSummary> {
            self.points.iter().map(|p| &p.orbit).collect()
        }
    };
}

impl Source for Branch {
    branch_parts!();
    fn coverage(&self) -> Coverage {
        Coverage::Weber {
            from: self.hopf.critical_speed,
            to: self.points.last().map(|p| p.speed),
            stopped: self.stopped.clone(),
        }
    }
}

impl Source for ContinuationBranch {
    branch_parts!();
    fn coverage(&self) -> Coverage {
        // from V0 (the Hopf point starts the branch) to its farthest point
        let v0 = self.hopf.critical_speed;
        let (lo, hi) = self
            .points
            .iter()
            .fold((v0, v0), |(l, u), q| (l.min(q.speed), u.max(q.speed)));
        Coverage::Continued {
            lo,
            hi,
            end: self.end.clone(),
        }
    }
}

/// How following the branch between two points failed to give the orbit.
#[derive(Debug, Clone, PartialEq)]
pub enum Following {
    /// The section at the segment's start did not converge.
    FailedAtStart(CorrectorError),
    /// The section at the segment's end did not converge.
    FailedAtEnd(CorrectorError),
    /// The sections at the two ends did not bracket the speed.
    NoBracket,
    /// A section inside the segment did not converge.
    FailedInside(CorrectorError),
    /// The sections did not reach the speed to 1e-12.
    NotReached,
    /// The section's orbit, re-measured at the requested Γ, does not close to 1e-9.
    DoesNotClose {
        /// Its closure.
        closure: f64,
    },
    /// The section's orbit could not be measured.
    Measure(OrbitError),
}

impl fmt::Display for Following {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::FailedAtStart(e) => write!(f, "failed at its start ({e})"),
            Self::FailedAtEnd(e) => write!(f, "failed at its end ({e})"),
            Self::NoBracket => f.write_str("did not bracket the speed"),
            Self::FailedInside(e) => write!(f, "failed inside the segment ({e})"),
            Self::NotReached => f.write_str("did not reach the speed"),
            Self::DoesNotClose { closure } => write!(
                f,
                "ended on a state that does not close (closure {closure:.1e})"
            ),
            Self::Measure(e) => write!(f, "ended on an orbit that could not be measured ({e})"),
        }
    }
}

/// Why one segment of the branch that brackets the speed gave no orbit.
#[derive(Debug, Clone, PartialEq)]
pub enum SegmentFailure {
    /// Within 1e-8 of V0 the orbit is below what the discrete problem resolves.
    TooCloseToOnset {
        /// Requested speed (m/s).
        speed: f64,
        /// V0 (m/s).
        critical_speed: f64,
        /// The first Lyapunov coefficient's estimate of `max|z|`.
        estimate: f64,
    },
    /// The two branch points coincide.
    Coincident {
        /// Requested speed (m/s).
        speed: f64,
        /// Speeds of the two points (m/s).
        from: f64,
        /// See `from`.
        to: f64,
    },
    /// Neither fixed-speed shooting nor following the branch gave the orbit.
    NotFound {
        /// Requested speed (m/s).
        speed: f64,
        /// Speeds of the two points (m/s).
        from: f64,
        /// See `from`.
        to: f64,
        /// Shooting's failure; `None`: it converged to an orbit off the branch.
        shooting: Option<OrbitError>,
        /// How following the branch failed.
        following: Following,
    },
}

impl fmt::Display for SegmentFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::model::Readable;
        match self {
            Self::TooCloseToOnset {
                speed,
                critical_speed,
                estimate,
            } => write!(
                f,
                "no orbit computed at {} m/s: within 1e-8 of the critical speed V0 = {critical_speed:.9} m/s \
                 the orbit is too small to resolve (first Lyapunov coefficient estimate: max|z| = {estimate:.3e})",
                Readable(*speed)
            ),
            Self::Coincident { speed, from, to } => write!(
                f,
                "no orbit found at {} m/s: the branch points at {from:.6} and {to:.6} m/s coincide",
                Readable(*speed)
            ),
            Self::NotFound {
                speed,
                from,
                to,
                shooting,
                following,
            } => {
                let first = shooting
                    .as_ref()
                    .map_or("an orbit off the branch".to_string(), |e| e.to_string());
                write!(
                    f,
                    "no orbit found at {} m/s between the branch points at {from:.6} and \
                     {to:.6} m/s: fixed-speed shooting gave {first}; following the branch {following}",
                    Readable(*speed)
                )
            }
        }
    }
}

/// Why a request for the orbit at a speed was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum RequestError {
    /// The speed is not a positive finite number.
    Speed {
        /// Requested speed (m/s).
        speed: f64,
    },
    /// A sample count other than 0 or 2 to [`crate::config::limits::MAX_SAMPLES`].
    Samples {
        /// Requested count.
        samples: usize,
    },
    /// At or below V0 on a supercritical branch: the equilibrium is stable.
    BelowCritical {
        /// Requested speed (m/s).
        speed: f64,
        /// V0 (m/s).
        critical_speed: f64,
    },
    /// No segment of the branch brackets the speed.
    NotCovered {
        /// Requested speed (m/s).
        speed: f64,
        /// How far the branch reaches.
        coverage: Coverage,
    },
    /// Segments bracket the speed, but none gave the orbit.
    Failed(Vec<SegmentFailure>),
}

impl fmt::Display for RequestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::config::limits::MAX_SAMPLES;
        use crate::model::Readable;
        match self {
            Self::Speed { speed } => write!(
                f,
                "requested speed {} m/s: must be a positive finite number",
                Readable(*speed)
            ),
            Self::Samples { samples } => write!(
                f,
                "requested {samples} samples: allowed are 0 (none) or 2 to {MAX_SAMPLES}"
            ),
            Self::BelowCritical {
                speed,
                critical_speed,
            } => write!(
                f,
                "no orbit at {} m/s: below the critical speed V0 = {critical_speed:.6} m/s the equilibrium is stable (supercritical Hopf point)",
                Readable(*speed)
            ),
            Self::NotCovered { speed, coverage } => match coverage {
                Coverage::Weber { to: None, .. } => f.write_str(
                    "the branch has no converged points: no orbit is known at any speed",
                ),
                Coverage::Weber {
                    from,
                    to: Some(to),
                    stopped,
                } => {
                    write!(
                        f,
                        "no orbit known at {} m/s: the computed branch covers {from:.6} to {to:.6} m/s",
                        Readable(*speed)
                    )?;
                    match stopped {
                        Some(stop) => write!(f, " ({stop})"),
                        None => Ok(()),
                    }
                }
                Coverage::Continued { lo, hi, end } => write!(
                    f,
                    "no orbit known at {} m/s: the continued branch covers {lo:.6} to {hi:.6} m/s (ended: {end})",
                    Readable(*speed)
                ),
            },
            Self::Failed(failures) => {
                for (i, e) in failures.iter().enumerate() {
                    if i > 0 {
                        f.write_str("; ")?;
                    }
                    write!(f, "{e}")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for RequestError {}

/// Checks an orbit request: a positive finite speed, a sample count of 0 or in
/// `[2, MAX_SAMPLES]`, and a speed on the side of V0 where the Hopf point has orbits.
pub fn check_request(h: &HopfPoint, speed: f64, samples: usize) -> Result<(), RequestError> {
    use crate::config::limits::MAX_SAMPLES;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(RequestError::Speed { speed });
    }
    if samples == 1 || samples > MAX_SAMPLES {
        return Err(RequestError::Samples { samples });
    }
    if h.supercritical && speed <= h.critical_speed {
        return Err(RequestError::BelowCritical {
            speed,
            critical_speed: h.critical_speed,
        });
    }
    Ok(())
}

/// All periodic orbits of `branch` at forward speed `speed` (m/s), each solved exactly at
/// `Γ = f k/(m V)` with the branch's own parameters, with `samples` samples per period (0:
/// none), by increasing max|z| (past a fold the smaller, unstable orbit first: the same order
/// whichever end the branch was followed from, and as the flanged branch's
/// [`crate::branch::flange::Problem::orbits_at_speed`]). Refused with the reason: see
/// [`RequestError`].
pub fn orbits_at_speed(
    branch: &impl Source,
    speed: f64,
    samples: usize,
) -> Result<Vec<Orbit>, RequestError> {
    let (config, h) = (branch.config(), branch.hopf());
    check_request(h, speed, samples)?;
    let gamma = config.wheelset.gamma_from_speed(speed);
    let near = |a: f64| (a - gamma).abs() <= 1e-12 * gamma;
    let pts = branch.nodes();
    let mut out: Vec<Orbit> = Vec::new();
    // why a segment that brackets the speed gave no orbit: reported only if none did (past a
    // fold another segment may have the orbit; at a branch point both neighbours are tried)
    let mut failures = Vec::new();
    // the segments of the branch, the first one from the Hopf point (ε = 0) to its first point
    let segments = pts
        .first()
        .map(|b| (None, *b))
        .into_iter()
        .chain(pts.windows(2).map(|w| (Some(w[0]), w[1])));
    for (a, b) in segments {
        let ga = a.map_or(h.gamma0, |a| a.gamma);
        if !((ga - gamma) * (b.gamma - gamma) <= 0.0 || near(ga) || near(b.gamma)) {
            continue;
        }
        // within 1e-8 of V0 (measured: shooting resolves the orbit at V/V0 − 1 = 1e-8, ε ≈ 1e-4,
        // not at 3e-9) the orbit is below what the discrete problem resolves: say so, with
        // the first Lyapunov coefficient's estimate
        let mu = gamma - h.gamma0;
        if a.is_none() && mu.abs() < 1e-8 * h.gamma0 {
            failures.push(SegmentFailure::TooCloseToOnset {
                speed,
                critical_speed: h.critical_speed,
                estimate: h.lateral_amplitude_per_epsilon * (mu / h.eta0).max(0.0).sqrt(),
            });
            continue;
        }
        match orbit_between(config, h, a, b, (gamma, speed), samples) {
            Ok(o) => {
                if !out.iter().any(|q| {
                    (q.lateral_amplitude - o.lateral_amplitude).abs() <= 1e-8 * o.lateral_amplitude
                }) {
                    out.push(o);
                }
            }
            Err(e) => failures.push(e),
        }
    }
    if out.is_empty() && !failures.is_empty() {
        return Err(RequestError::Failed(failures));
    }
    if out.is_empty() {
        return Err(RequestError::NotCovered {
            speed,
            coverage: branch.coverage(),
        });
    }
    out.sort_by(|a, b| a.lateral_amplitude.total_cmp(&b.lateral_amplitude));
    Ok(out)
}

/// Where `u` lies along the chord from `ua` to `ub`: `(θ, distance from the chord)`, both in
/// units of the chord's length.
fn along_chord(u: &V, ua: &V, ub: &V) -> (f64, f64) {
    let d = ub - ua;
    let len2 = d.norm_squared();
    let theta = (u - ua).dot(&d) / len2;
    let off = (u - ua - &d * theta).norm() / len2.sqrt();
    (theta, off)
}

/// A segment of the branch between `a` (or the Hopf point, `a = None`) and `b`, in the scaled
/// unknowns of the continuation's problem, with the family of sections across it.
struct Segment<'a> {
    pr: OrbitProblem<'a>,
    hopf: bool,
    ua: V,
    ub: V,
    chord: V,
    /// The sections' normal: the chord's direction, or from the Hopf point `(p, 0, 0)`.
    c: V,
    /// ε at `b` (sections of fixed amplitude from the Hopf point).
    eps_b: f64,
}

impl<'a> Segment<'a> {
    fn new(config: &'a Config, h: &HopfPoint, a: Option<&OrbitSummary>, b: &OrbitSummary) -> Self {
        let pr = continuation::problem(&config.wheelset, h, config.branch.steps_per_period);
        let hopf_u = V::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 1.0, 1.0]);
        let ua = a.map_or(hopf_u, |a| continuation::to_u(&pr, a));
        let ub = continuation::to_u(&pr, b);
        let chord = &ub - &ua;
        let (c, eps_b) = match a {
            Some(_) => (&chord / chord.norm(), 0.0),
            None => {
                let mut c = V::zeros(6);
                c.rows_mut(0, 4).copy_from(&h.p);
                let e = c.dot(&ub);
                (c, e)
            }
        };
        Self {
            pr,
            hopf: a.is_none(),
            ua,
            ub,
            chord,
            c,
            eps_b,
        }
    }

    /// The value `c·u` of the section at `x ∈ [0, 1]` (from a to b).
    fn value(&self, x: f64) -> f64 {
        if self.hopf {
            self.eps_b * x.max(0.0).sqrt()
        } else {
            self.c.dot(&(&self.ua + &self.chord * x))
        }
    }

    /// A starting point on the section at `x` between the solved sections `lo` and `hi`.
    fn start(&self, x: f64, (xlo, lo): (f64, &V), (xhi, hi): (f64, &V)) -> V {
        if !self.hopf {
            return lo + (hi - lo) * ((x - xlo) / (xhi - xlo));
        }
        // Γ − Γ0 and T − T0 grow like ε², the state like ε
        let ub = &self.ub;
        let mut u = ub * x.max(0.0).sqrt();
        u[4] = 1.0 + (ub[4] - 1.0) * x;
        u[5] = 1.0 + (ub[5] - 1.0) * x;
        u
    }

    /// The orbit on the section at `x` from `from`, with the corrector's last update applied
    /// (the corrector returns the point its certifying evaluation was made at, one update short
    /// of its best accuracy).
    fn section(
        &self,
        x: f64,
        from: &V,
        extrema: &mut Extrema,
        stats: &mut Stats,
    ) -> Result<V, CorrectorError> {
        let constraint = Constraint {
            c: self.c.clone(),
            value: self.value(x),
        };
        let sol = corrector::correct(
            &self.pr,
            from.clone(),
            &[constraint],
            continuation::MAX_ITERATIONS,
            Some(extrema),
            stats,
        )?;
        Ok(sol.u + sol.update)
    }
}

/// The orbit at `(gamma, speed)` (s⁻¹, m/s) between the neighbouring branch points `a` and
/// `b`, or between the Hopf point itself (`a = None`, the orbit of zero amplitude at Γ0) and
/// the first point `b`.
///
/// First Newton shooting at fixed Γ from the interpolation of the two ends (near the Hopf point
/// with `s ∝ √(Γ − Γ0)`): one solve, enough almost everywhere. Near onset that problem is
/// ill-conditioned (the non-trivial multiplier is within 1e-5 of 1): Newton can wander off, on
/// unstable (subcritical) branches even to the trivial solution, or stall at its round-off;
/// so its answer is kept only if it lies on the segment. Otherwise the branch itself is
/// followed between the ends, on sections of it (hyperplanes normal to the chord, or from the
/// Hopf point sections of fixed ε), to the section at the requested Γ.
pub fn orbit_between(
    config: &Config,
    h: &HopfPoint,
    a: Option<&OrbitSummary>,
    b: &OrbitSummary,
    (gamma, speed): (f64, f64),
    samples: usize,
) -> Result<Orbit, SegmentFailure> {
    let seg = Segment::new(config, h, a, b);
    let from = a.map_or(h.critical_speed, |a| a.speed);
    if seg.chord.norm() == 0.0 || seg.chord.norm().is_nan() {
        return Err(SegmentFailure::Coincident {
            speed,
            from,
            to: b.speed,
        });
    }
    let x0 = match a {
        Some(a) => (gamma - a.gamma) / (b.gamma - a.gamma),
        None => (gamma / h.gamma0 - 1.0) / (seg.ub[5] - 1.0),
    }
    .clamp(0.0, 1.0);
    // equal Γ at both ends (a turning point between them): start halfway
    let x0 = if x0.is_finite() { x0 } else { 0.5 };
    let guess = seg.start(x0, (0.0, &seg.ua), (1.0, &seg.ub));
    let first = solve_orbit(
        config,
        h,
        gamma,
        speed,
        &seg.pr.state(&guess),
        seg.pr.period(&guess),
        samples,
    );
    let shooting = match first {
        Ok(o) => {
            let (theta, off) = along_chord(&continuation::to_u(&seg.pr, &o), &seg.ua, &seg.ub);
            if (-0.25..=1.25).contains(&theta) && off <= 0.25 {
                return Ok(o);
            }
            None
        }
        Err(e) => Some(e),
    };
    follow_branch(config, h, &seg, (gamma, speed), samples).map_err(|following| {
        SegmentFailure::NotFound {
            speed,
            from,
            to: b.speed,
            shooting,
            following,
        }
    })
}

/// The orbit at `(gamma, speed)` found by following the branch between the ends of `seg`, on
/// sections of it that keep the continuation's corrector well conditioned: hyperplanes normal
/// to the chord `a`–`b`, or from the Hopf point sections of fixed amplitude `ε = pᵀs` (as in
/// Weber's algorithm), with the section found by the Illinois method so that `Γ = gamma` to
/// 1e-14; that orbit is the answer (its closure measured again at the requested Γ, where it
/// must close as a shooting answer must, to 1e-9).
fn follow_branch(
    config: &Config,
    h: &HopfPoint,
    seg: &Segment<'_>,
    (gamma, speed): (f64, f64),
    samples: usize,
) -> Result<Orbit, Following> {
    let target = gamma / h.gamma0;
    let mut extrema = Extrema::default();
    let mut stats = Stats::default();
    let finish = |u: &V| -> Result<Orbit, Following> {
        let s = seg.pr.state(u);
        let o = orbit_at_state(config, h, gamma, speed, &s, seg.pr.period(u), samples)
            .map_err(Following::Measure)?;
        if o.residual.is_nan() || o.residual > 1e-9 {
            return Err(Following::DoesNotClose {
                closure: o.residual,
            });
        }
        Ok(o)
    };
    // the Hopf point needs no solve (and has none but the trivial one)
    let lo = if seg.hopf {
        seg.ua.clone()
    } else {
        seg.section(0.0, &seg.ua, &mut extrema, &mut stats)
            .map_err(Following::FailedAtStart)?
    };
    let hi = seg
        .section(1.0, &seg.ub, &mut extrema, &mut stats)
        .map_err(Following::FailedAtEnd)?;
    let (lo, hi) = (
        Sample {
            x: 0.0,
            f: lo[5] - target,
            point: lo,
        },
        Sample {
            x: 1.0,
            f: hi[5] - target,
            point: hi,
        },
    );
    // an end already at the speed (to the tolerance below) is the answer, on whichever side of
    // it the re-corrected end landed
    let at_end = [&lo, &hi]
        .into_iter()
        .find(|s| s.f.abs() <= 1e-12 * target && s.point.rows(0, 4).norm() > 0.0);
    if let Some(s) = at_end {
        return finish(&s.point);
    }
    // Γ to 1e-14, or as close as the sections resolve (near onset α' ≈ −3.6e-8 makes Γ weakly
    // determined by the orbit)
    let tol = Tolerances {
        f: 1e-14 * target,
        x: 1e-15,
        max_iterations: 60,
    };
    let root = roots::illinois(lo, hi, &tol, |x, lo, hi| {
        let u = seg
            .section(
                x,
                &seg.start(x, (lo.x, &lo.point), (hi.x, &hi.point)),
                &mut extrema,
                &mut stats,
            )
            .map_err(Following::FailedInside)?;
        Ok((u[5] - target, u))
    })?
    .ok_or(Following::NoBracket)?;
    let (best, fbest) = (root.best.point, root.best.f.abs());
    // a miss of 1e-12 in Γ moves the closure at the requested Γ by about 1e-15 (the flow
    // depends on Γ only through α'), which `orbit_at_state` measures and reports
    if fbest > 1e-12 * target || best.rows(0, 4).norm() == 0.0 {
        return Err(Following::NotReached);
    }
    finish(&best)
}
