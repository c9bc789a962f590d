"""Node-side benchmark of hopf-wheelset against an rclpy Jazzy (Fast DDS) peer; run by
scripts/bench-node.sh inside a loopback-only network namespace. Not a test: it measures and
prints a table, with no time targets.

For each of --starts runs: an rclpy subscriber to ~/branch and ~/continued_branch (transient
local) is already up when the node process starts; it measures the time from the node's start
to the first latched ~/branch and ~/continued_branch it receives. Then one rclpy client calls
~/get_orbit: a first call (counted apart: about 1 in 15 first calls waits for Fast DDS's 3 s
heartbeat), then --calls calls back to back over four speeds (no samples). The node's VmRSS is
read once everything is computed and after the calls. In the first start, --latency samples
(distinct speeds, --latency-period apart: below the default hunting_state_rate of 50 Hz, so the
rate limit never holds one back) are published on ~/forward_speed (std_msgs/Float64, reliable)
once ~/critical_speeds is there, and the time from each publish to the ~/hunting_state carrying
that speed at this process's subscriber is measured (p50/p90/p99/max). Then SIGTERM, and the
time to exit.
"""
import argparse
import os
import signal
import statistics
import subprocess
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hopf_wheelset_msgs.msg import Branch, ContinuedBranch, CriticalSpeeds, HuntingState
from std_msgs.msg import Float64
from hopf_wheelset_msgs.srv import GetOrbit

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
SPEEDS = (3.3, 3.4, 4.0, 5.0)


def vm_rss_kb(pid):
    with open(f'/proc/{pid}/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    raise RuntimeError(f'no VmRSS for pid {pid}')


def spin_until(node, cond, timeout, what):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f'timed out after {timeout} s waiting for {what}')
        rclpy.spin_once(node, timeout_sec=0.01)


def call(node, cli, req, timeout):
    t = time.monotonic()
    fut = cli.call_async(req)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
    if not fut.done():
        cli.remove_pending_request(fut)
        return None, time.monotonic() - t
    return fut.result(), time.monotonic() - t


