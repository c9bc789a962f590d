//! The node's names and graph conventions against a real rclpy Jazzy + Fast DDS peer
//! (`tests/peer/graph_peer.py`): topic and service remapping as rcl does it, and what
//! `ros2 node info` / `ros2 topic info -v` show for the node.
//!
//! Like the other interop tests these run only inside a loopback-only network namespace
//! (`scripts/netns-run.sh cargo test --release --offline --test suite ros_graph::`); each test uses its
//! own `ROS_DOMAIN_ID` (120-129).
#![cfg(feature = "ros")]

use crate::common::*;
use hopf_wheelset::ros::args;
use hopf_wheelset::ros::names::Resolver;
use serde_json::{json, Value};
use std::process::{Command, Stdio};

/// Runs `graph_peer.py ARGS` on `domain`; its JSON.
fn graph_peer(domain: u16, args: &[&str]) -> Result<Value, String> {
    peer_script_in("graph_peer.py", domain, args)
}

/// One resolution case: node name, namespace, `-r` rules, topic names, service names.
type Case = (
    &'static str,
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
    &'static [&'static str],
);

const TOPICS: &[&str] = &[
    "~/hopf_point",
    "~/branch",
    "branch",
    "/branch",
    "~/get_orbit",
    "rel",
    "~/x",
    "hopf_wheelset/branch",
];
const SERVICES: &[&str] = &["~/get_orbit", "~/get_parameters", "~/x"];

const CASES: &[Case] = &[
    ("hopf_wheelset", "/", &[], TOPICS, SERVICES),
    (
        "hopf_wheelset",
        "/",
        &["~/hopf_point:=/rig/hopf"],
        TOPICS,
        SERVICES,
    ),
    // relative FROM: matches NS/branch, not the node's ~/branch
    (
        "hopf_wheelset",
        "/",
        &["branch:=/x/branch"],
        TOPICS,
        SERVICES,
    ),
    (
        "hopf_wheelset",
        "/rig",
        &[
            "hopf_wheelset/branch:=/x/branch",
            "~/hopf_point:=hopf",
            "branch:=/nope",
        ],
        TOPICS,
        SERVICES,
    ),
    // node-specific rules compare the final node name; the first match wins
    (
        "front",
        "/rig",
        &[
            "hopf_wheelset:~/branch:=z",
            "front:~/branch:=b",
            "/rig/front/branch:=c",
        ],
        TOPICS,
        SERVICES,
    ),
    (
        "hopf_wheelset",
        "/",
        &[
            "rostopic://~/get_orbit:=/t",
            "rosservice://~/get_parameters:=/p",
            "~/get_orbit:=o",
        ],
        TOPICS,
        SERVICES,
    ),
    (
        "hopf_wheelset",
        "/a/b",
        &["~/x:=~/y/z", "rel:=/abs", "/a/b/hopf_wheelset/branch:=c/d"],
        TOPICS,
        SERVICES,
    ),
];

/// Rules rcl refuses (and so must the node).
const BAD_RULES: &[&str] = &[
    "foo",
    "*:=x",
    "branch:=~",
    "~:=x",
    "branch:=9x",
    "branch:=a//b",
    "branch:=",
    "branch:=/a/",
    "a__b:=c",
    "branch:={node}/x",
];

