//! The study file (YAML, read with the hardened loader of [`crate::params_file`]): the design
//! and the operating speeds. The parameter set comes from `--params` and `-p`, as for every
//! command.
//!
//! ```yaml
//! study:
//!   operating_speeds: [2.7, 3.0]          # m/s
//!   grid:                                 # 1 to 3 axes; or `sample:`, not both
//!     - {parameter: p3, from: 1.0e5, to: 5.0e6, n: 50, spacing: log}
//!     - {parameter: flange_stiffness, from: 5.0e6, to: 3.0e7, n: 50}   # spacing: linear
//!   # sample:
//!   #   sampler: latin_hypercube          # monte_carlo, latin_hypercube or halton
//!   #   count: 2000
//!   #   seed: 1
//!   #   distributions:
//!   #     - {parameter: p3, law: log_normal, mu: 14.5, sigma: 0.3, lower: 1.0e5}
//!   #     - {parameter: flange_stiffness, law: uniform, low: 5.0e6, high: 3.0e7}
//!   #     - {parameter: creep_coefficient, law: normal, mean: 1.335e7, sd: 1.0e6, upper: 2.0e7}
//! ```

use super::sample::{Axis, Distribution, Law, Sampler, Spacing};
use super::StudyError;
use yaml_rust2::Yaml;

/// A sample as a study file gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSpec {
    /// How the points are drawn.
    pub sampler: Sampler,
    /// Number of points.
    pub count: usize,
    /// The seed.
    pub seed: u64,
    /// One per varied parameter.
    pub distributions: Vec<Distribution>,
}

/// What a study file holds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StudyFile {
    /// Grid axes (empty if none).
    pub grid: Vec<Axis>,
    /// The sample, if any.
    pub sample: Option<SampleSpec>,
    /// Operating speeds (m/s).
    pub operating_speeds: Vec<f64>,
}

fn bad(at: &str, rule: impl Into<String>) -> StudyError {
    StudyError::Rule {
        input: format!("study file, {at}"),
        rule: rule.into(),
    }
}

fn number(y: &Yaml, at: &str) -> Result<f64, StudyError> {
    match y {
        Yaml::Real(s) | Yaml::String(s) => s
            .parse::<f64>()
            .map_err(|_| bad(at, format!("`{s}` is not a number"))),
        Yaml::Integer(i) => Ok(*i as f64),
        other => Err(bad(at, format!("expected a number, got {other:?}"))),
    }
}

fn count(y: &Yaml, at: &str) -> Result<u64, StudyError> {
    match y {
        Yaml::Integer(i) if *i >= 0 => Ok(*i as u64),
        other => Err(bad(
            at,
            format!("expected a whole number >= 0, got {other:?}"),
        )),
    }
}

fn text<'y>(y: &'y Yaml, at: &str) -> Result<&'y str, StudyError> {
    y.as_str()
        .ok_or_else(|| bad(at, format!("expected a name, got {y:?}")))
}

/// The map `y` with only the keys `known`.
fn map<'y>(
    y: &'y Yaml,
    at: &str,
    known: &[&str],
) -> Result<&'y yaml_rust2::yaml::Hash, StudyError> {
    let h = y
        .as_hash()
        .ok_or_else(|| bad(at, "expected a map of keys"))?;
    for k in h.keys() {
        let k = k.as_str().unwrap_or("");
        if !known.contains(&k) {
            return Err(bad(
                at,
                format!("unknown key `{k}` (known: {})", known.join(", ")),
            ));
        }
    }
    Ok(h)
}

fn get<'y>(h: &'y yaml_rust2::yaml::Hash, key: &str) -> Option<&'y Yaml> {
    h.get(&Yaml::String(key.into()))
}

fn need<'y>(h: &'y yaml_rust2::yaml::Hash, key: &str, at: &str) -> Result<&'y Yaml, StudyError> {
    get(h, key).ok_or_else(|| bad(at, format!("`{key}` is missing")))
}

fn axis(y: &Yaml, at: &str) -> Result<Axis, StudyError> {
    let h = map(y, at, &["parameter", "from", "to", "n", "spacing"])?;
    let spacing = match get(h, "spacing").map(|s| text(s, at)).transpose()? {
        None | Some("linear") => Spacing::Linear,
        Some("log") => Spacing::Log,
        Some(s) => return Err(bad(at, format!("spacing `{s}`: must be linear or log"))),
    };
    Ok(Axis {
        name: text(need(h, "parameter", at)?, at)?.to_string(),
        from: number(need(h, "from", at)?, at)?,
        to: number(need(h, "to", at)?, at)?,
        n: count(need(h, "n", at)?, at)? as usize,
        spacing,
    })
}

