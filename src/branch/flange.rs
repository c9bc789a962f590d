//! The branch of periodic orbits with flange contact, its located special points and the
//! critical speeds (issue 11).
//!
//! Newton shooting with pseudo-arclength continuation in Γ, as in [`crate::continuation`], on
//! the wheelset's vector field with its flange law ([`crate::model::flange::Flange`]) and on a
//! step mesh that resolves the contact ([`crate::mesh`]): the mesh is built from the last
//! accepted orbit and fixed during each Newton solve. Each solve is the one periodic-orbit
//! problem ([`crate::periodic::OrbitProblem`] with Γ free, the mesh and the state scale) and
//! the one corrector ([`crate::periodic::correct`]); this module keeps the remeshing loop, the
//! step control and the location of special points. Unknowns, scaled: `u = (s/σ, T/T0, Γ/Γ0)`
//! with `σ` the clearance `d` (so that the approach to the flange and the run along it weigh
//! alike in the arclength; `σ = 1` without a flange).
//!
//! **Special points are located, not only detected**: between two branch points where a test
//! function changes sign, the branch is followed on hyperplanes normal to their chord (with the
//! mesh of the later point fixed), and the Illinois method (a safeguarded secant) drives the
//! test function to zero:
//! - fold (limit point in speed): the Γ component of the branch tangent;
//! - a real multiplier through +1 without a fold (branch point): `Π(μ_i − 1)`;
//! - period doubling (a real multiplier through −1): `Π(μ_i + 1)`;
//! - torus (a complex pair through the unit circle): `Π_{i<j}(μ_i μ_j − 1)` with a complex pair;
//!
//! over the three non-trivial multipliers `μ_i`. A fold's speed is also found, independently
//! of the tangent, as the extremum of Γ along the same sections by golden-section search
//! ([`LocatedPoint::bisection_speed`]).
//!
//! **Critical speeds**: the linear one is V0 (the Hopf point); the nonlinear one is the lowest
//! speed with a stable periodic orbit on the branch (V0 for a supercritical Hopf point with no
//! fold below it); between the two the wheelset is bistable.

use crate::config::{BranchSettings, Config};
use crate::control::Control;
use crate::engine;
use crate::engine::accuracy::Estimate;
use crate::engine::roots::{self, Sample, Tolerances};
use crate::engine::trace;
use crate::hopf::HopfPoint;
use crate::mesh::{Mesh, MeshSpec};
use crate::model::flange::Flange;
use crate::model::FromParams;

use crate::model::{Mat4, State, WheelsetParams};
use crate::ode::Wheelset;
use crate::ode::{OdeError, Stats};
use crate::orbit::{floquet_multipliers, Extrema, OrbitSummary, Solved};
use crate::periodic::{self, CorrectorError, OrbitProblem, Parameter};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use num_complex::Complex64 as C64;
use serde::Serialize;
use std::fmt;

mod confirm;

pub use confirm::{estimate, FOLD_MULTIPLIER_TOLERANCE, LEVELS, MAX_FACTOR, RELATIVE_FLOOR};

type V6 = SVector<f64, 6>;
type J56 = SMatrix<f64, 5, 6>;

/// The relative error stated for the Hopf point's speed V0: it solves the eigenvalue condition
/// of the Jacobian, a closed form, by Newton to round-off (`hopf::analyse`).
pub const HOPF_RELATIVE_ERROR: f64 = 1e-12;

/// Most Newton iterations per solve.
const MAX_ITERATIONS: usize = 12;

/// Why a flanged-branch computation failed.
#[derive(Debug, Clone, PartialEq)]
pub enum FlangeBranchError {
    /// A Newton solve failed: the one corrector's error (which iteration, why, at which Γ).
    Corrector(CorrectorError),
    /// Measuring a solved orbit's amplitudes failed (the refining integration).
    Amplitudes {
        /// Reciprocal speed (s⁻¹).
        gamma: f64,
        /// The integrator's error.
        error: OdeError,
    },
    /// The tangent system at a solved orbit was singular.
    SingularTangent {
        /// Forward speed of the orbit (m/s).
        speed: f64,
    },
}

impl fmt::Display for FlangeBranchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Corrector(e) => write!(f, "{e}"),
            Self::Amplitudes { gamma, error } => {
                write!(f, "amplitudes at Gamma = {gamma:.6} 1/s: {error}")
            }
            Self::SingularTangent { speed } => {
                write!(f, "singular tangent system near V = {speed:.6} m/s")
            }
        }
    }
}

impl std::error::Error for FlangeBranchError {}

/// How often the flanged branch's start ([`Problem::branch`]) halves its amplitude when Newton fails from the
/// first Lyapunov coefficient's guess (the smallest try is 1/32 of the first).
pub const START_HALVINGS: u32 = 5;

/// One periodic orbit of the flanged branch: the one orbit record ([`OrbitSummary`], built by
/// [`OrbitSummary::new`]; its fields read through `Deref`, e.g. `point.speed`) and what the
/// flange and the continuation add to it.
#[derive(Debug, Clone, Serialize)]
pub struct FlangePoint {
    /// The orbit's record: ε = pᵀs, Γ, Γ/Γ0, V, T, amplitudes, multipliers, stability, `s`,
    /// the corrector's iterations and the closure.
    #[serde(flatten)]
    pub orbit: OrbitSummary,
    /// `max|y| = b·max|z|` (m).
    pub lateral_amplitude_m: f64,
    /// Flange penetration `max(max|y| − clearance, 0)` (m).
    pub flange_penetration_m: f64,
    /// Γ component of the unit tangent (scaled unknowns): its sign change marks a fold.
    pub tangent_gamma: f64,
    /// Integrator steps over the period (the mesh).
    pub steps: usize,
    /// Scaled unknowns.
    #[serde(skip)]
    pub u: V6,
    /// Unit tangent (scaled unknowns).
    #[serde(skip)]
    pub tangent: V6,
    /// The mesh this orbit was computed on.
    #[serde(skip)]
    pub mesh: Mesh,
    /// `(τ, z)` at the mesh nodes (the reference of the next mesh).
    #[serde(skip)]
    pub nodes: Vec<(f64, f64)>,
}

impl std::ops::Deref for FlangePoint {
    type Target = OrbitSummary;
    fn deref(&self) -> &OrbitSummary {
        &self.orbit
    }
}

impl FlangePoint {
    /// The test functions of this point, see [`test_functions`].
    fn tests(&self) -> [f64; 4] {
        test_functions(&self.multipliers, self.tangent_gamma)
    }
}

/// The test functions `[Γ tangent, Π(μ−1), Π(μ+1), Π(μiμj−1)]` over the three non-trivial
/// multipliers `multipliers[1..]` (the last is NaN without a complex pair): a sign change of
/// the first marks a fold, of the second a multiplier through +1, of the third one through
/// −1 (period doubling), of the fourth a complex pair through the unit circle (torus).
pub fn test_functions(multipliers: &[C64; 4], tangent_gamma: f64) -> [f64; 4] {
    let m = &multipliers[1..];
    let plus: C64 = m.iter().map(|x| x - 1.0).product();
    let minus: C64 = m.iter().map(|x| x + 1.0).product();
    let complex = m.iter().any(|x| x.im.abs() > 1e-9 * x.norm().max(1e-300));
    let torus = if complex {
        let mut p = C64::new(1.0, 0.0);
        for i in 0..3 {
            for j in i + 1..3 {
                p *= m[i] * m[j] - 1.0;
            }
        }
        p.re
    } else {
        f64::NAN
    };
    [tangent_gamma, plus.re, minus.re, torus]
}

pub use crate::engine::special::SpecialKind;

