//! Serde mirrors of the interface package `msg/` (`hopf_wheelset_msgs`), field for field and in
//! the same order: CDR is positional, so the order *is* the wire format. `tests/msg_layout.rs`
//! parses `msg/**/*.msg|srv` and checks every struct here against its file.
//!
//! Each struct carries `#[serde(rename = "<ROS type name>")]` so that the layout test can match
//! it to its `.msg`; the names of fields are the CLI's JSON keys.

use crate::config::{Config, PARAMS};
use crate::continuation;
use crate::hopf;
use crate::orbit::{self, Sample as CoreSample};
use crate::simulate;
use crate::weber;
use ros2_client::Message;
use serde::{Deserialize, Serialize};

/// An orbit message (`$ty`) from the core's one orbit record `$o`
/// ([`crate::periodic::orbit::OrbitSummary`]): the fields every orbit message shares, then the
/// message's own `{ … }`.
macro_rules! from_summary {
    ($ty:ident, $o:expr, { $($own:tt)* }) => {{
        let o: &crate::periodic::orbit::OrbitSummary = $o;
        $ty {
            epsilon: o.epsilon,
            gamma: o.gamma,
            gamma_ratio: o.gamma_ratio,
            speed: o.speed,
            period: o.period,
            lateral_amplitude: o.lateral_amplitude,
            lateral_velocity_amplitude: o.lateral_velocity_amplitude,
            yaw_amplitude: o.yaw_amplitude,
            yaw_rate_amplitude: o.yaw_rate_amplitude,
            iterations: u32::try_from(o.iterations).unwrap_or(u32::MAX),
            residual: o.residual,
            floquet_multiplier: cx(o.floquet_multiplier),
            multipliers: o.multipliers.map(cx),
            stable: o.stable,
            initial_state: o.initial_state,
            $($own)*
        }
    }};
}

/// ROS package name of the interfaces.
pub const PACKAGE: &str = "hopf_wheelset_msgs";

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "builtin_interfaces/Time")]
pub struct Time {
    /// Seconds since the Unix epoch.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// The current system time.
    pub fn now() -> Self {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self {
            sec: i32::try_from(d.as_secs()).unwrap_or(i32::MAX),
            nanosec: d.subsec_nanos(),
        }
    }

    /// The time `ns` nanoseconds after the Unix epoch (saturating at `i32::MAX` seconds).
    pub fn from_nanos(ns: i64) -> Self {
        Self {
            sec: i32::try_from(ns.div_euclid(1_000_000_000)).unwrap_or(i32::MAX),
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "std_msgs/Header")]
pub struct Header {
    /// When the data was produced.
    pub stamp: Time,
    /// Coordinate frame (unused by this node: empty).
    pub frame_id: String,
}

impl Header {
    /// A header stamped now (the node's ROS time: simulated with `use_sim_time`, see
    /// [`super::sim_time`]), without a frame.
    pub fn now() -> Self {
        Self {
            stamp: super::sim_time::simulated_nanos().map_or_else(Time::now, Time::from_nanos),
            frame_id: String::new(),
        }
    }
}

/// `hopf_wheelset_msgs/Complex`: an eigenvalue (1/s) or a Floquet multiplier (dimensionless).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Complex")]
pub struct Complex {
    /// Real part (1/s for an eigenvalue, dimensionless for a multiplier).
    pub re: f64,
    /// Imaginary part (same unit as `re`).
    pub im: f64,
}

/// `hopf_wheelset_msgs/Sample`: the state at one time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Sample")]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Lateral displacement `z = y/b` (dimensionless).
    pub z: f64,
    /// `ż` (1/s).
    pub z_dot: f64,
    /// Yaw angle (rad).
    pub theta: f64,
    /// Yaw rate (rad/s).
    pub theta_dot: f64,
}

impl From<&CoreSample> for Sample {
    fn from(s: &CoreSample) -> Self {
        Self {
            t: s.t,
            z: s.z,
            z_dot: s.z_dot,
            theta: s.theta,
            theta_dot: s.theta_dot,
        }
    }
}

/// Which parameter set a result was computed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamsId {
    /// 0 for the start-up set, +1 per accepted change.
    pub revision: u32,
    /// [`parameters_hash`] of the set.
    pub hash: u64,
}

