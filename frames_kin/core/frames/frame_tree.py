# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Frame-tree registry in place of tf2: named frames, one parent each, lookups through the
lowest common ancestor, and the motion of frames so velocities transform too.

An edge stores the *motion of the child in its parent*:
``q_parent_child`` (w, x, y, z; rotates child coordinates into the parent),
``p_parent_child`` (m, child origin in parent coordinates),
``w_child_parent`` (rad/s, child's angular velocity relative to the parent, in child
coordinates, like the gyro's body rates), ``v_parent_child`` (m/s, d/dt of p seen from the
parent, parent coordinates).

Edge kinds: static; constant-rate (``w``/``v`` given: the edge turns/moves with time from
its value at ``t_ref_ns``); dynamic (stamped samples in a bounded history; lookups between
samples interpolate: slerp and linear, outside raise ``ExtrapolationError``).
Stamps are int nanoseconds; 0 asks for the latest time common to the path's dynamic edges.
Reads and writes take one lock, so a lookup sees one consistent state.
"""
from collections import deque
import math
import threading

from .._native import kernels
from ..errors import (ConnectivityError, ExtrapolationError, FrameLookupError, FrameTreeError)
from ..geometry.checks import QUATERNION_NORM_TOLERANCE
from ..geometry.quaternion import multiply_tuples as _qmul, rotate_tuple as _rot, slerp
from ..geometry.vectors import cross_tuple as _cross

__all__ = ['FrameTree', 'Motion']

_ZERO = (0.0, 0.0, 0.0)
_IDENT = (1.0, 0.0, 0.0, 0.0)


class Motion:
    """Pose and velocity of frame b in frame a (all in a's coordinates but ``q``).

    ``q``: q_a_b; ``p``: origin of b in a (m); ``w``: w_b_a in a coordinates (rad/s);
    ``v``: origin velocity of b seen from a (m/s); ``stamp_ns``: the time it holds for.
    """

    __slots__ = ('q', 'p', 'w', 'v', 'stamp_ns')

    def __init__(self, q=_IDENT, p=_ZERO, w=_ZERO, v=_ZERO, stamp_ns=0):
        """Plain tuples; no validation (the tree validates on insert)."""
        self.q, self.p, self.w, self.v, self.stamp_ns = q, p, w, v, stamp_ns

    def then(self, other):
        """``M_a_c`` from ``self = M_a_b`` and ``other = M_b_c``."""
        q, p, w, v = self.q, self.p, self.w, self.v
        Rp = _rot(q, other.p)
        Rw = _rot(q, other.w)
        Rv = _rot(q, other.v)
        c = _cross(w, Rp)
        return Motion(_qmul(q, other.q), (p[0] + Rp[0], p[1] + Rp[1], p[2] + Rp[2]),
                      (w[0] + Rw[0], w[1] + Rw[1], w[2] + Rw[2]),
                      (v[0] + c[0] + Rv[0], v[1] + c[1] + Rv[1], v[2] + c[2] + Rv[2]),
                      self.stamp_ns if self.stamp_ns >= other.stamp_ns else other.stamp_ns)

    def inverse(self):
        """``M_b_a`` from ``M_a_b``: R^T, -R^T p, -R^T w, -R^T (v - w x p)."""
        qc = (self.q[0], -self.q[1], -self.q[2], -self.q[3])
        p = _rot(qc, self.p)
        w = _rot(qc, self.w)
        wxp = _cross(self.w, self.p)
        v = _rot(qc, (self.v[0] - wxp[0], self.v[1] - wxp[1], self.v[2] - wxp[2]))
        return Motion(qc, (-p[0], -p[1], -p[2]), (-w[0], -w[1], -w[2]),
                      (-v[0], -v[1], -v[2]), self.stamp_ns)

    def point(self, p_b):
        """A position: ``p_a = R p_b + p``."""
        r = _rot(self.q, p_b)
        return (r[0] + self.p[0], r[1] + self.p[1], r[2] + self.p[2])

    def vector(self, v_b):
        """A free vector: rotation only."""
        return _rot(self.q, v_b)

    def velocity(self, v_b, p_b):
        """Velocity seen from a, in a, of a point at ``p_b`` moving with ``v_b`` seen from b.

        Transport theorem: ``v_a = v + w x (R p_b) + R v_b``.
        """
        Rp = _rot(self.q, p_b)
        Rv = _rot(self.q, v_b)
        c = _cross(self.w, Rp)
        return (self.v[0] + c[0] + Rv[0], self.v[1] + c[1] + Rv[1], self.v[2] + c[2] + Rv[2])


class _Edge:
    __slots__ = ('parent', 'kind', 'q', 'p', 'w', 'v', 't_ref', 'hist', 'keep_ns', 'appends')

    def motion_at(self, t, child):
        """Motion of the child in the parent at stamp t (ns)."""
        t, q, p, w, v = self.sample_at(t, child)
        return Motion(q, p, _rot(q, w), v, t)

    def sample_at(self, t, child):
        """``(stamp, q, p, w, v)`` of the edge at stamp t (ns; 0 = the latest), ``w`` in the
        child's axes as stored; ExtrapolationError outside the history."""
        if self.kind == 'static':
            return (0, self.q, self.p, self.w, self.v)
        if self.kind == 'rate':
            dt = (t - self.t_ref) * 1e-9
            from ..geometry.quaternion import quaternion_from_rotation_vector
            q = _qmul(self.q, quaternion_from_rotation_vector(
                (self.w[0] * dt, self.w[1] * dt, self.w[2] * dt)))
            p = tuple(a + b * dt for a, b in zip(self.p, self.v))
            return (t, q, p, self.w, self.v)
        # The writer appends without the lock (indices below n stay valid) and trims under
        # it, so read a fixed prefix of n samples; samples older than keep_ns do not count.
        h = self.hist
        n = len(h)
        if not n:
            raise ExtrapolationError(f'no data yet for dynamic frame {child!r} '
                                     f'(parent {self.parent!r})')
        s = h[n - 1]
        t_new = s[0]
        if t == t_new or t == 0:
            return s
        lo = _first_within(h, n, t_new - self.keep_ns)
        t_old = h[lo][0]
        if t > t_new or t < t_old:
            side = 'future' if t > t_new else 'past'
            raise ExtrapolationError(
                f'lookup of {child!r} in {self.parent!r} at {t * 1e-9:.9f} s would extrapolate '
                f'into the {side}: data from {t_old * 1e-9:.9f} to {t_new * 1e-9:.9f} s')
        hi = n - 1                        # binary search in the time-ordered history
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if h[mid][0] <= t:
                lo = mid
            else:
                hi = mid
        a, b = h[lo], h[hi]
        if t == a[0]:
            return (t, a[1], a[2], a[3], a[4])
        f = (t - a[0]) / (b[0] - a[0])
        lin = [tuple(x + f * (y - x) for x, y in zip(a[i], b[i])) for i in (2, 3, 4)]
        return (t, slerp(a[1], b[1], f), lin[0], lin[1], lin[2])


def _frame_apply(c, s, inv, kind, vec, pt):
    """``L o D o R`` applied, the fast path of a lookup through one moving edge D (L and R
    static). ``c``: L.q, R.q, L.p, R.p, the rows of L's and of R's matrix (32 floats);
    ``s`` = (stamp, q, p, w in the child's axes, v) of D, inverted first when ``inv``.
    kind 0: ``vec`` as a free vector; 1: ``vec`` as a point; 2: the velocity ``vec`` of a
    point at ``pt``; 3: the motion (q, p, w, v). Written out in full: this is every lookup of
    a node's or a FrameListener's query through the attitude."""
    _, dq, dp, dwc, dv = s
    w0, x0, y0, z0 = dq
    if inv:
        # D^-1: conj(q), -R^T p, -w (the child's axes become the parent's), -R^T (v - w x p)
        wpx, wpy, wpz = _rot(dq, dwc)              # w of D in its parent's axes
        px, py, pz = dp
        ux, uy, uz = dv[0] - (wpy * pz - wpz * py), dv[1] - (wpz * px - wpx * pz), dv[2] - (wpx * py - wpy * px)
        x0, y0, z0 = -x0, -y0, -z0
        tx = 2.0 * (y0 * pz - z0 * py)
        ty = 2.0 * (z0 * px - x0 * pz)
        tz = 2.0 * (x0 * py - y0 * px)
        dp = (-(px + w0 * tx + y0 * tz - z0 * ty), -(py + w0 * ty + z0 * tx - x0 * tz),
              -(pz + w0 * tz + x0 * ty - y0 * tx))
        tx = 2.0 * (y0 * uz - z0 * uy)
        ty = 2.0 * (z0 * ux - x0 * uz)
        tz = 2.0 * (x0 * uy - y0 * ux)
        dv = (-(ux + w0 * tx + y0 * tz - z0 * ty), -(uy + w0 * ty + z0 * tx - x0 * tz),
              -(uz + w0 * tz + x0 * ty - y0 * tx))
        dwc = (-wpx, -wpy, -wpz)           # in the inverse's child axes (D's parent) = -w_parent
        dq = (w0, x0, y0, z0)
    (l0, l1, l2, l3, r0, r1, r2, r3, lpx, lpy, lpz, rpx, rpy, rpz,
     a, b, c_, d, e, f, g, h, k, ra, rb, rc, rd, re, rf, rg, rh, rk) = c
    if kind == 3:
        # q = L.q (x) D.q (x) R.q, written out
        m0 = l0 * w0 - l1 * x0 - l2 * y0 - l3 * z0
        m1 = l0 * x0 + l1 * w0 + l2 * z0 - l3 * y0
        m2 = l0 * y0 - l1 * z0 + l2 * w0 + l3 * x0
        m3 = l0 * z0 + l1 * y0 - l2 * x0 + l3 * w0
        q = (m0 * r0 - m1 * r1 - m2 * r2 - m3 * r3, m0 * r1 + m1 * r0 + m2 * r3 - m3 * r2,
             m0 * r2 - m1 * r3 + m2 * r0 + m3 * r1, m0 * r3 + m1 * r2 - m2 * r1 + m3 * r0)
        yx, yy, yz = rpx, rpy, rpz          # R's origin in D's child
    else:
        vx, vy, vz = vec
        if kind == 1:                       # R(point) = MR point + R.p
            yx = ra * vx + rb * vy + rc * vz + rpx
            yy = rd * vx + re * vy + rf * vz + rpy
            yz = rg * vx + rh * vy + rk * vz + rpz
        else:                               # a free vector (or the velocity itself): MR vec
            yx = ra * vx + rb * vy + rc * vz
            yy = rd * vx + re * vy + rf * vz
            yz = rg * vx + rh * vy + rk * vz
    # rotate y by D
    tx = 2.0 * (y0 * yz - z0 * yy)
    ty = 2.0 * (z0 * yx - x0 * yz)
    tz = 2.0 * (x0 * yy - y0 * yx)
    zx, zy, zz = yx + w0 * tx + y0 * tz - z0 * ty, yy + w0 * ty + z0 * tx - x0 * tz, yz + w0 * tz + x0 * ty - y0 * tx
    if kind == 0:
        return (a * zx + b * zy + c_ * zz, d * zx + e * zy + f * zz, g * zx + h * zy + k * zz)
    if kind == 1:
        zx, zy, zz = zx + dp[0], zy + dp[1], zz + dp[2]
        return (a * zx + b * zy + c_ * zz + lpx, d * zx + e * zy + f * zz + lpy, g * zx + h * zy + k * zz + lpz)
    wpx, wpy, wpz = _rot(dq, dwc)  # w of D in its parent's axes
    if kind == 3:
        # p = L(D(R.p)); w = ML w_D; v = ML (v_D + w_D x R_D R.p)
        px, py, pz = zx + dp[0], zy + dp[1], zz + dp[2]
        p = (a * px + b * py + c_ * pz + lpx, d * px + e * py + f * pz + lpy, g * px + h * py + k * pz + lpz)
        w = (a * wpx + b * wpy + c_ * wpz, d * wpx + e * wpy + f * wpz, g * wpx + h * wpy + k * wpz)
        ux = dv[0] + wpy * zz - wpz * zy
        uy = dv[1] + wpz * zx - wpx * zz
        uz = dv[2] + wpx * zy - wpy * zx
        v = (a * ux + b * uy + c_ * uz, d * ux + e * uy + f * uz, g * ux + h * uy + k * uz)
        return (q, p, w, v)
    # kind 2: v_target = ML (v_D + w_D x (R_D (MR pt + R.p)) + R_D MR vec); z holds R_D MR vec
    ptx, pty, ptz = pt
    yx = ra * ptx + rb * pty + rc * ptz + rpx
    yy = rd * ptx + re * pty + rf * ptz + rpy
    yz = rg * ptx + rh * pty + rk * ptz + rpz
    tx = 2.0 * (y0 * yz - z0 * yy)
    ty = 2.0 * (z0 * yx - x0 * yz)
    tz = 2.0 * (x0 * yy - y0 * yx)
    sx, sy, sz = yx + w0 * tx + y0 * tz - z0 * ty, yy + w0 * ty + z0 * tx - x0 * tz, yz + w0 * tz + x0 * ty - y0 * tx
    ux = dv[0] + wpy * sz - wpz * sy + zx
    uy = dv[1] + wpz * sx - wpx * sz + zy
    uz = dv[2] + wpx * sy - wpy * sx + zz
    return (a * ux + b * uy + c_ * uz, d * ux + e * uy + f * uz, g * ux + h * uy + k * uz)


#: The lookup's fast path: the compiled twin of ``_frame_apply`` where the kernels are built
#: (the same operations in the same order; test_kernels.py holds them equal bit for bit).
_APPLY = kernels.frame_apply if kernels is not None else _frame_apply


def _matrix(q):
    """The rotation matrix rows of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def _first_within(h, n, t_min):
    """Index of the first of the n oldest samples with stamp >= t_min."""
    lo, hi = 0, n - 1
    if h[0][0] >= t_min:
        return 0
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if h[mid][0] >= t_min:
            hi = mid
        else:
            lo = mid
    return hi


class FrameTree:
    """Named frames in a tree; ``lookup(target, source, stamp_ns)`` like tf2 (target first)."""

    def __init__(self, history_s=10.0):
        """``history_s``: seconds of samples kept per dynamic edge."""
        if not (history_s > 0.0 and math.isfinite(history_s)):
            raise FrameTreeError(f'history_s must be finite and > 0, got {history_s!r}')
        self._keep_ns = int(history_s * 1e9)
        self._edges = {}            # child -> _Edge
        self._roots = set()         # frames that are only parents
        self._lock = threading.Lock()
        self._paths = {}            # (target, source) -> (up_target, up_source)
        self._static_cache = {}     # (target, source) -> Motion for all-static paths
        self._plans = {}            # (target, source) -> fast plan for one moving edge, or None
        self.version = 0            # bumped by every change of the tree's structure

    # -- building ------------------------------------------------------------------------

    def _check_name(self, name, what):
        if not isinstance(name, str) or not name.strip():
            raise FrameTreeError(f'{what} frame name must be a non-empty string, got {name!r}')
        if name.startswith('/'):
            raise FrameTreeError(f'{what} frame name {name!r} must not start with "/" (tf2 rule)')

    def _check_values(self, child, q, p, w, v):
        try:
            q = tuple(float(x) for x in q)
            p, w, v = (tuple(float(x) for x in a) for a in (p, w, v))
        except (TypeError, ValueError):
            raise FrameTreeError(f'edge {child!r}: values must be numbers') from None
        if len(q) != 4 or len(p) != 3 or len(w) != 3 or len(v) != 3:
            raise FrameTreeError(f'edge {child!r}: quaternion needs 4 values, translation, '
                                 'angular and linear velocity 3 each')
        if not all(math.isfinite(x) for x in q + p + w + v):
            raise FrameTreeError(f'edge {child!r}: non-finite value in {q + p + w + v}')
        n = math.sqrt(sum(x * x for x in q))
        if abs(n - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise FrameTreeError(f'edge {child!r}: quaternion {q} has norm {n:.6g}; it must be '
                                 f'within {QUATERNION_NORM_TOLERANCE:g} of 1')
        return tuple(x / n for x in q), p, w, v

    def add_frame(self, child, parent, q=_IDENT, p=_ZERO, *, w=None, v=None,
                  dynamic=False, t_ref_ns=0):
        """Add the edge ``child`` -> ``parent``.

        Static by default; with ``w`` or ``v`` a constant-rate edge (values at ``t_ref_ns``);
        ``dynamic=True`` for an edge fed by ``set_dynamic``. Raises FrameTreeError for empty
        names, a second parent, a duplicate, a cycle or bad values.
        """
        self._check_name(child, 'child')
        self._check_name(parent, 'parent')
        if child == parent:
            raise FrameTreeError(f'frame {child!r} cannot be its own parent')
        q, p, w3, v3 = self._check_values(child, q, p, w or _ZERO, v or _ZERO)
        with self._lock:
            if child in self._edges:
                old = self._edges[child].parent
                if old == parent:
                    raise FrameTreeError(f'frame {child!r} already exists (parent {parent!r})')
                raise FrameTreeError(f'frame {child!r} already has parent {old!r}; a frame has one '
                                     f'parent (cannot add {parent!r})')
            a = parent
            while a in self._edges:
                a = self._edges[a].parent
                if a == child:
                    raise FrameTreeError(f'adding {child!r} -> {parent!r} would close a cycle')
            if a == child:
                raise FrameTreeError(f'adding {child!r} -> {parent!r} would close a cycle')
            e = _Edge()
            e.parent = parent
            e.kind = 'dynamic' if dynamic else ('rate' if (w is not None or v is not None) else 'static')
            e.q, e.p, e.w, e.v, e.t_ref = q, p, w3, v3, int(t_ref_ns)
            e.hist = deque()
            e.keep_ns = self._keep_ns
            e.appends = 0
            self._edges[child] = e
            self._roots.discard(child)
            if parent not in self._edges:
                self._roots.add(parent)
            self._structure_changed()

    def replace_edge(self, child, parent, q=_IDENT, p=_ZERO, *, dynamic=False):
        """Replace the edge of ``child`` (which must have one) by a static or ``dynamic`` edge to
        ``parent``, re-parenting it with its subtree (TF's edge over the frames file's).
        FrameTreeError for bad values, an unknown child or a cycle; the tree is unchanged then."""
        self._check_name(parent, 'parent')
        q, p, _, _ = self._check_values(child, q, p, _ZERO, _ZERO)
        with self._lock:
            old = self._edges.get(child)
            if old is None:
                raise FrameTreeError(f'{child!r} has no edge to replace')
            a = parent
            while a != child and a in self._edges:
                a = self._edges[a].parent
            if a == child:
                raise FrameTreeError(f'replacing the edge of {child!r} by {parent!r} -> {child!r} would close a cycle')
            e = _Edge()
            e.parent, e.kind = parent, 'dynamic' if dynamic else 'static'
            e.q, e.p, e.w, e.v, e.t_ref = q, p, _ZERO, _ZERO, 0
            e.hist, e.keep_ns, e.appends = deque(), self._keep_ns, 0
            self._edges[child] = e
            if parent not in self._edges:
                self._roots.add(parent)
            self._structure_changed()

    def update_static(self, child, q, p=_ZERO):
        """New values for the static edge ``child`` (a /tf_static message repeated with other
        numbers); FrameTreeError for bad values or an edge that is not static."""
        q, p, _, _ = self._check_values(child, q, p, _ZERO, _ZERO)
        with self._lock:
            e = self._edges.get(child)
            if e is None or e.kind != 'static':
                raise FrameTreeError(f'{child!r} is not a static frame of this tree')
            e.q, e.p = q, p
            self._structure_changed()

    def edge(self, child):
        """(parent, kind, q, p) of the edge ``child`` -> its parent (kind: static, rate,
        dynamic), or None when ``child`` has no parent here."""
        with self._lock:
            e = self._edges.get(child)
            return None if e is None else (e.parent, e.kind, e.q, e.p)

    def _structure_changed(self):
        # every cache that depends on the edges (call with the lock held)
        self._paths.clear()
        self._static_cache.clear()
        self._plans.clear()
        self.version += 1

    def set_dynamic(self, child, stamp_ns, q, p=_ZERO, w=_ZERO, v=_ZERO):
        """Append a stamped sample to a dynamic edge (kept ``history_s``; out-of-order refused).

        Fast path: plain tuples, checked for finiteness and unit norm.
        """
        e = self._edges.get(child)
        if e is None or e.kind != 'dynamic':
            raise FrameLookupError(f'{child!r} is not a dynamic frame of this tree')
        qw, qx, qy, qz = q
        n2 = qw * qw + qx * qx + qy * qy + qz * qz
        s = p[0] + p[1] + p[2] + w[0] + w[1] + w[2] + v[0] + v[1] + v[2]
        if s - s != 0.0 or not abs(n2 - 1.0) <= 2e-3:      # NaN/inf anywhere, or far from unit
            q, p, w, v = self._check_values(child, q, p, w, v)
        elif n2 != 1.0:
            k = 1.0 / math.sqrt(n2)
            q = (qw * k, qx * k, qy * k, qz * k)
        # One writer per dynamic edge (the integrator): the append itself needs no lock
        # (deque.append is atomic and shifts no index); trimming, which does, takes it.
        h = e.hist
        if h and stamp_ns <= h[-1][0]:
            if stamp_ns == h[-1][0]:
                h[-1] = (stamp_ns, q, p, w, v)
                return
            raise ExtrapolationError(f'{child!r}: sample at {stamp_ns} ns is older than the '
                                     f'newest ({h[-1][0]} ns); clear_history() first after a time jump')
        h.append((stamp_ns, q, p, w, v))
        e.appends += 1
        if e.appends & 31 == 0 and stamp_ns - h[0][0] > e.keep_ns:
            with self._lock:
                while stamp_ns - h[0][0] > e.keep_ns:
                    h.popleft()

    def clear_history(self, child=None):
        """Drop the samples of one dynamic edge (or all), e.g. after a time jump."""
        with self._lock:
            for name, e in self._edges.items():
                if e.kind == 'dynamic' and (child is None or name == child):
                    e.hist.clear()

    # -- queries -------------------------------------------------------------------------

    def frames(self):
        """Every frame name, sorted."""
        with self._lock:
            return self._frames()

    def _frames(self):
        return sorted(set(self._edges) | self._roots)

    def parent(self, frame):
        """The parent of ``frame`` ('' for a root); FrameLookupError if unknown."""
        with self._lock:
            if frame in self._edges:
                return self._edges[frame].parent
            if frame in self._roots:
                return ''
        raise self._unknown(frame)

    def roots(self):
        """The frames that have no parent, sorted."""
        with self._lock:
            return sorted(self._roots)

    def has_frame(self, frame):
        """True if the frame is in the tree."""
        return frame in self._edges or frame in self._roots

    def _unknown(self, frame):
        if not isinstance(frame, str) or not frame:
            return FrameLookupError('frame name is empty')
        return FrameLookupError(f'frame {frame!r} does not exist; known frames: '
                                f'{", ".join(self._frames())}')

    def _path(self, target, source):
        key = (target, source)
        path = self._paths.get(key)
        if path is not None:
            return path
        for f in (target, source):
            if f not in self._edges and f not in self._roots:
                raise self._unknown(f)
        up_s = [source]
        while up_s[-1] in self._edges:
            up_s.append(self._edges[up_s[-1]].parent)
        up_t = [target]
        seen = {f: i for i, f in enumerate(up_s)}
        while up_t[-1] not in seen and up_t[-1] in self._edges:
            up_t.append(self._edges[up_t[-1]].parent)
        if up_t[-1] not in seen:
            raise ConnectivityError(f'frames {target!r} and {source!r} are not connected: their '
                                    f'roots are {up_t[-1]!r} and {up_s[-1]!r}')
        lca = up_t[-1]
        up_t, up_s = tuple(up_t[:-1]), tuple(up_s[:seen[lca]])
        path = (up_t, up_s, lca, self._segments(up_t), self._segments(up_s))
        self._paths[key] = path
        return path

    def _segments(self, chain):
        """The chain (child names, bottom up) with each run of static edges pre-composed."""
        segs, run = [], None
        for f in chain:
            e = self._edges[f]
            if e.kind == 'static':
                m = e.motion_at(0, f)
                run = m if run is None else m.then(run)
                continue
            if run is not None:
                segs.append(run)
                run = None
            segs.append(f)
        if run is not None:
            segs.append(run)
        return tuple(segs)

    def is_static(self, target, source):
        """True when every edge between the two frames is static (the result never changes
        until the tree does); raises like ``lookup`` for unknown or unconnected frames."""
        with self._lock:
            up_t, up_s, _, _, _ = self._path(target, source)
            return all(self._edges[f].kind == 'static' for f in up_t + up_s)

    def moving_edges(self, target, source):
        """The child frames of the dynamic edges between the two frames (() for a static path);
        raises like ``lookup`` for unknown or unconnected frames."""
        with self._lock:
            up_t, up_s, _, _, _ = self._path(target, source)
            return tuple(f for f in up_t + up_s if self._edges[f].kind == 'dynamic')

    def lookup(self, target, source, stamp_ns=0):
        """``M_target_source`` (pose and velocity of source in target) at ``stamp_ns``.

        Raises FrameLookupError, ConnectivityError or ExtrapolationError.
        """
        return self._query(target, source, stamp_ns, 3, _ZERO, _ZERO)

    def latest_stamp(self, target, source):
        """The stamp a lookup at 0 (the latest) uses for this pair: the newest sample of its
        moving edge (the oldest of the newest ones with several), 0 for a static path."""
        with self._lock:
            up_t, up_s, _, _, _ = self._path(target, source)
            dyn = [self._edges[f] for f in up_t + up_s if self._edges[f].kind == 'dynamic']
            return min((e.hist[-1][0] for e in dyn if e.hist), default=0)

    def transform_point(self, target, source, p_source, stamp_ns=0):
        """A position in source -> target coordinates (rotation and translation)."""
        return self._query(target, source, stamp_ns, 1, p_source, _ZERO)

    def transform_vector(self, target, source, v_source, stamp_ns=0):
        """A free vector in source -> target coordinates (rotation only)."""
        return self._query(target, source, stamp_ns, 0, v_source, _ZERO)

    def transform_velocity(self, target, source, v_source, p_source, stamp_ns=0):
        """Velocity of a point (seen from source, in source) -> seen from target, in target."""
        return self._query(target, source, stamp_ns, 2, v_source, p_source)

    def _query(self, target, source, stamp_ns, kind, vec, pt):
        # kind 0 vector, 1 point, 2 velocity (of vec at pt), 3 the Motion itself
        with self._lock:
            key = (target, source)
            m = self._static_cache.get(key)
            if m is None:
                plan = self._plans.get(key, False)
                if plan is False:
                    plan = self._plans[key] = self._make_plan(target, source)
                if plan is not None:
                    name, inv, consts = plan
                    e = self._edges[name]
                    s = e.sample_at(stamp_ns, name)
                    r = _APPLY(consts, s, inv, kind, vec, pt)
                    return Motion(r[0], r[1], r[2], r[3], s[0]) if kind == 3 else r
                m = self._general(target, source, stamp_ns)
        if kind == 0:
            return m.vector(vec)
        if kind == 1:
            return m.point(vec)
        if kind == 2:
            return m.velocity(vec, pt)
        return m

    def _general(self, target, source, stamp_ns):
        up_t, up_s, _, seg_t, seg_s = self._path(target, source)
        edges = self._edges
        dyn = [edges[f] for f in up_t + up_s if edges[f].kind == 'dynamic']
        if stamp_ns == 0 and dyn:
            for e in dyn:
                if not e.hist:
                    break
            else:
                stamp_ns = min(e.hist[-1][0] for e in dyn)
        t = stamp_ns
        m_s = Motion()
        for s in seg_s:                         # source up to the common ancestor
            m_s = (edges[s].motion_at(t, s) if type(s) is str else s).then(m_s)
        m_t = Motion()
        for s in seg_t:
            m_t = (edges[s].motion_at(t, s) if type(s) is str else s).then(m_t)
        out = m_t.inverse().then(m_s)
        out.stamp_ns = t
        if not dyn and all(edges[f].kind == 'static' for f in up_t + up_s):
            self._static_cache[(target, source)] = out
        return out

    def _make_plan(self, target, source):
        """For a path with exactly one non-static edge: (name, invert, consts) with
        M_target_source = L o D o R (D the edge's motion, inverted when it is on the target
        side; L and R static, flattened into ``consts`` for ``_frame_apply``), else None."""
        up_t, up_s, _, _, _ = self._path(target, source)
        edges = self._edges
        moving = [f for f in up_t + up_s if edges[f].kind != 'static']
        if len(moving) != 1:
            return None
        name = moving[0]

        def chain(names):                       # M of the top of the run in its bottom, static
            m = Motion()
            for f in reversed(names):
                m = m.then(edges[f].motion_at(0, f))
            return m
        if name in up_s:
            i = up_s.index(name)
            L = chain(up_t).inverse().then(chain(up_s[i + 1:]))
            R = chain(up_s[:i])
            invert = False
        else:
            i = up_t.index(name)
            L = chain(up_t[:i]).inverse()
            R = chain(up_t[i + 1:]).inverse().then(chain(up_s))
            invert = True
        ML, MR = _matrix(L.q), _matrix(R.q)
        consts = L.q + R.q + L.p + R.p + ML[0] + ML[1] + ML[2] + MR[0] + MR[1] + MR[2]
        return (name, invert, tuple(float(x) for x in consts))

    # -- introspection --------------------------------------------------------------------

    def as_dict(self):
        """``{child: {parent, kind, quaternion_wxyz, translation, ...}}`` (like tf2's YAML)."""
        with self._lock:
            out = {}
            for child, e in sorted(self._edges.items()):
                d = {'parent': e.parent, 'kind': e.kind}
                if e.kind == 'dynamic' and e.hist:
                    n = len(e.hist)
                    s = e.hist[n - 1]
                    lo = _first_within(e.hist, n, s[0] - e.keep_ns)
                    d.update(quaternion_wxyz=list(s[1]), translation=list(s[2]),
                             angular_velocity=list(s[3]), velocity=list(s[4]),
                             most_recent_stamp_ns=s[0], oldest_stamp_ns=e.hist[lo][0],
                             samples=n - lo)
                else:
                    d.update(quaternion_wxyz=list(e.q), translation=list(e.p))
                    if e.kind == 'rate':
                        d.update(angular_velocity=list(e.w), velocity=list(e.v), t_ref_ns=e.t_ref)
                out[child] = d
            return out

    def as_yaml(self):
        """The tree as YAML text (frames sorted)."""
        import yaml
        # libyaml's emitter where PyYAML has it: 10 000 TF frames take 0.6 s instead of 10 s
        dumper = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
        return yaml.dump(self.as_dict(), Dumper=dumper, sort_keys=True, default_flow_style=None)

    def text_tree(self):
        """A drawing of the tree, one frame a line, children indented under their parent."""
        with self._lock:
            kids = {}
            for c, e in self._edges.items():
                kids.setdefault(e.parent, []).append(c)
            lines = []

            def walk(f, prefix, last, top):
                kind = self._edges[f].kind if f in self._edges else 'root'
                lines.append(('' if top else prefix + ('`-- ' if last else '|-- ')) + f'{f} ({kind})')
                ch = sorted(kids.get(f, []))
                for i, c in enumerate(ch):
                    walk(c, '' if top else prefix + ('    ' if last else '|   '), i == len(ch) - 1, False)
            for r in sorted(self._roots):
                walk(r, '', True, True)
            return '\n'.join(lines)

    def draw_png(self, path):
        """Write a picture of the tree (frames as boxes, edges labelled by kind) to ``path``."""
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        with self._lock:
            kids = {}
            for c, e in self._edges.items():
                kids.setdefault(e.parent, []).append(c)
            pos, x = {}, [0]

            def place(f, depth):
                ch = sorted(kids.get(f, []))
                for c in ch:
                    place(c, depth + 1)
                if ch:
                    pos[f] = (sum(pos[c][0] for c in ch) / len(ch), -depth)
                else:
                    pos[f] = (x[0], -depth)
                    x[0] += 1
            for r in sorted(self._roots):
                place(r, 0)
            fig, ax = plt.subplots(figsize=(max(4, x[0] * 1.6), 1.5 + 1.2 * (1 - min(p[1] for p in pos.values()))))
            for c, e in self._edges.items():
                (x0, y0), (x1, y1) = pos[e.parent], pos[c]
                ax.annotate('', xy=(x1, y1 + 0.15), xytext=(x0, y0 - 0.15),
                            arrowprops={'arrowstyle': '->', 'color': '0.4'})
                ax.text((x0 + x1) / 2, (y0 + y1) / 2, e.kind, fontsize=7, color='0.3', ha='center')
            for f, (px, py) in pos.items():
                ax.text(px, py, f, ha='center', va='center', fontsize=9,
                        bbox={'boxstyle': 'round', 'fc': '#dde8f5', 'ec': '#2a5d9f'})
            ax.set_xlim(-0.8, x[0] - 0.2)
            ax.set_ylim(min(p[1] for p in pos.values()) - 0.6, 0.6)
            ax.axis('off')
            ax.set_title('frames_kin frame tree (arrows: parent -> child)')
            fig.tight_layout()
            fig.savefig(path, dpi=110)
            plt.close(fig)
