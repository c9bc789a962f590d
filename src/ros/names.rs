//! Topic, service and action names the rcl way: expansion of `~/x`, relative and absolute
//! names, and the remap rules of `--ros-args -r FROM:=TO` (`--remap`).
//!
//! rcl semantics (`rcl_node_resolve_name`, `rcl/remap.c`, checked against rclpy Jazzy by
//! `tests/ros_graph.rs`):
//! - a name is **expanded** to a fully qualified one first: `/a/b` stays, `a/b` becomes
//!   `NS/a/b`, `~` is `NS/NODE` and `~/a` is `NS/NODE/a` (NS the node's namespace, NODE its name,
//!   both after `__ns`/`__node`); `{node}`, `{ns}` and `{namespace}` are substituted;
//! - a rule's FROM is expanded the same way and **matched against the expanded name**, so
//!   `-r branch:=/x/branch` (relative) and `-r /hopf_wheelset/branch:=/x/branch` (absolute) are the
//!   same rule for a node `/hopf_wheelset`; TO is expanded the same way (`~/x`, relative or
//!   absolute);
//! - the **first** rule that matches wins (in command-line order);
//! - `NODE:FROM:=TO` applies only to a node of that name (the name after `__node`);
//! - `rostopic://FROM:=TO` applies to topics only, `rosservice://FROM:=TO` to services only, a
//!   plain rule to both; an action name is resolved as a topic name (as `rcl_action` does);
//! - the result must be a valid fully qualified name.
//!
//! Every name of the node (its topics, services, actions, the parameter services) is made by
//! [`Resolver`]. Once they are all made, [`Resolver::unused_rules`] names every rule that renamed
//! none of them (the node warns about each: rcl says nothing, so a mistyped or shell-expanded
//! rule went unnoticed).

use std::collections::BTreeSet;
use std::fmt;
use std::sync::{Arc, Mutex};

/// The longest fully qualified topic or service name rmw accepts (`RMW_TOPIC_MAX_NAME_LENGTH`,
/// 255 minus the 8 bytes of a DDS prefix such as `rq/` … `Request`).
pub const MAX_NAME_LENGTH: usize = 247;

/// What a remap rule applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RuleKind {
    /// A plain `FROM:=TO`: topics and services (and actions, which resolve as topics).
    TopicAndService,
    /// `rostopic://FROM:=TO`: topics (and actions) only.
    Topic,
    /// `rosservice://FROM:=TO`: services only.
    Service,
}

/// One name remap rule of `--ros-args -r`, as written (FROM and TO not yet expanded: they are
/// expanded with the node's final name and namespace when a name is resolved).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemapRule {
    /// `NODE:` prefix: the rule applies only to the node of that name.
    pub node: Option<String>,
    /// What the rule applies to.
    pub kind: RuleKind,
    /// The match side (`name`, `ns/name`, `~/name` or `/abs/name`).
    pub from: String,
    /// The replacement (same forms).
    pub to: String,
}

/// One `-r` argument, parsed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Remap {
    /// `[NODE:]__node:=NAME` (or `__name`).
    NodeName {
        /// The `NODE:` prefix, if any (compared with the node's default name).
        node: Option<String>,
        /// The new node name.
        name: String,
    },
    /// `[NODE:]__ns:=NAMESPACE`.
    Namespace {
        /// The `NODE:` prefix, if any (compared with the node's default name).
        node: Option<String>,
        /// The namespace as written.
        namespace: String,
    },
    /// A topic/service name rule.
    Name(RemapRule),
}

/// A remap rule the node refuses, or a name that does not resolve.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NameError {
    /// `-r RULE` is not a rule: the argument and why.
    BadRule {
        /// The argument of `-r`, as given.
        rule: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A name (as given, or after expansion and remapping) is not a valid ROS name.
    BadName {
        /// The name as given to the resolver.
        name: String,
        /// The name that failed the check (after expansion / remapping, if it got that far).
        resolved: String,
        /// What is wrong with it.
        reason: String,
        /// The rule that produced `resolved`, if one did.
        rule: Option<String>,
    },
}

