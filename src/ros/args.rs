//! `--ros-args` the ROS 2 way (ros2-client does not parse them): `-p name:=value`,
//! `--params-file FILE`, `-r __node:=NAME`, `-r __ns:=/NS`, topic and service remapping
//! `-r FROM:=TO` ([`super::names`]), and `ROS_DOMAIN_ID` from the environment. Parameter values and files go through [`crate::params_file`], the same parser as
//! the CLI's `--params` and `-p`.

use super::names::{self, NameError, Remap, RemapRule, Resolver};
use crate::config::Config;
use crate::params_file::{self, Builder, ParamValue, USE_SIM_TIME};
use std::fmt;
use std::path::PathBuf;

/// Default node name.
pub const DEFAULT_NODE_NAME: &str = "hopf_wheelset";

/// One parameter source, in command-line order (later ones override earlier ones, as in rcl).
#[derive(Debug, Clone, PartialEq)]
pub enum ParamSource {
    /// `-p name:=value`
    Override(String, ParamValue),
    /// `--params-file FILE`
    File(PathBuf),
}

/// What `--ros-args` asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct RosArgs {
    /// Node name (`-r __node:=…`), default [`DEFAULT_NODE_NAME`].
    pub node_name: String,
    /// Absolute namespace (`-r __ns:=…`), default `/`.
    pub namespace: String,
    /// Parameter sources in order.
    pub params: Vec<ParamSource>,
    /// Topic and service remap rules (`-r FROM:=TO`), in command-line order (the first match
    /// wins).
    pub remaps: Vec<RemapRule>,
    /// Flags that rcl knows and this node accepts but ignores (`--log-level …`, `--enclave …`),
    /// to report once at start-up.
    pub ignored: Vec<String>,
}

impl Default for RosArgs {
    fn default() -> Self {
        Self {
            node_name: DEFAULT_NODE_NAME.into(),
            namespace: "/".into(),
            params: Vec::new(),
            remaps: Vec::new(),
            ignored: Vec::new(),
        }
    }
}

/// A command line this node cannot run with.
#[derive(Debug, Clone, PartialEq)]
pub enum ArgsError {
    /// An argument outside `--ros-args … [--]`.
    Unexpected(String),
    /// A flag without its value.
    MissingValue(&'static str),
    /// `-p` without `name:=value`.
    BadParam(String),
    /// `-r` that is not a remap rule.
    BadRemap(NameError),
    /// A node name or namespace ROS would reject.
    BadName(String),
    /// A flag of `--ros-args` this node does not know.
    UnknownFlag(String),
    /// `ROS_DOMAIN_ID` is not a domain id.
    BadDomainId(String),
}

impl fmt::Display for ArgsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArgsError::Unexpected(a) => write!(
                f,
                "unexpected argument `{a}` (the node takes only `--ros-args -p NAME:=VALUE --params-file FILE -r FROM:=TO -r __node:=NAME -r __ns:=/NS`)"
            ),
            ArgsError::MissingValue(flag) => write!(f, "`{flag}` needs a value"),
            ArgsError::BadParam(a) => {
                write!(f, "`-p {a}`: expected NAME:=VALUE (e.g. `-p h3:=10.35`)")
            }
            ArgsError::BadRemap(e) => write!(f, "{e}"),
            ArgsError::BadName(e) => write!(f, "{e}"),
            ArgsError::UnknownFlag(a) => write!(f, "unknown --ros-args flag `{a}`"),
            ArgsError::BadDomainId(v) => write!(
                f,
                "ROS_DOMAIN_ID={v:?}: must be an integer from 0 to 232 (or unset)"
            ),
        }
    }
}

impl std::error::Error for ArgsError {}

/// Checks a base name the way rcl does: letters, digits and `_`, not starting with a digit,
/// no `__`.
fn check_base_name(what: &str, s: &str) -> Result<(), ArgsError> {
    let ok = !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && !s.contains("__");
    if ok {
        Ok(())
    } else {
        Err(ArgsError::BadName(format!(
            "invalid {what} `{s}`: use letters, digits and single underscores, not starting with a digit"
        )))
    }
}