/// The parameters of the computation, in [`PARAMS`] order (not the node's monitor settings,
/// [`crate::config::Group::Monitor`]).
pub fn computation_params() -> impl Iterator<Item = &'static crate::config::ParamSpec> {
    PARAMS.iter().filter(|p| p.group.computation())
}

/// FNV-1a 64 over the IEEE-754 bits of every parameter value of the computation, in [`PARAMS`]
/// order: equal sets give equal hashes on every machine.
pub fn parameters_hash(config: &Config) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in PARAMS.iter().filter(|p| p.group.computation()) {
        let v = config.get(p.name).unwrap_or(f64::NAN);
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// `hopf_wheelset_msgs/ResultStatus`: whether one result of a parameter revision is valid.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename = "ResultStatus")]
pub struct ResultStatus {
    /// [`ResultStatus::PENDING`], [`ResultStatus::VALID`] or [`ResultStatus::FAILED`]
    pub state: u8,
    /// why it failed (empty unless FAILED)
    pub reason: String,
}

impl ResultStatus {
    /// Being computed (not yet published for this revision).
    pub const PENDING: u8 = 0;
    /// Computed: the message's numbers belong to this revision.
    pub const VALID: u8 = 1;
    /// The computation failed for this revision: no numbers, `reason` says why.
    pub const FAILED: u8 = 2;
    /// A valid result.
    pub fn valid() -> Self {
        Self {
            state: Self::VALID,
            reason: String::new(),
        }
    }
    /// A failed computation, with its reason.
    pub fn failed(reason: impl Into<String>) -> Self {
        Self {
            state: Self::FAILED,
            reason: reason.into(),
        }
    }
}

/// `hopf_wheelset_msgs/HopfPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "HopfPoint")]
pub struct HopfPoint {
    /// stamp: when the computation finished
    pub header: Header,
    /// 0 for the start-up set, +1 for every accepted parameter change
    pub parameters_revision: u32,
    /// FNV-1a 64 of the parameter values (the little-endian bytes of each value's IEEE-754 bits, in
    /// parameter_names order)
    pub parameters_hash: u64,
    /// every node parameter, in `hopf-wheelset params` order
    pub parameter_names: Vec<String>,
    /// their values (SI units as listed by `hopf-wheelset params`)
    pub parameter_values: Vec<f64>,
    /// reciprocal speed at the bifurcation, Gamma0 (1/s)
    pub gamma0: f64,
    /// angular frequency of the critical pair (rad/s)
    pub beta: f64,
    /// period of the linear oscillation at onset, T0 = 2 pi/beta (s)
    pub period0: f64,
    /// critical speed V0 = f k/(m Gamma0) (m/s)
    pub critical_speed: f64,
    /// alpha' = Re delta'(0) = d Re(critical eigenvalue)/d mu at mu = Gamma - Gamma0 = 0, eq. (12)
    /// (dimensionless); < 0: unstable above V0
    pub alpha_prime: f64,
    /// beta' = Im delta'(0), eq. (12) (dimensionless)
    pub beta_prime: f64,
    /// eigenvalues of A0 (1/s): i beta, -i beta, then the fast pair
    pub eigenvalues: [Complex; 4],
    /// c1 of eq. (62) (dimensionless)
    pub c1: f64,
    /// the paper's stability expression (64) (only its sign matters); > 0: stable orbits
    pub criterion_64: f64,
    /// bound (76): p3 < p3_bound_ratio h3 (or > when p3_bound_upper is false)
    pub p3_bound_ratio: f64,
    /// whether (76) is an upper bound on p3
    pub p3_bound_upper: bool,
    /// first Lyapunov coefficient l1 (dimensionless); < 0: supercritical
    pub first_lyapunov: f64,
    /// l1 < 0: stable orbits bifurcate at speeds above V0
    pub supercritical: bool,
    /// leading-order mu(epsilon)/epsilon^2 predicted by l1 (1/s)
    pub eta0: f64,
    /// leading-order max|z|/epsilon (dimensionless)
    pub lateral_amplitude_per_epsilon: f64,
    /// `~/branch` (Weber's branch) of this revision
    pub branch_status: ResultStatus,
    /// `~/continued_branch` (what `~/get_orbit` answers from) of this revision
    pub continued_branch_status: ResultStatus,
    /// `~/time_series` of this revision
    pub time_series_status: ResultStatus,
}
impl Message for HopfPoint {}

impl HopfPoint {
    /// The message for a Hopf point computed from `config` (parameter set `id`).
    pub fn new(header: Header, id: ParamsId, config: &Config, h: &hopf::HopfPoint) -> Self {
        Self {
            header,
            parameters_revision: id.revision,
            parameters_hash: id.hash,
            parameter_names: computation_params().map(|p| p.name.to_string()).collect(),
            parameter_values: computation_params()
                .map(|p| config.get(p.name).unwrap_or(f64::NAN))
                .collect(),
            gamma0: h.gamma0,
            beta: h.beta,
            period0: h.period0,
            critical_speed: h.critical_speed,
            alpha_prime: h.alpha_prime,
            beta_prime: h.beta_prime,
            eigenvalues: h.eigenvalues.map(|e| Complex { re: e.re, im: e.im }),
            c1: h.c1,
            criterion_64: h.criterion_64,
            p3_bound_ratio: h.p3_bound_ratio,
            p3_bound_upper: h.p3_bound_upper,
            first_lyapunov: h.first_lyapunov,
            supercritical: h.supercritical,
            eta0: h.eta0,
            lateral_amplitude_per_epsilon: h.lateral_amplitude_per_epsilon,
            branch_status: ResultStatus::default(),
            continued_branch_status: ResultStatus::default(),
            time_series_status: ResultStatus::default(),
        }
    }
}

/// `hopf_wheelset_msgs/BranchPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BranchPoint")]
pub struct BranchPoint {
    /// stamp: when this point was computed
    pub header: Header,
    /// parameter set of the computation (see HopfPoint)
    pub parameters_revision: u32,
    /// position in the sweep, from 0
    pub index: u32,
    /// amplitude parameter epsilon (dimensionless)
    pub epsilon: f64,
    /// mu = Gamma - Gamma0 (1/s)
    pub mu: f64,
    /// reciprocal speed Gamma (1/s)
    pub gamma: f64,
    /// Gamma/Gamma0 = V0/V (dimensionless)
    pub gamma_ratio: f64,
    /// forward speed V (m/s)
    pub speed: f64,
    /// period T (s)
    pub period: f64,
    /// max|z| over one period (dimensionless, y/b)
    pub lateral_amplitude: f64,
    /// max|dz/dt| (1/s)
    pub lateral_velocity_amplitude: f64,
    /// max|theta| (rad)
    pub yaw_amplitude: f64,
    /// max|dtheta/dt| (rad/s)
    pub yaw_rate_amplitude: f64,
    /// iterations of Weber's scheme (44) used
    pub iterations: u32,
    /// true for every reported point
    pub converged: bool,
    /// final closure |x(T) - s|/|s| (dimensionless)
    pub residual: f64,
    /// observed ratio of successive updates of the iteration
    pub contraction_rate: f64,
    /// the non-trivial Floquet multiplier of largest modulus
    pub floquet_multiplier: Complex,
    /// all four Floquet multipliers, the trivial one (= 1) first
    pub multipliers: [Complex; 4],
    /// every non-trivial multiplier inside the unit circle
    pub stable: bool,
    /// initial state s = (z, dz/dt, theta, dtheta/dt) of the orbit
    pub initial_state: [f64; 4],
    /// w of eq. (37) (same units as the state)
    pub w: [f64; 4],
    /// eta = mu/epsilon^2 (1/s)
    pub eta: f64,
    /// P = (T - T0)/epsilon^2 (s)
    pub p_correction: f64,
}
impl Message for BranchPoint {}

impl BranchPoint {
    /// The message for point number `index` of a sweep, with the orbit's Floquet multipliers
    /// and stability.
    pub fn new(header: Header, revision: u32, index: usize, p: &weber::BranchPoint) -> Self {
        from_summary!(Self, &p.orbit, {
            header,
            parameters_revision: revision,
            index: u32::try_from(index).unwrap_or(u32::MAX),
            mu: p.mu,
            converged: p.converged,
            contraction_rate: p.contraction_rate,
            w: p.w,
            eta: p.eta,
            p_correction: p.p_correction,
        })
    }
}

/// `hopf_wheelset_msgs/Branch`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Branch")]
pub struct Branch {
    /// stamp: when the computation finished
    pub header: Header,
    /// the Hopf point the branch starts from (with the parameter set)
    pub hopf: HopfPoint,
    /// converged orbits, in increasing epsilon
    pub points: Vec<BranchPoint>,
    /// true if Weber's iteration stopped converging before epsilon_max
    pub stopped: bool,
    /// epsilon of the failed attempt (NaN when not stopped)
    pub stop_epsilon: f64,
    /// why it stopped (empty when not stopped)
    pub stop_reason: String,
    /// wall-clock time of the computation (s)
    pub compute_time: f64,
    /// VALID, or FAILED for `hopf.parameters_revision` (then `points` is empty)
    pub status: ResultStatus,
}
impl Message for Branch {}

impl Branch {
    /// The message for a whole sweep computed from `config` in `compute_time` seconds.
    pub fn new(id: ParamsId, config: &Config, b: &weber::Branch, compute_time: f64) -> Self {
        let header = Header::now();
        Self {
            hopf: HopfPoint::new(header.clone(), id, config, &b.hopf),
            points: b
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| BranchPoint::new(header.clone(), id.revision, i, p))
                .collect(),
            stopped: b.stopped.is_some(),
            stop_epsilon: b.stopped.as_ref().map_or(f64::NAN, |s| s.epsilon),
            stop_reason: b
                .stopped
                .as_ref()
                .map(|s| s.to_string())
                .unwrap_or_default(),
            compute_time,
            header,
            status: ResultStatus::valid(),
        }
    }

    /// The message saying that Weber's branch failed for the parameter set of `hopf` (no orbits).
    pub fn failed(hopf: HopfPoint, reason: &str, compute_time: f64) -> Self {
        Self {
            header: Header::now(),
            hopf,
            points: Vec::new(),
            stopped: false,
            stop_epsilon: f64::NAN,
            stop_reason: String::new(),
            compute_time,
            status: ResultStatus::failed(reason),
        }
    }
}