/// A special point located on the branch and confirmed on refined meshes.
///
/// Serialised with the digits its estimates support: `speed`, `period`, `lateral_amplitude_m`
/// as [`Estimate`]s, the penetration to the amplitude's digits, the multipliers and the test
/// function of the orbit on the branch's mesh, and no orbit record (whose speed carries that
/// mesh's error).
#[derive(Debug, Clone)]
pub struct LocatedPoint {
    /// What happens there.
    pub kind: SpecialKind,
    /// Index in the branch of the point after it.
    pub index: usize,
    /// Forward speed there (m/s) with its error estimate: the point re-located on its own mesh
    /// refined ×1, ×2, ×4 ([`LEVELS`]) and extrapolated ([`crate::engine::accuracy`]).
    pub speed: Estimate,
    /// Period there (s), estimated the same way.
    pub period: Estimate,
    /// max|y| there (m), estimated the same way.
    pub lateral_amplitude_m: Estimate,
    /// The orbit at the special point as located on the branch's own discretisation (its
    /// amplitudes, multipliers and shape; its speed and period carry that mesh's error, which
    /// [`Self::speed`] and [`Self::period`] state and remove).
    pub orbit: FlangePoint,
    /// The test function there (zero up to the location's accuracy).
    pub test_function: f64,
    /// For a fold: the extremum of the speed along the same sections by golden-section search
    /// (m/s), an independent location.
    pub bisection_speed: Option<f64>,
    /// How it was located.
    pub located_by: LocatedBy,
    /// Sections solved to locate it (on the branch's mesh and the refined levels).
    pub sections: usize,
    /// The finest refinement factor of the levels (4 unless the tolerance asked for more).
    pub refinement: usize,
    /// Its speed's error estimate is within the branch's `accuracy_tolerance` (false only when
    /// [`MAX_FACTOR`] did not suffice).
    pub within_tolerance: bool,
    /// Stability of the branch after it (towards `index`).
    pub stable_after: bool,
}

impl LocatedPoint {
    /// The flange penetration `max(max|y| − clearance, 0)` (m) of the estimated amplitude, to
    /// the amplitude's digits.
    pub fn penetration_shown(&self) -> f64 {
        let amp = &self.lateral_amplitude_m;
        let clearance = self.orbit.lateral_amplitude_m - self.orbit.flange_penetration_m;
        let pen = if self.orbit.flange_penetration_m > 0.0 {
            (amp.value - clearance).max(0.0)
        } else {
            0.0
        };
        crate::engine::accuracy::round_to(pen, amp.decimals())
    }

    /// [`Self::bisection_speed`] (m/s) to the digits of the branch's mesh, on which it is found
    /// (its error is that of the coarsest level, `|levels[0] − value|` of [`Self::speed`]).
    pub fn bisection_shown(&self) -> Option<f64> {
        let coarse = (self.speed.levels[0] - self.speed.value).abs();
        let d = crate::engine::accuracy::decimals(coarse.max(self.speed.error));
        self.bisection_speed
            .map(|v| crate::engine::accuracy::round_to(v, d))
    }
}

impl Serialize for LocatedPoint {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let amp = &self.lateral_amplitude_m;
        let penetration = self.penetration_shown();
        let bisection = self.bisection_shown();
        let mut st = s.serialize_struct("LocatedPoint", 16)?;
        st.serialize_field("kind", &self.kind)?;
        st.serialize_field("index", &self.index)?;
        st.serialize_field("speed", &self.speed)?;
        st.serialize_field("period", &self.period)?;
        st.serialize_field("lateral_amplitude_m", amp)?;
        st.serialize_field("flange_penetration_m", &penetration)?;
        st.serialize_field("yaw_amplitude", &self.orbit.yaw_amplitude)?;
        st.serialize_field(
            "floquet_multiplier",
            &Multiplier(self.orbit.floquet_multiplier),
        )?;
        st.serialize_field("multipliers", &Multipliers(self.orbit.multipliers))?;
        st.serialize_field("test_function", &self.test_function)?;
        st.serialize_field("bisection_speed", &bisection)?;
        st.serialize_field("located_by", &self.located_by)?;
        st.serialize_field("refinement", &self.refinement)?;
        st.serialize_field("within_tolerance", &self.within_tolerance)?;
        st.serialize_field("sections", &self.sections)?;
        st.serialize_field("stable_after", &self.stable_after)?;
        st.end()
    }
}

/// The multiplier as the orbit records serialise it.
#[derive(Serialize)]
struct Multiplier(#[serde(serialize_with = "crate::hopf::serialize_multiplier")] C64);

/// The four multipliers as the orbit records serialise them.
#[derive(Serialize)]
struct Multipliers(#[serde(serialize_with = "crate::hopf::serialize_complex4")] [C64; 4]);

pub use crate::engine::special::Discarded;

/// How a special point was located.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LocatedBy {
    /// A zero of its test function on sections normal to the chord between its neighbours,
    /// on one mesh (the finer of theirs).
    TestFunctionZero,
    /// A fold whose neighbours' test functions change sign but no zero lies between them on
    /// sections normal to their chord (the branch turns within one step, as just past first
    /// flange contact): the extremum of the speed on sections of fixed amplitude `ε = pᵀs`
    /// between them, on one mesh.
    SpeedExtremumOnAmplitudeSections,
}

/// Why the continuation ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    /// V/V0 reached `max_speed_ratio` or its reciprocal.
    MaxSpeedRatio,
    /// max|z| reached `max_lateral_amplitude`.
    MaxLateralAmplitude,
    /// `continuation_max_points` reached.
    MaxPoints,
    /// The corrector kept failing.
    StepTooSmall(String),
    /// The caller cancelled the branch (the node: a newer parameter revision).
    Cancelled,
}

impl End {
    /// The end's name as the ROS message and the CLI give it: `max_speed_ratio`,
    /// `max_lateral_amplitude`, `max_points` or `step_too_small`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::MaxSpeedRatio => "max_speed_ratio",
            Self::MaxLateralAmplitude => "max_lateral_amplitude",
            Self::MaxPoints => "max_points",
            Self::StepTooSmall(_) => "step_too_small",
            Self::Cancelled => "cancelled",
        }
    }

    /// What a user can change to follow a branch that ended this way further (the setting's
    /// name, for messages about an unresolved nonlinear critical speed).
    pub fn advice(&self) -> &'static str {
        match self {
            Self::MaxSpeedRatio => "raise max_speed_ratio to follow the branch further",
            Self::MaxLateralAmplitude => "raise max_lateral_amplitude to follow the branch further",
            Self::MaxPoints => "raise continuation_max_points to follow the branch further",
            Self::StepTooSmall(_) => {
                "the continuation could not go on (its step fell below 1e-7); try a smaller continuation_step"
            }
            Self::Cancelled => "the branch was cancelled (a newer parameter set); it is not a result",
        }
    }
}

/// The flanged branch.
#[derive(Debug, Clone, Serialize)]
pub struct FlangeBranch {
    /// The Hopf point (unchanged by the flange).
    pub hopf: HopfPoint,
    /// The orbits in order along the branch, from the Hopf point.
    pub points: Vec<FlangePoint>,
    /// Located folds and multiplier crossings, each confirmed on refined meshes.
    pub special_points: Vec<LocatedPoint>,
    /// Sign changes that were not confirmed (see [`Discarded`]).
    pub discarded: Vec<Discarded>,
    /// Why it stopped.
    pub end: End,
    /// Integrator work.
    #[serde(skip)]
    pub stats: Stats,
    /// The parameters and settings of the branch (its steps per period away from the flange
    /// those of the [`Problem`]); serialised with it.
    pub config: Config,
}