#[test]
fn remap_rules_resolve_as_rclpy_resolves_them() {
    if !ready("remap_rules_resolve_as_rclpy_resolves_them") {
        return;
    }
    let mut cases: Vec<Value> = CASES
        .iter()
        .map(|(node, ns, rules, topics, services)| {
            json!({"node": node, "ns": ns, "rules": rules, "topics": topics, "services": services})
        })
        .collect();
    for bad in BAD_RULES {
        cases.push(json!({"node": "hopf_wheelset", "ns": "/", "rules": [bad], "topics": [], "services": []}));
    }
    let got = graph_peer(120, &["resolve", &Value::Array(cases).to_string()]).unwrap();
    let got = got.as_array().unwrap();
    let mut compared = 0;
    for (i, (node, ns, rules, topics, services)) in CASES.iter().enumerate() {
        let rclpy = &got[i];
        assert!(
            rclpy.get("error").is_none(),
            "rclpy refused {rules:?}: {rclpy}"
        );
        let mut argv = vec!["--ros-args"];
        for r in rules.iter() {
            argv.extend(["-r", r]);
        }
        let parsed = args::parse(&argv).unwrap_or_else(|e| panic!("{rules:?}: {e}"));
        let names = Resolver::new(node, ns, parsed.remaps);
        for t in topics.iter() {
            let want = rclpy["topics"][t]
                .as_str()
                .unwrap_or_else(|| panic!("{rclpy}"));
            assert_eq!(
                names.topic(t).unwrap(),
                want,
                "topic {t} of /{node} in {ns} with {rules:?}"
            );
            compared += 1;
        }
        for s in services.iter() {
            let want = rclpy["services"][s].as_str().unwrap();
            assert_eq!(
                names.service(s).unwrap(),
                want,
                "service {s} of /{node} in {ns} with {rules:?}"
            );
            compared += 1;
        }
    }
    for (j, bad) in BAD_RULES.iter().enumerate() {
        let rclpy = &got[CASES.len() + j];
        assert!(
            rclpy.get("error").is_some(),
            "rclpy accepted `-r {bad}`: {rclpy}"
        );
        let e = args::parse(["--ros-args", "-r", bad])
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("`-r {bad}`")), "{e}");
    }
    assert_eq!(compared, CASES.len() * (TOPICS.len() + SERVICES.len()));
}

#[test]
fn remapped_topics_and_services_carry_the_data_and_show_in_the_nodes_graph() {
    if !ready("remapped_topics_and_services") {
        return;
    }
    let node = NodeProc::start(
        121,
        &[
            "-r",
            "__ns:=/rig",
            "-r",
            "~/hopf_point:=hopf",
            "--remap",
            "hopf_wheelset/branch:=/x/branch",
            "-r",
            "branch:=/nope",
            "-r",
            "rosservice://~/get_orbit:=/rig/orbit",
        ],
    );
    let line = node.wait_log("publishing ");
    assert!(
        line.contains("/rig/hopf, /x/branch, /rig/hopf_wheelset/branch_point")
            && line.contains("serving /rig/orbit"),
        "{line}"
    );
    node.wait_log("parameter revision 0: continued branch");
    let got = graph_peer(
        121,
        &[
            "endpoints",
            "/rig/hopf_wheelset",
            "--pub",
            "/rig/hopf",
            "--pub",
            "/x/branch",
            "--srv",
            "/rig/orbit",
            "--take",
            "/rig/hopf:HopfPoint",
            "--take",
            "/x/branch:Branch",
            "--orbit",
            "/rig/orbit",
        ],
    )
    .unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()));
    // what `ros2 node info /rig/hopf_wheelset` lists
    let pubs = got["publishers"].as_object().unwrap();
    for t in [
        "/rig/hopf",
        "/x/branch",
        "/rig/hopf_wheelset/branch_point",
        "/rig/hopf_wheelset/time_series",
        "/rig/hopf_wheelset/continued_branch",
    ] {
        assert!(pubs.contains_key(t), "{t} not published: {pubs:?}");
    }
    for t in [
        "/rig/hopf_wheelset/hopf_point",
        "/rig/hopf_wheelset/branch",
        "/nope",
    ] {
        assert!(!pubs.contains_key(t), "{t} still published: {pubs:?}");
    }
    assert_eq!(
        pubs["/rig/hopf"],
        json!(["hopf_wheelset_msgs/msg/HopfPoint"])
    );
    let srvs = got["services"].as_object().unwrap();
    assert!(srvs.contains_key("/rig/orbit"), "{srvs:?}");
    assert!(
        !srvs.contains_key("/rig/hopf_wheelset/get_orbit"),
        "{srvs:?}"
    );
    // the parameter services stay at ~/ (no rule names them)
    assert!(
        srvs.contains_key("/rig/hopf_wheelset/get_parameters"),
        "{srvs:?}"
    );
    // and the data flows on the remapped names
    assert_eq!(got["taken"]["/rig/hopf"]["parameters_revision"], 0);
    assert_eq!(got["taken"]["/x/branch"]["parameters_revision"], 0);
    assert_eq!(got["orbit"]["success"], true, "{}", got["orbit"]);
    assert_eq!(got["orbit"]["orbits"], 1);
}