/// `hopf_wheelset_msgs/ContinuationPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "ContinuationPoint")]
pub struct ContinuationPoint {
    /// Weber's amplitude parameter eps = p^T s (s: the orbit's initial state, p: Weber's unit
    /// direction; dimensionless)
    pub epsilon: f64,
    /// mu = Gamma - Gamma0 (1/s)
    pub mu: f64,
    /// reciprocal speed Gamma (1/s)
    pub gamma: f64,
    /// Gamma/Gamma0 = V0/V (dimensionless)
    pub gamma_ratio: f64,
    /// forward speed V (m/s)
    pub speed: f64,
    /// period T (s)
    pub period: f64,
    /// max|z| over one period (dimensionless, y/b)
    pub lateral_amplitude: f64,
    /// max|dz/dt| (1/s)
    pub lateral_velocity_amplitude: f64,
    /// max|theta| (rad)
    pub yaw_amplitude: f64,
    /// max|dtheta/dt| (rad/s)
    pub yaw_rate_amplitude: f64,
    /// Newton iterations of the corrector
    pub iterations: u32,
    /// true for every reported point
    pub converged: bool,
    /// closure |x(T; s) - s|/|s| (dimensionless)
    pub residual: f64,
    /// the non-trivial Floquet multiplier of largest modulus
    pub floquet_multiplier: Complex,
    /// all four Floquet multipliers, the trivial one (= 1) first
    pub multipliers: [Complex; 4],
    /// every non-trivial multiplier inside the unit circle
    pub stable: bool,
    /// initial state (z, dz/dt, theta, dtheta/dt), z(0) = 0
    pub initial_state: [f64; 4],
    /// arclength step that led to this point (scaled units)
    pub step: f64,
    /// dGamma/ds of the unit tangent (scaled); a sign change marks a fold
    pub tangent_gamma: f64,
}
impl Message for ContinuationPoint {}

