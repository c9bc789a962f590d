//! The parameter bridge: ROS parameters ↔ [`Config`].
//!
//! Every name of [`PARAMS`] is declared with its current value (`double` or `integer`). A
//! `ros2 param set` (served by [`super::param_services`]) reaches [`Bridge::validate`] (the
//! parameter store's validator) and then [`Bridge::apply`] (its set action). Both check the *whole resulting* parameter set: the
//! candidate is the current set with the one value replaced, and it must pass
//! [`Config::validate`] and have a Hopf point ([`hopf::analyse`], microseconds). A refusal
//! carries the reason back to the caller and changes nothing, so the node keeps serving the last
//! valid results. An accepted change gets a new revision and is handed to the worker through a
//! `watch` channel (which keeps only the newest: a burst of changes computes once).

use crate::config::{Config, ParamKind, PARAMS};
use crate::hopf;
use crate::params_file::{self, ParamValue};
use ros2_client::ParameterValue;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, OnceLock};
use tokio::sync::watch;

/// Told about every refused parameter change (the node logs it to `/rosout`).
pub type RefusalReporter = Box<dyn Fn(&str) + Send + Sync>;

/// One accepted parameter set, to compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// 0 for the start-up set, +1 per accepted change.
    pub revision: u32,
    /// The whole set.
    pub config: Config,
}

/// The node's parameter values, declared as ROS parameters of the right type.
pub fn declared(config: &Config) -> Vec<(&'static str, ParameterValue)> {
    PARAMS
        .iter()
        .map(|p| {
            let v = config.get(p.name).unwrap_or(f64::NAN);
            let value = match p.kind {
                ParamKind::Double => ParameterValue::Double(v),
                ParamKind::Integer => ParameterValue::Integer(v as i64),
            };
            (p.name, value)
        })
        .collect()
}

/// The value as the core's parameter-file type (so the same type rules apply as for
/// `--params-file` and `-p`).
fn to_param_value(v: &ParameterValue) -> ParamValue {
    match v {
        ParameterValue::Double(d) => ParamValue::Double(*d),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        ParameterValue::NotSet => ParamValue::String("<not set>".into()),
        other => ParamValue::Array(format!("{other:?}")),
    }
}

/// A value on its way to the parameter store, with one exception to ROS's type rule: a
/// **string** for a parameter declared double is taken as that double when it is a finite
/// decimal number with an exponent (`1e-11`, `-2.5E+20`: digits, optionally `.` and digits,
/// `e` or `E`, an optional sign, digits), the form Python's `str()` gives a small or large
/// float. `ros2 param load` and `ros2 param set` (rclpy's `parameter_dict_from_yaml_file` and
/// `get_parameter_value`) re-read `str(value)` with PyYAML, a YAML 1.1 reader that takes
/// `1e-11` (no `.`) for a string, so every double below 1e-4 or from 1e16 in magnitude
/// reaches a node as a string (ros2/ros2cli#834, ros2/rclpy#1672); the shipped parameter files'
/// `weber_tolerance` (1e-11) and `accuracy_tolerance` (1e-8) among them. Any other string for
/// a double is refused, naming the parameter, the string and this rule; every other value
/// passes unchanged (the store and [`Bridge`] check it as before).
pub fn exponent_string_as_double(
    name: &str,
    value: ParameterValue,
) -> Result<ParameterValue, String> {
    let ParameterValue::String(text) = &value else {
        return Ok(value);
    };
    if !crate::config::spec(name).is_some_and(|s| s.kind == ParamKind::Double) {
        return Ok(value);
    }
    match parse_exponent_form(text) {
        Some(d) => Ok(ParameterValue::Double(d)),
        None => Err(format!(
            "parameter `{}` is a double, got the string \"{}\": a string is taken for a double \
             only as a finite decimal number with an exponent (e.g. 1e-11, what `ros2 param load` \
             sends for such a double); write a double (e.g. 0.5)",
            super::log::clip(name),
            super::log::clip(text)
        )),
    }
}

