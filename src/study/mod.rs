//! Stability studies (issue 23): the critical speeds over a grid of parameter values or a
//! sample of parameter distributions, one independent computation per point. Numerics and
//! data only; the CLI (`hopf-wheelset study`) runs the points on threads, journals them and
//! writes the table.
//!
//! - [`Spec`]: the parameter set (a [`Config`]) and the [`Design`]: a grid over 1–3 parameters
//!   ([`sample::Axis`], linear or log spacing) or distributions of N parameters
//!   ([`sample::Distribution`]: uniform, normal, log-normal, optionally bounded) sampled by
//!   Monte Carlo, Latin hypercube or a shifted Halton sequence with a seed
//!   ([`sample::Sampler`]), and the operating speeds at which each point's regime is read.
//!   [`Spec::new`] checks it against the parameter table; a refusal ([`StudyError`]) names the
//!   input and the rule.
//! - [`Points`]: point `i`'s parameter values, a function of the spec and `i` alone (so shards
//!   and resumed runs compute exactly the points of one uninterrupted run). A grid's point `i`
//!   is its axes' indices in row-major order: the last axis varies fastest.
//! - [`evaluate`]: one point: what `hopf-wheelset critical-speeds` computes
//!   ([`crate::branch::flange::critical_branch`]), as a [`evaluate::Outcome`].
//! - [`summary`]: quantiles of the nonlinear critical speed, the probability that it lies below
//!   each operating speed with a Wilson interval, the worst points.
//! - [`mod@file`]: the study file (YAML).

pub mod evaluate;
pub mod file;
pub mod sample;
pub mod summary;

use crate::config::{self, Config, ParamKind};
use sample::{Axis, Distribution, Law, Sampler, Spacing, Uniforms, HALTON_BASES};
use serde::{Deserialize, Serialize};

/// Most grid axes.
pub const MAX_AXES: usize = 3;
/// Most points of a study (grid or sample).
pub const MAX_POINTS: usize = 10_000_000;
/// Most operating speeds.
pub const MAX_SPEEDS: usize = 32;

/// What varies from point to point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// Every combination of the axes' values (1 to [`MAX_AXES`] axes).
    Grid(Vec<Axis>),
    /// `count` points drawn from the distributions.
    Sample {
        /// How the points are drawn.
        sampler: Sampler,
        /// The seed of every random draw.
        seed: u64,
        /// Number of points.
        count: usize,
        /// One per varied parameter.
        distributions: Vec<Distribution>,
    },
}

/// A study: the parameter set, what varies, and where the regime is read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spec {
    /// The parameter set every point starts from (a parameter file and `-p` overrides).
    pub base: Config,
    /// What varies.
    pub design: Design,
    /// Forward speeds (m/s) at which each point's regime is read, and the probability that the
    /// nonlinear critical speed lies below them is summarised.
    pub operating_speeds: Vec<f64>,
}

/// A study refused: which input, and the rule it breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// A varied parameter is not in the parameter table.
    #[error("{input}: unknown parameter `{name}` (`hopf-wheelset params` lists them)")]
    UnknownParameter {
        /// The input that named it (`--grid …`, `distribution 2`).
        input: String,
        /// The name.
        name: String,
    },
    /// A varied parameter is a count or a choice, not a real number.
    #[error(
        "{input}: parameter `{name}` is an integer setting; a study varies real parameters only"
    )]
    NotReal {
        /// The input that named it.
        input: String,
        /// The name.
        name: String,
    },
    /// The same parameter varied twice.
    #[error("{input}: parameter `{name}` is varied twice")]
    Duplicate {
        /// The input that named it the second time.
        input: String,
        /// The name.
        name: String,
    },
    /// A value breaks the parameter's own rule (its row in the parameter table).
    #[error("{input}: {error}")]
    Parameter {
        /// The input that gave the value.
        input: String,
        /// The parameter, value and rule.
        error: config::ParamError,
    },
    /// Any other rule of the study's inputs.
    #[error("{input}: {rule}")]
    Rule {
        /// The input.
        input: String,
        /// The rule it breaks, in words.
        rule: String,
    },
}

fn rule(input: &str, rule: impl Into<String>) -> StudyError {
    StudyError::Rule {
        input: input.to_string(),
        rule: rule.into(),
    }
}

