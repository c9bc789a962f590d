//! `hopf-wheelset study run` and `study merge` (issue 23), through the binary: the table
//! against independent `critical-speeds` runs, determinism of the sampled file, resuming after
//! SIGKILL, shards merged, refusals. Tiny designs (6 points of a 0.3 s computation each).

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hopf-wheelset");

use crate::common::cli_run as cli;

/// A fresh, empty-to-be folder for a test (removed first).
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hopf-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The 3 × 2 grid of the worn profile over p3 and flange_stiffness, every point subcritical with
/// a fold below V0.
const GRID: [&str; 8] = [
    "--params",
    "params/flange_worn.yaml",
    "--grid",
    "p3=1e6:3e6:3",
    "--grid",
    "flange_stiffness=1e7:2e7:2",
    "--operating-speed",
    "2.7",
];

fn run_grid(out: &Path, extra: &[&str]) -> (i32, String, String) {
    let out = out.to_str().unwrap();
    let mut args = vec!["study", "run"];
    args.extend(GRID);
    args.extend(["--operating-speed", "3.0", "--out", out]);
    args.extend(extra);
    cli(&args)
}

fn table_bytes(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("results.parquet")).unwrap()
}

/// The Parquet table's rows, each column by name.
fn rows(dir: &Path) -> Vec<BTreeMap<String, Field>> {
    let f = std::fs::File::open(dir.join("results.parquet")).unwrap();
    let r = SerializedFileReader::new(f).unwrap();
    r.get_row_iter(None)
        .unwrap()
        .map(|row| {
            row.unwrap()
                .get_column_iter()
                .map(|(n, v)| (n.clone(), v.clone()))
                .collect()
        })
        .collect()
}

fn real(row: &BTreeMap<String, Field>, col: &str) -> f64 {
    match &row[col] {
        Field::Double(v) => *v,
        other => panic!("{col}: {other:?}"),
    }
}

fn text(row: &BTreeMap<String, Field>, col: &str) -> String {
    match &row[col] {
        Field::Str(s) => s.clone(),
        other => panic!("{col}: {other:?}"),
    }
}

