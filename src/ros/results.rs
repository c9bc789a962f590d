//! The computation worker: for each accepted parameter set it publishes every latched result as
//! soon as that result is computed, each marked with its revision and whether it is valid.
//!
//! Order, per revision (each step on a blocking thread, never on the DDS spinner):
//! 1. the Hopf point (microseconds to milliseconds) → `~/hopf_point`, with the three other
//!    results PENDING;
//! 2. Weber's branch (streamed point by point on `~/branch_point`) → `~/branch`;
//! 3. the branch continued past Weber's range → `~/continued_branch`, and it becomes
//!    `~/get_orbit`'s source;
//! 4. the critical speeds from the branch continued on the contact-resolving mesh (the flanged
//!    branch, [`super::critical`]) → `~/critical_speeds`; with a flange (`flange_stiffness > 0`)
//!    this branch, not step 3's, becomes `~/get_orbit`'s source, and only now;
//! 5. the simulated time series → `~/time_series`.
//!
//! After steps 2–4 `~/hopf_point` is published again with that result's status, so the latched
//! `~/hopf_point` always says which results of its revision are valid. A step that fails
//! publishes its topic as FAILED for the revision (the reason, no numbers), so a subscriber
//! never takes the previous revision's numbers for the current ones; the steps after it still
//! run. A result whose parameter set was superseded while it was computed is dropped and the
//! rest of that revision is skipped: nothing stale is published after a newer revision.

use super::log::Log;
use super::messages::{self, BranchPoint, Header, HopfPoint, ParamsId, ResultStatus};
use super::params::{Bridge, Job};
use crate::{continuation, hopf, simulate, weber};
use ros2_client::Publisher;
use std::sync::Arc;
use std::sync::RwLock;
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, watch};

/// Least time between two `~/branch_point` samples (a flooded reliable writer can stall an rclpy
/// reader for good; a default sweep of 25 points then streams in 0.5 s).
pub const POINT_INTERVAL: Duration = Duration::from_millis(20);
/// Least time between two publications of a latched result on one topic.
pub const LATCHED_INTERVAL: Duration = Duration::from_millis(100);

/// The last finished computation, from which `~/get_orbit` answers.
#[derive(Debug)]
pub struct Current {
    /// Its parameter set.
    pub job: Job,
    /// The continued branch (what `hopf-wheelset orbit` uses), or why it failed.
    pub continued: Result<continuation::ContinuationBranch, String>,
    /// The flanged branch of the same revision (what `~/get_orbit` answers from with a flange,
    /// and the monitor reads), once computed.
    pub critical: Option<Arc<super::critical::Critical>>,
}

/// The last finished computation, shared by the worker and the `~/get_orbit` server.
pub type Shared = Arc<RwLock<Option<Arc<Current>>>>;

/// The four latched publishers.
pub struct Publishers {
    /// `~/hopf_point`
    pub hopf: Publisher<messages::HopfPoint>,
    /// `~/branch`
    pub branch: Publisher<messages::Branch>,
    /// `~/time_series`
    pub time_series: Publisher<messages::TimeSeries>,
    /// `~/continued_branch`
    pub continued: Publisher<messages::ContinuedBranch>,
    /// `~/critical_speeds`
    pub critical: Publisher<super::monitor_msgs::CriticalSpeeds>,
}

/// One latched topic's publisher with its pacing (at most one message per
/// [`LATCHED_INTERVAL`]: a flooded reliable writer can stall an rclpy reader).
struct Paced<'a, T: ros2_client::Message + std::fmt::Debug> {
    publisher: &'a Publisher<T>,
    last: Option<Instant>,
    what: &'static str,
}

impl<T: ros2_client::Message + std::fmt::Debug> Paced<'_, T> {
    /// Publishes `msg` unless `job` was superseded meanwhile (also while waiting for the pace).
    async fn publish(&mut self, msg: T, job: &Job, bridge: &Bridge, log: &Log) -> bool {
        pace(self.last, LATCHED_INTERVAL).await;
        if bridge.latest_revision() != job.revision {
            return false;
        }
        if let Err(e) = self.publisher.async_publish(msg).await {
            log.warn(&format!("publishing {} failed: {e:?}", self.what));
        }
        self.last = Some(Instant::now());
        true
    }
}

