//! ROS 2 parameter files (`--params-file`, `--params`): the YAML layout
//!
//! ```yaml
//! hopf_wheelset:            # node name, "/ns/node", "/**" or "/**/node"
//!   ros__parameters:
//!     h3: 10.35
//! ```
//!
//! and applying typed values to a [`Config`]. Pure parsing: no file system access here beyond
//! [`load_file`], no ROS.

use crate::config::{spec, Config, ParamError, ParamKind, SetError};
use std::fmt;
use yaml_rust2::{Yaml, YamlLoader};

/// A parameter value as ROS 2 types it.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// `bool`
    Bool(bool),
    /// `integer` (64-bit)
    Integer(i64),
    /// `double`
    Double(f64),
    /// `string`
    String(String),
    /// Any array type (not used by this node's parameters).
    Array(String),
}

impl ParamValue {
    /// The ROS type name of the value, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamValue::Bool(_) => "bool",
            ParamValue::Integer(_) => "integer",
            ParamValue::Double(_) => "double",
            ParamValue::String(_) => "string",
            ParamValue::Array(_) => "array",
        }
    }

    /// Parses a command-line value the way `ros2 run … -p name:=value` does (YAML scalar rules):
    /// `3` is an integer, `3.0`, `1e3`, `.nan`, `.inf` doubles, `true` a bool, else a string.
    /// Plain `nan`, `inf` and `-inf` are taken as doubles too, so that they reach validation
    /// and are refused there as non-finite rather than as strings.
    pub fn parse_scalar(text: &str) -> ParamValue {
        let lower = text.trim().to_ascii_lowercase();
        if matches!(
            lower.as_str(),
            "nan" | "inf" | "+inf" | "-inf" | "infinity" | "-infinity"
        ) {
            if let Ok(v) = lower.parse::<f64>() {
                return ParamValue::Double(v);
            }
        }
        match YamlLoader::load_from_str(text) {
            Ok(docs) if docs.len() == 1 => from_yaml(&docs[0]),
            _ => ParamValue::String(text.to_string()),
        }
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Integer(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d}"),
            ParamValue::String(s) => write!(f, "{s:?}"),
            ParamValue::Array(s) => write!(f, "{s}"),
        }
    }
}

fn from_yaml(y: &Yaml) -> ParamValue {
    match y {
        Yaml::Real(s) => ParamValue::Double(y.as_f64().unwrap_or_else(|| parse_real(s))),
        Yaml::Integer(i) => ParamValue::Integer(*i),
        Yaml::Boolean(b) => ParamValue::Bool(*b),
        Yaml::String(s) => ParamValue::String(s.clone()),
        Yaml::Array(a) => ParamValue::Array(format!("array of {} items", a.len())),
        Yaml::Null => ParamValue::String(String::new()),
        other => ParamValue::String(format!("{other:?}")),
    }
}

fn parse_real(s: &str) -> f64 {
    match s.trim_start_matches('+') {
        ".nan" | ".NaN" | ".NAN" => f64::NAN,
        ".inf" | ".Inf" | ".INF" => f64::INFINITY,
        "-.inf" | "-.Inf" | "-.INF" => f64::NEG_INFINITY,
        t => t.parse().unwrap_or(f64::NAN),
    }
}

/// What went wrong reading a parameter file or applying a value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamsFileError {
    /// The file could not be read.
    Io(String, String),
    /// Not valid YAML (with the parser's line and column).
    Yaml(String),
    /// Valid YAML without the `<node>: ros__parameters:` layout.
    Layout(String),
    /// A value of the wrong type for its parameter.
    Type {
        /// Parameter name.
        name: String,
        /// The type the parameter has.
        expected: &'static str,
        /// The value given.
        got: ParamValue,
    },
    /// A name that is not a parameter of this node.
    Unknown(String),
    /// A whole number a count or an algorithm choice cannot hold (negative, not a code).
    Invalid(ParamError),
}

