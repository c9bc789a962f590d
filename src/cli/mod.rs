//! The command-line front end (`hopf-wheelset`): the same computations as the ROS node, offline,
//! as tables, JSON or CSV. I/O only; every number comes from the numerical core.

use crate::branch::at_speed;
use crate::config::{BranchMethod, Config, PARAMS};
use crate::hopf::{self, HopfPoint};
use crate::params_file::{self, ParamValue};
use crate::periodic::orbit::OrbitSummary;
use crate::weber::{self, Branch, BranchPoint};
use crate::{continuation, figures, plot, simulate};
use clap::{Args, Parser, Subcommand};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

mod chart;
mod critical_speeds;
mod study;
mod study_slurm;
mod study_table;

/// Node name whose section of a parameter file the CLI reads.
pub const NODE_NAME: &str = "hopf_wheelset";

#[derive(Parser, Debug)]
#[command(
    name = "hopf-wheelset",
    version,
    about = "Hopf bifurcation (hunting) of a railway wheelset: critical speed, Weber's branch and the continued branch of periodic orbits with Floquet multipliers, the orbit at a speed, simulation, figures, and a ROS 2 node",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the ROS 2 node: `node [--allow-duplicate-name] [--ros-args -p NAME:=VALUE --params-file FILE -r __node:=NAME -r __ns:=/NS]` (it refuses to start if a node of its name is on the graph, unless `--allow-duplicate-name`).
    #[cfg(feature = "ros")]
    Node {
        /// `--ros-args …`, as for any ROS 2 node.
        #[arg(
            trailing_var_arg = true,
            allow_hyphen_values = true,
            value_name = "ROS_ARGS"
        )]
        args: Vec<String>,
    },
    /// The Hopf point: critical speed, frequency, eigenvalues, alpha', l1, criterion (64).
    Hopf(Common),
    /// The linear critical speed V0, the nonlinear one (the lowest speed with a stable hunting
    /// orbit: a located fold with a flange on a subcritical wheelset) and the bistable range
    /// between them, from the continued branch on the contact-resolving mesh, with the located
    /// folds and multiplier crossings (issue 11).
    CriticalSpeeds(Common),
    /// Stability chart (issue 12): the linear critical speed V0 (the Hopf curve, continued in the
    /// parameter), the nonlinear one and the regime at each sample value, and the Bautin points
    /// (l1 = 0) with their second Lyapunov coefficient.
    Chart(chart::ChartArgs),
    /// The branch of periodic orbits: Weber's algorithm (default, one row per epsilon) or
    /// continuation (Newton shooting + pseudo-arclength, with Floquet multipliers).
    Branch {
        #[command(flatten)]
        common: Common,
        /// `weber` or `continuation` (default: the `branch_method` parameter, 0 = weber).
        #[arg(long, value_parser = ["weber", "continuation"])]
        method: Option<String>,
    },
    /// The periodic orbit at a forward speed, solved exactly there (Newton shooting from the
    /// neighbouring points of the continued branch; several orbits past a fold), with Floquet
    /// multipliers and samples over one period (--csv: the samples, so it needs --samples N).
    Orbit {
        #[command(flatten)]
        common: Common,
        /// Forward speed V (m/s).
        #[arg(long, allow_hyphen_values = true)]
        speed: f64,
        /// Samples over one period: 0 (none) or 2 to 100000.
        #[arg(long, default_value_t = 0)]
        samples: usize,
    },
    /// Direct simulation at the `simulation_speed` (override with -p simulation_speed=…); CSV by
    /// default, or --json.
    Simulate(Common),
    /// Figures: the paper's Figures 1–7 for its six cases (or the given parameters), the
    /// Floquet multiplier against speed, and a time series below and above V0; with a flange
    /// (flange_stiffness > 0) also the bifurcation diagram of the flanged branch and, when it is
    /// bistable, the bistability simulation (PNG; e.g. --params params/flange_worn.yaml).
    Plot {
        /// ROS 2 parameter file; with it (or -p) only that parameter set is drawn.
        #[arg(long, value_name = "FILE")]
        params: Option<PathBuf>,
        /// Override one parameter, `name=value` (repeatable).
        #[arg(short = 'p', value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Output folder (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Picture format.
        #[arg(long, default_value = "png", value_parser = ["png", "svg"])]
        format: String,
        /// Replace existing files.
        #[arg(long)]
        force: bool,
        /// Also write each figure's data as CSV.
        #[arg(long)]
        data: bool,
        #[command(flatten)]
        chart: chart::PlotChartArgs,
    },
    /// Several cases at once (default: the paper's six), on every available core: the Hopf point and
    /// the continued branch of each, one summary row per case (`--json`: the full branches).
    Cases {
        /// ROS 2 parameter files, one case each (default: the paper's six cases, eq. 77).
        files: Vec<PathBuf>,
        /// Override one parameter in every case, `name=value` (repeatable).
        #[arg(short = 'p', value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Threads (0: every available core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// JSON on stdout: per case its label, Hopf point, continued branch and solver time.
        #[arg(long)]
        json: bool,
    },
    /// Stability studies (issue 23): the critical speeds over a grid of 1–3 parameters or a
    /// sample of parameter distributions, on every core, resumable, sharded for clusters; the
    /// table as Parquet with a summary.
    #[command(subcommand)]
    Study(StudyCommand),
    /// Print the parameters (names, units, values, meanings) after --params and -p (--json: the
    /// values only).
    Params {
        #[command(flatten)]
        common: Common,
        /// Print them as a ROS 2 parameter file instead.
        #[arg(long, conflicts_with_all = ["json", "csv"])]
        yaml: bool,
    },
}

