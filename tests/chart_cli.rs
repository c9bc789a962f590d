//! `hopf-wheelset chart` and `plot --chart` (issue 12): the output formats, the Bautin point
//! and the fold columns of the worn profile's p3 chart, and every refusal of a bad request from the CLI (exit code 2,
//! the message naming the value given and the rule).

use crate::common::cli_run as cli;

const WORN: [&str; 2] = ["--params", "params/flange_worn.yaml"];

#[test]
fn chart_of_the_worn_profile_over_p3_in_json_csv_and_text() {
    let base = [
        "chart",
        "--parameter",
        "p3",
        "--from",
        "100",
        "--to",
        "5e6",
        "--points",
        "9",
        "--log",
    ];
    let (code, out, err) = cli(&[&base[..], &WORN, &["--json"]].concat());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["complete"], true);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 9);
    assert_eq!(pts[0]["parameter_value"].as_f64(), Some(100.0));
    assert_eq!(pts[8]["parameter_value"].as_f64(), Some(5e6));
    assert_eq!(pts[0]["regime"], "supercritical");
    // the paper's bound (76) for h3 = 10.35: p3 = 311.0145 h3
    let b = v["bautin_points"][0]["parameter_value"].as_f64().unwrap();
    assert!((b / (311.0145 * 10.35) - 1.0).abs() < 1e-7, "{b}");
    // above the bound: the flange's fold of cycles below V0, the nonlinear critical speed
    for (k, pt) in pts.iter().enumerate() {
        let p3 = pt["parameter_value"].as_f64().unwrap();
        let v0 = pt["linear_critical_speed"].as_f64().unwrap();
        if p3 < b {
            assert_eq!(pt["regime"], "supercritical", "{k}");
            assert!(pt["fold"].is_null() && pt["nonlinear_critical_speed"].as_f64() == Some(v0));
            continue;
        }
        assert_eq!(pt["regime"], "subcritical_with_fold", "{k}: {pt}");
        let f = &pt["fold"];
        let vf = f["speed"].as_f64().unwrap();
        assert!(
            vf < v0 && pt["nonlinear_critical_speed"].as_f64() == Some(vf),
            "{pt}"
        );
        assert_eq!(pt["bistable_range"][0].as_f64(), Some(vf));
        // period 5.0 to 6.9 s, max|y| just past the 9.1 mm clearance, four multipliers
        let period = f["period"].as_f64().unwrap();
        assert!((5.0..7.0).contains(&period), "{period}");
        let y = f["lateral_amplitude_m"].as_f64().unwrap();
        assert!((0.0091..0.0093).contains(&y), "{y}");
        assert!(f["yaw_amplitude"].as_f64().unwrap() > 0.0);
        assert_eq!(f["multipliers"].as_array().unwrap().len(), 4);
    }
    let ends: Vec<&str> = v["fold_curve_ends"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    assert_eq!(ends.len(), 2, "{ends:?}");
    assert!(ends[0].contains("grazes the flange"), "{ends:?}");
    assert!(ends[1].contains("range end at 5000000"), "{ends:?}");
    assert!(v["fold_curve"].as_array().unwrap().len() > 9);
    let (code, out, err) = cli(&[&base[..], &WORN, &["--csv"]].concat());
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[0].starts_with("p3,linear_critical_speed_m_s,"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.iter().filter(|l| !l.starts_with('#')).count(), 10);
    let header: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "fold_speed_m_s",
        "fold_period_s",
        "fold_lateral_amplitude_m",
        "fold_yaw_amplitude_rad",
        "fold_multiplier_4_abs",
    ] {
        assert!(header.contains(&col), "{col}: {}", lines[0]);
    }
    let fold_col = header.iter().position(|c| *c == "fold_speed_m_s").unwrap();
    for (k, l) in lines[1..10].iter().enumerate() {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{l}");
        let p3: f64 = cells[0].parse().unwrap();
        let has_fold = !cells[fold_col].is_empty();
        assert_eq!(has_fold, p3 > b, "row {k}: {l}");
        if has_fold {
            let (vf, nl): (f64, f64) =
                (cells[fold_col].parse().unwrap(), cells[2].parse().unwrap());
            assert!(
                (vf - nl).abs() < 1e-9,
                "the fold is the nonlinear speed: {l}"
            );
        }
    }
    assert!(
        lines.iter().any(|l| l.starts_with("# fold curve ended: ")),
        "{out}"
    );
    assert!(
        lines.iter().any(|l| l.starts_with("# bautin p3 = 3.219")),
        "{out}"
    );
    let (code, out, err) = cli(&[&base[..], &WORN].concat());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("Bautin point: p3 = 3.219")
            && out.contains("supercritical")
            && out.contains("subcritical_with_fold")
            && out.contains("fold curve ended: "),
        "{out}"
    );
}

