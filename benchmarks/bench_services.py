# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Service round trips of attitude_node against a bare rclpy Trigger server in its own process,
for the three client patterns Python nodes use, idle and under the rated IMU load (issue 13)."""
import math
import os
import pathlib
import random
import subprocess
import sys
import threading
import time

from common import Steal, Table

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'test'))

PATTERNS = {
    'usual': 'call_async + rclpy.spin_until_future_complete',
    'busy': 'call_async + spin_once(timeout 0) until done',
    'sync': 'client.call() while an executor spins in a thread',
    'frameclient': 'frames_kin FrameClient',
}


#: Calls per server and pattern. The servers take turns call by call, so that a stall of the
#: machine longer than a call or two falls on every server alike rather than on the block of
#: one (with blocks of 40, one stall decided a p99); 400 for the usual pattern (about 40 ms a call).
CALLS = {'usual': 400, 'busy': 1000, 'sync': 1000, 'frameclient': 1000}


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
                self.rclpy.spin_until_future_complete(self.node, fut, timeout_sec=5)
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
            assert ok, 'a call timed out'
            out.append((time.perf_counter() - t) * 1e3)
        return out

    def close(self):
        self.stop = True
        if self.th:
            self.th.join(timeout=2)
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


def measure(load_hz=0):
    """{pattern: {server: (p50, p99)}} for node (transform_vector), tv (a bare TransformVector
    server) and bare (a bare Trigger server)."""
    from std_srvs.srv import Trigger

    from frames_kin_interfaces.srv import TransformVector
    from rosproc import NodeProcess
    bare = subprocess.Popen([sys.executable, str(HERE.parent / 'test' / 'trigger_server.py')],
                            stdout=subprocess.PIPE, text=True)
    node = NodeProcess()
    load = None
    try:
        assert bare.stdout.readline().startswith('trigger_server up')
        assert node.wait_up()
        # the node needs an attitude: a short stream first (or the load itself)
        load = subprocess.Popen([sys.executable, str(HERE.parent / 'test' / 'imu_publisher.py'),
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
                got = round_trips(callers, CALLS[pat])
            finally:
                for _, c in callers:
                    c.close()
            res[pat] = {k: (percentile(v, 50), percentile(v, 99)) for k, v in got.items()}
        return res
    finally:
        if load is not None:
            load.terminate()
            load.wait(timeout=10)
        node.stop()
        bare.terminate()
        bare.wait(timeout=10)


def table():
    """The service section."""
    t = Table('Service round trips against a bare server (issue 13)',
              'transform_vector (imu_link -> enu, VECTOR) on attitude_node against std_srvs/Trigger on a bare rclpy '
              'server alone in its own process, the servers taking turns call by call (1000 calls per server; 400 '
              'for spin_until_future_complete), with the IMU idle and with a 400 Hz IMU driver process streaming '
              'into the node. In brackets: a bare server of the TransformVector type '
              'itself (constant answer), which shows what the message type costs the client pattern. Steal is the '
              "share of CPU time the hypervisor gave this VM's cores to other guests meanwhile. Target: <= 1.2x the "
              'bare Trigger server at p50 and p99 for the three rclpy patterns.')
    for load in (0, 400):
        steal = Steal()
        res = measure(load)
        t.add(f'CPU steal while measuring, {"idle" if not load else f"IMU {load} Hz"}',
              f'{100 * steal.fraction():.1f} %', '-', '-', '-', None)
        for pat, r in res.items():
            for i, p in enumerate(('p50', 'p99')):
                n, tvb, b = r['node'][i], r['tv'][i], r['bare'][i]
                target = pat != 'frameclient'
                t.add(f'{PATTERNS[pat]}, {"idle" if not load else f"IMU {load} Hz"}, {p}', f'{n:.3f} ms',
                      f'bare Trigger {b:.3f} ms (bare TransformVector {tvb:.3f} ms)', f'{n / b:.2f}x',
                      '<= 1.2x' if target else '-', n / b <= 1.2 if target else None)
    return t


def run():
    """Return the tables."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(10, 99)))
    import rclpy
    rclpy.init()
    try:
        return [table()]
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    for tb in run():
        print(tb.markdown())
