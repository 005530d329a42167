# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The real-IMU recordings of ../shared/data/real, read and scored the way the data README
scores its "figures to beat": gyro only, bias = the rest-period mean of truth_meta.yaml,
started from the first ground-truth orientation, the error at motion start + T taken at the
ground-truth sample nearest to that time. Shared by the tests and the benchmarks."""
import functools
import math

import numpy as np
import yaml

from frames_kin.core.attitude.batch import propagate
from frames_kin.core.attitude.integrator import IntegratorConfig
from frames_kin.core.attitude.timing import estimate_time_offset
from frames_kin.core.geometry import quaternion as Q
from support.env import DATA

#: The data README's table: exp, degrees at 10/30/60/120 s after motion start.
README_FIGURES = {
    'broad_02_undisturbed_slow_rotation_B': (1.21, 1.36, 3.86, 6.32),
    'broad_11_undisturbed_slow_translation_B': (1.00, 2.50, 3.90, 7.37),
    'repoimu_tstick': (1.23, 1.20, 1.02),
}
TIMES = (10, 30, 60, 120)


class Recording:
    """One bag's arrays and its metadata."""

    def __init__(self, name):
        from rosbags.highlevel import AnyReader
        self.name = name
        self.meta = yaml.safe_load((DATA / name / 'truth_meta.yaml').read_text())
        imu_t, imu_w, gt_t, gt_q = [], [], [], []
        with AnyReader([DATA / name]) as r:
            cons = [c for c in r.connections if c.topic in ('/imu/data_raw', '/ground_truth/pose')]
            for con, _, raw in r.messages(connections=cons):
                m = r.deserialize(raw, con.msgtype)
                st = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                if con.topic == '/imu/data_raw':
                    imu_t.append(st)
                    imu_w.append((m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z))
                else:
                    o = m.pose.orientation
                    gt_t.append(st)
                    gt_q.append((o.w, o.x, o.y, o.z))
        self.imu_t, self.imu_w = np.array(imu_t, dtype=np.int64), np.array(imu_w)
        self.gt_t, self.gt_q = np.array(gt_t, dtype=np.int64), np.array(gt_q)
        self.bias = tuple(self.meta['rest_period']['gyro_bias_rad_s'])
        self.start = int(np.searchsorted(self.imu_t, self.gt_t[0]))       # the first truth sample
        _, self.ia, self.ib = np.intersect1d(self.imu_t[self.start:], self.gt_t, return_indices=True)
        self.motion_t = int(self.imu_t[self.meta['motion_start']['index']])

    def run(self, method='exp', rate_model='instantaneous', offset=0.0, bias=None):
        """``q`` at the IMU stamps from the first truth sample on (the README's start)."""
        cfg = IntegratorConfig(integrator=method, rate_model=rate_model, gyro_time_offset=offset,
                               initial_quaternion=tuple(self.gt_q[0]),
                               gyro_bias=self.bias if bias is None else tuple(bias))
        q, status = propagate(self.imu_t[self.start:], self.imu_w[self.start:], cfg)
        assert set(status) == {'accepted'}, set(status)
        return q

    def errors_at(self, q, times=TIMES):
        """Error (deg) at motion start + T, at the truth sample nearest to that time."""
        out = []
        for sec in times:
            want = self.motion_t + sec * 1_000_000_000
            if want > self.gt_t[-1]:
                break
            j = int(np.argmin(np.abs(self.gt_t - want)))
            k = int(np.searchsorted(self.imu_t, self.gt_t[j])) - self.start
            out.append(math.degrees(Q.angle_between(tuple(q[k]), tuple(self.gt_q[j]))))
        return out

    def rms(self, q):
        """RMS error (deg) over every ground-truth sample."""
        return math.degrees(math.sqrt(np.mean(Q.angle_between(q[self.ia], self.gt_q[self.ib]) ** 2)))

    def error_vectors(self, q):
        """Small-angle error rotation vectors (rad) of ``q`` against the truth, at every truth
        sample: the vector part of conj(q_truth) q, doubled."""
        e = Q.multiply_arrays(Q.conjugate(self.gt_q[self.ib]), q[self.ia])
        e[e[:, 0] < 0] *= -1.0
        return 2.0 * e[:, 1:]

    def time_offset(self, rate_model):
        """The estimated gyro_time_offset (s) for a rate model."""
        return estimate_time_offset(self.imu_t, self.imu_w, self.gt_t, self.gt_q, rate_model=rate_model)[0]

    def rms_fitted_bias(self, method, rate_model='instantaneous', offset=0.0, iterations=3):
        """RMS (deg) with the constant bias that fits the truth best (Gauss-Newton on the error
        rotation vectors, finite-difference Jacobian): the integration error with the one
        unknown that no method controls taken out. Returns (rms, bias)."""
        b = np.array(self.bias)
        h = 2e-5

        def resid(bb):
            return self.error_vectors(self.run(method, rate_model, offset, bb))
        for _ in range(iterations):
            r0 = resid(b).ravel()
            J = np.stack([(resid(b + h * np.eye(3)[i]).ravel() - r0) / h for i in range(3)], 1)
            b = b - np.linalg.lstsq(J, r0, rcond=None)[0]
        return self.rms(self.run(method, rate_model, offset, b)), b


@functools.lru_cache(maxsize=None)
def recording(name):
    """A cached Recording."""
    return Recording(name)
