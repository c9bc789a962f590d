//! The whole parameter set of one computation (wheelset + algorithm settings), addressed by
//! name. The names are the same in `params/*.yaml`, `-p name=value` on the CLI, `-p name:=value`
//! in `--ros-args` and `ros2 param set`; every route ends in [`Config::set`] and
//! [`Config::validate`].

use crate::model::{ParamError, WheelsetParams};
use serde::{Deserialize, Serialize};

/// Settings of the branch computation and of the time-series simulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BranchSettings {
    /// Largest amplitude parameter ε of the sweep (nondimensional; `s = ε p + ε³ w`, `|p| = 1`).
    pub epsilon_max: f64,
    /// Number of ε values in the sweep, evenly spaced in `(0, epsilon_max]`.
    pub epsilon_points: usize,
    /// Convergence tolerance of Weber's iteration (44): relative closure `|x(T) − s|/|s|` and
    /// relative update of `(w, η, P)` (dimensionless).
    pub weber_tolerance: f64,
    /// Cap on the iterations (44) per ε.
    pub weber_max_iterations: usize,
    /// Radau IIA steps per period in every initial-value problem (45) of Weber's sweep, of
    /// the orbit solved at a requested speed, and of the simulation's largest step.
    pub steps_per_period: usize,
    /// Radau IIA steps per period along the continued branch. The error is `O(h⁵)`: measured
    /// against 1600 steps on the paper's default case, 100 steps give amplitudes to 9e-7 and
    /// periods to 3e-12 (relative), 400 steps to 8e-10. Orbits served at a requested speed are
    /// re-solved from this branch with `steps_per_period`.
    pub continuation_steps_per_period: usize,
    /// Forward speed of the simulated time series (m/s).
    pub simulation_speed: f64,
    /// Length of the simulated time series (s).
    pub simulation_duration: f64,
    /// Number of samples in the simulated time series.
    pub simulation_samples: usize,
    /// Initial lateral displacement `z(0)` of the simulation (nondimensional, `y/b`).
    pub simulation_initial_z: f64,
    /// Continuation ends at this speed ratio V/V0 (dimensionless).
    pub max_speed_ratio: f64,
    /// Continuation ends at this lateral amplitude max|z| (nondimensional).
    pub max_lateral_amplitude: f64,
    /// Initial pseudo-arclength step in the scaled unknowns `u = (s, T/T0, Γ/Γ0)`; the step
    /// adapts to the predictor's accuracy between 1e-7 and ten times this times `|u|` (so a
    /// smaller value also makes a denser branch).
    pub continuation_step: f64,
    /// Cap on the number of continuation points.
    pub continuation_max_points: usize,
    /// Weber's iteration: 0 = the chord method (44) with the fixed matrix M (the paper),
    /// 1 = Newton's method on the same unknowns (w, η, P) with the exact Jacobian.
    pub weber_acceleration: usize,
    /// Branch method: 0 = Weber's algorithm (the paper), 1 = continuation (Newton shooting
    /// with pseudo-arclength, started from Weber's first points).
    pub branch_method: usize,
}

impl Default for BranchSettings {
    fn default() -> Self {
        Self {
            epsilon_max: 0.5,
            epsilon_points: 25,
            weber_tolerance: 1e-11,
            weber_max_iterations: 200,
            steps_per_period: 400,
            continuation_steps_per_period: 100,
            simulation_speed: 3.3,
            simulation_duration: 60.0,
            simulation_samples: 600,
            simulation_initial_z: 0.01,
            max_speed_ratio: 3.0,
            max_lateral_amplitude: 5.0,
            continuation_step: 0.02,
            continuation_max_points: 2000,
            branch_method: 0,
            weber_acceleration: 0,
        }
    }
}

/// Upper bounds that keep one request from eating the machine.
pub mod limits {
    /// Most ε points in one sweep.
    pub const MAX_EPSILON_POINTS: usize = 10_000;
    /// Most Weber iterations per point.
    pub const MAX_WEBER_ITERATIONS: usize = 10_000;
    /// Range of integrator steps per period.
    pub const STEPS_PER_PERIOD: (usize, usize) = (16, 100_000);
    /// Most samples in a time series or an orbit.
    pub const MAX_SAMPLES: usize = 100_000;
    /// Longest simulated time series (s).
    pub const MAX_SIMULATION_DURATION: f64 = 3600.0;
}

/// Everything one computation depends on.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Config {
    /// The wheelset.
    pub wheelset: WheelsetParams,
    /// The algorithm and simulation settings.
    pub branch: BranchSettings,
}

/// Whether a parameter is a real number or a count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A real number (ROS `double`).
    Double,
    /// A non-negative count (ROS `integer`).
    Integer,
}