#[test]
fn a_bad_remap_rule_stops_the_node_naming_the_rule_and_the_reason() {
    // refused while parsing the command line, before any DDS participant exists
    for (rule, why) in [
        ("foo", "no `:=`"),
        ("~/hopf_point:=9lives", "starts with a digit"),
        ("*:=x", "wildcard `*` is not supported"),
        ("branch:=a//b", "empty name component"),
    ] {
        let out = Command::new(BIN)
            .args(["node", "--ros-args", "-r", rule])
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "-r {rule}: {err}");
        assert!(
            err.contains(&format!("remap rule `-r {rule}`")) && err.contains(why),
            "-r {rule}: {err}"
        );
    }
}

/// Issue 25: a remap rule that renamed none of the node's names is warned about (stderr and
/// `/rosout`, level WARN), once per rule, naming the rule and why: an unquoted
/// `-r ~/forward_speed:=…` as bash passes it (`~` expanded to `$HOME`), with the quoted rule to
/// write instead; a relative FROM for a private name; a rule for another node. A rule that
/// renamed a name is not named.
#[test]
fn a_remap_rule_that_matched_no_name_is_warned_about_naming_it() {
    if !ready("a_remap_rule_that_matched_no_name") {
        return;
    }
    let mut cmd = Command::new(BIN);
    cmd.env("HOME", "/home/tester").args([
        "node",
        "--ros-args",
        "-r",
        "/home/tester/forward_speed:=/vehicle/speed",
        "-r",
        "~/hunting_state:=/vehicle/hunting",
        "-r",
        "forward_speed:=/u",
        "-r",
        "other:~/branch:=/w",
    ]);
    let node = NodeProc::spawn(cmd, 126);
    let started = node.wait_log("monitoring: forward speed from");
    let want = [
        "remap rule `-r /home/tester/forward_speed:=/vehicle/speed` matched no name of this node: no topic, service or action of this node is `/home/tester/forward_speed` (the shell expanded an unquoted `~` to the home directory: quote the rule, -r '~/forward_speed:=/vehicle/speed')",
        "remap rule `-r forward_speed:=/u` matched no name of this node: no topic, service or action of this node is `/forward_speed`",
        "remap rule `-r other:~/branch:=/w` matched no name of this node: it is for node `other`, and this node is `hopf_wheelset`",
    ];
    let log = node.log();
    let warned: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("matched no name"))
        .collect();
    assert_eq!(warned.len(), want.len(), "{log}");
    for (line, w) in warned.iter().zip(want) {
        assert!(
            line.contains("WARN") && line.ends_with(w),
            "`{line}` is not `{w}`"
        );
    }
    // the rule that renamed a name is not named, and it renamed it
    assert!(!log.contains("`-r ~/hunting_state"), "{log}");
    assert!(started.contains("publishing /vehicle/hunting"), "{started}");
    // the same warnings on /rosout, as WARN (30)
    let got =
        graph_peer(126, &["rosout", "hopf_wheelset", "--linger", "0.5"]).unwrap_or_else(|e| {
            panic!(
                "{e}
node log:
{}",
                node.log()
            )
        });
    let records = got["records"].as_array().unwrap();
    for w in want {
        let r: Vec<&Value> = records.iter().filter(|r| r["msg"] == w).collect();
        assert_eq!(r.len(), 1, "`{w}` on /rosout: {records:?}");
        assert_eq!(r[0]["level"], 30, "{:?}", r[0]);
    }
}