/// The interval of a publishing `rate` (Hz): `1/rate` seconds, at most 100 s (the rate rules,
/// `config::limits::MIN_RATE`, keep rates at 0.01 Hz or more; this also holds for any value
/// that reached here otherwise, so a period can never overflow a `Duration` and panic).
pub fn period(rate: f64) -> Duration {
    let most = Duration::from_secs_f64(1.0 / crate::config::limits::MIN_RATE);
    Duration::try_from_secs_f64(1.0 / rate).map_or(most, |d| d.min(most))
}

/// Sleeps until `interval` has passed since `last`.
pub async fn pace(last: Option<Instant>, interval: Duration) {
    if let Some(t) = last {
        let el = t.elapsed();
        if el < interval {
            tokio::time::sleep(interval - el).await;
        }
    }
}

/// Runs a computation on a blocking thread; a panic becomes an error naming `what`.
async fn blocking<R: Send + 'static>(
    what: &str,
    f: impl FnOnce() -> Result<R, String> + Send + 'static,
) -> Result<R, String> {
    tokio::task::spawn_blocking(f)
        .await
        .unwrap_or_else(|e| Err(format!("{what} panicked: {e}")))
}

/// The worker task: computes and publishes each accepted parameter set (the newest first, see
/// [`Bridge`]) until the job channel closes.
pub async fn worker(
    mut jobs: watch::Receiver<Job>,
    bridge: Arc<Bridge>,
    pubs: Publishers,
    points: mpsc::UnboundedSender<BranchPoint>,
    current: Shared,
    log: Log,
) {
    let mut out = Outlets {
        hopf: Paced {
            publisher: &pubs.hopf,
            last: None,
            what: "hopf_point",
        },
        branch: Paced {
            publisher: &pubs.branch,
            last: None,
            what: "branch",
        },
        continued: Paced {
            publisher: &pubs.continued,
            last: None,
            what: "continued_branch",
        },
        time_series: Paced {
            publisher: &pubs.time_series,
            last: None,
            what: "time_series",
        },
        critical: Paced {
            publisher: &pubs.critical,
            last: None,
            what: "critical_speeds",
        },
    };
    loop {
        let job = *jobs.borrow_and_update();
        compute(job, &bridge, &mut out, &points, &current, &log).await;
        if jobs.changed().await.is_err() {
            return;
        }
    }
}

struct Outlets<'a> {
    hopf: Paced<'a, messages::HopfPoint>,
    branch: Paced<'a, messages::Branch>,
    continued: Paced<'a, messages::ContinuedBranch>,
    time_series: Paced<'a, messages::TimeSeries>,
    critical: Paced<'a, super::monitor_msgs::CriticalSpeeds>,
}

/// One revision, steps 1–4 of the module documentation.
async fn compute(
    job: Job,
    bridge: &Arc<Bridge>,
    out: &mut Outlets<'_>,
    points: &mpsc::UnboundedSender<BranchPoint>,
    current: &Shared,
    log: &Log,
) {
    let id = ParamsId {
        revision: job.revision,
        hash: messages::parameters_hash(&job.config),
    };
    let t0 = Instant::now();
    let cfg = job.config;
    // 1. the Hopf point (the parameter bridge accepted this set only with one)
    let h = match blocking("the Hopf point", move || {
        hopf::analyse(&cfg.wheelset).map_err(|e| e.to_string())
    })
    .await
    {
        Ok(h) => h,
        Err(e) => {
            log.error(&format!(
                "parameter revision {}: no Hopf point: {e}; nothing published for it",
                job.revision
            ));
            return;
        }
    };
    let mut hopf_msg = HopfPoint::new(Header::now(), id, &job.config, &h);
    if !out.hopf.publish(hopf_msg.clone(), &job, bridge, log).await {
        return;
    }
    log.info(&format!(
        "parameter revision {} (hash {:016x}): V0 = {:.6} m/s, hopf_point published {:.3} s after the set was taken",
        job.revision,
        id.hash,
        h.critical_speed,
        t0.elapsed().as_secs_f64()
    ));

    let mut staged = None;
    let _done = weber_step(job, id, &h, bridge, &mut hopf_msg, log, out, points).await
        && continued_step(
            job,
            id,
            &h,
            bridge,
            &mut hopf_msg,
            log,
            out,
            (current, &mut staged),
        )
        .await
        && critical_step(job, id, bridge, log, out, current, staged).await
        && series_step(job, &h, bridge, hopf_msg, log, out).await;
}