/// The `study` subcommands.
#[derive(Subcommand, Debug)]
enum StudyCommand {
    /// Run a study (or one shard of it) into a folder; a folder of the same study resumes.
    Run(study::RunArgs),
    /// Merge the folders of every shard of one study into one folder: the same table, byte
    /// for byte, as a single run.
    Merge {
        /// The shards' folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged study's folder (new, or empty).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Write a Slurm array job of N shards and a merge job depending on it (DIR/slurm/:
    /// array.sbatch, merge.sbatch, submit.sh; shards in DIR/shards/I, the result in
    /// DIR/result); --jobs sets each task's cores.
    Slurm {
        #[command(flatten)]
        run: study::RunArgs,
        /// Array tasks (shards).
        #[arg(long, value_name = "N")]
        shards: usize,
    },
}

/// Runs a `study` subcommand.
fn run_study_command(cmd: StudyCommand) -> Result<(), String> {
    match cmd {
        StudyCommand::Run(a) => study::run_study(&a),
        StudyCommand::Merge { dirs, out } => study::merge(&dirs, &out),
        StudyCommand::Slurm { run, shards } => {
            let dir = study_slurm::write_scripts(&run, shards)?;
            println!(
                "wrote {0}/array.sbatch, {0}/merge.sbatch and {0}/submit.sh (run it to submit both)",
                dir.display()
            );
            Ok(())
        }
    }
}

#[derive(Args, Debug, Clone)]
struct Common {
    /// ROS 2 parameter file (`hopf_wheelset:` or `/**:` with `ros__parameters:`).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Override one parameter, `name=value` (repeatable; applied after --params).
    #[arg(short = 'p', value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// JSON on stdout.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// CSV on stdout.
    #[arg(long)]
    csv: bool,
}

/// Builds the configuration from defaults, an optional parameter file and `name=value`
/// overrides, then validates the whole set. Notes and warnings go to stderr.
pub fn load_config(file: Option<&std::path::Path>, sets: &[String]) -> Result<Config, String> {
    let mut b = params_file::Builder::default();
    if let Some(path) = file {
        let shown = path.display().to_string();
        let source = format!("parameter file {shown}");
        b.from_file(&shown);
        let sections = params_file::load_sections(path).map_err(|e| e.to_string())?;
        let vals = file_section(&shown, sections);
        // a `ros2 param dump` of the node carries `use_sim_time`, which the node skips too
        let mut unknown = Vec::new();
        for (n, v) in &vals {
            let r = if n == params_file::USE_SIM_TIME {
                params_file::check_use_sim_time(v)
            } else {
                b.apply(n, v, &source)
            };
            match r {
                Err(params_file::ParamsFileError::Unknown(_)) => unknown.push(n.as_str()),
                other => other.map_err(|e| format!("{source}: {e}"))?,
            }
        }
        match unknown.as_slice() {
            [] => {}
            [one] => {
                return Err(format!(
                    "{source}: {}",
                    params_file::ParamsFileError::Unknown(one.to_string())
                ))
            }
            many => {
                return Err(format!(
                    "{source}: {} unknown parameters: {} (known: {})",
                    many.len(),
                    params_file::summarise(many),
                    PARAMS.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
                ))
            }
        }
    }
    for s in sets {
        let (n, v) = s
            .split_once(":=")
            .or_else(|| s.split_once('='))
            .ok_or_else(|| format!("-p {s}: expected NAME=VALUE"))?;
        let (n, val) = (n.trim(), ParamValue::parse_scalar(v.trim()));
        let source = format!("-p {s}");
        if n == params_file::USE_SIM_TIME {
            params_file::check_use_sim_time(&val).map_err(|e| format!("{source}: {e}"))?;
            continue;
        }
        b.apply(n, &val, &source)
            .map_err(|e| format!("{source}: {e}"))?;
    }
    b.finish().map_err(|e| e.to_string())
}

/// The parameters of a file for the CLI: the sections addressed to `hopf_wheelset` (its name,
/// `/**`), as `hopf-wheelset node --params-file` reads them (rcl's rule). A file with none is
/// not applied, with a warning naming its keys and how to use it, as the node warns: the CLI
/// never computes with values the node would not take from the same file (before issue 24 it
/// used a file's only, foreign section).
fn file_section(shown: &str, sections: Vec<params_file::Section>) -> Vec<(String, ParamValue)> {
    let keys: Vec<String> = sections.iter().map(|s| s.key.clone()).collect();
    let ours: Vec<_> = sections
        .into_iter()
        .filter(|s| params_file::key_matches(&s.key, "/", NODE_NAME))
        .collect();
    if ours.is_empty() {
        eprintln!(
            "warning: parameter file {shown}: no section for `{NODE_NAME}` or `/**`, only for {}; nothing applied, so the defaults apply (the node ignores it too; key the section `/**:` or `{NODE_NAME}:` to use it)",
            params_file::summarise(&keys)
        );
    }
    ours.into_iter().flat_map(|s| s.params).collect()
}

/// Restores the default SIGPIPE action so that `hopf-wheelset … | head` ends quietly like
/// other Unix tools instead of panicking on a closed pipe (Rust ignores SIGPIPE by default).
fn default_sigpipe() {
    #[cfg(target_os = "linux")]
    {
        extern "C" {
            fn signal(signum: i32, handler: usize) -> usize;
        }
        const SIGPIPE: i32 = 13;
        const SIG_DFL: usize = 0;
        // SAFETY: signal(2) with SIG_DFL installs no Rust code as a handler; called once at
        // start-up before any thread exists.
        unsafe {
            signal(SIGPIPE, SIG_DFL);
        }
    }
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}

/// Exit status of a refused input (arguments, parameters, files, names): every command's,
/// the node's too (docs/ros.md lists the node's others).
pub const EXIT_INPUT: u8 = 2;

/// Exit status of a computation that ended before it was complete (a chart whose Hopf curve
/// ended before the range's last value): what was computed is printed first.
pub const EXIT_INCOMPLETE: u8 = 1;

/// Why a command failed, and the exit status that says so.
struct Failure {
    message: String,
    code: u8,
}

impl From<String> for Failure {
    fn from(message: String) -> Self {
        Failure {
            message,
            code: EXIT_INPUT,
        }
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        #[cfg(feature = "ros")]
        Command::Node { args } => crate::ros::run_node(&args)?,
        Command::CriticalSpeeds(c) => {
            critical_speeds::run(&load_config(c.params.as_deref(), &c.set)?, c.json)?
        }
        Command::Hopf(c) => run_hopf(&c)?,
        Command::Chart(a) => {
            if let Some(message) = chart::run(&a)? {
                return Err(Failure {
                    message,
                    code: EXIT_INCOMPLETE,
                });
            }
        }
        Command::Branch { common, method } => run_branch(&common, method.as_deref())?,
        Command::Cases {
            files,
            set,
            threads,
            json,
        } => run_cases(&files, &set, threads, json)?,
        Command::Orbit {
            common,
            speed,
            samples,
        } => run_orbit(&common, speed, samples)?,
        Command::Simulate(c) => run_simulate(&c)?,
        Command::Plot {
            params,
            set,
            out,
            format,
            force,
            data,
            chart: ch,
        } => match ch.request()? {
            Some(req) => {
                chart::run_plot(&req, params.as_deref(), &set, (&out, &format), force, data)?
            }
            None => run_plot(params.as_deref(), &set, &out, &format, force, data)?,
        },
        Command::Params { common, yaml } => run_params(&common, yaml)?,
        Command::Study(cmd) => run_study_command(cmd)?,
    }
    Ok(())
}

#[cfg(feature = "ros")]
impl From<crate::ros::node::NodeError> for Failure {
    fn from(e: crate::ros::node::NodeError) -> Self {
        Failure {
            message: e.message,
            code: e.code,
        }
    }
}

/// Pretty JSON of `v`, the error as text.
fn pretty_json<T: serde::Serialize + ?Sized>(v: &T) -> Result<String, String> {
    serde_json::to_string_pretty(v).map_err(|e| e.to_string())
}

/// The `hopf` command: the Hopf point as a table, CSV or JSON.
fn run_hopf(c: &Common) -> Result<(), String> {
    let cfg = load_config(c.params.as_deref(), &c.set)?;
    let h = hopf::analyse(&cfg.wheelset).map_err(|e| e.to_string())?;
    if c.json {
        println!("{}", pretty_json(&h)?);
    } else if c.csv {
        print!("{}", hopf_csv(&h));
    } else {
        print!("{}", hopf_table(&cfg, &h));
    }
    Ok(())
}

/// The `branch` command: Weber's branch or the continued one (`method`, else the
/// `branch_method` parameter).
fn run_branch(c: &Common, method: Option<&str>) -> Result<(), String> {
    let mut cfg = load_config(c.params.as_deref(), &c.set)?;
    if let Some(m) = method {
        cfg.branch.branch_method = if m == "continuation" {
            BranchMethod::Continuation
        } else {
            BranchMethod::Weber
        };
    }
    let h = hopf::analyse(&cfg.wheelset).map_err(|e| e.to_string())?;
    if cfg.branch.branch_method == BranchMethod::Continuation {
        run_continuation(&cfg, &h, c)
    } else {
        run_weber(&cfg, &h, c)
    }
}

/// Weber's branch with a progress bar on a terminal's stderr, as a table, CSV or JSON.
fn run_weber(cfg: &Config, h: &HopfPoint, c: &Common) -> Result<(), String> {
    let n = cfg.branch.epsilon_points;
    let show = std::io::stderr().is_terminal();
    let mut done = 0usize;
    let observer = crate::control::observe(|pt: &BranchPoint| {
        done += 1;
        if show {
            progress(done, n, pt);
        }
    });
    let branch =
        weber::sweep(&cfg.wheelset, h, &cfg.branch, observer).map_err(|e| e.to_string())?;
    if show {
        eprint!("\r\x1b[2K");
    }
    if c.json {
        println!("{}", branch_json(&branch));
    } else if c.csv {
        print!("{}", branch_csv(&branch.points));
    } else {
        print!("{}", branch_table(&branch));
    }
    // the table ends with it already; JSON (`stopped`) and CSV also get it on stderr
    if let Some(stop) = branch.stopped.as_ref().filter(|_| c.json || c.csv) {
        eprintln!("note: {stop}");
    }
    Ok(())
}

/// The `orbit` command: the orbits at `speed` (m/s) solved on the continued branch, with
/// `samples` points over one period.
fn run_orbit(c: &Common, speed: f64, samples: usize) -> Result<(), String> {
    if c.csv && samples == 0 {
        return Err(
            "orbit --csv writes the samples over one period: give --samples N (2 to 100000), or use --json or the table for the numbers"
                .into(),
        );
    }
    let cfg = load_config(c.params.as_deref(), &c.set)?;
    let h = hopf::analyse(&cfg.wheelset).map_err(|e| e.to_string())?;
    at_speed::check_request(&h, speed, samples).map_err(|e| e.to_string())?;
    let br = continuation::continued_branch(&cfg, &h, ()).map_err(|e| e.to_string())?;
    let orbits = at_speed::orbits_at_speed(&br, speed, samples).map_err(|e| e.to_string())?;
    if c.json {
        let v = serde_json::json!({"config": &br.config, "hopf": &br.hopf, "orbits": &orbits});
        println!("{}", pretty_json(&v)?);
    } else if c.csv {
        print_orbit_samples(&orbits);
    } else {
        print_orbit_table(&orbits);
    }
    Ok(())
}

/// CSV of the samples of every orbit, numbered from 0.
fn print_orbit_samples(orbits: &[crate::orbit::Orbit]) {
    println!("orbit,t_s,z,z_dot_per_s,theta_rad,theta_dot_rad_per_s");
    for (k, o) in orbits.iter().enumerate() {
        for s in &o.samples {
            println!(
                "{k},{},{:e},{:e},{:e},{:e}",
                s.t, s.z, s.z_dot, s.theta, s.theta_dot
            );
        }
    }
}

/// Three lines per orbit: speed and period, amplitudes, Floquet multiplier.
fn print_orbit_table(orbits: &[crate::orbit::Orbit]) {
    for o in orbits {
        println!(
            "orbit at V = {} m/s (V/V0 = {:.6}): Gamma = {:.6} 1/s, T = {:.9} s, eps = {:.6}",
            o.speed,
            1.0 / o.gamma_ratio,
            o.gamma,
            o.period,
            o.epsilon
        );
        println!(
            "  max|z| = {:.9e}  max|dz/dt| = {:.9e} 1/s  max|theta| = {:.9e} rad  max|dtheta/dt| = {:.9e} rad/s",
            o.lateral_amplitude, o.lateral_velocity_amplitude, o.yaw_amplitude, o.yaw_rate_amplitude
        );
        println!(
            "  Floquet multiplier {:.9} {:+.3e} i  -> {}   (Newton {} it., closure {:.1e})",
            o.floquet_multiplier.re,
            o.floquet_multiplier.im,
            if o.stable { "stable" } else { "unstable" },
            o.iterations,
            o.residual
        );
    }
}

/// The `simulate` command: the time series as CSV (with a `#` header line) or JSON.
fn run_simulate(c: &Common) -> Result<(), String> {
    let cfg = load_config(c.params.as_deref(), &c.set)?;
    let ts = simulate::simulate(&cfg, ()).map_err(|e| e.to_string())?;
    if c.json {
        println!("{}", pretty_json(&ts)?);
    } else {
        println!("# speed = {} m/s, Gamma = {:.6} 1/s", ts.speed, ts.gamma);
        println!("t_s,z,z_dot_per_s,theta_rad,theta_dot_rad_per_s");
        for s in &ts.samples {
            println!(
                "{},{:e},{:e},{:e},{:e}",
                s.t, s.z, s.z_dot, s.theta, s.theta_dot
            );
        }
    }
    Ok(())
}

/// The `plot` command: the paper's six cases (or the one given set) drawn into `out`, the
/// written paths on stdout.
fn run_plot(
    params: Option<&std::path::Path>,
    set: &[String],
    out: &std::path::Path,
    format: &str,
    force: bool,
    data: bool,
) -> Result<(), String> {
    let cfg = load_config(params, set)?;
    let cases = if params.is_none() && set.is_empty() {
        figures::paper_cases(&cfg)
    } else {
        vec![figures::Case {
            label: format!(
                "h3 = {} h1, p3 = {} p1",
                cfg.wheelset.h3 / cfg.wheelset.h1,
                cfg.wheelset.p3 / cfg.wheelset.p1
            ),
            config: cfg,
        }]
    };
    let figs = figures::compute(&cases).map_err(|e| e.to_string())?;
    let fmt = if format == "svg" {
        plot::Format::Svg
    } else {
        plot::Format::Png
    };
    // the flange figures first: their refusal of existing files comes before anything is written
    let flanged = flange_figures(params, &cfg, out, force)?;
    for p in plot::write_all(&figs, out, fmt, force, data)? {
        println!("{}", p.display());
    }
    for p in flanged {
        println!("{}", p.display());
    }
    Ok(())
}

/// With a flange (`flange_stiffness > 0`): the issue-11 figures of the parameter set
/// (computed by [`crate::figures::flange::compute`], drawn by [`crate::plot::flange`], PNG whatever `--format`), named after the parameter
/// file without its `flange_` prefix (`params/flange_worn.yaml` → `flange_bifurcation_worn.png`,
/// and `flange_bistability_worn.png` when the set is bistable), `flanged` without a file.
fn flange_figures(
    params: Option<&std::path::Path>,
    cfg: &Config,
    out: &std::path::Path,
    force: bool,
) -> Result<Vec<PathBuf>, String> {
    if cfg.wheelset.flange_stiffness <= 0.0 {
        return Ok(Vec::new());
    }
    let stem = params
        .and_then(|p| p.file_stem())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "flanged".into());
    let name = stem.strip_prefix("flange_").unwrap_or(&stem).to_string();
    if !force {
        for f in ["flange_bifurcation", "flange_bistability"] {
            let p = out.join(format!("{f}_{name}.png"));
            if p.exists() {
                return Err(format!(
                    "{} exists; pass --force to replace existing files",
                    p.display()
                ));
            }
        }
    }
    let figs = figures::flange::compute(&[(name.as_str(), cfg.wheelset)], &cfg.branch)
        .map_err(|e| e.to_string())?;
    plot::flange::write_figures(&figs, out)
}