impl fmt::Display for ParamsFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamsFileError::Io(p, e) => write!(f, "cannot read parameter file {p}: {e}"),
            ParamsFileError::Yaml(e) => write!(f, "malformed YAML in parameter file: {e}"),
            ParamsFileError::Layout(e) => write!(f, "parameter file layout: {e}"),
            ParamsFileError::Type {
                name,
                expected,
                got,
            } => write!(
                f,
                "parameter `{name}` has type {expected}, got {} value {got}",
                got.type_name()
            ),
            ParamsFileError::Unknown(n) => write!(f, "{}", SetError::Unknown(n.clone())),
            ParamsFileError::Invalid(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ParamsFileError {}

/// Does the YAML node key `key` address the node `/namespace/name`? ROS 2 accepts the bare name,
/// the fully qualified name, `/**` and `/**/name`.
pub fn key_matches(key: &str, namespace: &str, name: &str) -> bool {
    let ns = namespace.trim_end_matches('/');
    let fq = format!("{ns}/{name}");
    key == "/**" || key == name || key == fq || key == format!("/**/{name}") || {
        // "ns/name" without the leading slash
        key.strip_prefix('/').is_none() && format!("/{key}") == fq
    }
}

/// Parses the text of a ROS 2 parameter file and returns the parameters addressed to the node
/// `/namespace/name`, in file order, nested maps flattened with `.`. Later keys override earlier.
pub fn parse_ros_params(
    text: &str,
    namespace: &str,
    name: &str,
) -> Result<Vec<(String, ParamValue)>, ParamsFileError> {
    let docs = YamlLoader::load_from_str(text).map_err(|e| ParamsFileError::Yaml(e.to_string()))?;
    let doc = match docs.as_slice() {
        [] => {
            return Err(ParamsFileError::Layout(
                "the file is empty; expected `<node name>:` with `ros__parameters:` under it"
                    .into(),
            ))
        }
        [d] => d,
        _ => {
            return Err(ParamsFileError::Layout(
                "more than one YAML document".into(),
            ))
        }
    };
    let top = doc.as_hash().ok_or_else(|| {
        ParamsFileError::Layout(
            "the top level must be a map of node names (e.g. `hopf_wheelset:` or `/**:`)".into(),
        )
    })?;
    let mut out = Vec::new();
    let mut any_ros_params = false;
    for (k, v) in top {
        let key = k
            .as_str()
            .ok_or_else(|| ParamsFileError::Layout(format!("node key {k:?} is not a string")))?;
        let inner = v.as_hash().ok_or_else(|| {
            ParamsFileError::Layout(format!("`{key}:` must hold a map with `ros__parameters:`"))
        })?;
        let params = inner
            .get(&Yaml::String("ros__parameters".into()))
            .ok_or_else(|| {
                ParamsFileError::Layout(format!("`{key}:` has no `ros__parameters:` key"))
            })?;
        any_ros_params = true;
        if !key_matches(key, namespace, name) {
            continue;
        }
        let map = params.as_hash().ok_or_else(|| {
            ParamsFileError::Layout(format!("`{key}: ros__parameters:` must be a map"))
        })?;
        flatten("", map, &mut out)?;
    }
    if !any_ros_params {
        return Err(ParamsFileError::Layout(
            "no `ros__parameters:` section".into(),
        ));
    }
    Ok(out)
}

fn flatten(
    prefix: &str,
    map: &yaml_rust2::yaml::Hash,
    out: &mut Vec<(String, ParamValue)>,
) -> Result<(), ParamsFileError> {
    for (k, v) in map {
        let k = match k {
            Yaml::String(s) => s.clone(),
            Yaml::Integer(i) => i.to_string(),
            other => {
                return Err(ParamsFileError::Layout(format!(
                    "parameter name {other:?} is not a string"
                )))
            }
        };
        let full = if prefix.is_empty() {
            k
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Yaml::Hash(h) => flatten(&full, h, out)?,
            other => out.push((full, from_yaml(other))),
        }
    }
    Ok(())
}

/// The parameter every ROS 2 node has (ros2-client declares it). `ros2 param dump` writes it,
/// so a dumped file carries it; this node runs on wall-clock time and skips it.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// Reads a parameter file from disk (see [`parse_ros_params`]).
pub fn load_file(
    path: &std::path::Path,
    namespace: &str,
    name: &str,
) -> Result<Vec<(String, ParamValue)>, ParamsFileError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ParamsFileError::Io(path.display().to_string(), e.to_string()))?;
    parse_ros_params(&text, namespace, name)
}