/// The syntax of a remap rule, for error messages.
pub const RULE_SYNTAX: &str = "a rule is `[NODE:]FROM:=TO` with FROM and TO topic or service names (`name`, `ns/name`, `~/name` or `/abs/name`; letters, digits and `_`, no `__`, not starting with a digit), optionally `rostopic://FROM:=TO` or `rosservice://FROM:=TO`, or `__node:=NAME`, `__ns:=/NAMESPACE`";

impl fmt::Display for NameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NameError::BadRule { rule, reason } => {
                write!(f, "remap rule `-r {rule}`: {reason} ({RULE_SYNTAX})")
            }
            NameError::BadName {
                name,
                resolved,
                reason,
                rule,
            } => {
                write!(f, "name `{name}`")?;
                if resolved != name {
                    write!(f, " (resolved to `{resolved}`")?;
                    if let Some(r) = rule {
                        write!(f, " by `-r {r}`")?;
                    }
                    write!(f, ")")?;
                }
                write!(f, " is not a valid ROS name: {reason}")
            }
        }
    }
}

impl std::error::Error for NameError {}

const TOPIC_URL: &str = "rostopic://";
const SERVICE_URL: &str = "rosservice://";

/// Checks one token of a rule (rcl's lexer): letters, digits and `_`, not starting with a digit,
/// no `__`.
fn check_rule_token(tok: &str, side: &str) -> Result<(), String> {
    if tok.is_empty() {
        return Err(format!(
            "{side} has an empty name component (`//`, or a `/` at the end)"
        ));
    }
    if tok == "*" || tok == "**" {
        return Err(format!("wildcard `{tok}` is not supported (nor by rcl)"));
    }
    if let Some(c) = tok
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Err(format!("{side} `{tok}` contains `{c}`"));
    }
    if tok.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(format!("{side} component `{tok}` starts with a digit"));
    }
    if tok.contains("__") {
        return Err(format!("{side} component `{tok}` contains `__`"));
    }
    Ok(())
}

/// Checks the FROM or TO side of a name rule: `['~/' | '/'] token ('/' token)*`.
fn check_rule_name(s: &str, side: &str) -> Result<(), String> {
    if s.is_empty() {
        return Err(format!("{side} is empty"));
    }
    let body = s
        .strip_prefix("~/")
        .or_else(|| s.strip_prefix('/'))
        .unwrap_or(s);
    if body.is_empty() || s == "~" {
        return Err(format!(
            "{side} `{s}` names no topic (`~` is only allowed as `~/NAME`)"
        ));
    }
    body.split('/').try_for_each(|t| check_rule_token(t, side))
}

/// Parses the argument of one `-r` / `--remap`.
pub fn parse_rule(arg: &str) -> Result<Remap, NameError> {
    let bad = |reason: String| NameError::BadRule {
        rule: arg.to_string(),
        reason,
    };
    // `NODE:` prefix: a token followed by `:` that is not `:=` (a URL is not a prefix)
    let (node, rest) = if arg.starts_with(TOPIC_URL) || arg.starts_with(SERVICE_URL) {
        (None, arg)
    } else {
        match arg.find(':') {
            Some(i) if !arg[i + 1..].starts_with('=') => {
                let prefix = &arg[..i];
                check_rule_token(prefix, "node name")
                    .map_err(|e| bad(format!("bad `NODE:` prefix: {e}")))?;
                (Some(prefix.to_string()), &arg[i + 1..])
            }
            _ => (None, arg),
        }
    };
    let Some((from, to)) = rest.split_once(":=") else {
        return Err(bad("no `:=`".into()));
    };
    match from {
        // the node name and namespace are checked by the caller (`args`), with their own
        // messages
        "__node" | "__name" => {
            return Ok(Remap::NodeName {
                node,
                name: to.to_string(),
            });
        }
        "__ns" => {
            return Ok(Remap::Namespace {
                node,
                namespace: to.to_string(),
            })
        }
        _ => {}
    }
    let (kind, from) = if let Some(f) = from.strip_prefix(TOPIC_URL) {
        (RuleKind::Topic, f)
    } else if let Some(f) = from.strip_prefix(SERVICE_URL) {
        (RuleKind::Service, f)
    } else {
        (RuleKind::TopicAndService, from)
    };
    if from.starts_with("__") {
        return Err(bad(format!(
            "`{from}` cannot be remapped (only `__node` and `__ns`)"
        )));
    }
    check_rule_name(from, "FROM").map_err(bad)?;
    check_rule_name(to, "TO").map_err(bad)?;
    Ok(Remap::Name(RemapRule {
        node,
        kind,
        from: from.to_string(),
        to: to.to_string(),
    }))
}