/// The `params` command: the parameters as a table, CSV, JSON or a ROS 2 parameter file.
fn run_params(common: &Common, yaml: bool) -> Result<(), String> {
    let cfg = load_config(common.params.as_deref(), &common.set)?;
    if yaml {
        print!("{}", params_file::to_ros_yaml(&cfg, "/**"));
    } else if common.json {
        println!("{}", pretty_json(&cfg)?);
    } else if common.csv {
        println!("name,value,unit");
        for p in PARAMS {
            println!(
                "{},{},{}",
                p.name,
                cfg.get(p.name).unwrap_or(f64::NAN),
                p.unit
            );
        }
    } else {
        print_params_table(&cfg);
    }
    Ok(())
}

/// Name, value, unit, meaning and rule of every parameter, then the whole-set rules.
fn print_params_table(cfg: &Config) {
    println!(
        "{:<22} {:>14}  {:<6} meaning; rule",
        "name", "value", "unit"
    );
    for p in PARAMS {
        println!(
            "{:<22} {:>14}  {:<6} {}; {}",
            p.name,
            cfg.get(p.name).map(|v| format!("{v}")).unwrap_or_default(),
            p.unit,
            p.description,
            p.rule.describe(p.unit)
        );
    }
    println!("whole-set rules:");
    for r in crate::config::SET_RULES {
        println!("  {}: {}", r.tag(), r.summary());
    }
}

