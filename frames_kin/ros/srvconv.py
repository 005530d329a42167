# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""transform_vector without message classes on the server side: the request is taken as a tuple
and a successful response sent from one (``_srvconv.c``).

rclpy finds a type's converters through the metaclass of the class it is given
(``_CREATE_ROS_MESSAGE``, ``_DESTROY_ROS_MESSAGE``, ``_CONVERT_TO_PY``, ``_CONVERT_FROM_PY``,
``_TYPE_SUPPORT``). ``fast_transform_vector()`` builds two such classes that keep the generated
C message functions of TransformVector but convert with ours. It uses them only where the
installed interface's type hashes (RIHS01, from its share/.../TransformVector.json) are those
the C layouts were written from, and where a request and a response through both converters
agree in every field. Without the compiled module, with ``FRAMES_KIN_PURE_PYTHON=1``, or when a check
fails, it returns None and the node uses the message classes; the answers are the same either way.
"""
import json
import os

from rclpy.serialization import deserialize_message, serialize_message
from rclpy.type_support import check_for_type_support

from ..core._native import PURE_PYTHON

_srvconv = None
if not PURE_PYTHON:
    try:
        from . import _srvconv
    except ImportError:               # built without a C compiler: the message classes serve
        _srvconv = None

__all__ = ['fast_transform_vector', 'FastTransformVector']

_KEEP = ('_CREATE_ROS_MESSAGE', '_DESTROY_ROS_MESSAGE', '_TYPE_SUPPORT')


class FastTransformVector:
    """The two classes: ``Request`` (pass it to take; a request comes as the tuple
    (source_frame, target_frame, kind, vx, vy, vz, px, py, pz, (sec, nanosec))) and ``Response``
    (a tuple (x, y, z, sec, nanosec) that rclpy sends as a successful response)."""

    def __init__(self, request, response):
        self.Request, self.Response = request, response


def _meta(name, real_type, convert_name, capsule):
    ns = {k: getattr(type(real_type), k) for k in _KEEP}
    ns[convert_name] = capsule
    return type(name, (type,), ns)


def _build(srv_type):
    to_py, from_py = _srvconv.capsules()
    req_meta = _meta('_FastRequestMeta', srv_type.Request, '_CONVERT_TO_PY', to_py)
    res_meta = _meta('_FastResponseMeta', srv_type.Response, '_CONVERT_FROM_PY', from_py)
    request = req_meta('TransformVectorRequestTuple', (), {})
    response = res_meta('TransformVectorResponseTuple', (tuple,), {'__slots__': ()})
    return FastTransformVector(request, response)


def _agrees(srv_type, fast):
    """Both directions through the generated converters and ours, with values that tell every
    field apart (and strings of other lengths, so the sizes are read where they are)."""
    real = srv_type.Request(source_frame='src_a', target_frame='target_bb', kind=2)
    real.vector.x, real.vector.y, real.vector.z = 1.25, -2.5, 3.75
    real.point.x, real.point.y, real.point.z = -4.125, 5.0625, -6.5
    real.stamp.sec, real.stamp.nanosec = -7, 123456789
    want = ('src_a', 'target_bb', 2, 1.25, -2.5, 3.75, -4.125, 5.0625, -6.5, (-7, 123456789))
    if deserialize_message(serialize_message(real), fast.Request) != want:
        return False
    got = deserialize_message(serialize_message(fast.Response((0.5, -1.5, 2.5, 2_000_000_000, 999_999_999))),
                              srv_type.Response)
    v = got.vector
    return (got.success is True and got.message == '' and got.error_code == 0 and (v.x, v.y, v.z) == (0.5, -1.5, 2.5)
            and (got.stamp.sec, got.stamp.nanosec) == (2_000_000_000, 999_999_999))


def installed_hashes(package='frames_kin_interfaces', name='TransformVector'):
    """The (request, response) RIHS01 type hashes of the installed service, or None."""
    from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    try:
        path = os.path.join(get_package_share_directory(package), 'srv', name + '.json')
        with open(path) as f:
            hashes = {h['type_name']: h['hash_string'] for h in json.load(f)['type_hashes']}
        base = f'{package}/srv/{name}'
        return hashes[base + '_Request'], hashes[base + '_Response']
    except (PackageNotFoundError, OSError, ValueError, KeyError, TypeError):
        return None


def fast_transform_vector(srv_type):
    """A ``FastTransformVector`` for ``srv_type`` (frames_kin_interfaces/TransformVector), or
    None where the compiled module is missing or was written for another definition."""
    if _srvconv is None or getattr(srv_type, '__module__', '') != 'frames_kin_interfaces.srv._transform_vector':
        return None
    if installed_hashes() != tuple(_srvconv.LAYOUT_HASHES):
        return None
    for t in (srv_type, srv_type.Request, srv_type.Response):
        check_for_type_support(t)
    fast = _build(srv_type)
    try:
        return fast if _agrees(srv_type, fast) else None
    except Exception:                 # e.g. a type whose converters refuse ours: not for us
        return None
