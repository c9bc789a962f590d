//! Direct simulation of the wheelset equations at a fixed forward speed: the lateral/yaw time
//! series a vehicle-dynamics engineer would record on a roller rig.

use crate::config::Config;
use crate::model::State;
use crate::ode::{self, Stats, Wheelset};
use crate::orbit::Sample;
use serde::Serialize;

/// A simulated time series.
#[derive(Debug, Clone, Serialize)]
pub struct TimeSeries {
    /// Forward speed (m/s).
    pub speed: f64,
    /// Reciprocal speed Γ = f k/(m V) (s⁻¹).
    pub gamma: f64,
    /// Simulated duration (s).
    pub duration: f64,
    /// Initial state `(z, ż, θ, θ̇)` (nondimensional, s⁻¹, rad, rad/s).
    pub initial_state: [f64; 4],
    /// Samples at `t = duration·i/(n−1)`, `i = 0..n`.
    pub samples: Vec<Sample>,
    /// Integrator work.
    #[serde(skip)]
    pub stats: Stats,
}

/// Simulates from `x0` at `speed` (m/s) for `duration` (s), returning `samples` samples. The
/// Radau step is at most `T_ref/steps_per_period` with `T_ref = 2π/√h1` (the period of the
/// undamped lateral oscillation, 1.95 s for the paper's values; the hunting period is longer), so accuracy matches the branch computation.
pub fn simulate_from(
    config: &Config,
    x0: &State,
    speed: f64,
    duration: f64,
    samples: usize,
) -> Result<TimeSeries, String> {
    simulate_from_until(config, x0, speed, duration, samples, &|| false)
}

/// [`simulate_from`], asking `cancelled()` before every sample; a cancelled simulation is an
/// error that says so.
pub fn simulate_from_until(
    config: &Config,
    x0: &State,
    speed: f64,
    duration: f64,
    samples: usize,
    cancelled: &dyn Fn() -> bool,
) -> Result<TimeSeries, String> {
    config.validate().map_err(|e| e.to_string())?;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(format!(
            "speed {speed} m/s: must be a positive finite number",
            speed = crate::model::Readable(speed)
        ));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(format!(
            "duration {duration} s: must be a positive finite number"
        ));
    }
    if samples < 2 {
        return Err(format!("samples {samples}: need at least 2"));
    }
    let p = &config.wheelset;
    let gamma = p.gamma_from_speed(speed);
    let sys = Wheelset { params: p, gamma };
    let t_ref = 2.0 * std::f64::consts::PI / p.h1.sqrt();
    let dt = duration / (samples - 1) as f64;
    let h_max = t_ref / config.branch.steps_per_period as f64;
    let sub = ((dt / h_max).ceil() as usize).max(1);
    let mut stats = Stats::default();
    let mut out = Vec::with_capacity(samples);
    let mut x = *x0;
    out.push(Sample::new(0.0, &x));
    for i in 1..samples {
        if cancelled() {
            return Err(format!(
                "simulation cancelled at t = {:.3} s",
                (i - 1) as f64 * dt
            ));
        }
        x = ode::integrate(&sys, &x, dt, sub, &mut stats).map_err(|e| {
            format!(
                "simulation at {speed} m/s failed after t = {:.3} s: {e}",
                (i - 1) as f64 * dt,
                speed = crate::model::Readable(speed)
            )
        })?;
        out.push(Sample::new(i as f64 * dt, &x));
    }
    Ok(TimeSeries {
        speed,
        gamma,
        duration,
        initial_state: [x0[0], x0[1], x0[2], x0[3]],
        samples: out,
        stats,
    })
}

/// Simulates with the configuration's `simulation_*` settings from `z(0) = simulation_initial_z`
/// (the other components zero).
pub fn simulate(config: &Config) -> Result<TimeSeries, String> {
    simulate_until(config, &|| false)
}

/// [`simulate`], asking `cancelled()` before every sample.
pub fn simulate_until(config: &Config, cancelled: &dyn Fn() -> bool) -> Result<TimeSeries, String> {
    let b = &config.branch;
    simulate_from_until(
        config,
        &State::new(b.simulation_initial_z, 0.0, 0.0, 0.0),
        b.simulation_speed,
        b.simulation_duration,
        b.simulation_samples,
        cancelled,
    )
}