/// A solved case: its continued branch and the solver time (s), or the error as text.
type CaseResult = Result<(continuation::ContinuationBranch, f64), String>;

/// The `cases` command: every case's Hopf point and continued branch, in parallel.
fn run_cases(files: &[PathBuf], sets: &[String], threads: usize, json: bool) -> Result<(), String> {
    let cases = load_cases(files, sets)?;
    let start = std::time::Instant::now();
    let results = crate::parallel::map(&cases, threads, solve_case);
    let wall = start.elapsed().as_secs_f64();
    if json {
        print_cases_json(&cases, &results)?;
    } else {
        print_cases_table(&cases, &results);
        let cpu: f64 = results.iter().flatten().map(|(_, s)| s).sum();
        println!(
            "{} cases in {:.1} ms on {} thread(s) ({:.1} ms of solver time in all)",
            cases.len(),
            wall * 1e3,
            if threads == 0 {
                crate::parallel::free_cores()
            } else {
                threads
            }
            .min(cases.len()),
            cpu * 1e3
        );
    }
    match results.iter().find_map(|r| r.as_ref().err()) {
        Some(e) => Err(e.clone()),
        None => Ok(()),
    }
}

/// The cases: one per parameter file (labelled by its path), else the paper's six; `sets`
/// apply to each.
fn load_cases(files: &[PathBuf], sets: &[String]) -> Result<Vec<figures::Case>, String> {
    if files.is_empty() {
        return Ok(figures::paper_cases(&load_config(None, sets)?));
    }
    files
        .iter()
        .map(|f| {
            Ok(figures::Case {
                label: f.display().to_string(),
                config: load_config(Some(f), sets)?,
            })
        })
        .collect()
}