/// Name, unit and meaning of one parameter.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// The parameter's name.
    pub name: &'static str,
    /// Its unit ("1" for dimensionless).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Real or count.
    pub kind: ParamKind,
}

macro_rules! spec {
    ($n:literal, $u:literal, $d:literal) => {
        ParamSpec {
            name: $n,
            unit: $u,
            description: $d,
            kind: ParamKind::Double,
        }
    };
    ($n:literal, $u:literal, $d:literal, int) => {
        ParamSpec {
            name: $n,
            unit: $u,
            description: $d,
            kind: ParamKind::Integer,
        }
    };
}

/// Every parameter, in a stable order (the order of `params/*.yaml`).
pub const PARAMS: &[ParamSpec] = &[
    spec!(
        "a",
        "s^-2",
        "A = f k/(m b), yaw-lateral creep stiffness (eq. 48)"
    ),
    spec!("h1", "s^-2", "linear rail-profile coefficient (eq. 48)"),
    spec!("h3", "s^-2", "cubic rail-profile coefficient (eq. 48)"),
    spec!("p1", "s^-2", "linear wheel-profile coefficient (eq. 48)"),
    spec!("p3", "s^-2", "cubic wheel-profile coefficient (eq. 48)"),
    spec!("rho", "1", "spin/lateral creep ratio f23/(f b) (eq. 48)"),
    spec!("sigma", "1", "inertia ratio 2 m b^2/(I k) (eq. 48)"),
    spec!("k", "1", "creep-force factor in Gamma = f k/(m V)"),
    spec!("mass", "kg", "wheelset mass m"),
    spec!(
        "creep_coefficient",
        "N",
        "lateral/longitudinal creep coefficient f"
    ),
    spec!("semi_gauge", "m", "semi-gauge b of the track"),
    spec!("wheel_radius", "m", "rolling radius r"),
    spec!("axle_load", "N", "total axle load W"),
    spec!(
        "epsilon_max",
        "1",
        "largest amplitude parameter epsilon of the sweep"
    ),
    spec!(
        "epsilon_points",
        "1",
        "number of epsilon values in the sweep",
        int
    ),
    spec!(
        "weber_tolerance",
        "1",
        "relative convergence tolerance of Weber's iteration (44)"
    ),
    spec!(
        "weber_max_iterations",
        "1",
        "cap on Weber iterations per epsilon",
        int
    ),
    spec!(
        "steps_per_period",
        "1",
        "Radau IIA steps per period: Weber's sweep, orbits at a speed, simulation",
        int
    ),
    spec!(
        "simulation_speed",
        "m/s",
        "forward speed of the simulated time series"
    ),
    spec!(
        "simulation_duration",
        "s",
        "length of the simulated time series"
    ),
    spec!(
        "simulation_samples",
        "1",
        "number of samples of the simulated time series",
        int
    ),
    spec!(
        "simulation_initial_z",
        "1",
        "initial lateral displacement z(0) = y/b of the simulation"
    ),
    spec!("max_speed_ratio", "1", "continuation ends at this V/V0"),
    spec!(
        "max_lateral_amplitude",
        "1",
        "continuation ends at this max|z| (z = y/b)"
    ),
    spec!(
        "continuation_steps_per_period",
        "1",
        "Radau IIA steps per period along the continued branch",
        int
    ),
    spec!(
        "continuation_step",
        "1",
        "initial pseudo-arclength step (scaled unknowns)"
    ),
    spec!(
        "continuation_max_points",
        "1",
        "cap on the number of continuation points",
        int
    ),
    spec!(
        "branch_method",
        "1",
        "0 = Weber's algorithm (paper), 1 = continuation",
        int
    ),
    spec!(
        "weber_acceleration",
        "1",
        "0 = chord iteration (44) as in the paper, 1 = Newton on the same unknowns",
        int
    ),
];

/// The allowed range `[lo, hi]` of an integer parameter, as [`Config::validate`] enforces it
/// (the node's `ros2 param describe` shows it).
pub fn integer_range(name: &str) -> Option<(u64, u64)> {
    let (lo, hi) = limits::STEPS_PER_PERIOD;
    let r = match name {
        "epsilon_points" => (1, limits::MAX_EPSILON_POINTS),
        "weber_max_iterations" => (1, limits::MAX_WEBER_ITERATIONS),
        "steps_per_period" | "continuation_steps_per_period" => (lo, hi),
        "simulation_samples" => (2, limits::MAX_SAMPLES),
        "continuation_max_points" => (2, 100_000),
        "branch_method" | "weber_acceleration" => (0, 1),
        _ => return None,
    };
    Some((r.0 as u64, r.1 as u64))
}

/// Looks a parameter up by name.
pub fn spec(name: &str) -> Option<&'static ParamSpec> {
    PARAMS.iter().find(|s| s.name == name)
}