/// A complex number as the message carries it.
pub fn cx(z: num_complex::Complex64) -> Complex {
    Complex { re: z.re, im: z.im }
}

impl From<&continuation::ContinuationPoint> for ContinuationPoint {
    fn from(p: &continuation::ContinuationPoint) -> Self {
        from_summary!(Self, &p.orbit, {
            mu: p.mu,
            converged: p.converged,
            step: p.step,
            tangent_gamma: p.tangent_gamma,
        })
    }
}

/// `hopf_wheelset_msgs/SpecialPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "SpecialPoint")]
pub struct SpecialPoint {
    /// fold | branch_point | period_doubling | torus
    pub kind: String,
    /// index in ContinuedBranch.points of the point after the crossing
    pub index: u32,
    /// forward speed there (m/s), located and extrapolated from the refined discretisations,
    /// to the digits its error supports
    pub speed: f64,
    /// its error estimate (m/s)
    pub speed_error: f64,
    /// max|z| there (dimensionless), on the branch's discretisation
    pub lateral_amplitude: f64,
    /// stability after the crossing
    pub stable_after: bool,
}
impl Message for SpecialPoint {}

/// The snake_case name serde gives a unit enum variant (the CLI's JSON spelling).
fn json_name<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(serde_json::Value::Object(m)) => m.keys().next().cloned().unwrap_or_default(),
        _ => String::new(),
    }
}

