# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Parameters of attitude_node: names, defaults, ranges, read-only flags, and the rules that
the node and the bag tools share (no rclpy here: the tools import this module).

One set of rules for both:
- types: a float parameter takes an integer (``max_rate: 35``), a float array takes integers;
  anything else of the wrong type is refused naming the parameter;
- a params file is read the way rcl reads it: sections ``/**``, ``attitude_node``,
  ``/ns/attitude_node`` (and rcl's ``*`` / ``**`` wildcards) apply in file order;
- unknown keys are warned about (with the closest known name), not fatal;
- a value that another parameter makes ineffective is refused or warned about
  (``config_warnings``, and ``IntegratorConfig`` for the initial attitude).
"""
from array import array
from dataclasses import fields
import difflib
import re

from ..core.aiding import AidingConfig, CORRECTIONS, initial_attitude_explicit
from ..core.errors import ConfigError
from ..core.integrator import IntegratorConfig, METHODS


class _Defaults:
    """The declared defaults of IntegratorConfig (an instance resolves 'auto' in place)."""

    def __getattr__(self, name):
        return IntegratorConfig.__dataclass_fields__[name].default


_D = _Defaults()
_A = AidingConfig()
NODE_NAME = 'attitude_node'

# name: (default, description, read_only, (min, max) or None)
PARAMETERS = {
    'integrator': (_D.integrator, f'attitude propagation method: {", ".join(METHODS)}', False, None),
    'rate_model': ('auto', 'a gyro sample is the rate at its stamp (instantaneous) or the mean '
                   'since the previous sample (average: delta-angle IMUs); auto = instantaneous with '
                   'correction none, average with correction on', False, None),
    'gyro_time_offset': (_D.gyro_time_offset, 's added to every gyro stamp (< 0 when samples lag); '
                         'frames-kin-replay --estimate-time-offset measures it', False, (-1.0, 1.0)),
    'initial_attitude_source': (_D.initial_attitude_source,
                                'initial attitude from auto | euler | quaternion | accelerometer', False, None),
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
    # aiding (core/aiding.py, docs/aiding.md); SI units and rad, deg where the name says so
    'correction': ('none', f'aiding: {" | ".join(CORRECTIONS)} (none = pure propagation); set at start',
                   True, None),
    'magnetic_declination_deg': (_A.magnetic_declination_deg, 'deg, magnetic north east of true north',
                                 False, (-180.0, 180.0)),
    'accel_time_constant': (_A.accel_time_constant, 's, inclination correction (gravity)', False, (1e-3, 1e4)),
    'mag_time_constant': (_A.mag_time_constant, 's, heading correction (gravity_mag)', False, (1e-3, 1e4)),
    'accel_rejection_deg': (_A.accel_rejection_deg, 'deg off the estimate that starts an acceleration '
                            'excursion (held back, dropped when lasting); 0 = off', False, (0.0, 89.0)),
    'accel_rejection_time': (_A.accel_rejection_time, 's an excursion may last before it is dropped',
                             False, (0.0, 600.0)),
    'accel_release_velocity': (_A.accel_release_velocity, 'm/s: an excursion back within it is used after all',
                               False, (0.0, 100.0)),
    'online_bias': (_A.online_bias, 'estimate the gyro bias at rest and in motion (with correction)', False, None),
    'bias_sigma_init': (_A.bias_sigma_init, 'rad/s, prior 1-sigma of the bias', False, (1e-9, 1.0)),
    'bias_forgetting_time': (_A.bias_forgetting_time, 's for the bias to be allowed to drift by 0.1 deg/s',
                             False, (1e-3, 1e6)),
    'bias_clip': (_A.bias_clip, 'rad/s, the largest bias and innovation taken', False, (0.0, 1.0)),
    'bias_sigma_motion': (_A.bias_sigma_motion, 'rad/s, steady-state 1-sigma of the bias in motion', False,
                          (1e-9, 1.0)),
    'bias_vertical_factor': (_A.bias_vertical_factor, 'weight of the vertical bias axis in motion', False,
                             (0.0, 1.0)),
    'bias_sigma_rest': (_A.bias_sigma_rest, 'rad/s, steady-state 1-sigma of the bias at rest', False, (1e-9, 1.0)),
    'rest_time_constant': (_A.rest_time_constant, 's, low-pass of the rest detector', False, (1e-3, 100.0)),
    'rest_gyro_threshold': (_A.rest_gyro_threshold, 'rad/s from the low-passed rate for rest', False, (0.0, 10.0)),
    'rest_accel_threshold': (_A.rest_accel_threshold, 'm/s^2 from the low-passed specific force for rest',
                             False, (0.0, 100.0)),
    'rest_min_duration': (_A.rest_min_duration, 's steady before rest counts', False, (0.0, 600.0)),
    'mag_rejection': (_A.mag_rejection, 'reject magnetic disturbances (field norm and dip)', False, None),
    'mag_norm_threshold': (_A.mag_norm_threshold, 'relative field-norm deviation that is a disturbance',
                           False, (0.0, 10.0)),
    'mag_dip_threshold_deg': (_A.mag_dip_threshold_deg, 'deg of dip deviation that is a disturbance', False,
                              (0.0, 180.0)),
    'mag_max_rejection_time': (_A.mag_max_rejection_time, 's of rejection before correcting slowly again',
                               False, (0.0, 1e5)),
    'mag_new_min_rate': (_A.mag_new_min_rate, 'rad/s of turning over which a steady new field becomes the '
                         'reference (0: also without turning, for slow vehicles)', False, (0.0, 10.0)),
    'mag_max_age': (_A.mag_max_age, 's: a magnetometer sample older than the IMU sample is dropped', False,
                    (1e-3, 60.0)),
    'accel_stddev_floor_deg': (_A.accel_stddev_floor_deg, 'deg, the inclination 1-sigma the specific force '
                               'supports at best (covariance)', False, (0.0, 90.0)),
    'mag_stddev_floor_deg': (_A.mag_stddev_floor_deg, 'deg, the heading 1-sigma the magnetometer supports '
                             'at best (covariance)', False, (0.0, 180.0)),
    # TF (ros/tf_bridge.py, docs/node.md)
    'tf_listen': (False, 'take /tf_static and /tf into the frame tree (tf2 rules)', True, None),
    'publish_tf': (False, 'publish the attitude on /tf as tf_child_frame in tf_parent_frame', True, None),
    'tf_parent_frame': ('enu', 'parent frame of the published /tf transform', True, None),
    'tf_child_frame': ('flu', 'child frame of the published /tf transform (e.g. base_link)', True, None),
    'publish_tf_static': (False, "publish the frames file's static edges once on /tf_static", True, None),
    'world_frame': ('ned', 'frame id of attitude/pose (the integrator world)', True, None),
    'body_frame': ('frd', 'frame id of the body (the dynamic edge written)', True, None),
    'frames_file': ('', 'frames YAML; empty = the installed config/frames.yaml', True, None),
    'history_s': (10.0, 's of frd-in-ned history kept for stamped lookups', True, (0.01, 3600.0)),
    'imu_frame': ('', 'frame to assume for the IMU rates; empty = header.frame_id', False, None),
    'imu_data_world_frame': ('enu', 'world frame of the imu/data orientation (REP-145)', False, None),
    'publish_enu': (True, 'also publish attitude/pose_enu (flu in enu)', False, None),
    'orientation_stddev': (0.01, 'rad, 1-sigma put into orientation covariances', False, (0.0, 10.0)),
    'diagnostics_period': (1.0, 's between /diagnostics messages (wall time)', True, (0.05, 60.0)),
    'no_data_timeout': (1.0, 's without samples before diagnostics WARN', False, (0.01, 3600.0)),
    'output_decimation': (1, 'publish every N-th accepted sample (every one is integrated)', False,
                          (1, 100000)),
}

INTEGRATOR_KEYS = tuple(f.name for f in fields(IntegratorConfig))
AIDING_KEYS = tuple(f.name for f in fields(AidingConfig))
#: Keys a params file may hold besides ours (rclpy's own).
ROS_KEYS = ('use_sim_time',)


def defaults():
    """Every parameter at its default (lists copied)."""
    return {k: (list(v[0]) if isinstance(v[0], list) else v[0]) for k, v in PARAMETERS.items()}


def coerce(name, value):
    """``value`` as the type of parameter ``name`` (ints into floats); ConfigError otherwise."""
    default = PARAMETERS[name][0]
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(default, int):
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(default, float):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(default, str):
        if isinstance(value, str):
            return value
    elif isinstance(default, list):
        if isinstance(value, (list, tuple, array)) and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
            return [float(x) for x in value]
        raise ConfigError(f'parameter {name!r} must be a list of {len(default)} numbers, got {value!r}')
    want = 'a number' if isinstance(default, float) else f'a {type(default).__name__}'
    raise ConfigError(f'parameter {name!r} must be {want}, got {type(value).__name__} {value!r}')


def check_range(name, value):
    """ConfigError when a numeric parameter is outside its declared range."""
    rng = PARAMETERS[name][3]
    if rng is not None and not rng[0] <= value <= rng[1]:
        raise ConfigError(f'parameter {name!r} = {value!r} is outside [{rng[0]:g}, {rng[1]:g}]')


def unknown_keys_warning(keys, where):
    """A warning for keys that are not parameters of the node ('' when there are none)."""
    unknown = sorted(set(keys) - set(PARAMETERS) - set(ROS_KEYS))
    if not unknown:
        return ''
    hints = []
    for k in unknown:
        close = difflib.get_close_matches(k, PARAMETERS, n=1)
        hints.append(f'{k!r}' + (f' (did you mean {close[0]!r}?)' if close else ''))
    return f'{where}: ignoring unknown parameters {", ".join(hints)}'


def _section_matches(key, fqn):
    """rcl's rule: a section key names a node by its fully qualified name, with wildcards
    ``*`` (one name token) and ``**`` (any number of namespace levels)."""
    k = key if key.startswith('/') else '/' + key
    parts = []
    for part in k.strip('/').split('/'):
        parts.append('(/[^/]+)*' if part == '**' else '/[^/]+' if part == '*' else '/' + re.escape(part))
    return re.match('^' + ''.join(parts) + '$', fqn) is not None


def _sections(data, prefix=''):
    """(node key, ros__parameters) of a params mapping, nested namespace keys joined."""
    for k, v in data.items():
        if not isinstance(v, dict):
            continue
        key = f'{prefix}/{str(k).strip("/")}' if prefix else str(k)
        if isinstance(v.get('ros__parameters'), dict):
            yield key, v['ros__parameters']
        else:
            yield from _sections(v, key)


def load_params_yaml(path, node=None):
    """``(values, warnings)``: the parameters a params file gives attitude_node.

    ``node``: the node's fully qualified name (``/ns/attitude_node``). By default the sections
    for any namespace are taken when they name one node; several namespaces need ``node``.
    Values are coerced and range-checked; ConfigError names the file and the problem.
    """
    import yaml
    from ..core.yamlio import safe_load
    try:
        with open(path, encoding='utf-8') as f:
            data = safe_load(f) or {}
    except OSError as exc:
        raise ConfigError(f'params file {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ConfigError(f'params file {path}: not valid YAML: {exc}') from None
    if not isinstance(data, dict):
        raise ConfigError(f'params file {path}: expected a mapping of node names')
    sections = list(_sections(data))
    if node is None:
        named = sorted({('/' + k.lstrip('/')) for k, _ in sections
                        if '*' not in k and k.rstrip('/').split('/')[-1] == NODE_NAME})
        if len(named) > 1:
            raise ConfigError(f'params file {path}: sections for several {NODE_NAME} nodes '
                              f'({", ".join(named)}): choose one (--node)')
        node = named[0] if named else '/' + NODE_NAME
    use = [v for k, v in sections if _section_matches(k, node)]
    if not use:
        raise ConfigError(f'params file {path}: no section applies to {node} (expected '
                          f'"{NODE_NAME}:", "/**:" or "/<namespace>/{NODE_NAME}:" with ros__parameters)')
    raw = {}
    for sect in use:
        raw.update(sect)
    warnings = []
    w = unknown_keys_warning(raw, f'params file {path}')
    if w:
        warnings.append(w)
    out = {}
    for k, v in raw.items():
        if k in PARAMETERS:
            try:
                out[k] = coerce(k, v)
                if not isinstance(out[k], (str, bool, list)):
                    check_range(k, out[k])
            except ConfigError as exc:
                raise ConfigError(f'params file {path}: {exc}') from None
        elif k in ROS_KEYS:
            out[k] = v
    return out, warnings


def resolved_rate_model(values):
    """``rate_model`` with ``auto`` resolved: ``instantaneous`` for pure propagation, ``average``
    with correction on (the aiding follows VQF, which takes each sample as the rate over the
    interval before it; docs/aiding.md)."""
    m = values.get('rate_model', 'auto')
    if m != 'auto':
        return m
    return 'instantaneous' if values.get('correction', 'none') == 'none' else 'average'


def integrator_config(values):
    """IntegratorConfig from a parameter dict (raises ConfigError naming the parameter)."""
    d = {k: values[k] for k in INTEGRATOR_KEYS if k in values}
    d['rate_model'] = resolved_rate_model(values)
    return IntegratorConfig.from_dict(d)


def aiding_config(values):
    """AidingConfig from a parameter dict (raises ConfigError naming the parameter)."""
    return AidingConfig.from_dict({k: values[k] for k in AIDING_KEYS if k in values})


def explicit_initial(values):
    """Whether the parameters set the initial attitude (else, with correction on, the data
    gives it)."""
    return initial_attitude_explicit(dict(defaults(), **values))


def config_errors(values):
    """Combinations refused because one parameter would silently cancel another."""
    v = dict(defaults(), **values)
    if v['bias_estimation_duration'] > 0.0 and any(b != 0.0 for b in v['gyro_bias']):
        raise ConfigError(f"gyro_bias {v['gyro_bias']} is set but bias_estimation_duration "
                          f"{v['bias_estimation_duration']:g} s replaces it with the rest-period "
                          'estimate: set one of them')


def config_warnings(values):
    """Parameters that have no effect under the others (each message names both)."""
    v = dict(defaults(), **values)
    d = defaults()
    out = []
    try:
        src = integrator_config(v).initial_attitude_source        # 'auto' resolved
    except ConfigError:
        src = v['initial_attitude_source']
    if v['leveling_duration'] != d['leveling_duration'] and src != 'accelerometer':
        out.append(f"leveling_duration {v['leveling_duration']:g} s has no effect: "
                   f"initial_attitude_source is {src!r}, not 'accelerometer'")
    if v['latitude_deg'] != d['latitude_deg'] and not v['earth_rate']:
        out.append(f"latitude_deg {v['latitude_deg']:g} has no effect: earth_rate is false")
    if v['dcm_orthonormalize_every'] != d['dcm_orthonormalize_every'] and v['integrator'] != 'dcm':
        out.append(f"dcm_orthonormalize_every has no effect: integrator is {v['integrator']!r}, not 'dcm'")
    if v['bias_estimation_duration'] == 0.0:
        for k in ('stationarity_max_std', 'moving_start'):
            if v[k] != d[k]:
                out.append(f'{k} has no effect: bias_estimation_duration is 0 (no rest period)')
    aid = [k for k in AIDING_KEYS if k != 'correction' and v[k] != d[k]]
    if v['correction'] == 'none' and aid:
        out.append(f"{', '.join(aid)} {'has' if len(aid) == 1 else 'have'} no effect: correction is 'none'")
    elif v['correction'] == 'gravity':
        mag = [k for k in aid if k.startswith('mag') or k == 'magnetic_declination_deg']
        if mag:
            out.append(f"{', '.join(mag)} {'has' if len(mag) == 1 else 'have'} no effect: correction is "
                       "'gravity', not 'gravity_mag'")
    if v['correction'] != 'none' and v['orientation_stddev'] != d['orientation_stddev']:
        out.append('orientation_stddev has no effect: with correction on the covariances are the '
                   "filter's own")
    if v['constant_dt'] > 0.0 and v['max_dt'] != d['max_dt']:
        out.append(f"max_dt has no effect: constant_dt {v['constant_dt']:g} s integrates every "
                   'sample with that step, gaps included')
    return out
