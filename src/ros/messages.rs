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
    /// A header stamped now, without a frame.
    pub fn now() -> Self {
        Self {
            stamp: Time::now(),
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

/// FNV-1a 64 over the IEEE-754 bits of every parameter value, in [`PARAMS`] order: equal sets
/// give equal hashes on every machine.
pub fn parameters_hash(config: &Config) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in PARAMS {
        let v = config.get(p.name).unwrap_or(f64::NAN);
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// `hopf_wheelset_msgs/HopfPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "HopfPoint")]
pub struct HopfPoint {
    pub header: Header,
    pub parameters_revision: u32,
    pub parameters_hash: u64,
    pub parameter_names: Vec<String>,
    pub parameter_values: Vec<f64>,
    pub gamma0: f64,
    pub beta: f64,
    pub period0: f64,
    pub critical_speed: f64,
    pub alpha_prime: f64,
    pub beta_prime: f64,
    pub eigenvalues: [Complex; 4],
    pub c1: f64,
    pub criterion_64: f64,
    pub p3_bound_ratio: f64,
    pub p3_bound_upper: bool,
    pub first_lyapunov: f64,
    pub supercritical: bool,
    pub eta0: f64,
    pub lateral_amplitude_per_epsilon: f64,
}
impl Message for HopfPoint {}

impl HopfPoint {
    /// The message for a Hopf point computed from `config` (parameter set `id`).
    pub fn new(header: Header, id: ParamsId, config: &Config, h: &hopf::HopfPoint) -> Self {
        Self {
            header,
            parameters_revision: id.revision,
            parameters_hash: id.hash,
            parameter_names: PARAMS.iter().map(|p| p.name.to_string()).collect(),
            parameter_values: PARAMS
                .iter()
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
        }
    }
}

/// `hopf_wheelset_msgs/BranchPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "BranchPoint")]
pub struct BranchPoint {
    pub header: Header,
    pub parameters_revision: u32,
    pub index: u32,
    pub epsilon: f64,
    pub mu: f64,
    pub gamma: f64,
    pub gamma_ratio: f64,
    pub speed: f64,
    pub period: f64,
    pub lateral_amplitude: f64,
    pub lateral_velocity_amplitude: f64,
    pub yaw_amplitude: f64,
    pub yaw_rate_amplitude: f64,
    pub iterations: u32,
    pub converged: bool,
    pub residual: f64,
    pub contraction_rate: f64,
    pub floquet_multiplier: Complex,
    pub multipliers: [Complex; 4],
    pub stable: bool,
    pub initial_state: [f64; 4],
    pub w: [f64; 4],
    pub eta: f64,
    pub p_correction: f64,
}
impl Message for BranchPoint {}

impl BranchPoint {
    /// The message for point number `index` of a sweep, with the orbit's Floquet multipliers
    /// and stability.
    pub fn new(header: Header, revision: u32, index: usize, p: &weber::BranchPoint) -> Self {
        Self {
            header,
            parameters_revision: revision,
            index: u32::try_from(index).unwrap_or(u32::MAX),
            epsilon: p.epsilon,
            mu: p.mu,
            gamma: p.gamma,
            gamma_ratio: p.gamma_ratio,
            speed: p.speed,
            period: p.period,
            lateral_amplitude: p.lateral_amplitude,
            lateral_velocity_amplitude: p.lateral_velocity_amplitude,
            yaw_amplitude: p.yaw_amplitude,
            yaw_rate_amplitude: p.yaw_rate_amplitude,
            iterations: u32::try_from(p.iterations).unwrap_or(u32::MAX),
            converged: p.converged,
            residual: p.residual,
            contraction_rate: p.contraction_rate,
            floquet_multiplier: cx(p.floquet_multiplier),
            multipliers: p.multipliers.map(cx),
            stable: p.stable,
            initial_state: p.initial_state,
            w: p.w,
            eta: p.eta,
            p_correction: p.p_correction,
        }
    }
}

/// `hopf_wheelset_msgs/Branch`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Branch")]
pub struct Branch {
    pub header: Header,
    pub hopf: HopfPoint,
    pub points: Vec<BranchPoint>,
    pub stopped: bool,
    pub stop_epsilon: f64,
    pub stop_reason: String,
    pub compute_time: f64,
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
        }
    }
}

/// `hopf_wheelset_msgs/ContinuationPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "ContinuationPoint")]
pub struct ContinuationPoint {
    pub epsilon: f64,
    pub mu: f64,
    pub gamma: f64,
    pub gamma_ratio: f64,
    pub speed: f64,
    pub period: f64,
    pub lateral_amplitude: f64,
    pub lateral_velocity_amplitude: f64,
    pub yaw_amplitude: f64,
    pub yaw_rate_amplitude: f64,
    pub iterations: u32,
    pub converged: bool,
    pub residual: f64,
    pub floquet_multiplier: Complex,
    pub multipliers: [Complex; 4],
    pub stable: bool,
    pub initial_state: [f64; 4],
    pub step: f64,
    pub tangent_gamma: f64,
}
impl Message for ContinuationPoint {}

fn cx(z: num_complex::Complex64) -> Complex {
    Complex { re: z.re, im: z.im }
}

impl From<&continuation::ContinuationPoint> for ContinuationPoint {
    fn from(p: &continuation::ContinuationPoint) -> Self {
        Self {
            epsilon: p.epsilon,
            mu: p.mu,
            gamma: p.gamma,
            gamma_ratio: p.gamma_ratio,
            speed: p.speed,
            period: p.period,
            lateral_amplitude: p.lateral_amplitude,
            lateral_velocity_amplitude: p.lateral_velocity_amplitude,
            yaw_amplitude: p.yaw_amplitude,
            yaw_rate_amplitude: p.yaw_rate_amplitude,
            iterations: u32::try_from(p.iterations).unwrap_or(u32::MAX),
            converged: p.converged,
            residual: p.residual,
            floquet_multiplier: cx(p.floquet_multiplier),
            multipliers: p.multipliers.map(cx),
            stable: p.stable,
            initial_state: p.initial_state,
            step: p.step,
            tangent_gamma: p.tangent_gamma,
        }
    }
}

/// `hopf_wheelset_msgs/SpecialPoint`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "SpecialPoint")]
pub struct SpecialPoint {
    pub kind: String,
    pub index: u32,
    pub speed: f64,
    pub lateral_amplitude: f64,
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
            speed: p.speed,
            lateral_amplitude: p.lateral_amplitude,
            stable_after: p.stable_after,
        }
    }
}

