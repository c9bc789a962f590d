//! The ROS 2 node (`hopf-wheelset node`), on ros2-client (pure-Rust DDS): the numerical core on a
//! ROS 2 graph. Everything ROS lives here; the core never depends on it.
//!
//! - [`args`]: `--ros-args` and `ROS_DOMAIN_ID` (ros2-client parses neither);
//! - [`chart_action`]: the action `~/compute_stability_chart` and the latched `~/stability_chart`;
//! - [`chart_messages`]: serde mirrors of the chart's messages and action;
//! - [`duplicate`]: refusing to start beside a node of the same name;
//! - [`log`]: the node's logger (`/rosout` and stderr);
//! - [`messages`]: serde mirrors of `msg/` (`hopf_wheelset_msgs`);
//! - [`names`]: every topic, service and action name, expanded and remapped as rcl does;
//! - [`params`]: the parameter bridge (ROS parameters ↔ [`crate::config::Config`]);
//! - [`param_services`]: the six `rcl_interfaces` parameter services, served by the node;
//! - [`node`]: publishers, the service, and the computation worker;
//! - [`replies`]: every service reply bounded (at most 4 MiB; a refusal that says why instead);
//! - [`watchdog`]: exits the node if a DDS thread has ended, rather than run deaf.
//! - [`node`]: publishers and the services;
//! - [`results`]: the computation worker, publishing each result as it comes, with its status;
//! - [`revisions`]: answers from an older parameter revision say so;
//! - [`sim_time`]: what `use_sim_time` means for this node;
//! - [`type_hash`]: RIHS01 type hashes of the interfaces, as rosidl computes them;
//! - [`critical`]: the critical speeds step of the worker (`~/critical_speeds`, the flanged
//!   branch `~/get_orbit` answers from with a flange);
//! - [`monitor_msgs`]: the critical-speed and monitoring messages, and the standard ones the
//!   monitor reads and writes;
//! - [`monitor`]: live monitoring: the forward speed in, `~/hunting_state` out;
//! - [`diagnostics`]: the node's status on `/diagnostics`.

pub mod args;
pub mod chart_action;
pub mod chart_messages;
pub mod critical;
pub mod diagnostics;
pub mod duplicate;
pub mod log;
pub mod messages;
pub mod monitor;
pub mod monitor_msgs;
pub mod names;
pub mod node;
pub mod param_services;
pub mod params;
pub mod replies;
pub mod results;
pub mod revisions;
pub mod sim_time;
pub mod type_hash;
pub mod watchdog;

pub use node::run_node;