fn distribution(y: &Yaml, at: &str) -> Result<Distribution, StudyError> {
    let keys = [
        "parameter",
        "law",
        "low",
        "high",
        "mean",
        "sd",
        "mu",
        "sigma",
        "lower",
        "upper",
    ];
    let h = map(y, at, &keys)?;
    let num = |k: &str| number(need(h, k, at)?, at);
    let law = match text(need(h, "law", at)?, at)? {
        "uniform" => Law::Uniform {
            low: num("low")?,
            high: num("high")?,
        },
        "normal" => Law::Normal {
            mean: num("mean")?,
            sd: num("sd")?,
        },
        "log_normal" => Law::LogNormal {
            mu: num("mu")?,
            sigma: num("sigma")?,
        },
        s => {
            return Err(bad(
                at,
                format!("law `{s}`: must be uniform, normal or log_normal"),
            ))
        }
    };
    let bound = |k: &str| get(h, k).map(|v| number(v, at)).transpose();
    Ok(Distribution {
        name: text(need(h, "parameter", at)?, at)?.to_string(),
        law,
        lower: bound("lower")?,
        upper: bound("upper")?,
    })
}

fn sample(y: &Yaml) -> Result<SampleSpec, StudyError> {
    let at = "sample";
    let h = map(y, at, &["sampler", "count", "seed", "distributions"])?;
    let sampler = match text(need(h, "sampler", at)?, at)? {
        "monte_carlo" => Sampler::MonteCarlo,
        "latin_hypercube" => Sampler::LatinHypercube,
        "halton" => Sampler::Halton,
        s => {
            return Err(bad(
                at,
                format!("sampler `{s}`: must be monte_carlo, latin_hypercube or halton"),
            ))
        }
    };
    let list = need(h, "distributions", at)?
        .as_vec()
        .ok_or_else(|| bad(at, "`distributions` must be a list"))?;
    let distributions = list
        .iter()
        .enumerate()
        .map(|(k, d)| distribution(d, &format!("distribution {}", k + 1)))
        .collect::<Result<_, _>>()?;
    Ok(SampleSpec {
        sampler,
        count: count(need(h, "count", at)?, "sample count")? as usize,
        seed: count(need(h, "seed", at)?, "sample seed")?,
        distributions,
    })
}

/// Parses the text of a study file.
pub fn parse(text_of_file: &str) -> Result<StudyFile, StudyError> {
    let docs =
        crate::params_file::load_yaml(text_of_file).map_err(|e| bad("YAML", e.to_string()))?;
    let [doc] = docs.as_slice() else {
        return Err(bad("YAML", "expected one document with a `study:` map"));
    };
    let top = map(doc, "top level", &["study"])?;
    let h = map(
        need(top, "study", "top level")?,
        "study",
        &["grid", "sample", "operating_speeds"],
    )?;
    let mut out = StudyFile::default();
    if let Some(g) = get(h, "grid") {
        let list = g
            .as_vec()
            .ok_or_else(|| bad("grid", "must be a list of axes"))?;
        for (k, a) in list.iter().enumerate() {
            out.grid.push(axis(a, &format!("grid axis {}", k + 1))?);
        }
    }
    if let Some(s) = get(h, "sample") {
        out.sample = Some(sample(s)?);
    }
    if let Some(v) = get(h, "operating_speeds") {
        let list = v
            .as_vec()
            .ok_or_else(|| bad("operating_speeds", "must be a list of speeds (m/s)"))?;
        for s in list {
            out.operating_speeds.push(number(s, "operating_speeds")?);
        }
    }
    if !out.grid.is_empty() && out.sample.is_some() {
        return Err(bad("study", "give `grid:` or `sample:`, not both"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_file_parses_and_unknown_keys_are_refused() {
        let f = parse(
            "study:\n  operating_speeds: [2.7, 3]\n  sample:\n    sampler: halton\n    count: 8\n    seed: 3\n    distributions:\n      - {parameter: p3, law: log_normal, mu: 14.5, sigma: 0.3, lower: 1.0e5}\n",
        )
        .unwrap();
        assert_eq!(f.operating_speeds, vec![2.7, 3.0]);
        let s = f.sample.unwrap();
        assert_eq!((s.sampler, s.count, s.seed), (Sampler::Halton, 8, 3));
        assert_eq!(s.distributions[0].lower, Some(1e5));
        let e = parse("study:\n  grid:\n    - {parameter: p3, from: 1, to: 2, n: 2, step: 1}\n")
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("study file, grid axis 1: unknown key `step`"),
            "{e}"
        );
    }
}
