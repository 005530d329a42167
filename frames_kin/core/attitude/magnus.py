# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Polynomial Magnus steps: the rotation over one sample interval from a window of gyro samples.

A window of samples defines a rate polynomial ``w(t)`` (rad/s, body axes) on the interval
``(t_{k-1}, t_k]``; a Magnus integrator on its values at Gauss-Legendre points gives the
rotation vector ``phi`` (rad) with ``q_k = q_{k-1} (x) exp(phi)`` for body rates
(``q' = 1/2 q (x) w``). Two sample models (``rate_model``):

- ``instantaneous``: sample j is the rate at its stamp; ``w`` interpolates the last ``k`` samples.
- ``average``: sample j is the mean rate over ``(t_{j-1}, t_j]`` (delta-angle IMUs, averaging
  MEMS); the accumulated angle ``theta`` interpolates the last ``k + 1`` stamps exactly and
  ``w = theta'``, so the step integrates every increment exactly and adds its coning terms.

``gauss = 2``: the 4th-order Magnus method on 2 Gauss points; ``gauss = 3``: the 6th-order one
on 3 (Blanes, Casas, Oteo, Ros, Phys. Rep. 470, 2009, sec. 5). With ``k`` equal to 4 or 6 the
methods are of order 4 or 6 for either model.

Conditioning: interpolation through unevenly spaced noisy samples amplifies the noise (two
samples stamped microseconds apart make the derivative estimates explode). A window is used
only if its shortest interval is at least ``SPACING_RATIO[k]`` times its longest; otherwise its
oldest sample is dropped and the check repeated, down to the last interval alone (linear
rate, or the exact increment under ``average``), whose weights are all positive. Quintic
windows need near-even spacing (a dropped sample falls back to the cubic): measured on noisy
streams, their noise gain grows fast with uneven spacing (docs/accuracy.md).

Plain floats and an operation order fixed for the compiled twin (``_integrator.c``): this is
the integrator's per-sample hot path.
"""
import math

__all__ = ['GAUSS_POINTS', 'SPACING_RATIO', 'window_size', 'step', 'usable_window']

#: Shortest over longest interval a window of k rate coefficients may have (k <= 4, k >= 5).
SPACING_RATIO = (0.25, 0.7)

_S3 = math.sqrt(3.0)
_S15 = math.sqrt(15.0)
#: Gauss-Legendre points on [0, 1] for 2 and 3 nodes.
GAUSS_POINTS = {2: (0.5 - _S3 / 6.0, 0.5 + _S3 / 6.0),
                3: (0.5 - _S15 / 10.0, 0.5, 0.5 + _S15 / 10.0)}
_K2 = _S3
_K3A = _S15 / 3.0
_K3B = 10.0 / 3.0


def window_size(k, average):
    """Nodes the window holds for a rate polynomial with ``k`` coefficients."""
    return k + 1 if average else k


def usable_window(hist, k, average):
    """The number of rate coefficients the end of ``hist`` supports (spacing rule above).

    ``hist``: nodes ``(t_s, wx, wy, wz)``, oldest first, at least 2. Returns a ``k'`` <= ``k``
    with ``window_size(k', average)`` <= len(hist); the minimum is 2 (``instantaneous``) or 1.
    """
    n = len(hist)
    lo = 1 if average else 2
    kk = min(k, n - 1 if average else n)
    while kk > lo:
        m = kk + 1 if average else kk
        t_new = hist[n - 1][0]
        d_min = d_max = t_new - hist[n - 2][0]
        for j in range(n - 2, n - m, -1):
            d = hist[j][0] - hist[j - 1][0]
            if d < d_min:
                d_min = d
            elif d > d_max:
                d_max = d
        if d_min >= SPACING_RATIO[kk >= 5] * d_max:
            return kk
        kk -= 1
    return lo


def step(hist, k, average, gauss, end=None):
    """Rotation vector (rad) over one interval of ``hist`` for a ``k``-coefficient window.

    ``hist``: nodes ``(t_s, wx, wy, wz)`` oldest first, holding at least
    ``window_size(k, average)`` nodes, of which the last ones form the window; ``end``: index
    of the node that ends the interval (default the last; the start-up re-integrates earlier
    ones); ``gauss``: 2 or 3 Gauss points (4th / 6th-order Magnus).
    """
    n = len(hist)
    e = n - 1 if end is None else end
    t0 = hist[e - 1][0]
    h = hist[e][0] - t0
    m = k + 1 if average else k
    # nodes newest first, in local time (origin at the interval start)
    y = [hist[n - 1 - j][0] - t0 for j in range(m)]
    # Newton coefficients (divided differences over y[0..j]) per axis
    if average:
        # theta[y_{j+1}, y_j] is sample n-1-j; theta(y_0) is not needed for the derivative
        cx = [0.0] + [hist[n - 1 - j][1] for j in range(k)]
        cy = [0.0] + [hist[n - 1 - j][2] for j in range(k)]
        cz = [0.0] + [hist[n - 1 - j][3] for j in range(k)]
        first = 2
    else:
        cx = [hist[n - 1 - j][1] for j in range(k)]
        cy = [hist[n - 1 - j][2] for j in range(k)]
        cz = [hist[n - 1 - j][3] for j in range(k)]
        first = 1
    for o in range(first, m):
        for j in range(m - 1, o - 1, -1):
            r = 1.0 / (y[j] - y[j - o])
            cx[j] = (cx[j] - cx[j - 1]) * r
            cy[j] = (cy[j] - cy[j - 1]) * r
            cz[j] = (cz[j] - cz[j - 1]) * r
    pts = []
    for c in GAUSS_POINTS[gauss]:
        x = c * h
        px, py, pz = cx[m - 1], cy[m - 1], cz[m - 1]
        if average:
            # d/dx of the Newton form (Horner with the derivative carried along)
            dx = dy = dz = 0.0
            for j in range(m - 2, -1, -1):
                u = x - y[j]
                dx = dx * u + px
                dy = dy * u + py
                dz = dz * u + pz
                if j:
                    px = px * u + cx[j]
                    py = py * u + cy[j]
                    pz = pz * u + cz[j]
            pts.append((dx, dy, dz))
        else:
            for j in range(m - 2, -1, -1):
                u = x - y[j]
                px = px * u + cx[j]
                py = py * u + cy[j]
                pz = pz * u + cz[j]
            pts.append((px, py, pz))
    if gauss == 2:
        return _magnus4(h, pts[0], pts[1])
    return _magnus6(h, pts[0], pts[1], pts[2])


def _magnus4(h, a, b):
    # phi = a1 + 1/12 a1 x a2 (body rates: every commutator [X, Y] of the matrix form is Y x X)
    hh = 0.5 * h
    a1x, a1y, a1z = hh * (a[0] + b[0]), hh * (a[1] + b[1]), hh * (a[2] + b[2])
    k = _K2 * h
    a2x, a2y, a2z = k * (b[0] - a[0]), k * (b[1] - a[1]), k * (b[2] - a[2])
    return (a1x + (a1y * a2z - a1z * a2y) / 12.0,
            a1y + (a1z * a2x - a1x * a2z) / 12.0,
            a1z + (a1x * a2y - a1y * a2x) / 12.0)


def _magnus6(h, a, b, c):
    # a1 = h w2, a2 = sqrt(15)/3 h (w3 - w1), a3 = 10/3 h (w3 - 2 w2 + w1);
    # C1 = a2 x a1, C2 = -1/60 (2 a3 + C1) x a1,
    # phi = a1 + a3/12 + 1/240 (a2 + C2) x (-20 a1 - a3 + C1)
    a1x, a1y, a1z = h * b[0], h * b[1], h * b[2]
    k = _K3A * h
    a2x, a2y, a2z = k * (c[0] - a[0]), k * (c[1] - a[1]), k * (c[2] - a[2])
    k = _K3B * h
    a3x = k * (c[0] - 2.0 * b[0] + a[0])
    a3y = k * (c[1] - 2.0 * b[1] + a[1])
    a3z = k * (c[2] - 2.0 * b[2] + a[2])
    c1x = a2y * a1z - a2z * a1y
    c1y = a2z * a1x - a2x * a1z
    c1z = a2x * a1y - a2y * a1x
    ux, uy, uz = 2.0 * a3x + c1x, 2.0 * a3y + c1y, 2.0 * a3z + c1z
    c2x = -(uy * a1z - uz * a1y) / 60.0
    c2y = -(uz * a1x - ux * a1z) / 60.0
    c2z = -(ux * a1y - uy * a1x) / 60.0
    px, py, pz = a2x + c2x, a2y + c2y, a2z + c2z
    qx, qy, qz = -20.0 * a1x - a3x + c1x, -20.0 * a1y - a3y + c1y, -20.0 * a1z - a3z + c1z
    return (a1x + a3x / 12.0 + (py * qz - pz * qy) / 240.0,
            a1y + a3y / 12.0 + (pz * qx - px * qz) / 240.0,
            a1z + a3z / 12.0 + (px * qy - py * qx) / 240.0)
