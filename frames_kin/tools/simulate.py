# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-simulate: a motion with an exact attitude, written as a rosbag2 bag.

Topics: ``/imu/data_raw`` (sensor_msgs/Imu: body rates with optional noise, bias and
quantisation; specific force of gravity; covariances), ``/imu/mag`` (sensor_msgs/MagneticField:
the Earth's field, 50 uT dipping 60 deg towards magnetic north, tesla, in the IMU's axes) and
``/ground_truth/pose`` (geometry_msgs/PoseStamped: the exact orientation of the IMU frame in
``ned``).
``--rate-model average`` writes the mean rate over the interval up to each stamp (the integral
of the exact rate by 16-point Gauss-Legendre quadrature, divided by the interval), as
delta-angle IMUs deliver it; the default writes the exact rate at the stamp.
"""
import argparse
import math
import sys

import numpy as np

from . import bagio
from .errors import ToolError
from .. import __version__
from ..core.geometry.earth import STANDARD_GRAVITY
from ..core.geometry.quaternion import rotate_vector
from ..core.motions import SCENARIOS

G = STANDARD_GRAVITY
MAG_NED = 50e-6 * np.array([math.cos(math.radians(60.0)), 0.0, math.sin(math.radians(60.0))])


def parser():
    """The command line."""
    ap = argparse.ArgumentParser(prog='frames-kin-simulate', description=__doc__.split('\n\n')[0])
    ap.add_argument('scenario', choices=sorted(SCENARIOS), help='the motion')
    ap.add_argument('--output', '-o', required=True, help='output rosbag2 bag')
    ap.add_argument('--rate', type=float, default=100.0, help='IMU rate, Hz (default %(default)s)')
    ap.add_argument('--duration', type=float, default=10.0, help='seconds (default %(default)s)')
    ap.add_argument('--start', type=float, default=1_700_000_000.0,
                    help='first stamp, s since the epoch (default %(default)s)')
    ap.add_argument('--gyro-noise', type=float, default=0.0, help='white noise std per axis, rad/s')
    ap.add_argument('--gyro-bias', default='0,0,0', help='constant bias x,y,z rad/s (added to the rates)')
    ap.add_argument('--quantization', type=float, default=0.0, help='rate LSB, rad/s (0 = none)')
    ap.add_argument('--rest', type=float, default=0.0, help='seconds at rest before the motion starts')
    ap.add_argument('--rate-model', choices=('instantaneous', 'average'), default='instantaneous',
                    help='rate at the stamp, or mean over the interval before it (default %(default)s)')
    ap.add_argument('--seed', type=int, default=0, help='noise seed (default %(default)s)')
    ap.add_argument('--frame-id', default='imu_frd', help='header.frame_id of the IMU (FRD axes; default %(default)s)')
    ap.add_argument('--overwrite', action='store_true', help='replace an existing output')
    ap.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    ap.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    return ap


def motion(scenario, rest=0.0, spin_up=0.5):
    """``f(t) -> (q_frd_ned, w_frd)`` of the scenario for times t (s, array).

    With ``rest`` > 0 the body is still for ``rest`` s, then the motion starts through a time
    warp tau(s) = s - T (1 - exp(-s/T)) (s = t - rest, T = ``spin_up``): the rate rises
    smoothly from zero (w = tau' w_motion(tau)) and the attitude stays exact.
    """
    f = SCENARIOS[scenario]
    if rest <= 0.0:
        return f

    def warped(t):
        s = np.maximum(np.asarray(t, dtype=float) - rest, 0.0)
        tau = s - spin_up * (1.0 - np.exp(-s / spin_up))
        q, w = f(tau)
        return q, w * (1.0 - np.exp(-s / spin_up))[:, None]
    return warped


_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def interval_means(f, t, period):
    """Mean of the rate of ``f`` over (t_k - period, t_k] for each stamp t_k (s)."""
    t = np.asarray(t, dtype=float)
    nodes = (t[:, None] - 0.5 * period) + (0.5 * period) * _GL_X[None, :]
    _, w = f(nodes.ravel())
    return np.einsum('j,kjc->kc', _GL_W, w.reshape(len(t), len(_GL_X), 3)) * 0.5


def simulate(scenario, rate, duration, rest=0.0, spin_up=0.5, rate_model='instantaneous'):
    """(t_s, q_frd_ned, w_frd) sampled at ``rate`` Hz: the exact attitude at each stamp, and
    the exact rate there (``instantaneous``) or its mean over the interval before (``average``)."""
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    f = motion(scenario, rest, spin_up)
    q, w = f(t)
    if rate_model == 'average':
        w = interval_means(f, t, 1.0 / rate)
    return t, q, w


def main(argv=None):
    """Entry point; returns the exit code."""
    a = parser().parse_args(argv)
    try:
        nums = (a.rate, a.duration, a.gyro_noise, a.quantization, a.rest, a.start)
        if not all(math.isfinite(x) for x in nums):
            raise ToolError('--rate, --duration, --start, --rest, --gyro-noise and --quantization must be finite')
        if not (a.rate > 0 and a.duration > 0 and a.gyro_noise >= 0 and a.quantization >= 0 and a.rest >= 0):
            raise ToolError('rate and duration must be > 0; noise, quantization and rest >= 0')
        if (a.duration + a.rest) * a.rate > 5e7:
            raise ToolError(f'{(a.duration + a.rest) * a.rate:.3g} samples asked for: at most 5e7')
        try:
            bias = np.array([float(x) for x in a.gyro_bias.split(',')])
            assert bias.shape == (3,)
        except (ValueError, AssertionError):
            raise ToolError(f'--gyro-bias must be three numbers x,y,z, got {a.gyro_bias!r}') from None
        t, q, w = simulate(a.scenario, a.rate, a.duration + a.rest, a.rest, rate_model=a.rate_model)
        rng = np.random.default_rng(a.seed)
        meas = w + bias + a.gyro_noise * rng.normal(size=w.shape)
        if a.quantization > 0:
            meas = np.round(meas / a.quantization) * a.quantization
        f = rotate_vector(q * np.array([1, -1, -1, -1]), np.tile([0.0, 0.0, -G], (len(t), 1)))
        stamps = (int(round(a.start * 1e9)) + np.round(t * 1e9)).astype(np.int64)
        n = len(t)
        imu = np.zeros((n, 37))
        imu[:, 4] = -1.0                                   # no orientation in the input
        imu[:, 13:16] = meas
        imu[:, 16:25] = np.array([1, 0, 0, 0, 1, 0, 0, 0, 1]) * max(a.gyro_noise, 1e-6) ** 2
        imu[:, 25:28] = f
        imu[:, 28:37] = np.array([1, 0, 0, 0, 1, 0, 0, 0, 1]) * 1e-4
        # the Earth's field, 50 uT at 60 deg dip towards magnetic north, in the IMU's axes
        mag = np.zeros((n, 12))
        mag[:, 0:3] = rotate_vector(q * np.array([1, -1, -1, -1]), np.tile(MAG_NED, (n, 1)))
        mag[:, 3:12] = np.array([1, 0, 0, 0, 1, 0, 0, 0, 1]) * 1e-14
        pose = np.zeros((n, 7))
        pose[:, 3:] = q[:, [1, 2, 3, 0]]
        with bagio.AtomicBag(a.output, a.overwrite, a.storage) as bag:
            bag.add('/imu/data_raw', bagio.IMU)
            bag.add('/ground_truth/pose', bagio.POSE)
            bag.add('/imu/mag', bagio.MAG)
            m_imu = bagio.encode_stamped(stamps, a.frame_id, imu)
            m_mag = bagio.encode_stamped(stamps, a.frame_id, mag)
            m_pose = bagio.encode_stamped(stamps, 'ned', pose)
            for k, s in enumerate(stamps.tolist()):
                bag.write('/imu/data_raw', s, m_imu[k])
                bag.write('/imu/mag', s, m_mag[k])
                bag.write('/ground_truth/pose', s, m_pose[k])
    except ToolError as exc:
        print(f'frames-kin-simulate: error: {exc}', file=sys.stderr)
        return 2
    print(f'frames-kin-simulate: {a.scenario}, {n} samples at {a.rate:g} Hz ({a.rate_model} rates) -> {a.output}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
