# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""TF's edges into a ``FrameTree`` with tf2's rules (no ROS here: the node passes plain tuples).

``TfIngest(tree, protected).add(parent, child, stamp_ns, p, q, static)`` puts one transform
(the pose of ``child`` in ``parent``: ``p`` m, ``q`` (w, x, y, z)) into the tree:

- a new child becomes a static edge (``/tf_static``) or a dynamic one with history and
  interpolation (``/tf``);
- one parent per child: another parent for a child TF gave is refused (``conflicting_parent``),
  as is an edge that would close a cycle (``cycle``);
- NaN or infinite values, a quaternion off unit norm, an empty frame id or a child that is its
  own parent are refused (``invalid``); a ``/tf`` sample older than the newest one of its edge
  is refused (``old_data``, tf2's TF_OLD_DATA);
- the ``protected`` frames (the integrator's body frame and the frames between it and
  ``tf_child_frame``: ``protected_frames``) are never written by TF (``protected``);
- a TF edge for another frame of the frames file that disagrees with the file's edge (other
  parent, kind or values; within 1e-9 agrees) replaces it, re-parenting the frame with its
  subtree (``overrides_file``, the node's ``tf_overrides_file``: the URDF is the robot's truth);
  ``add`` returns 'replaced' and ``replaced[child]`` names the file's parent. With
  ``overrides_file`` False the file wins: such an edge is refused (``conflict_with_file``);
- a leading ``/`` of a frame id is dropped (tf2 does the same).

