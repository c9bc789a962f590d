//! The action `~/compute_stability_chart` (`hopf_wheelset_msgs/action/StabilityChart`) and the
//! latched topic `~/stability_chart` (`hopf_wheelset_msgs/msg/Chart`).
//!
//! Built on ros2-client's plain [`ActionServer`] (its five endpoints, with the names and DDS
//! types rclpy expects), with the goal state machine here, not ros2-client's
//! `AsyncActionServer`, whose traps the node would otherwise have to work around:
//! `send_result_response` waits until the client's GetResult request arrives (here a result is
//! stored and sent whenever that request comes: nothing waits), finished results are forgotten
//! (here the last [`KEPT_RESULTS`] are kept for late GetResult requests), aborted goals get no
//! answer (here every accepted goal ends with a result: SUCCEEDED, CANCELED or ABORTED), and
//! each cancel request would need its own dispatcher (here one task handles every request).
//!
//! Tasks: three **receivers** (tokio) take the goal, cancel and result requests out of the DDS
//! readers as they arrive (with `async_receive_*`, vendored ros2-client patch A2) and queue them
//! for one **protocol task**, which owns the goals: it answers every request, and it publishes
//! the feedback (at most one per [`FEEDBACK_INTERVAL`], always the latest, the last one of a
//! goal before its result) and the goal statuses. The charts are computed one at a time, in
//! acceptance order, on a **worker thread** of their own, never on the DDS tasks; a cancel sets
//! the goal's flag, which the computation asks between steps. Goals: see `docs/ros.md`
//! (up to [`MAX_WAITING`] goals wait behind the running one; bad goals and goals beyond that are
//! rejected, the reason logged on `/rosout`).

use super::chart_messages::{
    Chart, StabilityChartFeedback, StabilityChartGoal, StabilityChartResult,
};
use super::log::Log;
use super::messages::{self, ParamsId, PACKAGE};
use super::names::Resolver;
use super::params::Bridge;
use crate::chart;
use ros2_client::action::{
    ActionServer, ActionServerQosPolicies, CancelGoalRequest, CancelGoalResponse, GetResultRequest,
    GetResultResponse, GoalId, GoalInfo, GoalStatusEnum, SendGoalRequest, SendGoalResponse,
};
use ros2_client::action_msgs::{CancelGoalResponseEnum, GoalStatus, GoalStatusArray};
use ros2_client::builtin_interfaces::Time;
use ros2_client::qos::{Durability, History};
use ros2_client::{ActionTypeName, MessageTypeName, Node, Publisher, QosProfile, RmwRequestId};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// The action's name under the node's namespace.
pub const ACTION: &str = "compute_stability_chart";
/// The latched topic's name under the node's namespace.
pub const TOPIC: &str = "stability_chart";
/// Least time between two feedback messages.
pub const FEEDBACK_INTERVAL: Duration = Duration::from_millis(50);
/// Goals that may wait behind the running one; more are rejected.
pub const MAX_WAITING: usize = 4;
/// Finished goals whose results are kept for late GetResult requests.
pub const KEPT_RESULTS: usize = 8;

type Server = ActionServer<StabilityChartGoal, StabilityChartResult, StabilityChartFeedback>;

/// The action server and the latched chart publisher.
pub struct Endpoints {
    server: Server,
    latched: Publisher<Chart>,
    /// "action …, latching …" with the resolved names, for the start-up log line.
    pub names: String,
}