/// The RIHS01 hash the node computes for `ty` (`pkg/msg/Type`, `pkg/srv/Service`).
fn rihs01(ty: &str) -> String {
    hopf_wheelset::ros::type_hash::rihs01(ty).unwrap()
}

/// The RIHS01 hash rosidl wrote for `ty` (`hopf_wheelset_msgs/msg/Type` or `…/srv/Service`)
/// when `scripts/setup-peer.sh` built `msg/`: `share/hopf_wheelset_msgs/{msg,srv}/T.json`.
fn rosidls_hash(ty: &str) -> String {
    let (_, rest) = ty.split_once('/').unwrap();
    let json = root()
        .join(".peer/install/share/hopf_wheelset_msgs")
        .join(format!("{rest}.json"));
    let text = std::fs::read_to_string(&json).unwrap_or_else(|e| panic!("{}: {e}", json.display()));
    let v: Value = serde_json::from_str(&text).unwrap();
    let hashes = v["type_hashes"].as_array().unwrap();
    let h = hashes.iter().find(|h| h["type_name"] == ty);
    h.and_then(|h| h["hash_string"].as_str())
        .unwrap_or_else(|| panic!("no hash of {ty} in {}", json.display()))
        .to_string()
}

#[test]
fn every_endpoint_announces_its_type_hash_as_rmw_fastrtps_does() {
    if !ready("every_endpoint_announces_its_type_hash") {
        return;
    }
    let node = NodeProc::start(122, &[]);
    node.wait_log("parameter revision 0: continued branch");
    let topics = [
        (
            "/hopf_wheelset/hopf_point",
            "hopf_wheelset_msgs/msg/HopfPoint",
        ),
        ("/hopf_wheelset/branch", "hopf_wheelset_msgs/msg/Branch"),
        (
            "/hopf_wheelset/branch_point",
            "hopf_wheelset_msgs/msg/BranchPoint",
        ),
        (
            "/hopf_wheelset/time_series",
            "hopf_wheelset_msgs/msg/TimeSeries",
        ),
        (
            "/hopf_wheelset/continued_branch",
            "hopf_wheelset_msgs/msg/ContinuedBranch",
        ),
        ("/parameter_events", "rcl_interfaces/msg/ParameterEvent"),
        ("/rosout", "rcl_interfaces/msg/Log"),
    ];
    let services = [
        (
            "/hopf_wheelset/get_orbit",
            "hopf_wheelset_msgs/srv/GetOrbit",
        ),
        (
            "/hopf_wheelset/get_parameters",
            "rcl_interfaces/srv/GetParameters",
        ),
        (
            "/hopf_wheelset/set_parameters_atomically",
            "rcl_interfaces/srv/SetParametersAtomically",
        ),
    ];
    let mut args = vec!["endpoints", "/hopf_wheelset"];
    for (t, _) in &topics {
        args.extend(["--pub", t]);
    }
    for (s, _) in &services {
        args.extend(["--srv", s]);
    }
    let got = graph_peer(122, &args).unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()));
    let ours = |list: &Value| -> Vec<Value> {
        list.as_array()
            .unwrap()
            .iter()
            .filter(|i| {
                i["node_name"] == "hopf_wheelset" || i["node_name"] == "_NODE_NAME_UNKNOWN_"
            })
            .cloned()
            .collect()
    };
    // `ros2 topic info -v`: "Topic type hash: RIHS01_…", not INVALID
    for (t, ty) in topics {
        let pubs = ours(&got["topics"][t]["publishers"]);
        assert_eq!(pubs.len(), 1, "{t}: {}", got["topics"][t]);
        assert_eq!(pubs[0]["node_name"], "hopf_wheelset", "{t}: {}", pubs[0]);
        assert_eq!(pubs[0]["topic_type"], ty, "{t}");
        assert_eq!(pubs[0]["topic_type_hash"], rihs01(ty), "{t}: {}", pubs[0]);
        if ty.starts_with("hopf_wheelset_msgs/") {
            // what rosidl computed for the interface package built from msg/
            assert_eq!(pubs[0]["topic_type_hash"], rosidls_hash(ty), "{t}");
        }
    }
    // a service's request reader and reply writer carry the service type's hash
    for (s, ty) in services {
        let e = &got["service_endpoints"][s];
        let (readers, writers) = (ours(&e["request_readers"]), ours(&e["reply_writers"]));
        assert_eq!((readers.len(), writers.len()), (1, 1), "{s}: {e}");
        for i in readers.iter().chain(&writers) {
            assert_eq!(i["topic_type_hash"], rihs01(ty), "{s}: {i}");
            if ty.starts_with("hopf_wheelset_msgs/") {
                assert_eq!(i["topic_type_hash"], rosidls_hash(ty), "{s}: {i}");
            }
        }
    }
}