/// The Hopf point and continued branch of one case, timed.
fn solve_case(case: &figures::Case) -> CaseResult {
    let t = std::time::Instant::now();
    let h = hopf::analyse(&case.config.wheelset).map_err(|e| e.to_string())?;
    let b = continuation::continued_branch(&case.config, &h, ()).map_err(|e| e.to_string())?;
    Ok((b, t.elapsed().as_secs_f64()))
}

/// Per case its label with the Hopf point, branch and solver time, or the error.
fn print_cases_json(cases: &[figures::Case], results: &[CaseResult]) -> Result<(), String> {
    let v: Vec<serde_json::Value> = cases
        .iter()
        .zip(results)
        .map(|(c, r)| match r {
            Ok((b, secs)) => serde_json::json!({
                "label": c.label, "hopf": b.hopf, "branch": b, "solver_time_s": secs
            }),
            Err(e) => serde_json::json!({"label": c.label, "error": e}),
        })
        .collect();
    println!("{}", pretty_json(&v)?);
    Ok(())
}

/// One summary row per case (or its error) under a header.
fn print_cases_table(cases: &[figures::Case], results: &[CaseResult]) {
    println!(
        "{:<28} {:>10} {:>8} {:>6} {:>7} {:>10} {:>7} {:>8} {:>9}",
        "case", "V0 (m/s)", "T0 (s)", "points", "V/V0", "max|z|", "stable", "special", "time (ms)"
    );
    for (c, r) in cases.iter().zip(results) {
        match r {
            Ok((b, secs)) => {
                let last = b.points.last();
                println!(
                    "{:<28} {:>10.6} {:>8.4} {:>6} {:>7.4} {:>10.6} {:>7} {:>8} {:>9.1}",
                    c.label,
                    b.hopf.critical_speed,
                    b.hopf.period0,
                    b.points.len(),
                    last.map_or(f64::NAN, |p| p.speed / b.hopf.critical_speed),
                    last.map_or(f64::NAN, |p| p.lateral_amplitude),
                    if b.points.iter().all(|p| p.stable) {
                        "all"
                    } else {
                        "not all"
                    },
                    b.special_points.len(),
                    secs * 1e3
                );
            }
            Err(e) => println!("{:<28} error: {e}", c.label),
        }
    }
}