/// The parameter `name` as a study may vary it: known and real.
fn real_parameter(input: &str, name: &str) -> Result<&'static config::ParamSpec, StudyError> {
    let s = config::spec(name).ok_or_else(|| StudyError::UnknownParameter {
        input: input.into(),
        name: name.into(),
    })?;
    if s.kind != ParamKind::Double {
        return Err(StudyError::NotReal {
            input: input.into(),
            name: name.into(),
        });
    }
    Ok(s)
}

/// `v` against the parameter's own rule.
fn check_value(input: &str, s: &'static config::ParamSpec, v: f64) -> Result<(), StudyError> {
    match s.rule.check(v) {
        None => Ok(()),
        Some(r) => Err(StudyError::Parameter {
            input: input.into(),
            error: config::ParamError {
                parameter: s.name,
                value: v,
                rule: r,
            },
        }),
    }
}

/// How an axis is written on the command line (`--grid p3=1e5:5e6:50:log`), for refusals.
pub fn axis_input(a: &Axis) -> String {
    let log = if a.spacing == Spacing::Log {
        ":log"
    } else {
        ""
    };
    format!("grid {}={}:{}:{}{log}", a.name, a.from, a.to, a.n)
}

fn check_axis(a: &Axis) -> Result<(), StudyError> {
    let input = axis_input(a);
    let s = real_parameter(&input, &a.name)?;
    if a.n == 0 {
        return Err(rule(&input, "N must be at least 1"));
    }
    if !(a.from.is_finite() && a.to.is_finite()) {
        return Err(rule(&input, "FROM and TO must be finite numbers"));
    }
    if a.n == 1 && a.from != a.to {
        return Err(rule(&input, "with N = 1 FROM must equal TO"));
    }
    if a.spacing == Spacing::Log {
        if !(a.from > 0.0 && a.to > 0.0) {
            return Err(rule(&input, "log spacing needs FROM > 0 and TO > 0"));
        }
        if a.from > a.to {
            return Err(rule(&input, "log spacing needs FROM <= TO"));
        }
    }
    // the parameter's rule at the ends: for a real parameter it is an interval, so the ends
    // decide for every value between
    check_value(&input, s, a.from)?;
    check_value(&input, s, a.to)
}

fn check_distribution(k: usize, d: &Distribution) -> Result<(), StudyError> {
    let input = format!("distribution {} (`{}`)", k + 1, d.name);
    let s = real_parameter(&input, &d.name)?;
    let finite = |v: f64| v.is_finite();
    match d.law {
        Law::Uniform { low, high } => {
            if !(finite(low) && finite(high) && low < high) {
                return Err(rule(&input, "uniform needs finite low < high"));
            }
        }
        Law::Normal { mean, sd } => {
            if !(finite(mean) && finite(sd) && sd > 0.0) {
                return Err(rule(&input, "normal needs a finite mean and sd > 0"));
            }
        }
        Law::LogNormal { mu, sigma } => {
            if !(finite(mu) && finite(sigma) && sigma > 0.0) {
                return Err(rule(&input, "log_normal needs a finite mu and sigma > 0"));
            }
        }
    }
    for b in [d.lower, d.upper].into_iter().flatten() {
        if !finite(b) {
            return Err(rule(&input, "bounds must be finite numbers"));
        }
        check_value(&input, s, b)?;
    }
    if let (Some(lo), Some(hi)) = (d.lower, d.upper) {
        if lo >= hi {
            return Err(rule(&input, "lower must be below upper"));
        }
    }
    let (lo, hi) = d.kept();
    if hi - lo <= 1e-12 {
        return Err(rule(
            &input,
            "the bounds keep no probability of the law (below 1e-12)",
        ));
    }
    Ok(())
}