def quantile(xs, p):
    s = sorted(xs)
    i = min(len(s), max(1, int(-(-p * len(s) // 1)))) - 1
    return s[i]


class Latency:
    """Publishes distinct speeds on ~/forward_speed and times each one's ~/hunting_state."""

    def __init__(self, node):
        self.sent, self.got = {}, {}
        state_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.VOLATILE,
                               history=HistoryPolicy.KEEP_LAST)
        self.pub = node.create_publisher(Float64, '/hopf_wheelset/forward_speed', state_qos)
        node.create_subscription(HuntingState, '/hopf_wheelset/hunting_state', self.cb, state_qos)

    def cb(self, m):
        t = time.perf_counter()
        key = m.measured_speed
        if key in self.sent and key not in self.got:
            self.got[key] = t - self.sent[key]

    def run(self, node, a, v0):
        spin_until(node, lambda: self.pub.get_subscription_count() > 0, a.timeout,
                   'the node subscribed to ~/forward_speed')
        # the node's reader and our reader match asynchronously: warm up until a state comes
        self.sent[v0] = time.perf_counter()
        spin_until(node, lambda: (self.pub.publish(Float64(data=v0)), spin_for(node, 0.1),
                                  v0 in self.got)[2], a.timeout, 'a first hunting_state')
        spin_for(node, 0.5)
        self.sent.clear()
        self.got.clear()
        for i in range(a.latency):
            v = v0 * (0.8 + 0.7 * i / a.latency) + 1e-9 * i
            self.sent[v] = time.perf_counter()
            self.pub.publish(Float64(data=v))
            t_next = time.perf_counter() + a.latency_period
            while time.perf_counter() < t_next:
                rclpy.spin_once(node, timeout_sec=max(0.0, t_next - time.perf_counter()))
        spin_for(node, 0.5)
        return sorted(self.got.values())


def spin_for(node, seconds):
    t = time.monotonic()
    while time.monotonic() - t < seconds:
        rclpy.spin_once(node, timeout_sec=0.01)


def one_start(node, got, cli, a):
    got.clear()
    t0 = time.monotonic()
    proc = subprocess.Popen([a.bin, 'node'], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=dict(os.environ))
    try:
        spin_until(node, lambda: 'branch' in got and 'continued_branch' in got, a.timeout,
                   'the latched branch and continued_branch')
        row = {'branch': got['branch'] - t0, 'continued': got['continued_branch'] - t0}
        rss_idle = vm_rss_kb(proc.pid)
        if not cli.wait_for_service(timeout_sec=a.timeout):
            raise TimeoutError('get_orbit not available')
        resp, row['first_call'] = call(node, cli, GetOrbit.Request(speed=3.4), a.timeout)
        if resp is None or not resp.success:
            raise RuntimeError(f'first get_orbit call: {resp}')
        trips, lost = [], 0
        for j in range(a.calls):
            resp, dt = call(node, cli, GetOrbit.Request(speed=SPEEDS[j % len(SPEEDS)]), 5.0)
            if resp is None:
                lost += 1
                continue
            if not resp.success:
                raise RuntimeError(f'get_orbit at {SPEEDS[j % len(SPEEDS)]}: {resp.message}')
            trips.append(dt)
        row.update(trips=trips, lost=lost, rss_idle=rss_idle, rss_after=vm_rss_kb(proc.pid))
        if a.latency and a.lat is None:
            spin_until(node, lambda: 'critical_speeds' in got, a.timeout, '~/critical_speeds')
            a.lat = a.latency_probe.run(node, a, got['v0'])
        t = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=a.timeout)
        row['shutdown'] = time.monotonic() - t
        row['exit_code'] = code
        return row
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def main():
    p = argparse.ArgumentParser()
    p.add_argument('--bin', required=True)
    p.add_argument('--quick', action='store_true', help='1 start, 50 calls (CI)')
    p.add_argument('--starts', type=int, default=5)
    p.add_argument('--calls', type=int, default=200)
    p.add_argument('--domain', type=int, default=77)
    p.add_argument('--timeout', type=float, default=40.0)
    p.add_argument('--latency', type=int, default=1000,
                   help='speed samples for the speed -> ~/hunting_state latency (0: none)')
    p.add_argument('--latency-period', type=float, default=0.025)
    a = p.parse_args()
    if a.quick:
        a.starts, a.calls, a.latency = 1, 50, 100
    a.lat = None
    os.environ['ROS_DOMAIN_ID'] = str(a.domain)  # this process and the node's
    rclpy.init()
    node = Node('bench_node')
    got = {}

    def keep(key):
        def cb(_m):
            got.setdefault(key, time.monotonic())
        return cb
    node.create_subscription(Branch, '/hopf_wheelset/branch', keep('branch'), LATCHED)
    node.create_subscription(ContinuedBranch, '/hopf_wheelset/continued_branch',
                             keep('continued_branch'), LATCHED)
    def keep_critical(m):
        got.setdefault('critical_speeds', time.monotonic())
        got['v0'] = m.linear_critical_speed
    node.create_subscription(CriticalSpeeds, '/hopf_wheelset/critical_speeds', keep_critical,
                             LATCHED)
    a.latency_probe = Latency(node)
    cli = node.create_client(GetOrbit, '/hopf_wheelset/get_orbit')
    rows = []
    try:
        for _ in range(a.starts):
            rows.append(one_start(node, got, cli, a))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    trips = [t for r in rows for t in r['trips']]
    ms = lambda x: f'{1e3 * x:.1f} ms'
    s = lambda x: f'{x:.3f} s'
    med = statistics.median
    lines = [
        f'node-side benchmark: {a.starts} node start(s), {len(trips)} get_orbit calls '
        f'({a.calls} per start, speeds {SPEEDS} m/s, no samples), rclpy Jazzy + Fast DDS peer',
        '',
        '| figure | median | min | max |',
        '| --- | --- | --- | --- |',
    ]

    def row(name, xs, fmt):
        lines.append(f'| {name} | {fmt(med(xs))} | {fmt(min(xs))} | {fmt(max(xs))} |')
    row('node start -> first latched ~/branch at a waiting rclpy subscriber',
        [r['branch'] for r in rows], s)
    row('node start -> first latched ~/continued_branch', [r['continued'] for r in rows], s)
    row('first get_orbit call after the node start (client up before)', [r['first_call'] for r in rows], ms)
    row('node VmRSS, everything computed (kB)', [r['rss_idle'] for r in rows], str)
    row('node VmRSS after the calls (kB)', [r['rss_after'] for r in rows], str)
    row('SIGTERM -> exit', [r['shutdown'] for r in rows], s)
    lines += [
        '',
        f'get_orbit round trip over {len(trips)} calls: p50 {ms(quantile(trips, 0.5))}, '
        f'p90 {ms(quantile(trips, 0.9))}, p99 {ms(quantile(trips, 0.99))}, '
        f'max {ms(max(trips))}; calls without an answer after 5 s: '
        f'{sum(r["lost"] for r in rows)}; exit codes {[r["exit_code"] for r in rows]}',
    ]
    if a.lat:
        lat = a.lat
        lines.append(
            f'published speed (~/forward_speed) -> matching ~/hunting_state at this subscriber, '
            f'{len(lat)} of {a.latency} samples {1e3 * a.latency_period:.0f} ms apart: '
            f'p50 {ms(quantile(lat, 0.5))}, p90 {ms(quantile(lat, 0.9))}, '
            f'p99 {ms(quantile(lat, 0.99))}, max {ms(max(lat))}')
    print('\n'.join(lines))
    if any(r['exit_code'] != 0 for r in rows):
        sys.exit(1)


if __name__ == '__main__':
    main()