/// The continued branch with its progress on a terminal's stderr, as a table, CSV or JSON.
fn run_continuation(cfg: &Config, h: &HopfPoint, c: &Common) -> Result<(), String> {
    let show = std::io::stderr().is_terminal();
    let vmax = cfg.branch.max_speed_ratio * h.critical_speed;
    let observer = crate::control::observe(|pt: &continuation::ContinuationPoint| {
        if show {
            eprint!(
                "\r[continuation] V = {:.4} m/s of {:.4}, max|z| = {:.4}   ",
                pt.speed, vmax, pt.lateral_amplitude
            );
            let _ = std::io::stderr().flush();
        }
    });
    let br = continuation::continued_branch(cfg, h, observer).map_err(|e| e.to_string())?;
    if show {
        eprint!("\r\x1b[2K");
    }
    if c.json {
        println!("{}", pretty_json(&br)?);
    } else if c.csv {
        print!("{}", continuation_csv(&br));
    } else {
        print_continuation_table(h, &br);
    }
    Ok(())
}

/// CSV of the continued branch's points with the JSON keys as the header.
fn continuation_csv(br: &continuation::ContinuationBranch) -> String {
    let points = br.points.iter().map(|p| CsvPoint {
        orbit: &p.orbit,
        mu: p.mu,
        converged: p.converged,
        contraction_rate: None,
    });
    branch_points_csv(points, false)
}

/// A summary line, one row per point, then the special points.
fn print_continuation_table(h: &HopfPoint, br: &continuation::ContinuationBranch) {
    println!(
        "Continued branch: V0 = {:.4} m/s, {} points, {} steps tried, {} Newton iterations, end: {}",
        h.critical_speed,
        br.points.len(),
        br.steps_tried,
        br.newton_iterations,
        br.end
    );
    println!(
        "{:>9} {:>9} {:>9} {:>11} {:>11} {:>11} {:>11} {:>14} {:>7}",
        "V m/s", "V/V0", "T s", "max|z|", "max|dz|", "max|th|", "max|dth|", "multiplier", "stable"
    );
    for p in &br.points {
        println!(
            "{:>9.5} {:>9.5} {:>9.5} {:>11.5e} {:>11.5e} {:>11.5e} {:>11.5e} {:>14.9} {:>7}",
            p.speed,
            1.0 / p.gamma_ratio,
            p.period,
            p.lateral_amplitude,
            p.lateral_velocity_amplitude,
            p.yaw_amplitude,
            p.yaw_rate_amplitude,
            p.floquet_multiplier.re,
            p.stable
        );
    }
    for sp in &br.special_points {
        println!(
            "special point: {} at V = {} m/s, max|z| = {:.5} (stable after: {})",
            sp.kind,
            sp.speed.text(),
            sp.orbit.lateral_amplitude,
            sp.stable_after
        );
    }
    for d in &br.discarded {
        println!(
            "not a special point: a {} sign change before point {} ({})",
            d.kind, d.index, d.reason
        );
    }
}

fn progress(done: usize, n: usize, pt: &BranchPoint) {
    let width = 30;
    let filled = (done * width) / n.max(1);
    eprint!(
        "\r[{}{}] {done}/{n}  eps = {:.4}  V = {:.4} m/s",
        "#".repeat(filled),
        " ".repeat(width - filled),
        pt.epsilon,
        pt.speed
    );
    let _ = std::io::stderr().flush();
}