/// QoS of the action's feedback topic: reliable, volatile, keep last 10 (rclpy's default).
pub fn feedback_qos() -> QosProfile {
    QosProfile::publisher_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Creates `~/compute_stability_chart` and `~/stability_chart`, named through `names`
/// (remapping): the action's three services with `service_qos`, its status topic and
/// `~/stability_chart` with `latched_qos` (the node's reliable, transient-local, keep-last-1),
/// its feedback with [`feedback_qos`].
pub fn create(
    node: &mut Node,
    names: &Resolver,
    service_qos: &QosProfile,
    latched_qos: &QosProfile,
) -> Result<Endpoints, String> {
    let action = format!("~/{ACTION}");
    let topic = format!("~/{TOPIC}");
    let action_name = names.action_name(&action).map_err(|e| e.to_string())?;
    let topic_name = names.topic_name(&topic).map_err(|e| e.to_string())?;
    let described = format!(
        "action {}, latching {}",
        names.action(&action).unwrap_or_default(),
        names.topic(&topic).unwrap_or_default()
    );
    let qos = ActionServerQosPolicies {
        goal_service: service_qos.clone(),
        result_service: service_qos.clone(),
        cancel_service: service_qos.clone(),
        feedback_publisher: feedback_qos(),
        status_publisher: latched_qos.clone(),
    };
    let server = node
        .create_action_server(
            ros2_client::ServiceMapping::Enhanced,
            &action_name,
            &ActionTypeName::new(PACKAGE, "StabilityChart"),
            qos,
        )
        .map_err(|e| format!("action {ACTION}: {e:?}"))?;
    let qos = latched_qos.clone();
    let topic = node
        .create_topic(&topic_name, MessageTypeName::new(PACKAGE, "Chart"), &qos)
        .map_err(|e| format!("topic {TOPIC}: {e:?}"))?;
    let latched = node
        .create_publisher(&topic, Some(qos))
        .map_err(|e| format!("publisher {TOPIC}: {e:?}"))?;
    Ok(Endpoints {
        server,
        latched,
        names: described,
    })
}

/// Starts the worker thread and the protocol task.
pub fn spawn(endpoints: Endpoints, bridge: Arc<Bridge>, log: Log) -> Result<(), String> {
    let (work_tx, work_rx) = std::sync::mpsc::channel::<Work>();
    let (event_tx, event_rx) = mpsc::unbounded_channel();
    std::thread::Builder::new()
        .name("chart-worker".into())
        .spawn(move || worker(work_rx, event_tx, step_delay()))
        .map_err(|e| format!("cannot start the chart worker: {e}"))?;
    let server = Arc::new(endpoints.server);
    let (req_tx, req_rx) = mpsc::channel(REQUEST_QUEUE);
    spawn_receivers(&server, &req_tx, &log);
    let protocol = Protocol {
        server,
        latched: endpoints.latched,
        goals: Vec::new(),
        work: work_tx,
        bridge,
        log,
        pending: None,
        last_feedback: None,
        finished: 0,
    };
    tokio::spawn(protocol.run(req_rx, event_rx));
    Ok(())
}

/// Requests of the three services, as they arrive.
enum Incoming {
    Goal(RmwRequestId, SendGoalRequest<StabilityChartGoal>),
    Cancel(RmwRequestId, CancelGoalRequest),
    Result(RmwRequestId, GetResultRequest),
}

/// Requests waiting for the protocol task (small structs). Only when this many wait does a
/// receiver stop taking requests out of its DDS reader.
const REQUEST_QUEUE: usize = 1024;

/// One task per service takes each request out of its DDS reader the moment it arrives (RustDDS
/// drops samples a reader leaves untaken too long, docs/ros.md) and queues it for the protocol
/// task, in arrival order.
fn spawn_receivers(server: &Arc<Server>, tx: &mpsc::Sender<Incoming>, log: &Log) {
    macro_rules! receiver {
        ($method:ident, $variant:ident, $what:literal) => {{
            let (server, tx, log) = (Arc::clone(server), tx.clone(), log.clone());
            tokio::spawn(async move {
                loop {
                    match server.$method().await {
                        Ok((id, req)) => {
                            if tx.send(Incoming::$variant(id, req)).await.is_err() {
                                return;
                            }
                        }
                        Err(e) => {
                            log.warn(&format!("{ACTION}: bad {} request: {e:?}", $what));
                            // a reader that keeps failing must not spin
                            tokio::time::sleep(Duration::from_millis(100)).await;
                        }
                    }
                }
            });
        }};
    }
    receiver!(async_receive_goal, Goal, "goal");
    receiver!(async_receive_cancel_request, Cancel, "cancel");
    receiver!(async_receive_result_request, Result, "result");
}

/// One goal for the worker.
struct Work {
    id: GoalId,
    goal: StabilityChartGoal,
    params: crate::model::WheelsetParams,
    /// Both curves, the fold curve with the parameter set's continuation settings (as the CLI).
    settings: chart::ChartSettings,
    pid: ParamsId,
    cancel: Arc<AtomicBool>,
}

/// What the worker reports.
enum Event {
    Started(GoalId),
    Progress(GoalId, Box<StabilityChartFeedback>),
    Finished(GoalId, GoalStatusEnum, Box<Chart>),
}

/// Computes the goals one at a time, in the order they were accepted.
/// Environment variable, for tests only: milliseconds (at most 1000) the worker sleeps at every
/// progress report (every continuation step). The Hopf curve of 1000 values takes about 15 ms,
/// too short to cancel a goal mid-way or to see a second goal wait from a test; the numbers are
/// not affected.
pub const STEP_DELAY_ENV: &str = "HOPF_WHEELSET_TEST_CHART_STEP_DELAY_MS";

fn step_delay() -> Duration {
    std::env::var(STEP_DELAY_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .map_or(Duration::ZERO, |ms| Duration::from_millis(ms.min(1000)))
}

fn worker(rx: std::sync::mpsc::Receiver<Work>, tx: mpsc::UnboundedSender<Event>, delay: Duration) {
    for w in rx {
        if w.cancel.load(Ordering::SeqCst) {
            // cancelled while waiting: the protocol task has answered it already
            continue;
        }
        let _ = tx.send(Event::Started(w.id));
        let t = Instant::now();
        let req = w.goal.request();
        let mut progress = |p: &chart::ChartProgress| {
            let _ = tx.send(Event::Progress(w.id, Box::new(p.into())));
            if !delay.is_zero() {
                std::thread::sleep(delay);
            }
        };
        let cancelled = || w.cancel.load(Ordering::SeqCst);
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            chart::compute_chart_with(&w.params, &req, &w.settings, &mut progress, &cancelled)
        }));
        let secs = t.elapsed().as_secs_f64();
        let (status, msg) = match run {
            Ok(Ok(c)) => {
                let (status, text) = if c.complete {
                    (
                        GoalStatusEnum::Succeeded,
                        format!("done: {} chart points in {secs:.3} s", c.points.len()),
                    )
                } else if cancelled() {
                    (
                        GoalStatusEnum::Canceled,
                        format!(
                            "cancelled after {secs:.3} s: partial chart ({} of {} chart points, {} Hopf-curve points, {} fold-curve points)",
                            c.points.len(),
                            req.points,
                            c.hopf_curve.len(),
                            c.fold_curve.len()
                        ),
                    )
                } else {
                    // the Hopf curve ended before the range's last value: a partial chart
                    // that is not what the goal asked for
                    (
                        GoalStatusEnum::Aborted,
                        format!(
                            "ended after {secs:.3} s: partial chart ({} of {} chart points); the Hopf curve ended {}",
                            c.points.len(),
                            req.points,
                            c.hopf_curve_end
                        ),
                    )
                };
                (status, Chart::from_chart(&w.goal, w.pid, &c, text, secs))
            }
            Ok(Err(e)) => (
                GoalStatusEnum::Aborted,
                Chart::empty(&w.goal, w.pid, format!("failed: {e}")),
            ),
            Err(_) => (
                GoalStatusEnum::Aborted,
                Chart::empty(
                    &w.goal,
                    w.pid,
                    "failed: the chart computation panicked".into(),
                ),
            ),
        };
        let _ = tx.send(Event::Finished(w.id, status, Box::new(msg)));
    }
}

