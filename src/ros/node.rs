//! The node: publishers, the `~/get_orbit` service and the computation worker.
//!
//! Tasks (tokio, two worker threads; RustDDS runs its own I/O thread):
//! - the ros2-client **spinner** (graph, `/parameter_events`), started right after the node is
//!   created; nothing heavy ever runs on it;
//! - the six **parameter services**, the node's own ([`super::param_services`]): requests
//!   drained as they arrive, real descriptors, atomic sets checked as a whole;
//! - the **worker** ([`super::results`]): for each accepted parameter set (newest first, see
//!   [`params::Bridge`]) it publishes each latched result as soon as it is computed, on blocking
//!   threads: `~/hopf_point` first, then `~/branch`, `~/continued_branch` (which `~/get_orbit`
//!   answers from) and `~/time_series`, each with its revision and status (a failed
//!   computation is published as failed). A result whose parameter set was superseded while it
//!   was computed is dropped, so a stale result is never published after a newer one;
//! - the **pacer** of `~/branch_point`: publishes the points as the sweep finds them, at most one
//!   per [`POINT_INTERVAL`], dropping points of superseded computations;
//! - the **server** of `~/get_orbit`: each request is computed on a blocking thread from the
//!   continued branch of the last finished computation; every bad request gets
//!   `success = false` and the reason. A task of its own takes the requests out of the DDS
//!   reader the moment they arrive and queues them in arrival order (see
//!   [`receive_requests`]: RustDDS drops samples a reader leaves untaken too long).

use super::args::{self, RosArgs};
use super::duplicate;
use super::messages::{self, BranchPoint, GetOrbitRequest, GetOrbitResponse, PACKAGE};
use super::names::Resolver;
use super::param_services;
use super::params::{self, Bridge};
use super::results;
use crate::branch::at_speed;
use crate::config::Config;
use crate::hopf;
use ros2_client::qos::{Durability, History};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Server, ServiceMapping, ServiceTypeName,
};
use std::sync::{Arc, RwLock};
use std::time::Duration;
use tokio::sync::mpsc;

pub use super::results::{LATCHED_INTERVAL, POINT_INTERVAL};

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

pub use super::log::Log;
pub use super::results::{Current, Shared};

/// Exit status of a node that stopped because another node of its name is on the graph
/// ([`duplicate`]): the arguments were valid (exit status 2 says a refused input), the graph
/// was not; the same start succeeds once the other node has gone.
pub const EXIT_DUPLICATE: u8 = 1;
/// Exit status of every other error of the node: refused arguments, start-up parameters or
/// names, and a DDS participant that cannot be made (as the CLI's refused inputs).
pub const EXIT_ERROR: u8 = 2;

/// Why the node stopped with an error, and its exit status.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeError {
    /// What went wrong.
    pub message: String,
    /// The exit status ([`EXIT_DUPLICATE`], [`EXIT_ERROR`]).
    pub code: u8,
}

impl From<String> for NodeError {
    fn from(message: String) -> Self {
        NodeError {
            message,
            code: EXIT_ERROR,
        }
    }
}

