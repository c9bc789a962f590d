//! `/diagnostics` (`diagnostic_msgs/DiagnosticArray`): every `1/diagnostics_rate` seconds one
//! `DiagnosticStatus` named after the node, for the latest valid forward speed:
//! - **OK** below the nonlinear critical speed (the straight run is the only stable motion);
//! - **WARN** in the bistable range (a disturbance can start hunting that does not die out),
//!   and below V0 when the nonlinear critical speed is unresolved (`UNRESOLVED`: unstable
//!   hunting orbits exist, no stable one was found on the computed branch);
//! - **ERROR** at or above V0 (the wheelset hunts), and when the branch failed;
//! - **STALE** when no valid speed arrived for `speed_timeout` seconds, or no branch is
//!   computed yet.
//!
//! The message says it in words ("bistable: flange hunting possible after a disturbance, 0.20
//! m/s below V0"); the numbers are key/value pairs with the unit in the key. Text is made here,
//! at the ROS edge; the regime and the amplitudes come from [`crate::hunting`].

use super::messages::Header;
use super::monitor::{state_message, Monitor};
use super::monitor_msgs::{DiagnosticArray, DiagnosticStatus, HuntingState, KeyValue};
use ros2_client::Publisher;
use std::sync::Arc;

/// Publishes the node's status until the node stops, for the node `fq` (`/rig/front`): the
/// status's name is that without the leading `/` (`rig/front`), its `hardware_id` the fully
/// qualified name itself (the one thing this software status belongs to, which aggregators
/// can match on).
pub async fn run(mon: Arc<Monitor>, publisher: Publisher<DiagnosticArray>, fq: String) {
    let name = fq.trim_start_matches('/').to_string();
    let hardware_id = fq;
    loop {
        let settings = mon.settings();
        let sample = mon.last_valid();
        let critical = mon.critical();
        let age = sample.as_ref().map(|s| s.at.elapsed().as_secs_f64());
        let state = sample
            .as_ref()
            .map(|s| state_message(s, critical.as_deref(), mon.latest_revision()));
        let reason = critical
            .as_ref()
            .and_then(|k| k.branch.as_ref().err().cloned());
        let flange = critical.as_ref().is_some_and(|k| k.flange);
        let inputs = format!("{} or {}", mon.names().forward_speed, mon.names().odom);
        let mut st = status(
            state.as_ref().zip(age),
            settings.speed_timeout,
            reason.as_deref(),
            flange,
            &inputs,
        );
        st.name = name.clone();
        st.hardware_id = hardware_id.clone();
        if let Some(s) = &sample {
            st.values
                .push(kv("speed source", s.input.word().to_string()));
        }
        let msg = DiagnosticArray {
            header: Header::now(),
            status: vec![st],
        };
        if let Err(e) = publisher.async_publish(msg).await {
            mon.warn(&format!("publishing /diagnostics failed: {e:?}"));
        }
        let rate = mon.settings().diagnostics_rate;
        tokio::time::sleep(super::results::period(rate)).await;
    }
}

fn kv(key: &str, value: String) -> KeyValue {
    KeyValue {
        key: key.into(),
        value,
    }
}