// This guards the plumbing (parameter values reaching the computation, the columns, the
// digits), not the numerics: the same library function computes both sides. The numbers
// themselves are checked in tests/flange.rs and tests/flange_cli.rs.
#[test]
fn grid_rows_equal_independent_critical_speeds_runs() {
    let dir = scratch("plumbing");
    let (code, out, err) = run_grid(&dir, &["--jobs", "2"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("6 points: 6 with a nonlinear critical speed V_nl"),
        "{out}"
    );
    let rows = rows(&dir);
    assert_eq!(rows.len(), 6);
    let p3 = [1e6, 2e6, 3e6];
    let kf = [1e7, 2e7];
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row["index"], Field::Long(i as i64));
        // row-major, the last axis fastest
        let (a, b) = (p3[i / 2], kf[i % 2]);
        assert_eq!((real(row, "p3"), real(row, "flange_stiffness")), (a, b));
        assert_eq!(row["failure"], Field::Null);
        let (code, json, err) = cli(&[
            "critical-speeds",
            "--params",
            "params/flange_worn.yaml",
            "-p",
            &format!("p3={a}"),
            "-p",
            &format!("flange_stiffness={b}"),
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: Value = serde_json::from_str(&json).unwrap();
        let c = &v["critical_speeds"];
        let f = |x: &Value| x.as_f64().unwrap();
        assert_eq!(real(row, "linear_speed_m_s"), f(&c["linear"]));
        assert_eq!(real(row, "linear_speed_error_m_s"), f(&c["linear_error"]));
        let nl = f(&c["nonlinear"]);
        assert_eq!(real(row, "nonlinear_speed_m_s"), nl);
        assert_eq!(
            real(row, "nonlinear_speed_error_m_s"),
            f(&c["nonlinear_error"])
        );
        assert_eq!(
            text(row, "nonlinear_from"),
            c["nonlinear_from"].as_str().unwrap()
        );
        assert_eq!(real(row, "bistable_from_m_s"), f(&c["bistable_range"][0]));
        assert_eq!(real(row, "bistable_to_m_s"), f(&c["bistable_range"][1]));
        let fold = v["special_points"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|s| s["kind"] == "fold")
            .min_by(|x, y| f(&x["speed"]["value"]).total_cmp(&f(&y["speed"]["value"])))
            .expect("a fold");
        for (col, key) in [
            ("fold_speed", "speed"),
            ("fold_lateral_amplitude", "lateral_amplitude_m"),
            ("fold_period", "period"),
        ] {
            let unit = if col == "fold_speed" {
                "_m_s"
            } else if col == "fold_period" {
                "_s"
            } else {
                "_m"
            };
            assert_eq!(real(row, &format!("{col}{unit}")), f(&fold[key]["value"]));
            assert_eq!(
                real(row, &format!("{col}_error{unit}")),
                f(&fold[key]["error"])
            );
        }
        // the regime (hunting::regime) of a resolved, bistable point below V0
        for (speed, col) in [(2.7, "regime_at_2.7_m_s"), (3.0, "regime_at_3_m_s")] {
            let want = if speed >= nl { "bistable" } else { "stable" };
            assert_eq!(text(row, col), want, "point {i} at {speed} m/s");
        }
        assert_eq!(text(row, "branch_end"), v["end"].as_str().unwrap());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

const SAMPLE: &str = "study:
  operating_speeds: [2.7]
  sample:
    sampler: latin_hypercube
    count: 4
    seed: SEED
    distributions:
      - {parameter: p3, law: log_normal, mu: 14.5, sigma: 0.2, lower: 1.0e6, upper: 3.0e6}
      - {parameter: flange_stiffness, law: uniform, low: 1.0e7, high: 2.0e7}
";

#[test]
fn the_same_seed_gives_the_same_file_bytes() {
    let file = scratch("sample.yaml");
    let run = |seed: &str, name: &str, jobs: &str| {
        let dir = scratch(name);
        std::fs::write(&file, SAMPLE.replace("SEED", seed)).unwrap();
        let (code, _, err) = cli(&[
            "study",
            "run",
            file.to_str().unwrap(),
            "--params",
            "params/flange_worn.yaml",
            "--out",
            dir.to_str().unwrap(),
            "--jobs",
            jobs,
        ]);
        assert_eq!(code, 0, "{err}");
        let b = table_bytes(&dir);
        let r = rows(&dir);
        let _ = std::fs::remove_dir_all(&dir);
        (b, r)
    };
    let (a, rows_a) = run("7", "seed7a", "2");
    let (b, _) = run("7", "seed7b", "1");
    assert_eq!(a, b, "same seed, different bytes");
    let (c, rows_c) = run("8", "seed8", "2");
    assert_ne!(a, c);
    // the values: within the bounds, one per stratum of the uniform's four (Latin hypercube)
    for rows in [&rows_a, &rows_c] {
        let mut strata: Vec<usize> = rows
            .iter()
            .map(|r| ((real(r, "flange_stiffness") - 1e7) / 1e7 * 4.0).floor() as usize)
            .collect();
        strata.sort();
        assert_eq!(strata, vec![0, 1, 2, 3]);
        assert!(rows.iter().all(|r| (1e6..=3e6).contains(&real(r, "p3"))));
    }
    let _ = std::fs::remove_file(&file);
}

#[test]
fn a_study_killed_half_way_resumes_to_exactly_the_uninterrupted_rows() {
    let whole = scratch("uninterrupted");
    assert_eq!(run_grid(&whole, &["--jobs", "1"]).0, 0);
    let dir = scratch("killed");
    let mut args: Vec<String> = ["study", "run"].iter().map(|s| s.to_string()).collect();
    args.extend(GRID.iter().map(|s| s.to_string()));
    args.extend(
        [
            "--operating-speed",
            "3.0",
            "--out",
            dir.to_str().unwrap(),
            "--jobs",
            "1",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    let mut child = Command::new(BIN)
        .args(&args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let journal = dir.join("points.jsonl");
    let t = Instant::now();
    let lines = || {
        std::fs::read_to_string(&journal)
            .map(|s| s.lines().count())
            .unwrap_or(0)
    };
    while lines() < 2 {
        assert!(t.elapsed() < Duration::from_secs(120), "no point journaled");
        assert!(
            child.try_wait().unwrap().is_none(),
            "it finished before the kill"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = lines();
    assert!(
        (2..6).contains(&done),
        "{done} points journaled at the kill"
    );
    assert!(!dir.join("results.parquet").exists());
    // a line cut by the kill (as a kill during a write leaves it) is dropped on restart
    let mut j = std::fs::read(&journal).unwrap();
    j.extend_from_slice(b"{\"index\":5,\"values\":[3000");
    std::fs::write(&journal, j).unwrap();
    let (code, _, err) = run_grid(&dir, &["--jobs", "1"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(&format!("{done} already done, computing {}", 6 - done)),
        "{err}"
    );
    assert_eq!(table_bytes(&dir), table_bytes(&whole));
    assert_eq!(lines(), 6);
    // a third run computes nothing and writes the same table
    let (code, _, err) = run_grid(&dir, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("6 already done, computing 0"), "{err}");
    assert_eq!(table_bytes(&dir), table_bytes(&whole));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&whole);
}

#[test]
fn four_shards_merged_equal_a_single_run_byte_for_byte() {
    let whole = scratch("single");
    assert_eq!(run_grid(&whole, &["--jobs", "2"]).0, 0);
    let shards: Vec<PathBuf> = (0..4).map(|i| scratch(&format!("shard{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        let (code, _, err) = run_grid(d, &["--shard", &format!("{i}/4"), "--jobs", "1"]);
        assert_eq!(code, 0, "{err}");
        // interleaved: shard i has the points i, i + 4, …
        let idx: Vec<Field> = rows(d).iter().map(|r| r["index"].clone()).collect();
        let want: Vec<Field> = (i..6).step_by(4).map(|k| Field::Long(k as i64)).collect();
        assert_eq!(idx, want);
    }
    let merged = scratch("merged");
    let mut args = vec!["study", "merge"];
    let names: Vec<&str> = shards.iter().rev().map(|d| d.to_str().unwrap()).collect();
    args.extend(&names);
    args.extend(["--out", merged.to_str().unwrap()]);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("6 points"), "{out}");
    assert_eq!(table_bytes(&merged), table_bytes(&whole));
    assert_eq!(
        std::fs::read(merged.join("summary.json")).unwrap(),
        std::fs::read(whole.join("summary.json")).unwrap()
    );
    // three of four shards are refused, naming the missing one
    let (code, _, err) = cli(&[
        "study",
        "merge",
        names[0],
        names[1],
        names[2],
        "--out",
        scratch("partial").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("shards 0/4 are missing"), "{err}");
    for d in shards.iter().chain([&merged, &whole]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Every file of `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect()
}

#[test]
fn bad_input_is_refused_with_the_input_and_the_rule_and_an_existing_folder_kept() {
    let dir = scratch("existing");
    let d = dir.to_str().unwrap();
    let one = [
        "--params",
        "params/flange_worn.yaml",
        "--grid",
        "p3=2e6:2e6:1",
    ];
    let mut args = vec!["study", "run", "--out", d];
    args.extend(one);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let before = snapshot(&dir);
    assert_eq!(before.len(), 4, "{before:?}");
    let cases: [(&[&str], &str); 7] = [
        (
            &["--grid", "p33=1:2:2"],
            "error: grid p33=1:2:2: unknown parameter `p33`",
        ),
        (
            &["--grid", "p3=1e6:2e6:0"],
            "error: grid p3=1000000:2000000:0: N must be at least 1",
        ),
        (
            &["--grid", "p3=3e6:1e6:3:log"],
            "error: grid p3=3000000:1000000:3:log: log spacing needs FROM <= TO",
        ),
        (
            &["--grid", "p3=0:1e6:3:log"],
            "error: grid p3=0:1000000:3:log: log spacing needs FROM > 0 and TO > 0",
        ),
        (
            &["--grid", "p3=2e6:2e6:1", "--shard", "4/4"],
            "error: --shard 4/4: I must be below N (the shards of N = 4 are 0/4 to 3/4)",
        ),
        (
            &["--grid", "flange_clearance=-1:1:3"],
            "error: grid flange_clearance=-1:1:3: invalid parameter `flange_clearance` = -1",
        ),
        // a valid study, but not the one in the folder
        (
            &["--grid", "p3=2e6:3e6:2"],
            "the folder holds another study",
        ),
    ];
    for (extra, want) in cases {
        let mut args = vec![
            "study",
            "run",
            "--params",
            "params/flange_worn.yaml",
            "--out",
            d,
        ];
        args.extend(extra);
        let (code, _, err) = cli(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert_eq!(snapshot(&dir), before, "{extra:?} changed the folder");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_point_is_a_row_with_its_reason_and_the_study_goes_on() {
    // flange_smoothing = 5e-4 m: the whole-set rule smoothing < clearance fails at the
    // clearance 4e-4 m and holds at 9.1e-3 m
    let dir = scratch("failed");
    let (code, out, err) = cli(&[
        "study",
        "run",
        "--params",
        "params/flange_worn.yaml",
        "--grid",
        "flange_clearance=4e-4:9.1e-3:2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("2 points: 1 with a nonlinear critical speed V_nl, 0 unresolved, 1 failed"),
        "{out}"
    );
    let rows = rows(&dir);
    assert!(
        text(&rows[0], "failure").starts_with("invalid parameter `flange_clearance` = 0.0004"),
        "{:?}",
        rows[0]["failure"]
    );
    assert_eq!(rows[0]["nonlinear_speed_m_s"], Field::Null);
    assert_eq!(rows[1]["failure"], Field::Null);
    assert_eq!(text(&rows[1], "nonlinear_from"), "fold");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A stand-in for `sbatch` (no Slurm here): runs the script at once (its output to stderr,
/// as the real one sends it to the job's file), each array task in turn with its
/// `SLURM_ARRAY_TASK_ID`, logs its arguments and prints a job id as `sbatch --parsable` does.
const FAKE_SBATCH: &str = r#"#!/bin/bash
echo "$*" >> "$FAKE_SBATCH_LOG"
script="${@: -1}"
last=$(sed -n 's/^#SBATCH --array=0-\([0-9]*\)$/\1/p' "$script")
if [ -n "$last" ]; then
  for i in $(seq 0 "$last"); do SLURM_ARRAY_TASK_ID=$i bash "$script" >&2 || exit 1; done
else
  bash "$script" >&2 || exit 1
fi
echo "4242;cluster"
"#;

// A behaviour guard of the scripts' plumbing with a stand-in sbatch, not a test against
// Slurm (that one is still to do): the array's tasks are the shards, the merge waits on the
// array, and the merged table is the single run's, byte for byte.
#[test]
fn the_slurm_scripts_run_the_shards_and_the_dependent_merge() {
    let whole = scratch("slurm-single");
    assert_eq!(run_grid(&whole, &["--jobs", "2"]).0, 0);
    let dir = scratch("slurm");
    let out = dir.to_str().unwrap();
    let mut args = vec!["study", "slurm"];
    args.extend(GRID);
    args.extend(["--operating-speed", "3.0", "--shards", "3", "--out", out]);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let fake = bin.join("sbatch");
    std::fs::write(&fake, FAKE_SBATCH).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let log = dir.join("sbatch.log");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let s = Command::new(dir.join("slurm/submit.sh"))
        .env("PATH", path)
        .env("FAKE_SBATCH_LOG", &log)
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    assert_eq!(
        std::fs::read_to_string(&log).unwrap(),
        "--parsable array.sbatch\n--parsable --dependency=afterok:4242 merge.sbatch\n"
    );
    assert_eq!(table_bytes(&dir.join("result")), table_bytes(&whole));
    // a second call refuses to overwrite the scripts
    let (code, _, err) = cli(&args);
    assert_eq!(code, 2);
    assert!(err.contains("exists; nothing was changed"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&whole);
}
