# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Service round trips of attitude_node against a bare rclpy Trigger server in its own process,
for the three client patterns Python nodes use, idle and under the rated IMU load (issue 13)."""
import math
import os
import random
import statistics
import subprocess
import sys
import threading
import time

from common import Steal, Table
from support.env import SUPPORT
from support.loadgen import run_left_tasks

PATTERNS = {
    'usual': 'call_async + rclpy.spin_until_future_complete (own executor, leftovers run between calls)',
    'busy': 'call_async + spin_once(timeout 0) until done',
    'sync': 'client.call() while an executor spins in a thread',
    'frameclient': 'frames_kin FrameClient',
}


#: Calls per server and pattern, over all launches. The servers take turns call by call, so that a
#: stall of the machine longer than a call or two falls on every server alike rather than on the
#: block of one (with blocks of 40, one stall decided a p99).
CALLS = dict.fromkeys(PATTERNS, 3000)

#: Fresh sets of processes (servers, node, IMU driver, clients) the calls are spread over. On this
#: 2-core VM the p99 of one launch depends on how its threads happen to share the cores with the
#: busy-spinning client: 10 launches of 3000 calls gave loaded spin_once p99 ratios of 0.76-1.92
#: (median 0.80), on the same code. The percentiles are taken over the pooled calls, and the
#: per-launch range is printed beside them.
LAUNCHES = 5

SERVERS = ('node', 'tv', 'bare')


def percentile(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, max(0, int(math.ceil(p / 100.0 * len(v))) - 1))]


class Caller:
    """One client node per (server, pattern); ``block(n)`` returns n round trips in ms."""

    def __init__(self, srv_type, name, make, pattern):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy, self.make, self.pattern = rclpy, make, pattern
        self.node = rclpy.create_node(f'caller_{pattern}_{random.randint(0, 10 ** 9)}')
        if pattern == 'frameclient':
            from frames_kin.ros.client import _RawClient
            self.cli = _RawClient(self.node, srv_type, name)
            assert self.cli.wait_for_service(30), name
        else:
            self.cli = self.node.create_client(srv_type, name)
            assert self.cli.wait_for_service(timeout_sec=30), name
        self.ex = self.th = None
        self.stop = False
        if pattern == 'usual':
            # rclpy 7.1 leaves tasks on the executor at every call (see slowdown()), and each
            # call scans them all: its own executor, run empty between calls outside the timing,
            # so that every server is called at the same (empty) backlog
            self.ex = SingleThreadedExecutor()
        if pattern == 'sync':
            self.ex = SingleThreadedExecutor()
            self.ex.add_node(self.node)
            self.th = threading.Thread(target=self._spin, daemon=True)
            self.th.start()
        self.block(10)                                    # warm up

    def _spin(self):
        while not self.stop:
            self.ex.spin_once(timeout_sec=0.05)

    def block(self, n):
        out = []
        for _ in range(n):
            req = self.make()
            t = time.perf_counter()
            if self.pattern == 'usual':
                fut = self.cli.call_async(req)
                self.rclpy.spin_until_future_complete(self.node, fut, executor=self.ex, timeout_sec=5)
                ok = fut.done()
            elif self.pattern == 'frameclient':
                ok = self.cli.call(req, 5.0) is not None
            elif self.pattern == 'busy':
                fut = self.cli.call_async(req)
                t_end = time.monotonic() + 5
                while not fut.done() and time.monotonic() < t_end:
                    self.rclpy.spin_once(self.node, timeout_sec=0)
                ok = fut.done()
            else:
                ok = self.cli.call(req, timeout_sec=5) is not None
            out.append((time.perf_counter() - t) * 1e3)
            assert ok, 'a call timed out'
            if self.pattern == 'usual' and self.ex is not None:     # not timed; on the global
                run_left_tasks(self.ex)                             # executor (slowdown) left as is
        return out

    def close(self):
        self.stop = True
        if self.th:
            self.th.join(timeout=2)
        if self.ex:
            self.ex.shutdown()
        if self.pattern == 'frameclient':
            self.cli.destroy()
        self.node.destroy_node()


def round_trips(pairs, calls):
    """{label: [ms]}: ``calls`` round trips of each caller, the callers taking turns call by call."""
    out = {label: [] for label, _ in pairs}
    for _ in range(calls):
        for label, c in pairs:
            out[label] += c.block(1)
    return out


def launch(load_hz, calls):
    """One fresh set of processes: {pattern: {server: [ms]}} for node (transform_vector), tv (a
    bare TransformVector server) and bare (a bare Trigger server), ``calls[pattern]`` each."""
    from std_srvs.srv import Trigger

    from frames_kin_interfaces.srv import TransformVector
    from support.rosproc import NodeProcess
    bare = subprocess.Popen([sys.executable, str(SUPPORT / 'trigger_server.py')],
                            stdout=subprocess.PIPE, text=True)
    node = NodeProcess()
    load = None
    try:
        assert bare.stdout.readline().startswith('trigger_server up')
        assert node.wait_up()
        # the node needs an attitude: a short stream first (or the load itself)
        load = subprocess.Popen([sys.executable, str(SUPPORT / 'imu_publisher.py'),
                                 str(load_hz or 200), str(3600 if load_hz else 0.5)],
                                stdout=subprocess.PIPE, text=True)
        assert load.stdout.readline().startswith('imu_publisher matched')
        time.sleep(1.0)

        def tv():
            return TransformVector.Request(source_frame='imu_link', target_frame='enu', kind=1)
        res = {}
        for pat in PATTERNS:
            callers = [('node', Caller(TransformVector, 'transform_vector', tv, pat)),
                       ('tv', Caller(TransformVector, 'bare_transform_vector', tv, pat)),
                       ('bare', Caller(Trigger, 'bare_trigger', Trigger.Request, pat))]
            try:
                res[pat] = round_trips(callers, calls[pat])
            finally:
                for _, c in callers:
                    c.close()
        return res
    finally:
        if load is not None:
            load.terminate()
            load.wait(timeout=10)
        node.stop()
        bare.terminate()
        bare.wait(timeout=10)


def measure(load_hz=0, launches=LAUNCHES):
    """[{pattern: {server: [ms]}}, one per launch], ``CALLS`` spread over ``launches``."""
    return [launch(load_hz, {p: max(1, n // launches) for p, n in CALLS.items()}) for _ in range(launches)]


def pooled(runs, pat, server):
    """Every round trip of ``server`` under ``pat`` over all launches (ms)."""
    return [x for r in runs for x in r[pat][server]]


def table():
    """The service section."""
    t = Table('Service round trips against a bare server (issue 13)',
              'transform_vector (imu_link -> enu, VECTOR) on attitude_node against std_srvs/Trigger on a bare rclpy '
              f'server alone in its own process, the servers taking turns call by call ({CALLS["busy"]} calls per '
              f'server and pattern), spread over {LAUNCHES} fresh launches of '
              'every process and pooled, with the IMU idle and with a 400 Hz IMU driver process streaming into the '
              'node. With spin_until_future_complete each client spins an executor of its own, and what rclpy 7.1 '
              'leaves on it at every call is run before the next call, outside the timing (see the next table). '
              'In brackets: a bare server of the TransformVector type itself (constant answer), which shows what '
              'the message type costs the client pattern, and the range of the ratio over the launches taken one by '
              "one. Steal is the share of CPU time the hypervisor gave this VM's cores to other guests meanwhile. "
              'Target: <= 1.2x the bare Trigger server at p50 and p99 for the three rclpy patterns.')
    for load in (0, 400):
        cond = 'idle' if not load else f'IMU {load} Hz'
        steal = Steal()
        runs = measure(load)
        t.add(f'CPU steal while measuring, {cond}', f'{100 * steal.fraction():.1f} %', '-', '-', '-', None)
        for pat in PATTERNS:
            for q in (50, 99):
                n, tvb, b = (percentile(pooled(runs, pat, k), q) for k in SERVERS)
                each = [percentile(r[pat]['node'], q) / percentile(r[pat]['bare'], q) for r in runs]
                target = pat != 'frameclient'
                t.add(f'{PATTERNS[pat]}, {cond}, p{q}', f'{n:.3f} ms',
                      f'bare Trigger {b:.3f} ms (bare TransformVector {tvb:.3f} ms; launches '
                      f'{min(each):.2f}-{max(each):.2f}x)', f'{n / b:.2f}x',
                      '<= 1.2x' if target else '-', n / b <= 1.2 if target else None)
    return t


#: Calls in the slowdown measurement, and the window of calls each median is taken over.
SLOWDOWN_CALLS, SLOWDOWN_WINDOW = 500, 50


def slowdown():
    """The usual pattern in rclpy 7.1 (Jazzy) gets slower with every call in a process: each
    wait adds a done callback to the future, each callback becomes a task on the executor when
    the future completes, and spin_until_future_complete returns before running them. The next
    call runs them, one executor iteration each, and every iteration adds another done callback
    to its own future: the list grows by 3 a call. FrameClient keeps nothing."""
    from std_srvs.srv import Trigger
    t = Table('The usual client pattern slows down with every call (issue 13)',
              f'{SLOWDOWN_CALLS} calls of one client, one after another, to a bare std_srvs/Trigger server in its '
              f'own process, with the global executor as rclpy.spin_until_future_complete uses it; medians over the '
              f'first and the last {SLOWDOWN_WINDOW} calls. Upstream rclpy fixed the accumulation later (pull '
              'requests 1374 and 1702); the service benchmark above gives each client its own executor and runs '
              'what a call leaves on it before the next call, outside the timing.')
    bare = subprocess.Popen([sys.executable, str(SUPPORT / 'trigger_server.py')],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert bare.stdout.readline().startswith('trigger_server up')
        for pat in ('usual', 'frameclient'):
            c = Caller(Trigger, 'bare_trigger', Trigger.Request, pat)
            if pat == 'usual':
                c.ex.shutdown()
                c.ex = None                              # the global executor, as users call it
            ex = c.rclpy.get_global_executor()
            try:
                before = len(ex._tasks)                           # rclpy's own list, read only
                v = c.block(SLOWDOWN_CALLS)
                after = len(ex._tasks)
            finally:
                c.close()
            first, last = (statistics.median(w) for w in (v[:SLOWDOWN_WINDOW], v[-SLOWDOWN_WINDOW:]))
            label = 'call_async + rclpy.spin_until_future_complete (the global executor)' if pat == 'usual' \
                else PATTERNS[pat]
            t.add(f'{label}, p50 of calls {SLOWDOWN_CALLS - SLOWDOWN_WINDOW + 1}-{SLOWDOWN_CALLS}',
                  f'{last:.3f} ms', f'calls 1-{SLOWDOWN_WINDOW}: {first:.3f} ms'
                  + (f'; tasks on the global executor: {before} before, {after} after' if pat == 'usual' else ''),
                  f'{last / first:.2f}x', '-', None)
    finally:
        bare.terminate()
        bare.wait(timeout=10)
    return t


def run():
    """Return the tables."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(10, 99)))
    import rclpy
    rclpy.init()
    try:
        return [table(), slowdown()]
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    for tb in run():
        print(tb.markdown())
