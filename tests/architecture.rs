//! The layering rules of `docs/ARCHITECTURE.md`, checked on the source text:
//! - every file and folder under `src/` is named in its layer table;
//! - every top-level module uses only what its row's "may use" allows;
//! - no dependency circle between sibling modules (at every level: `crate::*`, `ros::*`, …);
//! - the numerical core never names the edges (`cli`, `plot`, `ros`);
//! - only `src/plot/` uses plotters (and its font, `dejavu`); only `src/cli/` uses parquet and
//!   indicatif;
//! - nothing prints outside `src/cli/`, `src/ros/` and `src/main.rs`;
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

/// Every `.rs` file under `src/` (its path from `src/`, `/`-separated) with its source text,
/// tests and comments stripped (doc links included: they are not dependencies).
fn files() -> BTreeMap<String, String> {
    fn walk(dir: &Path, prefix: &str, out: &mut BTreeMap<String, String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_str().unwrap();
            if p.is_dir() {
                walk(&p, &format!("{prefix}{name}/"), out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                let code = match text.find("#[cfg(test)]") {
                    Some(i) => &text[..i],
                    None => &text[..],
                };
                let code: String = code
                    .lines()
                    .filter(|l| !l.trim_start().starts_with("//"))
                    .collect::<Vec<_>>()
                    .join("\n");
                out.insert(format!("{prefix}{name}"), code);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(&src(), "", &mut out);
    out
}

/// The module of a file under `src/`: `a/b.rs` and `a/b/mod.rs` are `a::b`; `lib.rs` and
/// `main.rs` the crate (`""`).
fn module_of(file: &str) -> String {
    let stem = file.strip_suffix(".rs").unwrap();
    let mut parts: Vec<&str> = stem.split('/').collect();
    if parts.last() == Some(&"mod") || matches!(stem, "lib" | "main") {
        parts.pop();
    }
    parts.join("::")
}

/// Every module of the crate (`a`, `a::b`) with its source text, tests stripped (the crate's
/// `lib.rs` and `main.rs` together).
fn modules() -> BTreeMap<String, String> {
    let mut out: BTreeMap<String, String> = BTreeMap::new();
    for (file, code) in files() {
        let text = out.entry(module_of(&file)).or_default();
        text.push_str(&code);
        text.push('\n');
    }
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

/// The rows of the layer table of `docs/ARCHITECTURE.md`: `(layer, folder / file, may use)`.
fn layer_rows() -> Vec<(String, String, String)> {
    let doc = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/ARCHITECTURE.md"),
    )
    .unwrap();
    let start = doc.find("## Layers").expect("the layer table's section");
    let section = &doc[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |i| i + 3)];
    section
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| layer") && !l.starts_with("| ---"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            assert_eq!(cells.len(), 4, "a layer row has four cells: {l}");
            (cells[0].into(), cells[1].into(), cells[3].into())
        })
        .collect()
}

/// The whole row (all four cells) of each table line, for the file check.
fn layer_lines() -> Vec<String> {
    let doc = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/ARCHITECTURE.md"),
    )
    .unwrap();
    let start = doc.find("## Layers").unwrap();
    doc[start..]
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with("| "))
        .map(str::to_string)
        .collect()
}

#[test]
fn every_file_and_folder_under_src_is_in_the_layer_table() {
    let lines = layer_lines();
    let table = lines.join("\n");
    let mut missing = Vec::new();
    for file in files().keys() {
        let named = match file.split_once('/') {
            // a top-level file: by its path
            None => table.contains(&format!("`src/{file}`")),
            Some((top, rest)) => {
                let folder = format!("`src/{top}/`");
                // a folder's root file is named by the folder
                let rel = match rest.strip_suffix("mod.rs") {
                    Some("") => String::new(),
                    Some(sub) => sub.to_string(),
                    None => rest.to_string(),
                };
                table.contains(&format!("`src/{file}`"))
                    || lines.iter().any(|l| {
                        l.contains(&folder) && (rel.is_empty() || l.contains(&format!("`{rel}`")))
                    })
            }
        };
        if !named {
            missing.push(file.clone());
        }
    }
    assert!(
        missing.is_empty(),
        "not named in docs/ARCHITECTURE.md's layer table: {missing:?}"
    );
}

