# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A bag through attitude_node over real DDS (frames-kin-play, use_sim_time) and through
frames-kin-replay, and the two compared on every output topic (stamps, frame ids, values to
1e-9, the diagnostics' counts against the replay's): test_node_equals_replay and
test_mag_streams."""
import functools
import re
import subprocess
import sys
import time

import numpy as np
import yaml

from frames_kin import cdr
from frames_kin.tools import bagio
from support.env import REPO
from support.rosproc import NodeProcess

__all__ = ['params_file', 'read_bag', 'replay', 'same', 'STAMPED', 'through_node']

#: (topic, message type, doubles after the header) of the fixed-layout outputs
STAMPED = (('/attitude/pose', 'geometry_msgs/msg/PoseStamped', 7),
           ('/attitude/euler', 'geometry_msgs/msg/Vector3Stamped', 3),
           ('/attitude/twist', 'geometry_msgs/msg/TwistStamped', 6),
           ('/imu/data', 'sensor_msgs/msg/Imu', 37),
           ('/attitude/pose_enu', 'geometry_msgs/msg/PoseStamped', 7),
           ('/imu/linear_acceleration', 'geometry_msgs/msg/AccelStamped', 6),
           ('/imu/linear_acceleration_world', 'geometry_msgs/msg/AccelStamped', 6))


def params_file(path, values):
    """A params file setting ``values`` for every node."""
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': dict(values)}}))
    return path


def replay(bag, params, out):
    """frames-kin-replay of ``bag`` into ``out``: (its outputs by topic, its counts)."""
    r = subprocess.run([sys.executable, '-m', 'frames_kin.tools.replay', str(bag), '--params', str(params),
                        '-o', str(out), '--quiet'], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    counts = {k: int(v) for k, v in re.findall(r'(\w+) (\d+)', r.stdout.split('counts: ', 1)[1])}
    return read_bag(out), counts


def read_bag(path):
    topics = {t for t, _, _ in STAMPED} | {'/tf', '/tf_static'}
    out = {t: [] for t in topics}
    with bagio.open_reader(path) as r:
        for con, _, raw in r.messages(connections=[c for c in r.connections if c.topic in topics]):
            out[con.topic].append(bytes(raw))
    return out


@functools.lru_cache(maxsize=1)
def _typestore():
    # one store: bagio.typestore() builds a new one, whose first TF decode compiles (0.1 s a message)
    return bagio.typestore()


def _decode(topic, raw):
    """(stamp ns, frame id(s), values) of one message, the same decoder for both sides."""
    for t, _, n in STAMPED:
        if t == topic:
            return cdr.decode_stamped(raw, n)
    msg = _typestore().deserialize_cdr(raw, bagio.TF)
    return [(x.header.stamp.sec * 10 ** 9 + x.header.stamp.nanosec, x.header.frame_id, x.child_frame_id,
             (x.transform.translation.x, x.transform.translation.y, x.transform.translation.z,
              x.transform.rotation.x, x.transform.rotation.y, x.transform.rotation.z, x.transform.rotation.w))
            for x in msg.transforms]


class Recorder:
    """Raw subscriptions on every output topic of the node, and its last diagnostics values."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped, Vector3Stamped
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu
        from tf2_msgs.msg import TFMessage
        types = {'geometry_msgs/msg/PoseStamped': PoseStamped, 'geometry_msgs/msg/Vector3Stamped': Vector3Stamped,
                 'geometry_msgs/msg/TwistStamped': TwistStamped, 'sensor_msgs/msg/Imu': Imu,
                 'geometry_msgs/msg/AccelStamped': AccelStamped}
        self.node, self.got, self.diag = node, {}, {}
        qos = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.subs = []
        for topic, typ, _ in STAMPED:
            self._raw(types[typ], topic, qos)
        self._raw(TFMessage, '/tf', qos)
        self._raw(TFMessage, '/tf_static', latched)
        self.subs.append(node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10))

    def _raw(self, typ, topic, qos):
        buf = self.got.setdefault(topic, [])
        self.subs.append(self.node.create_subscription(typ, topic, lambda m: buf.append(bytes(m)), qos, raw=True))

    def _on_diag(self, arr):
        for st in arr.status:
            if 'attitude integrator' in st.name:
                self.diag = {kv.key: kv.value for kv in st.values}

    def spin(self, seconds, until=lambda: False):
        import rclpy
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end and not until():
            rclpy.spin_once(self.node, timeout_sec=0.02)
        return until()

    def close(self):
        for s in self.subs:
            self.node.destroy_subscription(s)


