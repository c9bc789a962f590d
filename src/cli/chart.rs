//! The `chart` command: the stability chart of one parameter (issue 12) as a table, CSV or
//! JSON. Text only here; the numbers come from [`crate::chart`].

use super::{load_config, pretty_json, Common};
use crate::chart::{self, Chart, ChartPoint, ChartRequest, CurveEnd, Regime};
use clap::Args;

/// `hopf-wheelset chart --parameter NAME --from A --to B [--points N] [--log] [--params F] [-p ...]`.
#[derive(Args, Debug, Clone)]
pub struct ChartArgs {
    /// The parameter the chart runs over: a real wheelset parameter (`p3`, `h3`, `p1`, `a`, `rho`,
    /// `sigma`, `k`, `mass`, `creep_coefficient`, the flange parameters, ...).
    #[arg(long, value_name = "NAME")]
    pub parameter: String,
    /// First value of the range, in the parameter's unit (`params` lists them).
    #[arg(long, allow_hyphen_values = true, value_name = "VALUE")]
    pub from: f64,
    /// Last value of the range, in the parameter's unit.
    #[arg(long, allow_hyphen_values = true, value_name = "VALUE")]
    pub to: f64,
    /// Number of sample values (2 to 1000, ends included).
    #[arg(long, default_value_t = 50)]
    pub points: usize,
    /// Logarithmic spacing of the samples (both ends > 0).
    #[arg(long)]
    pub log: bool,
    #[command(flatten)]
    pub common: Common,
}

impl ChartArgs {
    /// The library request of these arguments.
    pub fn request(&self) -> ChartRequest {
        ChartRequest {
            parameter: self.parameter.clone(),
            from: self.from,
            to: self.to,
            points: self.points,
            log: self.log,
        }
    }
}

/// Computes the chart of the configuration given by `--params`/`-p`; the error as text.
pub fn compute(common: &Common, request: &ChartRequest) -> Result<Chart, String> {
    let cfg = load_config(common.params.as_deref(), &common.set)?;
    let settings = chart::ChartSettings::from_branch(&cfg.branch);
    chart::compute_chart_with(&cfg.wheelset, request, &settings, &mut |_| {}, &|| false)
        .map_err(|e| e.to_string())
}

/// The `chart` command.
///
/// Returns `Ok(Some(why))` for a chart that ended before its last sample value (printed in
/// full; the caller exits with [`super::EXIT_INCOMPLETE`]).
pub fn run(a: &ChartArgs) -> Result<Option<String>, String> {
    // the numbers to the digits their errors support
    let c = compute(&a.common, &a.request())?.shown();
    if a.common.json {
        println!("{}", pretty_json(&c)?);
    } else if a.common.csv {
        print!("{}", csv(&c));
    } else {
        print!("{}", table(&c));
    }
    Ok(partial(&c))
}

/// `partial chart: k of n sample values (why)` for a chart that is not complete.
fn partial(c: &Chart) -> Option<String> {
    (!c.complete).then(|| {
        let why = if c.hopf_curve_end == CurveEnd::Cancelled {
            "cancelled".to_string()
        } else {
            format!("the Hopf curve ended {}", c.hopf_curve_end)
        };
        format!(
            "partial chart: {} of {} sample values ({why})",
            c.points.len(),
            c.request.points
        )
    })
}

fn regime_name(r: Regime) -> &'static str {
    match r {
        Regime::Supercritical => "supercritical",
        Regime::SubcriticalWithFold => "subcritical_with_fold",
        Regime::Subcritical => "subcritical",
        Regime::Degenerate => "degenerate",
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v}"))
}

/// The fold columns of a row (empty without a fold).
fn fold_csv(p: &ChartPoint) -> String {
    let Some(f) = &p.fold else {
        return ",".repeat(FOLD_COLUMNS.matches(',').count() - 1);
    };
    let mu: Vec<String> = f
        .multipliers
        .iter()
        .map(|m| format!("{:e}", m.norm()))
        .collect();
    format!(
        "{},{},{:e},{:e},{:e},{}",
        f.speed,
        f.period,
        f.lateral_amplitude_m,
        f.yaw_amplitude,
        f.flange_penetration_m,
        mu.join(",")
    )
}

/// The CSV header's fold columns (leading comma).
const FOLD_COLUMNS: &str = ",fold_speed_m_s,fold_period_s,fold_lateral_amplitude_m,fold_yaw_amplitude_rad,fold_flange_penetration_m,fold_multiplier_1_abs,fold_multiplier_2_abs,fold_multiplier_3_abs,fold_multiplier_4_abs";

fn row_csv(p: &ChartPoint) -> String {
    let (lo, hi) = p
        .bistable_range
        .map_or((None, None), |[a, b]| (Some(a), Some(b)));
    format!(
        "{:e},{},{},{:e},{},{},{},{}\n",
        p.parameter_value,
        p.linear_critical_speed,
        opt(p.nonlinear_critical_speed),
        p.first_lyapunov,
        regime_name(p.regime),
        opt(lo),
        opt(hi),
        fold_csv(p)
    )
}

/// The chart rows as CSV (speeds in m/s; the fold of cycles at the row: speed m/s, period s,
/// amplitudes m and rad, multiplier moduli), then the Bautin points and the fold curve's ends
/// as `#` comment lines.
pub fn csv(c: &Chart) -> String {
    let mut s = format!(
        "{},linear_critical_speed_m_s,nonlinear_critical_speed_m_s,first_lyapunov,regime,bistable_from_m_s,bistable_to_m_s{FOLD_COLUMNS}\n",
        c.request.parameter
    );
    for p in &c.points {
        s += &row_csv(p);
    }
    for b in &c.bautin_points {
        s += &format!(
            "# bautin {} = {:.12e}, V0 = {:.9} m/s, l2 = {:e}\n",
            c.request.parameter, b.parameter_value, b.critical_speed, b.second_lyapunov
        );
    }
    for e in &c.fold_curve_ends {
        s += &format!("# fold curve {e}\n");
    }
    s
}

