//! `hopf-wheelset study run` and `study merge` (issue 23): a study's points on worker
//! threads, each finished point journaled durably, the table as Parquet, the summary. The
//! numbers come from [`crate::study`]; this file is I/O.
//!
//! A study folder holds `manifest.json` (the spec, its hash and the shard), `points.jsonl` (the
//! journal: one finished point per line, in completion order, written and synced to disk as
//! each point finishes, every number in full precision), and, once every point of the folder is
//! done, `results.parquet` (the rows in point order, [`super::study_table`]) and
//! `summary.json`. A run on a folder of the same study and shard computes only the points
//! missing from its journal (a line cut by a kill is dropped), so a killed study restarted with
//! the same command ends with exactly the rows of an uninterrupted run; a folder of another
//! study or shard is refused untouched. `--shard I/N` computes the points whose index `i` has
//! `i mod N = I` (interleaved, so every shard gets a like share of each region of the design).

use super::study_table::parquet_bytes;
use crate::study::evaluate::{self, Row};
use crate::study::file::{self, StudyFile};
use crate::study::sample::{Axis, Spacing};
use crate::study::summary::{self, Summary};
use crate::study::{Design, Points, Spec};
use clap::Args;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// `study run`'s arguments.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Study file (YAML: `study:` with `grid:` or `sample:`, `operating_speeds:`).
    pub(super) file: Option<PathBuf>,
    /// ROS 2 parameter file: the parameter set every point starts from.
    #[arg(long, value_name = "FILE")]
    pub(super) params: Option<PathBuf>,
    /// Override one parameter of the set, `name=value` (repeatable; after --params).
    #[arg(short = 'p', value_name = "NAME=VALUE")]
    pub(super) set: Vec<String>,
    /// A grid axis, `NAME=FROM:TO:N` or `NAME=FROM:TO:N:log` (repeatable, 1 to 3; after the
    /// study file's axes).
    #[arg(long, value_name = "NAME=FROM:TO:N[:log]", allow_hyphen_values = true)]
    pub(super) grid: Vec<String>,
    /// An operating speed (m/s) at which each point's regime is read (repeatable; replaces the
    /// study file's list).
    #[arg(long = "operating-speed", value_name = "V")]
    pub(super) speeds: Vec<f64>,
    /// The study's folder (created; an existing one of the same study resumes).
    #[arg(long, value_name = "DIR")]
    pub(super) out: PathBuf,
    /// Compute only shard I of N: the points with index mod N = I (0 <= I < N).
    #[arg(long, value_name = "I/N")]
    pub(super) shard: Option<String>,
    /// Worker threads (default: every available core).
    #[arg(long, value_name = "N")]
    pub(super) jobs: Option<usize>,
}

/// The journal's, manifest's, table's and summary's file names in a study folder.
const MANIFEST: &str = "manifest.json";
const JOURNAL: &str = "points.jsonl";
const TABLE: &str = "results.parquet";
const SUMMARY: &str = "summary.json";
const FORMAT: &str = "hopf-wheelset study 1";

/// What a study folder is.
#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    format: String,
    /// [`hash`] of the spec.
    spec_hash: String,
    /// `[I, N]` for a shard, `None` for the whole study.
    shard: Option<[usize; 2]>,
    /// Points of the whole study.
    points: usize,
    /// The varied parameters.
    parameters: Vec<String>,
    spec: Spec,
}

/// The axis of `--grid NAME=FROM:TO:N[:log]`.
fn parse_grid(s: &str) -> Result<Axis, String> {
    let input = format!("--grid {s}");
    let (name, rest) = s
        .split_once('=')
        .ok_or_else(|| format!("{input}: expected NAME=FROM:TO:N[:log]"))?;
    let parts: Vec<&str> = rest.split(':').collect();
    let spacing = match parts.get(3) {
        None => Spacing::Linear,
        Some(&"log") => Spacing::Log,
        Some(&"linear") => Spacing::Linear,
        Some(o) => return Err(format!("{input}: spacing `{o}` must be log or linear")),
    };
    if !(3..=4).contains(&parts.len()) {
        return Err(format!("{input}: expected NAME=FROM:TO:N[:log]"));
    }
    let num = |t: &str, what: &str| {
        t.trim()
            .parse::<f64>()
            .map_err(|_| format!("{input}: {what} `{t}` is not a number"))
    };
    let n = parts[2]
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("{input}: N `{}` must be a whole number >= 1", parts[2]))?;
    Ok(Axis {
        name: name.trim().to_string(),
        from: num(parts[0], "FROM")?,
        to: num(parts[1], "TO")?,
        n,
        spacing,
    })
}

