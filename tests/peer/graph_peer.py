"""rclpy (ROS 2 Jazzy, Fast DDS) view of the node's graph, driven by tests/ros_graph.rs.

Prints ONE JSON object on stdout and exits 0, or prints the reason on stderr and exits 1. Every
wait is bounded (--timeout) and waits for an event, never a fixed sleep.

  resolve CASES_JSON      no node needed: for each case {"node", "ns", "rules": [...],
                          "topics": [...], "services": [...]}, an rclpy node made with
                          `--ros-args -r RULE ...` resolves each name as rclpy does
                          (Node.resolve_topic_name / resolve_service_name); a case whose rules
                          rcl refuses gives {"error": ...}
  endpoints NODE [--pub T]... [--sub T]... [--srv S]... [--take T:TYPE]... [--orbit S]
                          wait until NODE is in the graph with a publisher on every --pub topic,
                          a subscription on every --sub topic and a server on every --srv
                          service; then print what `ros2 node info` and `ros2 topic info -v`
                          show: the node's publishers, subscriptions and services by node, and
                          for each topic every endpoint's node, type, type hash and QoS; for
                          each service the request reader's and reply writer's info (their DDS
                          topics rq/<S>Request and rr/<S>Reply). --take T:TYPE receives one
                          latched sample of T (TYPE a hopf_wheelset_msgs message); --orbit S
                          calls GetOrbit on S at 3.4 m/s.
  rosout NODE_NAME --linger S [--provoke N --node-fq NODE]
                          a late /rosout subscriber (reliable, transient local, keep last 1000):
                          every record of logger NODE_NAME received within S s of matching the
                          node's /rosout writer (text, stamp, age at arrival); --provoke: first
                          N refused SetParametersAtomically calls (mass -1.0) to NODE, each of
                          which the node logs
  clock NODE --sec T [--set NAME=VALUE] [--refuse NAME=VALUE]
                          publish /clock (rosgraph_msgs/Clock, reliable, 20 Hz) at the constant
                          time T s; wait until NODE subscribes to /clock; then set NAME=VALUE
                          through NODE/set_parameters and report the header stamp of the next
                          ~/hopf_point (of the new revision); --refuse: a set expected to be
                          refused, its reason reported
NODE is the fully qualified node name, e.g. /hopf_wheelset or /rig/front.
"""
import argparse
import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)


def spin_until(node, cond, timeout, what):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f'timed out after {timeout} s waiting for {what}')
        rclpy.spin_once(node, timeout_sec=0.05)
    return time.monotonic() - t0


def cmd_resolve(a):
    out = []
    for case in json.loads(a.cases):
        ctx = rclpy.Context()
        args = ['graph_peer', '--ros-args']
        for r in case['rules']:
            args += ['-r', r]
        res = {}
        try:
            rclpy.init(args=args, context=ctx)
            n = Node(case['node'], namespace=case['ns'], context=ctx)
            try:
                res['topics'] = {t: resolve(n.resolve_topic_name, t) for t in case['topics']}
                res['services'] = {s: resolve(n.resolve_service_name, s)
                                   for s in case['services']}
                res['fq'] = n.get_fully_qualified_name()
            finally:
                n.destroy_node()
        except Exception as e:
            res = {'error': f'{type(e).__name__}: {e}'}
        finally:
            rclpy.try_shutdown(context=ctx)
        out.append(res)
    return out


def resolve(f, name):
    try:
        return f(name)
    except Exception as e:
        return {'error': f'{type(e).__name__}: {e}'}


def duration_s(d):
    return d.nanoseconds / 1e9


def qos(q):
    return {'reliability': q.reliability.name.lower(), 'durability': q.durability.name.lower(),
            'history': q.history.name.lower(), 'depth': q.depth,
            'lifespan_s': duration_s(q.lifespan), 'deadline_s': duration_s(q.deadline)}


def info(i):
    return {'node_name': i.node_name, 'node_namespace': i.node_namespace,
            'topic_type': i.topic_type, 'topic_type_hash': str(i.topic_type_hash),
            'endpoint_type': i.endpoint_type.name, 'qos': qos(i.qos_profile)}


