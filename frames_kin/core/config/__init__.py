# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Parameters: the schema (``schema``), params files (``params_file``), the config objects they
resolve to (``resolve``) and the files rendered from the schema (``render``). No ROS here: the
node and the bag tools share all of it."""
from .params_file import load_params_yaml
from .schema import (check_range, check_value, coerce, defaults, describe, NODE_NAME, PARAMETERS, READ_ONLY,
                     ROS_KEYS, unknown_keys_warning, validate)

_RESOLVE = ('AIDING_KEYS', 'aiding_config', 'config_errors', 'config_warnings', 'diagnostics_period',
            'explicit_initial',
            'INTEGRATOR_KEYS', 'integrator_config', 'new_warnings', 'resolved_rate_model')

__all__ = ['check_range', 'check_value', 'coerce', 'defaults', 'describe', 'load_params_yaml', 'NODE_NAME',
           'PARAMETERS', 'READ_ONLY', 'ROS_KEYS', 'unknown_keys_warning', 'validate', *_RESOLVE]


def __getattr__(name):
    # resolve.py imports integrator.py and aiding.py, which import schema.py through this package:
    # loaded on first use, so that the estimator or this package may be imported first
    if name in _RESOLVE:
        from . import resolve
        return getattr(resolve, name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