/// Normalises a namespace to `/a/b` form (a relative `a/b` is taken from the root, as rcl does).
fn normalise_namespace(ns: &str) -> Result<String, ArgsError> {
    let trimmed = ns.trim_matches('/');
    if trimmed.is_empty() {
        return Ok("/".into());
    }
    for tok in trimmed.split('/') {
        check_base_name("namespace component", tok)?;
    }
    Ok(format!("/{trimmed}"))
}

/// Parses the arguments after `hopf-wheelset node`. Everything must be inside `--ros-args`
/// (which may be closed by `--` and reopened).
pub fn parse<I, S>(args: I) -> Result<RosArgs, ArgsError>
where
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let args: Vec<String> = args.into_iter().map(|s| s.as_ref().to_string()).collect();
    let mut out = RosArgs::default();
    let mut renamed = Renamed::default();
    let mut in_ros = false;
    let mut i = 0;
    let value = |i: &mut usize, flag: &'static str| -> Result<String, ArgsError> {
        *i += 1;
        args.get(*i).cloned().ok_or(ArgsError::MissingValue(flag))
    };
    while i < args.len() {
        let a = args[i].as_str();
        if a == "--ros-args" {
            in_ros = true;
        } else if !in_ros {
            return Err(ArgsError::Unexpected(a.to_string()));
        } else if a == "--" {
            in_ros = false;
        } else if a == "-p" || a == "--param" {
            let v = value(&mut i, "-p")?;
            let (name, val) = v
                .split_once(":=")
                .ok_or_else(|| ArgsError::BadParam(v.clone()))?;
            let name = name.trim();
            if name.is_empty() {
                return Err(ArgsError::BadParam(v.clone()));
            }
            out.params.push(ParamSource::Override(
                name.to_string(),
                ParamValue::parse_scalar(val),
            ));
        } else if a == "--params-file" {
            out.params
                .push(ParamSource::File(value(&mut i, "--params-file")?.into()));
        } else if a == "-r" || a == "--remap" {
            let v = value(&mut i, "-r")?;
            remap(&mut out, &mut renamed, &v)?;
        } else if a == "--log-level" || a == "-e" || a == "--enclave" {
            let v = value(
                &mut i,
                if a == "--log-level" {
                    "--log-level"
                } else {
                    "--enclave"
                },
            )?;
            out.ignored.push(format!("{a} {v}"));
        } else if matches!(
            a,
            "--enable-rosout-logs"
                | "--disable-rosout-logs"
                | "--enable-stdout-logs"
                | "--disable-stdout-logs"
                | "--enable-external-lib-logs"
                | "--disable-external-lib-logs"
        ) {
            out.ignored.push(a.to_string());
        } else {
            return Err(ArgsError::UnknownFlag(a.to_string()));
        }
        i += 1;
    }
    Ok(out)
}

/// Which of `__node` / `__ns` a rule has set already: as in rcl, the first rule that applies
/// wins.
#[derive(Default)]
struct Renamed {
    node: bool,
    namespace: bool,
}

/// Applies one `-r` argument. `NODE:__node:=…` and `NODE:__ns:=…` apply only if NODE is this
/// node's default name (rcl compares with the name the node was created with); a name rule
/// is kept for the [`Resolver`] (its `NODE:` is compared with the final name there).
fn remap(out: &mut RosArgs, renamed: &mut Renamed, v: &str) -> Result<(), ArgsError> {
    let for_us = |n: &Option<String>| n.as_deref().is_none_or(|n| n == DEFAULT_NODE_NAME);
    match names::parse_rule(v).map_err(ArgsError::BadRemap)? {
        Remap::NodeName { node, name } => {
            check_base_name("node name", &name)?;
            if for_us(&node) && !renamed.node {
                out.node_name = name;
                renamed.node = true;
            }
        }
        Remap::Namespace { node, namespace } => {
            let ns = normalise_namespace(&namespace)?;
            if for_us(&node) && !renamed.namespace {
                out.namespace = ns;
                renamed.namespace = true;
            }
        }
        Remap::Name(rule) => out.remaps.push(rule),
    }
    Ok(())
}

impl RosArgs {
    /// The name resolver of the node these arguments describe: its final name and namespace
    /// and its remap rules.
    pub fn resolver(&self) -> Resolver {
        Resolver::new(&self.node_name, &self.namespace, self.remaps.clone())
    }
}

