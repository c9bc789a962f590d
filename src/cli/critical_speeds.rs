//! The `critical-speeds` command (issue 11): the flanged branch's critical speeds, its located
//! special points and why it ended, as text or JSON. Text only here; the numbers come from
//! [`crate::branch::flange`].

use crate::branch::flange::{critical_branch, FlangeBranch};
use crate::config::Config;
use crate::engine::accuracy::{self, Estimate};

/// The `critical-speeds` command's output for `cfg` (text, or JSON with `json`): the Hopf point,
/// the critical speeds, the located special points with their orbits (SI amplitudes and flange
/// penetration), and why the branch ended.
pub fn run(cfg: &Config, json: bool) -> Result<(), String> {
    let b = critical_branch(cfg, ()).map_err(|e| e.to_string())?;
    let h = &b.hopf;
    let c = b.critical_speeds();
    if json {
        let v = serde_json::json!({
            "critical_speeds": c,
            "special_points": b.special_points,
            "discarded": b.discarded,
            "points": b.points.len(),
            "end": b.end,
            "hopf": b.hopf,
            "config": b.config,
        });
        println!("{v}");
        return Ok(());
    }
    println!(
        "linear critical speed V0      {:.9} m/s (Hopf point, {})",
        c.linear,
        if h.supercritical {
            "supercritical"
        } else {
            "subcritical"
        }
    );
    let shown = |v: f64, e: Option<f64>| match e {
        Some(e) => Estimate::known(v, e).text(),
        None => format!("{v:.6}"),
    };
    match c.nonlinear {
        Some(v) => println!(
            "nonlinear critical speed      {} m/s (set by: {}{})",
            shown(v, c.nonlinear_error),
            c.nonlinear_from,
            if c.nonlinear_error.is_some() {
                ""
            } else {
                "; a computed orbit's speed, to the branch's mesh"
            }
        ),
        None => println!(
            "nonlinear critical speed      unresolved: every orbit of the (subcritical) branch down to {:.6} m/s is unstable; it ended ({}) before any stable orbit ({})",
            c.branch_min_speed,
            b.end.name(),
            b.end.advice()
        ),
    }
    let digits = c.nonlinear_error.map_or(6, accuracy::decimals);
    match (c.bistable_range, c.nonlinear) {
        (Some([lo, hi]), _) => {
            println!("bistable range                {lo:.digits$} to {hi:.9} m/s")
        }
        (None, Some(_)) => println!("bistable range                none"),
        (None, None) => println!(
            "bistable range                unresolved (unstable orbits from {:.6} m/s up to V0)",
            c.branch_min_speed
        ),
    }
    print_special_points(&b);
    println!("branch: {} orbits, ended at {:?}", b.points.len(), b.end);
    Ok(())
}

/// The located special points and the discarded sign changes of `b`, one line each.
fn print_special_points(b: &FlangeBranch) {
    for sp in &b.special_points {
        let o = &sp.orbit;
        let amp = Estimate {
            value: sp.lateral_amplitude_m.value * 1e3,
            error: sp.lateral_amplitude_m.error * 1e3,
            ..sp.lateral_amplitude_m
        };
        let pen = sp.penetration_shown() * 1e3;
        println!(
            "{:<16} V = {} m/s, T = {} s, max|y| = {} mm, penetration {:.*} mm, multiplier {:.6}{:+.6}i, stable after: {} (re-located on meshes refined up to x{}{})",
            sp.kind.name(),
            sp.speed.text(),
            sp.period.text(),
            amp.text(),
            amp.decimals(),
            pen,
            o.floquet_multiplier.re,
            o.floquet_multiplier.im,
            sp.stable_after,
            sp.refinement,
            if sp.within_tolerance { "" } else { "; NOT within accuracy_tolerance" }
        );
    }
    for d in &b.discarded {
        println!(
            "not confirmed    {} near V = {:.6} m/s: {}",
            d.kind.name(),
            d.speed,
            d.reason
        );
    }
}
