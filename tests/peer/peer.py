"""rclpy (ROS 2 Jazzy, Fast DDS) peer of the hopf-wheelset node, driven by tests/ros_interop.rs.

Each subcommand does one thing a ROS user would do, prints ONE JSON object on stdout and exits 0,
or prints the reason on stderr and exits 1 (`client` and `hold` instead print one JSON object per
line, an event each, as it happens). Every wait is bounded (--timeout) and waits for an
event (discovery, a sample, a response), never a fixed sleep.

  latched NODE            late joiner: ~/hopf_point, ~/branch, ~/time_series, ~/continued_branch
  stream NODE NAME VALUE  subscribe ~/branch_point + ~/time_series, then set NAME:=VALUE and
                          collect the new computation's points
  orbit NODE N@SPEED ...  call ~/get_orbit for each request (N samples at SPEED m/s)
  set NODE NAME VALUE ... set parameters through NODE/set_parameters (as `ros2 param set`),
                          report each result, then the latched branch that follows
  burst NODE NAME V1 V2 . set NAME to the values in quick pairs; every branch seen (--all: each
                          pair waits for all four latched topics, not only branch and hopf_point)
  graph NODE              node list + list/get/describe parameters, parameter types
  atomic NODE NAME VALUE ...
                          set the pairs in one SetParametersAtomically call, read them back
  params_client NODE --calls K
                          K GetParameters calls back to back, each answer checked; lost ones
                          counted (one client of a burst of parameter clients)
  client NODE N@SPEED ... --calls K
                          one client of a load test: connect (a first call, retried while it is
                          lost), print {"event": "ready"}, wait for a line on stdin, make K calls
                          back to back (cycling through the requests; a call without an answer
                          after --call-timeout is sent again, up to --retries times, and
                          reported), print {"event": "done", ...}
  hold NODE [--orbit N@SPEED]
                          subscribe to the four latched topics (and optionally send one
                          ~/get_orbit call), printing one JSON line per event, until killed
                          (made to be killed mid-transfer, or to watch a node restart)
  supersede NODE NAME V1 V2 V3
                          set NAME:=V1 (a long sweep), set V2 as soon as the first ~/branch_point
                          of V1 arrives (mid-sweep), set V3 as soon as V2's ~/branch arrives (its
                          continuation running); every latched message and point seen, in order
  get_many NODE --count N  one GetParameters call asking for N names (mass, h3,
                          epsilon_points, then unknown ones): what came back, how long it took,
                          and the node's /rosout lines meanwhile
  set_many NODE --count N [--name-length L]
                          one SetParameters call of N unknown names (no_such_parameter_I, or
                          names of L letters) set to 1.0: the results, the round trip
  orbit_summary NODE N@SPEED
                          one ~/get_orbit call (after a first one without samples, to connect);
                          the answer without the samples but their count and three of them
                          (first, middle, last), and the round trip
  late NODE --durability transient_local|volatile [--linger S]
                          a late subscriber (depth 1) of the four latched topics: every message
                          received (topic, revision, time), until all four came (transient
                          local) or the publishers matched (volatile), then S seconds more
  revision NODE NAME VALUE [--orbit N@SPEED]
                          wait until the current revision is complete on ~/hopf_point, set
                          NAME:=VALUE (and at once call ~/get_orbit), then record every latched
                          message (topic, revision, status, arrival time) until ~/hopf_point of
                          the new revision says no result is pending
  namesake --name NAME     an rclpy node NAME on the graph, doing nothing, until killed
  speed_stream NODE --rate HZ --seconds S [--speed V]
                          publish std_msgs/Float64 V m/s at HZ on NODE/forward_speed (reliable, as
                          `ros2 topic pub`), count the ~/hunting_state messages received; print
                          {"event": "ready", "gid": [...]} (this publisher's DDS GUID as rclpy
                          lists it) once a first state came back, then S seconds later
                          {"event": "done", "per_second": [...]} (states received in each second)
  load NODE FILE ...      as `ros2 param load --use-wildcard NODE FILE` for each FILE in turn
                          (Jazzy's ros2param: rclpy's AsyncParameterClient.load_parameter_file,
                          i.e. parameter_dict_from_yaml_file + one SetParameters call): what was
                          sent (each value's type and text), each result, every parameter read
                          back with GetParameters, and the file's values as PyYAML reads them
A VALUE `@type=N` is a ParameterValue of type code N and nothing else set (a type rcl does not
have, for N > 9); a NAME `@long=N` (set, atomic) is N letters `n` (longer than a command line
argument may be).
NODE is the fully qualified node name, e.g. /hopf_wheelset or /rig/front. --name NAME names the
peer's own node (default peer_<subcommand>).
"""
import argparse
import json
import math
import sys
import threading
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hopf_wheelset_msgs.msg import Branch, BranchPoint, ContinuedBranch, HopfPoint, TimeSeries
from hopf_wheelset_msgs.srv import GetOrbit
from rcl_interfaces.msg import Log, Parameter, ParameterEvent, ParameterType, ParameterValue
from rcl_interfaces.srv import (DescribeParameters, GetParameters, GetParameterTypes,
                                ListParameters, SetParameters, SetParametersAtomically)

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
# what rcl and ros2-client use for /rosout (transient local: the last lines reach a late joiner)
ROSOUT = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
STREAM = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)