/// The DDS domain from the value of `ROS_DOMAIN_ID` (unset or empty: 0, as in rcl).
pub fn domain_id(env: Option<&str>) -> Result<u16, ArgsError> {
    match env.map(str::trim) {
        None | Some("") => Ok(0),
        Some(v) => match v.parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => Err(ArgsError::BadDomainId(v.to_string())),
        },
    }
}

/// The start-up parameter set: defaults, then every source in order, then validation of the
/// whole set. Names a file addresses to this node but that the node does not have are skipped
/// with one warning naming them (a `/**` file is often shared by several nodes), and so is a
/// file with no section for this node (the warning names the keys it has); an unknown `-p` name
/// is an error (it is a typo on this node's own command line). `use_sim_time` must be a bool.
pub fn resolve_config(args: &RosArgs) -> Result<(Config, Vec<String>), String> {
    let mut b = Builder::default();
    let mut warnings = Vec::new();
    for src in &args.params {
        match src {
            ParamSource::Override(name, value) => {
                let source = format!("-p {name}:={value}");
                if name == USE_SIM_TIME {
                    params_file::check_use_sim_time(value)
                } else {
                    b.apply(name, value, &source)
                }
                .map_err(|e| format!("{source}: {e}"))?
            }
            ParamSource::File(path) => {
                let shown = path.display().to_string();
                let source = format!("--params-file {shown}");
                b.from_file(&shown);
                let sections =
                    params_file::load_sections(path).map_err(|e| format!("--params-file: {e}"))?;
                let (ours, others): (Vec<_>, Vec<_>) = sections.into_iter().partition(|s| {
                    params_file::key_matches(&s.key, &args.namespace, &args.node_name)
                });
                if ours.is_empty() {
                    let keys: Vec<&str> = others.iter().map(|s| s.key.as_str()).collect();
                    warnings.push(format!(
                        "{source}: no section for this node ({} or `/**`), only for {}; nothing applied",
                        fully_qualified(args),
                        params_file::summarise(&keys)
                    ));
                }
                let mut unknown = Vec::new();
                for (name, value) in ours.iter().flat_map(|s| &s.params) {
                    let r = if name == USE_SIM_TIME {
                        params_file::check_use_sim_time(value)
                    } else {
                        b.apply(name, value, &source)
                    };
                    match r {
                        Ok(()) => {}
                        Err(params_file::ParamsFileError::Unknown(_)) => {
                            unknown.push(name.as_str())
                        }
                        Err(e) => return Err(format!("{source}: {e}")),
                    }
                }
                if !unknown.is_empty() {
                    warnings.push(format!(
                        "{source}: this node has no parameter{} {}; ignored",
                        if unknown.len() > 1 { "s" } else { "" },
                        params_file::summarise(&unknown)
                    ));
                }
            }
        }
    }
    let cfg = b
        .finish()
        .map_err(|e| format!("invalid start-up parameters: {e}"))?;
    Ok((cfg, warnings))
}