#[test]
fn plot_chart_writes_the_figure_and_refuses_to_overwrite() {
    let dir = std::env::temp_dir().join(format!("hopf-chart-plot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let args = [
        "plot", "--out", d, "--chart", "p3", "--from", "100", "--to", "5e6", "--points", "6",
        "--log", "--data",
    ];
    let (code, out, err) = cli(&[&args[..], &WORN].concat());
    assert_eq!(code, 0, "{err}");
    let png = dir.join("chart_p3.png");
    assert!(
        out.contains("chart_p3.png") && out.contains("chart_p3.csv"),
        "{out}"
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let (code, _, err) = cli(&[&args[..], &WORN].concat());
    assert_eq!(code, 2);
    assert!(err.contains("exists") && err.contains("--force"), "{err}");
    let (code, _, err) = cli(&["plot", "--out", d, "--chart", "p3", "--from", "1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--to"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_chart_requests_are_refused_naming_the_value_and_the_rule() {
    let cases: [(&[&str], &[&str]); 12] = [
        // issue 24: a range over 600 decades once reported 1 point, "ended: Invalid { value:
        // inf … }" and complete; with the samples' ratio no longer overflowing it made the
        // Hopf curve's first step 0 (its coordinates scaled by the largest value): refused
        (
            &[
                "--parameter",
                "p3",
                "--from",
                "1e-300",
                "--to",
                "1e300",
                "--points",
                "1000",
                "--log",
            ],
            &["from 1e-300 to 1e300", "at least 1e-200 of the largest"],
        ),
        // issue 24: ranges one or two floating-point steps wide made the Hopf-curve tracer add
        // points without end (937 370 in 20 s, then an aborted allocation); refused up front
        (
            &[
                "--parameter",
                "p3",
                "--from",
                "1",
                "--to",
                "1.0000000000000002",
                "--points",
                "5",
            ],
            &["from 1 to 1.0000000000000002", "at least 1e-9 relative"],
        ),
        (
            &[
                "--parameter",
                "p3",
                "--from",
                "1000",
                "--to",
                "1000.0000001",
                "--points",
                "5",
                "--log",
            ],
            &["from 1000 to 1000.0000001", "at least 1e-9 relative"],
        ),
        (
            &[
                "--parameter",
                "h3",
                "--from",
                "1e15",
                "--to",
                "1.0000000000000002e15",
            ],
            &["at least 1e-9 relative"],
        ),
        (
            &["--parameter", "p4", "--from", "1", "--to", "2"],
            &["`p4`", "p3", "real wheelset parameter"],
        ),
        (
            &["--parameter", "epsilon_max", "--from", "0.1", "--to", "0.2"],
            &["`epsilon_max`"],
        ),
        (
            &["--parameter", "p3", "--from", "5", "--to", "5"],
            &["from 5 to 5", "empty"],
        ),
        (
            &["--parameter", "p3", "--from", "NaN", "--to", "5"],
            &["NaN", "finite"],
        ),
        (
            &["--parameter", "p3", "--from", "-1", "--to", "5", "--log"],
            &["-1", "log range", "> 0"],
        ),
        (
            &[
                "--parameter",
                "p3",
                "--from",
                "1",
                "--to",
                "5",
                "--points",
                "1001",
            ],
            &["1001", "at most 1000"],
        ),
        (
            &[
                "--parameter",
                "p3",
                "--from",
                "1",
                "--to",
                "5",
                "--points",
                "1",
            ],
            &["points = 1", "at least 2"],
        ),
        (
            &["--parameter", "mass", "--from", "-5", "--to", "900"],
            &["`mass`", "-5", "positive"],
        ),
    ];
    for (args, wants) in cases {
        let (code, out, err) = cli(&[&["chart"][..], args].concat());
        assert_eq!(code, 2, "{args:?}: {out}");
        assert!(out.is_empty(), "{args:?}: {out}");
        for w in wants {
            assert!(err.contains(w), "{args:?}: `{w}` not in {err}");
        }
    }
    // a whole-set rule at an end of the range: beta^2 > 0 needs p1 < h1 sigma/rho = 4600
    let (code, _, err) = cli(&[
        "chart",
        "--parameter",
        "p1",
        "--from",
        "3000",
        "--to",
        "5000",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("`p1` = 5000"), "{err}");
}
