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
import numpy as np
import pytest

from frames_kin import cdr
from frames_kin.tools import bagio
from support.env import require_data
from support.node_replay import params_file, replay, same, through_node

RATE = 285.714285714
START_S, LENGTH_S = 36.0, 9.0
#: magnetometer messages are recorded this many IMU periods (175 ms) before their stamp. The
#: node hands what it has taken over in publication order, as the replay takes record order,
#: and a late field corrects the heading as on time; but the output a field first shows in
#: depends on whether it had reached the node's reader when its IMU sample was taken, which a
#: busy machine delays by milliseconds: the lead keeps that out of the comparison.
#: (test_mag_streams plays late fields.)
MAG_AHEAD = 50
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
    # a magnetometer calibration (a zero field among the faults stays invalid in both forms)
    'gravity_mag_iron': {'correction': 'gravity_mag', 'mag_hard_iron': [1e-6, -2e-6, 5e-7],
                         'mag_soft_iron': [1.02, 0.01, 0.0, 0.01, 0.98, 0.005, 0.0, 0.005, 1.01]},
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


def _check(ros, faulted_bag, tmp_path, values):
    params = params_file(tmp_path / 'params.yaml', values)
    replay_out, replay_counts = replay(faulted_bag, params, tmp_path / 'replayed')
    assert len(replay_out['/attitude/pose']) > 100
    node_out, diag, _ = through_node(ros, faulted_bag, params, int(LENGTH_S * RATE))
    same(node_out, replay_out, diag, replay_counts)
    return replay_counts


@pytest.mark.parametrize('name', sorted(CI_SETS))
def test_node_equalsreplay(ros_node, faulted_bag, tmp_path, name):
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
    them), with the node's own decoder: (stamps, q, w, imu q and covariance, enu q, tf, linear
    accelerations in the sensor's frame and the world, counts)."""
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
                qi = proc.imu_data.q(s.q, s.q_mount, s.static, s.frame, s.stamp)
                la = proc.lin_acc.sensor(s.q, s.q_mount, s.f) if proc.lin_acc.on else None
                rows.append((s.stamp, s.q, s.w, qi, covariance(proc.stddev(), p['orientation_stddev']),
                             proc.enu.q(s.q, s.stamp) if proc.enu.on else None, proc.tf.edge(s.q, s.stamp),
                             la, None if la is None else proc.lin_acc.world(qi, la)))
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
    # the linear accelerations: bit for bit (the same operations in both forms)
    if out.lin_acc is None:
        assert values.get('correction', 'none') == 'none' and all(x[7] is None for x in rows)
    else:
        assert [x[7] is not None for x in rows] == out.lin_ok.tolist() and out.lin_ok.all()
        np.testing.assert_array_equal(np.array([x[7] for x in rows]), out.lin_acc)
        np.testing.assert_array_equal(np.array([x[8] for x in rows]), out.lin_acc_world)