/// Checks a fully qualified name the way `rmw_validate_full_topic_name` does.
fn validate_full(name: &str) -> Result<(), String> {
    if !name.starts_with('/') {
        return Err("must start with `/`".into());
    }
    if name.len() > 1 && name.ends_with('/') {
        return Err("must not end with `/`".into());
    }
    if name == "/" {
        return Err("names no topic".into());
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '/'))
    {
        return Err(format!(
            "contains `{c}` (letters, digits, `_` and `/` only)"
        ));
    }
    for tok in name[1..].split('/') {
        if tok.is_empty() {
            return Err("contains `//`".into());
        }
        if tok.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(format!("component `{tok}` starts with a digit"));
        }
        // ros2-client's names (and so the DDS topics of this node) refuse `__` in a component
        if tok.contains("__") {
            return Err(format!("component `{tok}` contains `__`"));
        }
    }
    if name.len() > MAX_NAME_LENGTH {
        return Err(format!(
            "{} characters, more than the {MAX_NAME_LENGTH} rmw allows",
            name.len()
        ));
    }
    Ok(())
}

/// Makes every name of one node: expansion, remapping, validation. It remembers every name it
/// resolved (clones share the record), so that [`Resolver::unused_rules`] can tell which rules
/// renamed nothing.
#[derive(Debug, Clone)]
pub struct Resolver {
    node_name: String,
    namespace: String,
    rules: Vec<RemapRule>,
    /// Every name resolved so far, expanded (before remapping), and whether as a service.
    seen: Arc<Mutex<BTreeSet<(String, bool)>>>,
}

/// The names the node has but does not make through a [`Resolver`] (ros2-client creates them),
/// so no rule renames them (rcl would remap the first three).
pub const FIXED_NAMES: [&str; 4] = [
    "/rosout",
    "/parameter_events",
    "/clock",
    "/ros_discovery_info",
];

/// Why a name rule of the command line renamed none of the node's names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unused {
    /// The rule's `NODE:` prefix names another node.
    OtherNode {
        /// The node the rule is for.
        node: String,
        /// This node's name.
        this: String,
    },
    /// No name of the node (of the rule's kind) expands to the rule's FROM.
    NoMatch {
        /// FROM expanded with the node's name and namespace.
        from: String,
        /// What the rule applies to.
        kind: RuleKind,
        /// The rule with `~/` in place of a leading home directory, when FROM starts with it:
        /// the shell expanded an unquoted `~`.
        unexpanded: Option<String>,
    },
    /// FROM is one of the names ros2-client makes itself, which cannot be remapped
    /// ([`FIXED_NAMES`]).
    Fixed {
        /// The name.
        name: String,
    },
    /// A name matched FROM, but an earlier rule renamed it (the first match wins).
    Shadowed {
        /// The name FROM matched.
        name: String,
        /// The earlier rule, as written.
        by: String,
    },
}

/// A name rule that renamed nothing, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnusedRule {
    /// The rule as written on the command line (after the shell).
    pub rule: String,
    /// Why it renamed nothing.
    pub why: Unused,
}

impl fmt::Display for UnusedRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "remap rule `-r {}` matched no name of this node: ",
            self.rule
        )?;
        match &self.why {
            Unused::OtherNode { node, this } => {
                write!(f, "it is for node `{node}`, and this node is `{this}`")
            }
            Unused::NoMatch {
                from,
                kind,
                unexpanded,
            } => {
                let what = match kind {
                    RuleKind::TopicAndService => "topic, service or action",
                    RuleKind::Topic => "topic or action",
                    RuleKind::Service => "service",
                };
                write!(f, "no {what} of this node is `{from}`")?;
                if let Some(u) = unexpanded {
                    write!(
                        f,
                        " (the shell expanded an unquoted `~` to the home directory: quote the rule, -r '{u}')"
                    )?;
                }
                Ok(())
            }
            Unused::Fixed { name } => {
                write!(f, "`{name}` is made by ros2-client and cannot be remapped")
            }
            Unused::Shadowed { name, by } => write!(
                f,
                "`{name}` was renamed by the earlier rule `-r {by}` (the first matching rule wins)"
            ),
        }
    }
}

