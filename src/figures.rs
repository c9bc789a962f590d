//! The data behind the figures: the paper's Figures 1–7 and two more, as plain series computed
//! by the numerical core. No drawing here ([`crate::plot`] renders these), so the numbers in a
//! picture can be written as CSV and checked.

use crate::config::Config;
use crate::continuation::continued_branch;
use crate::hopf::analyse;
use crate::model::{State, WheelsetParams};
use crate::ode::Stats;
use crate::orbit::orbit_samples;
use crate::simulate::simulate_from;
use crate::weber;

/// Metres per foot, for Figure 7 in ft/s as the paper draws it.
pub const FOOT: f64 = 0.3048;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A polyline.
    Line,
    /// Markers, filled where the flag is true (stable) and hollow where false.
    Points,
}

/// One curve of a figure.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry (names the case).
    pub label: String,
    /// `(x, y)` in the figure's units.
    pub points: Vec<(f64, f64)>,
    /// Per-point flag (stability) for [`Style::Points`].
    pub flags: Vec<bool>,
    /// Line or markers.
    pub style: Style,
}

/// One figure: file stem, title, axis titles with units, and the series.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name without extension.
    pub name: String,
    /// Title.
    pub title: String,
    /// x-axis title with unit.
    pub x_label: String,
    /// y-axis title with unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

impl Figure {
    /// The series as CSV: `series,<x title>,<y title>[,stable]`.
    pub fn csv(&self) -> String {
        let mut s = format!("series,{},{},stable\n", self.x_label, self.y_label);
        for se in &self.series {
            for (i, (x, y)) in se.points.iter().enumerate() {
                let flag = se.flags.get(i).map(|b| b.to_string()).unwrap_or_default();
                s += &format!("{},{x:e},{y:e},{flag}\n", se.label);
            }
        }
        s
    }
}

/// A named parameter set to draw.
#[derive(Debug, Clone)]
pub struct Case {
    /// Legend name, e.g. `h3 = 5 h1, p3 = 0.2 p1`.
    pub label: String,
    /// The configuration.
    pub config: Config,
}

/// The paper's six cases (eq. 77) on top of `base` (its settings and vehicle).
pub fn paper_cases(base: &Config) -> Vec<Case> {
    let mut v = Vec::new();
    for (h3r, p3r) in WheelsetParams::PAPER_CASES {
        let mut c = *base;
        let p = WheelsetParams::paper_case(h3r, p3r);
        c.wheelset.h3 = p.h3 * base.wheelset.h1 / p.h1;
        c.wheelset.p3 = p3r * base.wheelset.p1;
        v.push(Case {
            label: format!("h3 = {h3r} h1, p3 = {p3r} p1"),
            config: c,
        });
    }
    v
}

fn line(label: &str, points: Vec<(f64, f64)>) -> Series {
    Series {
        label: label.to_string(),
        points,
        flags: Vec::new(),
        style: Style::Line,
    }
}