/// `hopf-wheelset node [--ros-args …]`: runs the node until SIGINT/SIGTERM. Errors (bad
/// arguments, invalid start-up parameters, no DDS) come back before anything is published,
/// with exit status [`EXIT_ERROR`]; a namesake on the graph stops it with [`EXIT_DUPLICATE`].
pub fn run_node(argv: &[String]) -> Result<(), NodeError> {
    let (argv, allow_duplicate) = duplicate::take_allow_flag(argv);
    let ros = args::parse(&argv).map_err(|e| e.to_string())?;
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
    let result = rt.block_on(run(ros, domain, config, warnings, allow_duplicate));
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
    allow_duplicate: bool,
) -> Result<(), NodeError> {
    // every endpoint announces its RIHS01 type hash (ros2-client patch 1)
    let options = ContextOptions::new()
        .domain_id(domain)
        .type_hashes(super::type_hash::announcer());
    let ctx = Context::with_options(options)
        .map_err(|e| format!("cannot create the DDS participant: {e:?}"))?;
    super::watchdog::start(
        ctx.domain_participant().background_threads_probe(),
        logger_name(&private_namespace(&ros)),
    )
    .map_err(|e| format!("cannot start the DDS watchdog: {e}"))?;
    let (bridge, jobs) = Bridge::new(config);
    let bridge = Arc::new(bridge);
    let (mut node, log) = create_node(&ctx, &ros, &config, &bridge)?;
    for w in &warnings {
        log.warn(w);
    }
    for i in &ros.ignored {
        log.warn(&format!(
            "`{i}`: accepted but not supported by this node; ignored"
        ));
    }
    // every topic, service and action name of the node is made by this resolver (remapping)
    let names = ros.resolver();
    let endpoints = create_endpoints(&mut node, &names)?;
    let chart = super::chart_action::create(&mut node, &names, &reply_qos(), &latched_qos())?;
    let monitor = super::monitor::create(&mut node, &names)?;
    let param_servers = param_services::create(&mut node, &names, service_qos(), reply_qos())?;
    warn_about_unused_rules(&names, &log);
    let node = Arc::new(node);
    if super::sim_time::at_start_up(&ros) {
        super::sim_time::follow(&node);
    }
    let warn = log.clone();
    param_services::spawn(
        param_servers,
        Arc::clone(&node),
        Arc::clone(&bridge),
        Arc::new(move |m: &str| warn.warn(m)),
        &Drain(log.clone()),
    );
    log.info(&format!(
        "node {} on ROS_DOMAIN_ID {domain}: {}; {}",
        node.fully_qualified_name(),
        endpoints.names,
        chart.names
    ));
    let m = &monitor.names;
    log.info(&format!(
        "monitoring: forward speed from {} and {}, publishing {} and {}",
        m.forward_speed, m.odom, m.hunting_state, m.diagnostics
    ));
    let current = spawn_computation(endpoints, jobs, &bridge, &log);
    let (mon, diagnostics) =
        super::monitor::spawn(monitor, current, Arc::clone(&bridge), log.clone());
    let fq = node.fully_qualified_name();
    tokio::spawn(super::diagnostics::run(mon, diagnostics, fq));
    super::chart_action::spawn(chart, Arc::clone(&bridge), log.clone())?;
    let refused =
        wait_until_stopped(&ctx, &node.fully_qualified_name(), allow_duplicate, &log).await;
    match &refused {
        Some(e) => log.error(e),
        None => log.info("shutting down"),
    }
    node.stop_spinner();
    drop(node);
    refused.map_or(Ok(()), |message| {
        Err(NodeError {
            message,
            code: EXIT_DUPLICATE,
        })
    })
}

/// Warns about every remap rule that renamed none of the node's names (call it once they are
/// all made): most likely a mistake, an unquoted `~/` the shell expanded or a relative FROM for
/// a private name.
fn warn_about_unused_rules(names: &Resolver, log: &Log) {
    let home = std::env::var("HOME").ok();
    for unused in names.unused_rules(home.as_deref()) {
        log.warn(&unused.to_string());
    }
}

/// The node with its declared parameters (validated and applied through `bridge`), its
/// spinner running, and its logger.
fn create_node(
    ctx: &Context,
    ros: &RosArgs,
    config: &Config,
    bridge: &Arc<Bridge>,
) -> Result<(Node, Log), String> {
    // the parameter services are the node's own (param_services: requests drained as they
    // arrive, real descriptors, atomic sets checked as a whole); the values stay in
    // ros2-client's store
    let mut opts = NodeOptions::new()
        .enable_rosout(true)
        .start_parameter_services(false);
    for (name, value) in params::declared(config) {
        opts = opts.declare_parameter(name, value);
    }
    // read at start-up only: with it, ros2-client subscribes to /clock (src/ros/sim_time.rs)
    opts = opts.declare_parameter(
        crate::params_file::USE_SIM_TIME,
        ros2_client::ParameterValue::Boolean(super::sim_time::at_start_up(ros)),
    );
    let (bv, ba) = (Arc::clone(bridge), Arc::clone(bridge));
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
    Ok((node, log))
}

/// The node's publishers and its `~/get_orbit` server.
struct Endpoints {
    results: results::Publishers,
    points: Publisher<BranchPoint>,
    get_orbit: Server<GetOrbitRequest, GetOrbitResponse>,
    /// "publishing …, serving …" with the resolved names, for the start-up log line.
    names: String,
}

/// Creates the publishers and the `~/get_orbit` server, named through `names`.
fn create_endpoints(node: &mut Node, names: &Resolver) -> Result<Endpoints, String> {
    let topic_name = |base: &str| names.topic_name(base).map_err(|e| e.to_string());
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
    let results = results::Publishers {
        hopf: publisher!("~/hopf_point", "HopfPoint", latched_qos()),
        branch: publisher!("~/branch", "Branch", latched_qos()),
        time_series: publisher!("~/time_series", "TimeSeries", latched_qos()),
        continued: publisher!("~/continued_branch", "ContinuedBranch", latched_qos()),
        critical: publisher!("~/critical_speeds", "CriticalSpeeds", latched_qos()),
    };
    let points: Publisher<BranchPoint> = publisher!("~/branch_point", "BranchPoint", stream_qos());
    let service_name = names
        .service_name("~/get_orbit")
        .map_err(|e| e.to_string())?;
    let get_orbit = node
        .create_server(
            ServiceMapping::Enhanced,
            &service_name,
            &ServiceTypeName::new(PACKAGE, "GetOrbit"),
            service_qos(),
            reply_qos(),
        )
        .map_err(|e| format!("service get_orbit: {e:?}"))?;
    let topics = [
        "~/hopf_point",
        "~/branch",
        "~/branch_point",
        "~/time_series",
        "~/continued_branch",
        "~/critical_speeds",
    ]
    .map(|t| names.topic(t).unwrap_or_default());
    Ok(Endpoints {
        results,
        points,
        get_orbit,
        names: format!("publishing {}, serving {service_name}", topics.join(", ")),
    })
}

