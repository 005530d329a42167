# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""One code path: a bag played into attitude_node over real DDS (frames-kin-play, use_sim_time)
gives what frames-kin-replay writes for it, on every output topic: the same stamps, frame ids
and values (1e-9), and the same counts in the node's diagnostics as in the replay's summary.

The bag is a slice of a real recording (broad_02: the end of the rest period and the first
motion) with faults mixed in: NaN, saturated and invalid rates, duplicate and backwards
stamps, a gap over max_dt, a jump back in the stamps (a bag loop), NaN, zero and missing
magnetometer fields. A few parameter sets run in the default suite; the whole matrix is
marked ``soak`` (scripts/test.sh -m soak).
"""
import re
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from frames_kin import cdr
from frames_kin.tools import bagio
from support.env import REPO, require_data
from support.rosproc import NodeProcess

RATE = 285.714285714
START_S, LENGTH_S = 36.0, 9.0
#: magnetometer messages are recorded this many IMU periods (175 ms) before their stamp, so
#: that each reaches the node before the IMU sample it belongs to: two DDS topics are not
#: ordered, and on a busy machine one lagged the other by more than 5 periods (17 ms). A field
#: that comes after a later IMU sample is applied at the next one (issue 32, item 1).
MAG_AHEAD = 50
#: (topic, message type, doubles after the header) of the fixed-layout outputs
STAMPED = (('/attitude/pose', 'geometry_msgs/msg/PoseStamped', 7),
           ('/attitude/euler', 'geometry_msgs/msg/Vector3Stamped', 3),
           ('/attitude/twist', 'geometry_msgs/msg/TwistStamped', 6),
           ('/imu/data', 'sensor_msgs/msg/Imu', 37),
           ('/attitude/pose_enu', 'geometry_msgs/msg/PoseStamped', 7))

CI_SETS = {
    'defaults_tf_ned_base_link': {'publish_tf': True, 'tf_parent_frame': 'ned', 'tf_child_frame': 'base_link',
                                  'publish_tf_static': True},
    'gravity_mag_decimated': {'correction': 'gravity_mag', 'output_decimation': 3, 'publish_tf': True},
    'gravity_rest_bias_offset': {'correction': 'gravity', 'bias_estimation_duration': 2.0,
                                 'gyro_time_offset': -0.002, 'imu_data_world_frame': 'ned',
                                 'publish_enu': False},
    'imu_frame_override_average': {'imu_frame': 'imu_frd', 'rate_model': 'average', 'integrator': 'magnus4',
                                   'publish_tf_static': True},
}
MORE_SETS = {
    'none_exp_rest_bias': {'integrator': 'exp', 'bias_estimation_duration': 1.5},
    'gravity_mag_rest_bias_tf': {'correction': 'gravity_mag', 'bias_estimation_duration': 2.0, 'publish_tf': True,
                                 'tf_child_frame': 'base_link', 'publish_tf_static': True},
    'gravity_instantaneous': {'correction': 'gravity', 'rate_model': 'instantaneous', 'output_decimation': 7},
    'rk4_offset': {'integrator': 'rk4', 'gyro_time_offset': 0.003},
    'magnus6_average_enu_world': {'rate_model': 'average', 'imu_data_world_frame': 'ned', 'publish_tf': True,
                                  'tf_parent_frame': 'enu', 'tf_child_frame': 'frd'},
    'gravity_mag_declination': {'correction': 'gravity_mag', 'magnetic_declination_deg': 12.5,
                                'imu_data_world_frame': 'enu'},
    'dcm_max_rate': {'integrator': 'dcm', 'max_rate': 20.0, 'max_dt': 0.2},
    'euler_angles_level': {'integrator': 'euler_angles', 'initial_attitude_source': 'accelerometer',
                           'bias_estimation_duration': 1.0},
}


def _faults(stamps, doubles):
    """The IMU faults, at fixed places of the slice (``doubles``: the 37 per message)."""
    st, d = stamps.copy(), doubles.copy()
    d[300, 13] = np.nan                             # NaN rate
    d[420, 13:16] = (0.0, 40.0, 0.0)                # saturated (max_rate 35 rad/s)
    d[440, 16] = -1.0                               # angular_velocity_covariance[0] = -1: no rates
    st[500] = st[499]                               # duplicate stamp
    st[600] = st[599] - 1_000_000                   # backwards by 1 ms
    st[1200:] += 800_000_000                        # a gap of 0.8 s (> max_dt 0.5 s)
    st[1900:] -= 4_000_000_000                      # a jump back of 4 s (a bag loop)
    return st, d


def _mag_faults(stamps, doubles):
    d = doubles.copy()
    d[350, 0] = np.nan
    d[360, 0:3] = 0.0
    keep = np.ones(len(stamps), dtype=bool)
    keep[700:760] = False                           # missing fields
    return stamps[keep], d[keep]


@pytest.fixture(scope='module')
def faulted_bag(tmp_path_factory):
    from rosbags.rosbag2 import StoragePlugin, Writer
    src = require_data() / 'broad_02_undisturbed_slow_rotation_B'
    with bagio.open_reader(src) as r:
        raw = bagio.read_raw(r, {'/imu/data_raw': (bagio.IMU,), '/imu/mag': (bagio.MAG,)})
        imu = bagio.read_imu(r, '/imu/data_raw', raws=raw['/imu/data_raw'][1])
        mag_raws = raw['/imu/mag'][1]
    k0 = int(round(START_S * RATE))
    k1 = k0 + int(round(LENGTH_S * RATE))
    mfix = bagio._fixed_layout(mag_raws, 12)
    assert mfix is not None and np.array_equal(mfix[0][k0:k1], imu.stamps[k0:k1])
    rec = imu.stamps[k0:k1].copy()                   # record times: the stamps without the faults
    rec[1200:] += 800_000_000
    st, d = _faults(imu.stamps[k0:k1], imu.raw_doubles[k0:k1])
    ms, md = _mag_faults(mfix[0][k0:k1], mfix[1][k0:k1])
    mrec = ms - int(MAG_AHEAD * 1e9 / RATE)
    mrec[ms >= imu.stamps[k0 + 1200]] += 800_000_000
    ms = ms.copy()
    ms[ms >= imu.stamps[k0 + 1200]] += 800_000_000
    ms[ms >= imu.stamps[k0 + 1900] + 800_000_000] -= 4_000_000_000
    bag = tmp_path_factory.mktemp('faulted') / 'broad_02_slice'
    ts = bagio.typestore()
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        ci = w.add_connection('/imu/data_raw', bagio.IMU, typestore=ts)
        cm = w.add_connection('/imu/mag', bagio.MAG, typestore=ts)
        msgs = [(t, ci, m) for t, m in zip(rec.tolist(), bagio.encode_stamped(st, 'imu_link', d))]
        msgs += [(t, cm, m) for t, m in zip(mrec.tolist(), bagio.encode_stamped(ms, 'imu_link', md))]
        for t, c, m in sorted(msgs, key=lambda x: x[0]):
            w.write(c, t, m)
    return bag


def _params_file(path, values):
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': dict(values)}}))
    return path


def _replay(bag, params, out):
    r = subprocess.run([sys.executable, '-m', 'frames_kin.tools.replay', str(bag), '--params', str(params),
                        '-o', str(out), '--quiet'], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    counts = {k: int(v) for k, v in re.findall(r'(\w+) (\d+)', r.stdout.split('counts: ', 1)[1])}
    return _read_bag(out), counts


def _read_bag(path):
    topics = {t for t, _, _ in STAMPED} | {'/tf', '/tf_static'}
    out = {t: [] for t in topics}
    with bagio.open_reader(path) as r:
        for con, _, raw in r.messages(connections=[c for c in r.connections if c.topic in topics]):
            out[con.topic].append(bytes(raw))
    return out


def _decode(topic, raw):
    """(stamp ns, frame id(s), values) of one message, the same decoder for both sides."""
    for t, _, n in STAMPED:
        if t == topic:
            return cdr.decode_stamped(raw, n)
    msg = bagio.typestore().deserialize_cdr(raw, bagio.TF)
    return [(x.header.stamp.sec * 10 ** 9 + x.header.stamp.nanosec, x.header.frame_id, x.child_frame_id,
             (x.transform.translation.x, x.transform.translation.y, x.transform.translation.z,
              x.transform.rotation.x, x.transform.rotation.y, x.transform.rotation.z, x.transform.rotation.w))
            for x in msg.transforms]


class Recorder:
    """Raw subscriptions on every output topic of the node, and its last diagnostics values."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu
        from tf2_msgs.msg import TFMessage
        types = {'geometry_msgs/msg/PoseStamped': PoseStamped, 'geometry_msgs/msg/Vector3Stamped': Vector3Stamped,
                 'geometry_msgs/msg/TwistStamped': TwistStamped, 'sensor_msgs/msg/Imu': Imu}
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


