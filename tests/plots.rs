//! The `plot` command: every figure renders as a valid PNG/SVG of the stated size, the data
//! behind a figure is the computed data, and existing or unwritable outputs are refused.

use std::path::Path;

use crate::common::cli_run as cli;

fn tmpdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hopf-wheelset-plots-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        p.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes([b[16], b[17], b[18], b[19]]);
    let h = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
    (w, h)
}

const NAMES: [&str; 10] = [
    "fig1_gamma_ratio_vs_epsilon",
    "fig2_period_vs_epsilon",
    "fig3_phase_lateral_h31h1p30p1",
    "fig4_phase_lateral_h35h1p30p1",
    "fig5_phase_yaw_h31h1p30p1",
    "fig6_phase_yaw_h35h1p30p1",
    "fig7_lateral_amplitude_vs_speed_ftps",
    "fig7_lateral_amplitude_vs_speed_mps",
    "floquet_multiplier_vs_speed",
    "time_series_below_and_above_v0",
];

#[test]
fn every_figure_renders_with_its_data_and_existing_files_need_force() {
    let d = tmpdir("png");
    let out = d.join("new/sub"); // created if missing
    let o = out.to_str().unwrap();
    let (code, stdout, err) = cli(&["plot", "--out", o, "--data"]);
    assert_eq!(code, 0, "{err}");
    for n in NAMES {
        let p = out.join(format!("{n}.png"));
        assert_eq!(png_size(&p), (1000, 700), "{n}");
        assert!(
            std::fs::metadata(&p).unwrap().len() > 20_000,
            "{n} looks empty"
        );
        let csv = std::fs::read_to_string(out.join(format!("{n}.csv"))).unwrap();
        assert!(csv.lines().count() > 10, "{n}.csv");
        assert!(stdout.contains(n));
    }
    // Figure 1's data are the branch the CLI prints as JSON for the same case
    let csv = std::fs::read_to_string(out.join("fig1_gamma_ratio_vs_epsilon.csv")).unwrap();
    let ours: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("h3 = 1 h1, p3 = 0 p1,"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[2].parse().unwrap(), f[3].parse().unwrap())
        })
        .collect();
    let (code, json, _) = cli(&[
        "branch",
        "--json",
        "--params",
        "params/paper_h3-1h1_p3-0p1.yaml",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(ours.len(), pts.len());
    for ((e, g), p) in ours.iter().zip(pts) {
        assert_eq!(*e, p["epsilon"].as_f64().unwrap());
        // the same computation; 1e-12 allows for h3 = 1·h1 being formed differently
        assert!((g - p["gamma_ratio"].as_f64().unwrap()).abs() < 1e-12);
    }
    // a second run without --force refuses and leaves the files alone
    let before = std::fs::metadata(out.join("fig1_gamma_ratio_vs_epsilon.png"))
        .unwrap()
        .modified()
        .unwrap();
    let (code, _, err) = cli(&["plot", "--out", o]);
    assert_eq!(code, 2);
    assert!(err.contains("--force") && err.contains("exists"), "{err}");
    let after = std::fs::metadata(out.join("fig1_gamma_ratio_vs_epsilon.png"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn svg_output_and_a_single_parameter_set() {
    let d = tmpdir("svg");
    let o = d.to_str().unwrap();
    let (code, _, err) = cli(&[
        "plot",
        "--out",
        o,
        "--format",
        "svg",
        "--params",
        "params/paper_h3-5h1_p3-0.2p1.yaml",
    ]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(d.join("fig1_gamma_ratio_vs_epsilon.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("width=\"1000\"") && svg.contains("height=\"700\"")
    );
    assert!(
        svg.contains("h3 = 5 h1, p3 = 0.2 p1"),
        "legend names the case"
    );
    assert!(
        svg.contains("period T (s)")
            || std::fs::read_to_string(d.join("fig2_period_vs_epsilon.svg"))
                .unwrap()
                .contains("period T (s)")
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_unwritable_output_is_a_clear_error() {
    // a folder below a regular file cannot be created
    let (code, _, err) = cli(&["plot", "--out", "Cargo.toml/figs"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot create output folder"), "{err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn a_flanged_parameter_set_also_gets_the_flange_figures() {
    let d = tmpdir("flange");
    let o = d.to_str().unwrap();
    let args = ["plot", "--out", o, "--params", "params/flange_worn.yaml"];
    let (code, stdout, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    for name in ["flange_bifurcation_worn", "flange_bistability_worn"] {
        let p = d.join(format!("{name}.png"));
        assert_eq!(png_size(&p), (1000, 700), "{name}");
        assert!(stdout.contains(&p.display().to_string()), "{stdout}");
    }
    // existing flange figures need --force too, and nothing is written before the refusal
    let (code, _, err) = cli(&args);
    assert_eq!(code, 2);
    assert!(
        err.contains("flange_bifurcation_worn.png exists; pass --force"),
        "{err}"
    );
    // a flange-free set draws none
    let e = tmpdir("noflange");
    let (code, _, err) = cli(&[
        "plot",
        "--out",
        e.to_str().unwrap(),
        "--params",
        "params/hopf_wheelset.yaml",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!std::fs::read_dir(&e).unwrap().any(|f| f
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with("flange_")));
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&e);
}