def to_py(v):
    """A ROS message (or field value) as plain JSON-able Python."""
    if hasattr(v, 'get_fields_and_field_types'):
        return {f: to_py(getattr(v, f)) for f in v.get_fields_and_field_types()}
    if isinstance(v, (list, tuple)) or type(v).__name__ in ('ndarray', 'array'):
        return [to_py(x) for x in v]
    if isinstance(v, float):
        return v if math.isfinite(v) else repr(v)  # 'nan', 'inf' (JSON has no NaN)
    if hasattr(v, 'item'):  # numpy scalar
        return to_py(v.item())
    return v


def spin_until(node, cond, timeout, what):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f'timed out after {timeout} s waiting for {what}')
        rclpy.spin_once(node, timeout_sec=0.05)
    return time.monotonic() - t0


def call(node, client, req, timeout, what):
    if not client.wait_for_service(timeout_sec=timeout):
        raise TimeoutError(f'service {what} not available after {timeout} s')
    t0 = time.monotonic()
    fut = client.call_async(req)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
    if not fut.done():
        raise TimeoutError(f'no response from {what} after {timeout} s')
    return fut.result(), time.monotonic() - t0


def param_value(text):
    """Like `ros2 param set`: YAML-ish typing of the value text (`@type=N`: type code N)."""
    pv = ParameterValue()
    if text.startswith('@type='):
        pv.type = int(text[len('@type='):])
        return pv
    try:
        pv.integer_value = int(text)
        pv.type = ParameterType.PARAMETER_INTEGER
        return pv
    except ValueError:
        pass
    try:
        pv.double_value = float(text)
        pv.type = ParameterType.PARAMETER_DOUBLE
        return pv
    except ValueError:
        pass
    if text in ('true', 'false'):
        pv.bool_value = text == 'true'
        pv.type = ParameterType.PARAMETER_BOOL
        return pv
    pv.string_value = text
    pv.type = ParameterType.PARAMETER_STRING
    return pv


def param_name(text):
    """`@long=N`: a name of N letters; anything else as it is."""
    if text.startswith('@long='):
        return 'n' * int(text[len('@long='):])
    return text


_clients = {}


def set_params(node, target, pairs, timeout):
    # one client per service: a new client has to be discovered again (1-3 s)
    key = f'{target}/set_parameters'
    if key not in _clients:
        _clients[key] = node.create_client(SetParameters, key)
    cli = _clients[key]
    req = SetParameters.Request()
    for name, text in pairs:
        req.parameters.append(Parameter(name=param_name(name), value=param_value(text)))
    resp, dt = call(node, cli, req, timeout, f'{target}/set_parameters')
    return [{'successful': r.successful, 'reason': r.reason} for r in resp.results], dt


def cmd_latched(node, a):
    got = {}
    t0 = time.monotonic()
    def keep(key):
        def cb(m):
            if key not in got:
                got[key] = (m, time.monotonic() - t0)
        return cb
    node.create_subscription(HopfPoint, f'{a.node}/hopf_point', keep('hopf_point'), LATCHED)
    node.create_subscription(Branch, f'{a.node}/branch', keep('branch'), LATCHED)
    node.create_subscription(TimeSeries, f'{a.node}/time_series', keep('time_series'), LATCHED)
    node.create_subscription(ContinuedBranch, f'{a.node}/continued_branch',
                             keep('continued_branch'), LATCHED)
    spin_until(node, lambda: len(got) == 4, a.timeout,
               'hopf_point, branch, time_series and continued_branch')
    out = {k: to_py(m) for k, (m, _) in got.items()}
    out['latency'] = {k: dt for k, (_, dt) in got.items()}
    return out


def cmd_stream(node, a):
    points, series = [], []
    t0 = time.monotonic()
    node.create_subscription(BranchPoint, f'{a.node}/branch_point',
                             lambda m: points.append((m, time.monotonic() - t0)), STREAM)
    node.create_subscription(TimeSeries, f'{a.node}/time_series', series.append, LATCHED)
    # the latched series of the current parameter set tells us the revision before the change
    spin_until(node, lambda: series, a.timeout, 'the current time_series')
    old_rev = series[-1].parameters_revision
    spin_until(node, lambda: node.count_publishers(f'{a.node}/branch_point') > 0, a.timeout,
               'the branch_point publisher')
    # matched on our side; give the node's side the same chance (its reader match is async)
    results, _ = set_params(node, a.node, [(a.name, a.value)], a.timeout)
    if not results[0]['successful']:
        raise RuntimeError(f'set {a.name}={a.value} refused: {results[0]["reason"]}')
    new = lambda: [p for p, _ in points if p.parameters_revision > old_rev]
    spin_until(node, lambda: series[-1].parameters_revision > old_rev, a.timeout,
               'the new time_series')
    spin_until(node, lambda: len(new()) >= a.expect, a.timeout, f'{a.expect} new branch points')
    times = [dt for p, dt in points if p.parameters_revision > old_rev]
    return {'old_revision': old_rev, 'points': [to_py(p) for p in new()],
            'point_times': times, 'time_series': to_py(series[-1])}


