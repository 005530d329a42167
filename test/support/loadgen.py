# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Drive a running attitude_node (or the echo peer) over DDS: paced IMU streams, outputs and
latencies, concurrent service clients, and the node's memory. Used by the soak tests and the
node benchmark.

``python test/support/loadgen.py hammer N [trigger]`` runs N service clients in a process of their own (what
``HammerProcess`` starts): the other nodes of a robot calling the service, without taking the
GIL of the process that drives and records the IMU stream."""
import json
import math
import os
import statistics
import subprocess
import sys
import threading
import time


class Driver:
    """A client node spinning in its own thread; publishes Imu, records attitude/pose."""

    def __init__(self, name='frames_kin_driver'):
        """rclpy must be initialised."""
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import Imu
        self.rclpy = rclpy
        self.node = rclpy.create_node(name)
        self.Imu = Imu
        from sensor_msgs.msg import MagneticField
        self.MagneticField = MagneticField
        self.pub = self.node.create_publisher(Imu, 'imu/data_raw', qos_profile_sensor_data)
        self.mag_pub = self.node.create_publisher(MagneticField, 'imu/mag', qos_profile_sensor_data)
        self.recv = {}
        self.lock = threading.Lock()
        self.sub = self.node.create_subscription(PoseStamped, 'attitude/pose', self._on_pose, 10000)
        from diagnostic_msgs.msg import DiagnosticArray
        self.diag = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.stop_flag = False
        self.thread.start()

    def _spin(self):
        while not self.stop_flag and self.rclpy.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def _on_diag(self, m):
        with self.lock:
            self.diag.append(m)

    def _on_pose(self, m):
        s = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        with self.lock:
            self.recv[s] = time.monotonic()

    def wait_matched(self, timeout=20.0, node_reports=True):
        """Until the node's subscription and publisher are matched both ways: ours see the node's
        endpoints, and (``node_reports``) the node's diagnostics report ours. A peer without
        diagnostics (the echo node) gets a settle time instead."""
        t_end = time.monotonic() + timeout
        sub = self.sub
        while time.monotonic() < t_end:
            if self.pub.get_subscription_count() and sub.get_publisher_count():
                break
            time.sleep(0.05)
        else:
            return False
        if not node_reports:
            time.sleep(1.5)
            return True
        while time.monotonic() < t_end:
            with self.lock:
                st = [s for m in self.diag for s in m.status if s.name.endswith('attitude integrator')]
            if st:
                v = {kv.key: kv.value for kv in st[-1].values}
                if int(v.get('imu_publishers', 0)) >= 1 and int(v.get('pose_subscribers', 0)) >= 1:
                    return True
            time.sleep(0.05)
        return False

    def stream(self, rate_hz, seconds, t0_ns, w=(0.01, -0.02, 0.03), frame='imu_link', bad=None, mag_hz=0.0):
        """Publish a paced stream; returns {stamp: send time}. ``bad(k, msg)`` may spoil a message.
        ``mag_hz`` > 0: also a MagneticField on imu/mag at about that rate (with the IMU sample of
        its stamp, before it), and the IMU level (specific force 9.81 m/s^2 up), for the aiding."""
        sent = {}
        n = int(rate_hz * seconds)
        period = 1.0 / rate_hz
        mag_every = max(int(round(rate_hz / mag_hz)), 1) if mag_hz > 0 else 0
        start = time.monotonic()
        for k in range(n):
            m = self.Imu()
            s = t0_ns + int(round(k * period * 1e9))
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(s, 1_000_000_000)
            m.header.frame_id = frame
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
            m.orientation_covariance[0] = -1.0
            if mag_every:
                m.linear_acceleration.z = 9.81
                if k % mag_every == 0:
                    f = self.MagneticField()
                    f.header.stamp, f.header.frame_id = m.header.stamp, frame
                    f.magnetic_field.x, f.magnetic_field.z = 0.2e-4, -0.4e-4     # north and down, level, flu
                    self.mag_pub.publish(f)
            good = True
            if bad is not None:
                good = bad(k, m)
            target = start + k * period
            now = time.monotonic()
            if target > now:
                time.sleep(target - now)
            if good:
                sent[s] = time.monotonic()
            self.pub.publish(m)
        return sent

    def collect(self, sent, timeout=5.0):
        """Wait for the outputs of ``sent``; returns (received count, latencies ms sorted)."""
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            with self.lock:
                if all(s in self.recv for s in sent):
                    break
            time.sleep(0.05)
        with self.lock:
            lat = sorted((self.recv[s] - t) * 1e3 for s, t in sent.items() if s in self.recv)
        return len(lat), lat

    def node_counts(self, timeout=3.0):
        """The next /diagnostics key-values of attitude_node (received, count_*)."""
        n0 = len(self.diag)
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end and len(self.diag) <= n0:
            time.sleep(0.05)
        if not self.diag:
            return {}
        return {kv.key: kv.value for kv in self.diag[-1].status[0].values}

    def close(self):
        """Stop spinning and destroy the node."""
        self.stop_flag = True
        self.thread.join(timeout=5)
        self.node.destroy_node()


def percentile(sorted_vals, p):
    """p-th percentile of a sorted list (nearest rank)."""
    if not sorted_vals:
        return math.nan
    k = min(len(sorted_vals) - 1, max(0, int(math.ceil(p / 100.0 * len(sorted_vals))) - 1))
    return sorted_vals[k]


def rss_mb(pid):
    """Resident memory of a process, MB (from /proc)."""
    with open(f'/proc/{pid}/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return math.nan


def run_left_tasks(executor, limit=10_000):
    """Run what rclpy 7.1 leaves on ``executor`` after ``spin_until_future_complete``: a task per
    done callback of the future. Left there, the next call runs them one executor iteration
    each and adds as many again (3 a call net): a client calling in a loop went from a median of
    1.7 ms (calls 1-50) to 18.4 ms (calls 451-500) (docs/node.md)."""
    for _ in range(limit):
        if not executor._tasks:                   # rclpy's own list, read only
            return
        executor.spin_once(timeout_sec=0)
    raise RuntimeError('tasks left on the executor do not finish')


class ServiceHammer:
    """Threads calling transform_vector in a loop; counts calls and answers."""

    def __init__(self, n_threads=3, make_request=None, srv_type=None, name='transform_vector'):
        """Each thread has its own node and client (``srv_type`` on ``name``; by default
        transform_vector)."""
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from frames_kin_interfaces.srv import TransformVector
        self.TV = TransformVector
        srv_type = srv_type or TransformVector
        self.make_request = make_request or (self.default_request if srv_type is TransformVector
                                             else (lambda k: srv_type.Request()))
        self.calls = self.answers = self.failures = 0
        self.latencies = []
        self.lost = []              # (thread, call index, seconds waited) of each unanswered call
        self.lock = threading.Lock()
        self.stop_flag = False
        self.threads = []
        # the response history of FrameClient: with the default 10, rmw_fastrtps's delivery of
        # every response to every client drops a client's own answer now and then under load
        from frames_kin.ros.client import RESPONSE_QOS
        for i in range(n_threads):
            node = rclpy.create_node(f'frames_kin_hammer_{i}')
            cli = node.create_client(srv_type, name, qos_profile=RESPONSE_QOS)
            ex = SingleThreadedExecutor()
            ex.add_node(node)
            self.threads.append((threading.Thread(target=self._run, args=(i, node, cli, ex), daemon=True), node))

    def default_request(self, k):
        """A VECTOR request imu_link -> enu, latest."""
        r = self.TV.Request(source_frame='imu_link', target_frame='enu', kind=1)
        r.vector.x, r.vector.y, r.vector.z = 1.0, 2.0, 3.0
        return r

    def _run(self, i, node, cli, ex):
        if not cli.wait_for_service(timeout_sec=20):
            return
        k = 0
        while not self.stop_flag:
            req = self.make_request(k)
            k += 1
            t0 = time.monotonic()
            fut = cli.call_async(req)
            with self.lock:
                self.calls += 1
            ex.spin_until_future_complete(fut, timeout_sec=5.0)
            waited = time.monotonic() - t0
            ok = fut.done() and fut.result() is not None      # before the leftovers: a late answer stays lost
            run_left_tasks(ex)                                 # not timed: rclpy's leftovers, not the call
            if ok:
                with self.lock:
                    self.answers += 1
                    self.latencies.append(waited * 1e3)
                    if not getattr(fut.result(), 'success', True):
                        self.failures += 1
            else:
                with self.lock:
                    self.lost.append((i, k - 1, round(waited, 3)))
            time.sleep(0.002)

    def start(self):
        """Start every thread."""
        for t, _ in self.threads:
            t.start()

    def wait_answers(self, n, timeout=30.0):
        """Until ``n`` calls have been answered (True), or the timeout."""
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            with self.lock:
                if self.answers >= n:
                    return True
            time.sleep(0.01)
        return False

    def stop(self):
        """Stop and destroy."""
        self.stop_flag = True
        for t, node in self.threads:
            t.join(timeout=10)
            node.destroy_node()
        return statistics.median(self.latencies) if self.latencies else math.nan


class HammerProcess:
    """``ServiceHammer`` in a child process; the same calls (start, wait_answers, stop) and, after
    ``stop``, the same counts (calls, answers, failures, lost, latencies); ``close`` ends the
    child on clean-up paths."""

    def __init__(self, n_threads=3, trigger=False):
        """``trigger``: call the bare server's ``bare_trigger`` instead of transform_vector."""
        self._args = [sys.executable, os.path.abspath(__file__), 'hammer', str(n_threads)]
        if trigger:
            self._args.append('trigger')
        self._env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        self.proc = None
        self.calls = self.answers = self.failures = 0
        self.lost, self.latencies = [], []
        self._lines = []
        self._cv = threading.Condition()
        self._p50 = math.nan

    def close(self):
        """End the child whatever its state (for clean-up paths; never raises)."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass

    def start(self):
        """Start the child; its clients begin calling once their service is up."""
        self.proc = subprocess.Popen(self._args, env=self._env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True)
        threading.Thread(target=self._read, args=(self.proc.stdout,), daemon=True).start()

    def _read(self, out):
        for line in out:
            with self._cv:
                self._lines.append(line)
                self._cv.notify_all()
        with self._cv:
            self._lines.append(None)
            self._cv.notify_all()

    def _line(self, prefix, timeout):
        t_end = time.monotonic() + timeout
        with self._cv:
            while True:
                for line in self._lines:
                    if line is None:
                        return None
                    if line.startswith(prefix):
                        return line[len(prefix):].strip()
                left = t_end - time.monotonic()
                if left <= 0:
                    return None
                self._cv.wait(left)

    def wait_answers(self, n, timeout=30.0):
        """Until every client has had an answer (``n`` is that count; True), or the timeout."""
        got = self._line('answered ', timeout)
        return got is not None and int(got) >= n

    def stop(self, timeout=20.0):
        """Stop the clients (the child is killed if it does not end) and read their counts; the
        median latency (ms). Safe to call twice, or without ``start``."""
        if self.proc is None or self.proc.returncode is not None:
            return self._p50
        try:
            self.proc.stdin.write('stop\n')
            self.proc.stdin.close()
        except (BrokenPipeError, ValueError, OSError):
            pass
        got = self._line('counts ', timeout)
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5)
        self.proc.stdout.close()
        if got is None:
            raise RuntimeError(f'the hammer process gave no counts (exit {self.proc.returncode})')
        c = json.loads(got)
        self.calls, self.answers, self.failures = c['calls'], c['answers'], c['failures']
        self.lost, self.latencies = c['lost'], c['latencies']
        self._p50 = statistics.median(self.latencies) if self.latencies else math.nan
        return self._p50


def _hammer_main(argv):
    import rclpy
    n = int(argv[0])
    trigger = argv[1:] == ['trigger']
    rclpy.init()
    try:
        if trigger:
            from std_srvs.srv import Trigger
            ham = ServiceHammer(n, srv_type=Trigger, name='bare_trigger')
        else:
            ham = ServiceHammer(n)
        ham.start()
        if ham.wait_answers(n, timeout=15.0):
            print(f'answered {ham.answers}', flush=True)
        sys.stdin.readline()                  # 'stop', or the parent went away
        ham.stop()
        print('counts ' + json.dumps({'calls': ham.calls, 'answers': ham.answers, 'failures': ham.failures,
                                      'lost': ham.lost, 'latencies': ham.latencies}), flush=True)
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    if sys.argv[1:2] != ['hammer']:
        sys.exit('usage: loadgen.py hammer N [trigger]')
    sys.exit(_hammer_main(sys.argv[2:]))
