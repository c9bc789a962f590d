//! Reliability of the node against real rclpy Jazzy peers (Fast DDS), inside the loopback-only
//! network namespace like `ros_interop.rs` (same harness, `tests/common`): many clients at
//! once, peers that vanish mid-transfer and come back under the same name, a node restart,
//! SIGINT/SIGTERM (also in the middle of a long sweep), and a parameter change in the middle of a
//! long sweep. Each test starts its own node on its own `ROS_DOMAIN_ID` (41–49).
#![cfg(feature = "ros")]

use crate::common::*;
use hopf_wheelset::config::Config;
use hopf_wheelset::ros::messages::parameters_hash;
use serde_json::Value;
use std::time::{Duration, Instant};

/// Bound on the time from SIGINT/SIGTERM to the node's exit. Shutting down is stopping the
/// spinner, dropping the DDS participant and at most the node's 1 s grace for a computation
/// still running (see `run_node`); 5 s leaves room for a loaded 2-core CI machine. A node that
/// waited for its sweep would take the whole sweep (> 20 s in `..._even_during_a_long_sweep`).
const SHUTDOWN_BOUND: Duration = Duration::from_secs(5);

/// The node's start-up set with `params` (`name`, value) applied, as the node hashes it.
fn hash_of(params: &[(&str, f64)]) -> u64 {
    let mut c = Config::default();
    for (n, v) in params {
        c.set(n, *v).unwrap();
    }
    parameters_hash(&c)
}

fn u(v: &Value) -> u64 {
    v.as_u64()
        .unwrap_or_else(|| panic!("not an unsigned integer: {v}"))
}

/// The load test's requests: (peer.py's `N@SPEED`, speed, samples).
const LOAD_REQUESTS: [(&str, &str, &str); 5] = [
    ("0@3.2", "3.2", "0"),
    ("20@3.3", "3.3", "20"),
    ("0@3.4", "3.4", "0"),
    ("0@4.0", "4.0", "0"),
    ("0@5.0", "5.0", "0"),
];
/// Clients of the load test, and calls each makes (1000 in all).
const LOAD_CLIENTS: usize = 20;
const LOAD_CALLS: usize = 50;
/// History depth of each client's request writer and reply reader. Every reply of the service
/// goes to every client's reply reader (one reply topic; each client keeps only its own), so
/// with rclpy's default depth of 10 a client's reply can be pushed out by the 19 others' before
/// rclpy takes it: against an rclpy server (Fast DDS at both ends) 0.9 % of 1000 such calls were
/// lost that way with depth 10 and none with 1000 (docs/ros.md). 100 covers 20 clients with room
/// to spare.
const CLIENT_DEPTH: usize = 100;
/// A measured call without an answer after this long is sent again (as a ROS client with a
/// timeout would), up to 3 times. Answers take 5–60 ms here, and a request the node has not
/// matched yet arrives at the writer's next heartbeat (3 s, docs/ros.md), so 5 s is a loss.
const CALL_TIMEOUT_S: f64 = 5.0;
/// How long the clients' runs may take: each client's calls one after another, none needing a
/// resend (`CALL_TIMEOUT_S` on a datagram lost once is the worst the test accepts per call),
/// with the node answering 20 clients: 50 calls × 3 s. A bound for the harness, not a
/// performance claim (the MEASURED line states the time).
const LOAD_DONE_WITHIN: std::time::Duration = std::time::Duration::from_secs(150);
/// Bound on the node's RSS growth over the 1000 measured calls (all clients already connected):
/// an answer is 1–2 kB and nothing per call is meant to be kept, so a leak of a few kB per call
/// would exceed it; the allocator and RustDDS's caches (64 samples per topic) grow by about 1 MB
/// here (0.8–1.3 MB measured).
const LOAD_GROWTH_KB: u64 = 5 * 1024;
/// Bound on the node's RSS growth from idle to after the load: the 20 extra DDS participants
/// (discovery data, matched request writers and reply readers, their buffers) and the calls
/// added 1–1.4 MB here. 20 MB is more than ten times that and about 1.3 times the idle node's
/// RSS: it catches per-participant state that blows up (say a send buffer per matched reader),
/// while a leak per call is caught by `LOAD_GROWTH_KB`.
const LOAD_TOTAL_GROWTH_KB: u64 = 20 * 1024;