impl Resolver {
    /// A resolver for the node `namespace`/`node_name` (namespace absolute, `/` for the root;
    /// both after `__ns`/`__node`) with the name rules of its command line, in order.
    pub fn new(node_name: &str, namespace: &str, rules: Vec<RemapRule>) -> Self {
        Self {
            node_name: node_name.to_string(),
            namespace: namespace.to_string(),
            rules,
            seen: Arc::new(Mutex::new(BTreeSet::new())),
        }
    }

    /// The name rules that renamed none of the names resolved so far (call it once every
    /// endpoint of the node is made), in command-line order, each with why; `home` is the
    /// home directory, to recognise a `~/` the shell expanded.
    pub fn unused_rules(&self, home: Option<&str>) -> Vec<UnusedRule> {
        let seen = self.seen.lock().unwrap_or_else(|p| p.into_inner()).clone();
        let applied: BTreeSet<usize> = seen
            .iter()
            .filter_map(|(name, service)| self.first_match_index(name, *service))
            .collect();
        self.rules
            .iter()
            .enumerate()
            .filter(|(i, _)| !applied.contains(i))
            .map(|(_, r)| {
                let why = match &r.node {
                    Some(n) if *n != self.node_name => Unused::OtherNode {
                        node: n.clone(),
                        this: self.node_name.clone(),
                    },
                    _ => {
                        let from = self.expand(&r.from).unwrap_or_else(|_| r.from.clone());
                        let shadowed = seen.iter().find_map(|(name, service)| {
                            (*name == from && kind_applies(r.kind, *service))
                                .then(|| self.first_match(name, *service))
                                .flatten()
                                .map(|by| (name.clone(), rule_text(by)))
                        });
                        match shadowed {
                            Some((name, by)) => Unused::Shadowed { name, by },
                            None if FIXED_NAMES.contains(&from.as_str()) => {
                                Unused::Fixed { name: from }
                            }
                            None => Unused::NoMatch {
                                from,
                                kind: r.kind,
                                unexpanded: shell_expanded(r, home),
                            },
                        }
                    }
                };
                UnusedRule {
                    rule: rule_text(r),
                    why,
                }
            })
            .collect()
    }

    /// The node's name.
    pub fn node_name(&self) -> &str {
        &self.node_name
    }