impl From<&continuation::SpecialPoint> for SpecialPoint {
    fn from(p: &continuation::SpecialPoint) -> Self {
        Self {
            kind: json_name(&p.kind),
            index: u32::try_from(p.index).unwrap_or(u32::MAX),
            speed: p.speed.shown(),
            speed_error: p.speed.shown_error(),
            lateral_amplitude: p.orbit.lateral_amplitude,
            stable_after: p.stable_after,
        }
    }
}

/// `hopf_wheelset_msgs/ContinuedBranch`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "ContinuedBranch")]
pub struct ContinuedBranch {
    /// stamp: when the computation finished
    pub header: Header,
    /// the Hopf point (with the parameter set, see HopfPoint)
    pub hopf: HopfPoint,
    /// the orbits, in order along the branch
    pub points: Vec<ContinuationPoint>,
    /// folds and multiplier crossings
    pub special_points: Vec<SpecialPoint>,
    /// why it ended: max_speed_ratio | max_lateral_amplitude | max_points | step_too_small
    pub end: String,
    /// for step_too_small: what failed (empty otherwise)
    pub end_detail: String,
    /// predictor-corrector steps tried (accepted and rejected)
    pub steps_tried: u32,
    /// Newton iterations in all
    pub newton_iterations: u32,
    /// wall-clock time of the continuation (s)
    pub compute_time: f64,
    /// VALID, or FAILED for `hopf.parameters_revision` (then `points` and `special_points` are
    /// empty)
    pub status: ResultStatus,
}
impl Message for ContinuedBranch {}

impl ContinuedBranch {
    /// The message for a continued branch computed from `config` in `compute_time` seconds.
    pub fn new(
        id: ParamsId,
        config: &Config,
        b: &continuation::ContinuationBranch,
        compute_time: f64,
    ) -> Self {
        let header = Header::now();
        Self {
            hopf: HopfPoint::new(header.clone(), id, config, &b.hopf),
            points: b.points.iter().map(ContinuationPoint::from).collect(),
            special_points: b.special_points.iter().map(SpecialPoint::from).collect(),
            end: json_name(&b.end),
            end_detail: match &b.end {
                continuation::EndReason::StepTooSmall(why) => why.to_string(),
                _ => String::new(),
            },
            steps_tried: u32::try_from(b.steps_tried).unwrap_or(u32::MAX),
            newton_iterations: u32::try_from(b.newton_iterations).unwrap_or(u32::MAX),
            compute_time,
            header,
            status: ResultStatus::valid(),
        }
    }

    /// The message saying that the continuation failed for the parameter set of `hopf`.
    pub fn failed(hopf: HopfPoint, reason: &str, compute_time: f64) -> Self {
        Self {
            header: Header::now(),
            hopf,
            points: Vec::new(),
            special_points: Vec::new(),
            end: String::new(),
            end_detail: String::new(),
            steps_tried: 0,
            newton_iterations: 0,
            compute_time,
            status: ResultStatus::failed(reason),
        }
    }
}

/// `hopf_wheelset_msgs/TimeSeries`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "TimeSeries")]
pub struct TimeSeries {
    /// stamp: when the simulation finished
    pub header: Header,
    /// parameter set of the computation (see HopfPoint)
    pub parameters_revision: u32,
    /// forward speed V (m/s)
    pub speed: f64,
    /// reciprocal speed Gamma = f k/(m V) (1/s)
    pub gamma: f64,
    /// simulated duration (s)
    pub duration: f64,
    /// V0 of the same parameter set (m/s), for reference
    pub critical_speed: f64,
    /// (z, dz/dt, theta, dtheta/dt) at t = 0
    pub initial_state: [f64; 4],
    /// at t = duration i/(n - 1), i = 0 .. n-1
    pub samples: Vec<Sample>,
    /// VALID, or FAILED for `parameters_revision` (then `samples` is empty)
    pub status: ResultStatus,
}
impl Message for TimeSeries {}

