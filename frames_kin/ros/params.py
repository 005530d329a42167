# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Parameter declarations of attitude_node: names, defaults, ranges, read-only flags.

The same names are read by the bag tools from config/params.yaml
(``attitude_node: ros__parameters: ...``), so both run one configuration.
"""
from dataclasses import fields

from ..core.integrator import IntegratorConfig, METHODS

_D = IntegratorConfig()

# name: (default, description, read_only, (min, max) or None)
PARAMETERS = {
    'integrator': (_D.integrator, f'attitude propagation method: {", ".join(METHODS)}', False, None),
    'initial_attitude_source': (_D.initial_attitude_source,
                                'initial attitude from euler | quaternion | accelerometer', False, None),
    'initial_euler_deg': (list(_D.initial_euler_deg), '[roll, pitch, yaw] deg of frd in ned', False, None),
    'initial_quaternion': (list(_D.initial_quaternion), '[w, x, y, z] q_frd_ned', False, None),
    'leveling_duration': (_D.leveling_duration, 's of accelerometer averaging for levelling', False, (0.0, 60.0)),
    'gyro_bias': (list(_D.gyro_bias), '[x, y, z] rad/s subtracted from the rates (frd)', False, None),
    'bias_estimation_duration': (_D.bias_estimation_duration, 's of rest at start to estimate the bias; 0 = off',
                                 False, (0.0, 600.0)),
    'stationarity_max_std': (_D.stationarity_max_std, 'rad/s: max gyro std accepted as rest', False, (1e-6, 10.0)),
    'moving_start': (_D.moving_start, 'retry | raise when the rest period was not at rest', True, None),
    'earth_rate': (_D.earth_rate, 'subtract the Earth rate (integrate w_frd_ned, not w_frd_i)', False, None),
    'latitude_deg': (_D.latitude_deg, 'geodetic latitude for the Earth rate, deg', False, (-90.0, 90.0)),
    'constant_dt': (_D.constant_dt, 's per sample; 0 = dt from the stamps', False, (0.0, 10.0)),
    'max_dt': (_D.max_dt, 's; a longer gap restarts integration', False, (1e-6, 3600.0)),
    'time_jump_threshold': (_D.time_jump_threshold, 's backwards beyond which the attitude resets',
                            False, (1e-6, 1e6)),
    'max_rate': (_D.max_rate, 'rad/s on any axis beyond which a sample is rejected as saturated',
                 False, (1e-3, 1e4)),
    'dcm_orthonormalize_every': (_D.dcm_orthonormalize_every, 'steps between Gram-Schmidt (dcm)', False, None),
    'world_frame': ('ned', 'frame id of attitude/pose (the integrator world)', True, None),
    'body_frame': ('frd', 'frame id of the body (the dynamic edge written)', True, None),
    'frames_file': ('', 'frames YAML; empty = the installed config/frames.yaml', True, None),
    'history_s': (10.0, 's of frd-in-ned history kept for stamped lookups', True, (0.01, 3600.0)),
    'imu_frame': ('', 'frame to assume for the IMU rates; empty = header.frame_id', False, None),
    'imu_data_world_frame': ('enu', 'world frame of the imu/data orientation (REP-145)', False, None),
    'publish_enu': (True, 'also publish attitude/pose_enu (flu in enu)', False, None),
    'orientation_stddev': (0.01, 'rad, 1-sigma put into orientation covariances', False, (0.0, 10.0)),
    'diagnostics_period': (1.0, 's between /diagnostics messages', True, (0.05, 60.0)),
    'no_data_timeout': (1.0, 's without samples before diagnostics WARN', False, (0.01, 3600.0)),
}

INTEGRATOR_KEYS = tuple(f.name for f in fields(IntegratorConfig))


def load_params_yaml(path, node_name='attitude_node'):
    """Read ``ros__parameters`` of ``node_name`` (or ``/**``) from a ROS parameter YAML."""
    import yaml

    from ..core.errors import ConfigError
    try:
        with open(path, encoding='utf-8') as f:
            data = yaml.safe_load(f) or {}
    except OSError as exc:
        raise ConfigError(f'params file {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ConfigError(f'params file {path}: not valid YAML: {exc}') from None
    for key in (node_name, '/' + node_name, '/**'):
        sect = data.get(key)
        if isinstance(sect, dict) and isinstance(sect.get('ros__parameters'), dict):
            out = dict(sect['ros__parameters'])
            unknown = set(out) - set(PARAMETERS) - {'use_sim_time'}
            if unknown:
                raise ConfigError(f'params file {path}: unknown parameters {sorted(unknown)}')
            return out
    raise ConfigError(f'params file {path}: no "{node_name}: ros__parameters:" section')


def integrator_config(values):
    """IntegratorConfig from a parameter dict (raises ConfigError naming the parameter)."""
    return IntegratorConfig.from_dict({k: values[k] for k in INTEGRATOR_KEYS if k in values})
