# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The replay's output bag: the node's topics for the samples it publishes, encoded with the
node's codec, written atomically."""
import sys

import numpy as np

from .. import bagio
from ..errors import ToolError
from ...core.errors import FramesKinError

__all__ = ['Progress', 'write_outputs']


class Progress:
    """A one-line progress bar on a TTY; silent otherwise."""

    def __init__(self, total, label, quiet=False):
        """``total`` messages expected."""
        self.total, self.label = max(int(total), 1), label
        self.on = not quiet and sys.stderr.isatty()
        self.step = max(self.total // 100, 1)

    def __call__(self, k):
        """Report k done."""
        if self.on and (k % self.step == 0 or k == self.total):
            f = min(k / self.total, 1.0)
            sys.stderr.write(f'\r{self.label} [{"#" * int(40 * f):40s}] {100 * f:5.1f}%')
            if k >= self.total:
                sys.stderr.write('\n')
            sys.stderr.flush()


def _linear(out, world_frame):
    # imu/linear_acceleration (each sample's frame) and _world: n messages, None where none goes out
    n = len(out.stamps)
    res = []
    for topic, acc, frames in (('/imu/linear_acceleration', out.lin_acc, out.frames),
                               ('/imu/linear_acceleration_world', out.lin_acc_world, np.full(n, world_frame, object))):
        dbl = np.zeros((n, 6))
        dbl[:, :3] = acc
        msgs = [None] * n
        for f in set(frames.tolist()):
            sel = np.nonzero((frames == f) & out.lin_ok)[0]
            for i, m in zip(sel, bagio.encode_stamped(out.stamps[sel], f, dbl[sel])):
                msgs[i] = m
        res.append((topic, msgs))
    return res


def write_outputs(writer, imu, res, quiet=False):
    """The node's output topics, same stamps as the inputs, into the atomic bag: what
    ``core.processing`` says the node publishes (``Result.outputs``), encoded as it encodes it."""
    p = res.params
    try:
        out = res.outputs()
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    n = len(out.stamps)
    pose = np.zeros((n, 7))
    pose[:, 3:] = out.q[:, [1, 2, 3, 0]]
    twist = np.zeros((n, 6))
    twist[:, 3:] = out.w
    imu_d = imu.raw_doubles[out.index].copy()
    imu_d[:, 0:4] = out.imu_q[:, [1, 2, 3, 0]]
    imu_d[:, 4:13] = out.imu_cov
    bar = Progress(n, 'writing', quiet)
    with writer as w:
        topics = [('/attitude/pose', bagio.POSE, p['world_frame'], pose),
                  ('/attitude/euler', bagio.V3STAMPED, p['body_frame'], out.euler),
                  ('/attitude/twist', bagio.TWIST, p['body_frame'], twist)]
        if out.enu_q is not None:
            enu = np.zeros((n, 7))
            enu[:, 3:] = out.enu_q[:, [1, 2, 3, 0]]
            topics.append(('/attitude/pose_enu', bagio.POSE, 'enu', enu))
        encoded = []
        for topic, typ, frame, dbl in topics:
            w.add(topic, typ)
            encoded.append((topic, bagio.encode_stamped(out.stamps, frame, dbl)))
        w.add('/imu/data', bagio.IMU)
        by_frame = {}
        for f in set(out.frames.tolist()):
            sel = np.nonzero(out.frames == f)[0]
            for i, m in zip(sel, bagio.encode_stamped(out.stamps[sel], f, imu_d[sel])):
                by_frame[i] = m
        encoded.append(('/imu/data', [by_frame[i] for i in range(n)]))
        if out.lin_acc is not None:
            for topic, msgs in _linear(out, p['imu_data_world_frame']):
                w.add(topic, bagio.ACCEL)
                encoded.append((topic, msgs))
        if out.tf is not None:
            w.add('/tf', bagio.TF)
            encoded.append(('/tf', bagio.encode_tf(out.stamps, p['tf_parent_frame'], p['tf_child_frame'],
                                                   out.tf[1], out.tf[0])))
        if p.get('publish_tf_static') and n:
            w.add('/tf_static', bagio.TF)
            t0 = int(out.stamps[0])          # the node's set (core.processing.arrays: Result.static_out)
            w.write('/tf_static', t0, bagio.encode_tf_many(t0, res.static_out))
        stamps = out.stamps.tolist()
        for k in range(n):
            for topic, msgs in encoded:
                if msgs[k] is not None:          # the linear accelerations of a finite specific force only
                    w.write(topic, stamps[k], msgs[k])
            bar(k + 1)