/// Computes every figure for `cases`. Phase portraits (Figures 3–6) use the cases with p3 = 0
/// and h3 = h1 or h3 = 5 h1 when present, else the first case; the time series use the first.
pub fn compute(cases: &[Case]) -> Result<Vec<Figure>, String> {
    let mut f1 = Vec::new();
    let mut f2 = Vec::new();
    let mut f7ft = Vec::new();
    let mut f7m = Vec::new();
    let mut floq = Vec::new();
    let mut branches = Vec::new();
    // the cases are independent: computed on the free cores, then drawn in order
    let computed = crate::parallel::map(cases, 0, |case| {
        let c = &case.config;
        let h = analyse(&c.wheelset).map_err(|e| format!("{}: {e}", case.label))?;
        let w = weber::sweep(&c.wheelset, &h, &c.branch, ()).map_err(|e| e.to_string())?;
        // drawn curves want points closer than accuracy needs: at most a quarter of the
        // default step (about 75 instead of 30 orbits per branch)
        let mut dense = *c;
        dense.branch.continuation_step = c.branch.continuation_step.min(0.005);
        let cb = continued_branch(&dense, &h, ()).map_err(|e| e.to_string())?;
        Ok::<_, String>((h, w, cb))
    });
    for (case, r) in cases.iter().zip(computed) {
        let c = &case.config;
        let (h, w, cb) = r?;
        f1.push(line(
            &case.label,
            w.points
                .iter()
                .map(|p| (p.epsilon, p.gamma_ratio))
                .collect(),
        ));
        f2.push(line(
            &case.label,
            w.points.iter().map(|p| (p.epsilon, p.period)).collect(),
        ));
        if c.wheelset.p3 == 0.0 || cases.len() == 1 {
            f7ft.push(line(
                &case.label,
                cb.points
                    .iter()
                    .map(|p| (p.speed / FOOT, p.lateral_amplitude))
                    .collect(),
            ));
            f7m.push(line(
                &case.label,
                cb.points
                    .iter()
                    .map(|p| (p.speed, p.lateral_amplitude))
                    .collect(),
            ));
        }
        floq.push(Series {
            label: case.label.clone(),
            points: cb
                .points
                .iter()
                .map(|p| (p.speed, p.floquet_multiplier.norm()))
                .collect(),
            flags: cb.points.iter().map(|p| p.stable).collect(),
            style: Style::Points,
        });
        branches.push((case, h, w));
    }
    let mut figs = vec![
        Figure {
            name: "fig1_gamma_ratio_vs_epsilon".into(),
            title: "Figure 1: reciprocal speed Γ/Γ0 = V0/V against ε (Weber)".into(),
            x_label: "ε (nondimensional)".into(),
            y_label: "Γ/Γ0 = V0/V (nondimensional)".into(),
            series: f1,
        },
        Figure {
            name: "fig2_period_vs_epsilon".into(),
            title: "Figure 2: period T against ε (Weber)".into(),
            x_label: "ε (nondimensional)".into(),
            y_label: "period T (s)".into(),
            series: f2,
        },
    ];
    // phase portraits
    let pick = |h3r: f64| {
        branches
            .iter()
            .find(|(c, _, _)| {
                let w = &c.config.wheelset;
                w.p3 == 0.0 && ((w.h3 / w.h1) - h3r).abs() < 1e-12
            })
            .or(branches.first())
    };
    for (k, (h3r, comp)) in [(1.0, 0), (5.0, 0), (1.0, 2), (5.0, 2)].iter().enumerate() {
        let Some((case, _h, w)) = pick(*h3r) else {
            continue;
        };
        let mut series = Vec::new();
        for pt in w.points.iter().step_by(5) {
            let s = State::from_row_slice(&pt.initial_state);
            let smp = orbit_samples(
                &case.config.wheelset,
                pt.gamma,
                &s,
                pt.period,
                400,
                case.config.branch.steps_per_period,
                &mut Stats::default(),
            )
            .map_err(|e| e.to_string())?;
            let mut pts: Vec<(f64, f64)> = smp
                .iter()
                .map(|q| {
                    if *comp == 0 {
                        (q.z, q.z_dot)
                    } else {
                        (q.theta, q.theta_dot)
                    }
                })
                .collect();
            pts.push(pts[0]);
            series.push(line(&format!("ε = {:.2}", pt.epsilon), pts));
        }
        let (what, xl, yl) = if *comp == 0 {
            (
                "lateral motion (z, ż)",
                "z = y/b (nondimensional)",
                "ż (1/s)",
            )
        } else {
            ("yaw motion (θ, dθ/dt)", "θ (rad)", "dθ/dt (rad/s)")
        };
        figs.push(Figure {
            name: format!(
                "fig{}_phase_{}_{}",
                3 + k,
                if *comp == 0 { "lateral" } else { "yaw" },
                case.label.replace([' ', ','], "").replace('=', "")
            ),
            title: format!("Figure {}: {what}, {}", 3 + k, case.label),
            x_label: xl.into(),
            y_label: yl.into(),
            series,
        });
    }
    figs.push(Figure {
        name: "fig7_lateral_amplitude_vs_speed_ftps".into(),
        title: "Figure 7: lateral amplitude against forward speed (continued branch)".into(),
        x_label: "forward speed V (ft/s)".into(),
        y_label: "max|z| = max|y|/b (nondimensional)".into(),
        series: f7ft,
    });
    figs.push(Figure {
        name: "fig7_lateral_amplitude_vs_speed_mps".into(),
        title: "Figure 7 (SI): lateral amplitude against forward speed".into(),
        x_label: "forward speed V (m/s)".into(),
        y_label: "max|z| = max|y|/b (nondimensional)".into(),
        series: f7m,
    });
    figs.push(Figure {
        name: "floquet_multiplier_vs_speed".into(),
        title: "Non-trivial Floquet multiplier |μ| (filled: stable orbit, hollow: unstable)".into(),
        x_label: "forward speed V (m/s)".into(),
        y_label: "|μ| (nondimensional)".into(),
        series: floq,
    });
    // time series just below and just above V0, drawn as per-period envelopes: the growth
    // and decay rates α'μ are ≈ 3e-5 1/s here, so the change shows over hours, not seconds
    let (case, h, _) = pick(1.0).unwrap_or(&branches[0]);
    let mut ts = Vec::new();
    for (ratio, tag) in [(0.9, "0.9 V0"), (1.1, "1.1 V0")] {
        let v = ratio * h.critical_speed;
        let x0 = State::new(
            case.config.branch.simulation_initial_z.max(0.05),
            0.0,
            0.0,
            0.0,
        );
        let sim = simulate_from(&case.config, &x0, v, 20_000.0, 100_001, ())
            .map_err(|e| e.to_string())?;
        let window = h.period0;
        let mut env_z = Vec::new();
        let mut env_t = Vec::new();
        let (mut start, mut mz, mut mt) = (0.0, 0.0f64, 0.0f64);
        for smp in &sim.samples {
            if smp.t - start >= window {
                env_z.push((start + 0.5 * window, mz));
                env_t.push((start + 0.5 * window, mt));
                start = smp.t;
                mz = 0.0;
                mt = 0.0;
            }
            mz = mz.max(smp.z.abs());
            mt = mt.max(smp.theta.abs());
        }
        ts.push(line(&format!("max|z| at {tag} = {v:.3} m/s"), env_z));
        ts.push(line(&format!("max|θ| (rad) at {tag}"), env_t));
    }
    figs.push(Figure {
        name: "time_series_below_and_above_v0".into(),
        title: format!(
            "Simulated hunting from z(0) = 0.05, {}: envelopes per period",
            case.label
        ),
        x_label: "time t (s)".into(),
        y_label: "max|z| per period (nondimensional), max|θ| (rad)".into(),
        series: ts,
    });
    Ok(figs)
}