/// Checks a design's axes or distributions; the varied parameters as `(input, name)`.
fn check_design(design: &Design) -> Result<Vec<(String, String)>, StudyError> {
    Ok(match design {
        Design::Grid(axes) => {
            if axes.is_empty() || axes.len() > MAX_AXES {
                return Err(rule(
                    "grid",
                    format!("a grid has 1 to {MAX_AXES} axes, not {}", axes.len()),
                ));
            }
            for a in axes {
                check_axis(a)?;
            }
            let n = axes.iter().try_fold(1usize, |acc, a| acc.checked_mul(a.n));
            if n.is_none_or(|n| n > MAX_POINTS) {
                return Err(rule("grid", format!("at most {MAX_POINTS} points")));
            }
            axes.iter()
                .map(|a| (axis_input(a), a.name.clone()))
                .collect()
        }
        Design::Sample {
            sampler,
            count,
            distributions,
            ..
        } => {
            if distributions.is_empty() {
                return Err(rule("sample", "at least one distribution"));
            }
            if *count == 0 || *count > MAX_POINTS {
                return Err(rule(
                    "sample count",
                    format!("must be 1 to {MAX_POINTS}, not {count}"),
                ));
            }
            if *sampler == Sampler::Halton && distributions.len() > HALTON_BASES.len() {
                return Err(rule(
                    "sample",
                    format!("halton samples at most {} parameters", HALTON_BASES.len()),
                ));
            }
            for (k, d) in distributions.iter().enumerate() {
                check_distribution(k, d)?;
            }
            distributions
                .iter()
                .enumerate()
                .map(|(k, d)| (format!("distribution {}", k + 1), d.name.clone()))
                .collect()
        }
    })
}

impl Spec {
    /// A study, checked: each varied parameter known, real and varied once; a grid of 1 to
    /// [`MAX_AXES`] axes with `N ≥ 1`, finite ends, log spacing only on positive ends with
    /// `FROM ≤ TO`, and the parameter's rule at both ends; a sample of 1 to [`MAX_POINTS`]
    /// points whose laws are proper and whose bounds obey the parameter's rule and keep some
    /// probability; at most [`MAX_SPEEDS`] finite positive operating speeds; the base set valid.
    /// Values between a sample's bounds (or of an unbounded law) that break a parameter's rule,
    /// and combinations that break a whole-set rule, fail at their point, not here.
    pub fn new(
        base: Config,
        design: Design,
        operating_speeds: Vec<f64>,
    ) -> Result<Self, StudyError> {
        base.validate().map_err(|error| StudyError::Parameter {
            input: "the parameter set".into(),
            error,
        })?;
        let names = check_design(&design)?;
        for (k, (input, name)) in names.iter().enumerate() {
            if names[..k].iter().any(|(_, n)| n == name) {
                return Err(StudyError::Duplicate {
                    input: input.clone(),
                    name: name.clone(),
                });
            }
        }
        if operating_speeds.len() > MAX_SPEEDS {
            return Err(rule(
                "operating speeds",
                format!("at most {MAX_SPEEDS} operating speeds"),
            ));
        }
        if let Some(v) = operating_speeds
            .iter()
            .find(|v| !(v.is_finite() && **v > 0.0))
        {
            return Err(rule(
                &format!("operating speed {v}"),
                "must be a finite speed > 0 m/s",
            ));
        }
        Ok(Self {
            base,
            design,
            operating_speeds,
        })
    }

    /// The varied parameters' names, in the design's order (the table's columns).
    pub fn names(&self) -> Vec<&str> {
        match &self.design {
            Design::Grid(axes) => axes.iter().map(|a| a.name.as_str()).collect(),
            Design::Sample { distributions, .. } => {
                distributions.iter().map(|d| d.name.as_str()).collect()
            }
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        match &self.design {
            Design::Grid(axes) => axes.iter().map(|a| a.n).product(),
            Design::Sample { count, .. } => *count,
        }
    }

    /// Whether the study has no points (never, for a checked spec).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The point enumerator (for a Latin hypercube it draws the permutations, `O(len)`).
    pub fn points(&self) -> Points<'_> {
        let uniforms = match &self.design {
            Design::Grid(_) => None,
            Design::Sample {
                sampler,
                seed,
                count,
                distributions,
            } => Some(Uniforms::new(*sampler, *seed, *count, distributions.len())),
        };
        Points {
            spec: self,
            uniforms,
        }
    }
}

/// The points of a [`Spec`]: point `i`'s values depend on the spec and `i` only.
#[derive(Debug, Clone)]
pub struct Points<'a> {
    spec: &'a Spec,
    uniforms: Option<Uniforms>,
}

