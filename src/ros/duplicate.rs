//! At start: is a node with this fully qualified name already on the graph?
//!
//! Two nodes of one name both answer every request (a client then sees one refuse a parameter
//! change that the other applied) and both publish the same topics. For its first [`WINDOW`],
//! `hopf-wheelset node` reads `ros_discovery_info` (`rmw_dds_common/msg/
//! ParticipantEntitiesInfo`, which every ROS 2 participant publishes reliable and
//! transient-local with the names of its nodes, as `ros2 node list` reads it); if another
//! participant has a node of its name, it logs an error naming it and exits with code 1
//! (see [`WINDOW`] for who stops when two start close together).
//! The check runs beside the start, not before it: a Fast DDS participant's list arrives about
//! 3 s after a new participant appears (its next announcement), and waiting that long before
//! every start would triple the time to the first result. `--allow-duplicate-name` skips it.
use ros2_client::builtin_topics::ros_discovery;
use ros2_client::dds::rustdds::{serialization::CDRDeserializerAdapter, TopicKind};
use ros2_client::entities_info::ParticipantEntitiesInfo;
use ros2_client::Context;
use std::collections::BTreeSet;
use std::time::{Duration, Instant};

/// How long after its start the node watches for a namesake: the list of a Fast DDS participant
/// arrived 3.1 s after the start here (on its next announcement). Only namesakes seen within
/// the window count, so a node that has been up longer is not stopped by a newcomer (which
/// stops itself); two namesakes started within it of each other may both stop.
pub const WINDOW: Duration = Duration::from_secs(5);

/// The flag of `hopf-wheelset node` that skips the check.
pub const ALLOW_FLAG: &str = "--allow-duplicate-name";

/// The fully qualified name of a node from its namespace and name, as `ros2 node list` prints it.
pub fn fully_qualified(namespace: &str, name: &str) -> String {
    if namespace.ends_with('/') {
        format!("{namespace}{name}")
    } else {
        format!("{namespace}/{name}")
    }
}

/// Watches `ctx`'s domain for [`WINDOW`]: `Err` (naming it) as soon as a participant other than
/// this one (`own`) announces a node named `fq`, `Ok` once the window has passed without one.
pub async fn watch(ctx: &Context, fq: &str) -> Result<(), String> {
    let own = ctx.participant_entities_info().gid();
    let dp = ctx.domain_participant();
    let qos = ros_discovery::QOS_PUB.clone();
    let topic = dp
        .create_topic(
            ros_discovery::TOPIC_NAME.to_string(),
            ros_discovery::TYPE_NAME.to_string(),
            &qos,
            TopicKind::NoKey,
        )
        .map_err(|e| format!("ros_discovery_info topic: {e:?}"))?;
    let reader = dp
        .create_subscriber(&qos)
        .and_then(|s| {
            s.create_simple_datareader_no_key::<
                ParticipantEntitiesInfo,
                CDRDeserializerAdapter<ParticipantEntitiesInfo>,
            >(&topic, None)
        })
        .map_err(|e| format!("ros_discovery_info reader: {e:?}"))?;
    let t0 = Instant::now();
    while t0.elapsed() < WINDOW {
        while let Ok(Some(s)) = reader.try_take_one() {
            let info = s.into_value();
            if info.gid() == own {
                continue;
            }
            let names: BTreeSet<String> = info
                .nodes()
                .iter()
                .map(|n| n.fully_qualified_name())
                .collect();
            check(fq, &names)?;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    Ok(())
}

/// Refuses `fq` (this node's fully qualified name) if it is among `on_graph`.
pub fn check(fq: &str, on_graph: &BTreeSet<String>) -> Result<(), String> {
    if on_graph.contains(fq) {
        return Err(format!(
            "a node named {fq} is already on the graph (ROS_DOMAIN_ID {}): refusing to start a \
             second one (both would answer every request). Stop it, start this one under another \
             name (--ros-args -r __node:=NAME or -r __ns:=/NS), or pass {ALLOW_FLAG} to start anyway",
            std::env::var("ROS_DOMAIN_ID").unwrap_or_else(|_| "0".into())
        ));
    }
    Ok(())
}

/// `argv` without [`ALLOW_FLAG`] where it comes before `--ros-args`, and whether it was there.
pub fn take_allow_flag(argv: &[String]) -> (Vec<String>, bool) {
    let ros_at = argv
        .iter()
        .position(|a| a == "--ros-args")
        .unwrap_or(argv.len());
    let allow = argv[..ros_at].iter().any(|a| a == ALLOW_FLAG);
    let rest = argv
        .iter()
        .enumerate()
        .filter(|(i, a)| !(*i < ros_at && *a == ALLOW_FLAG))
        .map(|(_, a)| a.clone())
        .collect();
    (rest, allow)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_the_flag() {
        assert_eq!(fully_qualified("/", "hopf_wheelset"), "/hopf_wheelset");
        assert_eq!(fully_qualified("/rig", "front"), "/rig/front");
        let on: BTreeSet<String> = ["/rig/front".to_string()].into();
        assert!(check("/rig/rear", &on).is_ok());
        let e = check("/rig/front", &on).unwrap_err();
        assert!(e.contains("/rig/front") && e.contains(ALLOW_FLAG), "{e}");
        let argv: Vec<String> = [ALLOW_FLAG, "--ros-args", "-p", "h3:=1.0"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let (rest, allow) = take_allow_flag(&argv);
        assert!(allow);
        assert_eq!(rest, ["--ros-args", "-p", "h3:=1.0"]);
        let (rest, allow) = take_allow_flag(&rest);
        assert!(!allow);
        assert_eq!(rest.len(), 3);
    }
}