/// Starts the computation worker, the pacing of `~/branch_point` and the `~/get_orbit` server;
/// returns the last finished computation they share (the monitor reads it too).
fn spawn_computation(
    endpoints: Endpoints,
    jobs: tokio::sync::watch::Receiver<params::Job>,
    bridge: &Arc<Bridge>,
    log: &Log,
) -> Shared {
    let current: Shared = Arc::new(RwLock::new(None));
    let (point_tx, point_rx) = mpsc::unbounded_channel();
    tokio::spawn(results::pace_points(
        point_rx,
        endpoints.points,
        Arc::clone(bridge),
        log.clone(),
    ));
    tokio::spawn(serve_orbits(
        endpoints.get_orbit,
        Arc::clone(&current),
        Arc::clone(bridge),
        log.clone(),
    ));
    tokio::spawn(results::worker(
        jobs,
        Arc::clone(bridge),
        endpoints.results,
        point_tx,
        Arc::clone(&current),
        log.clone(),
    ));
    current
}

/// Waits for SIGINT/SIGTERM (`None`), or for a namesake on the graph found within
/// [`duplicate::WINDOW`] of the start (`Some(why)`, unless `allow_duplicate`).
async fn wait_until_stopped(
    ctx: &Context,
    fq: &str,
    allow_duplicate: bool,
    log: &Log,
) -> Option<String> {
    let namesake = async {
        match duplicate::watch(ctx, fq).await {
            Err(e) if !allow_duplicate => return e,
            Err(e) => log.warn(&format!(
                "{e} ({} given: running anyway)",
                duplicate::ALLOW_FLAG
            )),
            Ok(()) => log.info(&format!(
                "no other node named {fq} on the graph within {:?} of the start",
                duplicate::WINDOW
            )),
        }
        std::future::pending::<String>().await
    };
    tokio::select! {
        _ = wait_for_shutdown() => None,
        e = namesake => Some(e),
    }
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

/// The answer to one `~/get_orbit` request from the computation `c` (`None`: none yet): every
/// orbit of the continued branch at the requested speed, as `hopf-wheelset orbit --json`. Every
/// check of the request (NaN, below V0, beyond the branch, sample counts) is the core's; its
/// reason goes back in `message`.
pub fn answer(c: Option<&Current>, req: &GetOrbitRequest) -> GetOrbitResponse {
    let Some(c) = c else {
        return GetOrbitResponse::failure(0, "no branch has been computed yet");
    };
    if super::critical::flanged(&c.job.config) {
        let k = c.critical.as_deref();
        return super::critical::answer(k, &c.job.config, c.job.revision, req, samples_that_fit);
    }
    let mut resp = answer_continued(c, req);
    // a refusal too says which branch refused
    resp.source = GetOrbitResponse::CONTINUED.into();
    resp
}

/// [`answer`] from the continued branch (no flange).
fn answer_continued(c: &Current, req: &GetOrbitRequest) -> GetOrbitResponse {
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
            orbits: orbits
                .iter()
                .map(|o| messages::Orbit::from(o).with_si(&cfg.wheelset))
                .collect(),
            latest_revision: rev,
            source: GetOrbitResponse::CONTINUED.into(),
        },
    }
}

/// Samples per orbit that keep an answer with `orbits` orbits within
/// [`super::replies::MAX_SERVICE_REPLY_BYTES`] (a sample is 40 bytes of CDR, an orbit's other
/// fields about 250, the message and the rest of the response under 2 kB), and within
/// [`crate::config::limits::MAX_SAMPLES`].
pub fn samples_that_fit(orbits: usize) -> usize {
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
    bridge: Arc<Bridge>,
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
        let cur = current.read().unwrap_or_else(|p| p.into_inner()).clone();
        let (server, log, bridge) = (Arc::clone(&server), log.clone(), Arc::clone(&bridge));
        tokio::spawn(async move {
            let _permit = permit;
            let speed = req.speed;
            let rev = cur.as_ref().map_or(0, |c| c.job.revision);
            let resp = tokio::task::spawn_blocking(move || answer(cur.as_deref(), &req))
                .await
                .unwrap_or_else(|e| GetOrbitResponse::failure(rev, format!("internal error: {e}")));
            let resp = super::revisions::mark_pending(resp, bridge.latest_revision());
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
    use crate::ros::params::Job;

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
            critical: None,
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
            assert_eq!(*a, messages::Orbit::from(b).with_si(&cfg.wheelset));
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