/// `{"hopf": {…}, "points": [ … ], "stopped": …}`.
pub fn branch_json(b: &Branch) -> String {
    serde_json::to_string_pretty(b).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

fn hopf_table(cfg: &Config, h: &HopfPoint) -> String {
    let cf = hopf::ClosedForms::new(&cfg.wheelset);
    let mut s = String::new();
    s += "Hopf point of the wheelset (numeric eigen-analysis; closed forms of the paper beside)\n";
    s += &format!(
        "  {:<34} {:>18}  {:>18}\n",
        "quantity", "numeric", "closed form"
    );
    let row = |s: &mut String, name: &str, a: f64, b: Option<f64>| {
        *s += &format!(
            "  {:<34} {:>18.10e}  {:>18}\n",
            name,
            a,
            b.map(|v| format!("{v:.10e}")).unwrap_or_default()
        );
    };
    row(&mut s, "Gamma0 (1/s)", h.gamma0, Some(cf.gamma0));
    row(&mut s, "beta (rad/s)", h.beta, Some(cf.beta));
    row(&mut s, "T0 = 2 pi/beta (s)", h.period0, None);
    row(&mut s, "V0 critical speed (m/s)", h.critical_speed, None);
    row(&mut s, "alpha' (59)", h.alpha_prime, Some(cf.alpha_prime));
    row(&mut s, "beta'", h.beta_prime, Some(cf.beta_prime));
    row(&mut s, "c1 (62)", h.c1, Some(cf.c1));
    row(
        &mut s,
        "criterion (64), > 0 stable",
        h.criterion_64,
        Some(cf.criterion_64(&cfg.wheelset)),
    );
    row(
        &mut s,
        "first Lyapunov coefficient l1",
        h.first_lyapunov,
        None,
    );
    s += &format!(
        "  {:<34} {}\n",
        "bound (76)",
        format_args!(
            "p3 {} {:.2} h3",
            if h.p3_bound_upper { "<" } else { ">" },
            h.p3_bound_ratio
        )
    );
    s += &format!(
        "  {:<34} {}\n",
        "bifurcation",
        if h.supercritical {
            "supercritical (stable orbits above V0)"
        } else {
            "subcritical (unstable orbits below V0)"
        }
    );
    s += "  eigenvalues of A0 (1/s):\n";
    for e in &h.eigenvalues {
        s += &format!("    {:>+.10e} {:>+.10e} i\n", e.re, e.im);
    }
    s
}

fn hopf_csv(h: &HopfPoint) -> String {
    format!(
        "gamma0,beta,period0,critical_speed,alpha_prime,beta_prime,c1,criterion_64,first_lyapunov,supercritical\n{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}\n",
        h.gamma0, h.beta, h.period0, h.critical_speed, h.alpha_prime, h.beta_prime, h.c1,
        h.criterion_64, h.first_lyapunov, h.supercritical
    )
}

/// A point of either branch as the branch CSVs write it.
struct CsvPoint<'a> {
    orbit: &'a OrbitSummary,
    /// `μ = Γ − Γ0` (s⁻¹).
    mu: f64,
    converged: bool,
    /// Weber's contraction rate; `None` on the continued branch, whose CSV has no such column.
    contraction_rate: Option<f64>,
}

/// The one column that only Weber's branch CSV has (after `residual`).
const CONTRACTION_RATE: &str = "contraction_rate";

/// A CSV column: its name and how its cell is written.
type CsvColumn = (&'static str, fn(&CsvPoint) -> String);

/// The columns of the branch CSVs (`branch --csv`, with or without `--method continuation`), in
/// order, named as the JSON keys, each with how its cell is written (numbers in `{:e}`).
const BRANCH_CSV_COLUMNS: [CsvColumn; 17] = [
    ("epsilon", |p| format!("{:e}", p.orbit.epsilon)),
    ("mu", |p| format!("{:e}", p.mu)),
    ("gamma", |p| format!("{:e}", p.orbit.gamma)),
    ("gamma_ratio", |p| format!("{:e}", p.orbit.gamma_ratio)),
    ("speed", |p| format!("{:e}", p.orbit.speed)),
    ("period", |p| format!("{:e}", p.orbit.period)),
    ("lateral_amplitude", |p| {
        format!("{:e}", p.orbit.lateral_amplitude)
    }),
    ("lateral_velocity_amplitude", |p| {
        format!("{:e}", p.orbit.lateral_velocity_amplitude)
    }),
    ("yaw_amplitude", |p| format!("{:e}", p.orbit.yaw_amplitude)),
    ("yaw_rate_amplitude", |p| {
        format!("{:e}", p.orbit.yaw_rate_amplitude)
    }),
    ("iterations", |p| p.orbit.iterations.to_string()),
    ("converged", |p| p.converged.to_string()),
    ("residual", |p| format!("{:e}", p.orbit.residual)),
    (CONTRACTION_RATE, |p| {
        format!("{:e}", p.contraction_rate.unwrap_or(f64::NAN))
    }),
    ("floquet_multiplier_re", |p| {
        format!("{:e}", p.orbit.floquet_multiplier.re)
    }),
    ("floquet_multiplier_im", |p| {
        format!("{:e}", p.orbit.floquet_multiplier.im)
    }),
    ("stable", |p| p.orbit.stable.to_string()),
];

/// A branch CSV: the header line, then one line per point; `contraction_rate` only if
/// `with_contraction_rate` (Weber's branch).
fn branch_points_csv<'a>(
    points: impl Iterator<Item = CsvPoint<'a>>,
    with_contraction_rate: bool,
) -> String {
    let columns: Vec<_> = BRANCH_CSV_COLUMNS
        .iter()
        .filter(|(name, _)| with_contraction_rate || *name != CONTRACTION_RATE)
        .collect();
    let line = |cells: Vec<String>| cells.join(",") + "\n";
    let mut s = line(columns.iter().map(|(name, _)| name.to_string()).collect());
    for p in points {
        s += &line(columns.iter().map(|(_, cell)| cell(&p)).collect());
    }
    s
}

