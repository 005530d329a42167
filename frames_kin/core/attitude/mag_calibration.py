# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Hard- and soft-iron calibration of a magnetometer from fields at varied attitudes (numpy only).

Model, in the magnetometer message's own frame: ``m_raw = D m_true + h`` (``h`` hard iron,
tesla; ``D`` soft iron), corrected by ``m_cal = S (m_raw - h)``. The raw fields lie on an
ellipsoid; ``fit`` finds it by least squares on the general quadric and returns ``h`` (its
centre) and ``S``, the symmetric square root that maps it onto a sphere whose radius is the mean
norm of the centred raw fields (so the calibrated field keeps the raw data's scale: the heading
does not depend on it, and ``mag_norm_threshold`` is relative). Any rotation ``Q S`` maps the
ellipsoid onto the sphere as well; the fields alone cannot tell them apart, so ``S`` is kept
symmetric (no rotation added: the magnetometer's axes stay the message's).

``coverage`` says whether the fields span enough directions for the fit to mean anything; the
thresholds are ``MIN_CELLS_SHARE`` and ``MIN_EIGEN_RATIO`` (docs/aiding.md).
"""
import math
from typing import NamedTuple

import numpy as np

from ..errors import FramesKinError

__all__ = ['apply', 'CalibrationError', 'cell_centres', 'correct', 'correct_field', 'correct_fields', 'coverage',
           'Coverage', 'fibonacci_directions', 'fit', 'Fit', 'from_params', 'MAX_AXIS_RATIO', 'MIN_CELLS_SHARE',
           'MIN_EIGEN_RATIO', 'MIN_SAMPLES']

#: Fewest valid fields the fit takes (nine unknowns, and noise to average).
MIN_SAMPLES = 100
#: Least share of the 20 direction cells (icosahedral faces) that must hold samples: half the
#: sphere, since a fit on a cap extrapolates the ellipsoid's far side.
MIN_CELLS_SHARE = 0.5
#: Least ratio of the smallest to the largest eigenvalue of the directions' covariance: a turn
#: about one axis leaves the directions on a cone (ratio near 0), a full sphere gives 1.
MIN_EIGEN_RATIO = 0.1
#: A cell counts as covered with at least this share of the samples (one stray sample does not).
CELL_MIN_SHARE = 0.002
#: Direction cells (a Fibonacci lattice, about 6 deg each) whose sample counts weight the fit,
#: and the reweighting passes.
WEIGHT_CELLS = 1000
WEIGHT_ITERATIONS = 2
#: Largest ratio of the ellipsoid's longest to shortest axis: real soft iron distorts by tens of
#: per cent; a far longer ellipsoid is the fit closing a ring or a cap of fields (too few directions).
MAX_AXIS_RATIO = 3.0


class CalibrationError(FramesKinError):
    """The fields do not determine a calibration (too few, too few directions, not an ellipsoid)."""


class Coverage(NamedTuple):
    """Directions of the calibrated fields: ``cells`` covered of ``n_cells``, ``share`` of them,
    ``eigen_ratio`` (smallest / largest eigenvalue of the directions' covariance)."""

    cells: int
    n_cells: int
    share: float
    eigen_ratio: float


class Fit(NamedTuple):
    """``hard_iron`` (3,) tesla, ``soft_iron`` (3, 3) symmetric, ``radius`` (tesla) of the sphere,
    ``residual`` RMS of |m_cal| relative to its mean (1), ``coverage``, ``n`` fields used."""

    hard_iron: np.ndarray
    soft_iron: np.ndarray
    radius: float
    residual: float
    coverage: Coverage
    n: int


def from_params(p):
    """``(h, S)`` of the node's ``mag_hard_iron`` (tesla) and ``mag_soft_iron`` (row-major) as
    tuples, or None at their defaults (zeros, identity): then no field is touched, bit for bit."""
    h, s = tuple(p['mag_hard_iron']), tuple(p['mag_soft_iron'])
    if h == (0.0, 0.0, 0.0) and s == (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0):
        return None
    return h, s


def correct(cal, x, y, z):
    """``S (m - h)`` of one field (floats: the node) or of columns (arrays: the replay), in the
    magnetometer message's own frame, before the mounting rotation: the same operations in the
    same order in both forms, so that they agree to the last bit. ``cal``: ``from_params``."""
    h, s = cal
    dx, dy, dz = x - h[0], y - h[1], z - h[2]
    return (s[0] * dx + s[1] * dy + s[2] * dz,
            s[3] * dx + s[4] * dy + s[5] * dz,
            s[6] * dx + s[7] * dy + s[8] * dz)


def correct_field(cal, field):
    """One field (x, y, z) floats through ``correct``; an all-zero field stays zero, so that the
    filter still counts it as ``mag_invalid`` (the node's form of ``correct_fields``)."""
    return correct(cal, field[0], field[1], field[2]) if any(field) else field


def correct_fields(cal, fields):
    """(M, 3) fields through ``correct``, the rows that are all zero left as they are (the
    replay's form of ``correct_field``); a new array."""
    fields = np.array(fields, dtype=float)
    nz = np.any(fields != 0.0, axis=1)
    fields[nz] = np.stack(correct(cal, fields[nz, 0], fields[nz, 1], fields[nz, 2]), axis=1)
    return fields


def apply(hard_iron, soft_iron, fields):
    """``correct`` of (N, 3) fields (tesla, the message's frame) with ``h`` (3,) and ``S`` (3, 3)."""
    f = np.asarray(fields, dtype=float)
    cal = (tuple(np.ravel(hard_iron)), tuple(np.ravel(soft_iron)))
    return np.stack(correct(cal, f[:, 0], f[:, 1], f[:, 2]), axis=1)


def cell_centres():
    """(20, 3) unit vectors: the face centres of an icosahedron (a dodecahedron's vertices), the
    centres of 20 equal cells of the sphere."""
    phi = (1.0 + math.sqrt(5.0)) / 2.0
    v = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    for a in (-1 / phi, 1 / phi):
        for b in (-phi, phi):
            v += [(0.0, a, b), (a, b, 0.0), (b, 0.0, a)]
    v = np.array(v, dtype=float)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def coverage(directions):
    """``Coverage`` of (N, 3) directions (any length, N > 0): cells by nearest centre."""
    u = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    c = cell_centres()
    counts = np.bincount(np.argmax(u @ c.T, axis=1), minlength=len(c))
    cells = int(np.count_nonzero(counts >= max(1, CELL_MIN_SHARE * len(u))))
    ev = np.linalg.eigvalsh(np.cov(u.T))
    return Coverage(cells, len(c), cells / len(c), float(max(ev[0], 0.0) / ev[2]) if ev[2] > 0 else 0.0)


def _cov_text(cov):
    return (f'{cov.cells} of {cov.n_cells} direction cells, at least {math.ceil(MIN_CELLS_SHARE * cov.n_cells)} '
            f'needed; eigenvalue ratio {cov.eigen_ratio:.3f}, at least {MIN_EIGEN_RATIO:g}')


def fibonacci_directions(n):
    """(n, 3) unit vectors spread evenly over the sphere (a Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    polar, azimuth = np.arccos(1.0 - 2.0 * i / n), math.pi * (1.0 + math.sqrt(5.0)) * i
    return np.column_stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)])


def _quadric(u, weights):
    # u^T A u + 2 v^T u = 1 by weighted linear least squares: (A, v)
    x, y, z = u.T
    design = np.column_stack([x * x, y * y, z * z, 2 * y * z, 2 * x * z, 2 * x * y, 2 * x, 2 * y, 2 * z])
    sw = np.sqrt(weights)
    th, *_ = np.linalg.lstsq(design * sw[:, None], sw, rcond=None)
    a = np.array([[th[0], th[5], th[4]], [th[5], th[1], th[3]], [th[4], th[3], th[2]]])
    return a, th[6:9]


def _ellipsoid(u):
    # (centre, A/k) of (u - c)^T (A/k) (u - c) = 1. Each sample is weighted by 1 / the samples in
    # its direction cell about the current centre, so that a long rest or a slow part of the
    # motion (many samples at one attitude) does not outweigh the rest of the sphere
    cells = fibonacci_directions(WEIGHT_CELLS)
    centre, weights = None, np.ones(len(u))
    for _ in range(WEIGHT_ITERATIONS + 1):
        a, v = _quadric(u, weights)
        try:
            centre = -np.linalg.solve(a, v)
        except np.linalg.LinAlgError:
            raise CalibrationError('the fields fit no ellipsoid (a degenerate quadric): they cover too few '
                                   'directions') from None
        k = 1.0 + centre @ a @ centre
        q = a / k
        if not (math.isfinite(k) and np.all(np.linalg.eigvalsh(q) > 0.0)):
            raise CalibrationError('the fields fit no ellipsoid (the quadric is not closed): they cover too few '
                                   'directions; turn the sensor through more attitudes, not only about one axis')
        cell = np.argmax((u - centre) @ cells.T, axis=1)
        weights = 1.0 / np.bincount(cell, minlength=len(cells))[cell]
    return centre, q


def fit(fields):
    """``Fit`` of (N, 3) fields (tesla, in the message's frame; non-finite and zero rows left
    out). CalibrationError, saying why, when they cannot be fitted or cover too few directions."""
    m = np.asarray(fields, dtype=float)
    m = m[np.all(np.isfinite(m), axis=1) & np.any(m != 0.0, axis=1)]
    if len(m) < MIN_SAMPLES:
        raise CalibrationError(f'{len(m)} valid fields: at least {MIN_SAMPLES} are needed')
    # scaled to about 1 (tesla squared is 1e-9: the design matrix would be ill-conditioned)
    scale = float(np.median(np.linalg.norm(m, axis=1)))
    u = m / scale
    centre, q = _ellipsoid(u)
    w, vec = np.linalg.eigh(q)
    h = centre * scale
    radius = float(np.mean(np.linalg.norm(m - h, axis=1)))
    # symmetric square root of A/k (in units of 1/scale), times the radius
    s = (vec * np.sqrt(w)) @ vec.T * (radius / scale)
    s = 0.5 * (s + s.T)                 # symmetric to the last bit
    cal = apply(h, s, m)
    norm = np.linalg.norm(cal, axis=1)
    # directions about the centre, before the soft iron (which a degenerate fit makes extreme)
    cov = coverage(m - h)
    ratio = math.sqrt(w[-1] / w[0])
    if ratio > MAX_AXIS_RATIO:
        raise CalibrationError(f'the fitted ellipsoid has axes {ratio:.1f} to 1 (at most {MAX_AXIS_RATIO:g} from '
                               f'soft iron): the fields cover too few directions to fit it ({_cov_text(cov)})')
    if cov.share < MIN_CELLS_SHARE or cov.eigen_ratio < MIN_EIGEN_RATIO:
        raise CalibrationError(
            f'the fields cover too few directions ({_cov_text(cov)}): turn the sensor through more attitudes, '
            'not only about one axis')
    return Fit(h, s, radius, float(np.sqrt(np.mean((norm / norm.mean() - 1.0) ** 2))), cov, len(m))