/// The critical speeds of a branch. Serialised with the digits their error estimates support
/// (V0 to [`HOPF_RELATIVE_ERROR`]; the nonlinear one, the bistable range's lower end and a
/// branch minimum equal to it to [`Self::nonlinear_error`]; without an estimate, a computed
/// orbit's speed, to the 1e-6 relative of the branch's default mesh), with the errors.
#[derive(Debug, Clone)]
pub struct CriticalSpeeds {
    /// Linear critical speed V0 (m/s): the Hopf point.
    pub linear: f64,
    /// Nonlinear critical speed (m/s): the lowest speed with a stable periodic orbit on the
    /// branch; `None` if the branch has no stable orbit. That happens only for a subcritical
    /// Hopf point (a supercritical one sets it to V0), and it means *not resolved*, not "no
    /// bistability": every orbit computed, down to [`Self::branch_min_speed`], is unstable, and
    /// the branch ended (see [`FlangeBranch::end`], typically at V0 / `max_speed_ratio`, and
    /// [`End::advice`]) before any stable orbit was found.
    pub nonlinear: Option<f64>,
    /// The error estimate of [`Self::nonlinear`] (m/s) when a located point sets it (its
    /// [`LocatedPoint::speed`]) or the Hopf point does ([`HOPF_RELATIVE_ERROR`] of V0); `None`
    /// when a computed orbit sets it (its speed is that of a continuation step, not a located
    /// point) or there is none.
    pub nonlinear_error: Option<f64>,
    /// What sets the nonlinear critical speed: `"hopf"`, `"fold"`, another special kind, or
    /// `"point"` for a computed orbit; `"unresolved"` when there is none (see
    /// [`Self::nonlinear`]).
    pub nonlinear_from: String,
    /// `[nonlinear, linear]` (m/s) when the first is below the second: both the straight run
    /// and a hunting orbit are stable there.
    pub bistable_range: Option<[f64; 2]>,
    /// The lowest forward speed of any orbit on the computed branch (m/s).
    pub branch_min_speed: f64,
}

impl CriticalSpeeds {
    /// The same speeds rounded to the digits their errors support (what the outputs show): V0 to
    /// [`HOPF_RELATIVE_ERROR`], the nonlinear one, the bistable range's lower end and the branch
    /// minimum to [`Self::nonlinear_error`] (to 1e-6 relative without one: a computed orbit's
    /// speed on the default mesh), the error rounded up to one significant digit.
    pub fn shown(&self) -> CriticalSpeeds {
        use crate::engine::accuracy::{decimals, round_error, round_to};
        let v0 = |v: f64| round_to(v, decimals(HOPF_RELATIVE_ERROR * self.linear));
        let error = self.nonlinear_error.unwrap_or(1e-6 * self.linear);
        let shown = |v: f64| round_to(v, decimals(error));
        CriticalSpeeds {
            linear: v0(self.linear),
            nonlinear: self.nonlinear.map(shown),
            nonlinear_error: self.nonlinear_error.map(round_error),
            nonlinear_from: self.nonlinear_from.clone(),
            bistable_range: self.bistable_range.map(|[lo, hi]| [shown(lo), v0(hi)]),
            branch_min_speed: shown(self.branch_min_speed),
        }
    }
}

impl Serialize for CriticalSpeeds {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let c = self.shown();
        let v0_error = crate::engine::accuracy::round_error(HOPF_RELATIVE_ERROR * self.linear);
        let mut st = s.serialize_struct("CriticalSpeeds", 7)?;
        st.serialize_field("linear", &c.linear)?;
        st.serialize_field("linear_error", &v0_error)?;
        st.serialize_field("nonlinear", &c.nonlinear)?;
        st.serialize_field("nonlinear_error", &c.nonlinear_error)?;
        st.serialize_field("nonlinear_from", &c.nonlinear_from)?;
        st.serialize_field("bistable_range", &c.bistable_range)?;
        st.serialize_field("branch_min_speed", &c.branch_min_speed)?;
        st.end()
    }
}

/// Why [`critical_branch`] failed: no Hopf point, or the flanged branch.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CriticalBranchError {
    /// The Hopf point (the branch's start) was not found, or the parameters are invalid.
    #[error("{0}")]
    Hopf(crate::hopf::HopfError),
    /// The flanged branch failed.
    #[error("{0}")]
    Branch(FlangeBranchError),
}

/// The flanged branch of `cfg` from its Hopf point, with every special point located (what
/// `hopf-wheelset critical-speeds` reports, the node's `~/critical_speeds` and each point of a
/// study, [`crate::study`]): [`crate::hopf::analyse`], then [`Problem::branch_with`] at the
/// settings' steps per period, asking `control` before every step.
pub fn critical_branch(
    cfg: &Config,
    control: impl Control<FlangePoint>,
) -> Result<FlangeBranch, CriticalBranchError> {
    let h = crate::hopf::analyse(&cfg.wheelset).map_err(CriticalBranchError::Hopf)?;
    Problem::new(&cfg.wheelset, &h, cfg.branch.continuation_steps_per_period)
        .branch_with(&cfg.branch, control)
        .map_err(CriticalBranchError::Branch)
}

/// One flanged periodic-orbit problem.
pub struct Problem<'a> {
    /// Wheelset.
    pub params: &'a WheelsetParams,
    /// Its Hopf point.
    pub hopf: &'a HopfPoint,
    /// The flange.
    pub flange: Flange,
    /// How meshes are built.
    pub spec: MeshSpec,
    /// Scale `σ` of the state unknowns.
    pub scale: f64,
}

/// What the branch keeps of a converged orbit's evaluation.
#[derive(Clone)]
struct Eval {
    j: J56,
    phi: Mat4,
    extrema: Extrema,
    nodes: Vec<(f64, f64)>,
}

struct Constraint {
    c: V6,
    value: f64,
}

impl<'a> Problem<'a> {
    /// The problem for `params` (with its flange) and `base` steps per period away from the
    /// flange.
    pub fn new(params: &'a WheelsetParams, hopf: &'a HopfPoint, base: usize) -> Self {
        let flange = Flange::from_params(params);
        Self {
            params,
            hopf,
            flange,
            spec: MeshSpec::with_base(base),
            scale: if flange.is_none() { 1.0 } else { flange.d },
        }
    }