impl TimeSeries {
    /// The message for a simulated series; `critical_speed` is V0 of the same parameter set.
    pub fn new(revision: u32, ts: &simulate::TimeSeries, critical_speed: f64) -> Self {
        Self {
            header: Header::now(),
            parameters_revision: revision,
            speed: ts.speed,
            gamma: ts.gamma,
            duration: ts.duration,
            critical_speed,
            initial_state: ts.initial_state,
            samples: ts.samples.iter().map(Sample::from).collect(),
            status: ResultStatus::valid(),
        }
    }

    /// The message saying that the simulation of parameter revision `revision` (at `config`'s
    /// `simulation_speed`) failed: no samples, the reason in `status`.
    pub fn failed(revision: u32, config: &Config, critical_speed: f64, reason: &str) -> Self {
        let b = &config.branch;
        Self {
            header: Header::now(),
            parameters_revision: revision,
            speed: b.simulation_speed,
            gamma: config.wheelset.gamma_from_speed(b.simulation_speed),
            duration: b.simulation_duration,
            critical_speed,
            initial_state: [b.simulation_initial_z, 0.0, 0.0, 0.0],
            samples: Vec::new(),
            status: ResultStatus::failed(reason),
        }
    }
}

/// Request of `hopf_wheelset_msgs/srv/GetOrbit`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "GetOrbit_Request")]
pub struct GetOrbitRequest {
    /// Forward speed (m/s).
    pub speed: f64,
    /// Samples over one period (0: none).
    pub sample_count: u32,
}
impl Message for GetOrbitRequest {}

/// `hopf_wheelset_msgs/Orbit`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Orbit")]
pub struct Orbit {
    /// forward speed V (m/s)
    pub speed: f64,
    /// reciprocal speed Gamma = f k/(m V) (1/s)
    pub gamma: f64,
    /// Gamma/Gamma0 = V0/V (dimensionless)
    pub gamma_ratio: f64,
    /// Weber's amplitude parameter of the orbit (dimensionless)
    pub epsilon: f64,
    /// period T (s)
    pub period: f64,
    /// max|z| (dimensionless, y/b)
    pub lateral_amplitude: f64,
    /// max|dz/dt| (1/s)
    pub lateral_velocity_amplitude: f64,
    /// max|theta| (rad)
    pub yaw_amplitude: f64,
    /// max|dtheta/dt| (rad/s)
    pub yaw_rate_amplitude: f64,
    /// the non-trivial Floquet multiplier of largest modulus
    pub floquet_multiplier: Complex,
    /// all four Floquet multipliers, the trivial one (= 1) first
    pub multipliers: [Complex; 4],
    /// every non-trivial multiplier inside the unit circle: a wheelset settles on it
    pub stable: bool,
    /// initial state (z, dz/dt, theta, dtheta/dt), z(0) = 0
    pub initial_state: [f64; 4],
    /// Newton iterations of the shooting
    pub iterations: u32,
    /// closure |x(T; s) - s|/|s| (dimensionless)
    pub residual: f64,
    /// z, dz/dt, theta, dtheta/dt over one period, t from 0
    pub samples: Vec<Sample>,
    /// max|y| = b max|z| (m); NaN until [`Orbit::with_si`]
    pub lateral_amplitude_m: f64,
    /// max(max|y| - flange_clearance, 0) (m); 0 without a flange; NaN until [`Orbit::with_si`]
    pub flange_penetration_m: f64,
}
impl Message for Orbit {}

impl From<&orbit::Orbit> for Orbit {
    fn from(o: &orbit::Orbit) -> Self {
        from_summary!(Self, &o.orbit, {
            samples: o.samples.iter().map(Sample::from).collect(),
            lateral_amplitude_m: f64::NAN,
            flange_penetration_m: f64::NAN,
        })
    }
}