#[test]
fn parameter_events_and_rosout_have_rcls_qos_and_rosout_its_history() {
    if !ready("parameter_events_and_rosout_have_rcls_qos") {
        return;
    }
    let node = NodeProc::start(123, &[]);
    node.wait_log("parameter revision 0: continued branch");
    let got = graph_peer(
        123,
        &[
            "endpoints",
            "/hopf_wheelset",
            "--pub",
            "/parameter_events",
            "--pub",
            "/rosout",
            "--take",
            "/hopf_wheelset/hopf_point:HopfPoint",
        ],
    )
    .unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()));
    let qos_of = |t: &str| {
        let pubs = got["topics"][t]["publishers"].as_array().unwrap();
        let ours: Vec<&Value> = pubs
            .iter()
            .filter(|i| i["node_name"] == "hopf_wheelset")
            .collect();
        assert_eq!(ours.len(), 1, "{t}: {pubs:?}");
        ours[0]["qos"].clone()
    };
    // rmw_qos_profile_parameter_events: reliable, volatile (keep last 1000: the depth of a
    // remote writer is not announced, rclpy shows `unknown`)
    let pe = qos_of("/parameter_events");
    assert_eq!(pe["reliability"], "reliable", "{pe}");
    assert_eq!(pe["durability"], "volatile", "{pe}");
    // rcl_qos_profile_rosout_default: reliable, transient local, lifespan 10 s (keep last 1000)
    let ro = qos_of("/rosout");
    assert_eq!(ro["reliability"], "reliable", "{ro}");
    assert_eq!(ro["durability"], "transient_local", "{ro}");
    assert_eq!(ro["lifespan_s"], 10.0, "{ro}");
    // no /clock subscription without use_sim_time (the node subscribes to nothing), and the
    // message stamps are the system time
    let subs = got["subscriptions"].as_object().unwrap();
    assert!(!subs.contains_key("/clock"), "{subs:?}");
    let hp = &got["taken"]["/hopf_wheelset/hopf_point"];
    let lag = f(&hp["received_at"]) - f(&hp["stamp"]);
    assert!((0.0..60.0).contains(&lag), "stamp {} s before arrival", lag);

    // /rosout history: a late joiner gets every line of the last 10 s (keep last 1000): five
    // warnings logged just before it subscribes, all five received (keep last 1: one)
    let late = graph_peer(
        123,
        &[
            "rosout",
            "hopf_wheelset",
            "--linger",
            "1.0",
            "--provoke",
            "5",
        ],
    )
    .unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()));
    let records = late["records"].as_array().unwrap();
    let refusals = records
        .iter()
        .filter(|r| {
            r["msg"]
                .as_str()
                .is_some_and(|m| m.contains("atomic parameter change refused"))
        })
        .count();
    assert_eq!(
        refusals,
        5,
        "{} /rosout records for a late joiner: {records:?}\nnode log:\n{}",
        records.len(),
        node.log()
    );
    // ... and none older than the 10 s lifespan
    let idle_from = std::time::Instant::now();
    node.wait_log("no other node named /hopf_wheelset on the graph");
    let last = std::time::Instant::now();
    std::thread::sleep(std::time::Duration::from_secs(11).saturating_sub(last - idle_from));
    let later = graph_peer(123, &["rosout", "hopf_wheelset", "--linger", "1.0"]).unwrap();
    let old: Vec<&Value> = later["records"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| f(&r["age_s"]) > 10.5)
        .collect();
    assert!(old.is_empty(), "records past their 10 s lifespan: {old:?}");
}