/// One goal the server knows: active, or finished with its result kept.
struct Goal {
    id: GoalId,
    stamp: Time,
    status: GoalStatusEnum,
    cancel: Arc<AtomicBool>,
    goal: StabilityChartGoal,
    pid: ParamsId,
    result: Option<StabilityChartResult>,
    /// GetResult requests waiting for the result.
    waiting: Vec<RmwRequestId>,
    /// Order of finishing (for keeping the last [`KEPT_RESULTS`]).
    finished: u64,
}

impl Goal {
    fn active(&self) -> bool {
        matches!(
            self.status,
            GoalStatusEnum::Accepted | GoalStatusEnum::Executing | GoalStatusEnum::Canceling
        )
    }
}

struct Protocol {
    server: Arc<Server>,
    latched: Publisher<Chart>,
    goals: Vec<Goal>,
    work: std::sync::mpsc::Sender<Work>,
    bridge: Arc<Bridge>,
    log: Log,
    /// The latest feedback not yet published.
    pending: Option<(GoalId, StabilityChartFeedback)>,
    last_feedback: Option<Instant>,
    finished: u64,
}

impl Protocol {
    async fn run(
        mut self,
        mut requests: mpsc::Receiver<Incoming>,
        mut events: mpsc::UnboundedReceiver<Event>,
    ) {
        loop {
            // the pending feedback is due FEEDBACK_INTERVAL after the last one
            let due = self
                .last_feedback
                .map_or_else(tokio::time::Instant::now, |t| {
                    tokio::time::Instant::from_std(t + FEEDBACK_INTERVAL)
                });
            let pending = self.pending.is_some();
            tokio::select! {
                r = requests.recv() => match r {
                    Some(Incoming::Goal(id, req)) => self.on_goal(id, req),
                    Some(Incoming::Cancel(id, req)) => self.on_cancel(id, &req),
                    Some(Incoming::Result(id, req)) => self.on_result_request(id, req),
                    None => return,
                },
                ev = events.recv() => match ev {
                    Some(ev) => self.on_event(ev),
                    None => return,
                },
                _ = tokio::time::sleep_until(due), if pending => {}
            }
            self.flush_feedback(false);
        }
    }