#[test]
fn twenty_clients_calling_get_orbit_50_times_each_are_all_answered_without_memory_growth() {
    if !ready("load") {
        return;
    }
    let node = NodeProc::start(41, &[]);
    node.wait_log("continued branch:");
    let rss_idle = node.rss_kb();
    // each client a process of its own (its own DDS participant), as separate ROS nodes are;
    // each starts at a different request so the node sees a mix at any moment
    let mut clients: Vec<PeerProc> = (0..LOAD_CLIENTS)
        .map(|i| {
            let mut args: Vec<String> = ["--name", &format!("load_client_{i}"), "client"]
                .iter()
                .map(|s| s.to_string())
                .collect();
            args.push("/hopf_wheelset".into());
            for k in 0..LOAD_REQUESTS.len() {
                args.push(LOAD_REQUESTS[(i + k) % LOAD_REQUESTS.len()].0.into());
            }
            args.extend(["--calls".into(), LOAD_CALLS.to_string()]);
            args.extend(["--depth".into(), CLIENT_DEPTH.to_string()]);
            args.extend(["--call-timeout".into(), CALL_TIMEOUT_S.to_string()]);
            args.extend(["--retries".into(), "3".into()]);
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            PeerProc::start(node.domain, &args)
        })
        .collect();
    let mut lost_connection_calls = 0;
    for c in &mut clients {
        let r = c.wait_event("ready", |e| e["event"] == "ready");
        lost_connection_calls += u(&r["lost_connection_calls"]);
    }
    let rss_connected = node.rss_kb();
    let t0 = Instant::now();
    for c in &mut clients {
        c.send_line("go");
    }
    let mut latencies = Vec::new();
    let mut retried = Vec::new();
    let mut answers: std::collections::BTreeMap<String, Vec<Value>> = Default::default();
    let mut counts: std::collections::BTreeMap<String, u64> = Default::default();
    for (i, c) in clients.iter_mut().enumerate() {
        // 22 s on the idle machine (the MEASURED line); a loaded CI machine took over 40 s: the
        // bound is what the clients' own timeouts allow, every call answered at the last try
        let d = c.wait_event_within(0, "done", |e| e["event"] == "done", LOAD_DONE_WITHIN);
        assert_eq!(
            d["failures"].as_array().unwrap().len(),
            0,
            "client {i}: calls without a response: {}\nnode log:\n{}",
            d["failures"],
            node.log()
        );
        latencies.extend(d["latencies"].as_array().unwrap().iter().map(f));
        retried.extend(d["retried"].as_array().unwrap().iter().cloned());
        for (spec, list) in d["answers"].as_object().unwrap() {
            for a in list.as_array().unwrap() {
                *counts.entry(spec.clone()).or_default() += u(&a["count"]);
                let v = answers.entry(spec.clone()).or_default();
                if !v.contains(&a["answer"]) {
                    v.push(a["answer"].clone());
                }
            }
        }
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let rss_after = node.rss_kb();
    assert_eq!(latencies.len() + retried.len(), LOAD_CLIENTS * LOAD_CALLS);
    // No call may need a resend. Before the node took its requests out of the DDS reader at once
    // (`receive_orbit_requests` in src/ros/node.rs), 2–16 of the 1000 were lost in every run,
    // nearly all the first call of the clients last in RustDDS's GUID order: RustDDS received and
    // acknowledged them, then its reader cache's garbage collection dropped them untaken (seen on
    // the wire, docs/ros.md). Since then none in 9 runs. A lost UDP datagram is repaired within a
    // heartbeat (3 s), before the 5 s timeout; every client has at most one call outstanding, so at
    // most 20 requests ever wait in the reader, far from its 64.
    assert!(
        retried.is_empty(),
        "{} calls needed a resend: {retried:?}",
        retried.len()
    );
    assert_eq!(
        counts.values().sum::<u64>(),
        (LOAD_CLIENTS * LOAD_CALLS) as u64
    );
    for (spec, speed, samples) in LOAD_REQUESTS {
        // the node is deterministic: every one of the ~200 answers to a request is the same
        let got = &answers[spec];
        assert_eq!(got.len(), 1, "{spec}: {} different answers", got.len());
        let a = &got[0];
        assert_eq!(a["success"], Value::Bool(true), "{spec}: {}", a["message"]);
        assert_eq!(u(&a["parameters_revision"]), 0);
        let want = cli_args(&["orbit", "--json", "--speed", speed, "--samples", samples]);
        assert_same(
            &format!("{spec}.orbits"),
            &want["orbits"],
            &a["orbits"],
            &[],
        );
        for o in a["orbits"].as_array().unwrap() {
            assert_eq!(f(&o["speed"]), speed.parse::<f64>().unwrap());
            assert!(f(&o["period"]) > 0.0);
            assert_eq!(
                o["samples"].as_array().unwrap().len(),
                samples.parse::<usize>().unwrap()
            );
        }
    }
    latencies.sort_by(f64::total_cmp);
    let ms = |p: f64| 1e3 * quantile(&latencies, p);
    loud(&format!(
        "MEASURED load: {LOAD_CLIENTS} rclpy clients (one process each) x {LOAD_CALLS} get_orbit \
         calls = {} calls in {elapsed:.2} s ({:.0} calls/s), all answered correctly, {} of them \
         only after a resend ((call, attempts): {:?}); round trip of the others p50 {:.1} ms, p90 {:.1} ms, \
         p99 {:.1} ms, max {:.1} ms; connection calls lost and resent: {lost_connection_calls}; \
         node VmRSS idle {rss_idle} kB, clients connected {rss_connected} kB, after the calls \
         {rss_after} kB",
        LOAD_CLIENTS * LOAD_CALLS,
        (LOAD_CLIENTS * LOAD_CALLS) as f64 / elapsed,
        retried.len(),
        retried
            .iter()
            .map(|r| (u(&r["call"]), u(&r["attempts"])))
            .collect::<Vec<_>>(),
        ms(0.5),
        ms(0.9),
        ms(0.99),
        ms(1.0),
    ));
    assert!(
        rss_after.saturating_sub(rss_connected) < LOAD_GROWTH_KB,
        "VmRSS grew from {rss_connected} kB to {rss_after} kB over the calls"
    );
    assert!(
        rss_after.saturating_sub(rss_idle) < LOAD_TOTAL_GROWTH_KB,
        "VmRSS grew from {rss_idle} kB (idle) to {rss_after} kB"
    );
}

#[test]
fn a_peer_killed_mid_transfer_and_restarted_under_its_name_gets_everything_again() {
    if !ready("killed peer") {
        return;
    }
    // a large latched time series (20 000 samples, 800 kB) and a get_orbit call for 100 000
    // samples (4 MB, the most one answer carries): the peer dies while these are on their
    // way (in some runs the time series had arrived)
    let node = NodeProc::start(42, &["-p", "simulation_samples:=20000"]);
    node.wait_log("continued branch:");
    let mut victim = PeerProc::start(
        node.domain,
        &[
            "--name",
            "viewer",
            "hold",
            "/hopf_wheelset",
            "--orbit",
            "100000@3.3",
        ],
    );
    victim.wait_event("the get_orbit call sent", |e| e["event"] == "sent");
    std::thread::sleep(Duration::from_millis(300));
    victim.drain();
    let before_kill: Vec<String> = victim
        .events
        .iter()
        .filter(|e| e["event"] != "matched" && e["event"] != "sent")
        .map(|e| e["topic"].as_str().unwrap_or("response").to_string())
        .collect();
    victim.kill9();
    let killed_at = node.started.elapsed();

    // the same node name again, at once (the dead participant is still in the node's discovery
    // data until its lease runs out)
    let t = Instant::now();
    let got = peer(&node, &["--name", "viewer", "latched", "/hopf_wheelset"]);
    let latched_s = t.elapsed().as_secs_f64();
    let params = [("simulation_samples", "20000")];
    assert_same(
        "time_series",
        &cli("simulate", &params),
        &got["time_series"],
        &[],
    );
    assert_eq!(
        got["time_series"]["samples"].as_array().unwrap().len(),
        20000
    );
    let want = cli("branch", &params);
    assert_same(
        "branch.points",
        &want["points"],
        &got["branch"]["points"],
        &[],
    );
    assert_same("hopf_point", &want["hopf"], &got["hopf_point"], &[]);
    assert_eq!(
        u(&got["continued_branch"]["hopf"]["parameters_revision"]),
        0
    );
    let t = Instant::now();
    let again = peer(
        &node,
        &["--name", "viewer", "orbit", "/hopf_wheelset", "20@3.3"],
    );
    let orbit_s = t.elapsed().as_secs_f64();
    let r = &again["responses"][0];
    assert_eq!(r["success"], Value::Bool(true), "{}", r["message"]);
    let want = cli_args(&["orbit", "--json", "--speed", "3.3", "--samples", "20"]);
    assert_same("orbits", &want["orbits"], &r["orbits"], &[]);
    assert!(
        !node.log().contains("panicked"),
        "node log:\n{}",
        node.log()
    );
    loud(&format!(
        "MEASURED killed peer: SIGKILLed {:.2} s after node start having received {before_kill:?}; \
         the restarted peer `viewer` got the four latched results (time_series 800 kB) in \
         {latched_s:.2} s and a get_orbit answer in {orbit_s:.2} s (each incl. its rclpy start)",
        killed_at.as_secs_f64()
    ));
}

#[test]
fn a_restarted_node_reaches_its_old_subscribers_and_new_ones_again() {
    if !ready("node restart") {
        return;
    }
    let first = [("h3", 10.6)];
    let second = [("h3", 10.9)];
    let (h1, h2) = (hash_of(&first), hash_of(&second));
    assert_ne!(h1, h2);
    let mut node = NodeProc::start(43, &["-p", "h3:=10.6"]);
    node.wait_log("continued branch:");
    // a subscriber that stays through the restart
    let mut watcher = PeerProc::start(
        node.domain,
        &["--name", "watcher", "hold", "/hopf_wheelset"],
    );
    for topic in ["hopf_point", "branch", "continued_branch"] {
        watcher.wait_event(&format!("{topic} of the first node"), |e| {
            e["topic"] == topic && e["hash"].as_u64() == Some(h1)
        });
    }
    watcher.wait_event("time_series of the first node", |e| {
        e["topic"] == "time_series"
    });
    node.signal("TERM");
    let status = node.wait_exit(SHUTDOWN_BOUND);
    assert!(
        status.is_some_and(|s| s.success()),
        "SIGTERM: {status:?}\n{}",
        node.log()
    );
    watcher.drain();
    let seen_before = watcher.events.len();

    // a new node process on the same domain, other parameters
    let node = NodeProc::start(43, &["-p", "h3:=10.9"]);
    let from = seen_before;
    for topic in ["hopf_point", "branch", "continued_branch", "time_series"] {
        watcher.wait_event_from(from, &format!("{topic} of the second node"), |e| {
            e["topic"] == topic && (topic == "time_series" || e["hash"].as_u64() == Some(h2))
        });
    }
    let rematch_s = node.started.elapsed().as_secs_f64();
    watcher.drain();
    assert!(
        !watcher.events[from..]
            .iter()
            .any(|e| e["hash"].as_u64() == Some(h1)),
        "the first node's results after the restart: {:?}",
        &watcher.events[from..]
    );
    // and a late joiner gets the new node's results, as the CLI computes them
    let got = peer(&node, &["latched", "/hopf_wheelset"]);
    let want = cli("branch", &[("h3", "10.9")]);
    assert_same("branch.hopf", &want["hopf"], &got["branch"]["hopf"], &[]);
    assert_same(
        "branch.points",
        &want["points"],
        &got["branch"]["points"],
        &[],
    );
    assert_eq!(got["hopf_point"]["parameters_hash"].as_u64(), Some(h2));
    assert_same(
        "time_series",
        &cli("simulate", &[("h3", "10.9")]),
        &got["time_series"],
        &[],
    );
    loud(&format!(
        "MEASURED node restart: the subscriber that stayed got the new node's four latched \
         results {rematch_s:.2} s after the new node's start"
    ));
}

#[test]
fn sigint_and_sigterm_shut_down_cleanly_with_exit_code_0_even_during_a_long_sweep() {
    if !ready("signals") {
        return;
    }
    // idle (everything computed) and in the middle of a sweep that takes > 20 s (1000 orbits at
    // 2000 steps per period; `branch --json` with these takes longer than 20 s here)
    let long = ["-p", "epsilon_points:=1000", "-p", "steps_per_period:=2000"];
    let mut nodes: Vec<(&str, &str, NodeProc)> = vec![
        ("INT", "idle", NodeProc::start(44, &[])),
        ("TERM", "idle", NodeProc::start(45, &[])),
        ("INT", "sweeping", NodeProc::start(46, &long)),
        ("TERM", "sweeping", NodeProc::start(47, &long)),
    ];
    for (_, state, n) in &nodes {
        if *state == "idle" {
            n.wait_log("continued branch:");
        } else {
            n.wait_log("serving /hopf_wheelset/get_orbit");
        }
    }
    // the sweeps run (revision 0 starts at once); let them get going
    std::thread::sleep(Duration::from_millis(500));
    let mut report = Vec::new();
    for (sig, state, n) in &mut nodes {
        assert!(
            *state == "idle" || !n.log().contains("branch points up to"),
            "{state}: the sweep ended already:\n{}",
            n.log()
        );
        let t = Instant::now();
        n.signal(sig);
        let status = n.wait_exit(SHUTDOWN_BOUND);
        let dt = t.elapsed();
        assert!(
            status.is_some(),
            "SIG{sig} while {state}: still running after {SHUTDOWN_BOUND:?}\n{}",
            n.log()
        );
        let status = status.unwrap();
        assert_eq!(
            status.code(),
            Some(0),
            "SIG{sig} while {state}: {status:?}\n{}",
            n.log()
        );
        // the reader thread has the rest of stderr once the pipe closes
        std::thread::sleep(Duration::from_millis(100));
        assert!(n.log().contains("shutting down"), "{}", n.log());
        report.push(format!("SIG{sig} {state}: {:.3} s", dt.as_secs_f64()));
    }
    loud(&format!(
        "MEASURED signal to exit (code 0): {}",
        report.join(", ")
    ));
}

#[test]
fn a_change_in_the_middle_of_a_long_sweep_supersedes_it_and_nothing_stale_follows() {
    if !ready("supersede") {
        return;
    }
    // 4000 steps per period: a sweep of 80 orbits takes about 5 s, the continuation about 2 s
    let node = NodeProc::start(
        49,
        &["-p", "steps_per_period:=4000", "-p", "epsilon_points:=5"],
    );
    node.wait_log("continued branch:");
    // revision 1 (80 points) is superseded by revision 2 as soon as its first point streams;
    // revision 2's continuation by revision 3 as soon as revision 2's branch arrives
    let got = peer(
        &node,
        &[
            "supersede",
            "/hopf_wheelset",
            "epsilon_points",
            "80",
            "6",
            "7",
        ],
    );
    assert!(got["results"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r["successful"] == Value::Bool(true)));
    assert_eq!(u(&got["base"]), 0);
    let revs = |topic: &str| -> Vec<u64> {
        got["revisions"][topic]
            .as_array()
            .unwrap()
            .iter()
            .map(u)
            .collect()
    };
    for topic in ["hopf_point", "branch", "time_series", "continued_branch"] {
        let r = revs(topic);
        // ~/hopf_point comes first for every revision (revision 1's too: computed before it was
        // superseded) and again as each of its results is published: never decreasing
        if topic == "hopf_point" {
            assert!(
                r.windows(2).all(|w| w[0] <= w[1]),
                "{topic}: revisions must never decrease: {r:?} (order {})",
                got["order"]
            );
            assert_eq!(r.last(), Some(&3), "{topic}: {r:?}");
            continue;
        }
        assert!(
            r.windows(2).all(|w| w[0] < w[1]),
            "{topic}: revisions must only increase: {r:?} (order {})",
            got["order"]
        );
        assert_eq!(r.last(), Some(&3), "{topic}: {r:?}");
        assert!(
            !r.contains(&1),
            "{topic}: the superseded sweep was published: {r:?}"
        );
    }
    // the continuation of revision 2 (2 s) was superseded by revision 3 within milliseconds
    assert!(
        !revs("continued_branch").contains(&2),
        "continued_branch: {:?}",
        revs("continued_branch")
    );
    // ... and cancelled there: the sweep stopped long before its 80th orbit
    let log = node.log();
    let key = "parameter revision 1 superseded while computing: cancelled after ";
    let done: usize = log
        .split(key)
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no cancellation of revision 1 in the log:\n{log}"));
    assert!(done < 80, "revision 1 ran to {done} of 80 orbits");
    // the stream: revision 1's points stop once it is superseded, and none comes after a newer one
    let points: Vec<u64> = got["points"].as_array().unwrap().iter().map(u).collect();
    assert!(
        points.windows(2).all(|w| w[0] <= w[1]),
        "branch_point revisions out of order: {points:?}"
    );
    let n1 = points.iter().filter(|&&r| r == 1).count();
    assert!((1..80).contains(&n1), "{n1} points of the superseded sweep");
    assert_eq!(points.iter().filter(|&&r| r == 3).count(), 7);
    // the result is revision 3's, as the CLI computes it
    let want = cli(
        "branch",
        &[("steps_per_period", "4000"), ("epsilon_points", "7")],
    );
    assert_same(
        "branch.hopf",
        &want["hopf"],
        &got["last_branch"]["hopf"],
        &[],
    );
    assert_same(
        "branch.points",
        &want["points"],
        &got["last_branch"]["points"],
        &[],
    );
    loud(&format!(
        "MEASURED supersede: latched revisions hopf_point {:?} branch {:?} time_series {:?} \
         continued_branch {:?}; {n1} of revision 1's 80 points streamed before it was superseded \
         ({} before the change was sent), {done} computed before it was cancelled",
        revs("hopf_point"),
        revs("branch"),
        revs("time_series"),
        revs("continued_branch"),
        got["points_of_v1_before_v2"]
    ));
}

#[test]
fn twenty_parameter_clients_at_once_are_all_answered() {
    // The node's own parameter services (src/ros/param_services.rs) drain their requests as
    // they arrive. 20 rclpy clients (processes) × 20 GetParameters calls, all at once, each
    // answer checked by the peer; with a client depth of 100 (see `CLIENT_DEPTH`) none may go
    // unanswered within 10 s (answers take milliseconds; the first call of a client may wait
    // for a heartbeat, 3 s).
    if !ready("params_burst") {
        return;
    }
    let node = NodeProc::start(48, &[]);
    node.wait_log("parameter revision 0");
    let t0 = Instant::now();
    let domain = node.domain;
    let results: Vec<Value> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..20)
            .map(|i| {
                s.spawn(move || {
                    let name = format!("params_client_{i}");
                    peer_in(
                        domain,
                        &[
                            "--name",
                            &name,
                            "params_client",
                            "/hopf_wheelset",
                            "--calls",
                            "20",
                        ],
                    )
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap()
                    .unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()))
            })
            .collect()
    });
    let lost: u64 = results.iter().map(|r| u(&r["lost"])).sum();
    let mut lat: Vec<f64> = results
        .iter()
        .flat_map(|r| r["latencies"].as_array().unwrap().iter().map(f))
        .collect();
    lat.sort_by(|a, b| a.total_cmp(b));
    loud(&format!(
        "MEASURED parameter burst: 20 rclpy clients x 20 get_parameters in {:.2} s, {lost} \
         unanswered; round trip p50 {:.1} ms, p99 {:.1} ms, max {:.2} s",
        t0.elapsed().as_secs_f64(),
        1e3 * quantile(&lat, 0.5),
        1e3 * quantile(&lat, 0.99),
        lat.last().copied().unwrap_or(f64::NAN)
    ));
    assert_eq!(
        lost,
        0,
        "unanswered parameter calls; node log:\n{}",
        node.log()
    );
    assert_eq!(lat.len(), 400);
}