    fn sys(&self, gamma: f64) -> Wheelset<'a> {
        Wheelset {
            params: self.params,
            gamma,
        }
    }

    fn split(&self, u: &V6) -> (State, f64, f64) {
        let s = State::new(u[0], u[1], u[2], u[3]) * self.scale;
        (s, u[4] * self.hopf.period0, u[5] * self.hopf.gamma0)
    }

    fn to_u(&self, s: &State, period: f64, gamma: f64) -> V6 {
        let s = s / self.scale;
        V6::from_column_slice(&[
            s[0],
            s[1],
            s[2],
            s[3],
            period / self.hopf.period0,
            gamma / self.hopf.gamma0,
        ])
    }

    /// The one periodic-orbit problem ([`OrbitProblem`]) of this branch on the fixed `mesh`: Γ
    /// free, unknowns `(s/σ, T/T0, Γ/Γ0)`.
    fn orbit_problem(&self, mesh: &Mesh) -> OrbitProblem<'a> {
        OrbitProblem::new(
            self.params,
            self.hopf.gamma0,
            self.hopf.period0,
            mesh.steps(),
        )
        .with_free(Parameter::Gamma, self.hopf.gamma0)
        .with_state_scale(self.scale)
        .with_mesh(mesh.clone())
    }

    /// Newton on closure + phase + `constraint` with the mesh fixed: the one corrector
    /// ([`periodic::correct`]) and its convergence rule, at most [`MAX_ITERATIONS`]; with
    /// `polish`, the last update applied and evaluated once more.
    fn correct(
        &self,
        v: V6,
        constraint: &Constraint,
        mesh: &Mesh,
        polish: bool,
        stats: &mut Stats,
    ) -> Result<(V6, usize, Eval, f64), FlangeBranchError> {
        let problem = self.orbit_problem(mesh);
        let k = periodic::Constraint {
            c: DVector::from_column_slice(constraint.c.as_slice()),
            value: constraint.value,
        };
        let mut extrema = Extrema::default();
        let u0 = DVector::from_column_slice(v.as_slice());
        let ks = [k];
        let sol = periodic::correct(&problem, u0, &ks, MAX_ITERATIONS, Some(&mut extrema), stats)
            .map_err(FlangeBranchError::Corrector)?;
        // with `polish` (the sections of the location and of its confirmation): the corrector
        // accepts an iterate whose next update is below 1e-9 relative; that update, computed at
        // the accepted point, takes it to round-off (quadratic convergence). The point is
        // evaluated once more there, so that its test functions, tangent and multipliers are
        // those of the unknowns it reports (they are sensitive near a fold: 1e-9 in u moved the
        // tangent's Γ component by 2e-7 there); if that one iteration is not accepted, the
        // accepted iterate stays. The branch's own steps keep the accepted iterate.
        let iterations = sol.iterations;
        let (sol, extrema) = if polish {
            let mut polished = Extrema::default();
            let u = &sol.u + &sol.update;
            match periodic::correct(&problem, u, &ks, 1, Some(&mut polished), stats) {
                Ok(again) => (again, polished),
                Err(_) => (sol, extrema),
            }
        } else {
            (sol, extrema)
        };
        let ev = Eval {
            j: J56::from_column_slice(sol.eval.jacobian.as_slice()),
            phi: sol.eval.monodromy,
            extrema,
            nodes: sol.eval.nodes,
        };
        Ok((
            V6::from_column_slice(sol.u.as_slice()),
            iterations,
            ev,
            sol.closure,
        ))
    }

    /// [`Self::correct`] on `mesh`, then, if the mesh built from the converged orbit itself
    /// differs, once more on that one (so that an orbit's mesh has its own kinks as nodes, to
    /// the accuracy of one solve): returns the mesh used last.
    fn correct_remeshed(
        &self,
        v: V6,
        constraint: &Constraint,
        mesh: &Mesh,
        stats: &mut Stats,
    ) -> Result<(V6, usize, Eval, f64, Mesh), FlangeBranchError> {
        let (v, it, ev, res) = self.correct(v, constraint, mesh, false, stats)?;
        let own = Mesh::graded(&self.flange, &ev.nodes, &self.spec);
        if own == *mesh {
            return Ok((v, it, ev, res, own));
        }
        let (v2, it2, ev2, res2) = self.correct(v, constraint, &own, false, stats)?;
        Ok((v2, it + it2, ev2, res2, own))
    }

    /// The unit tangent ([`engine::tangent::tangent`]) from the 5×6 Jacobian of the
    /// shooting equations, oriented along `t_prev`.
    fn tangent(j: &J56, t_prev: &V6) -> Option<V6> {
        let rows = DMatrix::from_column_slice(5, 6, j.as_slice());
        let prev = DVector::from_column_slice(t_prev.as_slice());
        let t = engine::tangent::tangent(&rows, &prev)?;
        Some(V6::from_column_slice(t.as_slice()))
    }

    #[allow(clippy::too_many_arguments)]
    fn make_point(
        &self,
        v: &V6,
        ev: Eval,
        t: V6,
        iterations: usize,
        residual: f64,
        mesh: &Mesh,
        stats: &mut Stats,
    ) -> Result<FlangePoint, FlangeBranchError> {
        let (s, period, gamma) = self.split(v);
        let amps = ev
            .extrema
            .amplitudes(&self.sys(gamma), stats)
            .map_err(|error| FlangeBranchError::Amplitudes { gamma, error })?;
        let multipliers = floquet_multipliers(&ev.phi);
        let b = self.params.semi_gauge;
        let pen = if self.flange.is_none() {
            0.0
        } else {
            (amps.lateral_amplitude - self.flange.d).max(0.0) * b
        };
        let speed = self.params.speed_from_gamma(gamma);
        let solved = Solved {
            iterations,
            residual,
        };
        Ok(FlangePoint {
            orbit: OrbitSummary::new(
                self.hopf,
                (gamma, speed, period),
                &s,
                amps,
                multipliers,
                solved,
            ),
            lateral_amplitude_m: amps.lateral_amplitude * b,
            flange_penetration_m: pen,
            tangent_gamma: t[5],
            steps: mesh.steps(),
            u: *v,
            tangent: t,
            mesh: mesh.clone(),
            nodes: ev.nodes,
        })
    }

    /// The orbit of leading-order amplitude `eps` (Weber's `ε = pᵀs`) solved at fixed ε.
    fn at_epsilon(
        &self,
        eps: f64,
        guess: Option<&V6>,
        stats: &mut Stats,
    ) -> Result<FlangePoint, FlangeBranchError> {
        let h = self.hopf;
        let u0 = guess
            .copied()
            .unwrap_or_else(|| self.to_u(&(h.p * eps), h.period0, h.gamma0 + h.eta0 * eps * eps));
        let mut c = V6::zeros();
        c.fixed_rows_mut::<4>(0).copy_from(&(h.p * self.scale));
        let mesh = Mesh::Uniform(self.spec.base);
        let constraint = Constraint { c, value: eps };
        let (v, it, ev, res) = self.correct(u0, &constraint, &mesh, false, stats)?;
        let mut t0 = V6::zeros();
        t0.fixed_rows_mut::<4>(0).copy_from(&h.p);
        let t = Self::tangent(&ev.j, &t0).ok_or(FlangeBranchError::SingularTangent {
            speed: h.critical_speed,
        })?;
        self.make_point(&v, ev, t, it, res, &mesh, stats)
    }

    /// The two starting orbits at a fifth and two fifths of the clearance (or ε = 0.02, 0.04
    /// without a flange), solved at fixed ε from the first Lyapunov coefficient's guess.
    ///
    /// Where that guess is too far off for Newton (a large |l1|: the branch bends back so
    /// sharply that Γ0 + η0 ε² is nowhere near the orbit, e.g. p3 = 5e6 s⁻² on the worn
    /// profile), the pair is tried again at half the amplitude, at most [`START_HALVINGS`]
    /// times; the error of the first try is returned if none converges. A start that converges
    /// at once is unchanged.
    fn start(&self, stats: &mut Stats) -> Result<(FlangePoint, FlangePoint), FlangeBranchError> {
        let h = self.hopf;
        let eps1 = if self.flange.is_none() {
            0.02
        } else {
            (0.2 * self.flange.d / h.lateral_amplitude_per_epsilon).min(0.02)
        };
        let mut first_error = None;
        for k in 0..=START_HALVINGS {
            match self.start_at(eps1 / f64::from(1u32 << k), stats) {
                Ok(pair) => return Ok(pair),
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        Err(first_error.expect("at least one try"))
    }

    /// The two starting orbits at ε = `eps1` and 2 `eps1`.
    fn start_at(
        &self,
        eps1: f64,
        stats: &mut Stats,
    ) -> Result<(FlangePoint, FlangePoint), FlangeBranchError> {
        let h = self.hopf;
        let a = self.at_epsilon(eps1, None, stats)?;
        let g2 = {
            let (s, t, g) = self.split(&a.u);
            let (t0, g0) = (h.period0, h.gamma0);
            self.to_u(&(s * 2.0), t0 + (t - t0) * 4.0, g0 + (g - g0) * 4.0)
        };
        let b = self.at_epsilon(2.0 * eps1, Some(&g2), stats)?;
        Ok((a, b))
    }

    /// Every special point between consecutive `points`, located.
    fn locate_all(
        &self,
        points: &[FlangePoint],
        tolerance: f64,
        stats: &mut Stats,
    ) -> Result<(Vec<LocatedPoint>, Vec<Discarded>), FlangeBranchError> {
        let mut special = Vec::new();
        let mut discarded = Vec::new();
        for i in 1..points.len() {
            let (pa, pb) = (&points[i - 1], &points[i]);
            let (ta, tb) = (pa.tests(), pb.tests());
            let fold = ta[0].signum() != tb[0].signum();
            let kinds = [
                (fold, SpecialKind::Fold, 0),
                (
                    !fold && ta[1].signum() != tb[1].signum(),
                    SpecialKind::BranchPoint,
                    1,
                ),
                (
                    ta[2].signum() != tb[2].signum(),
                    SpecialKind::PeriodDoubling,
                    2,
                ),
                (
                    ta[3].is_finite() && tb[3].is_finite() && ta[3].signum() != tb[3].signum(),
                    SpecialKind::Torus,
                    3,
                ),
            ];
            // a sign change that has no zero on one mesh between the two orbits is not a special
            // point (a change of mesh can make one); it is dropped
            for (hit, kind, k) in kinds {
                if hit {
                    match self.locate((pa, pb), (kind, k, i), tolerance, stats)? {
                        Some(Ok(p)) => special.push(p),
                        Some(Err(d)) => discarded.push(d),
                        None => {}
                    }
                }
            }
        }
        Ok((special, discarded))
    }

    /// The branch from the Hopf point to `settings.max_speed_ratio` (or its reciprocal), with
    /// every special point located.
    pub fn branch(&self, settings: &BranchSettings) -> Result<FlangeBranch, FlangeBranchError> {
        self.branch_with(settings, ())
    }

    /// [`Problem::branch`], showing `control` each orbit and asking it before every step (a
    /// cancelled branch ends with [`End::Cancelled`] and the orbits so far, its special points
    /// located among them). The loop is [`engine::trace::trace`] with the line predictor: each
    /// step's mesh is built from the last orbit's nodes, so the cubic through two orbits on
    /// different meshes would be no better.
    pub fn branch_with(
        &self,
        settings: &BranchSettings,
        control: impl Control<FlangePoint>,
    ) -> Result<FlangeBranch, FlangeBranchError> {
        let mut stats = Stats::default();
        let h = self.hopf;
        let (a, b) = self.start(&mut stats)?;
        let first_step = settings.continuation_step.min((b.u - a.u).norm());
        let (u, tangent) = (dv(&b.u), dv(&b.tangent));
        let mut curve = Steps {
            problem: self,
            settings,
            last_nodes: b.nodes.clone(),
            stats,
        };
        let engine_settings = trace::Settings {
            predictor: trace::Predictor::Line,
            first_step,
            step_cap: settings.continuation_step * 10.0,
            min_step: MIN_STEP,
            max_points: settings.continuation_max_points,
        };
        let start = trace::Start::Accepted {
            points: vec![a, b],
            u,
            tangent,
        };
        let out = trace::trace(&mut curve, start, &engine_settings, control)?;
        let mut stats = curve.stats;
        let end = match out.end {
            trace::End::Bound(end) => end,
            trace::End::MaxPoints => End::MaxPoints,
            trace::End::Cancelled => End::Cancelled,
            trace::End::StepTooSmall { cause, .. } => End::StepTooSmall(cause.to_string()),
            trace::End::SingularTangent => End::StepTooSmall("singular tangent system".into()),
        };
        let points = out.points;
        let (special, discarded) =
            self.locate_all(&points, settings.accuracy_tolerance, &mut stats)?;
        Ok(FlangeBranch {
            hopf: h.clone(),
            points,
            special_points: special,
            discarded,
            end,
            stats,
            config: self.config(settings),
        })
    }

    /// The parameter set of a branch of this problem with `settings`: the wheelset, and the
    /// settings with the problem's steps per period away from the flange.
    pub fn config(&self, settings: &BranchSettings) -> Config {
        let settings = BranchSettings {
            continuation_steps_per_period: self.spec.base,
            ..*settings
        };
        super::config_of(self.params, &settings)
    }

    /// The orbit on the section `c·u = value` from `guess`, on `mesh`, with its tangent oriented
    /// along `orient`.
    fn section(
        &self,
        c: &V6,
        value: f64,
        guess: &V6,
        orient: &V6,
        mesh: &Mesh,
        stats: &mut Stats,
    ) -> Result<FlangePoint, FlangeBranchError> {
        let constraint = Constraint { c: *c, value };
        let (v, it, ev, res) = self.correct(*guess, &constraint, mesh, true, stats)?;
        let t = Self::tangent(&ev.j, orient).ok_or(FlangeBranchError::SingularTangent {
            speed: self.params.speed_from_gamma(v[5] * self.hopf.gamma0),
        })?;
        self.make_point(&v, ev, t, it, res, mesh, stats)
    }

    /// Locates the zero of test function `k` between branch points `a` and `b` (Illinois on
    /// hyperplanes normal to the chord, on the finer of their meshes); a fold without such a
    /// zero by [`Self::fold_on_amplitude_sections`]; then confirms it on refined meshes
    /// ([`confirm`]). `None` if there is no special point on that one mesh (the sign change came
    /// from the change of mesh); `Some(Err)` if it is not confirmed.
    fn locate(
        &self,
        (a, b): (&FlangePoint, &FlangePoint),
        (kind, k, index): (SpecialKind, usize, usize),
        tolerance: f64,
        stats: &mut Stats,
    ) -> Result<Option<Result<LocatedPoint, Discarded>>, FlangeBranchError> {
        let Some((best, located_by, bisection_speed, sections)) =
            self.locate_on_one_mesh(a, b, kind, k, stats)?
        else {
            return Ok(None);
        };
        let sign_at_start = a.tests()[k].signum();
        let length = (b.u - a.u).norm();
        let what = (kind, k);
        let confirmed = self.confirm(&best, length, what, sign_at_start, tolerance, stats)?;
        let c = match confirmed {
            Ok(c) => c,
            Err(reason) => {
                return Ok(Some(Err(Discarded {
                    kind,
                    index,
                    speed: best.speed,
                    reason,
                })))
            }
        };
        let test_function = best.tests()[k];
        Ok(Some(Ok(LocatedPoint {
            kind,
            index,
            speed: c.speed,
            period: c.period,
            lateral_amplitude_m: c.lateral_amplitude_m,
            stable_after: b.stable,
            orbit: best,
            test_function,
            bisection_speed,
            located_by,
            sections: sections + c.sections,
            refinement: c.factor,
            within_tolerance: c.within_tolerance,
        })))
    }

    /// The zero of test function `k` between `a` and `b` on the finer of their meshes (on
    /// sections normal to their chord; a fold without one there on sections of fixed
    /// amplitude): the orbit, how it was found, a fold's golden-section check (m/s) and the
    /// sections solved. `None` if there is none on that mesh.
    #[allow(clippy::type_complexity)]
    fn locate_on_one_mesh(
        &self,
        a: &FlangePoint,
        b: &FlangePoint,
        kind: SpecialKind,
        k: usize,
        stats: &mut Stats,
    ) -> Result<Option<(FlangePoint, LocatedBy, Option<f64>, usize)>, FlangeBranchError> {
        // the finer of the two ends' meshes (a fold at first contact lies between an orbit
        // inside the clearance and one in contact)
        let mesh = if a.mesh.steps() > b.mesh.steps() {
            a.mesh.clone()
        } else {
            b.mesh.clone()
        };
        let (root, mut sections) = self.zero_on_chord(k, (a, b), &mesh, stats)?;
        let sign = if a.tangent_gamma > 0.0 { 1.0 } else { -1.0 };
        let (best, located_by) = match root {
            Some(p) => (p, LocatedBy::TestFunctionZero),
            None if kind == SpecialKind::Fold => {
                match self.fold_on_amplitude_sections(a, b, sign, &mesh, stats)? {
                    Some((p, n)) => {
                        sections += n;
                        (p, LocatedBy::SpeedExtremumOnAmplitudeSections)
                    }
                    None => return Ok(None),
                }
            }
            None => return Ok(None),
        };
        // independent location of a fold: the extremum of Γ along the chord-normal sections
        let bisection_speed = if kind == SpecialKind::Fold {
            let (v, n) = self.fold_speed_on_chord_sections(a, b, sign, &mesh, stats)?;
            sections += n;
            Some(v)
        } else {
            None
        };
        Ok(Some((best, located_by, bisection_speed, sections)))
    }

    /// The zero of test function `k` between `a` (x = 0) and `b` (x = 1) on the hyperplanes
    /// normal to their chord, on `mesh`, by Illinois: its orbit if it lies strictly inside, and
    /// the sections solved.
    fn zero_on_chord(
        &self,
        k: usize,
        (a, b): (&FlangePoint, &FlangePoint),
        mesh: &Mesh,
        stats: &mut Stats,
    ) -> Result<(Option<FlangePoint>, usize), FlangeBranchError> {
        let chord = b.u - a.u;
        let c = chord / chord.norm();
        let (va, vb) = (c.dot(&a.u), c.dot(&b.u));
        let mut sections = 0;
        let mut solve = |x: f64, guess: &V6, stats: &mut Stats| {
            sections += 1;
            self.section(&c, va + (vb - va) * x, guess, &c, mesh, stats)
        };
        let pa = solve(0.0, &a.u, stats)?;
        let pb = solve(1.0, &b.u, stats)?;
        let lo = Sample {
            x: 0.0,
            f: pa.tests()[k],
            point: pa,
        };
        let hi = Sample {
            x: 1.0,
            f: pb.tests()[k],
            point: pb,
        };
        let tol = Tolerances {
            f: 0.0,
            x: 1e-12,
            max_iterations: 60,
        };
        let root = roots::illinois(lo, hi, &tol, |x, lo, hi| {
            let guess = lo.point.u + (hi.point.u - lo.point.u) * ((x - lo.x) / (hi.x - lo.x));
            let p = solve(x, &guess, stats)?;
            Ok((p.tests()[k], p))
        })?;
        // a zero inside the segment on the one mesh; otherwise the sign change was made by the
        // change of mesh between the two ends, or the branch turns too sharply between them for
        // sections normal to the chord (a fold just past first flange contact, where one step
        // crosses the whole turn)
        let zero = root
            .filter(|r| r.best.x > 0.0 && r.best.x < 1.0)
            .map(|r| r.best.point);
        Ok((zero, sections))
    }

    /// The extremum of `sign·Γ` (`sign` > 0 where Γ rises towards a fold) on the sections
    /// `c·u = value(guess, x)` between `a` and `b` (`guess = a.u + x (b.u − a.u)`, `x ∈ [0, 1]`),
    /// on `mesh`, by golden-section search down to `tol` in `x`: `(x, sign·Γ/Γ0, sections)`.
    #[allow(clippy::too_many_arguments)]
    fn gamma_extremum(
        &self,
        (a, b): (&FlangePoint, &FlangePoint),
        c: &V6,
        value: impl Fn(&V6, f64) -> f64,
        orient: &V6,
        sign: f64,
        mesh: &Mesh,
        tol: f64,
        stats: &mut Stats,
    ) -> Result<(f64, f64, usize), FlangeBranchError> {
        let chord = b.u - a.u;
        let mut sections = 0;
        let (x, g) = roots::golden_max(
            |x| {
                sections += 1;
                let guess = a.u + chord * x;
                let p = self.section(c, value(&guess, x), &guess, orient, mesh, stats)?;
                Ok(sign * p.u[5])
            },
            tol,
        )?;
        Ok((x, g, sections))
    }

    /// The extremum of the speed (m/s) on the sections normal to the chord from `a` to `b`, on
    /// `mesh` ([`Self::gamma_extremum`]), with the sections solved.
    fn fold_speed_on_chord_sections(
        &self,
        a: &FlangePoint,
        b: &FlangePoint,
        sign: f64,
        mesh: &Mesh,
        stats: &mut Stats,
    ) -> Result<(f64, usize), FlangeBranchError> {
        let chord = b.u - a.u;
        let c = chord / chord.norm();
        let value = |g: &V6, _| c.dot(g);
        let (_, g, n) = self.gamma_extremum((a, b), &c, value, &c, sign, mesh, 1e-7, stats)?;
        Ok((self.params.speed_from_gamma(sign * g * self.hopf.gamma0), n))
    }

    /// The fold between `a` and `b` as the extremum of the speed on sections of fixed
    /// amplitude `ε = pᵀs` (ε from `a`'s to `b`'s, on `mesh`; [`Self::gamma_extremum`]): the
    /// orbit there and the sections solved. `None` if the extremum is at an end (no fold
    /// between them).
    fn fold_on_amplitude_sections(
        &self,
        a: &FlangePoint,
        b: &FlangePoint,
        sign: f64,
        mesh: &Mesh,
        stats: &mut Stats,
    ) -> Result<Option<(FlangePoint, usize)>, FlangeBranchError> {
        let mut c = V6::zeros();
        c.fixed_rows_mut::<4>(0)
            .copy_from(&(self.hopf.p * self.scale));
        let (ea, eb) = (c.dot(&a.u), c.dot(&b.u));
        let value = |_: &V6, x: f64| ea + (eb - ea) * x;
        let orient = a.tangent;
        let (x, g, n) = self.gamma_extremum((a, b), &c, value, &orient, sign, mesh, 1e-9, stats)?;
        let ends = (sign * a.u[5]).max(sign * b.u[5]);
        // an interior extremum above both ends (NaN compares as none)
        let interior = (1e-6..=1.0 - 1e-6).contains(&x);
        if !interior || g.partial_cmp(&ends) != Some(std::cmp::Ordering::Greater) {
            return Ok(None);
        }
        let guess = a.u + (b.u - a.u) * x;
        let p = self.section(&c, value(&guess, x), &guess, &orient, mesh, stats)?;
        Ok(Some((p, n + 1)))
    }

    /// Every orbit of `branch` at forward speed `speed` (m/s), by increasing max|z| (in the
    /// bistable range the unstable orbit first, then the stable one): on each segment of the branch
    /// whose speeds bracket it (the first from the Hopf point, on sections of fixed amplitude
    /// `ε = pᵀs`; the others on hyperplanes normal to the segment's chord), the section whose
    /// orbit has `Γ = f k/(m V)` to 1e-13, by the Illinois method; then re-solved at exactly
    /// that Γ on its own mesh (where that is well conditioned, away from onset).
    pub fn orbits_at_speed(
        &self,
        branch: &FlangeBranch,
        speed: f64,
    ) -> Result<Vec<FlangePoint>, FlangeBranchError> {
        let target = self.params.gamma_from_speed(speed) / self.hopf.gamma0;
        let mut stats = Stats::default();
        let mut out: Vec<FlangePoint> = Vec::new();
        let found = |p: FlangePoint, out: &mut Vec<FlangePoint>, stats: &mut Stats| {
            // the answer on its own mesh, at exactly the requested Γ (near onset that problem
            // is ill-conditioned: the section's answer, Γ to 1e-12, is kept then)
            let p = self.at_gamma(&p, target, stats).unwrap_or(p);
            if !out.iter().any(|q| {
                (q.lateral_amplitude - p.lateral_amplitude).abs() <= 1e-9 * p.lateral_amplitude
            }) {
                out.push(p);
            }
        };
        if let Some(a) = branch.points.first() {
            if (a.u[5] - target) * (1.0 - target) < 0.0 {
                let mut c = V6::zeros();
                c.fixed_rows_mut::<4>(0)
                    .copy_from(&(self.hopf.p * self.scale));
                let eps_a = c.dot(&a.u);
                let mesh = a.mesh.clone();
                let solve = |x: f64, stats: &mut Stats| {
                    let mut g = a.u * x.sqrt();
                    g[4] = 1.0 + (a.u[4] - 1.0) * x;
                    g[5] = 1.0 + (a.u[5] - 1.0) * x;
                    let orient = a.tangent;
                    self.section(&c, eps_a * x.sqrt(), &g, &orient, &mesh, stats)
                };
                // Γ − Γ0 grows like ε² = x·ε_a²: x from the linear law, then Illinois
                let hopf = Sample {
                    x: 0.0,
                    f: 1.0 - target,
                    point: None,
                };
                if let Some(p) = illinois(|x, st| solve(x, st), hopf, a, target, &mut stats)? {
                    found(p, &mut out, &mut stats);
                }
            }
        }
        // the located special points are nodes too: between a fold and its neighbours the
        // branch passes speeds that neither neighbour brackets
        for w in branch.nodes().windows(2) {
            let (a, b) = (w[0], w[1]);
            if (a.u[5] - target) * (b.u[5] - target) > 0.0 {
                continue;
            }
            let chord = b.u - a.u;
            let c = chord / chord.norm();
            let mesh = b.mesh.clone();
            let solve = |x: f64, stats: &mut Stats| {
                let g = a.u + chord * x;
                self.section(&c, c.dot(&g), &g, &c, &mesh, stats)
            };
            let pa = solve(0.0, &mut stats)?;
            let fa = pa.u[5] - target;
            if fa == 0.0 {
                found(pa, &mut out, &mut stats);
                continue;
            }
            let pb = solve(1.0, &mut stats)?;
            let lo = Sample {
                x: 0.0,
                f: fa,
                point: Some(pa),
            };
            if let Some(p) = illinois(|x, st| solve(x, st), lo, &pb, target, &mut stats)? {
                found(p, &mut out, &mut stats);
            }
        }
        // by increasing max|z|, as `at_speed::orbits_at_speed` (the same order whichever way
        // the branch was traversed)
        out.sort_by(|a, b| a.lateral_amplitude.total_cmp(&b.lateral_amplitude));
        Ok(out)
    }

    /// The orbit near `point` at `Γ/Γ0 = ratio`, on the mesh built from it (re-built once more
    /// if the solution's own mesh differs).
    fn at_gamma(
        &self,
        point: &FlangePoint,
        ratio: f64,
        stats: &mut Stats,
    ) -> Result<FlangePoint, FlangeBranchError> {
        let mut c = V6::zeros();
        c[5] = 1.0;
        let mesh = Mesh::graded(&self.flange, &point.nodes, &self.spec);
        let constraint = Constraint { c, value: ratio };
        let (v, it, ev, res, mesh) = self.correct_remeshed(point.u, &constraint, &mesh, stats)?;
        let t = Self::tangent(&ev.j, &point.tangent).ok_or(FlangeBranchError::SingularTangent {
            speed: self.params.speed_from_gamma(v[5] * self.hopf.gamma0),
        })?;
        self.make_point(&v, ev, t, it, res, &mesh, stats)
    }

    /// The orbit between `a` and `b` on the hyperplane normal to their chord through
    /// `a.u + x·(b.u − a.u)` (`x ∈ [0, 1]`), on the finer of their meshes: a point of the branch
    /// between two computed ones (what [`crate::hunting::Table::refined`] adds where the branch
    /// is too coarse to interpolate).
    pub fn between(
        &self,
        a: &FlangePoint,
        b: &FlangePoint,
        x: f64,
    ) -> Result<FlangePoint, FlangeBranchError> {
        let chord = b.u - a.u;
        let c = chord / chord.norm();
        let mesh = if a.mesh.steps() > b.mesh.steps() {
            &a.mesh
        } else {
            &b.mesh
        };
        let guess = a.u + chord * x;
        let mut stats = Stats::default();
        self.section(&c, c.dot(&guess), &guess, &c, mesh, &mut stats)
    }

    /// The same orbit `point` re-solved at its own speed on a mesh `factor` times finer (each
    /// step split): the finer discretisation of the accuracy checks.
    pub fn refine_point(
        &self,
        point: &FlangePoint,
        factor: usize,
    ) -> Result<FlangePoint, FlangeBranchError> {
        let mut c = V6::zeros();
        c[5] = 1.0;
        let mut stats = Stats::default();
        let mesh = point.mesh.refined(factor);
        self.section(&c, point.u[5], &point.u, &point.tangent, &mesh, &mut stats)
    }
}

/// The Illinois method on `Γ(x)/Γ0 − target` for sections `x ∈ [0, 1]` from `lo` (the orbit
/// at 0, or `None` for the Hopf point) to `hi` (the orbit at `x = 1`): the orbit where Γ is
/// reached to 1e-12, `None` if the ends do not bracket the target or Γ was not reached.
fn illinois(
    mut solve: impl FnMut(f64, &mut Stats) -> Result<FlangePoint, FlangeBranchError>,
    lo: Sample<Option<FlangePoint>>,
    hi: &FlangePoint,
    target: f64,
    stats: &mut Stats,
) -> Result<Option<FlangePoint>, FlangeBranchError> {
    let hi = Sample {
        x: 1.0,
        f: hi.u[5] - target,
        point: Some(hi.clone()),
    };
    let tol = Tolerances {
        f: 1e-13 * target,
        x: 1e-15,
        max_iterations: 80,
    };
    let root = roots::illinois(lo, hi, &tol, |x, _, _| {
        let p = solve(x, stats)?;
        Ok((p.u[5] - target, Some(p)))
    })?;
    Ok(root
        .filter(|r| r.best.f.abs() <= 1e-12 * target)
        .and_then(|r| r.best.point))
}

impl FlangeBranch {
    /// The computed orbits and the located special points, in order along the branch (each
    /// special point before the orbit of its `index`; several between the same two orbits in
    /// order of distance from the first).
    pub fn nodes(&self) -> Vec<&FlangePoint> {
        let mut out: Vec<&FlangePoint> =
            Vec::with_capacity(self.points.len() + self.special_points.len());
        for (i, p) in self.points.iter().enumerate() {
            let mut sp: Vec<&FlangePoint> = self
                .special_points
                .iter()
                .filter(|sp| sp.index == i)
                .map(|sp| &sp.orbit)
                .collect();
            if let Some(prev) = out.last().copied() {
                let d = |q: &FlangePoint| (q.u - prev.u).norm();
                sp.sort_by(|a, b| d(a).total_cmp(&d(b)));
            }
            out.extend(sp);
            out.push(p);
        }
        out
    }

    /// The critical speeds (see the module documentation).
    pub fn critical_speeds(&self) -> CriticalSpeeds {
        let v0 = self.hopf.critical_speed;
        let mut best: Option<(f64, String, Option<f64>)> = if self.hopf.supercritical {
            Some((v0, "hopf".into(), Some(HOPF_RELATIVE_ERROR * v0)))
        } else {
            None
        };
        let mut consider = |v: f64, from: &str, error: Option<f64>| {
            if best.as_ref().is_none_or(|(b, _, _)| v < *b) {
                best = Some((v, from.to_string(), error));
            }
        };
        for p in self.points.iter().filter(|p| p.stable) {
            consider(p.speed, "point", None);
        }
        for sp in &self.special_points {
            let before = self.points[sp.index - 1].stable;
            if before || sp.stable_after {
                consider(sp.speed.value, sp.kind.name(), Some(sp.speed.error));
            }
        }
        let bistable_range = best
            .as_ref()
            .and_then(|(v, _, _)| (*v < v0).then_some([*v, v0]));
        CriticalSpeeds {
            linear: v0,
            nonlinear: best.as_ref().map(|b| b.0),
            nonlinear_error: best.as_ref().and_then(|b| b.2),
            nonlinear_from: best.map(|b| b.1).unwrap_or_else(|| "unresolved".into()),
            bistable_range,
            branch_min_speed: self
                .points
                .iter()
                .map(|p| p.speed)
                .chain(self.special_points.iter().map(|sp| sp.speed.value))
                .fold(v0, f64::min),
        }
    }
}

/// Simulates the wheelset (with its flange) at `gamma` from `x0` for `duration` s in steps of
/// Smallest arclength step before the flanged branch gives up.
const MIN_STEP: f64 = 1e-7;

/// `u` as the engine's vector.
fn dv(u: &V6) -> DVector<f64> {
    DVector::from_column_slice(u.as_slice())
}

/// The flanged branch's steps as a curve of the engine: each correction on the mesh graded
/// from the last orbit's nodes, re-solved on its own mesh ([`Problem::correct_remeshed`]).
struct Steps<'p, 'a> {
    problem: &'p Problem<'a>,
    settings: &'p BranchSettings,
    /// The nodes of the last accepted orbit: the next step's mesh.
    last_nodes: Vec<(f64, f64)>,
    stats: Stats,
}

/// A corrected step of the flanged branch.
type StepSolved = trace::Solve<Step>;

/// What the flanged branch keeps of a corrected step.
struct Step {
    v: V6,
    ev: Eval,
    residual: f64,
    mesh: Mesh,
}

impl trace::Curve for Steps<'_, '_> {
    type Solved = StepSolved;
    type Point = FlangePoint;
    type Special = ();
    type Failure = FlangeBranchError;
    type Error = FlangeBranchError;
    type Bound = End;

    fn correct(
        &mut self,
        guess: DVector<f64>,
        plane: &trace::Hyperplane,
    ) -> Result<StepSolved, FlangeBranchError> {
        let pr = self.problem;
        let mesh = Mesh::graded(&pr.flange, &self.last_nodes, &pr.spec);
        let constraint = Constraint {
            c: V6::from_column_slice(plane.c.as_slice()),
            value: plane.value,
        };
        let guess = V6::from_column_slice(guess.as_slice());
        let (v, iterations, ev, residual, mesh) =
            pr.correct_remeshed(guess, &constraint, &mesh, &mut self.stats)?;
        Ok(StepSolved {
            u: dv(&v),
            rows: DMatrix::from_column_slice(5, 6, ev.j.as_slice()),
            iterations,
            of: Step {
                v,
                ev,
                residual,
                mesh,
            },
        })
    }

    fn start_failed(&mut self, cause: FlangeBranchError) -> FlangeBranchError {
        cause
    }

    fn point(
        &mut self,
        s: &StepSolved,
        t: &DVector<f64>,
        _step: f64,
    ) -> Result<FlangePoint, FlangeBranchError> {
        let t = V6::from_column_slice(t.as_slice());
        let pt = self.problem.make_point(
            &s.of.v,
            s.of.ev.clone(),
            t,
            s.iterations,
            s.of.residual,
            &s.of.mesh,
            &mut self.stats,
        )?;
        self.last_nodes.clone_from(&pt.nodes);
        Ok(pt)
    }

    fn bound(&self, pt: &FlangePoint) -> Option<End> {
        crate::branch::bound(self.settings, pt.gamma_ratio, pt.lateral_amplitude).map(|b| match b {
            crate::branch::Bound::MaxSpeedRatio => End::MaxSpeedRatio,
            crate::branch::Bound::MaxLateralAmplitude => End::MaxLateralAmplitude,
        })
    }

    /// None: the flanged branch locates its special points after the loop, each confirmed on
    /// refined meshes ([`Problem::locate_all`]).
    fn detect(&mut self, _: &FlangePoint, _: &FlangePoint, _: usize) -> Option<()> {
        None
    }
}

/// at most `h_max` s, returning `max|z|` over each window of `window` s and the end state.
pub fn envelope(
    params: &WheelsetParams,
    gamma: f64,
    x0: &State,
    duration: f64,
    h_max: f64,
    window: f64,
) -> Result<(Vec<f64>, State), OdeError> {
    let sys = Wheelset { params, gamma };
    let per = (window / h_max).ceil() as usize;
    let h = window / per as f64;
    let windows = (duration / window).round() as usize;
    let mut stats = Stats::default();
    let mut x = *x0;
    let mut out = Vec::with_capacity(windows);
    for w in 0..windows {
        let mut m = 0.0f64;
        for i in 0..per {
            x = crate::ode::step(&sys, &x, h, &mut stats)
                .map_err(|e| e.at((w * per + i) as f64 * h))?;
            m = m.max(x[0].abs());
        }
        out.push(m);
    }
    Ok((out, x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(a: C64, b: C64, c: C64) -> [C64; 4] {
        [C64::new(1.0, 0.0), a, b, c]
    }

    #[test]
    fn test_functions_change_sign_at_each_kind_of_crossing() {
        let r = |x: f64| C64::new(x, 0.0);
        let changes = |a: [f64; 4], b: [f64; 4], k: usize| a[k].signum() != b[k].signum();
        // a real multiplier through +1 (fold or branch point)
        let (a, b) = (
            test_functions(&ms(r(0.99), r(1e-16), r(0.0)), 0.1),
            test_functions(&ms(r(1.01), r(1e-16), r(0.0)), 0.1),
        );
        assert!(changes(a, b, 1) && !changes(a, b, 2) && a[3].is_nan());
        // through -1: period doubling only
        let (a, b) = (
            test_functions(&ms(r(-0.98), r(0.3), r(0.0)), 0.1),
            test_functions(&ms(r(-1.02), r(0.3), r(0.0)), 0.1),
        );
        assert!(changes(a, b, 2) && !changes(a, b, 1));
        // a complex pair through the unit circle: torus only
        let pair = |rad: f64| {
            let z = C64::from_polar(rad, 1.1);
            ms(z, z.conj(), r(1e-12))
        };
        let (a, b) = (
            test_functions(&pair(0.97), 0.1),
            test_functions(&pair(1.03), 0.1),
        );
        assert!(changes(a, b, 3) && !changes(a, b, 1) && !changes(a, b, 2));
        // the tangent's Γ component is the fold's
        let (a, b) = (
            test_functions(&pair(0.97), 0.1),
            test_functions(&pair(0.97), -0.1),
        );
        assert!(changes(a, b, 0) && !changes(a, b, 3));
    }
}