/// `/ns/name` of the node the arguments name.
fn fully_qualified(args: &RosArgs) -> String {
    if args.namespace == "/" {
        format!("`/{}`", args.node_name)
    } else {
        format!("`{}/{}`", args.namespace, args.node_name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_arguments_give_the_defaults() {
        let a = parse(Vec::<String>::new()).unwrap();
        assert_eq!(a, RosArgs::default());
        assert_eq!(a.node_name, "hopf_wheelset");
        assert_eq!(a.namespace, "/");
    }

    #[test]
    fn parameters_files_and_remaps_are_read_in_order() {
        let a = parse([
            "--ros-args",
            "-p",
            "h3:=10.35",
            "--params-file",
            "/tmp/x.yaml",
            "--param",
            "epsilon_points:=7",
            "-r",
            "__node:=wheelset_a",
            "--remap",
            "__ns:=/rig/front",
        ])
        .unwrap();
        assert_eq!(a.node_name, "wheelset_a");
        assert_eq!(a.namespace, "/rig/front");
        assert_eq!(
            a.params,
            vec![
                ParamSource::Override("h3".into(), ParamValue::Double(10.35)),
                ParamSource::File("/tmp/x.yaml".into()),
                ParamSource::Override("epsilon_points".into(), ParamValue::Integer(7)),
            ]
        );
    }

    #[test]
    fn values_follow_yaml_scalar_rules() {
        let a = parse(["--ros-args", "-p", "a:=3", "-p", "b:=.nan", "-p", "c:=x"]).unwrap();
        assert_eq!(
            a.params[0],
            ParamSource::Override("a".into(), ParamValue::Integer(3))
        );
        assert!(
            matches!(&a.params[1], ParamSource::Override(_, ParamValue::Double(v)) if v.is_nan())
        );
        assert_eq!(
            a.params[2],
            ParamSource::Override("c".into(), ParamValue::String("x".into()))
        );
    }

    #[test]
    fn namespaces_are_normalised_and_node_specific_remaps_accepted() {
        let a = parse([
            "--ros-args",
            "-r",
            "__ns:=rig/",
            "-r",
            "hopf_wheelset:__node:=b",
        ])
        .unwrap();
        assert_eq!(a.namespace, "/rig");
        assert_eq!(a.node_name, "b");
        let a = parse(["--ros-args", "-r", "__ns:=/"]).unwrap();
        assert_eq!(a.namespace, "/");
    }

    #[test]
    fn the_first_rename_wins_and_rules_for_other_nodes_do_not_apply() {
        // as rclpy Jazzy: `-r __node:=a -r __node:=b` names the node `a`; `other:__node:=a`
        // leaves `hopf_wheelset` alone
        let a = parse(["--ros-args", "-r", "__node:=a", "-r", "__node:=b"]).unwrap();
        assert_eq!(a.node_name, "a");
        let a = parse([
            "--ros-args",
            "-r",
            "other:__node:=a",
            "-r",
            "other:__ns:=/x",
        ])
        .unwrap();
        assert_eq!(
            (a.node_name.as_str(), a.namespace.as_str()),
            ("hopf_wheelset", "/")
        );
        let a = parse([
            "--ros-args",
            "-r",
            "~/hopf_point:=/rig/hopf",
            "--remap",
            "front:branch:=b",
            "-r",
            "__node:=front",
        ])
        .unwrap();
        assert_eq!(a.remaps.len(), 2);
        let r = a.resolver();
        assert_eq!(r.topic("~/hopf_point").unwrap(), "/rig/hopf");
        assert_eq!(r.topic("branch").unwrap(), "/b");
        assert_eq!(r.topic("~/branch").unwrap(), "/front/branch");
    }

    #[test]
    fn ros_args_can_be_closed_and_reopened_and_known_flags_ignored() {
        let a = parse([
            "--ros-args",
            "--log-level",
            "debug",
            "--",
            "--ros-args",
            "-p",
            "k:=1.0",
        ])
        .unwrap();
        assert_eq!(a.ignored, vec!["--log-level debug".to_string()]);
        assert_eq!(a.params.len(), 1);
    }

    #[test]
    fn malformed_command_lines_are_refused_with_the_reason() {
        let e = |v: &[&str]| parse(v.iter().copied()).unwrap_err();
        assert!(matches!(e(&["-p", "a:=1"]), ArgsError::Unexpected(_)));
        assert!(matches!(
            e(&["--ros-args", "-p"]),
            ArgsError::MissingValue("-p")
        ));
        assert!(matches!(
            e(&["--ros-args", "-p", "a=1"]),
            ArgsError::BadParam(_)
        ));
        assert!(matches!(
            e(&["--ros-args", "-r", "chatter"]),
            ArgsError::BadRemap(_)
        ));
        assert!(matches!(
            e(&["--ros-args", "-r", "__node:=9lives"]),
            ArgsError::BadName(_)
        ));
        assert!(matches!(
            e(&["--ros-args", "-r", "__ns:=/a//b"]),
            ArgsError::BadName(_)
        ));
        assert!(matches!(
            e(&["--ros-args", "--frobnicate"]),
            ArgsError::UnknownFlag(_)
        ));
        assert!(e(&["--ros-args", "-r", "x:=9y"])
            .to_string()
            .starts_with("remap rule `-r x:=9y`: TO component `9y` starts with a digit"));
    }

    #[test]
    fn domain_id_comes_from_the_environment_value() {
        assert_eq!(domain_id(None), Ok(0));
        assert_eq!(domain_id(Some("")), Ok(0));
        assert_eq!(domain_id(Some("7")), Ok(7));
        assert_eq!(domain_id(Some(" 42 ")), Ok(42));
        assert!(domain_id(Some("233")).is_err());
        assert!(domain_id(Some("-1")).is_err());
        assert!(domain_id(Some("seven")).is_err());
    }

    #[test]
    fn start_up_config_applies_sources_in_order_and_validates_the_whole_set() {
        let dir = std::env::temp_dir().join(format!("hopf-args-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("p.yaml");
        std::fs::write(
            &file,
            "/**:\n  ros__parameters:\n    h3: 11.0\n    use_sim_time: false\n    other_nodes_param: 1\nwheelset_a:\n  ros__parameters:\n    epsilon_points: 9\nsomeone_else:\n  ros__parameters:\n    epsilon_points: 3\n",
        )
        .unwrap();
        let f = file.to_str().unwrap();
        let a = parse([
            "--ros-args",
            "-p",
            "h3:=10.0",
            "--params-file",
            f,
            "-r",
            "__node:=wheelset_a",
        ])
        .unwrap();
        let (cfg, warnings) = resolve_config(&a).unwrap();
        assert_eq!(cfg.get("h3"), Some(11.0), "the file comes after -p");
        assert_eq!(
            cfg.branch.epsilon_points, 9,
            "addressed by the remapped name"
        );
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("other_nodes_param"));

        let a = parse([
            "--ros-args",
            "--params-file",
            f,
            "-p",
            "epsilon_points:=4",
            "-p",
            "use_sim_time:=false",
        ])
        .unwrap();
        let (cfg, _) = resolve_config(&a).unwrap();
        assert_eq!(cfg.branch.epsilon_points, 4);

        let bad = parse(["--ros-args", "-p", "mass:=-1.0"]).unwrap();
        let e = resolve_config(&bad).unwrap_err();
        assert!(e.contains("mass") && e.contains("positive"), "{e}");
        let typo = parse(["--ros-args", "-p", "mas:=1.0"]).unwrap();
        assert!(resolve_config(&typo).unwrap_err().contains("mas"));
        let wrong_type = parse(["--ros-args", "-p", "epsilon_points:=2.5"]).unwrap();
        assert!(resolve_config(&wrong_type).is_err());
        let missing = parse(["--ros-args", "--params-file", "/nonexistent/p.yaml"]).unwrap();
        assert!(resolve_config(&missing)
            .unwrap_err()
            .contains("cannot read"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn file_warnings_are_summarised_and_name_the_keys_found() {
        let dir = std::env::temp_dir().join(format!("hopf-args-warn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let many = dir.join("many.yaml");
        let mut text = String::from("/**:\n  ros__parameters:\n");
        for i in 0..7 {
            text += &format!("    other_{i}: 1\n");
        }
        std::fs::write(&many, text).unwrap();
        let others = dir.join("others.yaml");
        std::fs::write(
            &others,
            "front:\n  ros__parameters:\n    h3: 1.0\n/rig/rear:\n  ros__parameters:\n    h3: 2.0\n",
        )
        .unwrap();
        let a = parse([
            "--ros-args",
            "--params-file",
            many.to_str().unwrap(),
            "--params-file",
            others.to_str().unwrap(),
        ])
        .unwrap();
        let (cfg, warnings) = resolve_config(&a).unwrap();
        assert_eq!(cfg, Config::default());
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(
            warnings[0].ends_with(
                "this node has no parameters `other_0`, `other_1`, `other_2`, `other_3`, `other_4` and 2 more; ignored"
            ),
            "{}",
            warnings[0]
        );
        assert!(
            warnings[1].ends_with(
                "no section for this node (`/hopf_wheelset` or `/**`), only for `front`, `/rig/rear`; nothing applied"
            ),
            "{}",
            warnings[1]
        );
        // a non-bool use_sim_time in a file says it is a bool
        std::fs::write(&many, "/**:\n  ros__parameters:\n    use_sim_time: 1\n").unwrap();
        let a = parse(["--ros-args", "--params-file", many.to_str().unwrap()]).unwrap();
        let e = resolve_config(&a).unwrap_err();
        assert!(
            e.contains("`use_sim_time` has type bool, got integer value 1"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