/// `--shard I/N` as `[I, N]`.
fn parse_shard(s: &str) -> Result<[usize; 2], String> {
    let bad = |rule: &str| format!("--shard {s}: {rule}");
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| bad("expected I/N, e.g. 0/4"))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| bad("I must be a whole number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| bad("N must be a whole number"))?;
    if n == 0 {
        return Err(bad("N must be at least 1"));
    }
    if i >= n {
        return Err(bad(&format!(
            "I must be below N (the shards of N = {n} are 0/{n} to {}/{n})",
            n - 1
        )));
    }
    Ok([i, n])
}

/// The spec of `a`: the parameter set, the study file's design with `--grid` axes after its
/// own, and the operating speeds.
pub(super) fn spec_of(a: &RunArgs) -> Result<Spec, String> {
    let base = super::load_config(a.params.as_deref(), &a.set)?;
    let mut f = match &a.file {
        None => StudyFile::default(),
        Some(p) => {
            let text = crate::params_file::read_text(p)
                .map_err(|e| format!("study file {}: {e}", p.display()))?;
            file::parse(&text).map_err(|e| format!("{}: {e}", p.display()))?
        }
    };
    for g in &a.grid {
        f.grid.push(parse_grid(g)?);
    }
    if !a.speeds.is_empty() {
        f.operating_speeds = a.speeds.clone();
    }
    let design = match f.sample {
        Some(_) if !f.grid.is_empty() => {
            return Err("--grid: the study file has a `sample:`; give a grid or a sample, not both".into())
        }
        Some(s) => Design::Sample {
            sampler: s.sampler,
            seed: s.seed,
            count: s.count,
            distributions: s.distributions,
        },
        None if f.grid.is_empty() => {
            return Err("study run: nothing varies: give --grid NAME=FROM:TO:N[:log] or a study file with `grid:` or `sample:`".into())
        }
        None => Design::Grid(f.grid),
    };
    Spec::new(base, design, f.operating_speeds).map_err(|e| e.to_string())
}

/// A stable hash of the spec: FNV-1a (64 bits) of its JSON (every number in full precision).
/// It tells studies apart; it is no protection against a deliberate collision.
fn hash(spec: &Spec) -> Result<String, String> {
    let text = serde_json::to_string(spec).map_err(|e| e.to_string())?;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    Ok(format!("fnv1a64:{h:016x}"))
}

/// Writes `bytes` to `path` through a temporary file and a rename (never half a file).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    let io = |e: std::io::Error| format!("{}: {e}", path.display());
    let mut f = File::create(&tmp).map_err(io)?;
    f.write_all(bytes).map_err(io)?;
    f.sync_all().map_err(io)?;
    fs::rename(&tmp, path).map_err(io)
}

fn read_manifest(dir: &Path) -> Result<Option<Manifest>, String> {
    let p = dir.join(MANIFEST);
    if !p.exists() {
        return Ok(None);
    }
    let text = fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let m: Manifest = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a study manifest: {e}", p.display()))?;
    if m.format != FORMAT {
        return Err(format!(
            "{}: format `{}`, expected `{FORMAT}`",
            p.display(),
            m.format
        ));
    }
    Ok(Some(m))
}