/// Stores one typed value in `config`, checking the name and the type: a double parameter takes
/// doubles and integers, an integer parameter takes integers (and whole-valued doubles).
pub fn apply(config: &mut Config, name: &str, value: &ParamValue) -> Result<(), ParamsFileError> {
    let s = spec(name).ok_or_else(|| ParamsFileError::Unknown(name.to_string()))?;
    let v = match (s.kind, value) {
        (_, ParamValue::Double(d)) => *d,
        (_, ParamValue::Integer(i)) => *i as f64,
        (kind, got) => {
            return Err(ParamsFileError::Type {
                name: name.to_string(),
                expected: match kind {
                    ParamKind::Double => "double",
                    ParamKind::Integer => "integer",
                },
                got: got.clone(),
            })
        }
    };
    config.set(name, v).map_err(|e| match e {
        SetError::Invalid(e) => ParamsFileError::Invalid(e),
        _ => ParamsFileError::Type {
            name: name.to_string(),
            expected: "integer",
            got: value.clone(),
        },
    })
}

/// Writes `config` as a ROS 2 parameter file for node `node` (every parameter, in
/// [`crate::config::PARAMS`] order, with units in comments).
pub fn to_ros_yaml(config: &Config, node: &str) -> String {
    let mut s = format!("{node}:\n  ros__parameters:\n");
    for p in crate::config::PARAMS {
        let v = config.get(p.name).unwrap_or(f64::NAN);
        let val = match p.kind {
            ParamKind::Integer => format!("{}", v as i64),
            ParamKind::Double => format_double(v),
        };
        s += &format!(
            "    {}: {}  # {} [{}]\n",
            p.name, val, p.description, p.unit
        );
    }
    s
}

/// A double in a form YAML reads back as a double (always with `.` or an exponent).
pub fn format_double(v: f64) -> String {
    if v.is_nan() {
        ".nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { ".inf" } else { "-.inf" }.into()
    } else {
        let s = format!("{v:?}");
        if s.contains('.') || s.contains('e') {
            s
        } else {
            format!("{s}.0")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_parsing_follows_yaml_types() {
        assert_eq!(ParamValue::parse_scalar("3"), ParamValue::Integer(3));
        assert_eq!(ParamValue::parse_scalar("3.5"), ParamValue::Double(3.5));
        assert_eq!(ParamValue::parse_scalar("1e3"), ParamValue::Double(1000.0));
        assert!(matches!(ParamValue::parse_scalar(".nan"), ParamValue::Double(d) if d.is_nan()));
        assert_eq!(ParamValue::parse_scalar("true"), ParamValue::Bool(true));
        assert_eq!(
            ParamValue::parse_scalar("abc"),
            ParamValue::String("abc".into())
        );
    }

    #[test]
    fn written_yaml_reads_back_identically() {
        let mut c = Config::default();
        c.wheelset.h3 = 51.75;
        let text = to_ros_yaml(&c, "hopf_wheelset");
        let vals = parse_ros_params(&text, "/", "hopf_wheelset").unwrap();
        let mut d = Config::default();
        for (n, v) in &vals {
            apply(&mut d, n, v).unwrap();
        }
        assert_eq!(c, d);
    }

    #[test]
    fn node_keys_match_like_ros() {
        assert!(key_matches("/**", "/", "n"));
        assert!(key_matches("n", "/", "n"));
        assert!(key_matches("/n", "/", "n"));
        assert!(key_matches("/ns/n", "/ns", "n"));
        assert!(key_matches("ns/n", "/ns", "n"));
        assert!(key_matches("/**/n", "/ns", "n"));
        assert!(!key_matches("/other", "/", "n"));
    }
}
