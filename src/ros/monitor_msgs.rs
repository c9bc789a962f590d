//! Serde mirrors of the critical-speed and monitoring messages (`msg/msg/CriticalSpeeds.msg`,
//! `LocatedPoint.msg`, `HuntingState.msg`; re-exported by [`super::messages`], checked field for
//! field by `tests/msg_layout.rs`) and of the standard types the monitor reads and writes:
//! `std_msgs/Float64`, `nav_msgs/Odometry` (with its geometry_msgs parts) and
//! `diagnostic_msgs/DiagnosticArray`.

use super::messages::{Complex, Header, ParamsId, ResultStatus};
use crate::branch::flange::{FlangeBranch, LocatedPoint as CoreLocated};
use ros2_client::Message;
use serde::{Deserialize, Serialize};

fn cx(z: num_complex::Complex64) -> Complex {
    Complex { re: z.re, im: z.im }
}

/// `hopf_wheelset_msgs/LocatedPoint`: a located special point of the flanged branch.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "LocatedPoint")]
pub struct LocatedPoint {
    /// fold | branch_point | period_doubling | torus
    pub kind: String,
    /// index in the branch of the orbit after it
    pub index: u32,
    /// forward speed there (m/s), to the digits its error supports
    pub speed: f64,
    /// its error estimate (m/s)
    pub speed_error: f64,
    /// for a fold: the golden-section location of the speed's extremum (m/s); NaN otherwise
    pub bisection_speed: f64,
    /// period (s), to the digits its error supports
    pub period: f64,
    /// its error estimate (s)
    pub period_error: f64,
    /// max|z| (dimensionless)
    pub lateral_amplitude: f64,
    /// max|y| (m)
    pub lateral_amplitude_m: f64,
    /// max(max|y| − clearance, 0) (m)
    pub flange_penetration_m: f64,
    /// max|θ| (rad)
    pub yaw_amplitude: f64,
    /// the non-trivial multiplier of largest modulus
    pub floquet_multiplier: Complex,
    /// all four multipliers, the trivial one first
    pub multipliers: [Complex; 4],
    /// the test function there
    pub test_function: f64,
    /// stability of the branch after it
    pub stable_after: bool,
}

impl From<&CoreLocated> for LocatedPoint {
    fn from(p: &CoreLocated) -> Self {
        let o = &p.orbit;
        Self {
            kind: p.kind.name().to_string(),
            index: u32::try_from(p.index).unwrap_or(u32::MAX),
            speed: p.speed.shown(),
            speed_error: p.speed.shown_error(),
            bisection_speed: p.bisection_shown().unwrap_or(f64::NAN),
            period: p.period.shown(),
            period_error: p.period.shown_error(),
            lateral_amplitude: o.lateral_amplitude,
            lateral_amplitude_m: p.lateral_amplitude_m.shown(),
            flange_penetration_m: p.penetration_shown(),
            yaw_amplitude: o.yaw_amplitude,
            floquet_multiplier: cx(o.floquet_multiplier),
            multipliers: o.multipliers.map(cx),
            test_function: p.test_function,
            stable_after: p.stable_after,
        }
    }
}

/// `hopf_wheelset_msgs/CriticalSpeeds`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "CriticalSpeeds")]
pub struct CriticalSpeeds {
    /// stamp: when the computation finished
    pub header: Header,
    /// parameter set (see HopfPoint)
    pub parameters_revision: u32,
    /// its hash
    pub parameters_hash: u64,
    /// flange_stiffness > 0
    pub flange: bool,
    /// V0 (m/s)
    pub linear_critical_speed: f64,
    /// whether the branch has a stable orbit (false: unresolved)
    pub has_nonlinear_critical_speed: bool,
    /// lowest speed with a stable orbit (m/s), to the digits its error supports; NaN without one
    pub nonlinear_critical_speed: f64,
    /// its error estimate (m/s); NaN when a computed orbit sets it or there is none
    pub nonlinear_critical_speed_error: f64,
    /// what sets it: hopf | fold | point | … | unresolved
    pub nonlinear_from: String,
    /// a bistable range exists
    pub bistable: bool,
    /// its lower end (m/s; NaN when not bistable)
    pub bistable_min_speed: f64,
    /// its upper end (m/s; NaN when not bistable)
    pub bistable_max_speed: f64,
    /// the located special points
    pub special_points: Vec<LocatedPoint>,
    /// orbits along the branch
    pub branch_points: u32,
    /// why the branch ended
    pub end: String,
    /// lowest speed of any orbit on the branch (m/s; NaN when failed)
    pub branch_min_speed: f64,
    /// wall-clock time (s)
    pub compute_time: f64,
    /// VALID or FAILED
    pub status: ResultStatus,
}
impl Message for CriticalSpeeds {}

