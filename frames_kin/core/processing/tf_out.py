# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The ``/tf`` edge of ``publish_tf``: ``tf_child_frame`` in ``tf_parent_frame`` at each sample.

With static paths parent -> world and body -> child (the usual case) it is
``M_parent_world . (q_frd_ned, 0) . M_body_child``; otherwise a lookup at the sample's stamp
(TF may bring the parent later: until then nothing is published, and ``why`` names the
frame that is missing). The rotation's sign is
chosen with ``w >= 0``, as ``attitude/pose_enu``.
"""
import numpy as np

from .mounting import rotate, rotate_rows
from ..errors import FramesKinError
from ..geometry.quaternion import multiply_arrays, multiply_tuples

__all__ = ['TfOut']


class TfOut:
    """The ``/tf`` rule for one tree and parameter set."""

    def __init__(self, tree, p):
        """``p``: the node's parameters (tf_parent_frame, tf_child_frame, world and body)."""
        self.tree = tree
        self.parent, self.child = p['tf_parent_frame'], p['tf_child_frame']
        self.world, self.body = p['world_frame'], p['body_frame']
        self._version, self._ends = None, None
        self.why = None                         # why the last edge() gave None (a sentence), else None

    def _static_ends(self):
        if self._version != self.tree.version:
            self._version, self._ends = self.tree.version, None
            t = self.tree
            try:
                if t.is_static(self.parent, self.world) and t.is_static(self.body, self.child):
                    self._ends = (t.lookup(self.parent, self.world), t.lookup(self.body, self.child))
            except FramesKinError:
                pass                            # a frame TF has not given yet
        return self._ends

    def edge(self, q_frd_ned, stamp_ns):
        """((x, y, z) m, (w, x, y, z)) of the child in the parent, or None when not known."""
        ends = self._static_ends()
        if ends is not None:
            pw, bc = ends
            a = multiply_tuples(pw.q, q_frd_ned)
            q = multiply_tuples(a, bc.q)
            r = rotate(a, bc.p)
            p = (pw.p[0] + r[0], pw.p[1] + r[1], pw.p[2] + r[2])
        else:
            try:
                m = self.tree.lookup(self.parent, self.child, stamp_ns)
            except FramesKinError as exc:
                self.why = self._why(exc)
                return None
            p, q = m.p, m.q
        self.why = None
        return p, (q if q[0] >= 0.0 else (-q[0], -q[1], -q[2], -q[3]))

    def _why(self, exc):
        # the frame a user has to provide, by its parameter's name; else the lookup's reason
        for name, f in (('tf_parent_frame', self.parent), ('tf_child_frame', self.child)):
            if not self.tree.has_frame(f):
                return f'{name} {f!r} is not in the frame tree (not on TF yet?)'
        return f'{self.parent!r} -> {self.child!r}: {exc}'

    def rows(self, q_frd_ned):
        """((N, 3), (N, 4)) of (N, 4) attitudes (FramesKinError when the ends are not static)."""
        ends = self._static_ends()
        if ends is None:
            raise FramesKinError(f'publish_tf: {self.parent!r} -> {self.world!r} and {self.body!r} -> '
                                 f'{self.child!r} must be static paths of the frames file')
        pw, bc = ends
        a = multiply_arrays(np.asarray(pw.q)[None, :], q_frd_ned)
        q = multiply_arrays(a, np.asarray(bc.q)[None, :])
        p = np.asarray(pw.p)[None, :] + rotate_rows(a, np.broadcast_to(np.asarray(bc.p, dtype=float), (len(a), 3)))
        return p, np.where(q[:, :1] < 0.0, -q, q)
