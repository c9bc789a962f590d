#!/usr/bin/env bash
# scripts/bench-node.sh [--quick] [bench_node.py options] -- node-side benchmark: time from the
# node's start to the first latched ~/branch at an rclpy subscriber, ~/get_orbit round trips from
# an rclpy client (p50/p90/p99/max), the latency from a speed published on ~/forward_speed to the
# matching ~/hunting_state at the rclpy subscriber (p50/p90/p99/max; aim: p99 < 5 ms on an idle
# machine), the node's VmRSS, SIGTERM to exit. Prints a table; no time targets enforced.
# --quick (CI): one node start, 50 calls, 100 speed samples, a few seconds. Default: 5 starts x
# 200 calls, 1000 speed samples 25 ms apart in the first start.
#
# Runs the node and the rclpy peer (scripts/setup-peer.sh, into .peer/) inside a loopback-only
# network namespace (scripts/netns-run.sh): no DDS traffic leaves the machine.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
cargo build --release --bin hopf-wheelset >&2
[ -f .peer/env.sh ] || scripts/setup-peer.sh >&2
exec scripts/netns-run.sh bash -c '. .peer/env.sh && exec python tests/peer/bench_node.py --bin target/release/hopf-wheelset "$@"' bench-node "$@"
