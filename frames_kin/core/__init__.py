# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Pure maths core (no rclpy, no rosbags): see docs/conventions.md and docs/architecture.md.

Subpackages by domain: ``geometry`` (rotations, transforms, Earth, ROS frame relations),
``attitude`` (integrator and filter), ``frames`` (the frame tree), ``processing`` (the node's
rules) and ``config`` (the parameter schema); beside them ``errors``, ``yamlio``, ``motions`` and
the C kernels (``_kernels``, loaded through ``_native``).

The modules' former flat names stay importable from here, loaded on first use:
``from frames_kin.core import quaternion`` gives ``frames_kin.core.geometry.quaternion``.
"""
import importlib

#: former flat module name -> its subpackage
MOVED = {
    **dict.fromkeys(('angle_axis', 'checks', 'dcm', 'earth', 'euler', 'kinematics', 'quaternion',
                     'rosframes', 'transform', 'vectors'), 'geometry'),
    **dict.fromkeys(('aiding', 'batch', 'gyro_bias', 'integrator', 'lowpass', 'mag_heading', 'magnus',
                     'rest', 'timing'), 'attitude'),
    **dict.fromkeys(('frame_tree', 'frames_config', 'tf_ingest'), 'frames'),
}


def __getattr__(name):
    if name in MOVED:
        module = importlib.import_module(f'{__name__}.{MOVED[name]}.{name}')
        globals()[name] = module
        return module
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