    /// The node's namespace (`/` or `/a/b`).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The node's private namespace `~`: `/ns/node`.
    pub fn private_namespace(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.node_name)
        } else {
            format!("{}/{}", self.namespace, self.node_name)
        }
    }

    /// `name` expanded to a fully qualified name (no remapping): `~`, `~/x`, relative and
    /// absolute names, `{node}`/`{ns}`/`{namespace}`.
    pub fn expand(&self, name: &str) -> Result<String, String> {
        let ns = self.namespace.trim_end_matches('/');
        let private = self.private_namespace();
        let mut s = name
            .replace("{node}", &self.node_name)
            .replace("{namespace}", if ns.is_empty() { "/" } else { ns })
            .replace("{ns}", if ns.is_empty() { "/" } else { ns });
        if s.contains(['{', '}']) {
            return Err("unknown `{…}` substitution (only {node}, {ns}, {namespace})".into());
        }
        if s == "~" {
            s = private;
        } else if let Some(rest) = s.strip_prefix("~/") {
            s = format!("{private}/{rest}");
        } else if s.starts_with('~') {
            return Err("`~` must be followed by `/`".into());
        } else if !s.starts_with('/') {
            s = format!("{ns}/{s}");
        }
        // `{ns}` substituted at the start of a name gives `//x` in the root namespace
        if s.starts_with("//") {
            s.remove(0);
        }
        Ok(s)
    }

    /// The fully qualified name of the topic `name` (or of the action `name`), remapped.
    pub fn topic(&self, name: &str) -> Result<String, NameError> {
        self.resolve(name, false)
    }

    /// The fully qualified name of the service `name`, remapped.
    pub fn service(&self, name: &str) -> Result<String, NameError> {
        self.resolve(name, true)
    }

    /// The fully qualified name of the action `name`, remapped (rcl_action resolves an action
    /// name as a topic name; its `_action/*` topics and services derive from the result).
    pub fn action(&self, name: &str) -> Result<String, NameError> {
        self.resolve(name, false)
    }

    /// [`Self::topic`] as a ros2-client [`ros2_client::Name`].
    pub fn topic_name(&self, name: &str) -> Result<ros2_client::Name, NameError> {
        self.topic(name).and_then(|n| to_name(name, n))
    }

    /// [`Self::service`] as a ros2-client [`ros2_client::Name`].
    pub fn service_name(&self, name: &str) -> Result<ros2_client::Name, NameError> {
        self.service(name).and_then(|n| to_name(name, n))
    }

    /// [`Self::action`] as a ros2-client [`ros2_client::Name`].
    pub fn action_name(&self, name: &str) -> Result<ros2_client::Name, NameError> {
        self.action(name).and_then(|n| to_name(name, n))
    }

    /// The first rule for this node and this kind whose expanded FROM is `expanded`.
    fn first_match(&self, expanded: &str, service: bool) -> Option<&RemapRule> {
        self.first_match_index(expanded, service)
            .map(|i| &self.rules[i])
    }

    /// The index of [`Self::first_match`]'s rule.
    fn first_match_index(&self, expanded: &str, service: bool) -> Option<usize> {
        self.rules.iter().position(|r| {
            let node_ok = r.node.as_deref().is_none_or(|n| n == self.node_name);
            // a FROM that does not expand (cannot happen for parsed rules) matches nothing
            kind_applies(r.kind, service)
                && node_ok
                && self.expand(&r.from).is_ok_and(|f| f == expanded)
        })
    }

    fn resolve(&self, name: &str, service: bool) -> Result<String, NameError> {
        let bad = |resolved: &str, reason: String, rule: Option<&RemapRule>| NameError::BadName {
            name: name.to_string(),
            resolved: resolved.to_string(),
            reason,
            rule: rule.map(rule_text),
        };
        let expanded = self.expand(name).map_err(|e| bad(name, e, None))?;
        validate_full(&expanded).map_err(|e| bad(&expanded, e, None))?;
        self.seen
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert((expanded.clone(), service));
        let Some(rule) = self.first_match(&expanded, service) else {
            return Ok(expanded);
        };
        let out = self
            .expand(&rule.to)
            .map_err(|e| bad(&rule.to, e, Some(rule)))?;
        validate_full(&out).map_err(|e| bad(&out, e, Some(rule)))?;
        Ok(out)
    }
}

/// Does a rule of `kind` apply to a service name (`service`) or a topic or action name?
fn kind_applies(kind: RuleKind, service: bool) -> bool {
    match kind {
        RuleKind::TopicAndService => true,
        RuleKind::Topic => !service,
        RuleKind::Service => service,
    }
}

/// The rule with `~/` for its FROM's leading `home/` (an unquoted `-r ~/x:=y` reaches the node as
/// `-r /home/user/x:=y`), if FROM starts so.
fn shell_expanded(r: &RemapRule, home: Option<&str>) -> Option<String> {
    let home = home?.trim_end_matches('/');
    if home.is_empty() {
        return None;
    }
    let rest = r.from.strip_prefix(home)?.strip_prefix('/')?;
    let mut unexpanded = r.clone();
    unexpanded.from = format!("~/{rest}");
    Some(rule_text(&unexpanded))
}

/// The rule as written on the command line.
fn rule_text(r: &RemapRule) -> String {
    let url = match r.kind {
        RuleKind::TopicAndService => "",
        RuleKind::Topic => TOPIC_URL,
        RuleKind::Service => SERVICE_URL,
    };
    match &r.node {
        Some(n) => format!("{n}:{url}{}:={}", r.from, r.to),
        None => format!("{url}{}:={}", r.from, r.to),
    }
}