impl CriticalSpeeds {
    /// The message for the flanged branch `b` of parameter set `id` (`flange`: stiffness > 0).
    pub fn new(id: ParamsId, flange: bool, b: &FlangeBranch, compute_time: f64) -> Self {
        let c = b.critical_speeds().shown();
        let [lo, hi] = c.bistable_range.unwrap_or([f64::NAN; 2]);
        Self {
            header: Header::now(),
            parameters_revision: id.revision,
            parameters_hash: id.hash,
            flange,
            linear_critical_speed: c.linear,
            has_nonlinear_critical_speed: c.nonlinear.is_some(),
            nonlinear_critical_speed: c.nonlinear.unwrap_or(f64::NAN),
            nonlinear_critical_speed_error: c.nonlinear_error.unwrap_or(f64::NAN),
            nonlinear_from: c.nonlinear_from.clone(),
            bistable: c.bistable_range.is_some(),
            bistable_min_speed: lo,
            bistable_max_speed: hi,
            special_points: b.special_points.iter().map(LocatedPoint::from).collect(),
            branch_points: u32::try_from(b.points.len()).unwrap_or(u32::MAX),
            end: match &b.end {
                crate::branch::flange::End::StepTooSmall(why) => format!("step_too_small: {why}"),
                e => e.name().into(),
            },
            branch_min_speed: c.branch_min_speed,
            compute_time,
            status: ResultStatus::valid(),
        }
    }

    /// The message saying that the branch of parameter set `id` failed: no numbers.
    pub fn failed(id: ParamsId, flange: bool, reason: &str, compute_time: f64) -> Self {
        Self {
            header: Header::now(),
            parameters_revision: id.revision,
            parameters_hash: id.hash,
            flange,
            linear_critical_speed: f64::NAN,
            has_nonlinear_critical_speed: false,
            nonlinear_critical_speed: f64::NAN,
            nonlinear_critical_speed_error: f64::NAN,
            nonlinear_from: String::new(),
            bistable: false,
            bistable_min_speed: f64::NAN,
            bistable_max_speed: f64::NAN,
            special_points: Vec::new(),
            branch_points: 0,
            end: String::new(),
            branch_min_speed: f64::NAN,
            compute_time,
            status: ResultStatus::failed(reason),
        }
    }
}

/// `hopf_wheelset_msgs/HuntingState`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "HuntingState")]
pub struct HuntingState {
    /// the input's stamp (Odometry) or the time of receipt (Float64)
    pub header: Header,
    /// forward_speed | odom
    pub source: String,
    /// the sample as received (m/s, signed)
    pub measured_speed: f64,
    /// |measured_speed| (m/s)
    pub speed: f64,
    /// V0 (m/s)
    pub linear_critical_speed: f64,
    /// (m/s); NaN without one
    pub nonlinear_critical_speed: f64,
    /// [`HuntingState::STABLE`] …
    pub regime: u8,
    /// nonlinear_critical_speed − speed (m/s)
    pub margin: f64,
    /// a stable hunting orbit at this speed
    pub has_orbit: bool,
    /// its max|y| (m)
    pub lateral_amplitude: f64,
    /// its max|θ| (rad)
    pub yaw_amplitude: f64,
    /// its period (s)
    pub period: f64,
    /// 1/period (Hz)
    pub frequency: f64,
    /// error bound of lateral_amplitude (m)
    pub lateral_amplitude_error: f64,
    /// error bound of yaw_amplitude (rad)
    pub yaw_amplitude_error: f64,
    /// error bound of period (s)
    pub period_error: f64,
    /// BISTABLE: the unstable orbit's max|y| (m); NaN otherwise
    pub threshold_lateral_amplitude: f64,
    /// parameter set of the branch used
    pub parameters_revision: u32,
    /// newest accepted parameter revision
    pub latest_revision: u32,
}
impl Message for HuntingState {}