def through_node(ros, bag, params, received, play_args=(), env=None):
    """The node's outputs (raw, by topic), last diagnostics values and log for ``bag`` played
    into it (``play_args`` to frames-kin-play; ``env``: the node's extra environment), once it
    has received ``received`` IMU messages."""
    rec = Recorder(ros)
    proc = NodeProcess('--params-file', str(params), '-p', 'use_sim_time:=true', '-p', 'diagnostics_period:=0.2',
                       env=env)
    try:
        assert proc.wait_up(), proc.err
        pose_sub = next(s for s in rec.subs if s.topic_name == '/attitude/pose')
        assert rec.spin(20.0, lambda: pose_sub.get_publisher_count() > 0)
        play = subprocess.Popen([sys.executable, '-m', 'frames_kin.tools.play', str(bag), '--wait-subscribers', '1',
                                 '--wait-for', '/imu/data_raw', '--settle', '3', *play_args], cwd=REPO,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            rec.spin(120.0, lambda: play.poll() is not None)
        finally:
            if play.poll() is None:
                play.kill()
            _, perr = play.communicate(timeout=10)
        assert play.returncode == 0, perr
        # the last outputs, then diagnostics that have seen every sample
        rec.spin(10.0, lambda: rec.diag.get('received') == str(received))
        n0 = rec.diag.get('received')
        rec.diag = {}
        rec.spin(5.0, lambda: bool(rec.diag))
        assert n0 == str(received), (n0, received, proc.err[-2000:])
    finally:
        _, rc, _, err = proc.stop()
        rec.close()
    assert 'Traceback' not in err, err
    return rec.got, rec.diag, err


def _first_stamp(decoded):
    return decoded[0][0] if isinstance(decoded, list) else decoded[0]


def same(node_out, replay_out, node_counts, replay_counts):
    # the counts first: where they differ, they say why the values do
    diff = {k: (v, node_counts.get(f'count_{k}')) for k, v in replay_counts.items()
            if int(node_counts.get(f'count_{k}', -1)) != v}
    diff.update({k[6:]: (replay_counts.get(k[6:], 0), v) for k, v in node_counts.items()
                 if k.startswith('count_') and not k.startswith('count_tf_')
                 and k[6:] not in ('malformed', 'mag_malformed') and replay_counts.get(k[6:], 0) != int(v)})
    assert not diff, f'counts (replay, node): {diff}'
    for topic in sorted(replay_out.keys() | node_out.keys()):
        # by stamp: after a jump back a bag reader orders by record time, the node by arrival
        a = sorted((_decode(topic, m) for m in node_out.get(topic, [])), key=_first_stamp)
        b = sorted((_decode(topic, m) for m in replay_out.get(topic, [])), key=_first_stamp)
        if topic == '/tf_static':
            # one message of static edges; its stamp is the node's clock at start, the replay's first sample
            ea = {(p, c): v for msg in a for _, p, c, v in msg}
            eb = {(p, c): v for msg in b for _, p, c, v in msg}
            assert ea.keys() == eb.keys(), (ea.keys(), eb.keys())
            for k in ea:
                assert np.abs(np.subtract(ea[k], eb[k])).max() < 1e-9, k
            continue
        assert len(a) == len(b), f'{topic}: node {len(a)} messages, replay {len(b)}'
        if topic == '/tf':
            a = [x for msg in a for x in msg]
            b = [x for msg in b for x in msg]
            assert [x[:3] for x in a] == [x[:3] for x in b], topic
            d = np.abs(np.array([x[3] for x in a]) - np.array([x[3] for x in b]))
        else:
            assert [x[:2] for x in a] == [x[:2] for x in b], f'{topic}: stamps or frame ids differ'
            d = np.abs(np.array([x[2] for x in a]) - np.array([x[2] for x in b]))
        if d.size:
            assert np.nanmax(d) < 1e-9, f'{topic}: max difference {np.nanmax(d):.3g}'