def cmd_orbit(node, a):
    cli = node.create_client(GetOrbit, f'{a.node}/get_orbit')
    out = []
    for spec in a.requests:
        req = orbit_request(spec)
        wall = time.time()
        resp, dt = call(node, cli, req, a.timeout, f'{a.node}/get_orbit')
        d = to_py(resp)
        d['called_at'] = wall  # wall clock, to line up with the node's log
        d['round_trip'] = dt
        d['request'] = {'speed': to_py(req.speed), 'sample_count': req.sample_count}
        out.append(d)
    return {'responses': out}


def cmd_set(node, a):
    logs, events = [], []
    node.create_subscription(Log, '/rosout', logs.append, ROSOUT)
    # rclpy's own /parameter_events QoS (reliable, volatile, keep last 1000, as the node's
    # writer): volatile, so wait until every writer on the graph, the node's among them, is
    # matched before setting anything
    from rclpy.qos import qos_profile_parameter_events
    pe = node.create_subscription(ParameterEvent, '/parameter_events', events.append,
                                  qos_profile_parameter_events)
    ns, _, name = a.node.rpartition('/')

    def pe_matched():
        infos = node.get_publishers_info_by_topic('/parameter_events')
        return any(i.node_name == name and i.node_namespace == (ns or '/') for i in infos) \
            and pe.get_publisher_count() >= len(infos)
    spin_until(node, pe_matched, a.timeout, f'the /parameter_events writer of {a.node}')
    pairs = list(zip(a.pairs[0::2], a.pairs[1::2]))
    results, dt = set_params(node, a.node, pairs, a.timeout)
    out = {'results': results, 'round_trip': dt}
    accepted = [name for (name, _), r in zip(pairs, results) if r['successful']]
    if accepted:
        spin_until(node, lambda: any(e.node == a.node and
                                     {p.name for p in e.changed_parameters} & set(accepted)
                                     for e in events),
                   a.timeout, f'the /parameter_events announcement of {accepted}')
    if not all(r['successful'] for r in results):
        logger = a.node.lstrip('/').replace('/', '.')
        spin_until(node, lambda: any(l.name == logger and 'refused' in l.msg for l in logs),
                   a.timeout, f'the refusal on /rosout from logger {logger}')
    out['rosout'] = [{'name': l.name, 'level': l.level, 'msg': l.msg, 'file': l.file,
                      'line': l.line} for l in logs]
    got = []
    node.create_subscription(Branch, f'{a.node}/branch', got.append, LATCHED)
    if a.wait_revision is not None:
        spin_until(node, lambda: got and got[-1].hopf.parameters_revision >= a.wait_revision,
                   a.timeout, f'a branch of parameter revision {a.wait_revision}')
    else:
        spin_until(node, lambda: got, a.timeout, 'the latched branch')
    # whatever else the writer's history delivers to this late joiner arrives with the first;
    # keep listening a moment to see it (bounded, after the event waited for)
    t = time.monotonic()
    while time.monotonic() - t < 0.5:
        rclpy.spin_once(node, timeout_sec=0.05)
    out['branch_revisions'] = [b.hopf.parameters_revision for b in got]
    out['parameter_events'] = [
        {'node': e.node, 'changed': {p.name: to_py(p.value.double_value if p.value.type == 3
                                                  else p.value.integer_value)
                                     for p in e.changed_parameters}}
        for e in events]
    out['branch'] = to_py(got[-1])
    return out


def cmd_burst(node, a):
    """Set NAME to the VALUES two at a time: the second change of a pair follows the first at
    once (superseding its computation), then wait for the pair's branch. Record every latched
    branch / hopf_point that arrives."""
    branches, hopfs, series, continued = [], [], [], []
    node.create_subscription(Branch, f'{a.node}/branch', branches.append, LATCHED)
    node.create_subscription(HopfPoint, f'{a.node}/hopf_point', hopfs.append, LATCHED)
    if a.all:
        node.create_subscription(TimeSeries, f'{a.node}/time_series', series.append, LATCHED)
        node.create_subscription(ContinuedBranch, f'{a.node}/continued_branch',
                                 continued.append, LATCHED)
    spin_until(node, lambda: branches and hopfs, a.timeout, 'the current branch and hopf_point')
    base = branches[-1].hopf.parameters_revision
    t_start = time.monotonic()
    results = []
    rev = base
    for i in range(0, len(a.values), 2):
        for v in a.values[i:i + 2]:
            r, _ = set_params(node, a.node, [(a.name, v)], a.timeout)
            results += r
            rev += 1
        spin_until(node, lambda: branches[-1].hopf.parameters_revision == rev
                   and hopfs[-1].parameters_revision == rev, a.timeout,
                   f'branch and hopf_point of revision {rev}')
        if a.all:
            spin_until(node, lambda: series and series[-1].parameters_revision == rev
                       and continued and continued[-1].hopf.parameters_revision == rev,
                       a.timeout, f'time_series and continued_branch of revision {rev}')
    return {'base': base, 'results': results,
            'branch_revisions': [b.hopf.parameters_revision for b in branches],
            'hopf_revisions': [h.parameters_revision for h in hopfs],
            'elapsed': time.monotonic() - t_start,
            'last_branch': to_py(branches[-1])}