/// Step 2: Weber's branch → `~/branch`, then `~/hopf_point` with its status; `false` if the
/// revision was superseded.
#[allow(clippy::too_many_arguments)]
async fn weber_step(
    job: Job,
    id: ParamsId,
    h: &hopf::HopfPoint,
    bridge: &Arc<Bridge>,
    hopf_msg: &mut HopfPoint,
    log: &Log,
    out: &mut Outlets<'_>,
    points: &mpsc::UnboundedSender<BranchPoint>,
) -> bool {
    let superseded = |b: &Bridge| b.latest_revision() != job.revision;
    let cfg = job.config;
    // 2. Weber's branch
    let t = Instant::now();
    let (b, tx, hp) = (Arc::clone(bridge), points.clone(), h.clone());
    let branch = blocking("the branch computation", move || {
        let mut index = 0usize;
        // a newer parameter set cancels the sweep between two iterations of (44)
        let cancelled = || b.latest_revision() != job.revision;
        let stream = |p: &weber::BranchPoint| {
            if !cancelled() {
                let _ = tx.send(BranchPoint::new(Header::now(), job.revision, index, p));
            }
            index += 1;
        };
        let control = crate::control::Hooks::new(stream, &cancelled);
        weber::sweep(&cfg.wheelset, &hp, &cfg.branch, control).map_err(|e| e.to_string())
    })
    .await;
    let secs = t.elapsed().as_secs_f64();
    if superseded(bridge) {
        log.info(&format!(
            "parameter revision {} superseded while computing: cancelled after {} of {} orbits ({secs:.3} s), nothing more published for it",
            job.revision,
            branch.as_ref().map_or(0, |b| b.points.len()),
            job.config.branch.epsilon_points
        ));
        return false;
    }
    let msg = match &branch {
        Ok(b) => {
            let rev = job.revision;
            let asked = job.config.branch.epsilon_points;
            // a sweep that stops where Weber's iteration stops converging is the paper's
            // algorithm reaching its range (README: near V/V0 = 1.2), with a valid partial
            // result: INFO, saying where and why; one that found no orbit at all is a failure
            // of ~/branch: a WARN saying what failed (never a speed of NaN m/s)
            match (&b.stopped, b.points.last()) {
                (None, last) => log.info(&format!(
                    "parameter revision {rev}: {} branch points up to V = {:.4} m/s in {secs:.3} s",
                    b.points.len(),
                    last.map_or(f64::NAN, |p| p.speed),
                )),
                (Some(stop), Some(last)) => log.info(&format!(
                    "parameter revision {rev}: {} branch points up to V = {:.4} m/s in {secs:.3} s ({} of {asked} orbits: {stop})",
                    b.points.len(),
                    last.speed,
                    b.points.len(),
                )),
                (Some(stop), None) => log.warn(&format!(
                    "parameter revision {rev}: Weber's sweep found no orbit (0 of {asked}) in {secs:.3} s: {stop}; ~/branch has no points (~/continued_branch and ~/critical_speeds are computed on their own)"
                )),
            }
            hopf_msg.branch_status = ResultStatus::valid();
            let mut m = messages::Branch::new(id, &job.config, b, secs);
            m.hopf = hopf_msg.clone();
            m
        }
        Err(e) => {
            log.error(&format!(
                "parameter revision {}: branch computation failed: {e}; ~/branch published as failed",
                job.revision
            ));
            hopf_msg.branch_status = ResultStatus::failed(e.as_str());
            messages::Branch::failed(hopf_msg.clone(), e, secs)
        }
    };
    if !out.branch.publish(msg, &job, bridge, log).await
        || !out.hopf.publish(hopf_msg.clone(), &job, bridge, log).await
    {
        return false;
    }

    true
}

