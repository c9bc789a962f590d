"""Node-side benchmark of hopf-wheelset against an rclpy Jazzy (Fast DDS) peer; run by
scripts/bench-node.sh inside a loopback-only network namespace. Not a test: it measures and
prints a table, with no time targets.

For each of --starts runs: an rclpy subscriber to ~/branch and ~/continued_branch (transient
local) is already up when the node process starts; it measures the time from the node's start
to the first latched ~/branch and ~/continued_branch it receives. Then one rclpy client calls
~/get_orbit: a first call (counted apart: about 1 in 15 first calls waits for Fast DDS's 3 s
heartbeat), then --calls calls back to back over four speeds (no samples). The node's VmRSS is
read once everything is computed and after the calls; then SIGTERM, and the time to exit.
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

from hopf_wheelset_msgs.msg import Branch, ContinuedBranch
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
    a = p.parse_args()
    if a.quick:
        a.starts, a.calls = 1, 50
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
    print('\n'.join(lines))
    if any(r['exit_code'] != 0 for r in rows):
        sys.exit(1)


if __name__ == '__main__':
    main()
