//! `use_sim_time` for this node: what it means and where it is read.
//!
//! As in rclcpp and rclpy, `use_sim_time:=true` makes the node's ROS time the simulated time
//! of `/clock` (`rosgraph_msgs/msg/Clock`, subscribed by the node, best effort, keep last 1;
//! vendored ros2-client patch 3), and `false` (the default) the system clock. It is read **at
//! start-up** (`-p use_sim_time:=true` or a parameter file): the `/clock` subscription exists
//! only then, and a later `ros2 param set … use_sim_time` to the other value is refused with
//! the reason (setting the value it has is accepted). What follows the ROS time:
//! - the `header.stamp` of every message the node publishes (`messages::Header::now`):
//!   simulated time when `use_sim_time` is true, 0 until the first `/clock` message arrives
//!   (as rclcpp's clock reads before any `/clock`);
//! - the stamps of `/parameter_events`.
//!
//! What does not: the computations (the wheelset model is integrated in its own
//! nondimensional time; `compute_time` fields are wall-clock durations), the pacing of
//! `~/branch_point`, and the `/rosout` / console log stamps (system time, as rcutils stamps
//! log records).

use crate::params_file::{self, ParamValue, USE_SIM_TIME};
use ros2_client::{Node, ParameterValue};
use std::sync::{Mutex, Weak};

use super::args::{ParamSource, RosArgs};

/// The node whose ROS time message stamps follow, when `use_sim_time` is true (a weak
/// reference: the node is dropped at shutdown as before).
static SIMULATED: Mutex<Option<Weak<Node>>> = Mutex::new(None);

/// The start-up value of `use_sim_time`: the last `-p use_sim_time:=…` or parameter-file value
/// addressed to this node (the sources were checked by [`super::args::resolve_config`]).
pub fn at_start_up(args: &RosArgs) -> bool {
    let mut on = false;
    for src in &args.params {
        match src {
            ParamSource::Override(name, ParamValue::Bool(b)) if name == USE_SIM_TIME => on = *b,
            ParamSource::Override(..) => {}
            ParamSource::File(path) => {
                let Ok(sections) = params_file::load_sections(path) else {
                    continue;
                };
                for s in sections
                    .iter()
                    .filter(|s| params_file::key_matches(&s.key, &args.namespace, &args.node_name))
                {
                    for (name, value) in &s.params {
                        if let (true, ParamValue::Bool(b)) = (name == USE_SIM_TIME, value) {
                            on = *b;
                        }
                    }
                }
            }
        }
    }
    on
}

/// Makes the message stamps follow `node`'s ROS time (called once, when `use_sim_time` is
/// true at start-up).
pub fn follow(node: &std::sync::Arc<Node>) {
    *SIMULATED.lock().unwrap_or_else(|p| p.into_inner()) = Some(std::sync::Arc::downgrade(node));
}

/// The node's simulated time now, in nanoseconds since the Unix epoch, if message stamps
/// follow one (`use_sim_time` true); `None`: stamp with the system time.
pub fn simulated_nanos() -> Option<i64> {
    SIMULATED
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .as_ref()
        .and_then(Weak::upgrade)
        .map(|n| n.time_now().to_nanos())
}

/// Refuses a run-time change of `use_sim_time` to a value other than the node's (the `/clock`
/// subscription is made at start-up); `None` for any other parameter or the same value.
pub fn refuse_change(node: &Node, name: &str, value: &ParameterValue) -> Option<String> {
    if name != USE_SIM_TIME {
        return None;
    }
    let now = node.get_parameter(USE_SIM_TIME);
    match (value, now) {
        (ParameterValue::Boolean(b), Some(ParameterValue::Boolean(c))) if *b != c => Some(format!(
            "parameter `use_sim_time` is {c} since start-up and can only be set there: restart the node with `--ros-args -p use_sim_time:={b}` (the /clock subscription is made at start-up)"
        )),
        _ => None,
    }
}