/// The top-level modules a row's folder/file cell names (`src/a.rs`, `src/a/`, `src/a/b.rs`).
fn modules_of_cell(cell: &str) -> BTreeSet<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .filter_map(|t| t.strip_prefix("src/"))
        .map(|t| {
            let top = t.split('/').next().unwrap();
            top.strip_suffix(".rs").unwrap_or(top).to_string()
        })
        .filter(|m| m != "lib" && m != "main")
        .collect()
}

#[test]
fn every_module_uses_only_what_its_layer_may_use() {
    let rows = layer_rows();
    let edges_rows = |r: &(String, String, String)| r.0.starts_with("edges");
    let core: BTreeSet<String> = rows
        .iter()
        .filter(|r| !edges_rows(r))
        .flat_map(|r| modules_of_cell(&r.1))
        .collect();
    let mut allowed: BTreeMap<String, Option<BTreeSet<String>>> = BTreeMap::new();
    let mut above = BTreeSet::new();
    for r in &rows {
        let mine = modules_of_cell(&r.1);
        let rule = r.2.as_str();
        let may: Option<BTreeSet<String>> = if rule.starts_with("everything") {
            None
        } else if rule.starts_with("the core") {
            Some(core.clone())
        } else if rule.starts_with("all of the above") {
            Some(above.clone())
        } else if rule.starts_with("nothing") {
            Some(BTreeSet::new())
        } else {
            // the named modules, before any parenthesis
            let names = rule.split('(').next().unwrap();
            Some(
                names
                    .split('`')
                    .skip(1)
                    .step_by(2)
                    .map(|m| m.split("::").next().unwrap().to_string())
                    .collect(),
            )
        };
        // the files of one row may use each other (the circle check still applies)
        let may = may.map(|m| m.union(&mine).cloned().collect::<BTreeSet<_>>());
        for m in &mine {
            allowed.insert(m.clone(), may.clone());
        }
        above.extend(mine);
    }
    let mut found = BTreeSet::new();
    for (a, b) in edges() {
        if a.contains("::") || b.contains("::") {
            continue; // inside a module: the circle check covers it
        }
        let rule = allowed
            .get(&a)
            .unwrap_or_else(|| panic!("module `{a}` has no row in the layer table"));
        if rule.as_ref().is_some_and(|may| !may.contains(&b)) {
            found.insert(format!("layer: {a} uses {b}"));
        }
    }
    check_against_known("layer", found);
}

/// The modules whose code names `what` (a path prefix such as `plotters::`).
fn files_naming(what: &str) -> BTreeSet<String> {
    files()
        .into_iter()
        .filter(|(_, code)| !idents_after(code, what).is_empty())
        .map(|(f, _)| f)
        .collect()
}

#[test]
fn only_plot_uses_plotters() {
    let users: BTreeSet<String> = ["plotters::", "dejavu::"]
        .iter()
        .flat_map(|w| files_naming(w))
        .filter(|f| !f.starts_with("plot/"))
        .collect();
    assert!(users.is_empty(), "plotters outside src/plot/: {users:?}");
}

#[test]
fn only_the_cli_writes_parquet_and_draws_progress_bars() {
    let users: BTreeSet<String> = ["parquet::", "indicatif::"]
        .iter()
        .flat_map(|w| files_naming(w))
        .filter(|f| !f.starts_with("cli/"))
        .collect();
    assert!(
        users.is_empty(),
        "parquet or indicatif outside src/cli/: {users:?}"
    );
    // and the study's numerics are not in the CLI: it uses `crate::study`
    assert!(files_naming("crate::study::").contains("cli/study.rs"));
}

#[test]
fn nothing_prints_outside_the_edges() {
    let printing: BTreeSet<String> = files()
        .into_iter()
        .filter(|(f, _)| !(f.starts_with("cli/") || f.starts_with("ros/") || f == "main.rs"))
        .filter(|(_, code)| {
            ["print!(", "println!(", "eprint!(", "eprintln!(", "dbg!("]
                .iter()
                .any(|m| !idents_after(code, m).is_empty())
        })
        .map(|(f, _)| f)
        .collect();
    assert!(
        printing.is_empty(),
        "prints outside src/cli/, src/ros/ and src/main.rs (the core returns data): {printing:?}"
    );
}
