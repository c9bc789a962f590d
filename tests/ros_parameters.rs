//! The node's parameters against a real rclpy peer (Jazzy + Fast DDS): descriptors that carry
//! each parameter's rule and unit, parameter files keyed for other nodes, `/**` files read by a
//! renamed node, and refusals that name what was changed. Run inside a loopback-only network
//! namespace: `scripts/netns-run.sh cargo test --release --offline --test suite ros_parameters::`;
//! skipped loudly without the peer or the namespace, a failure under `CI=true`.
#![cfg(feature = "ros")]

use crate::common;

use crate::common::*;
use serde_json::Value;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn descriptors_carry_the_rule_and_unit_and_refusals_name_the_changed_parameter() {
    if !ready("ros_parameters_describe") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("hopf-rosparams-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // a file with sections for other nodes only: a warning naming them, defaults used
    let file = dir.join("others.yaml");
    std::fs::write(
        &file,
        "/rig/front:\n  ros__parameters:\n    h3: 20.7\nrear:\n  ros__parameters:\n    h3: 1.0\n",
    )
    .unwrap();
    let node = NodeProc::start(91, &["--params-file", file.to_str().unwrap()]);
    let warning = node.wait_log("no section for this node");
    assert!(
        warning.contains(
            "(`/hopf_wheelset` or `/**`), only for `/rig/front`, `rear`; nothing applied"
        ),
        "{warning}"
    );
    node.wait_log("parameter revision 0");
    let got = peer(&node, &["graph", "/hopf_wheelset"]);
    assert_eq!(
        f(&got["parameters"]["h3"]["double"]),
        10.35,
        "another node's section was applied"
    );
    // `ros2 param describe`: the rule and the unit are in the description text
    let descriptors = got["descriptors"].as_array().unwrap();
    let described = |name: &str| -> String {
        descriptors
            .iter()
            .find(|d| d["name"] == name)
            .and_then(|d| d["description"].as_str())
            .unwrap_or_else(|| panic!("no descriptor for {name}"))
            .to_string()
    };
    assert_eq!(
        described("mass"),
        "wheelset mass m; must be > 0 kg, and the whole-set rules of speed scale [kg]"
    );
    assert_eq!(
        described("steps_per_period"),
        "Radau IIA steps per period: Weber's sweep, orbits at a speed, simulation; must be an integer from 16 to 100000 [dimensionless]"
    );
    assert!(
        described("continuation_step").contains("must be >= 1e-7 and <= 1"),
        "{}",
        described("continuation_step")
    );
    assert!(described("branch_method").contains("must be 0 (Weber) or 1 (continuation)"));
    for p in hopf_wheelset::config::PARAMS {
        assert!(described(p.name).contains("; must be "), "{}", p.name);
    }

    // a whole-set refusal names the parameter that was set (h3), not the rule's first (p3)
    let got = peer(&node, &["set", "/hopf_wheelset", "h3", "-0.0"]);
    let r = &got["results"][0];
    assert_eq!(r["successful"], Value::Bool(false));
    let reason = r["reason"].as_str().unwrap();
    assert!(
        reason.starts_with("invalid parameter `h3` = -0: p3 + rho*sigma*h3"),
        "{reason}"
    );
    // a negative count says its range; use_sim_time says it is a bool
    let got = peer(&node, &["set", "/hopf_wheelset", "epsilon_points", "-1"]);
    let reason = got["results"][0]["reason"].as_str().unwrap();
    assert!(
        reason.contains("`epsilon_points` = -1: must be between 1 and 10000"),
        "{reason}"
    );
    let got = peer(&node, &["set", "/hopf_wheelset", "use_sim_time", "yes"]);
    let reason = got["results"][0]["reason"].as_str().unwrap();
    // (the parameter store answers first: "Cannot change type of parameter 'use_sim_time' from
    // Bool to String.")
    assert!(
        reason.contains("use_sim_time") && reason.contains("Bool"),
        "{reason}"
    );
    assert!(
        !node.log().contains("parameter revision 1"),
        "{}",
        node.log()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_renamed_node_reads_the_shipped_files_keyed_for_any_node() {
    if !ready("ros_parameters_any_node") {
        return;
    }
    let file = root().join("params/paper_h3-5h1_p3-0.2p1.yaml");
    let node = NodeProc::start(
        92,
        &[
            "--params-file",
            file.to_str().unwrap(),
            "-r",
            "__ns:=/rig",
            "-r",
            "__node:=front",
        ],
    );
    node.wait_log("parameter revision 0");
    assert!(!node.log().contains("no section"), "{}", node.log());
    let got = peer(&node, &["graph", "/rig/front"]);
    let want = hopf_wheelset::model::WheelsetParams::paper_case(5.0, 0.2);
    assert_eq!(f(&got["parameters"]["h3"]["double"]), want.h3);
    assert_eq!(f(&got["parameters"]["p3"]["double"]), want.p3);
}

/// Starts the node and waits (bounded) for it to exit: its exit code and stderr.
fn node_exit(domain: u16, ros_args: &[&str], bound: Duration) -> (Option<i32>, String) {
    common::claim(domain);
    let mut child = Command::new(BIN)
        .arg("node")
        .arg("--ros-args")
        .args(ros_args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while t.elapsed() < bound {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code(), err);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    (None, "still running".into())
}

#[test]
fn the_node_refuses_hostile_start_up_parameters_at_once_naming_them() {
    if !ready("ros_parameters_start_up") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("hopf-rosstart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bomb = dir.join("bomb.yaml");
    let mut text =
        String::from("/**:\n  ros__parameters:\n    a0: &a0 [x, x, x, x, x, x, x, x, x]\n");
    for i in 1..20 {
        let p = format!("*a{}", i - 1);
        text += &format!("    a{i}: &a{i} [{}]\n", [p.as_str(); 9].join(", "));
    }
    std::fs::write(&bomb, text).unwrap();
    let fifo = dir.join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let second = Duration::from_secs(1);
    for (args, words) in [
        (
            vec!["--params-file", bomb.to_str().unwrap()],
            format!(
                "--params-file: parameter file {}: YAML refused: more than 100000 YAML nodes",
                bomb.display()
            ),
        ),
        (
            vec!["--params-file", fifo.to_str().unwrap()],
            format!(
                "parameter file {} refused: it is not a regular file",
                fifo.display()
            ),
        ),
        (
            vec!["-p", "use_sim_time:=yes"],
            "-p use_sim_time:=\"yes\": parameter `use_sim_time` has type bool".to_string(),
        ),
        (
            vec!["-p", "h3:=-0.0"],
            "invalid start-up parameters: -p h3:=-0: invalid parameter `h3` = -0".to_string(),
        ),
        // issue 24: the range it broke, not "has type integer …, got integer value …"
        (
            vec!["-p", "epsilon_points:=9223372036854775807"],
            "-p epsilon_points:=9223372036854775807: invalid parameter `epsilon_points` = 9.223372036854776e18: must be between 1 and 10000".to_string(),
        ),
    ] {
        let (code, err) = node_exit(93, &args, second);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(&words), "{args:?}: `{err}` lacks `{words}`");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 24, the alias-bomb guard by bytes at the node's start-up: `node --params-file` with a
/// 500 kB file whose one 500 kB string is aliased over 4 levels (5 GB expanded, about 11 000
/// nodes; before: the node aborted under a 1 GB limit) is refused naming the file and the rule,
/// with exit code 2, its address space capped at 1 GB and its peak RSS (GNU time) under 64 MB
/// (the binary's own few MB and the text read once).
#[test]
fn the_node_refuses_a_long_string_alias_bomb_by_its_bytes_in_bounded_memory() {
    if !ready("ros_parameters_string_bomb") {
        return;
    }
    const PEAK_KB: u64 = 64 * 1024;
    let domain = 94;
    common::claim(domain);
    let dir = std::env::temp_dir().join(format!("hopf-rosbomb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bomb = dir.join("bomb.yaml");
    std::fs::write(&bomb, crate::parameters::string_alias_bomb(500_000, 4)).unwrap();
    let run = run_measured(
        Command::new("bash")
            .args([
                "-c",
                &format!(
                    "ulimit -v 1000000; exec {MEASURE} {BIN} node --ros-args --params-file {}",
                    bomb.display()
                ),
            ])
            .env("ROS_DOMAIN_ID", domain.to_string()),
    );
    loud(&format!(
        "MEASURED node --params-file with 4 levels of a 500 kB string: exit {:?}, peak RSS {} kB",
        run.code, run.max_rss_kb
    ));
    assert_eq!(run.code, Some(2), "{run:?}");
    assert!(
        run.stderr.contains(&format!(
            "--params-file: parameter file {}: YAML refused: more than 2097152 bytes of keys and values after expanding aliases",
            bomb.display()
        )),
        "{}",
        run.stderr
    );
    assert!(run.max_rss_kb < PEAK_KB, "peak RSS {} kB", run.max_rss_kb);
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 24, "Messages": a parameter request is refused by the rule it broke and logged in a
/// bounded line. Against rclpy's SetParameters: `epsilon_points` = i64::MAX names its range
/// (before: "has type integer …, got integer value …"); a value of type code 77 is refused as
/// an unknown type (before: "cannot be undeclared"); a 1 MiB parameter name in
/// `set_parameters` (refused by ros2-client's store) and in `set_parameters_atomically` (by the
/// node, echoing it) makes no log line over 16 KiB (`ros::log::MAX_LINE_BYTES`; before: one
/// 2 MB warning line), the name cut to 256 bytes and said so, the rule kept after it. The node serves on afterwards.
#[test]
fn parameter_requests_are_refused_by_their_rule_and_logged_in_bounded_lines() {
    if !ready("ros_parameters_messages") {
        return;
    }
    const LINE: usize = 16 * 1024 + 64;
    let node = NodeProc::start(95, &[]);
    node.wait_log("parameter revision 0");
    let got = peer(
        &node,
        &[
            "set",
            "/hopf_wheelset",
            "epsilon_points",
            "9223372036854775807",
        ],
    );
    let reason = got["results"][0]["reason"].as_str().unwrap();
    assert!(
        reason.contains(
            "invalid parameter `epsilon_points` = 9.223372036854776e18: must be between 1 and 10000"
        ),
        "{reason}"
    );
    let got = peer(&node, &["set", "/hopf_wheelset", "h3", "@type=77"]);
    let r = &got["results"][0];
    assert_eq!(r["successful"], Value::Bool(false), "{got}");
    assert_eq!(
        r["reason"].as_str().unwrap(),
        "parameter `h3`: type code 77 is not a parameter type (rcl_interfaces/msg/ParameterType has 0 to 9)"
    );
    // a 1 MiB name in `set_parameters`: refused by ros2-client's store as undeclared, before
    // the node's validator (so no log line of the node's echoes it)
    let got = peer(
        &node,
        &[
            "set_many",
            "/hopf_wheelset",
            "--count",
            "1",
            "--name-length",
            "1048576",
        ],
    );
    assert_eq!(got["results"][0]["successful"], Value::Bool(false), "{got}");
    // a 1 MiB name in a set_parameters_atomically call: its refusal logged with the name cut
    let got = peer(&node, &["atomic", "/hopf_wheelset", "@long=1048576", "1.0"]);
    assert_eq!(got["successful"], Value::Bool(false), "{}", got["reason"]);
    let line = node.wait_log("atomic parameter change refused");
    assert!(
        line.contains("unknown parameter `nnnn")
            && line.contains("… [cut: 1048576 bytes in all]` (known: ")
            && line.len() < 4096,
        "{}",
        &line[..line.len().min(2000)]
    );
    let longest = node.log().lines().map(str::len).max().unwrap_or(0);
    assert!(longest < LINE, "a log line of {longest} bytes");
    // still serving, at the start-up revision
    let got = peer(&node, &["graph", "/hopf_wheelset"]);
    assert_eq!(f(&got["parameters"]["h3"]["double"]), 10.35);
    assert!(
        !node.log().contains("parameter revision 1"),
        "{}",
        node.log()
    );
}

/// Issue 25: `ros2 param load --use-wildcard /hopf_wheelset FILE` of every shipped parameter
/// file (`params/*.yaml`, in name order, one after another on one node) sets every parameter.
/// The peer loads each file as Jazzy's `ros2 param load` does (rclpy's
/// `AsyncParameterClient.load_parameter_file`: `parameter_dict_from_yaml_file` and one
/// `SetParameters` call of every value, each checked on its own); rclpy sends a double whose
/// `str()` has an exponent without a `.` (`weber_tolerance` 1e-11) as a string, which the node
/// takes as that double. Checked: one successful result per parameter of the file, and every
/// parameter read back (`GetParameters`) with its ROS type and exactly the file's value, as
/// PyYAML reads it and as the node's own parameter-file reader reads it.
#[test]
fn ros2_param_load_of_every_shipped_file_sets_every_parameter() {
    if !ready("ros_parameters_load") {
        return;
    }
    let mut files: Vec<String> = std::fs::read_dir(root().join("params"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    files.sort();
    assert!(files.len() >= 9, "{files:?}");
    let node = NodeProc::start(96, &[]);
    node.wait_log("parameter revision 0");
    let mut args = vec!["load", "/hopf_wheelset"];
    args.extend(files.iter().map(String::as_str));
    let got = peer(&node, &args);
    let loads = got["loads"].as_array().unwrap();
    assert_eq!(loads.len(), files.len());
    let mut strings_sent = 0;
    for (load, file) in loads.iter().zip(&files) {
        let sent = load["sent"].as_array().unwrap();
        let results = load["results"].as_array().unwrap();
        let in_file = load["in_file"].as_object().unwrap();
        assert_eq!(sent.len(), in_file.len(), "{file}");
        assert_eq!(results.len(), sent.len(), "{file}");
        for (s, r) in sent.iter().zip(results) {
            assert_eq!(
                r["successful"],
                Value::Bool(true),
                "{file}: `{}` sent as type {} ({}) not set: {}",
                s["name"],
                s["type"],
                s["string"],
                r["reason"]
            );
            strings_sent += usize::from(s["type"] == 4);
        }
        // what the node reads from the same file with --params-file
        let ours: std::collections::BTreeMap<String, hopf_wheelset::params_file::ParamValue> =
            hopf_wheelset::params_file::load_file(std::path::Path::new(file), "/", "hopf_wheelset")
                .unwrap()
                .into_iter()
                .collect();
        assert_eq!(ours.len(), in_file.len(), "{file}");
        for (name, want) in in_file {
            let back = &load["read_back"][name];
            use hopf_wheelset::params_file::ParamValue as P;
            match &ours[name] {
                P::Double(d) => {
                    assert_eq!(back["type"], 3, "{file}: `{name}` read back as {back}");
                    assert_eq!(f(&back["double"]), *d, "{file}: `{name}`");
                    assert_eq!(f(&back["double"]), f(want), "{file}: `{name}`");
                }
                P::Integer(i) => {
                    assert_eq!(back["type"], 2, "{file}: `{name}` read back as {back}");
                    assert_eq!(back["integer"].as_i64(), Some(*i), "{file}: `{name}`");
                    assert_eq!(want.as_i64(), Some(*i), "{file}: `{name}`");
                }
                P::Bool(b) => {
                    assert_eq!(back["type"], 1, "{file}: `{name}` read back as {back}");
                    assert_eq!(back["bool"].as_bool(), Some(*b), "{file}: `{name}`");
                }
                other => panic!("{file}: `{name}` = {other:?} in a shipped file"),
            }
        }
    }
    // the path of the fix was taken: rclpy sent doubles such as 1e-11 as strings
    assert!(strings_sent > 0, "no value was sent as a string: {got}");
}