def cmd_endpoints(node, a):
    ns, _, name = a.node.rpartition('/')
    ns = ns or '/'

    def ready():
        if (name, ns) not in node.get_node_names_and_namespaces():
            return False
        pubs = {t for t, _ in node.get_publisher_names_and_types_by_node(name, ns)}
        subs = {t for t, _ in node.get_subscriber_names_and_types_by_node(name, ns)}
        srvs = {s for s, _ in node.get_service_names_and_types_by_node(name, ns)}
        return set(a.pub) <= pubs and set(a.sub) <= subs and set(a.srv) <= srvs
    spin_until(node, ready, a.timeout, f'{a.node} with publishers {a.pub}, subscriptions '
               f'{a.sub} and services {a.srv}')
    out = {
        'publishers': dict(node.get_publisher_names_and_types_by_node(name, ns)),
        'subscriptions': dict(node.get_subscriber_names_and_types_by_node(name, ns)),
        'services': dict(node.get_service_names_and_types_by_node(name, ns)),
        'topics': {}, 'service_endpoints': {},
    }
    for t in a.pub + a.sub:
        out['topics'][t] = {
            'publishers': [info(i) for i in node.get_publishers_info_by_topic(t)],
            'subscriptions': [info(i) for i in node.get_subscriptions_info_by_topic(t)]}
    for s in a.srv:
        out['service_endpoints'][s] = {
            'request_readers': [info(i) for i in node.get_subscriptions_info_by_topic(
                f'rq{s}Request', no_mangle=True)],
            'reply_writers': [info(i) for i in node.get_publishers_info_by_topic(
                f'rr{s}Reply', no_mangle=True)]}
    out['taken'] = {}
    for spec in a.take:
        topic, _, ty = spec.rpartition(':')
        import hopf_wheelset_msgs.msg as msgs
        got = []
        node.create_subscription(getattr(msgs, ty), topic, got.append, LATCHED)
        spin_until(node, lambda: got, a.timeout, f'a {ty} on {topic}')
        m = got[0]
        rev = m.parameters_revision if hasattr(m, 'parameters_revision') else \
            m.hopf.parameters_revision
        stamp = m.header.stamp if hasattr(m, 'header') else m.hopf.header.stamp
        out['taken'][topic] = {'parameters_revision': rev,
                               'stamp': stamp.sec + stamp.nanosec * 1e-9,
                               'received_at': time.time()}
    if a.orbit:
        from hopf_wheelset_msgs.srv import GetOrbit
        cli = node.create_client(GetOrbit, a.orbit)
        if not cli.wait_for_service(timeout_sec=a.timeout):
            raise TimeoutError(f'service {a.orbit} not available')
        fut = cli.call_async(GetOrbit.Request(speed=3.4, sample_count=0))
        rclpy.spin_until_future_complete(node, fut, timeout_sec=a.timeout)
        if not fut.done():
            raise TimeoutError(f'no response from {a.orbit}')
        r = fut.result()
        out['orbit'] = {'success': r.success, 'message': r.message, 'orbits': len(r.orbits)}
    return out


def cmd_rosout(node, a):
    from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParametersAtomically
    if a.provoke:
        # N refused atomic sets (mass -1.0): the node logs a warning line for each, just
        # before this late /rosout reader is created
        ns, _, name = a.node_fq.rpartition('/')
        cli = node.create_client(SetParametersAtomically, f'{a.node_fq}/set_parameters_atomically')
        if not cli.wait_for_service(timeout_sec=a.timeout):
            raise TimeoutError('set_parameters_atomically not available')
        bad = Parameter(name='mass', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=-1.0))
        for _ in range(a.provoke):
            fut = cli.call_async(SetParametersAtomically.Request(parameters=[bad]))
            rclpy.spin_until_future_complete(node, fut, timeout_sec=a.timeout)
            if not fut.done() or fut.result().result.successful:
                raise RuntimeError('the refused set was not refused')
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST)
    got = []
    sub = node.create_subscription(
        Log, '/rosout', lambda m: got.append((m, time.time())) if m.name == a.node else None,
        qos)
    spin_until(node, lambda: any(i.node_name == a.node
                                 for i in node.get_publishers_info_by_topic('/rosout')),
               a.timeout, f'the /rosout writer of {a.node}')
    spin_until(node, lambda: sub.get_publisher_count() > 0, a.timeout, 'a matched /rosout')
    t0 = time.monotonic()
    while time.monotonic() - t0 < a.linger:
        rclpy.spin_once(node, timeout_sec=0.05)
    return {'records': [{'msg': m.msg, 'level': m.level,
                         'stamp': m.stamp.sec + m.stamp.nanosec * 1e-9,
                         'age_s': t - (m.stamp.sec + m.stamp.nanosec * 1e-9)}
                        for m, t in got]}


