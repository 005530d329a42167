# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Build a ``FrameTree`` from ``config/frames.yaml`` (schema documented in that file).

Every error is a ``ConfigError`` naming the entry (``frames[3] 'imu_link'``) and the field.
"""
import math

from .frame_tree import FrameTree
from ..errors import ConfigError, FramesKinError, InvalidInputError
from ..geometry.earth import ecef_from_geodetic, R_ecef_ned_quaternion
from ..geometry.euler import quaternion_from_euler
from ..geometry.kinematics import EARTH_RATE

__all__ = ['load_frames', 'tree_from_config']


def load_frames(path, history_s=10.0):
    """Read a frames YAML file into a new ``FrameTree``."""
    import yaml
    from ..yamlio import safe_load
    try:
        with open(path, encoding='utf-8') as f:
            data = safe_load(f)
    except OSError as exc:
        raise ConfigError(f'frames file {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ConfigError(f'frames file {path}: not valid YAML: {exc}') from None
    return tree_from_config(data, history_s=history_s, source=str(path))


def _vec(entry, key, n, where, default):
    v = entry.get(key, default)
    try:
        out = tuple(float(x) for x in v)
    except (TypeError, ValueError):
        raise ConfigError(f'{where}: {key} must be a list of {n} numbers, got {v!r}') from None
    if len(out) != n or not all(math.isfinite(x) for x in out):
        raise ConfigError(f'{where}: {key} must be {n} finite numbers, got {v!r}')
    return out


def _rotation(entry, where):
    rot = entry.get('rotation')
    if rot is None:
        return (1.0, 0.0, 0.0, 0.0)
    if not isinstance(rot, dict) or len(rot.keys() & {'quaternion', 'euler_deg'}) != 1:
        raise ConfigError(f'{where}: rotation must hold exactly one of quaternion [w, x, y, z] '
                          'or euler_deg [a1, a2, a3] (with sequence, extrinsic)')
    if 'quaternion' in rot:
        return _vec(rot, 'quaternion', 4, where, None)
    angles = _vec(rot, 'euler_deg', 3, where, None)
    try:
        return quaternion_from_euler([math.radians(a) for a in angles], rot.get('sequence', 'ZYX'),
                                     extrinsic=bool(rot.get('extrinsic', False)))
    except InvalidInputError as exc:
        raise ConfigError(f'{where}: {exc}') from None


def tree_from_config(data, history_s=10.0, source='frames config'):
    """A ``FrameTree`` from the parsed YAML mapping.

    The tree must have exactly one root, or exactly the roots listed under ``roots``: a
    parent name that no entry defines (a typo) is refused, with the closest frame names.
    """
    if not isinstance(data, dict) or not isinstance(data.get('frames'), list):
        raise ConfigError(f'{source}: expected a mapping with a list under "frames"')
    unknown = set(data) - {'frames', 'earth', 'roots'}
    if unknown:
        raise ConfigError(f'{source}: unknown top-level keys {sorted(unknown)} (expected frames, '
                          'earth, roots)')
    tree = FrameTree(history_s=history_s)
    for i, entry in enumerate(data['frames']):
        name = entry.get('name') if isinstance(entry, dict) else None
        where = f'{source}: frames[{i}] {name!r}'
        if not isinstance(entry, dict):
            raise ConfigError(f'{where}: each frame must be a mapping')
        unknown = set(entry) - {'name', 'parent', 'translation', 'rotation', 'angular_velocity',
                                'velocity', 'dynamic', 'doc'}
        if unknown:
            raise ConfigError(f'{where}: unknown keys {sorted(unknown)}')
        q = _rotation(entry, where)
        p = _vec(entry, 'translation', 3, where, (0.0, 0.0, 0.0))
        w = _vec(entry, 'angular_velocity', 3, where, None) if 'angular_velocity' in entry else None
        v = _vec(entry, 'velocity', 3, where, None) if 'velocity' in entry else None
        try:
            tree.add_frame(name, entry.get('parent'), q, p, w=w, v=v,
                           dynamic=bool(entry.get('dynamic', False)))
        except FramesKinError as exc:
            raise ConfigError(f'{where}: {exc}') from None
    earth = data.get('earth')
    if earth:
        _add_earth(tree, earth, source)
    _check_roots(tree, data, source)
    return tree


def _check_roots(tree, data, source):
    roots = tree.roots()
    allowed = data.get('roots')
    if allowed is not None:
        if not (isinstance(allowed, list) and all(isinstance(r, str) for r in allowed)):
            raise ConfigError(f'{source}: roots must be a list of frame names, got {allowed!r}')
        if set(roots) != set(allowed):
            raise ConfigError(f'{source}: the tree has roots {roots}, but roots lists {sorted(allowed)}')
        return
    if len(roots) <= 1:
        return
    import difflib
    named = [e.get('name') for e in data['frames'] if isinstance(e, dict)]
    lines = []
    for r in roots:
        kids = [e.get('name') for e in data['frames'] if isinstance(e, dict) and e.get('parent') == r]
        close = difflib.get_close_matches(r, [n for n in named if isinstance(n, str) and n != r], n=1)
        lines.append(f'{r!r} (parent of {", ".join(map(repr, kids)) or "the Earth frames"}'
                     + (f'; did you mean {close[0]!r}?)' if close else ')'))
    raise ConfigError(f'{source}: a frames file has one root, this one has {len(roots)}: '
                      + ', '.join(lines) + '. A parent must be defined as a frame; list the '
                      'roots under "roots:" if several trees are intended')


def _add_earth(tree, earth, source):
    where = f'{source}: earth'
    lat = float(earth.get('latitude_deg', float('nan')))
    lon = float(earth.get('longitude_deg', float('nan')))
    alt = float(earth.get('altitude_m', 0.0))
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0 and math.isfinite(alt)):
        raise ConfigError(f'{where}: latitude_deg in [-90, 90], longitude_deg in [-180, 180] '
                          'and a finite altitude_m are required')
    world = earth.get('world_frame', 'ned')
    try:
        tree.add_frame(world, 'ecef', R_ecef_ned_quaternion(math.radians(lat), math.radians(lon)),
                       ecef_from_geodetic(math.radians(lat), math.radians(lon), alt))
        if earth.get('eci', True):
            # ECEF turns at the Earth rate about z relative to ECI; aligned at t = 0 ns.
            tree.add_frame('ecef', 'eci', w=(0.0, 0.0, EARTH_RATE), v=(0.0, 0.0, 0.0))
    except FramesKinError as exc:
        raise ConfigError(f'{where}: {exc}') from None