    /// Why `goal` (id `id`) cannot be accepted now, if it cannot.
    fn refusal(
        &self,
        id: GoalId,
        goal: &StabilityChartGoal,
        params: &crate::model::WheelsetParams,
    ) -> Option<String> {
        if self.goals.iter().any(|g| g.id == id) {
            return Some("a goal with this id was sent before".into());
        }
        if let Err(e) = chart::validate_request(params, &goal.request()) {
            return Some(e.to_string());
        }
        let active = self.goals.iter().filter(|g| g.active()).count();
        (active > MAX_WAITING).then(|| {
            format!(
                "busy: one chart is being computed and {MAX_WAITING} goals are waiting (the most that may wait); send it again later"
            )
        })
    }

    fn on_goal(&mut self, req_id: RmwRequestId, req: SendGoalRequest<StabilityChartGoal>) {
        let job = self.bridge.current();
        let params = job.config.wheelset;
        let g = req.goal;
        let stamp = Time::now();
        if let Some(why) = self.refusal(req.goal_id, &g, &params) {
            // the goal's parameter name echoed cut (a goal may carry megabytes)
            self.log.warn(&format!(
                "{ACTION}: goal {:?} rejected (parameter `{}`, from {} to {}, {} points, log {}): {}",
                req.goal_id,
                super::log::clip(&g.parameter),
                g.from_value,
                g.to_value,
                g.points,
                g.log_spacing,
                super::log::clip_in(&why, &[&g.parameter])
            ));
            self.respond_goal(req_id, false, stamp);
            return;
        }
        let pid = ParamsId {
            revision: job.revision,
            hash: messages::parameters_hash(&job.config),
        };
        let cancel = Arc::new(AtomicBool::new(false));
        let waiting = self.goals.iter().filter(|x| x.active()).count();
        self.goals.push(Goal {
            id: req.goal_id,
            stamp,
            status: GoalStatusEnum::Accepted,
            cancel: Arc::clone(&cancel),
            goal: g.clone(),
            pid,
            result: None,
            waiting: vec![],
            finished: 0,
        });
        self.respond_goal(req_id, true, stamp);
        self.log.info(&format!(
            "{ACTION}: goal {:?} accepted: `{}` from {} to {}, {} points{} (parameter revision {}){}",
            req.goal_id,
            g.parameter,
            g.from_value,
            g.to_value,
            g.points,
            if g.log_spacing { ", log spaced" } else { "" },
            job.revision,
            if waiting > 0 { format!("; queued behind {waiting}") } else { String::new() }
        ));
        let work = Work {
            id: req.goal_id,
            goal: g,
            params,
            settings: chart::ChartSettings::from_branch(&job.config.branch),
            pid,
            cancel,
        };
        if self.work.send(work).is_err() {
            self.finish(
                req.goal_id,
                GoalStatusEnum::Aborted,
                None,
                "failed: the chart worker has stopped",
            );
        }
        self.publish_statuses();
    }

    fn respond_goal(&self, req_id: RmwRequestId, accepted: bool, stamp: Time) {
        if let Err(e) = self
            .server
            .send_goal_response(req_id, SendGoalResponse { accepted, stamp })
        {
            self.log
                .warn(&format!("{ACTION}: goal response failed: {e:?}"));
        }
    }

