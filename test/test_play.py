# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-play over real DDS: what a subscriber sees with the default options, --rate,
--loop and --no-clock, and the wait for subscribers."""
import math
import subprocess
import sys
import time

import numpy as np
import pytest

from frames_kin.tools.simulate import main as simulate
from support.env import REPO, require_ros


@pytest.fixture(scope='module')
def ros():
    require_ros()
    import rclpy
    from rclpy.node import Node
    rclpy.init()
    node = Node('frames_kin_play_watcher')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    b = tmp_path_factory.mktemp('play') / 'sim'
    assert simulate(['coning', '-o', str(b), '--rate', '100', '--duration', '2']) == 0
    return b


class Watch:
    """Subscribers on the IMU topic and /clock, recording stamps and arrival times."""

    def __init__(self, node, clock=True):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Imu
        self.node, self.imu, self.clock = node, [], []
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.subs = [node.create_subscription(Imu, 'imu/data_raw', lambda m: self.imu.append(
            (m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec, time.monotonic())), qos)]
        if clock:
            self.subs.append(node.create_subscription(Clock, '/clock', lambda m: self.clock.append(
                m.clock.sec * 10 ** 9 + m.clock.nanosec), 1000))

    def spin_until(self, cond, timeout):
        import rclpy
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            rclpy.spin_once(self.node, timeout_sec=0.02)
            if cond():
                return True
        return cond()

    def close(self):
        for s in self.subs:
            self.node.destroy_subscription(s)


def play(bag, *args):
    return subprocess.Popen([sys.executable, '-m', 'frames_kin.tools.play', str(bag), *args], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(p, timeout=60):
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate(timeout=10)
    return p.returncode, out, err


def test_default_waits_for_a_late_subscriber_and_not_for_every_topic(ros, bag):
    # Found in use: the first samples were lost (up to 177) without --wait-subscribers, and with
    # it play waited the full 30 s because the truth topic had no subscriber.
    t0 = time.monotonic()
    p = play(bag)                                  # plays /imu/data_raw and /ground_truth/pose
    time.sleep(2.0)                                # the subscriber comes late
    w = Watch(ros, clock=False)
    try:
        assert w.spin_until(lambda: len(w.imu) >= 201 or p.poll() is not None, 30)
        w.spin_until(lambda: len(w.imu) >= 201, 3)
        rc, out, err = finish(p)
    finally:
        w.close()
    assert rc == 0, err
    assert len(w.imu) == 201, (len(w.imu), err)
    assert time.monotonic() - t0 < 20.0


def test_rate_factor_changes_the_pace(ros, bag):
    spans = {}
    for rate in ('1.0', '2.0'):
        w = Watch(ros, clock=False)
        try:
            p = play(bag, '--topics', '/imu/data_raw', '--rate', rate, '--settle', '0.5')
            assert w.spin_until(lambda: len(w.imu) >= 201, 30)
            finish(p)
        finally:
            w.close()
        spans[rate] = w.imu[-1][1] - w.imu[0][1]
    # 2 s of stamps: about 2 s and 1 s of wall time
    assert 1.7 < spans['1.0'] < 3.0 and 0.8 < spans['2.0'] < 1.6, spans


def test_clock_follows_the_bag_unless_no_clock(ros, bag):
    for args, clocked in (((), True), (('--no-clock',), False)):
        w = Watch(ros)
        try:
            p = play(bag, '--topics', '/imu/data_raw', '--rate', '4', *args)
            assert w.spin_until(lambda: len(w.imu) >= 201, 30)
            finish(p)
            w.spin_until(lambda: False, 0.3)
        finally:
            w.close()
        stamps = {s for s, _ in w.imu}
        if clocked:
            assert len(w.clock) >= 150 and set(w.clock) <= stamps and w.clock == sorted(w.clock)
        else:
            assert w.clock == []


def test_loop_starts_again(ros, bag):
    w = Watch(ros, clock=False)
    try:
        p = play(bag, '--topics', '/imu/data_raw', '--rate', '4', '--loop')
        assert w.spin_until(lambda: len(w.imu) >= 450, 40)
    finally:
        p.terminate()
        finish(p, 10)
        w.close()
    stamps = [s for s, _ in w.imu]
    first = stamps[0]
    assert stamps.count(first) >= 2 and stamps.index(first, 1) == 201


def test_loop_into_a_sim_time_node_keeps_each_pass_and_resets_once_a_loop(ros, bag):
    # Found in use: with use_sim_time the last sample of each pass came out with the reset
    # attitude (/clock jumped back before that sample was integrated), and each loop logged two
    # resets. Oracles: every pass gives the same attitudes (same samples, same initial attitude),
    # and the last sample of a pass is within |w| dt (the bag's rates) of the one before it.
    from scipy.spatial.transform import Rotation

    from frames_kin.tools import bagio
    from support.rosclient import Running, stamp_ns
    n = Running(ros, '-p', 'use_sim_time:=true')
    c, closed = n.c, False
    with bagio.open_reader(str(bag)) as r:
        rates = dict(zip(*_imu_rates(r)))
    stamps = sorted(rates)
    # at the bag's own pace (100 Hz): a loaded machine's test client keeps up with every pose
    p = play(bag, '--topics', '/imu/data_raw', '--loop')
    try:
        assert c.spin(90.0, lambda: sum(1 for m in c.pose if stamp_ns(m.header) == stamps[-1]) >= 4), len(c.pose)
    finally:
        p.terminate()
        finish(p, 10)
    try:
        # play is stopped: until the node's count and the poses received have stopped changing
        last = {}

        def settled():
            now = (c.values().get('count_accepted'), len(c.pose))
            if last.get('v') != now:
                last.update(v=now, k=len(c.diag))
                return False
            return len(c.diag) >= last['k'] + 3           # unchanged over three diagnostics messages
        assert c.spin(20.0, settled), last
        got = [(stamp_ns(m.header), m.pose.orientation) for m in c.pose]
        passes, cur = [], []
        for s, o in got:
            if cur and s < cur[-1][0]:
                passes.append(cur)
                cur = []
            cur.append((s, Rotation.from_quat([o.x, o.y, o.z, o.w])))
        passes.append(cur)
        full = [ps for ps in passes[1:] if [s for s, _ in ps] == stamps]     # the first may be joined late
        assert len(full) >= 2, [len(ps) for ps in passes]
        ref = dict(full[0])
        for ps in passes[1:]:
            for s, r in ps:
                assert (r.inv() * ref[s]).magnitude() < 1e-9, s
            if [s for s, _ in ps[-2:]] != stamps[-2:]:
                continue                                         # the pass play was stopped in
            (s_prev, a), (s_last, b) = ps[-2], ps[-1]
            step = np.linalg.norm(rates[s_last]) * (s_last - s_prev) * 1e-9
            assert (a.inv() * b).magnitude() < 2 * step + 1e-9, (math.degrees((a.inv() * b).magnitude()), step)
        loops = len(passes) - 1
        v = c.values()
        assert int(v['count_time_jump_reset']) == loops, (v['count_time_jump_reset'], [len(ps) for ps in passes])
        err, closed = n.close(), True
        assert 'clock jumped back' not in err, err[-3000:]
    finally:
        if not closed:
            n.close(check=False)


def _imu_rates(reader):
    from frames_kin.tools import bagio
    cons = [con for con in reader.connections if con.topic == '/imu/data_raw']
    out_s, out_w = [], []
    for con, _, raw in bagio.iter_messages(reader, cons, '/imu/data_raw'):
        m = reader.deserialize(raw, con.msgtype)
        out_s.append(m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec)
        out_w.append(np.array([m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]))
    return out_s, out_w
