//! Step 4 of the worker ([`super::results`]): the branch continued on the contact-resolving mesh
//! ([`crate::branch::flange`], as `hopf-wheelset critical-speeds` computes it: with the flange when
//! `flange_stiffness > 0`, on the flange-free model otherwise), its critical speeds published on
//! the latched `~/critical_speeds`, and the hunting table ([`crate::hunting::Table`]) the monitor
//! reads. With a flange this branch is `~/get_orbit`'s source: the revision's `Current` is made
//! visible to `~/get_orbit` only now, with both branches, so an answer never comes from the
//! fixed-mesh branch of a flanged parameter set.

use super::log::Log;
use super::messages::ParamsId;
use super::monitor_msgs::CriticalSpeeds;
use super::params::{Bridge, Job};
use crate::branch::flange::{End, FlangeBranch, FlangePoint, Problem};
use crate::config::Config;
use crate::control::Control;
use crate::hunting::Table;
use std::sync::Arc;
use std::time::Instant;

/// The flanged branch of one revision.
#[derive(Debug)]
pub struct Critical {
    /// Its parameter revision.
    pub revision: u32,
    /// Whether the revision has a flange (`flange_stiffness > 0`).
    pub flange: bool,
    /// The branch, or why it failed.
    pub branch: Result<FlangeBranch, String>,
    /// The branch ready for the monitor's queries (when it did not fail).
    pub table: Option<Table>,
}

/// Whether `cfg` has a flange (`flange_stiffness > 0`): then `~/get_orbit` answers from the
/// flanged branch.
pub fn flanged(cfg: &Config) -> bool {
    cfg.wheelset.flange_stiffness > 0.0
}

/// The flanged branch of `cfg` (what `hopf-wheelset critical-speeds` computes), asking
/// `control` before every step (a superseded revision ends it with [`End::Cancelled`]).
pub fn compute(cfg: &Config, control: impl Control<FlangePoint>) -> Result<FlangeBranch, String> {
    crate::branch::flange::critical_branch(cfg, control).map_err(|e| e.to_string())
}

/// The monitor's table of `b`: refined where the branch is coarse ([`Table::refined`], with
/// [`crate::hunting::REFINE_TOLERANCE`]); `None` if an added orbit failed to converge.
pub fn table(cfg: &Config, b: &FlangeBranch) -> Option<Table> {
    let prob = Problem::new(
        &cfg.wheelset,
        &b.hopf,
        cfg.branch.continuation_steps_per_period,
    );
    Table::refined(
        b,
        &prob,
        crate::hunting::REFINE_TOLERANCE,
        crate::hunting::MAX_ADDED,
    )
    .ok()
}

/// Step 4's computation: the flanged branch of `job` and its table on a blocking thread, logged,
/// with the `~/critical_speeds` message; `None` if the revision was superseded meanwhile.
pub async fn compute_step(
    job: Job,
    id: ParamsId,
    bridge: &Arc<Bridge>,
    log: &Log,
) -> Option<(Arc<Critical>, CriticalSpeeds)> {
    let t = Instant::now();
    let cfg = job.config;
    let (latest, revision) = (Arc::clone(bridge), job.revision);
    let computed = tokio::task::spawn_blocking(move || {
        // a newer parameter set cancels the branch between two steps (dropped below)
        let control = crate::control::cancel_when(|| latest.latest_revision() != revision);
        let b = compute(&cfg, control)?;
        let table = (b.end != End::Cancelled).then(|| table(&cfg, &b)).flatten();
        Ok((b, table))
    })
    .await
    .unwrap_or_else(|e| Err(format!("the flanged branch panicked: {e}")));
    let (branch, table) = match computed {
        Ok((b, t)) => (Ok(b), t),
        Err(e) => (Err(e), None),
    };
    let secs = t.elapsed().as_secs_f64();
    if bridge.latest_revision() != job.revision {
        return None;
    }
    let flange = flanged(&job.config);
    let msg = match &branch {
        Ok(b) => {
            let m = CriticalSpeeds::new(id, flange, b, secs);
            log.info(&format!(
                "parameter revision {}: critical speeds: V0 = {:.6} m/s, nonlinear {} (from {}), bistable {}, {} located points, {} orbits (hunting table of {} nodes), in {secs:.3} s",
                job.revision,
                m.linear_critical_speed,
                if m.has_nonlinear_critical_speed { format!("{:.6} m/s", m.nonlinear_critical_speed) } else { "unresolved".into() },
                m.nonlinear_from,
                if m.bistable { format!("{:.6} to {:.6} m/s", m.bistable_min_speed, m.bistable_max_speed) } else if m.has_nonlinear_critical_speed { "none".into() } else { "unresolved".into() },
                m.special_points.len(),
                m.branch_points,
                table.as_ref().map_or(0, Table::len),
            ));
            if !m.has_nonlinear_critical_speed {
                log.warn(&format!(
                    "parameter revision {}: nonlinear critical speed unresolved: the Hopf point is subcritical and every orbit of the branch down to {:.6} m/s is unstable (it ended: {}); ~/hunting_state says UNRESOLVED below V0; {}",
                    job.revision,
                    m.branch_min_speed,
                    m.end,
                    b.end.advice()
                ));
            }
            m
        }
        Err(e) => {
            log.error(&format!(
                "parameter revision {}: the flanged branch failed: {e}; ~/critical_speeds published as failed{}",
                job.revision,
                if flange { ", get_orbit will refuse" } else { "" }
            ));
            CriticalSpeeds::failed(id, flange, e, secs)
        }
    };
    if let (Ok(b), None) = (&branch, &table) {
        log.warn(&format!(
            "parameter revision {}: the hunting table could not be refined; ~/hunting_state interpolates the {} orbits as computed",
            job.revision,
            b.points.len()
        ));
    }
    let table = table.or_else(|| branch.as_ref().ok().map(Table::new));
    let critical = Arc::new(Critical {
        revision: job.revision,
        flange,
        branch,
        table,
    });
    Some((critical, msg))
}

