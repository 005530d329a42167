# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The magnetometer on the streams robots give (issue 32, items 1-5), with exact truth: late
fields, a robot at rest, an early disturbance, a slow turn with a z bias. Each bag goes through
attitude_node over real DDS (frames-kin-play, use_sim_time) and through frames-kin-replay: the
two give the same outputs and counts, and the heading holds against the truth from the first
published output on."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin import cdr
from frames_kin.tools import bagio
from support.aiding import D2R, incl_head_deg, M_NED, simulate
from support.node_replay import params_file, replay, same, through_node

HZ = 200.0
FLIP = np.array([1.0, -1.0, -1.0])          # frd -> imu_link (flu): the frames file's mounting
EAST_30UT = np.array([0.0, 30e-6, 0.0])
Z_BIAS = 0.01                               # rad/s
MAG_TAU = 9.0                               # s, mag_time_constant's default
# The IMU samples are recorded half a period after their stamps (a driver's latency), the fields
# at whole periods (0, 5, 15, 200, 600 ms) after theirs: never two messages at one instant, whose
# order over DDS (two topics, two readers) a busy machine may swap, where the bag has one
IMU_LATE_NS = int(0.5e9 / 200.0)


def _write(path, stamps, gyro, f, m, late_ns):
    """A bag of Imu (every sample, recorded IMU_LATE_NS after its stamp) and MagneticField (every
    other one, recorded ``late_ns`` after its stamp), both stamped imu_link."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    n = len(stamps)
    d = np.zeros((n, 37))
    d[:, 4] = -1.0                                   # no orientation
    d[:, 13:16], d[:, 25:28] = gyro * FLIP, f * FLIP
    k = np.arange(0, n, 2)
    md = np.zeros((len(k), 12))
    md[:, :3] = m[k] * FLIP
    ts = bagio.typestore()
    msgs = []
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        ci = w.add_connection('/imu/data_raw', bagio.IMU, typestore=ts)
        cm = w.add_connection('/imu/mag', bagio.MAG, typestore=ts)
        msgs += [(t, 0, ci, x) for t, x in zip((stamps + IMU_LATE_NS).tolist(),
                                               bagio.encode_stamped(stamps, 'imu_link', d))]
        msgs += [(t, 1, cm, x) for t, x in zip((stamps[k] + late_ns[k]).tolist(),
                                               bagio.encode_stamped(stamps[k], 'imu_link', md))]
        for t, _, c, x in sorted(msgs, key=lambda r: r[:2]):
            w.write(c, t, x)
    return path


def _turn30(seconds):
    # a turn at 30 deg/s from the start; fields 200 ms late, then 5 ms, then 15 ms
    stamps, gyro, f, m, Rt = simulate(seconds, HZ, omega=lambda t: (0.0, 0.0, 30 * D2R),
                                      R0=Rotation.from_euler('ZYX', [70, 5, -3], degrees=True))
    t = (stamps - stamps[0]) * 1e-9
    late = np.where(t < seconds / 3, 200, np.where(t < 2 * seconds / 3, 5, 15)) * 1_000_000
    return stamps, gyro, f, m, Rt, late


def _rest_disturbed(seconds):
    # standing still; 6-9 s after the start a field of 30 uT east is added (iron nearby)
    def field(t):
        return M_NED + (EAST_30UT if 6.0 <= t < 9.0 else 0.0)
    stamps, gyro, f, m, Rt = simulate(seconds, HZ, mag_ned=field,
                                      R0=Rotation.from_euler('ZYX', [-120, 2, 4], degrees=True))
    return stamps, gyro, f, m, Rt, np.zeros(len(stamps), dtype=np.int64)


def _slow_turn(seconds):
    # a level turn at 10 deg/s about the vertical (below mag_new_min_rate, 20 deg/s) with a z
    # gyro bias of 0.01 rad/s (0.57 deg/s), which gravity cannot see
    n = int(seconds * HZ)
    stamps = (1_000_000_000 + np.round(np.arange(n) / HZ * 1e9)).astype(np.int64)
    up = np.array([0.0, 0.0, 10 * D2R])                     # the turn, in ned
    Rt = Rotation.from_rotvec(np.outer(np.arange(n) / HZ, up)) * Rotation.from_euler('ZYX', [40, 0, 0], degrees=True)
    gyro = Rt.inv().apply(up) + np.array([0.0, 0.0, Z_BIAS])  # held over each interval: exact for average
    f = Rt.inv().apply(np.array([0.0, 0.0, -9.81]))
    m = Rt.inv().apply(np.tile(M_NED, (n, 1)))
    return stamps, gyro, f, m, Rt, np.zeros(n, dtype=np.int64)


def _stale(seconds):
    # fields 0.6 s late, past mag_max_age (0.5 s): dropped, and said so
    stamps, gyro, f, m, Rt = simulate(seconds, HZ, omega=lambda t: (0.0, 0.0, 30 * D2R))
    return stamps, gyro, f, m, Rt, np.full(len(stamps), 600_000_000)


def _wrong_axes(seconds):
    # FRD field values stamped imu_link (item 7): read as flu, a half turn about x off
    stamps, gyro, f, m, Rt = simulate(seconds, HZ, omega=lambda t: (0.0, 0.0, 30 * D2R))
    return stamps, gyro, f, m * FLIP, Rt, np.zeros(len(stamps), dtype=np.int64)


CASES = {'wrong_axes': (_wrong_axes, 10.0, 1.0), 'stale_fields': (_stale, 4.0, 1.0),
         'late_fields': (_turn30, 12.0, 1.0),
         'rest_early_disturbance': (_rest_disturbed, 30.0, 1.0), 'slow_turn_z_bias': (_slow_turn, 40.0, 1.0)}


def _heading_errors(stamps, Rt, pose_raws):
    """(stamps, heading error deg) of the published poses against the truth."""
    rows = [cdr.decode_stamped(r, 7) for r in pose_raws]
    st = np.array([r[0] for r in rows])
    q = np.array([r[2][3:7] for r in rows])                    # x, y, z, w
    idx = np.searchsorted(stamps, st)
    assert np.array_equal(stamps[idx], st)
    return st, incl_head_deg(Rotation.from_quat(q), Rt[idx])[1]


@pytest.mark.parametrize('name', sorted(CASES))
def test_mag_stream_in_node_and_replay(ros_node, tmp_path, name, node_path):
    # node_path: the node on its compiled per-sample step and on the Python step; the replay's
    # compiled batch loop is the other side of both comparisons
    make, seconds, rate = CASES[name]
    stamps, gyro, f, m, Rt, late = make(seconds)
    bag = _write(tmp_path / name, stamps, gyro, f, m, late)
    params = params_file(tmp_path / 'params.yaml', {'correction': 'gravity_mag'})
    out, counts = replay(bag, params, tmp_path / 'replayed')
    counts = {k: counts.get(k, 0) for k in ('mag_applied', 'mag_rejected', 'mag_stale', 'awaiting_heading')} | counts
    node_out, diag, log = through_node(ros_node, bag, params, len(stamps), ('--rate', str(rate)), env=node_path)
    same(node_out, out, diag, counts)
    st, head = _heading_errors(stamps, Rt, out['/attitude/pose'])
    t = (st - stamps[0]) * 1e-9
    n_fields = len(range(0, len(stamps), 2))
    used = counts['mag_applied'] + counts['mag_rejected']
    if name == 'wrong_axes':
        # after the first quarter turn (3 s at 30 deg/s) the field is seen turning with the
        # body and refused, said in the log, and the heading is marked unknown
        assert counts['mag_wrong_axes'] >= n_fields - int(3.2 * HZ / 2), counts
        assert counts['mag_applied'] + counts['mag_rejected'] <= int(3.2 * HZ / 2), counts
        assert 'magnetometer mag_wrong_axes' in log
        sd_head = cdr.decode_stamped(out['/imu/data'][-1], 37)[2][12]     # orientation_covariance[8]
        assert math.degrees(math.sqrt(sd_head)) > 90.0
        return
    if name == 'stale_fields':
        # every field that came while IMU samples went on is dropped, counted and logged; the
        # output waited mag_max_age for one, then went on with gravity only
        assert counts['mag_applied'] == 0 and counts['mag_stale'] >= n_fields - 70, counts
        assert 'magnetometer mag_stale' in log and counts['awaiting_heading'] == int(0.5 * HZ) + 1, counts
        return
    assert counts['mag_stale'] == 0 and used >= n_fields - 40, counts     # the last are after the end
    if name == 'late_fields':
        # the first output waits for the first field (200 ms late), then has its heading; the
        # heading holds whatever the delay (item 1: 5.3 deg at 20 s with fields 0.2 s late)
        # (every IMU sample recorded before the first field)
        assert counts['awaiting_heading'] == np.count_nonzero(stamps + IMU_LATE_NS < stamps[0] + late[0]), counts
        assert head[0] < 1.0 and head.max() < 1.0, (head[0], head.max())
    elif name == 'rest_early_disturbance':
        # at rest every clean field is used (item 2), the disturbance is rejected (item 4): what
        # leaked in before it was detected (0.5 deg) fades with mag_time_constant (9 s)
        assert head[0] < 1.0 and head.max() < 1.0 and head[t > 27.0].max() < 0.1, (head[0], head.max())
        # the 300 fields of the disturbance, less the few before the low-passed norm is off,
        # and the 50 of min_undisturbed_time (0.5 s) after it
        assert 290 <= counts['mag_rejected'] <= 350, counts
        assert counts['mag_applied'] == used - counts['mag_rejected']
    else:
        # a slow turn is corrected (item 3): every field used, and the vertical bias gravity
        # cannot see is learned from the heading corrections (mag_bias_time_constant, the heading
        # loop's integral term): within 1 deg once it has settled (a loop of time constant 9 s,
        # damping 0.5, from the end of the fast start at about 9 s), where the correction alone
        # leaves a lasting lag of Z_BIAS * mag_time_constant (5.2 deg, measured below), and
        # gravity alone lets the bias turn the heading without bound
        assert counts['mag_rejected'] == 0 and head[0] < 1.0, (counts, head[0])
        lag = math.degrees(Z_BIAS * MAG_TAU)
        assert head[t > 32.0].max() < 1.0, (head[t > 32.0].max(), head[-1])
        p_params = {'correction': 'gravity_mag', 'mag_bias_time_constant': 0.0}
        p_out, _ = replay(bag, params_file(tmp_path / 'p.yaml', p_params), tmp_path / 'p')
        p_head = _heading_errors(stamps, Rt, p_out['/attitude/pose'])[1]
        assert 0.9 * lag < p_head[t > 30.0].min() and p_head.max() < 1.1 * lag, (p_head.max(), lag)
        # gravity alone: the heading drifts on (measured 14 deg at 45 s, under the bias's 26:
        # the online bias filter's weak vertical row takes a little of it), past twice the lag
        g_out, _ = replay(bag, params_file(tmp_path / 'gravity.yaml', {'correction': 'gravity'}), tmp_path / 'g')
        assert _heading_errors(stamps, Rt, g_out['/attitude/pose'])[1][-1] > 2 * lag
