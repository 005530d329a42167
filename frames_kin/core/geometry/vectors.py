# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Vectors with frames (seed 000, "Vetores e matrizes"): all operands in one frame's coordinates.

Scalar paths take and return tuples; arrays of shape (3,) or (N, 3) take the numpy path.
"""
import math

import numpy as np

from .checks import check_array, check_vector, scalar_vector
from ..errors import InvalidInputError

__all__ = ['angle_between_vectors', 'cross', 'cross_tuple', 'dot', 'norm', 'normalize', 'project', 'reject',
           'scalar_triple_product', 'skew', 'triple_product', 'unskew']


def _s(a):
    return type(a) is tuple or type(a) is list


def dot(u, v):
    """``u . v``."""
    if _s(u) and _s(v):
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    return np.sum(check_vector(u, 'dot', 'u') * check_vector(v, 'dot', 'v'), axis=-1)


def cross_tuple(u, v):
    """``u x v`` of two 3-sequences as a tuple, no checks (every scalar cross product)."""
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def cross(u, v):
    """``u x v`` (right-handed)."""
    if _s(u) and _s(v):
        return cross_tuple(u, v)
    return np.cross(check_vector(u, 'cross', 'u'), check_vector(v, 'cross', 'v'))


def norm(u):
    """Euclidean length ``|u|`` (overflow-safe)."""
    if _s(u):
        return math.hypot(*scalar_vector(u, 'norm', 'u'))
    return np.linalg.norm(check_vector(u, 'norm', 'u'), axis=-1)


def normalize(u):
    """Unit vector ``u / |u|``; raises for a zero vector."""
    if _s(u):
        x, y, z = scalar_vector(u, 'normalize', 'u')
        n = math.hypot(x, y, z)
        if n == 0.0:
            raise InvalidInputError('normalize: the zero vector has no direction')
        return (x / n, y / n, z / n)
    u = check_vector(u, 'normalize', 'u')
    n = np.linalg.norm(u, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise InvalidInputError('normalize: the zero vector has no direction')
    return u / n


def angle_between_vectors(u, v):
    """Angle (rad, [0, pi]) between two vectors: ``atan2(|u x v|, u . v)`` (exact at 0 and pi)."""
    if _s(u) and _s(v):
        c = cross(scalar_vector(u, 'angle_between_vectors', 'u'),
                  scalar_vector(v, 'angle_between_vectors', 'v'))
        return math.atan2(math.hypot(*c), dot(u, v))
    u = check_vector(u, 'angle_between_vectors', 'u')
    v = check_vector(v, 'angle_between_vectors', 'v')
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def project(u, v):
    """Projection of u on v: ``v_hat (u . v_hat)``."""
    vh = normalize(v)
    if _s(u) and _s(v):
        d = dot(u, vh)
        return (vh[0] * d, vh[1] * d, vh[2] * d)
    return vh * np.sum(check_vector(u, 'project', 'u') * vh, axis=-1, keepdims=True)


def reject(u, v):
    """Rejection of u by v: ``u - proj_v(u)`` (the part of u normal to v)."""
    p = project(u, v)
    if _s(u) and _s(v):
        return (u[0] - p[0], u[1] - p[1], u[2] - p[2])
    return check_vector(u, 'reject', 'u') - p


def triple_product(u, v, w):
    """Vector triple product ``u x (v x w) = (u . w) v - (u . v) w`` (seed 000)."""
    if _s(u) and _s(v) and _s(w):
        a = dot(u, w)
        b = dot(u, v)
        return (a * v[0] - b * w[0], a * v[1] - b * w[1], a * v[2] - b * w[2])
    u, v, w = (check_vector(x, 'triple_product', n) for x, n in ((u, 'u'), (v, 'v'), (w, 'w')))
    return np.sum(u * w, -1)[..., None] * v - np.sum(u * v, -1)[..., None] * w


def scalar_triple_product(u, v, w):
    """``u . (v x w)``: the signed volume spanned by u, v, w."""
    return dot(u, cross(v, w))


def skew(u):
    """Skew-symmetric matrix ``~u`` with ``~u @ v = u x v``."""
    if _s(u):
        x, y, z = scalar_vector(u, 'skew', 'u')
        return ((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0))
    u = check_vector(u, 'skew', 'u')
    out = np.zeros(u.shape[:-1] + (3, 3))
    out[..., 0, 1] = -u[..., 2]
    out[..., 0, 2] = u[..., 1]
    out[..., 1, 0] = u[..., 2]
    out[..., 1, 2] = -u[..., 0]
    out[..., 2, 0] = -u[..., 1]
    out[..., 2, 1] = u[..., 0]
    return out


def unskew(S, tolerance=1e-9):
    """Inverse of ``skew``: the vector of a skew-symmetric matrix (raises if S is not)."""
    S = check_array(S, (3, 3), 'unskew', 'S')
    asym = np.abs(S + np.swapaxes(S, -1, -2)).max()
    if asym > tolerance * max(1.0, np.abs(S).max()):
        raise InvalidInputError(f'unskew: S is not skew-symmetric (max|S + S^T| = {asym:.3g})')
    v = 0.5 * np.stack([S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0],
                        S[..., 1, 0] - S[..., 0, 1]], axis=-1)
    return tuple(float(c) for c in v) if v.ndim == 1 else v