impl Points<'_> {
    /// Point `i`'s values of the varied parameters (`i < spec.len()`), in [`Spec::names`]
    /// order, each in its parameter's unit.
    pub fn values(&self, i: usize) -> Vec<f64> {
        match (&self.spec.design, &self.uniforms) {
            (Design::Grid(axes), _) => {
                let mut rest = i;
                let mut out = vec![0.0; axes.len()];
                for (k, a) in axes.iter().enumerate().rev() {
                    out[k] = a.value(rest % a.n);
                    rest /= a.n;
                }
                out
            }
            (Design::Sample { distributions, .. }, Some(u)) => u
                .point(i, distributions.len())
                .into_iter()
                .zip(distributions)
                .map(|(u, d)| d.quantile(u))
                .collect(),
            (Design::Sample { .. }, None) => unreachable!("a sample's points have uniforms"),
        }
    }

    /// The spec's operating speeds (m/s).
    pub fn operating_speeds(&self) -> &[f64] {
        &self.spec.operating_speeds
    }

    /// Point `i`'s parameter set: the base with the varied values, validated (a refusal names
    /// the parameter and its rule: the point fails, the study goes on).
    pub fn config(&self, values: &[f64]) -> Result<Config, config::ParamError> {
        let mut c = self.spec.base;
        let names = self.spec.names();
        for (name, v) in names.iter().zip(values) {
            let s = config::spec(name).expect("a checked spec names known parameters");
            match s.set(&mut c, *v) {
                Ok(()) => {}
                Err(config::SetError::Invalid(e)) => return Err(e),
                Err(_) => unreachable!("a checked spec varies real parameters only"),
            }
        }
        c.validate_change(&names)?;
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(axes: Vec<Axis>) -> Result<Spec, StudyError> {
        Spec::new(Config::default(), Design::Grid(axes), vec![3.0])
    }

    fn axis(name: &str, from: f64, to: f64, n: usize, spacing: Spacing) -> Axis {
        Axis {
            name: name.into(),
            from,
            to,
            n,
            spacing,
        }
    }

    #[test]
    fn grid_points_are_row_major_with_the_last_axis_fastest() {
        let s = grid(vec![
            axis("p3", 1e5, 1e6, 3, Spacing::Log),
            axis("flange_stiffness", 1e7, 2e7, 2, Spacing::Linear),
        ])
        .unwrap();
        assert_eq!(s.len(), 6);
        let p = s.points();
        assert_eq!(p.values(0), vec![1e5, 1e7]);
        assert_eq!(p.values(1), vec![1e5, 2e7]);
        assert_eq!(p.values(5), vec![1e6, 2e7]);
        let c = p.config(&p.values(3)).unwrap();
        assert_eq!(c.wheelset.flange_stiffness, 2e7);
        assert_eq!(c.wheelset.p3, Axis::value(&s_axis(&s, 0), 1));
    }

    fn s_axis(s: &Spec, k: usize) -> Axis {
        match &s.design {
            Design::Grid(a) => a[k].clone(),
            _ => unreachable!(),
        }
    }

    #[test]
    fn refusals_name_the_input_and_the_rule() {
        let e = grid(vec![axis("p33", 1.0, 2.0, 2, Spacing::Linear)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "grid p33=1:2:2: unknown parameter `p33` (`hopf-wheelset params` lists them)"
        );
        let e = grid(vec![axis("p3", 1.0, 2.0, 0, Spacing::Linear)]).unwrap_err();
        assert_eq!(e.to_string(), "grid p3=1:2:0: N must be at least 1");
        let e = grid(vec![axis("p3", 5.0, 2.0, 3, Spacing::Log)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "grid p3=5:2:3:log: log spacing needs FROM <= TO"
        );
        let e = grid(vec![axis("p3", 0.0, 2.0, 3, Spacing::Log)]).unwrap_err();
        assert!(e.to_string().contains("log spacing needs FROM > 0"), "{e}");
        let e = grid(vec![axis(
            "flange_stiffness",
            -1.0,
            2.0,
            3,
            Spacing::Linear,
        )])
        .unwrap_err();
        assert!(
            e.to_string().starts_with(
                "grid flange_stiffness=-1:2:3: invalid parameter `flange_stiffness` = -1"
            ),
            "{e}"
        );
        let e = grid(vec![axis("epsilon_points", 1.0, 2.0, 2, Spacing::Linear)]).unwrap_err();
        assert!(matches!(e, StudyError::NotReal { .. }), "{e}");
        let e = grid(vec![
            axis("p3", 1.0, 2.0, 2, Spacing::Linear),
            axis("p3", 1.0, 2.0, 2, Spacing::Linear),
        ])
        .unwrap_err();
        assert!(matches!(e, StudyError::Duplicate { .. }), "{e}");
    }
}