/// CSV of branch points with the JSON keys as the header.
pub fn branch_csv(points: &[BranchPoint]) -> String {
    let points = points.iter().map(|p| CsvPoint {
        orbit: &p.orbit,
        mu: p.mu,
        converged: p.converged,
        contraction_rate: Some(p.contraction_rate),
    });
    branch_points_csv(points, true)
}

fn branch_table(b: &Branch) -> String {
    let h = &b.hopf;
    let mut s = format!(
        "Weber's branch: Gamma0 = {:.4} 1/s, V0 = {:.4} m/s, T0 = {:.4} s, l1 = {:.4e} ({})\n",
        h.gamma0,
        h.critical_speed,
        h.period0,
        h.first_lyapunov,
        if h.supercritical {
            "supercritical"
        } else {
            "subcritical"
        }
    );
    s += &format!(
        "{:>8} {:>12} {:>9} {:>9} {:>9} {:>10} {:>10} {:>10} {:>10} {:>5} {:>6} {:>9} {:>12} {:>6}\n",
        "eps",
        "mu 1/s",
        "G/G0",
        "V m/s",
        "T s",
        "max|z|",
        "max|dz|",
        "max|th|",
        "max|dth|",
        "iter",
        "rate",
        "resid",
        "|multiplier|",
        "stable"
    );
    for p in &b.points {
        s += &format!(
            "{:>8.4} {:>12.4} {:>9.6} {:>9.5} {:>9.5} {:>10.4e} {:>10.4e} {:>10.4e} {:>10.4e} {:>5} {:>6.3} {:>9.1e} {:>12.9} {:>6}\n",
            p.epsilon, p.mu, p.gamma_ratio, p.speed, p.period, p.lateral_amplitude,
            p.lateral_velocity_amplitude, p.yaw_amplitude, p.yaw_rate_amplitude, p.iterations,
            p.contraction_rate, p.residual, p.floquet_multiplier.norm(), p.stable
        );
    }
    if let Some(stop) = &b.stopped {
        s += &format!("{stop}\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    /// Checks a branch CSV against the points' JSON: the header is `want_header`, every column is
    /// a JSON key of the point (`floquet_multiplier_re`/`_im` the multiplier's parts, 0 for the
    /// imaginary part of a real one), and every
    /// cell is that value exactly (`{:e}` prints the shortest digits that read back to the same
    /// f64).
    fn check_csv(csv: &str, points: &[Value], want_header: &str) {
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some(want_header));
        let names: Vec<&str> = want_header.split(',').collect();
        let mut rows = 0;
        for (line, point) in lines.zip(points) {
            rows += 1;
            for (name, cell) in names.iter().zip(line.split(',')) {
                // the multiplier is a number in JSON when it is real, else {"re", "im"}
                let value = match name.strip_prefix("floquet_multiplier_") {
                    Some(part) => match &point["floquet_multiplier"] {
                        real @ Value::Number(_) if part == "re" => real.clone(),
                        Value::Number(_) => Value::from(0.0),
                        complex => complex[part].clone(),
                    },
                    None => point[*name].clone(),
                };
                match &value {
                    Value::Number(n) => {
                        let want = n.as_f64().unwrap();
                        assert_eq!(cell.parse::<f64>().unwrap(), want, "{name}: {cell}");
                    }
                    Value::Bool(b) => assert_eq!(cell, b.to_string(), "{name}"),
                    other => panic!("{name}: not a number or a boolean in the JSON: {other}"),
                }
            }
        }
        assert_eq!(
            (rows, csv.lines().count()),
            (points.len(), points.len() + 1)
        );
    }

    const COMMON: [&str; 2] = [
        "epsilon,mu,gamma,gamma_ratio,speed,period,lateral_amplitude,lateral_velocity_amplitude,yaw_amplitude,yaw_rate_amplitude,iterations,converged,residual",
        "floquet_multiplier_re,floquet_multiplier_im,stable",
    ];

    /// Both branch CSVs write the one column list, Weber's with `contraction_rate` after
    /// `residual`, each cell the point's JSON value.
    #[test]
    fn branch_csvs_share_their_columns_with_the_json() {
        let cfg = Config::default();
        let h = hopf::analyse(&cfg.wheelset).unwrap();
        let weber = weber::sweep(&cfg.wheelset, &h, &cfg.branch, ()).unwrap();
        let json: Value = serde_json::from_str(&branch_json(&weber)).unwrap();
        let header = format!("{},contraction_rate,{}", COMMON[0], COMMON[1]);
        check_csv(
            &branch_csv(&weber.points),
            json["points"].as_array().unwrap(),
            &header,
        );
        let cont = continuation::continued_branch(&cfg, &h, ()).unwrap();
        let json: Value = serde_json::to_value(&cont).unwrap();
        check_csv(
            &continuation_csv(&cont),
            json["points"].as_array().unwrap(),
            &COMMON.join(","),
        );
        // an empty branch still has its header
        assert_eq!(branch_csv(&[]), header + "\n");
    }
}