/// A number for a value: shortest round-trip decimal, in exponent form (`1e-300`) when plain
/// digits would carry more zeros than digits that matter (below 1e-4 or from 1e16 in
/// magnitude), `nan` when there is none. Issue 24: a 1e-300 m/s sample was printed as 302
/// characters.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        "nan".into()
    } else if v == 0.0 || (1e-4..1e16).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The status (name left empty) for the latest state `state` (with its sample's age in s;
/// `None`: no valid speed yet), the timeout `timeout` (s), the branch's failure `failed`, whether
/// it is flanged, and the input names for the words.
pub fn status(
    state: Option<(&HuntingState, f64)>,
    timeout: f64,
    failed: Option<&str>,
    flange: bool,
    inputs: &str,
) -> DiagnosticStatus {
    let mut st = DiagnosticStatus::default();
    let Some((s, age)) = state else {
        st.level = DiagnosticStatus::STALE;
        st.message = format!("stale: no forward speed received yet on {inputs}");
        return st;
    };
    st.values = values(s, age);
    if age > timeout {
        st.level = DiagnosticStatus::STALE;
        st.message = format!(
            "stale: no forward speed for {age:.1} s on {inputs} (timeout {timeout} s); last {:.3} m/s",
            s.speed
        );
        return st;
    }
    let (level, message) = words(s, failed, flange);
    st.level = level;
    st.message = message;
    st
}

/// The level and the words for a fresh state.
fn words(s: &HuntingState, failed: Option<&str>, flange: bool) -> (u8, String) {
    let (v, v0, vn) = (s.speed, s.linear_critical_speed, s.nonlinear_critical_speed);
    let hunting = if flange { "flange hunting" } else { "hunting" };
    match s.regime {
        HuntingState::STABLE if vn.is_finite() && vn <= v0 => (
            DiagnosticStatus::OK,
            format!(
                "stable: {:.2} m/s below the nonlinear critical speed {vn:.3} m/s",
                vn - v
            ),
        ),
        // (a stable orbit only above V0, and this speed below every orbit of the branch)
        HuntingState::STABLE => (
            DiagnosticStatus::OK,
            format!("stable: {:.2} m/s below V0 = {v0:.3} m/s", v0 - v),
        ),
        HuntingState::UNRESOLVED => (
            DiagnosticStatus::WARN,
            format!(
                "unresolved: {:.2} m/s below V0 = {v0:.3} m/s, linearly stable, but the branch is subcritical with no stable orbit as far as it was computed: whether a disturbance can start {hunting} here is not known (see ~/critical_speeds and /rosout){}",
                v0 - v,
                threshold(s, "; a lateral disturbance over ", " mm need not die out")
            ),
        ),
        HuntingState::BISTABLE => (
            DiagnosticStatus::WARN,
            format!(
                "bistable: {hunting} possible after a disturbance, {:.2} m/s below V0{}",
                v0 - v,
                threshold(s, " (a lateral disturbance over ", " mm starts it)")
            ),
        ),
        HuntingState::HUNTING if s.has_orbit => (
            DiagnosticStatus::ERROR,
            format!(
                "hunting: {:.2} m/s above V0 = {v0:.3} m/s, lateral amplitude {:.1} mm at {:.3} Hz",
                v - v0,
                s.lateral_amplitude * 1e3,
                s.frequency
            ),
        ),
        HuntingState::HUNTING => (
            DiagnosticStatus::ERROR,
            format!(
                "hunting: {:.2} m/s above V0 = {v0:.3} m/s (no stable orbit on the computed branch at this speed)",
                v - v0
            ),
        ),
        _ => match failed {
            Some(why) => (
                DiagnosticStatus::ERROR,
                format!(
                    "unknown: no valid branch for parameter revision {}: {why}",
                    s.parameters_revision
                ),
            ),
            None => (
                DiagnosticStatus::STALE,
                "unknown: no branch computed yet".to_string(),
            ),
        },
    }
}

/// `before` + the threshold disturbance (mm, one decimal) + `after`, or nothing without one.
fn threshold(s: &HuntingState, before: &str, after: &str) -> String {
    let mm = s.threshold_lateral_amplitude * 1e3;
    if mm.is_finite() {
        format!("{before}{mm:.1}{after}")
    } else {
        String::new()
    }
}

/// The numbers as key/value pairs, units in the keys.
fn values(s: &HuntingState, age: f64) -> Vec<KeyValue> {
    let regime = match s.regime {
        HuntingState::STABLE => "stable",
        HuntingState::BISTABLE => "bistable",
        HuntingState::HUNTING => "hunting",
        HuntingState::UNRESOLVED => "unresolved",
        _ => "unknown",
    };
    vec![
        kv("regime", regime.into()),
        kv("speed (m/s)", num(s.speed)),
        kv("measured speed (m/s)", num(s.measured_speed)),
        kv("speed age (s)", num(age)),
        kv(
            "linear critical speed V0 (m/s)",
            num(s.linear_critical_speed),
        ),
        kv(
            "nonlinear critical speed (m/s)",
            num(s.nonlinear_critical_speed),
        ),
        kv(
            "margin to the nonlinear critical speed (m/s)",
            num(s.margin),
        ),
        kv("margin to V0 (m/s)", num(s.linear_critical_speed - s.speed)),
        kv("lateral amplitude (m)", num(s.lateral_amplitude)),
        kv("yaw amplitude (rad)", num(s.yaw_amplitude)),
        kv("period (s)", num(s.period)),
        kv("frequency (Hz)", num(s.frequency)),
        kv(
            "disturbance threshold, lateral (m)",
            num(s.threshold_lateral_amplitude),
        ),
        kv("parameter revision", s.parameters_revision.to_string()),
        kv("latest parameter revision", s.latest_revision.to_string()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_printed_to_the_digits_that_matter() {
        assert_eq!(num(1e-300), "1e-300");
        assert_eq!(num(-2.5e-7), "-2.5e-7");
        assert_eq!(num(5e-324), "5e-324");
        assert_eq!(num(1.7976931348623157e308), "1.7976931348623157e308");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(83.25), "83.25");
        assert_eq!(num(1e-4), "0.0001");
        assert_eq!(num(f64::NAN), "nan");
        // every finite double in at most 24 characters, and it reads back exactly
        for v in [
            1e-300,
            5e-324,
            -1.2345678901234567e-100,
            1e300,
            f64::MAX,
            0.1,
        ] {
            let s = num(v);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), v);
        }
    }
}
