# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Aiding's test material, shared by test_aiding, test_filter_kernel, test_node_aiding and the
aiding benchmarks: simulated motions with exact truth, the BROAD trials with BROAD's own
metrics (written here with scipy), and the filter's paths the behaviour tests run on."""
import math

import numpy as np
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude import aiding, batch
from support.env import DATA, require_data

G = 9.81
D2R = math.pi / 180.0
M_NED = 50e-6 * np.array([math.cos(60 * D2R), 0.0, math.sin(60 * D2R)])    # north, dip 60 deg down
BROAD = ('broad_02_undisturbed_slow_rotation_B', 'broad_11_undisturbed_slow_translation_B')


#: The aided filter's paths: the compiled batch loop (the replay's), the compiled per-sample step
#: (the node's) and the Python step (the fallback, and the twin of both). conftest's
#: ``filter_path`` runs a test on each; ``filter_run`` and ``AttitudeFilter`` below take its path.
FILTER_PATHS = ('batch', 'step', 'python')
_PATH = ['batch']


def set_filter_path(path):
    """The path ``filter_run`` and ``AttitudeFilter`` take from now on (one of FILTER_PATHS)."""
    assert path in FILTER_PATHS, path
    _PATH[0] = path


def filter_run(*args, **kw):
    """``batch.filter_run`` on the current path: the compiled loop, the Python loop over the
    compiled step, or over the Python step."""
    kw.setdefault('pure_python', _PATH[0] == 'python')
    kw.setdefault('per_sample', _PATH[0] == 'step')
    return batch.filter_run(*args, **kw)


def AttitudeFilter(*args, **kw):
    """``aiding.AttitudeFilter`` with the Python step on the ``python`` path (else compiled where
    it can be), held to it."""
    kw.setdefault('pure_python', _PATH[0] == 'python')
    flt = aiding.AttitudeFilter(*args, **kw)
    assert flt.compiled_step == (flt.compiled_batch and not kw['pure_python'])
    return flt


def simulate(seconds, hz=200.0, omega=lambda t: (0.0, 0.0, 0.0), accel_ned=None, bias=(0.0, 0.0, 0.0),
             mag_ned=None, R0=None, g=G):
    """Stamps, gyro (+ bias), specific force (gravity ``g`` m/s^2) and field in frd, and the true
    R_frd_ned at each stamp. The rate omega(t) is held over each interval (sample k = the rate over the interval
    before it), so `average` propagation is exact and the truth is a product of exponentials."""
    n = int(seconds * hz)
    dt = 1.0 / hz
    t = np.arange(n) * dt
    R = R0 or Rotation.identity()
    Rs, gyro = [], []
    for k in range(n):
        w = np.array(omega(t[k]))
        if k:
            R = R * Rotation.from_rotvec(w * dt)
        Rs.append(R)
        gyro.append(w + bias)
    Rt = Rotation.concatenate(Rs)
    a = np.zeros((n, 3)) if accel_ned is None else np.array([accel_ned(x) for x in t])
    f = Rt.inv().apply(a - np.array([0.0, 0.0, g]))             # f = R^T (a - g), g down in NED
    m = Rt.inv().apply(np.array([mag_ned(x) if mag_ned else M_NED for x in t]))
    stamps = (1_000_000_000 + np.round(t * 1e9)).astype(np.int64)
    return stamps, np.array(gyro), f, m, Rt


def incl_head_deg(R_est, R_true):
    """BROAD's split of the error e = est * true^-1 (world z vertical)."""
    e = (R_est * R_true.inv()).as_quat()
    w, z = np.abs(e[:, 3]), e[:, 2]
    head = 2.0 * np.arctan2(np.abs(z), w)
    incl = 2.0 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0.0, 1.0))
    return np.degrees(incl), np.degrees(head)


def wobble(t):
    """A slow tumble (rad/s) that makes every bias axis observable through the inclination."""
    return (0.6 * math.sin(0.7 * t), 0.5 * math.cos(0.5 * t), 0.8 * math.sin(0.3 * t + 1.0))


def broad_trial(name):
    """A BROAD trial of the shared data: (imu, mag, truth, meta) as frames_kin.tools.bagio reads
    them, and truth_meta.yaml."""
    require_data()
    import yaml

    from frames_kin.tools import bagio
    with bagio.open_reader(DATA / name) as r:
        raw = bagio.read_raw(r, {'/imu/data_raw': (bagio.IMU,), '/imu/mag': (bagio.MAG,),
                                 '/ground_truth/pose': (bagio.POSE,)})
        imu = bagio.read_imu(r, '/imu/data_raw', raws=raw['/imu/data_raw'][1])
        mag = bagio.read_mag(r, '/imu/mag', raw['/imu/mag'][1])
        truth = bagio.read_orientations(r, '/ground_truth/pose', *raw['/ground_truth/pose'][::-1])
    meta = yaml.safe_load((DATA / name / 'truth_meta.yaml').read_text())
    return imu, mag, truth, meta


R_ENU_NED = Rotation.from_rotvec(math.pi * np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0))
R_FRD_IMU = Rotation.from_rotvec([math.pi, 0.0, 0.0])        # imu_link = flu axes on frd


def movement_rows(meta, index, n):
    """The rows of an estimate whose input sample (``index``, None: row k is sample k of ``n``)
    lies in BROAD's movement segments, and those samples' input indices."""
    idx = np.concatenate([np.arange(a, b) for a, b in meta['movement_segments_index']])
    if index is None:
        return idx, idx
    rows = np.nonzero(np.isin(index, idx))[0]
    return rows, np.asarray(index)[rows]


def broad_score(stamps, R_imu_enu, truth, meta, index=None):
    """BROAD's metrics over the movement samples that have truth: RMS total, heading,
    inclination (deg), and the error rotation vectors and sample indices. ``stamps``: the
    input's; ``index``: the input sample of each row of ``R_imu_enu`` (a replay's
    ``res.index``, where samples are held back), None for one row per sample."""
    rows, idx = movement_rows(meta, index, len(stamps))
    _, ia, ib = np.intersect1d(stamps[idx], truth[0], return_indices=True)
    e = R_imu_enu[rows[ia]] * Rotation.from_quat(truth[1][ib][:, [1, 2, 3, 0]]).inv()
    q = e.as_quat()
    w, z = np.abs(q[:, 3]), q[:, 2]
    tot = 2 * np.arccos(np.clip(w, 0, 1))
    head = 2 * np.arctan2(np.abs(z), w)
    inc = 2 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0, 1))

    def rms(x):
        return float(np.degrees(np.sqrt(np.mean(x ** 2))))
    return (rms(tot), rms(head), rms(inc)), e.as_rotvec(), idx[ia]