impl HuntingState {
    /// Below the nonlinear critical speed.
    pub const STABLE: u8 = 0;
    /// Between the nonlinear critical speed and V0.
    pub const BISTABLE: u8 = 1;
    /// At or above V0.
    pub const HUNTING: u8 = 2;
    /// No valid branch for the current revision.
    pub const UNKNOWN: u8 = 3;
    /// Below V0, the nonlinear critical speed not resolved (a subcritical branch with no
    /// stable orbit as far as it was computed): see [`crate::hunting::Regime::Unresolved`].
    pub const UNRESOLVED: u8 = 4;
}

/// `std_msgs/Float64`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "std_msgs/Float64")]
pub struct Float64 {
    /// the value
    pub data: f64,
}
impl Message for Float64 {}

/// `geometry_msgs/Vector3`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "geometry_msgs/Vector3")]
pub struct Vector3 {
    /// x
    pub x: f64,
    /// y
    pub y: f64,
    /// z
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "geometry_msgs/Quaternion")]
pub struct Quaternion {
    /// x
    pub x: f64,
    /// y
    pub y: f64,
    /// z
    pub z: f64,
    /// w
    pub w: f64,
}

/// A `float64[36]` covariance. serde derives arrays up to 32 elements; CDR writes a fixed array
/// as its elements one after the other, exactly as these two fields are written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Covariance36 {
    /// elements 0–31
    pub head: [f64; 32],
    /// elements 32–35
    pub tail: [f64; 4],
}

/// `geometry_msgs/Pose` (position as a Vector3-shaped Point).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "geometry_msgs/Pose")]
pub struct Pose {
    /// position (m)
    pub position: Vector3,
    /// orientation
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "geometry_msgs/PoseWithCovariance")]
pub struct PoseWithCovariance {
    /// the pose
    pub pose: Pose,
    /// row-major 6×6
    pub covariance: Covariance36,
}

/// `geometry_msgs/Twist`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "geometry_msgs/Twist")]
pub struct Twist {
    /// linear velocity (m/s); x is forward (REP-103)
    pub linear: Vector3,
    /// angular velocity (rad/s)
    pub angular: Vector3,
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "geometry_msgs/TwistWithCovariance")]
pub struct TwistWithCovariance {
    /// the twist
    pub twist: Twist,
    /// row-major 6×6
    pub covariance: Covariance36,
}

/// `nav_msgs/Odometry`: the forward speed is `twist.twist.linear.x` (m/s, in `child_frame_id`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "nav_msgs/Odometry")]
pub struct Odometry {
    /// stamp and frame of the pose
    pub header: Header,
    /// frame of the twist
    pub child_frame_id: String,
    /// the pose
    pub pose: PoseWithCovariance,
    /// the twist
    pub twist: TwistWithCovariance,
}
impl Message for Odometry {}

/// `diagnostic_msgs/KeyValue`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "diagnostic_msgs/KeyValue")]
pub struct KeyValue {
    /// the key (with the unit)
    pub key: String,
    /// the value, as text
    pub value: String,
}

/// `diagnostic_msgs/DiagnosticStatus`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "diagnostic_msgs/DiagnosticStatus")]
pub struct DiagnosticStatus {
    /// [`DiagnosticStatus::OK`] …
    pub level: u8,
    /// the component (the node's name)
    pub name: String,
    /// the state in words
    pub message: String,
    /// hardware identifier: the node's fully qualified name (`/hopf_wheelset`)
    pub hardware_id: String,
    /// the numbers
    pub values: Vec<KeyValue>,
}

impl DiagnosticStatus {
    /// OK
    pub const OK: u8 = 0;
    /// WARN
    pub const WARN: u8 = 1;
    /// ERROR
    pub const ERROR: u8 = 2;
    /// STALE
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/DiagnosticArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "diagnostic_msgs/DiagnosticArray")]
pub struct DiagnosticArray {
    /// stamp: when it was made
    pub header: Header,
    /// one status: the node's
    pub status: Vec<DiagnosticStatus>,
}
impl Message for DiagnosticArray {}