#[test]
fn with_use_sim_time_the_node_subscribes_clock_and_stamps_follow_it() {
    if !ready("with_use_sim_time_the_node_subscribes_clock") {
        return;
    }
    let node = NodeProc::start(124, &["-p", "use_sim_time:=true"]);
    node.wait_log("parameter revision 0: continued branch");
    let got = graph_peer(
        124,
        &[
            "clock",
            "/hopf_wheelset",
            "--sec",
            "1234.5",
            "--refuse",
            "use_sim_time=false",
            "--set",
            "epsilon_points=12",
        ],
    )
    .unwrap_or_else(|e| panic!("{e}\nnode log:\n{}", node.log()));
    // the node's own /clock subscription, as rclcpp's TimeSource makes it
    let subs = got["clock_subscription"].as_array().unwrap();
    let ours: Vec<&Value> = subs
        .iter()
        .filter(|s| s["node_name"] == "hopf_wheelset")
        .collect();
    assert_eq!(ours.len(), 1, "{subs:?}");
    assert_eq!(ours[0]["topic_type"], "rosgraph_msgs/msg/Clock");
    assert_eq!(ours[0]["reliability"], "best_effort");
    assert_eq!(
        ours[0]["topic_type_hash"],
        rihs01("rosgraph_msgs/msg/Clock")
    );
    // the stamp of a result computed after /clock said 1234.5 s is 1234.5 s
    assert_eq!(got["set"]["successful"], true, "{}", got["set"]);
    assert_eq!(got["revision"], 1);
    assert_eq!(f(&got["stamp"]), 1234.5, "{got}");
    // use_sim_time is read at start-up: switching it later is refused, saying so
    assert_eq!(got["refused"]["successful"], false, "{}", got["refused"]);
    let why = got["refused"]["reason"].as_str().unwrap();
    assert!(
        why.contains("use_sim_time") && why.contains("start-up"),
        "{why}"
    );
}

/// The lines of the ```LANG block of docs/ros.md that follows `heading`, continuations
/// (`\` at the end) joined, comments and blank lines dropped.
fn docs_block(heading: &str, lang: &str) -> Vec<String> {
    let text = std::fs::read_to_string(root().join("docs/ros.md")).unwrap();
    let from = text
        .find(heading)
        .unwrap_or_else(|| panic!("no `{heading}` in docs/ros.md"));
    let open = format!("```{lang}\n");
    let start = from + text[from..].find(&open).unwrap() + open.len();
    let body = &text[start..start + text[start..].find("```").unwrap()];
    let mut lines = Vec::new();
    let mut cur = String::new();
    for l in body.lines() {
        if lang == "bash" && (l.trim_start().starts_with('#') || l.trim().is_empty()) {
            continue;
        }
        match l.strip_suffix('\\') {
            Some(head) if lang == "bash" => cur.push_str(head),
            _ => {
                cur.push_str(l);
                lines.push(std::mem::take(&mut cur));
            }
        }
    }
    lines
}

