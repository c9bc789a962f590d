//! The node: publishers, the `~/get_orbit` service and the computation worker.
//!
//! Tasks (tokio, two worker threads; RustDDS runs its own I/O thread):
//! - the ros2-client **spinner** (graph, `/parameter_events`), started right after the node is
//!   created; nothing heavy ever runs on it;
//! - the six **parameter services**, the node's own ([`super::param_services`]): requests
//!   drained as they arrive, real descriptors, atomic sets checked as a whole;
//! - the **worker**: for each accepted parameter set (newest first, see [`params::Bridge`]) it
//!   computes the Hopf point and Weber's branch on a blocking thread, publishes `~/hopf_point` and
//!   `~/branch` (latched), then simulates and publishes `~/time_series` (latched), then continues
//!   the branch past Weber's range and publishes `~/continued_branch` (latched), which
//!   `~/get_orbit` answers from. A result whose parameter set was
//!   superseded while it was computed is dropped, so a stale result is never published after a
//!   newer one;
//! - the **pacer** of `~/branch_point`: publishes the points as the sweep finds them, at most one
//!   per [`POINT_INTERVAL`], dropping points of superseded computations;
//! - the **server** of `~/get_orbit`: each request is computed on a blocking thread from the
//!   continued branch of the last finished computation; every bad request gets
//!   `success = false` and the reason. A task of its own takes the requests out of the DDS
//!   reader the moment they arrive and queues them in arrival order (see
//!   [`receive_requests`]: RustDDS drops samples a reader leaves untaken too long).

use super::args::{self, RosArgs};
use super::messages::{
    self, BranchPoint, GetOrbitRequest, GetOrbitResponse, Header, ParamsId, PACKAGE,
};
use super::param_services;
use super::params::{self, Bridge, Job};
use crate::branch::at_speed;
use crate::config::Config;
use crate::continuation;
use crate::hopf;
use crate::simulate;
use crate::weber;
use ros2_client::log::LogLevel;
use ros2_client::qos::{Durability, History};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, NodeLoggingHandle, NodeName, NodeOptions,
    Publisher, QosProfile, RosoutRaw, Server, ServiceMapping, ServiceTypeName,
};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, watch};

/// Least time between two `~/branch_point` samples (a flooded reliable writer can stall an rclpy
/// reader for good; a default sweep of 25 points then streams in 0.5 s).
pub const POINT_INTERVAL: Duration = Duration::from_millis(20);
/// Least time between two publications of a latched result on one topic.
pub const LATCHED_INTERVAL: Duration = Duration::from_millis(100);

/// How long the node waits at shutdown for a computation still running (it is then abandoned:
/// the process exits).
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(1);

/// QoS of `~/hopf_point`, `~/branch`, `~/time_series` and `~/continued_branch`: reliable, transient-local, keep last 1,
/// so that a late subscriber (with transient-local durability) gets the current result.
pub fn latched_qos() -> QosProfile {
    QosProfile::publisher_default()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// QoS of `~/branch_point`: reliable, volatile, keep last 50 (a whole default sweep), paced.
pub fn stream_qos() -> QosProfile {
    QosProfile::publisher_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 50 })
}

