//! The integration tests, one test binary: each file of `tests/` is a module here, so the crate
//! is linked into one test executable instead of one per file, and tests of different files
//! run side by side (`cargo test` runs separate test binaries one after another).
//!
//! Run one file's tests with a filter on its module path, e.g.
//! `cargo test --release --test suite -- flange::` or `scripts/test.sh --test suite ros_monitor::`.
//!
//! The numerical tests need no feature; the ones that run the binary need `cli`, the ROS
//! tests `cli` and `ros` (the default features have both). Every ROS test runs its DDS
//! processes on a `ROS_DOMAIN_ID` of its own, checked at run time by [`common::claim`].

// numerical core: no feature needed
mod architecture;
mod bogie;
mod chart;
mod continuation;
mod flange;
mod fold_curve;
mod fuzz_params;
mod hunting;
mod ode_order;
mod orbit_at_speed;
mod paper_hopf;
mod test_models;
mod weber_branch;

// the binary (feature `cli`)
#[cfg(feature = "cli")]
mod auto07p;
#[cfg(feature = "cli")]
mod chart_cli;
#[cfg(feature = "cli")]
mod common;
#[cfg(feature = "cli")]
mod docs_commands;
#[cfg(feature = "cli")]
mod flange_cli;
#[cfg(feature = "cli")]
mod golden_outputs;
#[cfg(feature = "cli")]
mod parameters;
#[cfg(feature = "cli")]
mod plots;
#[cfg(feature = "cli")]
mod study_cli;

// the node against the rclpy peer and colcon (features `cli` and `ros`)
#[cfg(all(feature = "cli", feature = "ros"))]
mod dds_hardening;
#[cfg(all(feature = "cli", feature = "ros"))]
mod msg_colcon_build;
#[cfg(all(feature = "cli", feature = "ros"))]
mod msg_layout;
#[cfg(all(feature = "cli", feature = "ros"))]
mod ros2_client_action;
#[cfg(all(feature = "cli", feature = "ros"))]
mod ros_action;
#[cfg(all(feature = "cli", feature = "ros"))]
mod ros_graph;
#[cfg(all(feature = "cli", feature = "ros"))]
mod ros_interop;
#[cfg(all(feature = "cli", feature = "ros"))]
mod ros_monitor;
#[cfg(all(feature = "cli", feature = "ros"))]
mod ros_parameters;
#[cfg(all(feature = "cli", feature = "ros"))]
mod ros_reliability;