fn to_name(given: &str, full: String) -> Result<ros2_client::Name, NameError> {
    ros2_client::Name::parse(&full).map_err(|e| NameError::BadName {
        name: given.to_string(),
        resolved: full.clone(),
        reason: format!("{e}"),
        rule: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rules(args: &[&str]) -> Vec<RemapRule> {
        args.iter()
            .map(|a| match parse_rule(a).unwrap() {
                Remap::Name(r) => r,
                other => panic!("{other:?}"),
            })
            .collect()
    }

    fn r(node: &str, ns: &str, args: &[&str]) -> Resolver {
        Resolver::new(node, ns, rules(args))
    }

    #[test]
    fn names_expand_as_rcl_expands_them() {
        let n = r("front", "/rig", &[]);
        assert_eq!(n.topic("~/hopf_point").unwrap(), "/rig/front/hopf_point");
        assert_eq!(n.topic("~").unwrap(), "/rig/front");
        assert_eq!(n.topic("branch").unwrap(), "/rig/branch");
        assert_eq!(n.topic("a/b").unwrap(), "/rig/a/b");
        assert_eq!(n.topic("/abs").unwrap(), "/abs");
        assert_eq!(n.topic("{node}/x").unwrap(), "/rig/front/x");
        assert_eq!(n.topic("{ns}/x").unwrap(), "/rig/x");
        let root = r("hopf_wheelset", "/", &[]);
        assert_eq!(
            root.topic("~/get_orbit").unwrap(),
            "/hopf_wheelset/get_orbit"
        );
        assert_eq!(root.topic("branch").unwrap(), "/branch");
        assert_eq!(root.topic("{ns}/x").unwrap(), "/x");
        for bad in ["", "~x", "a//b", "a/", "9a", "a b", "{nope}/x", "a__b"] {
            assert!(root.topic(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn rules_match_the_expanded_name_and_the_first_match_wins() {
        // the same cases as tests/ros_graph.rs checks against rclpy
        let n = r("hopf_wheelset", "/", &["~/hopf_point:=/rig/hopf"]);
        assert_eq!(n.topic("~/hopf_point").unwrap(), "/rig/hopf");
        assert_eq!(n.topic("~/branch").unwrap(), "/hopf_wheelset/branch");
        let n = r("hopf_wheelset", "/rig", &["branch:=/x/branch"]);
        assert_eq!(n.topic("branch").unwrap(), "/x/branch");
        assert_eq!(n.topic("/rig/branch").unwrap(), "/x/branch");
        assert_eq!(n.topic("~/branch").unwrap(), "/rig/hopf_wheelset/branch");
        let n = r(
            "hopf_wheelset",
            "/",
            &["/hopf_wheelset/branch:=b", "~/branch:=c"],
        );
        assert_eq!(
            n.topic("~/branch").unwrap(),
            "/b",
            "first rule, TO relative"
        );
        let n = r("hopf_wheelset", "/ns", &["~/get_orbit:=~/orbit"]);
        assert_eq!(n.service("~/get_orbit").unwrap(), "/ns/hopf_wheelset/orbit");
        assert_eq!(n.topic("~/get_orbit").unwrap(), "/ns/hopf_wheelset/orbit");
    }

    #[test]
    fn node_prefixes_and_kinds_select_rules() {
        let n = r("q", "/", &["hopf_wheelset:branch:=z", "q:other:=y"]);
        assert_eq!(
            n.topic("branch").unwrap(),
            "/branch",
            "rule for another node"
        );
        assert_eq!(n.topic("other").unwrap(), "/y");
        let n = r(
            "hopf_wheelset",
            "/",
            &["rostopic://~/get_orbit:=/t", "rosservice://~/x:=/s"],
        );
        assert_eq!(
            n.service("~/get_orbit").unwrap(),
            "/hopf_wheelset/get_orbit"
        );
        assert_eq!(n.topic("~/get_orbit").unwrap(), "/t");
        assert_eq!(n.service("~/x").unwrap(), "/s");
        assert_eq!(n.topic("~/x").unwrap(), "/hopf_wheelset/x");
        assert_eq!(
            n.action("~/get_orbit").unwrap(),
            "/t",
            "actions resolve as topics"
        );
    }

    #[test]
    fn bad_rules_are_refused_with_the_rule_and_the_reason() {
        for (rule, why) in [
            ("foo", "no `:=`"),
            ("*:=x", "wildcard"),
            ("branch:=~", "`~` is only allowed"),
            ("~:=x", "`~` is only allowed"),
            ("branch:=9x", "starts with a digit"),
            ("branch:=a//b", "empty name component"),
            ("branch:=", "TO is empty"),
            (":=x", "FROM is empty"),
            ("branch:=/a/", "empty name component"),
            ("a__b:=c", "contains `__`"),
            ("branch:={node}/x", "contains `{`"),
            ("branch:=a b", "contains ` `"),
            ("__params:=x", "cannot be remapped"),
            ("9n:a:=b", "bad `NODE:` prefix"),
        ] {
            let e = parse_rule(rule).unwrap_err();
            let text = e.to_string();
            assert!(text.contains(&format!("`-r {rule}`")), "{text}");
            assert!(text.contains(why), "{rule}: {text}");
        }
    }

    #[test]
    fn node_and_namespace_rules_are_recognised() {
        assert_eq!(
            parse_rule("__node:=a").unwrap(),
            Remap::NodeName {
                node: None,
                name: "a".into()
            }
        );
        assert_eq!(
            parse_rule("x:__name:=a").unwrap(),
            Remap::NodeName {
                node: Some("x".into()),
                name: "a".into()
            }
        );
        assert_eq!(
            parse_rule("__ns:=/rig").unwrap(),
            Remap::Namespace {
                node: None,
                namespace: "/rig".into()
            }
        );
    }

    #[test]
    fn rules_that_renamed_nothing_are_named_with_why() {
        let n = r(
            "hopf_wheelset",
            "/",
            &[
                "/root/forward_speed:=/vehicle/speed",
                "~/branch:=/x",
                "/hopf_wheelset/branch:=/y",
                "rosservice://~/hopf_point:=/z",
                "other:~/branch:=/w",
                "~/hopf_point:=/v",
                "forward_speed:=/u",
                "/rosout:=/log",
            ],
        );
        for name in ["~/branch", "~/hopf_point", "~/forward_speed"] {
            n.topic(name).unwrap();
        }
        // a clone shares the record of resolved names
        n.clone().service("~/get_orbit").unwrap();
        let unused: Vec<String> = n
            .unused_rules(Some("/root"))
            .iter()
            .map(|u| u.to_string())
            .collect();
        assert_eq!(
            unused,
            [
                "remap rule `-r /root/forward_speed:=/vehicle/speed` matched no name of this node: no topic, service or action of this node is `/root/forward_speed` (the shell expanded an unquoted `~` to the home directory: quote the rule, -r '~/forward_speed:=/vehicle/speed')",
                "remap rule `-r /hopf_wheelset/branch:=/y` matched no name of this node: `/hopf_wheelset/branch` was renamed by the earlier rule `-r ~/branch:=/x` (the first matching rule wins)",
                "remap rule `-r rosservice://~/hopf_point:=/z` matched no name of this node: no service of this node is `/hopf_wheelset/hopf_point`",
                "remap rule `-r other:~/branch:=/w` matched no name of this node: it is for node `other`, and this node is `hopf_wheelset`",
                "remap rule `-r forward_speed:=/u` matched no name of this node: no topic, service or action of this node is `/forward_speed`",
                "remap rule `-r /rosout:=/log` matched no name of this node: `/rosout` is made by ros2-client and cannot be remapped",
            ]
        );
        // without a home directory, or another one, no hint
        let u = n.unused_rules(None);
        assert!(matches!(
            &u[0].why,
            Unused::NoMatch {
                unexpanded: None,
                ..
            }
        ));
        let u = n.unused_rules(Some("/home/someone/"));
        assert!(matches!(
            &u[0].why,
            Unused::NoMatch {
                unexpanded: None,
                ..
            }
        ));
        // every rule used: none reported
        let n = r("hopf_wheelset", "/", &["~/branch:=/x"]);
        n.topic("~/branch").unwrap();
        assert!(n.unused_rules(Some("/root")).is_empty());
    }

    #[test]
    fn a_remap_to_an_invalid_name_says_which_rule() {
        let n = Resolver::new(
            "hopf_wheelset",
            "/",
            vec![RemapRule {
                node: None,
                kind: RuleKind::TopicAndService,
                from: "branch".into(),
                to: "a".repeat(300),
            }],
        );
        let e = n.topic("branch").unwrap_err().to_string();
        assert!(e.contains("by `-r branch:=aaa"), "{e}");
        assert!(e.contains("more than the 247"), "{e}");
        assert_eq!(
            n.topic_name("~/hopf_point").unwrap().to_string(),
            "/hopf_wheelset/hopf_point"
        );
    }
}