/// `hopf_wheelset_msgs/ContinuedBranch`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "ContinuedBranch")]
pub struct ContinuedBranch {
    pub header: Header,
    pub hopf: HopfPoint,
    pub points: Vec<ContinuationPoint>,
    pub special_points: Vec<SpecialPoint>,
    pub end: String,
    pub end_detail: String,
    pub steps_tried: u32,
    pub newton_iterations: u32,
    pub compute_time: f64,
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
                continuation::EndReason::StepTooSmall(why) => why.clone(),
                _ => String::new(),
            },
            steps_tried: u32::try_from(b.steps_tried).unwrap_or(u32::MAX),
            newton_iterations: u32::try_from(b.newton_iterations).unwrap_or(u32::MAX),
            compute_time,
            header,
        }
    }
}

/// `hopf_wheelset_msgs/TimeSeries`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "TimeSeries")]
pub struct TimeSeries {
    pub header: Header,
    pub parameters_revision: u32,
    pub speed: f64,
    pub gamma: f64,
    pub duration: f64,
    pub critical_speed: f64,
    pub initial_state: [f64; 4],
    pub samples: Vec<Sample>,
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
    pub speed: f64,
    pub gamma: f64,
    pub gamma_ratio: f64,
    pub epsilon: f64,
    pub period: f64,
    pub lateral_amplitude: f64,
    pub lateral_velocity_amplitude: f64,
    pub yaw_amplitude: f64,
    pub yaw_rate_amplitude: f64,
    pub floquet_multiplier: Complex,
    pub multipliers: [Complex; 4],
    pub stable: bool,
    pub initial_state: [f64; 4],
    pub iterations: u32,
    pub residual: f64,
    pub samples: Vec<Sample>,
}
impl Message for Orbit {}

impl From<&orbit::Orbit> for Orbit {
    fn from(o: &orbit::Orbit) -> Self {
        Self {
            speed: o.speed,
            gamma: o.gamma,
            gamma_ratio: o.gamma_ratio,
            epsilon: o.epsilon,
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
            samples: o.samples.iter().map(Sample::from).collect(),
        }
    }
}

/// Response of `hopf_wheelset_msgs/srv/GetOrbit`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename = "GetOrbit_Response")]
pub struct GetOrbitResponse {
    pub success: bool,
    pub message: String,
    pub parameters_revision: u32,
    pub orbits: Vec<Orbit>,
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
        }
    }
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
            b.set(p.name, v + 1.0).unwrap();
            assert_ne!(parameters_hash(&a), parameters_hash(&b), "{}", p.name);
        }
    }

    #[test]
    fn enum_names_are_the_cli_json_spelling() {
        assert_eq!(json_name(&continuation::SpecialKind::Fold), "fold");
        assert_eq!(
            json_name(&continuation::SpecialKind::NeimarkSacker),
            "neimark_sacker"
        );
        assert_eq!(
            json_name(&continuation::EndReason::MaxSpeedRatio),
            "max_speed_ratio"
        );
        assert_eq!(
            json_name(&continuation::EndReason::StepTooSmall("x".into())),
            "step_too_small"
        );
    }
}