/// Step 3: the continued branch → `~/continued_branch` and `~/get_orbit`'s source, then
/// `~/hopf_point`; `false` if the revision was superseded.
#[allow(clippy::too_many_arguments)]
async fn continued_step(
    job: Job,
    id: ParamsId,
    h: &hopf::HopfPoint,
    bridge: &Arc<Bridge>,
    hopf_msg: &mut HopfPoint,
    log: &Log,
    out: &mut Outlets<'_>,
    (current, staged): (&Shared, &mut Option<Current>),
) -> bool {
    let superseded = |b: &Bridge| b.latest_revision() != job.revision;
    let cfg = job.config;
    // 3. the continued branch, then ~/get_orbit's source
    let t = Instant::now();
    let (b, hp) = (Arc::clone(bridge), h.clone());
    let continued = blocking("the continuation", move || {
        let control = crate::control::cancel_when(|| b.latest_revision() != job.revision);
        continuation::continued_branch(&cfg, &hp, control).map_err(|e| e.to_string())
    })
    .await;
    let secs = t.elapsed().as_secs_f64();
    if superseded(bridge) {
        return false;
    }
    let msg = match &continued {
        Ok(c) => {
            log.info(&format!(
                "parameter revision {}: continued branch: {} orbits, {:.4} to {:.4} m/s, {} special points, ended by {:?}, in {secs:.3} s",
                job.revision,
                c.points.len(),
                c.points.iter().map(|p| p.speed).fold(f64::INFINITY, f64::min),
                c.points.iter().map(|p| p.speed).fold(0.0, f64::max),
                c.special_points.len(),
                c.end,
            ));
            hopf_msg.continued_branch_status = ResultStatus::valid();
            let mut m = messages::ContinuedBranch::new(id, &job.config, c, secs);
            m.hopf = hopf_msg.clone();
            m
        }
        Err(e) => {
            log.error(&format!(
                "parameter revision {}: continuation failed: {e}; ~/continued_branch published as failed, get_orbit will refuse",
                job.revision
            ));
            hopf_msg.continued_branch_status = ResultStatus::failed(e.as_str());
            messages::ContinuedBranch::failed(hopf_msg.clone(), e, secs)
        }
    };
    // get_orbit answers from this revision from now on (a failure included: it then refuses
    // with the reason instead of answering from an older set); with a flange only once the
    // flanged branch is there too (step 4)
    let cur = Current {
        job,
        continued,
        critical: None,
    };
    if super::critical::flanged(&job.config) {
        *staged = Some(cur);
    } else {
        *current.write().unwrap_or_else(|p| p.into_inner()) = Some(Arc::new(cur));
    }
    if !out.continued.publish(msg, &job, bridge, log).await
        || !out.hopf.publish(hopf_msg.clone(), &job, bridge, log).await
    {
        return false;
    }

    true
}