/// The chart as a readable table.
pub fn table(c: &Chart) -> String {
    let name = &c.request.parameter;
    let unit = crate::config::spec(name).map_or("", |s| s.unit);
    let mut s = format!(
        "stability chart over {name} [{unit}] from {} to {} ({} points{})\n",
        c.request.from,
        c.request.to,
        c.request.points,
        if c.request.log { ", log" } else { "" }
    );
    s += &format!(
        "{:>14} {:>14} {:>14} {:>13} {:<22} {:<20} {:>10} {:>10}\n",
        name,
        "V0 (m/s)",
        "nonlinear",
        "l1",
        "regime",
        "bistable (m/s)",
        "fold T (s)",
        "fold y (mm)"
    );
    for p in &c.points {
        let bi = p
            .bistable_range
            .map_or("-".into(), |[a, b]| format!("{a:.4} to {b:.4}"));
        let (period, y) = p.fold.as_ref().map_or(("-".into(), "-".into()), |f| {
            (
                format!("{:.4}", f.period),
                format!("{:.3}", f.lateral_amplitude_m * 1e3),
            )
        });
        s += &format!(
            "{:>14.6e} {:>14.6} {:>14} {:>13.4e} {:<22} {bi:<20} {period:>10} {y:>10}\n",
            p.parameter_value,
            p.linear_critical_speed,
            p.nonlinear_critical_speed
                .map_or("-".into(), |v| format!("{v:.6}")),
            p.first_lyapunov,
            regime_name(p.regime)
        );
    }
    for b in &c.bautin_points {
        s += &format!(
            "Bautin point: {name} = {:.12e} (p3/h3 bound ratio there {:.7}), V0 = {:.6} m/s, l2 = {:.6e}\n",
            b.parameter_value, b.p3_bound_ratio, b.critical_speed, b.second_lyapunov
        );
    }
    s += &format!(
        "Hopf curve: {} points, ended {}\n",
        c.hopf_curve.len(),
        c.hopf_curve_end
    );
    s += &format!("fold curve: {} points\n", c.fold_curve.len());
    for e in &c.fold_curve_ends {
        s += &format!("fold curve {e}\n");
    }
    if let Some(p) = partial(c) {
        s += &p;
        s += "\n";
    }
    s
}

/// `plot --chart NAME --from A --to B [--points N] [--log]`: the stability chart figure instead
/// of the paper's figures.
#[derive(Args, Debug, Clone)]
pub struct PlotChartArgs {
    /// Draw the stability chart over this parameter (issue 12) instead of the paper's figures:
    /// `chart_<NAME>.png` (or .svg) in the output folder.
    #[arg(long, value_name = "NAME")]
    pub chart: Option<String>,
    /// With --chart: first value of the range (the parameter's unit).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "VALUE",
        requires = "chart"
    )]
    pub from: Option<f64>,
    /// With --chart: last value of the range.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "VALUE",
        requires = "chart"
    )]
    pub to: Option<f64>,
    /// With --chart: number of sample values (2 to 1000).
    #[arg(long, value_name = "N", requires = "chart")]
    pub points: Option<usize>,
    /// With --chart: logarithmic spacing and a log axis.
    #[arg(long, requires = "chart")]
    pub log: bool,
}

impl PlotChartArgs {
    /// The chart request, if `--chart` was given (then `--from` and `--to` are needed).
    pub fn request(&self) -> Result<Option<ChartRequest>, String> {
        let Some(parameter) = self.chart.clone() else {
            return Ok(None);
        };
        let (Some(from), Some(to)) = (self.from, self.to) else {
            return Err(format!("plot --chart {parameter} needs --from and --to"));
        };
        Ok(Some(ChartRequest {
            parameter,
            from,
            to,
            points: self.points.unwrap_or(50),
            log: self.log,
        }))
    }
}

/// The chart figure (and with `data` its CSV) into the folder `out`, `format` "png" or "svg".
pub fn run_plot(
    request: &ChartRequest,
    params: Option<&std::path::Path>,
    set: &[String],
    (out, format): (&std::path::Path, &str),
    force: bool,
    data: bool,
) -> Result<(), String> {
    let common = Common {
        params: params.map(|p| p.to_path_buf()),
        set: set.to_vec(),
        json: false,
        csv: false,
    };
    let c = compute(&common, request)?;
    std::fs::create_dir_all(out)
        .map_err(|e| format!("cannot create output folder {}: {e}", out.display()))?;
    let path = out.join(format!("chart_{}.{format}", request.parameter));
    let csv_path = out.join(format!("chart_{}.csv", request.parameter));
    for p in std::iter::once(&path).chain(data.then_some(&csv_path)) {
        if p.exists() && !force {
            return Err(format!(
                "{} exists; pass --force to replace existing files",
                p.display()
            ));
        }
    }
    let source = params.map_or("default parameters".into(), |p| p.display().to_string());
    let title = format!("stability chart over {}: {source}", request.parameter);
    crate::plot::chart::stability_chart(&c, &title, &path)?;
    println!("{}", path.display());
    if data {
        std::fs::write(&csv_path, csv(&c))
            .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?;
        println!("{}", csv_path.display());
    }
    Ok(())
}