impl Orbit {
    /// The orbit with its SI amplitude (m) and flange penetration (m, 0 without a flange) for
    /// the wheelset `p`.
    pub fn with_si(mut self, p: &crate::model::WheelsetParams) -> Self {
        self.lateral_amplitude_m = self.lateral_amplitude * p.semi_gauge;
        self.flange_penetration_m = if p.flange_stiffness > 0.0 {
            (self.lateral_amplitude_m - p.flange_clearance).max(0.0)
        } else {
            0.0
        };
        self
    }

    /// The message for an orbit of the flanged branch (`iterations`: of its corrector; samples
    /// added by the caller).
    pub fn from_flange(o: &crate::branch::flange::FlangePoint) -> Self {
        Self {
            speed: o.speed,
            gamma: o.gamma,
            gamma_ratio: o.gamma_ratio,
            epsilon: f64::NAN,
            period: o.period,
            lateral_amplitude: o.lateral_amplitude,
            lateral_velocity_amplitude: o.lateral_velocity_amplitude,
            yaw_amplitude: o.yaw_amplitude,
            yaw_rate_amplitude: o.yaw_rate_amplitude,
            floquet_multiplier: cx(o.floquet_multiplier),
            multipliers: o.multipliers.map(cx),
            stable: o.stable,
            initial_state: o.initial_state,
            iterations: u32::try_from(o.iterations).unwrap_or(u32::MAX),
            residual: o.residual,
            samples: Vec::new(),
            lateral_amplitude_m: o.lateral_amplitude_m,
            flange_penetration_m: o.flange_penetration_m,
        }
    }
}

/// Response of `hopf_wheelset_msgs/srv/GetOrbit`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "GetOrbit_Response")]
pub struct GetOrbitResponse {
    /// false: no orbit (bad request, outside the branch, ...); message says why
    pub success: bool,
    /// why it failed, or a one-line summary
    pub message: String,
    /// parameter set of the branch used (see HopfPoint)
    pub parameters_revision: u32,
    /// the orbits at that speed, by increasing lateral amplitude (empty on failure)
    pub orbits: Vec<Orbit>,
    /// newest accepted parameter revision; > `parameters_revision`: its branch is still being
    /// computed and this answer is from the older set (`message` says so)
    pub latest_revision: u32,
    /// the branch that answered: [`GetOrbitResponse::CONTINUED`] (no flange) or
    /// [`GetOrbitResponse::FLANGED`] (flange_stiffness > 0)
    pub source: String,
}
impl Message for GetOrbitResponse {}

impl GetOrbitResponse {
    /// A refusal: `success = false`, the reason in `message`, no orbits.
    pub fn failure(revision: u32, message: impl Into<String>) -> Self {
        Self {
            success: false,
            message: message.into(),
            parameters_revision: revision,
            orbits: Vec::new(),
            latest_revision: revision,
            source: String::new(),
        }
    }

    /// `source` of an answer from the continued branch (no flange).
    pub const CONTINUED: &'static str = "continued_branch";
    /// `source` of an answer from the flanged branch.
    pub const FLANGED: &'static str = "flanged_branch";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_hash_changes_with_any_parameter_and_only_then() {
        let a = Config::default();
        let mut b = a;
        assert_eq!(parameters_hash(&a), parameters_hash(&b));
        for p in PARAMS {
            b = a;
            let v = b.get(p.name).unwrap();
            // a choice at its last code steps down instead
            if b.set(p.name, v + 1.0).is_err() {
                b.set(p.name, v - 1.0).unwrap();
            }
            if p.group.computation() {
                assert_ne!(parameters_hash(&a), parameters_hash(&b), "{}", p.name);
            } else {
                // the monitor's settings are not part of the computation
                assert_eq!(parameters_hash(&a), parameters_hash(&b), "{}", p.name);
            }
        }
    }

    #[test]
    fn enum_names_are_the_cli_json_spelling() {
        assert_eq!(json_name(&continuation::SpecialKind::Fold), "fold");
        assert_eq!(json_name(&continuation::SpecialKind::Torus), "torus");
        assert_eq!(json_name(&continuation::SpecialKind::Bautin), "bautin");
        assert_eq!(
            json_name(&continuation::EndReason::MaxSpeedRatio),
            "max_speed_ratio"
        );
        assert_eq!(
            json_name(&continuation::EndReason::StepTooSmall(
                continuation::StepFailure::SingularTangent
            )),
            "step_too_small"
        );
    }
}