/// The `~/get_orbit` answer from the flanged branch `critical` of revision `rev` (parameters
/// `cfg`, with a flange; `None`: not computed yet): every orbit of it at
/// the requested speed (in the bistable range the unstable and the stable one), each solved
/// there on its contact-resolving mesh ([`Problem::orbits_at_speed`]), with `sample_count`
/// samples (capped to what one answer carries, `fit(orbits)`), integrated from the orbit's
/// initial state with uniform steps, at least four times as many per period as the orbit's
/// mesh has (the samples are for display; the numbers come from the mesh).
pub fn answer(
    critical: Option<&Critical>,
    cfg: &Config,
    rev: u32,
    req: &super::messages::GetOrbitRequest,
    fit: impl Fn(usize) -> usize,
) -> super::messages::GetOrbitResponse {
    use super::messages::{GetOrbitResponse, Orbit};
    use crate::branch::at_speed::check_request;
    let fail = |m: String| {
        let mut r = GetOrbitResponse::failure(rev, m);
        r.source = GetOrbitResponse::FLANGED.into();
        r
    };
    let Some(k) = critical else {
        return fail("the flanged branch of this revision is not computed yet".into());
    };
    let b = match &k.branch {
        Ok(b) => b,
        Err(e) => return fail(format!("no flanged branch for this parameter set: {e}")),
    };
    if let Err(e) = check_request(&b.hopf, req.speed, 0) {
        return fail(e.to_string());
    }
    let prob = Problem::new(
        &cfg.wheelset,
        &b.hopf,
        cfg.branch.continuation_steps_per_period,
    );
    let orbits = match prob.orbits_at_speed(b, req.speed) {
        Ok(o) if o.is_empty() => {
            let (lo, hi) = k
                .table
                .as_ref()
                .map_or((f64::NAN, f64::NAN), Table::speed_range);
            return fail(format!(
                "no orbit of the flanged branch at V = {} m/s (its orbits span {lo:.6} to {hi:.6} m/s)",
                req.speed
            ));
        }
        Ok(o) => o,
        Err(e) => return fail(e.to_string()),
    };
    let asked = usize::try_from(req.sample_count).unwrap_or(usize::MAX);
    let n = asked.min(fit(orbits.len()));
    if let Err(e) = check_request(&b.hopf, req.speed, n) {
        return fail(e.to_string());
    }
    let msgs = match orbits
        .iter()
        .map(|o| sampled(cfg, o, n))
        .collect::<Result<Vec<Orbit>, String>>()
    {
        Ok(m) => m,
        Err(e) => return fail(e),
    };
    GetOrbitResponse {
        success: true,
        message: summary(&msgs, req.speed, asked, n),
        parameters_revision: rev,
        orbits: msgs,
        latest_revision: rev,
        source: GetOrbitResponse::FLANGED.into(),
    }
}

/// The message of the flanged branch's orbit `o` with `n` samples (0: none), integrated from
/// its initial state with uniform steps, at least four times as many per period as its mesh.
fn sampled(
    cfg: &Config,
    o: &crate::branch::flange::FlangePoint,
    n: usize,
) -> Result<super::messages::Orbit, String> {
    let mut m = super::messages::Orbit::from_flange(o);
    if n > 0 {
        let steps = cfg.branch.steps_per_period.max(4 * o.steps);
        let s = crate::periodic::orbit::orbit_samples(
            &cfg.wheelset,
            o.gamma,
            &crate::model::State::from(o.initial_state),
            o.period,
            n,
            steps,
            &mut crate::ode::Stats::default(),
        )
        .map_err(|e| e.to_string())?;
        m.samples = s.iter().map(super::messages::Sample::from).collect();
    }
    Ok(m)
}

/// The one-line summary of a flanged answer.
fn summary(msgs: &[super::messages::Orbit], speed: f64, asked: usize, n: usize) -> String {
    format!(
        "{} orbit{} of the flanged branch at V = {} m/s{}: {}",
        msgs.len(),
        if msgs.len() == 1 { "" } else { "s" },
        speed,
        if asked > n {
            format!(" (sample_count {asked} capped to {n}: the most one answer carries)")
        } else {
            String::new()
        },
        msgs.iter()
            .map(|o| format!(
                "T = {:.6} s, max|y| = {:.4} mm (flange penetration {:.4} mm), {}",
                o.period,
                o.lateral_amplitude_m * 1e3,
                o.flange_penetration_m * 1e3,
                if o.stable { "stable" } else { "unstable" }
            ))
            .collect::<Vec<_>>()
            .join("; ")
    )
}