Each refusal raises ``TfRejected`` with a ``reason`` (one of ``REASONS``) and a message; the
caller counts them. Frames that arrive are usable at once by every lookup.
"""
import collections
import math

from ..errors import ExtrapolationError, FramesKinError, FrameTreeError
from ..geometry.checks import QUATERNION_NORM_TOLERANCE

__all__ = ['for_params', 'protected_frames', 'published_static', 'REASONS', 'replaced_text', 'static_edges', 'TfIngest',
           'TfRejected']

REASONS = ('invalid', 'conflicting_parent', 'cycle', 'conflict_with_file', 'protected', 'old_data')


class TfRejected(FramesKinError):
    """A TF transform not taken into the tree; ``reason`` is one of ``REASONS``."""

    def __init__(self, reason, message):
        """``reason`` and a message naming the frames."""
        super().__init__(message)
        self.reason = reason


class TfIngest:
    """The TF side of a frame tree whose file-defined edges (and ``protected``) stay as they are."""

    def __init__(self, tree, protected=(), overrides_file=False):
        """``tree``: a FrameTree already holding the frames file's edges; ``protected``: child
        frames that TF may never write (the integrator's body frame); ``overrides_file``: TF's
        edge replaces the file's (else it is refused when they disagree)."""
        self.tree = tree
        self.protected = set(protected)
        self.overrides_file = bool(overrides_file)
        self.file_edges = {f for f in tree.frames() if tree.edge(f) is not None}
        self.from_tf = {}                 # child -> 'static' | 'dynamic'
        self.replaced = {}                # child -> the frames file's parent it had

    def add(self, parent, child, stamp_ns, p, q, static):
        """One transform; returns 'added', 'updated' or 'agrees'; TfRejected otherwise."""
        parent, child = str(parent).lstrip('/'), str(child).lstrip('/')
        if not parent or not child or parent == child:
            raise TfRejected('invalid', f'TF edge {parent!r} -> {child!r}: empty frame id or a frame '
                             'that is its own parent')
        vals = tuple(p) + tuple(q)
        if not all(math.isfinite(x) for x in vals):
            raise TfRejected('invalid', f'TF edge {parent!r} -> {child!r}: non-finite value')
        n = math.sqrt(sum(x * x for x in q))
        if abs(n - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise TfRejected('invalid', f'TF edge {parent!r} -> {child!r}: quaternion norm {n:.6g} is not '
                             f'within {QUATERNION_NORM_TOLERANCE:g} of 1')
        if child in self.protected:
            raise TfRejected('protected', f'TF edge {parent!r} -> {child!r}: {child!r} is written by the '
                             'integrator (world_frame -> body_frame); TF cannot overwrite it')
        edge = self.tree.edge(child)
        kind = 'static' if static else 'dynamic'
        if edge is not None:
            old_parent, old_kind, oq, op = edge
            if child in self.file_edges:
                return self._file_edge(parent, child, stamp_ns, p, q, kind, edge)
            if old_parent != parent:      # a second parent of a TF frame: tf2's one-parent rule
                raise TfRejected('conflicting_parent', f'TF edge {parent!r} -> {child!r}: {child!r} already has '
                                 f'parent {old_parent!r} (from TF); a frame has one parent')
            if self.from_tf.get(child) != kind:
                raise TfRejected('conflicting_parent', f'TF edge {parent!r} -> {child!r}: published on both '
                                 '/tf and /tf_static')
            try:
                if static:
                    self.tree.update_static(child, q, p)
                else:
                    self.tree.set_dynamic(child, int(stamp_ns), q, p)
            except ExtrapolationError as exc:
                raise TfRejected('old_data', f'TF edge {parent!r} -> {child!r}: {exc}') from None
            except FramesKinError as exc:
                raise TfRejected('invalid', f'TF edge {parent!r} -> {child!r}: {exc}') from None
            return 'updated'
        try:
            self.tree.add_frame(child, parent, q, p, dynamic=not static)
        except FrameTreeError as exc:
            reason = 'cycle' if 'cycle' in str(exc) else 'invalid'
            raise TfRejected(reason, f'TF edge {parent!r} -> {child!r}: {exc}') from None
        self.from_tf[child] = kind
        if not static:
            self.tree.set_dynamic(child, int(stamp_ns), q, p)
        return 'added'

    def _file_edge(self, parent, child, stamp_ns, p, q, kind, edge):
        # a TF edge for a frame the frames file defines: 'agrees', 'replaced', or refused
        old_parent, old_kind, oq, op = edge
        same = (old_parent == parent and old_kind == kind == 'static' and max(abs(a - b) for a, b in zip(op, p)) <= 1e-9
                and min(max(abs(a - b) for a, b in zip(oq, q)), max(abs(a + b) for a, b in zip(oq, q))) <= 1e-9)
        if same:
            return 'agrees'
        if not self.overrides_file:
            if old_parent != parent:
                raise TfRejected('conflict_with_file', f'TF edge {parent!r} -> {child!r} disagrees with the '
                                 f'frames file: {child!r} has parent {old_parent!r} there')
            raise TfRejected('conflict_with_file', f'TF edge {parent!r} -> {child!r} ({kind}) disagrees '
                             f"with the frames file's edge ({old_kind}, q {tuple(oq)}, p {tuple(op)})")
        try:
            self.tree.replace_edge(child, parent, q, p, dynamic=kind == 'dynamic')
        except FrameTreeError as exc:
            reason = 'cycle' if 'cycle' in str(exc) else 'invalid'
            raise TfRejected(reason, f'TF edge {parent!r} -> {child!r}: {exc}') from None
        self.file_edges.discard(child)
        self.from_tf[child] = kind
        self.replaced[child] = old_parent
        if kind == 'dynamic':
            self.tree.set_dynamic(child, int(stamp_ns), q, p)
        return 'replaced'


def protected_frames(tree, p):
    """The frames TF may not write: ``body_frame`` (the integrator's edge) and the frames of the
    tree between it and ``tf_child_frame`` (the robot's body in TF, e.g. base_link: its parent
    on TF is a localiser's pose, never a mounting), when tf_child_frame hangs below the body."""
    body, child = p['body_frame'], p['tf_child_frame']
    out, f = [body], child
    chain = []
    while f and f != body and tree.has_frame(f):
        chain.append(f)
        f = tree.parent(f)
    if f == body:
        out += chain[::-1]                # top down
    return tuple(out)


def for_params(tree, p):
    """The ``TfIngest`` of the node's parameters (attitude_node and frames-kin-replay alike)."""
    return TfIngest(tree, protected=protected_frames(tree, p), overrides_file=p['tf_overrides_file'])


def static_edges(tree, tf_parent=None, tf_child=None):
    """(parent, child, q, p) of the static edges of ``tree``, for ``/tf_static``.

    Alone they keep the tree's direction. With the ``/tf`` edge ``tf_parent`` -> ``tf_child``
    (publish_tf), the static edges joined to either frame are turned to hang off it, so that
    with that edge every frame has one parent, as tf2 requires: with the default frames and
    ``enu`` -> ``flu`` on ``/tf``, ``enu`` -> ``ned`` and ``flu`` -> ``frd`` (the tree has
    ``ned`` -> ``enu`` and ``frd`` -> ``flu``), and ``frd``'s other children below it. A static
    path between the two frames, which would close a loop with the ``/tf`` edge, is left out
    where it meets. ``q``, ``p``: the pose of child in parent."""
    static = {}
    for f in tree.frames():
        e = tree.edge(f)
        if e is not None and e[1] == 'static':
            static[f] = e
    joined = {}
    for c, e in static.items():
        joined.setdefault(e[0], []).append(c)
        joined.setdefault(c, []).append(e[0])
    out, seen = [], set()
    queue = collections.deque(f for f in dict.fromkeys((tf_parent, tf_child)) if f is not None and tree.has_frame(f))
    seen.update(queue)
    while queue:                                       # breadth first: the shortest chains
        u = queue.popleft()
        for v in sorted(joined.get(u, ())):
            if v in seen:
                continue
            seen.add(v)
            queue.append(v)
            if v in static and static[v][0] == u:
                out.append((u, v, static[v][2], static[v][3]))
            else:                                      # the tree's edge v -> u, turned round
                m = tree.lookup(u, v)
                out.append((u, v, m.q, m.p))
    out += [(e[0], c, e[2], e[3]) for c, e in sorted(static.items()) if c not in seen]
    return out


def replaced_text(parent, child, file_parent, topic):
    """The one INFO line of a frames-file edge that TF replaced, naming both sources."""
    return (f"{topic} edge {parent!r} -> {child!r} replaces the frames file's {file_parent!r} -> {child!r} "
            "(tf_overrides_file: the robot's TF is the truth)")


def published_static(edges, others):
    """``edges`` (``static_edges`` of the frames file, before TF) without those whose child frame
    another node publishes (``others``): what publish_tf_static sends, never a second parent."""
    return [e for e in edges if e[1] not in others]
