# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The sensor's frame and its mounting: vectors in the message's frame into the body frame.

The frame is ``imu_frame`` when set, else the message's ``header.frame_id``. Its mounting is
``q_body_sensor`` from the frame tree (the frames file, and TF with ``tf_listen``), looked up
again whenever the tree changes. Non-finite values pass through unchanged in both forms, so
that the integrator and the filter reject them by their own rules (``non_finite``,
``mag_invalid``) instead of the whole recording failing.
"""
import numpy as np

from ..errors import FramesKinError
from ..geometry.quaternion import rotate_tuple

__all__ = ['FrameWait', 'mag_override', 'Mounts', 'override_warning', 'override_warnings', 'rotate', 'rotate_rows',
           'sensor_frame', 'sensor_frames']


def sensor_frame(header_frame, imu_frame):
    """The frame a message's vectors are read in: ``imu_frame`` when set, else the header's."""
    return imu_frame or header_frame


def override_warning(imu_frame, header_frame, topic='IMU', name='imu_frame'):
    """The one-off warning for messages whose frame an override (``name``) replaces."""
    return f'{name} {imu_frame!r} overrides header.frame_id {header_frame!r} of the {topic} messages'


def override_warnings(header_frames, override, topic='IMU', name='imu_frame'):
    """``override_warning`` for each distinct frame of an (N,) array that ``override`` replaces."""
    if not override:
        return []
    return [override_warning(override, f, topic, name) for f in sorted(set(header_frames.tolist()) - {override})]


def mag_override(p):
    """(frame, parameter name) that overrides the imu/mag messages' frame ('' for none): ``mag_frame``,
    else ``imu_frame``, since a magnetometer mostly sits on the IMU's chip and its driver stamps
    both alike."""
    return (p['mag_frame'], 'mag_frame') if p['mag_frame'] else (p['imu_frame'], 'imu_frame')


def sensor_frames(header_frames, imu_frame):
    """``sensor_frame`` of an (N,) object array of frame ids."""
    if not imu_frame:
        return header_frames
    return np.full(len(header_frames), imu_frame, dtype=object)


#: ``q (x) v (x) q*`` of a unit 4-sequence and a 3-sequence (no checks: NaN passes through).
rotate = rotate_tuple


def rotate_rows(q_body_sensor, v):
    """``rotate`` of (N, 4) mountings and (N, 3) vectors: the same operations in the same
    order, so each row equals the single-sample form to the last bit."""
    w, x, y, z = (q_body_sensor[:, k] for k in range(4))
    vx, vy, vz = (v[:, k] for k in range(3))
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return np.stack([vx + w * tx + y * tz - z * ty,
                     vy + w * ty + z * tx - x * tz,
                     vz + w * tz + x * ty - y * tx], axis=1)


class Mounts:
    """``q_body_sensor`` by frame id, cached until the tree's structure changes."""

    def __init__(self, tree, body):
        """``tree``: the FrameTree; ``body``: the body frame (the integrator's)."""
        self.tree, self.body = tree, body
        self._cache, self._version = {}, tree.version

    def of(self, frame, stamp_ns=0):
        """(q_body_sensor, static) of ``frame``; FramesKinError for a frame not joined to the body.
        A static mounting is cached; a moving one (a TF edge with history) is looked up at the stamp."""
        if self._version != self.tree.version:
            self._cache.clear()
            self._version = self.tree.version
        m = self._cache.get(frame)
        if m is not None:
            return m
        q = self.tree.lookup(self.body, frame, stamp_ns).q
        static = self.tree.is_static(self.body, frame)
        if static:
            self._cache[frame] = (q, True)
        return q, static

    def rows(self, frames):
        """((N, 4) mountings, (N,) known) of an (N,) frame-id array; unknown frames get NaN
        rows and ``known`` False (the replay's recordings hold static mountings only)."""
        n = len(frames)
        q = np.full((n, 4), np.nan)
        known = np.zeros(n, dtype=bool)
        for f in set(frames.tolist()):
            try:
                qf, _ = self.of(f)
            except FramesKinError:
                continue
            sel = frames == f
            q[sel] = qf
            known[sel] = True
        return q, known


class FrameWait:
    """Which count a sample of a frame not joined to the body goes to: with ``tf_listen``, TF may
    still bring the frame, so for ``tf_frame_wait`` s of IMU stamps from the first such sample it
    is ``frame_waiting``, then ``unknown_frame`` (without tf_listen always ``unknown_frame``).
    The sample is not used in either case (nothing is buffered). Only the rejection path calls
    it: the accepted samples' path is unchanged."""

    def __init__(self, p):
        """``p``: the node's parameters (tf_listen, tf_frame_wait)."""
        self.on = bool(p['tf_listen'])
        self.wait_ns = int(p['tf_frame_wait'] * 1e9)
        self.first = None

    def reason(self, stamp_ns):
        """'frame_waiting' or 'unknown_frame' for a sample at ``stamp_ns`` whose frame is unknown."""
        if not self.on:
            return 'unknown_frame'
        if self.first is None:
            self.first = stamp_ns
        return 'frame_waiting' if stamp_ns - self.first < self.wait_ns else 'unknown_frame'

    def rows(self, stamps, unknown):
        """(waiting, unknown) counts of the (N,) stamps of a recording where ``unknown`` is True."""
        if not self.on or not unknown.any():
            return 0, int(np.count_nonzero(unknown))
        first = stamps[np.argmax(unknown)]
        waiting = int(np.count_nonzero(unknown & (stamps - first < self.wait_ns)))
        return waiting, int(np.count_nonzero(unknown)) - waiting