/// Opens (or creates) the study folder `dir` for `spec`: refuses a folder of another study or
/// shard, or a non-empty folder that is not a study's, without writing to it.
fn open_dir(dir: &Path, spec: &Spec, h: &str, shard: Option<[usize; 2]>) -> Result<(), String> {
    let shown = dir.display();
    match read_manifest(dir)? {
        Some(m) => {
            if m.spec_hash != h {
                return Err(format!(
                    "--out {shown}: the folder holds another study (spec hash {}, this one {h}); nothing was changed: give a new folder, or the same study file, --params, -p, --grid and --operating-speed as it was started with",
                    m.spec_hash
                ));
            }
            if m.shard != shard {
                return Err(format!(
                    "--out {shown}: the folder holds {} of this study, not {}; nothing was changed",
                    shard_name(m.shard),
                    shard_name(shard)
                ));
            }
            Ok(())
        }
        None => {
            if dir.exists() {
                let mut it = fs::read_dir(dir).map_err(|e| format!("--out {shown}: {e}"))?;
                if it.next().is_some() {
                    return Err(format!(
                        "--out {shown}: the folder is not empty and holds no {MANIFEST}: not a study folder; nothing was changed"
                    ));
                }
            }
            fs::create_dir_all(dir).map_err(|e| format!("--out {shown}: {e}"))?;
            let m = Manifest {
                format: FORMAT.into(),
                spec_hash: h.into(),
                shard,
                points: spec.len(),
                parameters: spec.names().iter().map(|s| s.to_string()).collect(),
                spec: spec.clone(),
            };
            let text = serde_json::to_string_pretty(&m).map_err(|e| e.to_string())?;
            write_atomic(&dir.join(MANIFEST), text.as_bytes())
        }
    }
}

fn shard_name(s: Option<[usize; 2]>) -> String {
    match s {
        None => "the whole study".into(),
        Some([i, n]) => format!("shard {i}/{n}"),
    }
}

/// Whether point `i` is in `shard`.
fn in_shard(i: usize, shard: Option<[usize; 2]>) -> bool {
    shard.is_none_or(|[k, n]| i % n == k)
}

/// The journal's complete rows; a last line cut by a kill is cut off the file. Each row must be
/// a point of this shard with the values the spec gives it.
fn read_journal(
    dir: &Path,
    points: &Points<'_>,
    len: usize,
    shard: Option<[usize; 2]>,
) -> Result<BTreeMap<usize, Row>, String> {
    let p = dir.join(JOURNAL);
    let mut rows = BTreeMap::new();
    if !p.exists() {
        return Ok(rows);
    }
    let bytes = fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |k| k + 1);
    if complete < bytes.len() {
        let f = OpenOptions::new()
            .write(true)
            .open(&p)
            .map_err(|e| format!("{}: {e}", p.display()))?;
        f.set_len(complete as u64)
            .map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let text =
        std::str::from_utf8(&bytes[..complete]).map_err(|e| format!("{}: {e}", p.display()))?;
    for (k, line) in text.lines().enumerate() {
        let row: Row = serde_json::from_str(line)
            .map_err(|e| format!("{} line {}: {e}", p.display(), k + 1))?;
        if row.index >= len || !in_shard(row.index, shard) || row.values != points.values(row.index)
        {
            return Err(format!(
                "{} line {}: point {} is not a point of this study and shard",
                p.display(),
                k + 1,
                row.index
            ));
        }
        rows.entry(row.index).or_insert(row);
    }
    Ok(rows)
}

/// Computes the points `todo` on `jobs` threads, handing each finished row to `done` (on this
/// thread, in completion order). A point that panics is a failed point; an error of `done`
/// stops the workers after their current point.
fn compute(
    points: &Points<'_>,
    todo: &[usize],
    jobs: usize,
    mut done: impl FnMut(Row) -> Result<(), String>,
) -> Result<(), String> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel::<Row>();
    std::thread::scope(|s| {
        for _ in 0..jobs.min(todo.len()).max(1) {
            let (tx, next, stop) = (tx.clone(), &next, &stop);
            s.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let Some(&i) = todo.get(next.fetch_add(1, Ordering::Relaxed)) else {
                        break;
                    };
                    let row = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        evaluate::row(points, i)
                    }))
                    .unwrap_or_else(|_| Row {
                        index: i,
                        values: points.values(i),
                        outcome: Err("the computation panicked".into()),
                    });
                    if tx.send(row).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for row in rx {
            if let Err(e) = done(row) {
                stop.store(true, Ordering::Relaxed);
                return Err(e);
            }
        }
        Ok(())
    })
}