/// `text` as a double if it is `[+-]DIGITS[.DIGITS](e|E)[+-]DIGITS` and finite.
fn parse_exponent_form(text: &str) -> Option<f64> {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let unsigned = |s: &str| s.strip_prefix(['+', '-']).unwrap_or(s).to_string();
    let (mantissa, exponent) = text.split_once(['e', 'E'])?;
    let mantissa = unsigned(mantissa);
    let mantissa_ok = match mantissa.split_once('.') {
        Some((int, frac)) => digits(int) && digits(frac),
        None => digits(&mantissa),
    };
    if !mantissa_ok || !digits(&unsigned(exponent)) {
        return None;
    }
    text.parse::<f64>().ok().filter(|d| d.is_finite())
}

/// The whole parameter set after setting `name` to `value` on `current`, or why it is refused.
pub fn candidate(current: &Config, name: &str, value: &ParameterValue) -> Result<Config, String> {
    // every ROS node has it, and ros2-client's store keeps it (a set goes there directly); it
    // is not part of the computation (whose message stamps are wall-clock)
    if name == params_file::USE_SIM_TIME {
        return match value {
            ParameterValue::Boolean(_) => Ok(*current),
            other => Err(format!(
                "parameter `use_sim_time` has type bool, got {other:?}"
            )),
        };
    }
    let mut c = *current;
    set_one(&mut c, name, value)?;
    whole_set_ok(&c, &[name], &format!("`{name}` = {value:?}"))?;
    Ok(c)
}

/// Stores `value` under `name` in `c` with the parameter files' type rules (no whole-set
/// check), refusing `NotSet` (a parameter cannot be undeclared).
fn set_one(c: &mut Config, name: &str, value: &ParameterValue) -> Result<(), String> {
    if matches!(value, ParameterValue::NotSet) {
        return Err(format!(
            "parameter `{name}` cannot be undeclared: every parameter of the node is required"
        ));
    }
    params_file::apply(c, name, &to_param_value(value)).map_err(|e| e.to_string())
}

/// The whole-set rule of every change: `c` passes [`Config::validate`] and has a Hopf point;
/// a refusal names a parameter of `changed` where the broken rule involves one, and `what`
/// names the change.
fn whole_set_ok(c: &Config, changed: &[&str], what: &str) -> Result<(), String> {
    c.validate_change(changed).map_err(|e| e.to_string())?;
    hopf::analyse(&c.wheelset)
        .map(|_| ())
        .map_err(|e| format!("refused: with {what} the wheelset has no Hopf point: {e}"))
}

#[derive(Debug)]
struct State {
    job: Job,
}

/// Shared by the validator, the set action and the worker.
pub struct Bridge {
    state: Mutex<State>,
    latest: AtomicU32,
    jobs: watch::Sender<Job>,
    on_refusal: OnceLock<RefusalReporter>,
}

impl Bridge {
    /// A bridge starting from the (valid) start-up set, revision 0, and the receiver of its jobs
    /// (which already holds the start-up job).
    pub fn new(config: Config) -> (Self, watch::Receiver<Job>) {
        let job = Job {
            revision: 0,
            config,
        };
        let (tx, rx) = watch::channel(job);
        (
            Self {
                state: Mutex::new(State { job }),
                latest: AtomicU32::new(0),
                jobs: tx,
                on_refusal: OnceLock::new(),
            },
            rx,
        )
    }

    /// The current (newest accepted) job.
    pub fn current(&self) -> Job {
        self.lock().job
    }