#[test]
fn the_run_and_rclpy_lines_of_docs_ros_md_work_as_written() {
    if !ready("the_run_and_rclpy_lines_of_docs_ros_md") {
        return;
    }
    // "Run the node": the ROS-style line, word for word (from the repository's root)
    let run = docs_block("### Run the node", "bash");
    let line = run
        .iter()
        .find(|l| l.contains("--params-file params/hopf_wheelset.yaml"))
        .expect("the --ros-args line of `Run the node`");
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(words[0], "./target/release/hopf-wheelset", "{line}");
    let mut cmd = Command::new(BIN);
    cmd.args(&words[1..]).current_dir(root());
    let node = NodeProc::spawn(cmd, 125);
    node.wait_log("parameter revision 0");
    let got = peer(&node, &["graph", "/rig/front"]);
    // the two overrides over the file (which holds the defaults), on the renamed node
    assert_eq!(f(&got["parameters"]["h3"]["double"]), 20.7, "{line}");
    assert_eq!(got["parameters"]["epsilon_points"]["integer"], 40, "{line}");
    drop(node);

    // "From rclpy": the snippet as written, against a node of the default name
    let node = NodeProc::start(125, &[]);
    node.wait_log("parameter revision 0: continued branch");
    let script = docs_block("### From rclpy", "python").join("\n");
    let out = Command::new("bash")
        .arg("-c")
        .arg(r#". "$0" && exec timeout 120 python -c "$1""#)
        .arg(root().join(".peer/env.sh"))
        .arg(&script)
        .env("ROS_DOMAIN_ID", "125")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    // the last line: success, the message, (period, stable, 100 samples) of each orbit
    let last = stdout.lines().last().unwrap_or("");
    assert!(
        last.starts_with("True ") && last.contains(", 100)"),
        "{stdout}"
    );
}

/// Issue 25: every line of a fenced ```bash / ```sh block of README.md and docs/ros.md that
/// starts the node (`./target/release/hopf-wheelset node …`, `cargo run --release -- node …`),
/// word-split by bash as pasted (`common::bash_words`), starts it with those words from the
/// repository's root (on the `ROS_DOMAIN_ID` the line sets, else 127): it computes revision 0
/// (through the continued branch), logs no error and no warning but the one Weber's sweep gives
/// on the worn profile (so every remap rule of the line renamed a name: a rule that renames
/// nothing is warned about), and is still running. The other lines are checked by
/// `docs_commands`.
#[test]
fn the_node_lines_of_the_docs_start_with_every_remap_rule_used() {
    if !ready("the_node_lines_of_the_docs") {
        return;
    }
    let mut started = 0;
    for line in doc_command_lines() {
        let words = bash_words(&line.text);
        let Some((env, args)) = program_args(&words) else {
            continue;
        };
        if args.first().is_none_or(|a| a != "node") {
            continue;
        }
        let domain = env
            .iter()
            .find(|(k, _)| k == "ROS_DOMAIN_ID")
            .map_or(127, |(_, v)| v.parse().unwrap());
        let mut cmd = Command::new(BIN);
        cmd.args(&args)
            .envs(env.iter().map(|(k, v)| (k, v)))
            .current_dir(root());
        let mut node = NodeProc::spawn(cmd, domain);
        node.wait_log("monitoring: forward speed from");
        // the continued branch comes after Weber's sweep and its log line
        node.wait_log("parameter revision 0: continued branch");
        let log = node.log();
        // the one warning a pasted line may give: Weber's sweep cannot start on the worn
        // profile (`params/flange_worn.yaml`; the continued branch is computed on its own)
        let warnings: Vec<&str> = log
            .lines()
            .filter(|l| l.starts_with("[WARN]") || l.starts_with("[ERROR]"))
            .filter(|l| !l.contains("Weber's sweep found no orbit"))
            .collect();
        assert!(warnings.is_empty(), "{line}:\n{log}");
        assert!(
            node.child.try_wait().unwrap().is_none(),
            "{line}: exited\n{log}"
        );
        started += 1;
    }
    assert!(started >= 7, "{started} node lines started");
}