def cmd_clock(node, a):
    from rosgraph_msgs.msg import Clock
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from hopf_wheelset_msgs.msg import HopfPoint
    ns, _, name = a.node.rpartition('/')
    ns = ns or '/'
    pub = node.create_publisher(Clock, '/clock', QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE))
    msg = Clock()
    msg.clock.sec = int(a.sec)
    msg.clock.nanosec = int(round((a.sec - int(a.sec)) * 1e9))
    node.create_timer(0.05, lambda: pub.publish(msg))
    spin_until(node, lambda: '/clock' in dict(
        node.get_subscriber_names_and_types_by_node(name, ns)) if (name, ns) in
        node.get_node_names_and_namespaces() else False, a.timeout, f'{a.node} on /clock')
    out = {'clock_subscription': [
        {'node_name': i.node_name, 'topic_type': i.topic_type,
         'topic_type_hash': str(i.topic_type_hash),
         'reliability': i.qos_profile.reliability.name.lower(),
         'durability': i.qos_profile.durability.name.lower()}
        for i in node.get_subscriptions_info_by_topic('/clock')]}
    spin_until(node, lambda: pub.get_subscription_count() > 0, a.timeout, 'a matched /clock')
    # a few /clock samples reach the node before the set
    t0 = time.monotonic()
    while time.monotonic() - t0 < 0.5:
        rclpy.spin_once(node, timeout_sec=0.05)
    cli = node.create_client(SetParameters, f'{a.node}/set_parameters')
    if not cli.wait_for_service(timeout_sec=a.timeout):
        raise TimeoutError('set_parameters not available')

    def set_param(spec):
        pname, _, text = spec.partition('=')
        pv = ParameterValue()
        if text in ('true', 'false'):
            pv.type = ParameterType.PARAMETER_BOOL
            pv.bool_value = text == 'true'
        elif '.' in text:
            pv.type = ParameterType.PARAMETER_DOUBLE
            pv.double_value = float(text)
        else:
            pv.type = ParameterType.PARAMETER_INTEGER
            pv.integer_value = int(text)
        fut = cli.call_async(SetParameters.Request(parameters=[Parameter(name=pname, value=pv)]))
        rclpy.spin_until_future_complete(node, fut, timeout_sec=a.timeout)
        if not fut.done():
            raise TimeoutError(f'no answer to set {spec}')
        r = fut.result().results[0]
        return {'successful': r.successful, 'reason': r.reason}
    if a.refuse:
        out['refused'] = set_param(a.refuse)
    if a.set:
        latest = []
        node.create_subscription(HopfPoint, f'{a.node}/hopf_point', latest.append, LATCHED)
        spin_until(node, lambda: latest, a.timeout, 'the current ~/hopf_point')
        rev = latest[-1].parameters_revision
        out['set'] = set_param(a.set)
        spin_until(node, lambda: latest[-1].parameters_revision > rev, a.timeout,
                   'the ~/hopf_point of the new revision')
        st = latest[-1].header.stamp
        out['stamp'] = st.sec + st.nanosec * 1e-9
        out['revision'] = latest[-1].parameters_revision
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument('--timeout', type=float, default=30.0)
    p.add_argument('--name')
    sub = p.add_subparsers(dest='cmd', required=True)
    s = sub.add_parser('resolve'); s.add_argument('cases')
    s = sub.add_parser('endpoints'); s.add_argument('node')
    s.add_argument('--pub', action='append', default=[])
    s.add_argument('--sub', action='append', default=[])
    s.add_argument('--srv', action='append', default=[])
    s.add_argument('--take', action='append', default=[])
    s.add_argument('--orbit')
    s = sub.add_parser('rosout'); s.add_argument('node')
    s.add_argument('--linger', type=float, default=1.0)
    s.add_argument('--provoke', type=int, default=0)
    s.add_argument('--node-fq', default='/hopf_wheelset')
    s = sub.add_parser('clock'); s.add_argument('node')
    s.add_argument('--sec', type=float, required=True)
    s.add_argument('--set'); s.add_argument('--refuse')
    a = p.parse_args()
    if a.cmd == 'resolve':
        try:
            out = cmd_resolve(a)
        except Exception as e:
            print(f'graph_peer resolve: {type(e).__name__}: {e}', file=sys.stderr)
            sys.exit(1)
        print(json.dumps(out))
        return
    rclpy.init()
    node = Node(a.name or f'graph_peer_{a.cmd}')
    try:
        out = globals()[f'cmd_{a.cmd}'](node, a)
    except Exception as e:  # reported to the Rust test, which fails with it
        print(f'graph_peer {a.cmd}: {type(e).__name__}: {e}', file=sys.stderr)
        sys.exit(1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(out))


if __name__ == '__main__':
    main()
