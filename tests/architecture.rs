//! The layering rules of `docs/ARCHITECTURE.md`, checked on the source text:
//! - no dependency circle between sibling modules (at every level: `crate::*`, `ros::*`, …);
//! - the numerical core never names the edges (`cli`, `plot`, `ros`);
//! - no function in `src/` outside tests is longer than 80 lines.
//!
//! A dependency is any path `crate::a::b…`, `super::…` or `self::…` in a module's file; it is
//! counted between the two siblings under the modules' closest common parent.

use std::collections::{BTreeMap, BTreeSet};

/// Violations still being removed by the redesign (issue 16), one per line as the tests report
/// them. The list may only shrink: a listed item that no longer occurs fails the test too, so
/// it is struck off when it is fixed. Empty when the redesign is done.
const NOT_YET_FIXED: &[&str] = &[];

fn check_against_known(kind: &str, found: BTreeSet<String>) {
    let known: BTreeSet<String> = NOT_YET_FIXED
        .iter()
        .filter(|s| s.starts_with(kind))
        .map(|s| s.to_string())
        .collect();
    let new: Vec<_> = found.difference(&known).collect();
    let fixed: Vec<_> = known.difference(&found).collect();
    assert!(new.is_empty(), "new violations: {new:?}");
    assert!(
        fixed.is_empty(),
        "fixed, strike off NOT_YET_FIXED: {fixed:?}"
    );
}
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every module of the crate (`a`, `a::b`) with its source text, tests stripped.
fn modules() -> BTreeMap<String, String> {
    fn walk(dir: &Path, prefix: &[String], out: &mut BTreeMap<String, String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_stem().unwrap().to_str().unwrap().to_string();
            if p.is_dir() {
                let mut pre = prefix.to_vec();
                pre.push(name);
                walk(&p, &pre, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let mut path = prefix.to_vec();
                if !(name == "mod" || (prefix.is_empty() && (name == "lib" || name == "main"))) {
                    path.push(name);
                }
                let text = std::fs::read_to_string(&p).unwrap();
                let code = match text.find("#[cfg(test)]") {
                    Some(i) => &text[..i],
                    None => &text[..],
                };
                // comments (doc links included) are not dependencies
                let code: String = code
                    .lines()
                    .filter(|l| !l.trim_start().starts_with("//"))
                    .collect::<Vec<_>>()
                    .join("\n");
                out.insert(path.join("::"), code);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(&src(), &[], &mut out);
    out
}

fn idents_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut v = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let ok_before = rest[..i]
            .chars()
            .last()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':'));
        rest = &rest[i + prefix.len()..];
        if !ok_before {
            continue;
        }
        let path: Vec<String> = rest
            .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
            .next()
            .unwrap_or("")
            .split("::")
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect();
        v.push(path);
        // `use crate::{a, b::c}`: every member of the group
        if rest.starts_with('{') {
            let end = rest.find('}').unwrap_or(rest.len());
            for item in rest[1..end].split(',') {
                let item: Vec<String> = item
                    .trim()
                    .split("::")
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty() && s != "{")
                    .collect();
                v.push(item);
            }
        }
    }
    v
}

/// Sibling-level dependency edges.
fn edges() -> BTreeSet<(String, String)> {
    let mods = modules();
    let known: BTreeSet<String> = mods.keys().cloned().collect();
    let resolve = |segments: &[String]| -> Option<String> {
        (1..=segments.len())
            .rev()
            .map(|n| segments[..n].join("::"))
            .find(|m| known.contains(m))
    };
    let mut out = BTreeSet::new();
    for (m, code) in &mods {
        let me: Vec<String> = m.split("::").map(str::to_string).collect();
        let mut targets = Vec::new();
        for p in idents_after(code, "crate::") {
            targets.extend(resolve(&p));
        }
        for p in idents_after(code, "super::") {
            let parent = &me[..me.len().saturating_sub(1)];
            let mut full = parent.to_vec();
            full.extend(p);
            targets.extend(resolve(&full));
        }
        for t in targets {
            let them: Vec<String> = t.split("::").map(str::to_string).collect();
            let common = me.iter().zip(&them).take_while(|(a, b)| a == b).count();
            if common == me.len() || common == them.len() || m.is_empty() || t.is_empty() {
                continue; // an ancestor or a descendant: a module and its own parts
            }
            let a = me[..=common].join("::");
            let b = them[..=common].join("::");
            out.insert((a, b));
        }
    }
    out
}

#[test]
fn no_dependency_circle_between_modules() {
    let e = edges();
    let nodes: BTreeSet<&String> = e.iter().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &String| -> BTreeSet<&String> {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<&String> = e
            .iter()
            .filter(|(a, _)| a == from)
            .map(|(_, b)| b)
            .collect();
        while let Some(x) = stack.pop() {
            if seen.insert(x) {
                stack.extend(e.iter().filter(|(a, _)| a == x).map(|(_, b)| b));
            }
        }
        seen
    };
    // each circle reported by the pair of siblings that reach each other (the first two, in order)
    let mut found = BTreeSet::new();
    for a in &nodes {
        for b in reach(a) {
            if *a < b && reach(b).contains(a) {
                found.insert(format!("circle: {a} <-> {b}"));
            }
        }
    }
    check_against_known("circle", found);
}

#[test]
fn the_numerical_core_does_not_use_the_edges() {
    let edge = ["cli", "plot", "ros"];
    for (a, b) in edges() {
        let top_a = a.split("::").next().unwrap();
        let top_b = b.split("::").next().unwrap();
        if !edge.contains(&top_a) {
            assert!(!edge.contains(&top_b), "core module `{a}` uses `{b}`");
        }
    }
}

#[test]
fn no_function_over_80_lines() {
    let mut long = BTreeSet::new();
    for (m, code) in modules() {
        let lines: Vec<&str> = code.lines().collect();
        let mut i = 0;
        while i < lines.len() {
            let t = lines[i].trim_start();
            let is_fn = (t.starts_with("fn ")
                || t.starts_with("pub fn ")
                || t.starts_with("pub(crate) fn ")
                || t.starts_with("pub(super) fn ")
                || t.starts_with("async fn ")
                || t.starts_with("pub async fn "))
                && !t.ends_with(';');
            if is_fn {
                let indent = lines[i].len() - t.len();
                let start = i;
                // the body ends at the first line with the same indentation closing a brace
                let mut j = i + 1;
                while j < lines.len() {
                    let l = lines[j];
                    if l.len() - l.trim_start().len() == indent && l.trim_start().starts_with('}') {
                        break;
                    }
                    j += 1;
                }
                if j - start + 1 > 80 {
                    let name = t.split("fn ").nth(1).unwrap_or("");
                    let name = name.split(['(', '<']).next().unwrap_or("");
                    long.insert(format!("long: {m}::{name}"));
                }
                i = j;
            }
            i += 1;
        }
    }
    check_against_known("long", long);
}