    /// Revision of the newest accepted parameter set: a computation of an older one is stale.
    pub fn latest_revision(&self) -> u32 {
        self.latest.load(Ordering::SeqCst)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Sets who is told about refused changes (once; later calls are ignored).
    pub fn report_refusals_to(&self, reporter: RefusalReporter) {
        let _ = self.on_refusal.set(reporter);
    }

    /// ros2-client's parameter validator: may `name` become `value`?
    pub fn validate(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        let current = self.current().config;
        candidate(&current, name, value)
            .map(|_| ())
            .inspect_err(|e| {
                if let Some(report) = self.on_refusal.get() {
                    // the name and the value echoed cut (a request may carry megabytes)
                    let value = format!("{value:?}");
                    report(&format!(
                        "parameter change `{}` = {} refused: {}",
                        super::log::clip(name),
                        super::log::clip(&value),
                        super::log::clip_in(e, &[name, &value])
                    ));
                }
            })
    }

    /// An atomic set of several parameters (`SetParametersAtomically`): the whole resulting set
    /// is checked once, so values that are only valid together (e.g. `p3` and `h3` against
    /// eq. 53) are accepted together; on success the set becomes current with one new revision,
    /// on refusal nothing changes. The caller then stores the values in the node's parameter
    /// store, where the set action sees no further change.
    pub fn apply_all(&self, changes: &[(String, ParameterValue)]) -> Result<(), String> {
        let mut st = self.lock();
        let mut next = st.job.config;
        for (name, value) in changes {
            if name == params_file::USE_SIM_TIME {
                candidate(&next, name, value)?;
                continue;
            }
            // refuses NotSet, unknown names and wrong kinds of value with the usual messages
            set_one(&mut next, name, value)?;
            // ROS types, strictly, as the parameter store checks them when the values are
            // stored afterwards (a double stays a double, a count an integer): a type the store
            // would refuse must refuse the whole set before anything changes
            let spec = crate::config::spec(name)
                .ok_or_else(|| format!("unknown parameter `{name}`: this node does not have it"))?;
            let same_type = matches!(
                (spec.kind, value),
                (ParamKind::Double, ParameterValue::Double(_))
                    | (ParamKind::Integer, ParameterValue::Integer(_))
            );
            if !same_type {
                return Err(format!(
                    "parameter `{name}` is {}, got {value:?}: ROS parameters keep their type",
                    match spec.kind {
                        ParamKind::Double => "a double",
                        ParamKind::Integer => "an integer",
                    }
                ));
            }
        }
        let names: Vec<&str> = changes.iter().map(|(n, _)| n.as_str()).collect();
        whole_set_ok(&next, &names, "these values")?;
        self.commit(&mut st, next);
        Ok(())
    }

    /// Makes `next` the current set with a new revision and hands it to the worker, if it
    /// differs from the current one (setting a value to what it is changes nothing).
    fn commit(&self, st: &mut State, next: Config) {
        if next == st.job.config {
            return;
        }
        if next.same_computation(&st.job.config) {
            // only the node's monitor settings changed: they take effect at once (the monitor
            // reads them from `current()`), with no new revision and no computation
            st.job.config = next;
            return;
        }
        st.job = Job {
            revision: st.job.revision.wrapping_add(1),
            config: next,
        };
        self.latest.store(st.job.revision, Ordering::SeqCst);
        // The worker holds the receiver for the node's lifetime; after shutdown nobody listens.
        let _ = self.jobs.send(st.job);
    }

    /// ros2-client's parameter set action: store the value (checking the whole set again, as an
    /// atomic multi-parameter set validates each value against the old set) and, if the set
    /// changed, start a computation. Setting a parameter to its current value changes nothing.
    pub fn apply(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        let mut st = self.lock();
        let next = candidate(&st.job.config, name, value)?;
        self.commit(&mut st, next);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_is_declared_with_its_ros_type() {
        let d = declared(&Config::default());
        assert_eq!(d.len(), PARAMS.len());
        for ((name, v), p) in d.iter().zip(PARAMS) {
            assert_eq!(*name, p.name);
            match p.kind {
                ParamKind::Double => assert!(matches!(v, ParameterValue::Double(_)), "{name}"),
                ParamKind::Integer => assert!(matches!(v, ParameterValue::Integer(_)), "{name}"),
            }
        }
    }

    #[test]
    fn a_valid_change_gets_a_new_revision_and_reaches_the_worker() {
        let (b, mut rx) = Bridge::new(Config::default());
        assert_eq!(rx.borrow_and_update().revision, 0);
        b.validate("h3", &ParameterValue::Double(11.0)).unwrap();
        b.apply("h3", &ParameterValue::Double(11.0)).unwrap();
        assert!(rx.has_changed().unwrap());
        let job = *rx.borrow_and_update();
        assert_eq!(job.revision, 1);
        assert_eq!(job.config.get("h3"), Some(11.0));
        assert_eq!(b.latest_revision(), 1);
        // the same value again is not a change
        b.apply("h3", &ParameterValue::Double(11.0)).unwrap();
        assert!(!rx.has_changed().unwrap());
        b.apply("epsilon_points", &ParameterValue::Integer(5))
            .unwrap();
        assert_eq!(rx.borrow_and_update().revision, 2);
    }

    #[test]
    fn use_sim_time_is_a_bool_outside_the_computation() {
        let (b, rx) = Bridge::new(Config::default());
        for v in [false, true] {
            b.validate("use_sim_time", &ParameterValue::Boolean(v))
                .unwrap();
            b.apply("use_sim_time", &ParameterValue::Boolean(v))
                .unwrap();
        }
        // in an atomic set too, beside a real change
        b.apply_all(&[
            ("use_sim_time".to_string(), ParameterValue::Boolean(true)),
            ("h3".to_string(), ParameterValue::Double(11.0)),
        ])
        .unwrap();
        assert_eq!(b.current().revision, 1);
        let e = b
            .validate("use_sim_time", &ParameterValue::Double(1.0))
            .unwrap_err();
        assert!(e.contains("bool"), "{e}");
        assert!(b
            .validate("use_sim_time", &ParameterValue::Double(1.0))
            .is_err());
        assert!(rx.has_changed().unwrap());
        assert_eq!(b.current().config.get("h3"), Some(11.0));
    }

    #[test]
    fn an_atomic_set_is_checked_as_a_whole_and_applied_as_one_revision() {
        let (b, mut rx) = Bridge::new(Config::default());
        rx.borrow_and_update();
        // p3 = -500 alone violates eq. 53 (p3 + rho sigma h3 > 0); with h3 = 1e6 it does not
        assert!(b.validate("p3", &ParameterValue::Double(-500.0)).is_err());
        let both = [
            ("h3".to_string(), ParameterValue::Double(1e6)),
            ("p3".to_string(), ParameterValue::Double(-500.0)),
        ];
        b.apply_all(&both).unwrap();
        let job = *rx.borrow_and_update();
        assert_eq!(job.revision, 1);
        assert_eq!(
            (job.config.get("h3"), job.config.get("p3")),
            (Some(1e6), Some(-500.0))
        );
        // each value is then accepted one by one against the new set, without a new revision
        for (n, v) in &both {
            b.validate(n, v).unwrap();
            b.apply(n, v).unwrap();
        }
        assert!(!rx.has_changed().unwrap());
        // one bad value refuses the whole set, naming it, and changes nothing
        let e = b
            .apply_all(&[
                ("h3".to_string(), ParameterValue::Double(20.0)),
                ("mass".to_string(), ParameterValue::Double(-1.0)),
            ])
            .unwrap_err();
        assert!(e.contains("mass"), "{e}");
        assert_eq!(b.current().revision, 1);
        // the store's type rule applies to the whole set: an integer for a double refuses it
        let e = b
            .apply_all(&[
                ("h3".to_string(), ParameterValue::Double(20.0)),
                ("mass".to_string(), ParameterValue::Integer(1200)),
            ])
            .unwrap_err();
        assert!(e.contains("`mass` is a double"), "{e}");
        assert!(b
            .apply_all(&[("epsilon_points".to_string(), ParameterValue::Double(7.0))])
            .is_err());
        assert_eq!(b.current().revision, 1);
        assert_eq!(b.current().config.get("h3"), Some(1e6));
    }

    #[test]
    fn a_whole_set_refusal_names_the_changed_parameter() {
        let (b, _rx) = Bridge::new(Config::default());
        // h3 = 0 with p3 = 0 breaks eq. 53 (p3 + rho sigma h3 > 0): the change was h3
        let e = b.validate("h3", &ParameterValue::Double(-0.0)).unwrap_err();
        assert!(
            e.starts_with("invalid parameter `h3` = -0: p3 + rho*sigma*h3"),
            "{e}"
        );
        let e = b
            .apply_all(&[("rho".to_string(), ParameterValue::Double(0.004))])
            .unwrap_err();
        assert!(e.contains("`rho` = 0.004") && e.contains("eq. 55"), "{e}");
    }

    #[test]
    fn a_string_in_exponent_form_is_taken_for_a_double_and_nothing_else() {
        // what rclpy sends for str(1e-11), str(1e-08), str(-2.5e+20)
        for (text, want) in [
            ("1e-11", 1e-11),
            ("1e-08", 1e-8),
            ("-2.5e+20", -2.5e20),
            ("+3E5", 3e5),
        ] {
            let got =
                exponent_string_as_double("weber_tolerance", ParameterValue::String(text.into()))
                    .unwrap();
            assert_eq!(got, ParameterValue::Double(want), "{text}");
        }
        // other strings for a double are refused, naming the parameter, the string and the rule
        for text in [
            "0.5", "abc", "1e", "e5", "1.e5", ".5e3", "1e5.0", "1e999", "inf", "nan", "", "1_0e5",
            " 1e5",
        ] {
            let e =
                exponent_string_as_double("h3", ParameterValue::String(text.into())).unwrap_err();
            assert!(
                e.starts_with(&format!(
                    "parameter `h3` is a double, got the string \"{text}\""
                )) && e.contains("with an exponent"),
                "{text}: {e}"
            );
        }
        // a count stays an integer, other parameters and other types pass unchanged
        let s = ParameterValue::String("1e3".into());
        assert_eq!(
            exponent_string_as_double("epsilon_points", s.clone()),
            Ok(s.clone())
        );
        assert_eq!(
            exponent_string_as_double("use_sim_time", s.clone()),
            Ok(s.clone())
        );
        assert_eq!(exponent_string_as_double("nope", s.clone()), Ok(s));
        assert_eq!(
            exponent_string_as_double("h3", ParameterValue::Integer(3)),
            Ok(ParameterValue::Integer(3))
        );
    }

    #[test]
    fn an_invalid_change_is_refused_with_the_reason_and_changes_nothing() {
        let (b, rx) = Bridge::new(Config::default());
        let e = b
            .validate("mass", &ParameterValue::Double(-1.0))
            .unwrap_err();
        assert!(e.contains("mass") && e.contains("positive"), "{e}");
        assert!(b.apply("mass", &ParameterValue::Double(-1.0)).is_err());
        let e = b
            .validate("epsilon_points", &ParameterValue::Integer(0))
            .unwrap_err();
        assert!(e.contains("epsilon_points"), "{e}");
        assert!(b
            .validate("epsilon_points", &ParameterValue::Double(2.5))
            .is_err());
        assert!(b
            .validate("h3", &ParameterValue::String("x".into()))
            .is_err());
        assert!(b.validate("h3", &ParameterValue::NotSet).is_err());
        assert!(b.validate("nope", &ParameterValue::Double(1.0)).is_err());
        assert_eq!(b.current().config, Config::default());
        assert_eq!(b.current().revision, 0);
        assert!(!rx.has_changed().unwrap());
    }
}