    fn on_cancel(&mut self, req_id: RmwRequestId, req: &CancelGoalRequest) {
        let info = req.goal_info();
        let targets: Vec<usize> = self
            .goals
            .iter()
            .enumerate()
            .filter(|(_, g)| {
                matches!(
                    g.status,
                    GoalStatusEnum::Accepted | GoalStatusEnum::Executing
                )
            })
            .filter(|(_, g)| cancel_selects(info, g.id, g.stamp))
            .map(|(i, _)| i)
            .collect();
        let mut canceling = Vec::with_capacity(targets.len());
        let mut not_started = Vec::new();
        for i in targets {
            let g = &mut self.goals[i];
            g.cancel.store(true, Ordering::SeqCst);
            canceling.push(GoalInfo {
                goal_id: g.id,
                stamp: g.stamp,
            });
            if g.status == GoalStatusEnum::Accepted {
                not_started.push(g.id);
            }
            g.status = GoalStatusEnum::Canceling;
        }
        let return_code = if !canceling.is_empty() {
            CancelGoalResponseEnum::None
        } else {
            match self.goals.iter().find(|g| g.id == info.goal_id) {
                _ if info.goal_id == GoalId::ZERO => CancelGoalResponseEnum::Rejected,
                None => CancelGoalResponseEnum::UnknownGoal,
                Some(g) if !g.active() => CancelGoalResponseEnum::GoalTerminated,
                Some(_) => CancelGoalResponseEnum::Rejected,
            }
        };
        self.log.info(&format!(
            "{ACTION}: cancel request for {:?}: {} goal(s) canceling ({return_code:?})",
            info.goal_id,
            canceling.len()
        ));
        let resp = CancelGoalResponse {
            return_code,
            goals_canceling: canceling,
        };
        if let Err(e) = self.server.send_cancel_response(req_id, resp) {
            self.log
                .warn(&format!("{ACTION}: cancel response failed: {e:?}"));
        }
        self.publish_statuses();
        for id in not_started {
            self.finish(
                id,
                GoalStatusEnum::Canceled,
                None,
                "cancelled before it started: no chart",
            );
        }
    }

    fn on_result_request(&mut self, req_id: RmwRequestId, req: GetResultRequest) {
        match self.goals.iter_mut().find(|g| g.id == req.goal_id) {
            Some(g) => match &g.result {
                Some(r) => {
                    let resp = GetResultResponse {
                        status: g.status,
                        result: r.clone(),
                    };
                    if let Err(e) = self.server.send_result(req_id, resp) {
                        self.log
                            .warn(&format!("{ACTION}: result response failed: {e:?}"));
                    }
                }
                None => g.waiting.push(req_id),
            },
            None => {
                let result = StabilityChartResult {
                    status_text: format!(
                        "unknown goal {:?}: never accepted, or finished longer ago than the last {KEPT_RESULTS} goals whose results are kept",
                        req.goal_id
                    ),
                    ..Default::default()
                };
                let resp = GetResultResponse {
                    status: GoalStatusEnum::Unknown,
                    result,
                };
                if let Err(e) = self.server.send_result(req_id, resp) {
                    self.log
                        .warn(&format!("{ACTION}: result response failed: {e:?}"));
                }
            }
        }
    }

    fn on_event(&mut self, ev: Event) {
        match ev {
            Event::Started(id) => {
                if let Some(g) = self.goals.iter_mut().find(|g| g.id == id) {
                    if g.status == GoalStatusEnum::Accepted {
                        g.status = GoalStatusEnum::Executing;
                        self.publish_statuses();
                    }
                }
            }
            Event::Progress(id, f) => {
                if let Some((pid, _)) = &self.pending {
                    if *pid != id {
                        self.flush_feedback(true);
                    }
                }
                self.pending = Some((id, *f));
            }
            Event::Finished(id, status, chart) => {
                if self.pending.as_ref().is_some_and(|(p, _)| *p == id) {
                    self.flush_feedback(true);
                }
                let text = chart.status_text.clone();
                self.finish(id, status, Some(*chart), &text);
            }
        }
    }

    /// Publishes the pending feedback if [`FEEDBACK_INTERVAL`] has passed (or `now`).
    fn flush_feedback(&mut self, now: bool) {
        let due = self
            .last_feedback
            .is_none_or(|t| t.elapsed() >= FEEDBACK_INTERVAL);
        if !(now || due) {
            return;
        }
        if let Some((id, f)) = self.pending.take() {
            if self.goals.iter().any(|g| g.id == id && g.active()) {
                if let Err(e) = self.server.send_feedback(id, f) {
                    self.log.warn(&format!("{ACTION}: feedback failed: {e:?}"));
                }
                self.last_feedback = Some(Instant::now());
            }
        }
    }