/// A value that could not be stored under a name.
#[derive(Debug, Clone, PartialEq)]
pub enum SetError {
    /// No parameter of that name.
    Unknown(String),
    /// An integer parameter got a value that is not a non-negative whole number.
    NotAnInteger(String, f64),
}

impl std::fmt::Display for SetError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SetError::Unknown(n) => {
                write!(f, "unknown parameter `{n}` (known: ")?;
                for (i, s) in PARAMS.iter().enumerate() {
                    write!(f, "{}{}", if i > 0 { ", " } else { "" }, s.name)?;
                }
                write!(f, ")")
            }
            SetError::NotAnInteger(n, v) => {
                write!(f, "parameter `{n}` = {v}: must be a non-negative integer")
            }
        }
    }
}

impl std::error::Error for SetError {}

fn as_count(name: &str, v: f64) -> Result<usize, SetError> {
    if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= 1e15 {
        Ok(v as usize)
    } else {
        Err(SetError::NotAnInteger(name.to_string(), v))
    }
}

impl Config {
    /// The value of a parameter by name (counts as `f64`), or `None` for an unknown name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let w = &self.wheelset;
        let b = &self.branch;
        Some(match name {
            "a" => w.a,
            "h1" => w.h1,
            "h3" => w.h3,
            "p1" => w.p1,
            "p3" => w.p3,
            "rho" => w.rho,
            "sigma" => w.sigma,
            "k" => w.k,
            "mass" => w.mass,
            "creep_coefficient" => w.creep_coefficient,
            "semi_gauge" => w.semi_gauge,
            "wheel_radius" => w.wheel_radius,
            "axle_load" => w.axle_load,
            "epsilon_max" => b.epsilon_max,
            "epsilon_points" => b.epsilon_points as f64,
            "weber_tolerance" => b.weber_tolerance,
            "weber_max_iterations" => b.weber_max_iterations as f64,
            "steps_per_period" => b.steps_per_period as f64,
            "simulation_speed" => b.simulation_speed,
            "simulation_duration" => b.simulation_duration,
            "simulation_samples" => b.simulation_samples as f64,
            "simulation_initial_z" => b.simulation_initial_z,
            "max_speed_ratio" => b.max_speed_ratio,
            "max_lateral_amplitude" => b.max_lateral_amplitude,
            "continuation_steps_per_period" => b.continuation_steps_per_period as f64,
            "continuation_step" => b.continuation_step,
            "continuation_max_points" => b.continuation_max_points as f64,
            "branch_method" => b.branch_method as f64,
            "weber_acceleration" => b.weber_acceleration as f64,
            _ => return None,
        })
    }

    /// Stores one value by name. Only the type is checked here; [`Config::validate`] checks the
    /// whole set.
    pub fn set(&mut self, name: &str, v: f64) -> Result<(), SetError> {
        let w = &mut self.wheelset;
        let b = &mut self.branch;
        match name {
            "a" => w.a = v,
            "h1" => w.h1 = v,
            "h3" => w.h3 = v,
            "p1" => w.p1 = v,
            "p3" => w.p3 = v,
            "rho" => w.rho = v,
            "sigma" => w.sigma = v,
            "k" => w.k = v,
            "mass" => w.mass = v,
            "creep_coefficient" => w.creep_coefficient = v,
            "semi_gauge" => w.semi_gauge = v,
            "wheel_radius" => w.wheel_radius = v,
            "axle_load" => w.axle_load = v,
            "epsilon_max" => b.epsilon_max = v,
            "epsilon_points" => b.epsilon_points = as_count(name, v)?,
            "weber_tolerance" => b.weber_tolerance = v,
            "weber_max_iterations" => b.weber_max_iterations = as_count(name, v)?,
            "steps_per_period" => b.steps_per_period = as_count(name, v)?,
            "simulation_speed" => b.simulation_speed = v,
            "simulation_duration" => b.simulation_duration = v,
            "simulation_samples" => b.simulation_samples = as_count(name, v)?,
            "simulation_initial_z" => b.simulation_initial_z = v,
            "max_speed_ratio" => b.max_speed_ratio = v,
            "max_lateral_amplitude" => b.max_lateral_amplitude = v,
            "continuation_steps_per_period" => b.continuation_steps_per_period = as_count(name, v)?,
            "continuation_step" => b.continuation_step = v,
            "continuation_max_points" => b.continuation_max_points = as_count(name, v)?,
            "branch_method" => b.branch_method = as_count(name, v)?,
            "weber_acceleration" => b.weber_acceleration = as_count(name, v)?,
            _ => return Err(SetError::Unknown(name.to_string())),
        }
        Ok(())
    }

    /// Validates the whole set: the wheelset (see [`WheelsetParams::validate`]) and the settings.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.wheelset.validate()?;
        let b = &self.branch;
        let finite_pos = |name: &'static str, v: f64| -> Result<(), ParamError> {
            if !v.is_finite() {
                Err(ParamError::new(name, v, "must be a finite number"))
            } else if v <= 0.0 {
                Err(ParamError::new(name, v, "must be positive"))
            } else {
                Ok(())
            }
        };
        let count = |name: &'static str, v: usize, lo: usize, hi: usize| {
            if v < lo || v > hi {
                Err(ParamError::new(
                    name,
                    v as f64,
                    format!("must be between {lo} and {hi}"),
                ))
            } else {
                Ok(())
            }
        };
        finite_pos("epsilon_max", b.epsilon_max)?;
        finite_pos("weber_tolerance", b.weber_tolerance)?;
        finite_pos("simulation_speed", b.simulation_speed)?;
        finite_pos("simulation_duration", b.simulation_duration)?;
        finite_pos("max_lateral_amplitude", b.max_lateral_amplitude)?;
        finite_pos("continuation_step", b.continuation_step)?;
        if !(b.max_speed_ratio.is_finite() && b.max_speed_ratio > 1.0) {
            return Err(ParamError::new(
                "max_speed_ratio",
                b.max_speed_ratio,
                "must be a finite number > 1 (it is V/V0 where continuation ends)",
            ));
        }
        if b.continuation_step > 1.0 {
            return Err(ParamError::new(
                "continuation_step",
                b.continuation_step,
                "must be at most 1 (scaled units)",
            ));
        }
        count(
            "continuation_max_points",
            b.continuation_max_points,
            2,
            100_000,
        )?;
        if b.branch_method > 1 {
            return Err(ParamError::new(
                "branch_method",
                b.branch_method as f64,
                "must be 0 (Weber) or 1 (continuation)",
            ));
        }
        if b.weber_acceleration > 1 {
            return Err(ParamError::new(
                "weber_acceleration",
                b.weber_acceleration as f64,
                "must be 0 (chord iteration, the paper) or 1 (Newton)",
            ));
        }
        if !b.simulation_initial_z.is_finite() {
            return Err(ParamError::new(
                "simulation_initial_z",
                b.simulation_initial_z,
                "must be a finite number",
            ));
        }
        if b.weber_tolerance < 1e-15 {
            return Err(ParamError::new(
                "weber_tolerance",
                b.weber_tolerance,
                "must be >= 1e-15 (below double-precision round-off the iteration cannot meet it)",
            ));
        }
        count(
            "epsilon_points",
            b.epsilon_points,
            1,
            limits::MAX_EPSILON_POINTS,
        )?;
        count(
            "weber_max_iterations",
            b.weber_max_iterations,
            1,
            limits::MAX_WEBER_ITERATIONS,
        )?;
        let (lo, hi) = limits::STEPS_PER_PERIOD;
        count("steps_per_period", b.steps_per_period, lo, hi)?;
        count(
            "continuation_steps_per_period",
            b.continuation_steps_per_period,
            lo,
            hi,
        )?;
        count(
            "simulation_samples",
            b.simulation_samples,
            2,
            limits::MAX_SAMPLES,
        )?;
        if b.simulation_duration > limits::MAX_SIMULATION_DURATION {
            return Err(ParamError::new(
                "simulation_duration",
                b.simulation_duration,
                format!("must be at most {} s", limits::MAX_SIMULATION_DURATION),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integer_ranges_are_the_ones_validate_enforces() {
        for p in PARAMS {
            let range = integer_range(p.name);
            assert_eq!(range.is_some(), p.kind == ParamKind::Integer, "{}", p.name);
            let Some((lo, hi)) = range else { continue };
            let with = |v: u64| {
                let mut c = Config::default();
                c.set(p.name, v as f64).unwrap();
                c.validate()
            };
            assert!(with(lo).is_ok() && with(hi).is_ok(), "{}", p.name);
            assert!(with(hi + 1).is_err(), "{} above {hi}", p.name);
            if lo > 0 {
                assert!(with(lo - 1).is_err(), "{} below {lo}", p.name);
            }
        }
    }

    #[test]
    fn every_spec_round_trips_through_get_and_set() {
        let mut c = Config::default();
        for s in PARAMS {
            let v = c.get(s.name).expect(s.name);
            c.set(s.name, v).expect(s.name);
            assert_eq!(c.get(s.name), Some(v));
        }
        assert!(c.get("nope").is_none());
        assert!(matches!(c.set("nope", 1.0), Err(SetError::Unknown(_))));
        assert!(matches!(
            c.set("epsilon_points", 2.5),
            Err(SetError::NotAnInteger(..))
        ));
    }
}