/// QoS of the service's request and reply topics (as rclpy's services default: reliable,
/// volatile, keep last 10).
pub fn service_qos() -> QosProfile {
    QosProfile::publisher_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS of the services' reply writers: as [`service_qos`] but keeping the last 100 replies. With
/// the patched RustDDS a KeepLast writer drops its oldest sample once `depth` newer ones exist,
/// acknowledged or not (as Fast DDS does); one reply writer serves every client, so at depth 10
/// a burst of 20 clients on a loaded machine lost replies before their clients acknowledged them
/// (3 resends in `ros_reliability`'s 20-client test). 100 covers the bursts the tests make; the
/// replies are bounded (`replies::MAX_SERVICE_REPLY_BYTES`), and small unless a client asks for
/// dense orbits.
pub fn reply_qos() -> QosProfile {
    service_qos().history(History::KeepLast { depth: 100 })
}

/// Logs to `/rosout` and to stderr (in the format of rcutils' console output).
#[derive(Clone)]
pub struct Log {
    handle: Arc<NodeLoggingHandle>,
    name: String,
}

impl Log {
    fn log(&self, level: LogLevel, tag: &str, msg: &str) {
        let t = messages::Time::now();
        eprintln!(
            "[{tag}] [{}.{:09}] [{}]: {msg}",
            t.sec, t.nanosec, self.name
        );
        self.handle.rosout_raw(
            ros2_client::builtin_interfaces::Time::now(),
            level,
            &self.name,
            msg,
            file!(),
            "",
            line!(),
        );
    }
    /// INFO
    pub fn info(&self, msg: &str) {
        self.log(LogLevel::Info, "INFO", msg)
    }
    /// WARN
    pub fn warn(&self, msg: &str) {
        self.log(LogLevel::Warn, "WARN", msg)
    }
    /// ERROR
    pub fn error(&self, msg: &str) {
        self.log(LogLevel::Error, "ERROR", msg)
    }
}

/// The last finished computation, from which `~/get_orbit` answers.
#[derive(Debug)]
pub struct Current {
    /// Its parameter set.
    pub job: Job,
    /// The continued branch (what `hopf-wheelset orbit` uses), or why it failed.
    pub continued: Result<continuation::ContinuationBranch, String>,
}

type Shared = Arc<RwLock<Option<Arc<Current>>>>;

/// `hopf-wheelset node [--ros-args …]`: runs the node until SIGINT/SIGTERM. Errors (bad
/// arguments, invalid start-up parameters, no DDS) come back before anything is published.
pub fn run_node(argv: &[String]) -> Result<(), String> {
    let ros = args::parse(argv).map_err(|e| e.to_string())?;
    let domain = args::domain_id(std::env::var("ROS_DOMAIN_ID").ok().as_deref())
        .map_err(|e| e.to_string())?;
    let (config, warnings) = args::resolve_config(&ros)?;
    hopf::analyse(&config.wheelset)
        .map_err(|e| format!("invalid start-up parameters: no Hopf point: {e}"))?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the tokio runtime: {e}"))?;
    let result = rt.block_on(run(ros, domain, config, warnings));
    // A computation still running on a blocking thread (only a newer parameter set cancels it) must not
    // hold up the exit after SIGINT/SIGTERM: dropping the runtime would wait for it to finish.
    rt.shutdown_timeout(SHUTDOWN_GRACE);
    result
}

/// The logger name rcl gives a node: its fully qualified name without the leading `/`, with `.`
/// for `/` (`/rig/front` logs as `rig.front`).
pub fn logger_name(fully_qualified: &str) -> String {
    fully_qualified.trim_start_matches('/').replace('/', ".")
}

/// The node's private namespace `~`: `/ns/node`.
pub fn private_namespace(ros: &RosArgs) -> String {
    if ros.namespace == "/" {
        format!("/{}", ros.node_name)
    } else {
        format!("{}/{}", ros.namespace, ros.node_name)
    }
}

async fn run(
    ros: RosArgs,
    domain: u16,
    config: Config,
    warnings: Vec<String>,
) -> Result<(), String> {
    let ctx = Context::with_options(ContextOptions::new().domain_id(domain))
        .map_err(|e| format!("cannot create the DDS participant: {e:?}"))?;
    super::watchdog::start(
        ctx.domain_participant().background_threads_probe(),
        logger_name(&private_namespace(&ros)),
    )
    .map_err(|e| format!("cannot start the DDS watchdog: {e}"))?;
    let (bridge, jobs) = Bridge::new(config);
    let bridge = Arc::new(bridge);
    // the parameter services are the node's own (param_services: requests drained as they
    // arrive, real descriptors, atomic sets checked as a whole); the values stay in
    // ros2-client's store
    let mut opts = NodeOptions::new()
        .enable_rosout(true)
        .start_parameter_services(false);
    for (name, value) in params::declared(&config) {
        opts = opts.declare_parameter(name, value);
    }
    let (bv, ba) = (Arc::clone(&bridge), Arc::clone(&bridge));
    opts = opts
        .parameter_validator(Box::new(move |n, v| bv.validate(n, v)))
        .parameter_set_action(Box::new(move |n, v| ba.apply(n, v)));
    let node_name = NodeName::new(&ros.namespace, &ros.node_name)
        .map_err(|e| format!("node name {}/{}: {e:?}", ros.namespace, ros.node_name))?;
    let mut node = ctx
        .new_node(node_name, opts)
        .map_err(|e| format!("cannot create the node: {e:?}"))?;
    let spinner = node
        .spinner()
        .map_err(|e| format!("cannot start the spinner: {e:?}"))?;
    tokio::spawn(spinner.spin());
    let log = Log {
        handle: Arc::new(node.logging_handle()),
        name: logger_name(&node.fully_qualified_name()),
    };
    let refusals = log.clone();
    bridge.report_refusals_to(Box::new(move |m| refusals.warn(m)));
    for w in &warnings {
        log.warn(w);
    }
    for i in &ros.ignored {
        log.warn(&format!(
            "`{i}`: accepted but not supported by this node; ignored"
        ));
    }

    let private = private_namespace(&ros);
    let topic_name = |base: &str| {
        Name::new(&private, base).map_err(|e| format!("topic name {private}/{base}: {e:?}"))
    };
    macro_rules! publisher {
        ($base:literal, $ty:literal, $qos:expr) => {{
            let qos = $qos;
            let topic = node
                .create_topic(
                    &topic_name($base)?,
                    MessageTypeName::new(PACKAGE, $ty),
                    &qos,
                )
                .map_err(|e| format!("topic {}: {e:?}", $base))?;
            node.create_publisher(&topic, Some(qos))
                .map_err(|e| format!("publisher {}: {e:?}", $base))?
        }};
    }
    let hopf_pub: Publisher<messages::HopfPoint> =
        publisher!("hopf_point", "HopfPoint", latched_qos());
    let branch_pub: Publisher<messages::Branch> = publisher!("branch", "Branch", latched_qos());
    let ts_pub: Publisher<messages::TimeSeries> =
        publisher!("time_series", "TimeSeries", latched_qos());
    let point_pub: Publisher<BranchPoint> = publisher!("branch_point", "BranchPoint", stream_qos());
    let continued_pub: Publisher<messages::ContinuedBranch> =
        publisher!("continued_branch", "ContinuedBranch", latched_qos());
    let server: Server<GetOrbitRequest, GetOrbitResponse> = node
        .create_server(
            ServiceMapping::Enhanced,
            &topic_name("get_orbit")?,
            &ServiceTypeName::new(PACKAGE, "GetOrbit"),
            service_qos(),
            reply_qos(),
        )
        .map_err(|e| format!("service get_orbit: {e:?}"))?;
    let fq_name = node.fully_qualified_name();
    let param_servers = param_services::create(&mut node, &fq_name, service_qos(), reply_qos())?;
    let node = Arc::new(node);
    let warn = log.clone();
    param_services::spawn(
        param_servers,
        Arc::clone(&node),
        Arc::clone(&bridge),
        Arc::new(move |m: &str| warn.warn(m)),
        &Drain(log.clone()),
    );
    log.info(&format!(
        "node {} on ROS_DOMAIN_ID {domain}: publishing {private}/{{hopf_point,branch,branch_point,time_series,continued_branch}}, serving {private}/get_orbit",
        node.fully_qualified_name()
    ));

    let current: Shared = Arc::new(RwLock::new(None));
    let (point_tx, point_rx) = mpsc::unbounded_channel();
    tokio::spawn(pace_points(
        point_rx,
        point_pub,
        Arc::clone(&bridge),
        log.clone(),
    ));
    tokio::spawn(serve_orbits(server, Arc::clone(&current), log.clone()));
    tokio::spawn(worker(
        jobs,
        Arc::clone(&bridge),
        Publishers {
            hopf: hopf_pub,
            branch: branch_pub,
            time_series: ts_pub,
            continued: continued_pub,
        },
        point_tx,
        current,
        log.clone(),
    ));

    wait_for_shutdown().await;
    log.info("shutting down");
    node.stop_spinner();
    drop(node);
    Ok(())
}

async fn wait_for_shutdown() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

struct Publishers {
    hopf: Publisher<messages::HopfPoint>,
    branch: Publisher<messages::Branch>,
    time_series: Publisher<messages::TimeSeries>,
    continued: Publisher<messages::ContinuedBranch>,
}

/// Sleeps until `interval` has passed since `last`.
async fn pace(last: Option<Instant>, interval: Duration) {
    if let Some(t) = last {
        let el = t.elapsed();
        if el < interval {
            tokio::time::sleep(interval - el).await;
        }
    }
}

async fn worker(
    mut jobs: watch::Receiver<Job>,
    bridge: Arc<Bridge>,
    pubs: Publishers,
    points: mpsc::UnboundedSender<BranchPoint>,
    current: Shared,
    log: Log,
) {
    let mut last_branch: Option<Instant> = None;
    let mut last_ts: Option<Instant> = None;
    let mut last_continued: Option<Instant> = None;
    loop {
        let job = *jobs.borrow_and_update();
        let stale = |b: &Bridge| b.latest_revision() != job.revision;
        let id = ParamsId {
            revision: job.revision,
            hash: messages::parameters_hash(&job.config),
        };
        let t0 = Instant::now();
        let (b, tx) = (Arc::clone(&bridge), points.clone());
        let computed = tokio::task::spawn_blocking(move || {
            let h = hopf::analyse(&job.config.wheelset).map_err(|e| e.to_string())?;
            let mut index = 0usize;
            // a newer parameter set cancels the sweep between two iterations of (44)
            let superseded = || b.latest_revision() != job.revision;
            let stream = |p: &weber::BranchPoint| {
                if !superseded() {
                    let _ = tx.send(BranchPoint::new(Header::now(), job.revision, index, p));
                }
                index += 1;
            };
            let control = crate::control::Hooks::new(stream, &superseded);
            weber::sweep(&job.config.wheelset, &h, &job.config.branch, control)
                .map_err(|e| e.to_string())
        })
        .await
        .unwrap_or_else(|e| Err(format!("the branch computation panicked: {e}")));
        let secs = t0.elapsed().as_secs_f64();
        match computed {
            Err(e) => log.error(&format!(
                "parameter revision {}: branch computation failed: {e}; still serving the previous results",
                job.revision
            )),
            Ok(branch) if stale(&bridge) => log.info(&format!(
                "parameter revision {} superseded while computing: cancelled after {} of {} orbits ({secs:.3} s), nothing published",
                job.revision,
                branch.points.len(),
                job.config.branch.epsilon_points
            )),
            Ok(branch) => {
                pace(last_branch, LATCHED_INTERVAL).await;
                let msg = messages::Branch::new(id, &job.config, &branch, secs);
                if !stale(&bridge) {
                    if let Err(e) = pubs.hopf.async_publish(msg.hopf.clone()).await {
                        log.warn(&format!("publishing hopf_point failed: {e:?}"));
                    }
                    if let Err(e) = pubs.branch.async_publish(msg).await {
                        log.warn(&format!("publishing branch failed: {e:?}"));
                    }
                    last_branch = Some(Instant::now());
                    log.info(&format!(
                        "parameter revision {} (hash {:016x}): V0 = {:.6} m/s, {} branch points up to V = {:.4} m/s in {secs:.3} s{}",
                        job.revision,
                        id.hash,
                        branch.hopf.critical_speed,
                        branch.points.len(),
                        branch.points.last().map_or(f64::NAN, |p| p.speed),
                        branch.stopped.as_ref().map(|s| format!("; {s}")).unwrap_or_default()
                    ));
                    let v0 = branch.hopf.critical_speed;
                    publish_time_series(&job, v0, &bridge, &pubs, &mut last_ts, &log).await;
                    update_orbit_source(
                        job,
                        id,
                        branch.hopf,
                        &bridge,
                        &pubs,
                        &mut last_continued,
                        &current,
                        &log,
                    )
                    .await;
                }
            }
        }
        if jobs.changed().await.is_err() {
            return;
        }
    }
}

/// Continues the branch past Weber's range (as `hopf-wheelset orbit` and `branch --method
/// continuation` do), publishes it on `~/continued_branch` and makes it `~/get_orbit`'s source,
/// unless a newer parameter set came meanwhile.
#[allow(clippy::too_many_arguments)]
async fn update_orbit_source(
    job: Job,
    id: ParamsId,
    hopf: hopf::HopfPoint,
    bridge: &Arc<Bridge>,
    pubs: &Publishers,
    last: &mut Option<Instant>,
    current: &Shared,
    log: &Log,
) {
    let t0 = Instant::now();
    let b = Arc::clone(bridge);
    let continued = tokio::task::spawn_blocking(move || {
        let superseded = || b.latest_revision() != job.revision;
        let control = crate::control::cancel_when(superseded);
        crate::continuation::continued_branch(&job.config, &hopf, control)
            .map_err(|e| e.to_string())
    })
    .await
    .unwrap_or_else(|e| Err(format!("the continuation panicked: {e}")));
    let secs = t0.elapsed().as_secs_f64();
    if bridge.latest_revision() != job.revision {
        return;
    }
    match &continued {
        Ok(b) => {
            log.info(&format!(
                "parameter revision {}: continued branch: {} orbits, {:.4} to {:.4} m/s, {} special points, ended by {:?}, in {secs:.3} s",
                job.revision,
                b.points.len(),
                b.points.iter().map(|p| p.speed).fold(f64::INFINITY, f64::min),
                b.points.iter().map(|p| p.speed).fold(0.0, f64::max),
                b.special_points.len(),
                b.end,
            ));
            let msg = messages::ContinuedBranch::new(id, &job.config, b, secs);
            pace(*last, LATCHED_INTERVAL).await;
            if bridge.latest_revision() == job.revision {
                if let Err(e) = pubs.continued.async_publish(msg).await {
                    log.warn(&format!("publishing continued_branch failed: {e:?}"));
                }
                *last = Some(Instant::now());
            }
        }
        Err(e) => log.error(&format!(
            "parameter revision {}: continuation failed: {e}; get_orbit will refuse",
            job.revision
        )),
    }
    if let Ok(mut c) = current.write() {
        *c = Some(Arc::new(Current { job, continued }));
    }
}

async fn publish_time_series(
    job: &Job,
    critical_speed: f64,
    bridge: &Arc<Bridge>,
    pubs: &Publishers,
    last: &mut Option<Instant>,
    log: &Log,
) {
    let cfg = job.config;
    let t0 = Instant::now();
    let b = Arc::clone(bridge);
    let revision = job.revision;
    let sim = tokio::task::spawn_blocking(move || {
        let control = crate::control::cancel_when(|| b.latest_revision() != revision);
        simulate::simulate(&cfg, control).map_err(|e| e.to_string())
    })
    .await
    .unwrap_or_else(|e| Err(format!("the simulation panicked: {e}")));
    if bridge.latest_revision() != job.revision {
        // superseded (and cancelled): nothing to report or publish
        return;
    }
    match sim {
        Err(e) => log.error(&format!(
            "parameter revision {}: simulation failed: {e}",
            job.revision
        )),
        Ok(ts) => {
            pace(*last, LATCHED_INTERVAL).await;
            if bridge.latest_revision() != job.revision {
                return;
            }
            let msg = messages::TimeSeries::new(job.revision, &ts, critical_speed);
            let computed = t0.elapsed().as_secs_f64();
            if let Err(e) = pubs.time_series.async_publish(msg).await {
                log.warn(&format!("publishing time_series failed: {e:?}"));
            }
            *last = Some(Instant::now());
            log.info(&format!(
                "parameter revision {}: time series of {} samples over {} s at V = {} m/s (simulated in {computed:.3} s, published after {:.3} s)",
                job.revision,
                ts.samples.len(),
                ts.duration,
                ts.speed,
                t0.elapsed().as_secs_f64()
            ));
        }
    }
}

async fn pace_points(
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

/// The answer to one `~/get_orbit` request from the computation `c` (`None`: none yet): every
/// orbit of the continued branch at the requested speed, as `hopf-wheelset orbit --json`. Every
/// check of the request (NaN, below V0, beyond the branch, sample counts) is the core's; its
/// reason goes back in `message`.
pub fn answer(c: Option<&Current>, req: &GetOrbitRequest) -> GetOrbitResponse {
    let Some(c) = c else {
        return GetOrbitResponse::failure(0, "no branch has been computed yet");
    };
    let rev = c.job.revision;
    let branch = match &c.continued {
        Ok(b) => b,
        Err(e) => {
            return GetOrbitResponse::failure(
                rev,
                format!("no continued branch for this parameter set: {e}"),
            )
        }
    };
    let asked = usize::try_from(req.sample_count).unwrap_or(usize::MAX);
    // the orbits are solved once, then sampled with as many samples as fit one answer for
    // however many orbits there are (they used to be solved twice: once to count them)
    let cfg = &c.job.config;
    let solved = at_speed::orbits_at_speed(branch, req.speed, 0)
        .map_err(|e| e.to_string())
        .and_then(|mut orbits| {
            let n = asked.min(samples_that_fit(orbits.len()));
            at_speed::check_request(&branch.hopf, req.speed, n).map_err(|e| e.to_string())?;
            if n > 0 {
                for o in &mut orbits {
                    o.samples = crate::periodic::orbit::orbit_samples(
                        &cfg.wheelset,
                        o.gamma,
                        &crate::model::State::from(o.initial_state),
                        o.period,
                        n,
                        cfg.branch.steps_per_period,
                        &mut crate::ode::Stats::default(),
                    )
                    .map_err(|e| e.to_string())?;
                }
            }
            Ok((n, orbits))
        });
    match solved {
        Err(e) => GetOrbitResponse::failure(rev, e),
        Ok((n, orbits)) => GetOrbitResponse {
            success: true,
            message: format!(
                "{} orbit{} at V = {} m/s{}: {}",
                orbits.len(),
                if orbits.len() == 1 { "" } else { "s" },
                req.speed,
                if asked > n {
                    format!(" (sample_count {asked} capped to {n}: the most one answer carries)")
                } else {
                    String::new()
                },
                orbits
                    .iter()
                    .map(|o| format!(
                        "T = {:.6} s, max|z| = {:.6e}, {}",
                        o.period,
                        o.lateral_amplitude,
                        if o.stable { "stable" } else { "unstable" }
                    ))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
            parameters_revision: rev,
            orbits: orbits.iter().map(messages::Orbit::from).collect(),
        },
    }
}

/// Samples per orbit that keep an answer with `orbits` orbits within
/// [`super::replies::MAX_SERVICE_REPLY_BYTES`] (a sample is 40 bytes of CDR, an orbit's other
/// fields about 250, the message and the rest of the response under 2 kB), and within
/// [`crate::config::limits::MAX_SAMPLES`].
fn samples_that_fit(orbits: usize) -> usize {
    use super::replies::MAX_SERVICE_REPLY_BYTES;
    let k = orbits.max(1);
    let n = (MAX_SERVICE_REPLY_BYTES.saturating_sub(2048 + 256 * k) / (40 * k))
        .min(crate::config::limits::MAX_SAMPLES);
    if n < 2 {
        0
    } else {
        n
    }
}

/// Takes every request of `server` out of the DDS reader as soon as it arrives and queues it
/// (for `~/get_orbit` and the six parameter services). RustDDS 0.15 trims a topic's reader cache
/// to its newest 64 samples (garbage collection every 4 s), taken by the reader or not, and hands
/// a reliable reader the pending samples writer by writer in GUID order. A server that took the
/// next request only after answering the previous one left the requests of the clients last in
/// that order waiting while the others' kept coming, until the collection dropped them, after
/// RustDDS had acknowledged them (so the clients' Fast DDS never sent them again): 2–16 of 1000
/// `~/get_orbit` calls with 20 clients (docs/ros.md). Taken at once, a request can be dropped
/// only if 64 arrive between two wake-ups of this task; the queue also serves the requests in
/// arrival order. `what` names the service in the log.
pub async fn receive_requests<Req, Resp>(
    server: Arc<Server<Req, Resp>>,
    queue: mpsc::Sender<(ros2_client::RmwRequestId, Req)>,
    what: &'static str,
    log: Log,
) where
    Req: ros2_client::Message + 'static,
    Resp: ros2_client::Message + 'static,
{
    loop {
        match server.async_receive_request().await {
            Ok(r) => {
                if queue.send(r).await.is_err() {
                    return;
                }
            }
            Err(e) => {
                log.warn(&format!("{what}: bad request: {e:?}"));
                // a reader that keeps failing must not spin
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
    }
}

/// The parameter services' way of serving ([`param_services::Serve`]): this node's request
/// drain ([`receive_requests`]) into a queue, answered in arrival order by a task of its own.
struct Drain(Log);

impl param_services::Serve for Drain {
    fn serve<Req, Resp>(
        &self,
        server: Server<Req, Resp>,
        what: &'static str,
        answer: impl Fn(Req) -> Resp + Send + 'static,
    ) where
        Req: ros2_client::Message + Send + Sync + 'static,
        Resp: ros2_client::Message + super::replies::Bounded + Send + Sync + 'static,
        Server<Req, Resp>: Send + Sync,
    {
        let server = Arc::new(server);
        let (tx, mut rx) = mpsc::channel(REQUEST_QUEUE);
        let log = self.0.clone();
        tokio::spawn(receive_requests(Arc::clone(&server), tx, what, log.clone()));
        tokio::spawn(async move {
            while let Some((id, req)) = rx.recv().await {
                // bounded by construction: a reply too large becomes a refusal that says why
                let (resp, refused) = super::replies::bounded(answer(req), what);
                if let Some(why) = refused {
                    log.warn(&why);
                }
                if let Err(e) = server.async_send_response(id, resp).await {
                    log.warn(&format!("{what}: sending the response failed: {e:?}"));
                }
            }
        });
    }
}

/// Requests queued for [`serve_orbits`] (small structs). Only when this many wait unanswered does
/// [`receive_requests`] stop draining the DDS reader.
const REQUEST_QUEUE: usize = 1024;

/// Answers queued `~/get_orbit` requests, in arrival order, up to one per free core at a time
/// (each answer is Newton shooting on a blocking thread, never on the DDS spinner): a slow
/// request (many samples) holds up one core, not every other client.
async fn serve_orbits(
    server: Server<GetOrbitRequest, GetOrbitResponse>,
    current: Shared,
    log: Log,
) {
    let server = Arc::new(server);
    let (tx, mut rx) = mpsc::channel(REQUEST_QUEUE);
    tokio::spawn(receive_requests(
        Arc::clone(&server),
        tx,
        "get_orbit",
        log.clone(),
    ));
    let cores = Arc::new(tokio::sync::Semaphore::new(crate::parallel::free_cores()));
    while let Some((id, req)) = rx.recv().await {
        // the next request starts only when a core is free: requests start in arrival order
        let Ok(permit) = Arc::clone(&cores).acquire_owned().await else {
            return;
        };
        let cur = current.read().ok().and_then(|c| c.clone());
        let (server, log) = (Arc::clone(&server), log.clone());
        tokio::spawn(async move {
            let _permit = permit;
            let speed = req.speed;
            let rev = cur.as_ref().map_or(0, |c| c.job.revision);
            let resp = tokio::task::spawn_blocking(move || answer(cur.as_deref(), &req))
                .await
                .unwrap_or_else(|e| GetOrbitResponse::failure(rev, format!("internal error: {e}")));
            // bounded by construction (the sample count is capped to fit; this is the defence)
            let (resp, _) = super::replies::bounded(resp, "get_orbit");
            if !resp.success {
                log.info(&format!(
                    "get_orbit at {speed} m/s refused: {}",
                    resp.message
                ));
            }
            if let Err(e) = server.async_send_response(id, resp).await {
                log.warn(&format!("get_orbit: sending the response failed: {e:?}"));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capped_answer_fits_one_reply() {
        use super::super::replies::{cdr_size, MAX_SERVICE_REPLY_BYTES};
        let cfg = crate::config::Config::default();
        let h = hopf::analyse(&cfg.wheelset).unwrap();
        let b = crate::continuation::continued_branch(&cfg, &h, ()).unwrap();
        let cur = Current {
            job: Job {
                revision: 3,
                config: cfg,
            },
            continued: Ok(b),
        };
        let req = GetOrbitRequest {
            speed: 5.0,
            sample_count: u32::MAX,
        };
        let r = answer(Some(&cur), &req);
        assert!(r.success, "{}", r.message);
        let n = r.orbits[0].samples.len();
        assert_eq!(
            n,
            crate::config::limits::MAX_SAMPLES,
            "one orbit at its most samples"
        );
        assert!(
            r.message.contains(&format!("capped to {n}")),
            "{}",
            r.message
        );
        // the reply as it goes on the wire (CDR, little endian)
        let bytes = cdr_size(&r);
        assert!(bytes <= MAX_SERVICE_REPLY_BYTES, "{bytes} bytes");
        assert!(bytes > MAX_SERVICE_REPLY_BYTES / 2, "{bytes} bytes");
        // sampled after the solve as the core samples while solving: the same numbers
        let direct = at_speed::orbits_at_speed(cur.continued.as_ref().unwrap(), 5.0, 64).unwrap();
        let once = answer(
            Some(&cur),
            &GetOrbitRequest {
                speed: 5.0,
                sample_count: 64,
            },
        );
        assert_eq!(once.orbits.len(), direct.len());
        for (a, b) in once.orbits.iter().zip(&direct) {
            assert_eq!(*a, messages::Orbit::from(b));
        }
        // a request within the cap is served as asked
        let r = answer(
            Some(&cur),
            &GetOrbitRequest {
                speed: 5.0,
                sample_count: 64,
            },
        );
        assert_eq!(r.orbits[0].samples.len(), 64);
        assert!(!r.message.contains("capped"));
    }

    #[test]
    fn names_follow_rcl() {
        assert_eq!(logger_name("/hopf_wheelset"), "hopf_wheelset");
        assert_eq!(logger_name("/rig/front"), "rig.front");
        let mut a = RosArgs::default();
        assert_eq!(private_namespace(&a), "/hopf_wheelset");
        a.namespace = "/rig".into();
        a.node_name = "front".into();
        assert_eq!(private_namespace(&a), "/rig/front");
    }

    #[test]
    fn get_orbit_before_any_branch_is_a_refusal_not_a_crash() {
        let r = answer(
            None,
            &GetOrbitRequest {
                speed: 3.4,
                sample_count: 10,
            },
        );
        assert!(!r.success);
        assert!(r.message.contains("no branch"), "{}", r.message);
        assert!(r.orbits.is_empty());
    }

    #[test]
    fn latched_topics_are_reliable_transient_local_depth_one() {
        use ros2_client::qos::Reliability;
        let q = latched_qos();
        assert!(matches!(q.reliability, Reliability::Reliable { .. }));
        assert_eq!(q.durability, Durability::TransientLocal);
        assert_eq!(q.history, History::KeepLast { depth: 1 });
        let s = stream_qos();
        assert!(matches!(s.reliability, Reliability::Reliable { .. }));
        assert_eq!(s.durability, Durability::Volatile);
    }
}