    /// Ends goal `id` with `status` and its result (`chart`, or an empty one saying `text`);
    /// answers the waiting GetResult requests; latches a complete chart.
    fn finish(&mut self, id: GoalId, status: GoalStatusEnum, chart: Option<Chart>, text: &str) {
        self.finished += 1;
        let order = self.finished;
        let Some(g) = self.goals.iter_mut().find(|g| g.id == id && g.active()) else {
            return;
        };
        let chart = chart.unwrap_or_else(|| Chart::empty(&g.goal, g.pid, text.to_string()));
        g.status = status;
        g.finished = order;
        let result = StabilityChartResult::from(chart.clone());
        for req_id in g.waiting.drain(..) {
            let resp = GetResultResponse {
                status,
                result: result.clone(),
            };
            if let Err(e) = self.server.send_result(req_id, resp) {
                self.log
                    .warn(&format!("{ACTION}: result response failed: {e:?}"));
            }
        }
        g.result = Some(result);
        self.log
            .info(&format!("{ACTION}: goal {id:?} {status:?}: {text}"));
        if status == GoalStatusEnum::Succeeded {
            if let Err(e) = self.latched.publish(chart) {
                self.log.warn(&format!("publishing {TOPIC} failed: {e:?}"));
            }
        }
        self.forget_old();
        self.publish_statuses();
    }

    /// Keeps the active goals and the last [`KEPT_RESULTS`] finished ones.
    fn forget_old(&mut self) {
        let mut done: Vec<u64> = self
            .goals
            .iter()
            .filter(|g| !g.active())
            .map(|g| g.finished)
            .collect();
        if done.len() <= KEPT_RESULTS {
            return;
        }
        done.sort_unstable();
        let oldest_kept = done[done.len() - KEPT_RESULTS];
        self.goals
            .retain(|g| g.active() || g.finished >= oldest_kept);
    }

    fn publish_statuses(&self) {
        let status_list = self
            .goals
            .iter()
            .map(|g| GoalStatus {
                goal_info: GoalInfo {
                    goal_id: g.id,
                    stamp: g.stamp,
                },
                status: g.status,
            })
            .collect();
        if let Err(e) = self
            .server
            .send_goal_statuses(GoalStatusArray { status_list })
        {
            self.log.warn(&format!("{ACTION}: status failed: {e:?}"));
        }
    }
}

/// Whether a CancelGoal request for `info` selects the goal `id` accepted at `stamp`
/// (`action_msgs/srv/CancelGoal`: zero id and zero stamp: every goal; zero id: every goal
/// accepted at or before the stamp; an id: that goal, and with a stamp also those accepted at
/// or before it).
pub fn cancel_selects(info: &GoalInfo, id: GoalId, stamp: Time) -> bool {
    let by_time = info.stamp != Time::ZERO && stamp <= info.stamp;
    if info.goal_id == GoalId::ZERO {
        info.stamp == Time::ZERO || by_time
    } else {
        info.goal_id == id || by_time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal_id(n: u8) -> GoalId {
        let mut b = [0u8; 16];
        b[15] = n;
        serde_json::from_value(serde_json::json!({ "uuid": b })).unwrap()
    }

    #[test]
    fn cancel_requests_select_as_action_msgs_says() {
        let a = goal_id(1);
        let b = goal_id(2);
        let t1 = Time::from_nanos(1_000);
        let t2 = Time::from_nanos(2_000);
        let all = GoalInfo {
            goal_id: GoalId::ZERO,
            stamp: Time::ZERO,
        };
        assert!(cancel_selects(&all, a, t1) && cancel_selects(&all, b, t2));
        let before = GoalInfo {
            goal_id: GoalId::ZERO,
            stamp: t1,
        };
        assert!(cancel_selects(&before, a, t1) && !cancel_selects(&before, b, t2));
        let one = GoalInfo {
            goal_id: b,
            stamp: Time::ZERO,
        };
        assert!(!cancel_selects(&one, a, t1) && cancel_selects(&one, b, t2));
        let one_and_before = GoalInfo {
            goal_id: b,
            stamp: t1,
        };
        assert!(cancel_selects(&one_and_before, a, t1) && cancel_selects(&one_and_before, b, t2));
    }

    #[test]
    fn the_cancel_requests_goal_is_read_back() {
        // vendored ros2-client patch A1: the field was crate-private with no accessor
        let id = goal_id(7);
        let info = GoalInfo {
            goal_id: id,
            stamp: Time::from_nanos(5_000_000_007),
        };
        let req = CancelGoalRequest::new(info.clone());
        assert_eq!(req.goal_info().goal_id, id);
        assert_eq!(req.goal_info().stamp, info.stamp);
    }
}