/// A progress bar on a terminal's stderr (rate, ETA); hidden otherwise.
fn progress_bar(len: u64, done: u64) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} points, {per_sec}, ETA {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_position(done);
    bar.reset_eta();
    bar
}

/// `study run`.
pub(super) fn run_study(a: &RunArgs) -> Result<(), String> {
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    if a.jobs == Some(0) {
        return Err("--jobs 0: must be at least 1".into());
    }
    let spec = spec_of(a)?;
    let h = hash(&spec)?;
    open_dir(&a.out, &spec, &h, shard)?;
    let points = spec.points();
    let len = spec.len();
    let mut rows = read_journal(&a.out, &points, len, shard)?;
    let mine: Vec<usize> = (0..len).filter(|&i| in_shard(i, shard)).collect();
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|i| !rows.contains_key(i))
        .collect();
    let jobs = a.jobs.unwrap_or_else(crate::parallel::free_cores);
    eprintln!(
        "study {h}: {} points ({}), {} already done, computing {} on {jobs} thread{}",
        mine.len(),
        shard_name(shard),
        rows.len(),
        todo.len(),
        if jobs == 1 { "" } else { "s" }
    );
    let journal = dir_file(&a.out, JOURNAL);
    let mut out = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&journal)
        .map_err(|e| format!("{}: {e}", journal.display()))?;
    let bar = progress_bar(mine.len() as u64, rows.len() as u64);
    let started = std::time::Instant::now();
    compute(&points, &todo, jobs, |row| {
        let mut line = serde_json::to_string(&row).map_err(|e| e.to_string())?;
        line.push('\n');
        let io = |e: std::io::Error| format!("{}: {e}", journal.display());
        out.write_all(line.as_bytes()).map_err(io)?;
        out.sync_data().map_err(io)?;
        rows.insert(row.index, row);
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    if !todo.is_empty() {
        let secs = started.elapsed().as_secs_f64();
        eprintln!(
            "computed {} points in {secs:.1} s ({:.2} points/s)",
            todo.len(),
            todo.len() as f64 / secs
        );
    }
    finish(&a.out, &spec, &h, rows.into_values().collect())
}

fn dir_file(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

/// Writes the table and the summary of the complete `rows` (sorted by index) and prints the
/// summary.
fn finish(dir: &Path, spec: &Spec, h: &str, rows: Vec<Row>) -> Result<(), String> {
    write_atomic(&dir.join(TABLE), &parquet_bytes(spec, h, &rows)?)?;
    let s = summary::summarise(&rows, &spec.operating_speeds);
    let text = serde_json::to_string_pretty(&s).map_err(|e| e.to_string())?;
    write_atomic(&dir.join(SUMMARY), text.as_bytes())?;
    print!("{}", summary_text(spec, &s));
    println!("table: {}", dir.join(TABLE).display());
    Ok(())
}

/// `V_nl` with the digits it has: `v ± e`, or `v` as rounded.
fn speed_text(v: f64, e: Option<f64>) -> String {
    match e {
        Some(e) => crate::engine::accuracy::Estimate::known(v, e).text(),
        None => format!("{v}"),
    }
}

fn point_text(spec: &Spec, p: &summary::PointSpeed) -> String {
    let params: Vec<String> = spec
        .names()
        .iter()
        .zip(&p.values)
        .map(|(n, v)| format!("{n} = {v}"))
        .collect();
    format!(
        "point {} ({}): {} m/s",
        p.index,
        params.join(", "),
        speed_text(p.speed, p.error)
    )
}

/// The summary as text.
fn summary_text(spec: &Spec, s: &Summary) -> String {
    let mut t = format!(
        "{} points: {} with a nonlinear critical speed V_nl, {} unresolved, {} failed\n",
        s.points, s.resolved, s.unresolved, s.failed
    );
    for q in &s.quantiles {
        t += &format!(
            "V_nl quantile {:>4}: {}\n",
            q.level,
            point_text(spec, &q.point)
        );
    }
    let what = match spec.design {
        Design::Grid(_) => "fraction of the grid's points",
        Design::Sample { .. } => "probability",
    };
    for b in &s.below {
        t += &format!(
            "V_nl < {} m/s: {} of {} points, {what} {} (95% Wilson interval {} to {}){}\n",
            b.speed,
            b.count,
            b.of,
            b.fraction,
            b.interval[0],
            b.interval[1],
            if b.uncertain > 0 {
                format!(
                    "; {} points lie within their error of {} m/s",
                    b.uncertain, b.speed
                )
            } else {
                String::new()
            }
        );
    }
    for p in &s.worst {
        t += &format!("lowest V_nl: {}\n", point_text(spec, p));
    }
    t
}

/// `study merge`.
pub(super) fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), String> {
    let mut first: Option<Manifest> = None;
    let mut seen = BTreeMap::new();
    let mut rows: BTreeMap<usize, Row> = BTreeMap::new();
    for d in dirs {
        let m = read_manifest(d)?
            .ok_or_else(|| format!("{}: no {MANIFEST}: not a study folder", d.display()))?;
        let Some([i, n]) = m.shard else {
            return Err(format!(
                "{}: holds the whole study, not a shard",
                d.display()
            ));
        };
        if hash(&m.spec)? != m.spec_hash {
            return Err(format!(
                "{}: the manifest's spec does not match its hash",
                d.display()
            ));
        }
        if let Some(f) = &first {
            if f.spec_hash != m.spec_hash || f.shard.map(|s| s[1]) != Some(n) {
                return Err(format!(
                    "{}: {} of study {}, but {} is of study {} in {} shards: not shards of one study",
                    d.display(),
                    shard_name(m.shard),
                    m.spec_hash,
                    dirs[0].display(),
                    f.spec_hash,
                    f.shard.map_or(1, |s| s[1])
                ));
            }
        }
        if let Some(other) = seen.insert(i, d.clone()) {
            return Err(format!(
                "shard {i}/{n} given twice: {} and {}",
                other.display(),
                d.display()
            ));
        }
        let points = m.spec.points();
        let got = read_journal(d, &points, m.spec.len(), m.shard)?;
        let want = (0..m.spec.len()).filter(|&k| k % n == i).count();
        if got.len() != want {
            return Err(format!(
                "{}: shard {i}/{n} has {} of its {want} points: finish it first (study run with the same arguments resumes it)",
                d.display(),
                got.len()
            ));
        }
        rows.extend(got);
        first.get_or_insert(m);
    }
    let m = first.ok_or("study merge: no folders given")?;
    let n = m.shard.map_or(1, |s| s[1]);
    if seen.len() != n {
        let missing: Vec<String> = (0..n)
            .filter(|k| !seen.contains_key(k))
            .map(|k| format!("{k}/{n}"))
            .collect();
        return Err(format!(
            "study merge: shards {} are missing",
            missing.join(", ")
        ));
    }
    write_merged(out, &m, rows.into_values().collect())
}

/// The merged study folder: a complete study's manifest and journal, the table, the summary.
fn write_merged(out: &Path, m: &Manifest, rows: Vec<Row>) -> Result<(), String> {
    if out.exists()
        && fs::read_dir(out)
            .map_err(|e| format!("--out {}: {e}", out.display()))?
            .next()
            .is_some()
    {
        return Err(format!(
            "--out {}: the folder is not empty; merge into a new folder",
            out.display()
        ));
    }
    open_dir(out, &m.spec, &m.spec_hash, None)?;
    let mut journal = String::new();
    for r in &rows {
        journal += &serde_json::to_string(r).map_err(|e| e.to_string())?;
        journal.push('\n');
    }
    write_atomic(&out.join(JOURNAL), journal.as_bytes())?;
    finish(out, &m.spec, &m.spec_hash, rows)
}