def _through_node(ros, bag, params):
    rec = Recorder(ros)
    proc = NodeProcess('--params-file', str(params), '-p', 'use_sim_time:=true', '-p', 'diagnostics_period:=0.2')
    try:
        assert proc.wait_up(), proc.err
        pose_sub = next(s for s in rec.subs if s.topic_name == '/attitude/pose')
        assert rec.spin(20.0, lambda: pose_sub.get_publisher_count() > 0)
        play = subprocess.Popen([sys.executable, '-m', 'frames_kin.tools.play', str(bag), '--wait-subscribers', '1',
                                 '--wait-for', '/imu/data_raw', '--settle', '3'], cwd=REPO,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            rec.spin(120.0, lambda: play.poll() is not None)
        finally:
            if play.poll() is None:
                play.kill()
            _, perr = play.communicate(timeout=10)
        assert play.returncode == 0, perr
        received = int(LENGTH_S * RATE)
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
    return rec.got, rec.diag


def _first_stamp(decoded):
    return decoded[0][0] if isinstance(decoded, list) else decoded[0]


def _same(node_out, replay_out, node_counts, replay_counts):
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


def _check(ros, faulted_bag, tmp_path, values):
    params = _params_file(tmp_path / 'params.yaml', values)
    replay_out, replay_counts = _replay(faulted_bag, params, tmp_path / 'replayed')
    assert len(replay_out['/attitude/pose']) > 100
    node_out, diag = _through_node(ros, faulted_bag, params)
    _same(node_out, replay_out, diag, replay_counts)
    return replay_counts


@pytest.mark.parametrize('name', sorted(CI_SETS))
def test_node_equals_replay(ros_node, faulted_bag, tmp_path, name):
    counts = _check(ros_node, faulted_bag, tmp_path, CI_SETS[name])
    # the faults were met, not skipped: each rule rejected its sample
    for k in ('non_finite', 'saturated', 'no_rates', 'duplicate_stamp', 'backwards_stamp', 'gap_restart',
              'time_jump_reset'):
        assert counts[k] >= 1, (k, counts)
    if CI_SETS[name].get('correction') == 'gravity_mag':
        assert counts['mag_invalid'] == 2 and counts.get('mag_out_of_order', 0) == 0


@pytest.mark.soak
@pytest.mark.parametrize('name', sorted(MORE_SETS))
def test_node_equals_replay_full_matrix(ros_node, faulted_bag, tmp_path, name):
    _check(ros_node, faulted_bag, tmp_path, MORE_SETS[name])


def _stream(values, bag):
    """The node's single-sample form over the bag's messages in record order (as play sends
    them), with the node's own decoder: (stamps, q, w, imu q and covariance, enu q, tf, counts)."""
    from frames_kin.core.config import defaults
    from frames_kin.core.frames.frames_config import load_frames
    from frames_kin.core.processing import Processor
    from frames_kin.core.processing.imu_data import covariance
    from frames_kin.paths import share_file
    p = dict(defaults(), **values)
    proc = Processor(p, load_frames(share_file('config', 'frames.yaml'), history_s=p['history_s']))
    rows = []
    with bagio.open_reader(bag) as r:
        for con, _, raw in r.messages():
            if con.topic == '/imu/mag':
                st, frame, d = cdr.decode_stamped(bytes(raw), 12)
                proc.mag(st, frame, d[:3])
                continue
            view, w, cov0, a = cdr.decode_imu(bytes(raw))
            s = proc.imu(view.stamp_ns, view.frame_id, w, a, cov0 != -1.0)
            if s is not None:
                rows.append((s.stamp, s.q, s.w, proc.imu_data.q(s.q, s.q_mount, s.static, s.frame, s.stamp),
                             covariance(proc.stddev(), p['orientation_stddev']),
                             proc.enu.q(s.q, s.stamp) if proc.enu.on else None, proc.tf.edge(s.q, s.stamp)))
    return rows, proc.counts()


@pytest.mark.parametrize('name', sorted(CI_SETS) + sorted(MORE_SETS))
def test_single_sample_form_equals_array_form(faulted_bag, name):
    # every parameter set, no DDS: core.processing's two forms on the same bag, bit for bit
    # but for numpy's own Euler and imu/data products (1e-12)
    from frames_kin.core.processing import run
    from frames_kin.paths import share_file
    values = {**CI_SETS, **MORE_SETS}[name]
    rows, counts = _stream(values, faulted_bag)
    with bagio.open_reader(faulted_bag) as r:
        raw = bagio.read_raw(r, {'/imu/data_raw': (bagio.IMU,), '/imu/mag': (bagio.MAG,)})
        imu = bagio.read_imu(r, '/imu/data_raw', raws=raw['/imu/data_raw'][1], record_ns=raw.record_ns['/imu/data_raw'])
        mag = bagio.read_mag(r, '/imu/mag', raw['/imu/mag'][1], raw.record_ns['/imu/mag'])
    res = run(imu, values, share_file('config', 'frames.yaml'), mag=mag)
    out = res.outputs()
    assert res.counts == counts
    assert [x[0] for x in rows] == out.stamps.tolist() and len(rows) > 100
    np.testing.assert_array_equal(np.array([x[1] for x in rows]), out.q)
    np.testing.assert_array_equal(np.array([x[2] for x in rows]), out.w)
    assert np.abs(np.array([x[3] for x in rows]) - out.imu_q).max() < 1e-12
    assert np.abs(np.array([x[4] for x in rows]) - out.imu_cov).max() < 1e-15
    if out.enu_q is None:
        assert rows[0][5] is None
    else:
        assert np.abs(np.array([x[5] for x in rows]) - out.enu_q).max() < 1e-12
    if out.tf is not None:
        assert np.abs(np.array([x[6][0] for x in rows]) - out.tf[0]).max() < 1e-12
        assert np.abs(np.array([x[6][1] for x in rows]) - out.tf[1]).max() < 1e-12
