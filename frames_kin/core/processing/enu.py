# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``attitude/pose_enu``: ``flu`` in ``enu`` (REP-103, what RViz shows), composed through the
frame tree's own edges, published when ``publish_enu`` is set and the tree has both frames.

``q_flu_enu = q_enu_world (x) q_frd_ned (x) q_body_flu`` when both ends are static, else a
lookup at the stamp; the sign is chosen with ``w >= 0`` (one hemisphere, as plots expect).
"""
import numpy as np

from ..errors import FramesKinError
from ..geometry.quaternion import multiply_arrays, multiply_tuples

__all__ = ['EnuPose']


class EnuPose:
    """The ``pose_enu`` rule for one tree and parameter set; ``on`` says whether it publishes."""

    def __init__(self, tree, p):
        """``p``: the node's parameters (publish_enu, world_frame, body_frame)."""
        self.tree, self.world, self.body = tree, p['world_frame'], p['body_frame']
        self.on = p['publish_enu'] and tree.has_frame('enu') and tree.has_frame('flu')
        #: why it is off although asked for ('' otherwise), for the log
        self.warning = ('' if self.on or not p['publish_enu'] else
                        'publish_enu is true but the frames file has no enu or flu frame: '
                        'attitude/pose_enu is not published')
        self._version, self._ends = None, None

    def _static_ends(self):
        if self._version != self.tree.version:
            self._version = self.tree.version
            t = self.tree
            self._ends = None
            if t.is_static('enu', self.world) and t.is_static(self.body, 'flu'):
                self._ends = (t.lookup('enu', self.world).q, t.lookup(self.body, 'flu').q)
        return self._ends

    def q(self, q_frd_ned, stamp_ns):
        """(w, x, y, z) of ``flu`` in ``enu`` with w >= 0, or None when the path is not known."""
        try:
            ends = self._static_ends()
            if ends is not None:
                q = multiply_tuples(multiply_tuples(ends[0], q_frd_ned), ends[1])
            else:
                q = self.tree.lookup('enu', 'flu', stamp_ns).q
        except FramesKinError:
            return None
        return q if q[0] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])

    def rows(self, q_frd_ned):
        """(N, 4) of (N, 4) attitudes (FramesKinError when an end is not static)."""
        ends = self._static_ends()
        if ends is None:
            raise FramesKinError('attitude/pose_enu: enu or flu is not a static frame of the world and body')
        q = multiply_arrays(multiply_arrays(np.asarray(ends[0])[None, :], q_frd_ned), np.asarray(ends[1])[None, :])
        return np.where(q[:, :1] < 0.0, -q, q)