/// Step 4: the flanged branch and its critical speeds ([`super::critical`]) → `~/critical_speeds`;
/// the revision's [`Current`] (`staged` by step 3 with a flange, else the one step 3 stored)
/// gets the flanged branch; `false` if the revision was superseded.
async fn critical_step(
    job: Job,
    id: ParamsId,
    bridge: &Arc<Bridge>,
    log: &Log,
    out: &mut Outlets<'_>,
    current: &Shared,
    staged: Option<Current>,
) -> bool {
    let Some((critical, msg)) = super::critical::compute_step(job, id, bridge, log).await else {
        return false;
    };
    let cur = match staged {
        Some(mut c) => {
            c.critical = Some(critical);
            Some(c)
        }
        None => {
            let prev = current.read().unwrap_or_else(|p| p.into_inner()).clone();
            prev.filter(|p| p.job.revision == job.revision)
                .map(|p| Current {
                    job: p.job,
                    continued: p.continued.clone(),
                    critical: Some(critical),
                })
        }
    };
    if let Some(cur) = cur {
        *current.write().unwrap_or_else(|p| p.into_inner()) = Some(Arc::new(cur));
    }
    out.critical.publish(msg, &job, bridge, log).await
}

/// Step 5: the time series → `~/time_series`, then `~/hopf_point` with every status.
async fn series_step(
    job: Job,
    h: &hopf::HopfPoint,
    bridge: &Arc<Bridge>,
    mut hopf_msg: HopfPoint,
    log: &Log,
    out: &mut Outlets<'_>,
) -> bool {
    let superseded = |b: &Bridge| b.latest_revision() != job.revision;
    let cfg = job.config;
    // 4. the time series
    let t = Instant::now();
    let b = Arc::clone(bridge);
    let sim = blocking("the simulation", move || {
        let control = crate::control::cancel_when(|| b.latest_revision() != job.revision);
        simulate::simulate(&cfg, control).map_err(|e| e.to_string())
    })
    .await;
    if superseded(bridge) {
        return false;
    }
    let computed = t.elapsed().as_secs_f64();
    let msg = match &sim {
        Ok(ts) => {
            hopf_msg.time_series_status = ResultStatus::valid();
            messages::TimeSeries::new(job.revision, ts, h.critical_speed)
        }
        Err(e) => {
            log.error(&format!(
                "parameter revision {}: simulation failed: {e}; ~/time_series published as failed",
                job.revision
            ));
            hopf_msg.time_series_status = ResultStatus::failed(e.as_str());
            messages::TimeSeries::failed(job.revision, &job.config, h.critical_speed, e)
        }
    };
    if !out.time_series.publish(msg, &job, bridge, log).await {
        return false;
    }
    if let Ok(ts) = &sim {
        log.info(&format!(
            "parameter revision {}: time series of {} samples over {} s at V = {} m/s (simulated in {computed:.3} s, published after {:.3} s)",
            job.revision,
            ts.samples.len(),
            ts.duration,
            ts.speed,
            t.elapsed().as_secs_f64()
        ));
    }
    out.hopf.publish(hopf_msg, &job, bridge, log).await;
    true
}

/// Publishes `~/branch_point` samples as the sweep finds them, at most one per
/// [`POINT_INTERVAL`], dropping points of superseded computations.
pub async fn pace_points(
    mut rx: mpsc::UnboundedReceiver<BranchPoint>,
    publisher: Publisher<BranchPoint>,
    bridge: Arc<Bridge>,
    log: Log,
) {
    let mut last: Option<Instant> = None;
    while let Some(p) = rx.recv().await {
        if p.parameters_revision != bridge.latest_revision() {
            continue;
        }
        pace(last, POINT_INTERVAL).await;
        if let Err(e) = publisher.async_publish(p).await {
            log.warn(&format!("publishing branch_point failed: {e:?}"));
        }
        last = Some(Instant::now());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 24: a rate of 1e-300 Hz panicked the publishing task ("cannot convert float
    /// seconds to Duration"), 1e-9 Hz slept 1e9 s.
    #[test]
    fn a_period_never_panics_and_is_at_most_100_s() {
        assert_eq!(period(50.0), Duration::from_millis(20));
        for rate in [0.0, 5e-324, 1e-300, 1e-9, -1.0, f64::NAN] {
            assert_eq!(period(rate), Duration::from_secs(100), "{rate}");
        }
        assert_eq!(period(1e300), Duration::ZERO);
    }
}