def orbit_request(spec):
    n, _, speed = spec.partition('@')  # N@SPEED: starts with a digit even for speed < 0
    return GetOrbit.Request(speed=float(speed), sample_count=int(n or 0))


def cmd_client(node, a):
    """One of the clients of a load test (a process of its own, so its own DDS participant)."""
    reqs = [orbit_request(s) for s in a.requests]
    qos = QoSProfile(depth=a.depth, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
    cli = node.create_client(GetOrbit, f'{a.node}/get_orbit', qos_profile=qos)
    t0 = time.monotonic()
    if not cli.wait_for_service(timeout_sec=a.timeout):
        raise TimeoutError(f'{a.node}/get_orbit not available after {a.timeout} s')
    # A request sent while the node has not yet discovered this client can be lost for good
    # (seen here with 20 clients joining at once; see docs/ros.md). A ROS client retries after a
    # timeout; so does this connection call, and (with --retries) each measured call, which is
    # then reported as retried and left out of the latencies.
    lost = 0
    while True:
        fut = cli.call_async(reqs[0])
        rclpy.spin_until_future_complete(node, fut, timeout_sec=a.handshake_timeout)
        if fut.done():
            break
        cli.remove_pending_request(fut)
        lost += 1
        if lost >= a.handshake_attempts:
            raise TimeoutError(f'{lost} connection calls lost in a row')
    emit(event='ready', lost_connection_calls=lost, connect_s=time.monotonic() - t0)
    # wait for "go" while spinning, as a live ROS node does
    go = []
    threading.Thread(target=lambda: go.append(sys.stdin.readline()), daemon=True).start()
    spin_until(node, lambda: go, 3 * a.timeout, '"go" on stdin')
    if not go[0]:
        raise RuntimeError('stdin closed before "go"')
    latencies, retried, failures, answers = [], [], [], {}
    t1 = time.monotonic()
    for j in range(a.calls):
        k = j % len(reqs)
        t = time.monotonic()
        for attempt in range(1 + a.retries):
            fut = cli.call_async(reqs[k])
            rclpy.spin_until_future_complete(node, fut, timeout_sec=a.call_timeout)
            if fut.done():
                break
            cli.remove_pending_request(fut)
        dt = time.monotonic() - t
        if not fut.done():
            failures.append({'call': j, 'request': a.requests[k], 'after': dt})
            continue
        if attempt == 0:
            latencies.append(dt)
        else:
            retried.append({'call': j, 'request': a.requests[k], 'attempts': attempt + 1,
                            'after': dt})
        ans = json.dumps(to_py(fut.result()), sort_keys=True)
        d = answers.setdefault(a.requests[k], {})
        d[ans] = d.get(ans, 0) + 1
    emit(event='done', latencies=latencies, retried=retried, failures=failures,
         elapsed=time.monotonic() - t1,
         answers={spec: [{'count': c, 'answer': json.loads(x)} for x, c in d.items()]
                  for spec, d in answers.items()})


def emit(**event):
    print(json.dumps(event), flush=True)


LATCHED_TOPICS = (('hopf_point', HopfPoint), ('branch', Branch), ('time_series', TimeSeries),
                  ('continued_branch', ContinuedBranch))


def revision_of(topic, m):
    """The parameter revision a latched message was computed from."""
    return int(m.parameters_revision if topic in ('hopf_point', 'time_series')
               else m.hopf.parameters_revision)


def hash_of(topic, m):
    """The parameter-set hash a latched message carries (~/time_series carries none)."""
    if topic == 'time_series':
        return None
    return int(m.parameters_hash if topic == 'hopf_point' else m.hopf.parameters_hash)


def cmd_hold(node, a):
    """Subscribe to the latched topics, optionally send one get_orbit call, print every event
    as one JSON line; meant to be killed (exits 1 if nobody does within a.timeout)."""
    t0 = time.monotonic()

    def seen(topic):
        return lambda m: emit(event='message', topic=topic, revision=revision_of(topic, m),
                              hash=hash_of(topic, m), t=time.monotonic() - t0)
    for topic, ty in LATCHED_TOPICS:
        node.create_subscription(ty, f'{a.node}/{topic}', seen(topic), LATCHED)
    spin_until(node, lambda: all(node.count_publishers(f'{a.node}/{t}') > 0
                                 for t, _ in LATCHED_TOPICS),
               a.timeout, 'the latched publishers')
    emit(event='matched', t=time.monotonic() - t0)
    if a.orbit:
        cli = node.create_client(GetOrbit, f'{a.node}/get_orbit')
        if not cli.wait_for_service(timeout_sec=a.timeout):
            raise TimeoutError('get_orbit not available')
        fut = cli.call_async(orbit_request(a.orbit))
        fut.add_done_callback(lambda f: emit(event='response', success=f.result().success,
                                             t=time.monotonic() - t0))
        emit(event='sent', t=time.monotonic() - t0)
    spin_until(node, lambda: False, a.timeout, 'being killed')  # raises after a.timeout


def cmd_supersede(node, a):
    got = {t: [] for t, _ in LATCHED_TOPICS}
    order = []  # [topic, revision] in arrival order, the points included
    points = []
    last_branch = []

    def keep(topic):
        def cb(m):
            rev = revision_of(topic, m)
            got[topic].append(rev)
            order.append([topic, rev])
            if topic == 'branch':
                last_branch[:] = [m]
        return cb
    for topic, ty in LATCHED_TOPICS:
        node.create_subscription(ty, f'{a.node}/{topic}', keep(topic), LATCHED)

    def point(m):
        points.append(m.parameters_revision)
        order.append(['branch_point', m.parameters_revision])
    node.create_subscription(BranchPoint, f'{a.node}/branch_point', point, STREAM)
    spin_until(node, lambda: all(got.values()), a.timeout, 'the current latched results')
    base = max(got['continued_branch'][-1], got['branch'][-1])
    spin_until(node, lambda: node.count_publishers(f'{a.node}/branch_point') > 0, a.timeout,
               'the branch_point publisher')
    results = []

    def set_one(v):
        r, _ = set_params(node, a.node, [(a.name, v)], a.timeout)
        if not r[0]['successful']:
            raise RuntimeError(f'set {a.name}={v} refused: {r[0]["reason"]}')
        results.extend(r)
    set_one(a.v1)
    spin_until(node, lambda: base + 1 in points, a.timeout, f'a branch_point of revision {base + 1}')
    points_before_v2 = points.count(base + 1)
    set_one(a.v2)
    spin_until(node, lambda: base + 2 in got['branch'], a.timeout, f'the branch of revision {base + 2}')
    set_one(a.v3)
    last = base + 3
    spin_until(node, lambda: all(v and v[-1] == last for v in got.values()), a.timeout,
               f'every latched topic at revision {last}')
    # anything stale would come after; listen on (bounded)
    t = time.monotonic()
    while time.monotonic() - t < a.linger:
        rclpy.spin_once(node, timeout_sec=0.05)
    return {'base': base, 'revisions': got, 'points': points, 'order': order,
            'points_of_v1_before_v2': points_before_v2, 'results': results,
            'last_branch': to_py(last_branch[0])}


def cmd_graph(node, a):
    ns, _, name = a.node.rpartition('/')
    ns = ns or '/'
    spin_until(node, lambda: (name, ns) in node.get_node_names_and_namespaces(), a.timeout,
               f'node {a.node} in the graph')
    nodes = [[n, s] for n, s in node.get_node_names_and_namespaces()]
    lst, _ = call(node, node.create_client(ListParameters, f'{a.node}/list_parameters'),
                  ListParameters.Request(), a.timeout, 'list_parameters')
    names = list(lst.result.names)
    got, _ = call(node, node.create_client(GetParameters, f'{a.node}/get_parameters'),
                  GetParameters.Request(names=names), a.timeout, 'get_parameters')
    values = {}
    for n, v in zip(names, got.values):
        values[n] = {'type': v.type, 'double': to_py(v.double_value), 'integer': v.integer_value,
                     'bool': v.bool_value}
    # and a name the node does not have, as `ros2 param describe` would send it
    desc, _ = call(node, node.create_client(DescribeParameters, f'{a.node}/describe_parameters'),
                   DescribeParameters.Request(names=names + ['no_such_parameter']), a.timeout,
                   'describe_parameters')
    types, _ = call(node, node.create_client(GetParameterTypes, f'{a.node}/get_parameter_types'),
                    GetParameterTypes.Request(names=names + ['no_such_parameter']), a.timeout,
                    'get_parameter_types')
    topics = {t: types for t, types in node.get_topic_names_and_types()}
    services = {s: types for s, types in node.get_service_names_and_types()}
    return {'nodes': nodes, 'parameters': values,
            'descriptors': [{'name': d.name, 'type': d.type, 'description': d.description,
                             'additional_constraints': d.additional_constraints,
                             'read_only': d.read_only,
                             'integer_range': [[r.from_value, r.to_value, r.step]
                                               for r in d.integer_range]}
                            for d in desc.descriptors],
            'types': dict(zip(names + ['no_such_parameter'], list(types.types))),
            'topics': topics, 'services': services}


def cmd_params_client(node, a):
    """K GetParameters calls back to back (one client of a burst of parameter clients), each
    answer checked; a call without an answer after --call-timeout counts as lost."""
    cli = node.create_client(GetParameters, f'{a.node}/get_parameters',
                             qos_profile=QoSProfile(depth=a.depth))
    if not cli.wait_for_service(timeout_sec=a.timeout):
        raise TimeoutError(f'{a.node}/get_parameters not available after {a.timeout} s')
    names = ['mass', 'h3', 'epsilon_points']
    lost, lat = 0, []
    for _ in range(a.calls):
        t0 = time.monotonic()
        fut = cli.call_async(GetParameters.Request(names=names))
        rclpy.spin_until_future_complete(node, fut, timeout_sec=a.call_timeout)
        if not fut.done():
            lost += 1
            cli.remove_pending_request(fut)
            continue
        lat.append(time.monotonic() - t0)
        v = fut.result().values
        if [x.type for x in v] != [3, 3, 2] or v[0].double_value != 907.0:
            raise ValueError(f'wrong answer {v}')
    return {'lost': lost, 'latencies': lat}


def cmd_atomic(node, a):
    """Set the NAME VALUE pairs in one SetParametersAtomically call (as `ros2 param load`
    with atomic loading), then read them back with GetParameters."""
    pairs = [(param_name(n), v) for n, v in zip(a.pairs[0::2], a.pairs[1::2])]
    req = SetParametersAtomically.Request()
    for name, text in pairs:
        req.parameters.append(Parameter(name=name, value=param_value(text)))
    resp, dt = call(node, node.create_client(SetParametersAtomically,
                                             f'{a.node}/set_parameters_atomically'),
                    req, a.timeout, 'set_parameters_atomically')
    names = [n for n, _ in pairs]
    got, _ = call(node, node.create_client(GetParameters, f'{a.node}/get_parameters'),
                  GetParameters.Request(names=names), a.timeout, 'get_parameters')
    return {'successful': resp.result.successful, 'reason': resp.result.reason,
            'round_trip': dt,
            'values': {n: to_py(v.double_value if v.type == 3 else v.integer_value)
                       for n, v in zip(names, got.values)}}


def rosout_of(node, target):
    logs = []
    node.create_subscription(Log, '/rosout', logs.append, ROSOUT)
    logger = target.lstrip('/').replace('/', '.')
    return lambda: [{'level': l.level, 'msg': l.msg} for l in logs if l.name == logger]


def cmd_get_many(node, a):
    known = ['mass', 'h3', 'epsilon_points']
    names = (known + [f'no_such_parameter_{i}' for i in range(a.count)])[:a.count]
    lines = rosout_of(node, a.node)
    cli = node.create_client(GetParameters, f'{a.node}/get_parameters')
    resp, dt = call(node, cli, GetParameters.Request(names=names), a.timeout,
                    f'{a.node}/get_parameters')
    # the node logs a refusal at once; give its /rosout line a moment (bounded)
    t = time.monotonic()
    while time.monotonic() - t < a.linger:
        rclpy.spin_once(node, timeout_sec=0.05)
    v = resp.values
    return {'asked': len(names), 'count': len(v), 'round_trip': dt,
            'types': [x.type for x in v[:3]], 'first': [to_py(x.double_value) for x in v[:2]],
            'not_set': sum(1 for x in v[3:] if x.type == ParameterType.PARAMETER_NOT_SET),
            'rosout': lines()}


def cmd_set_many(node, a):
    if a.name_length:
        names = [chr(ord('a') + i % 26) * a.name_length for i in range(a.count)]
    else:
        names = [f'no_such_parameter_{i}' for i in range(a.count)]
    req = SetParameters.Request()
    for n in names:
        req.parameters.append(Parameter(name=n, value=param_value('1.0')))
    cli = node.create_client(SetParameters, f'{a.node}/set_parameters')
    resp, dt = call(node, cli, req, a.timeout, f'{a.node}/set_parameters')
    return {'round_trip': dt, 'names': len(names),
            'results': [{'successful': r.successful, 'reason': r.reason} for r in resp.results]}


def cmd_orbit_summary(node, a):
    cli = node.create_client(GetOrbit, f'{a.node}/get_orbit')
    req = orbit_request(a.request)
    # a first call right after discovery can wait up to 3 s for Fast DDS to repair the request
    # (docs/ros.md, Known limitations): connect with a small call, then measure
    call(node, cli, GetOrbit.Request(speed=req.speed, sample_count=0), a.timeout,
         f'{a.node}/get_orbit')
    resp, dt = call(node, cli, req, a.timeout, f'{a.node}/get_orbit')
    orbits = []
    for o in resp.orbits:
        d = to_py(o)
        n = len(o.samples)
        d['samples'] = [to_py(o.samples[i]) for i in sorted({0, n // 2, n - 1})] if n else []
        d['sample_count'] = n
        orbits.append(d)
    return {'success': resp.success, 'message': resp.message, 'round_trip': dt,
            'parameters_revision': resp.parameters_revision, 'orbits': orbits}


def cmd_late(node, a):
    durability = {'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
                  'volatile': DurabilityPolicy.VOLATILE}[a.durability]
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=durability,
                     history=HistoryPolicy.KEEP_LAST)
    got = []
    t0 = time.monotonic()

    def keep(topic):
        return lambda m: got.append({'topic': topic, 'revision': revision_of(topic, m),
                                     't': time.monotonic() - t0})
    for topic, ty in LATCHED_TOPICS:
        node.create_subscription(ty, f'{a.node}/{topic}', keep(topic), qos)
    if a.durability == 'transient_local':
        spin_until(node, lambda: {g['topic'] for g in got} == {t for t, _ in LATCHED_TOPICS},
                   a.timeout, 'a message on each latched topic')
    else:
        spin_until(node, lambda: all(node.count_publishers(f'{a.node}/{t}') > 0
                                     for t, _ in LATCHED_TOPICS),
                   a.timeout, 'the latched publishers')
    matched = time.monotonic() - t0
    t = time.monotonic()
    while time.monotonic() - t < a.linger:
        rclpy.spin_once(node, timeout_sec=0.05)
    return {'messages': got, 'matched': matched}
def statuses(h):
    return {k: {'state': int(getattr(h, k).state), 'reason': getattr(h, k).reason}
            for k in ('branch_status', 'continued_branch_status', 'time_series_status')}


def complete(h):
    return all(v['state'] != 0 for v in statuses(h).values())


def cmd_revision(node, a):
    seen, last = [], {}
    def keep(topic):
        def cb(m):
            t = time.monotonic()
            rev = revision_of(topic, m)
            ev = {'topic': topic, 'revision': rev, 't': t}
            if topic == 'hopf_point':
                ev['statuses'] = statuses(m)
            else:
                ev['status'] = {'state': int(m.status.state), 'reason': m.status.reason}
                ev['count'] = len(m.samples if topic == 'time_series' else m.points)
            seen.append(ev)
            last[topic] = m
        return cb
    for topic, ty in LATCHED_TOPICS:
        node.create_subscription(ty, f'{a.node}/{topic}', keep(topic), LATCHED)
    spin_until(node, lambda: 'hopf_point' in last and complete(last['hopf_point']), a.timeout,
               'a complete current revision on hopf_point')
    base = last['hopf_point'].parameters_revision
    orbit_cli = None
    if a.orbit:
        orbit_cli = node.create_client(GetOrbit, f'{a.node}/get_orbit')
        call(node, orbit_cli, orbit_request(a.orbit), a.timeout, 'get_orbit (warm-up)')
    key = f'{a.node}/set_parameters'
    _clients[key] = node.create_client(SetParameters, key)
    if not _clients[key].wait_for_service(timeout_sec=a.timeout):
        raise TimeoutError(f'{key} not available')
    seen.clear()
    t_sent = time.monotonic()
    results, dt = set_params(node, a.node, [(a.name, a.value)], a.timeout)
    t_set = time.monotonic()
    out = {'base': base, 'results': results, 't_sent': t_sent, 't_set': t_set}
    if orbit_cli is not None:
        resp, odt = call(node, orbit_cli, orbit_request(a.orbit), a.timeout, 'get_orbit')
        out['orbit'] = to_py(resp)
        out['orbit']['round_trip'] = odt
    spin_until(node, lambda: last['hopf_point'].parameters_revision > base
               and complete(last['hopf_point']), a.timeout,
               f'hopf_point of revision {base + 1} with no result pending')
    t = time.monotonic()
    while time.monotonic() - t < 0.3:
        rclpy.spin_once(node, timeout_sec=0.05)
    out['events'] = seen
    out['latest'] = {k: to_py(m) for k, m in last.items()}
    if orbit_cli is not None:
        resp, _ = call(node, orbit_cli, orbit_request(a.orbit), a.timeout, 'get_orbit (after)')
        out['orbit_after'] = to_py(resp)
    return out


def cmd_speed_stream(node, a):
    from std_msgs.msg import Float64
    from hopf_wheelset_msgs.msg import HuntingState
    topic = f'{a.node}/forward_speed'
    pub = node.create_publisher(Float64, topic, 10)
    states = []
    node.create_subscription(HuntingState, f'{a.node}/hunting_state',
                             lambda m: states.append(time.monotonic()), STREAM)
    period = 1.0 / a.rate
    due = time.monotonic()

    def step():
        nonlocal due
        if time.monotonic() >= due:
            pub.publish(Float64(data=a.speed))
            due += period
        rclpy.spin_once(node, timeout_sec=max(0.0, min(0.005, due - time.monotonic())))
    t0 = time.monotonic()
    while not states:
        if time.monotonic() - t0 > a.timeout:
            raise TimeoutError(f'no hunting_state after {a.timeout} s')
        step()
    gids = [list(i.endpoint_gid)[:16] for i in node.get_publishers_info_by_topic(topic)
            if i.node_name == node.get_name()]
    if not gids:
        raise RuntimeError(f"rclpy does not list this node's publisher of {topic}")
    emit(event='ready', gid=gids[0])
    t1 = time.monotonic()
    while time.monotonic() - t1 < a.seconds:
        step()
    bins = [0] * int(math.ceil(a.seconds))
    for t in states:
        if 0 <= t - t1 < len(bins):
            bins[int(t - t1)] += 1
    emit(event='done', per_second=bins)


def cmd_load(node, a):
    from rclpy.parameter import parameter_dict_from_yaml_file
    from rclpy.parameter_client import AsyncParameterClient
    import yaml
    client = AsyncParameterClient(node, a.node)
    if not client.wait_for_services(timeout_sec=a.timeout):
        raise TimeoutError(f'the parameter services of {a.node} not available after {a.timeout} s')

    def done(fut, what):
        rclpy.spin_until_future_complete(node, fut, timeout_sec=a.timeout)
        if not fut.done():
            raise TimeoutError(f'no response to {what} after {a.timeout} s')
        return fut.result()
    out = []
    for path in a.files:
        # what `ros2 param load` sends (its own second read of the file, for the names)
        sent = list(parameter_dict_from_yaml_file(path, True).values())
        resp = done(client.load_parameter_file(path, True), f'load_parameter_file({path})')
        names = [p.name for p in sent]
        got = done(client.get_parameters(names), 'get_parameters')
        with open(path) as f:
            in_file = yaml.safe_load(f)['/**']['ros__parameters']
        out.append({
            'file': path,
            'sent': [{'name': p.name, 'type': p.value.type, 'string': p.value.string_value}
                     for p in sent],
            'results': [{'successful': r.successful, 'reason': r.reason} for r in resp.results],
            'read_back': {n: {'type': v.type, 'double': to_py(v.double_value),
                              'integer': v.integer_value, 'bool': v.bool_value}
                          for n, v in zip(names, got.values)},
            'in_file': {n: to_py(v) for n, v in in_file.items()},
        })
    return {'loads': out}


def cmd_namesake(node, a):
    """Just be a node (named by --name) on the graph: print {"event": "up"}, spin until killed."""
    emit(event='up')
    spin_until(node, lambda: False, a.timeout, 'being killed')


def main():
    p = argparse.ArgumentParser()
    p.add_argument('--timeout', type=float, default=30.0)
    sub = p.add_subparsers(dest='cmd', required=True)
    s = sub.add_parser('latched'); s.add_argument('node')
    s = sub.add_parser('stream'); s.add_argument('node'); s.add_argument('name')
    s.add_argument('value'); s.add_argument('--expect', type=int, required=True)
    s = sub.add_parser('orbit'); s.add_argument('node'); s.add_argument('requests', nargs='+')
    s = sub.add_parser('set'); s.add_argument('node'); s.add_argument('pairs', nargs='+')
    s.add_argument('--wait-revision', type=int)
    s = sub.add_parser('burst'); s.add_argument('node'); s.add_argument('name')
    s.add_argument('values', nargs='+'); s.add_argument('--all', action='store_true')
    s = sub.add_parser('graph'); s.add_argument('node')
    s = sub.add_parser('atomic'); s.add_argument('node'); s.add_argument('pairs', nargs='+')
    s = sub.add_parser('params_client'); s.add_argument('node')
    s.add_argument('--calls', type=int, default=20)
    s.add_argument('--depth', type=int, default=100)
    s.add_argument('--call-timeout', type=float, default=10.0)
    s = sub.add_parser('client'); s.add_argument('node'); s.add_argument('requests', nargs='+')
    s.add_argument('--calls', type=int, default=50)
    s.add_argument('--depth', type=int, default=10)
    s.add_argument('--call-timeout', type=float, default=5.0)
    s.add_argument('--retries', type=int, default=0)
    s.add_argument('--handshake-timeout', type=float, default=5.0)
    s.add_argument('--handshake-attempts', type=int, default=6)
    s = sub.add_parser('hold'); s.add_argument('node'); s.add_argument('--orbit')
    s = sub.add_parser('supersede'); s.add_argument('node'); s.add_argument('name')
    s.add_argument('v1'); s.add_argument('v2'); s.add_argument('v3')
    s.add_argument('--linger', type=float, default=1.0)
    s = sub.add_parser('get_many'); s.add_argument('node')
    s.add_argument('--count', type=int, required=True)
    s.add_argument('--linger', type=float, default=0.5)
    s = sub.add_parser('set_many'); s.add_argument('node')
    s.add_argument('--count', type=int, required=True)
    s.add_argument('--name-length', type=int, default=0)
    s = sub.add_parser('orbit_summary'); s.add_argument('node'); s.add_argument('request')
    s = sub.add_parser('late'); s.add_argument('node')
    s.add_argument('--durability', choices=['transient_local', 'volatile'], required=True)
    s.add_argument('--linger', type=float, default=1.0)
    s = sub.add_parser('load'); s.add_argument('node'); s.add_argument('files', nargs='+')
    s = sub.add_parser('namesake')
    s = sub.add_parser('speed_stream'); s.add_argument('node')
    s.add_argument('--rate', type=float, default=20.0)
    s.add_argument('--seconds', type=float, default=10.0)
    s.add_argument('--speed', type=float, default=50.0)
    s = sub.add_parser('revision'); s.add_argument('node'); s.add_argument('name')
    s.add_argument('value'); s.add_argument('--orbit')
    p.add_argument('--name')
    a = p.parse_args()
    rclpy.init()
    node = Node(a.name or f'peer_{a.cmd}')
    try:
        out = globals()[f'cmd_{a.cmd}'](node, a)
    except Exception as e:  # reported to the Rust test, which fails with it
        print(f'peer {a.cmd}: {type(e).__name__}: {e}', file=sys.stderr)
        sys.exit(1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if out is not None:
        print(json.dumps(out))


if __name__ == '__main__':
    main()
