# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The one parameter schema of attitude_node, the bag tools and the core's config objects: each
parameter's default, one-line doc, read-only mark, range, unit and choices, written once here.

``IntegratorConfig`` and ``AidingConfig`` take their defaults from it and check their fields
with ``validate``, as the node and the params reader do, so all accept and refuse the same
values. ``config/params.yaml`` and ``docs/parameters.md`` are rendered from it (``render``).
Nothing of the estimator is imported here: integrator.py and aiding.py import this module.

Types: a float parameter takes an integer (``max_rate: 35``), a float array takes integers;
anything else of the wrong type is refused naming the parameter. Ranges are inclusive. Unknown
keys are warned about (with the closest known name), not fatal.
"""
from array import array
from dataclasses import fields
import difflib
import math
import numbers
from typing import NamedTuple

from ..errors import ConfigError

__all__ = ['AUTO_RATE_MODEL', 'check_range', 'check_value', 'coerce', 'config_fields', 'defaults', 'describe',
           'field_default',
           'initial_attitude_set', 'NODE_NAME', 'Param', 'PARAMETERS', 'range_text', 'READ_ONLY', 'ROS_KEYS',
           'section', 'SECTIONS', 'type_name', 'unknown_keys_warning', 'validate', 'validate_fields']

_D2R = math.pi / 180.0
NODE_NAME = 'attitude_node'


class Param(NamedTuple):
    """One parameter; ``[0:4]`` is (default, doc, read_only, range) as the table always was."""

    default: object
    doc: str
    read_only: bool = False
    range: tuple = None          # noqa: A003 (a field, not the builtin): (min, max), inclusive; numbers
    unit: str = ''               # of the value (of each element of an array); numbers only
    choices: tuple = None        # the allowed strings


P = Param
PARAMETERS = {
    'integrator': P('magnus6', 'attitude propagation method: magnus6 and magnus4 are coning-aware (6th and 4th '
                    'order), exp is exact for a rate held over dt',
                    choices=('magnus6', 'magnus4', 'exp', 'rk4', 'euler', 'dcm', 'euler_angles')),
    # 'auto' is resolved by config.resolve.resolved_rate_model (AUTO_RATE_MODEL): IntegratorConfig
    # takes only resolved values
    'rate_model': P('auto', 'what a gyro sample is: the rate at its stamp (instantaneous) or the mean since the '
                    'previous sample (average: delta-angle IMUs such as ADIS, VectorNav, Xsens); auto = '
                    'instantaneous with correction none, average with correction on (docs/aiding.md)',
                    choices=('auto', 'instantaneous', 'average')),
    'gyro_time_offset': P(0.0, 'added to every gyro stamp (< 0 when samples lag); frames-kin-replay '
                          '--estimate-time-offset measures it', range=(-1.0, 1.0), unit='s'),
    'initial_attitude_source': P('auto', 'auto (initial_quaternion if set, else initial_euler_deg), euler, '
                                 'quaternion, or accelerometer (roll/pitch levelled, yaw from initial_euler_deg); '
                                 'a source that would ignore a value set is refused',
                                 choices=('auto', 'euler', 'quaternion', 'accelerometer')),
    'initial_euler_deg': P([0.0, 0.0, 0.0], '[roll, pitch, yaw] of frd in ned, 3-2-1', unit='deg'),
    'initial_quaternion': P([1.0, 0.0, 0.0, 0.0], '[w, x, y, z] q_frd_ned', unit='1'),
    'leveling_duration': P(0.5, 'accelerometer averaging for levelling (source accelerometer)',
                           range=(0.0, 60.0), unit='s'),
    'gyro_bias': P([0.0, 0.0, 0.0], '[x, y, z] in frd, subtracted from every rate', unit='rad/s'),
    'bias_estimation_duration': P(0.0, 'rest at start to average the gyro bias (not with gyro_bias); 0 = off',
                                  range=(0.0, 600.0), unit='s'),
    'stationarity_max_std': P(0.02, 'largest gyro std per axis over the rest period; more = moving start',
                              range=(1e-6, 10.0), unit='rad/s'),
    'moving_start': P('retry', 'when the rest period was not at rest: retry it, or raise (the tools exit 2)',
                      True, choices=('retry', 'raise')),
    'earth_rate': P(False, 'subtract the Earth rate: integrate w_frd_ned = w_frd_i - R_frd_ned w_ned_i'),
    'latitude_deg': P(0.0, 'geodetic latitude for earth_rate', range=(-90.0, 90.0), unit='deg'),
    'constant_dt': P(0.0, 'step per sample; 0 = dt from the header stamps', range=(0.0, 10.0), unit='s'),
    'max_dt': P(0.5, 'a longer gap is not integrated across (integration restarts)', range=(1e-6, 3600.0),
                unit='s'),
    'time_jump_threshold': P(1.0, 'a jump back beyond it (bag loop, driver restart) resets to the initial '
                             'attitude', range=(1e-6, 1e6), unit='s'),
    'max_rate': P(35.0, 'a sample beyond it on any axis is rejected as saturated', range=(1e-3, 1e4),
                  unit='rad/s'),
    'dcm_orthonormalize_every': P(10, 'steps between Gram-Schmidt for integrator dcm', range=(1, 100000),
                                  unit='steps'),
    # aiding (core/attitude/aiding.py): VQF's published defaults where VQF has the same quantity
    'correction': P('none', 'aiding: none (pure propagation), gravity (roll/pitch and an online gyro bias), '
                    'gravity_mag (also heading from imu/mag)', True, choices=('none', 'gravity', 'gravity_mag')),
    'magnetic_declination_deg': P(0.0, 'magnetic north east of true north', range=(-180.0, 180.0), unit='deg'),
    'accel_time_constant': P(3.0, 'of the inclination correction (gravity)', range=(1e-3, 1e4), unit='s'),
    'mag_time_constant': P(9.0, 'of the heading correction (gravity_mag)', range=(1e-3, 1e4), unit='s'),
    'mag_bias_time_constant': P(9.0, 'of the vertical gyro bias learned from the heading corrections (gravity_mag, '
                                "online_bias): the heading loop's integral term; 0 = off", range=(0.0, 1e5), unit='s'),
    'accel_rejection_deg': P(0.0, 'off the estimate that starts an acceleration excursion (held back, dropped '
                             'when lasting); 0 = off', range=(0.0, 89.0), unit='deg'),
    'accel_rejection_time': P(2.0, 'an excursion may last before it is dropped', range=(0.0, 600.0), unit='s'),
    'accel_release_velocity': P(0.2, 'an excursion back within it is used after all', range=(0.0, 100.0),
                                unit='m/s'),
    'online_bias': P(True, 'estimate the gyro bias at rest and in motion (with correction)'),
    'bias_sigma_init': P(0.5 * _D2R, 'prior 1-sigma of the bias', range=(1e-9, 1.0), unit='rad/s'),
    'bias_forgetting_time': P(100.0, 'for the bias to be allowed to drift by 0.1 deg/s', range=(1e-3, 1e6),
                              unit='s'),
    'bias_clip': P(2.0 * _D2R, 'the largest bias and innovation taken', range=(0.0, 1.0), unit='rad/s'),
    'bias_sigma_motion': P(0.05 * _D2R, "steady-state 1-sigma of the bias in motion (half VQF's: docs/aiding.md)",
                           range=(1e-9, 1.0), unit='rad/s'),
    'bias_vertical_factor': P(1e-4, 'weight of the vertical bias axis in motion', range=(0.0, 1.0), unit='1'),
    'bias_sigma_rest': P(0.03 * _D2R, 'steady-state 1-sigma of the bias at rest', range=(1e-9, 1.0),
                         unit='rad/s'),
    'rest_time_constant': P(0.5, 'low-pass of the rest detector', range=(1e-3, 100.0), unit='s'),
    'rest_gyro_threshold': P(2.0 * _D2R, 'largest distance from the low-passed rate at rest', range=(0.0, 10.0),
                             unit='rad/s'),
    'rest_accel_threshold': P(0.5, 'largest distance from the low-passed specific force at rest',
                              range=(0.0, 100.0), unit='m/s^2'),
    'rest_min_duration': P(1.5, 'steady before rest counts', range=(0.0, 600.0), unit='s'),
    'mag_rejection': P(True, 'reject magnetic disturbances (field norm and dip)'),
    'mag_norm_threshold': P(0.1, 'relative field-norm deviation that is a disturbance', range=(0.0, 10.0),
                            unit='1'),
    'mag_dip_threshold_deg': P(10.0, 'dip deviation that is a disturbance', range=(0.0, 180.0), unit='deg'),
    'mag_max_rejection_time': P(60.0, 'of rejection before correcting slowly again', range=(0.0, 1e5), unit='s'),
    'mag_new_min_rate': P(20.0 * _D2R, 'turning over which a steady new field replaces the reference, and a '
                          'first one learned without turns is confirmed (the first is learned at any rate)',
                          range=(0.0, 10.0), unit='rad/s'),
    'mag_max_age': P(0.5, 'a magnetometer sample older than the IMU sample is dropped; a late one is applied '
                     'at its stamp; the output waits this long at the start for a first field',
                     range=(1e-3, 60.0), unit='s'),
    'accel_stddev_floor_deg': P(0.5, 'the inclination 1-sigma the specific force supports at best (covariance)',
                                range=(0.0, 90.0), unit='deg'),
    'mag_stddev_floor_deg': P(2.0, 'the heading 1-sigma the magnetometer supports at best (covariance)',
                              range=(0.0, 180.0), unit='deg'),
    # TF (ros/tf_bridge.py)
    'tf_listen': P(False, 'take /tf_static and /tf into the frame tree (tf2 rules)', True),
    'publish_tf': P(False, 'publish tf_child_frame in tf_parent_frame on /tf per published sample', True),
    'tf_parent_frame': P('enu', 'parent frame of the /tf transform (e.g. odom: of the frames file, or of TF '
                         'with tf_listen)', True),
    'tf_child_frame': P('flu', 'child frame of the /tf transform (e.g. base_link)', True),
    'publish_tf_static': P(False, "publish the frames file's static edges once on /tf_static (transient local), "
                           'less those another node publishes', True),
    'tf_overrides_file': P(True, "with tf_listen, a TF edge for a frame of the frames file replaces the file's edge "
                           '(the URDF is the truth); false: the file wins and such edges are refused', True),
    'tf_frame_wait': P(5.0, 'with tf_listen, how long (IMU stamps) samples of a frame not yet joined to body_frame '
                       'count as frame_waiting before they count as unknown_frame', True, (0.0, 3600.0), 's'),
    'tf_yield_timeout': P(5.0, 'with tf_listen: /tf of tf_child_frame held this long at start, and after the last '
                          'edge another node published for it (wall time)', True, (0.0, 3600.0), 's'),
    # the node's frames, topics and diagnostics
    'world_frame': P('ned', 'frame id of attitude/pose (the integrator world)', True),
    'body_frame': P('frd', 'frame id of the body (the dynamic edge written)', True),
    'frames_file': P('', "frames YAML; '' = the installed config/frames.yaml", True),
    'history_s': P(10.0, 'of attitude history kept for stamped lookups', True, (0.01, 3600.0), 's'),
    'imu_frame': P('', "frame assumed for the IMU messages (and for imu/mag unless mag_frame is set); '' = "
                   'header.frame_id'),
    'mag_frame': P('', "frame assumed for the imu/mag messages; '' = imu_frame (one chip), or header.frame_id "
                   'when that is empty too'),
    'mag_hard_iron': P([0.0, 0.0, 0.0], 'hard-iron offset h of m_cal = S (m - h), taken off every imu/mag field '
                       "before the aiding, in the messages' own frame (before their mounting); "
                       'frames-kin-calibrate-mag fits it', unit='T'),
    'mag_soft_iron': P([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 'soft-iron matrix S of m_cal = S (m - h), '
                       "row-major, in the messages' own frame; identity = none; frames-kin-calibrate-mag fits it "
                       '(symmetric); its determinant must be > 0', unit='1'),
    'imu_data_world_frame': P('enu', 'world frame of the imu/data orientation (REP-145)'),
    'publish_enu': P(True, 'also publish attitude/pose_enu (flu in enu)'),
    'orientation_stddev': P(0.01, '1-sigma put into the orientation covariances (correction none)',
                            range=(0.0, 10.0), unit='rad'),
    'diagnostics_period': P(1.0, 'between /diagnostics messages (wall time)', True, (0.05, 60.0), 's'),
    # diagnostic_updater's name for the same period (REP-107 tools set it): either may be set, not both
    'diagnostic_updater.period': P(1.0, "diagnostic_updater's name for diagnostics_period (set one of them)",
                                   True, (0.05, 60.0), 's'),
    'expected_rate': P(0.0, 'IMU rate the frequency status checks (diagnostic_updater FrequencyStatus); '
                       '0 = no target, only the actual rate', range=(0.0, 100000.0), unit='Hz'),
    'rate_tolerance': P(0.1, 'relative tolerance around expected_rate (FrequencyStatus tolerance)',
                        range=(0.0, 1.0), unit='1'),
    # attitude_lifecycle_node only (the plain node starts active)
    'autostart': P(False, 'attitude_lifecycle_node: configure and activate at start (nav2 lifecycle_manager '
                   'autostart)', True),
    'no_data_timeout': P(1.0, 'without samples before diagnostics WARN', range=(0.01, 3600.0), unit='s'),
    'output_decimation': P(1, 'publish every N-th accepted sample (every one is integrated)', range=(1, 100000),
                           unit='samples'),
}
del P

#: Sections of the rendered file and table: (title, note) by the first parameter of each.
SECTIONS = {
    'integrator': ('Propagation', 'The methods and their accuracy: docs/accuracy.md.'),
    'correction': ('Aiding', 'With correction on and no initial attitude set, the data gives it (levelled, north '
                   'from the magnetometer); the defaults serve every recording (docs/aiding.md).'),
    'tf_listen': ('TF', "The robot's frames in from /tf_static and /tf, the attitude out on /tf."),
    'world_frame': ('Frames, topics and diagnostics', 'The topics and their frame ids: docs/node.md.'),
}
#: ``rate_model: auto`` by ``correction`` (config.resolve.resolved_rate_model applies it): the
#: aiding follows VQF, which takes each sample as the rate over the interval before it.
AUTO_RATE_MODEL = {'none': 'instantaneous', 'gravity': 'average', 'gravity_mag': 'average'}
#: The parameters that set the initial attitude when not at their defaults.
INITIAL_ATTITUDE_KEYS = ('initial_attitude_source', 'initial_quaternion', 'initial_euler_deg')
#: Parameters set at start only (the frames file, the tree's history, the topics' frame ids).
READ_ONLY = tuple(n for n, v in PARAMETERS.items() if v.read_only)
#: Keys a params file may hold besides ours (rclpy's own).
ROS_KEYS = ('use_sim_time',)
#: rclpy's QoS override parameters start with it (qos_overrides./imu/data_raw.subscription.depth)
QOS_PREFIX = 'qos_overrides'


def defaults():
    """Every parameter at its default (lists copied)."""
    return {k: (list(v.default) if isinstance(v.default, list) else v.default) for k, v in PARAMETERS.items()}


def field_default(name):
    """Parameter ``name``'s default as a config dataclass holds it (arrays as tuples)."""
    d = PARAMETERS[name].default
    return tuple(d) if isinstance(d, list) else d


def type_name(name):
    """``bool``, ``int``, ``float``, ``string`` or ``float[n]``: the type of parameter ``name``."""
    d = PARAMETERS[name].default
    if isinstance(d, list):
        return f'float[{len(d)}]'
    return {bool: 'bool', int: 'int', float: 'float', str: 'string'}[type(d)]


def _number(x):
    """A number as the schema writes it: 0.001, 1e-9, 1e6, 35."""
    s = f'{x:g}'
    if 'e' in s:
        m, e = s.split('e')
        s = f'{m}e{int(e)}'
    return s


def range_text(name):
    """``'0.001 to 10000'``: the range of ``name`` ('' without one)."""
    rng = PARAMETERS[name].range
    return '' if rng is None else f'{_number(rng[0])} to {_number(rng[1])}'


def describe(name):
    """The doc, unit, range or choices and read-only mark of ``name`` in one line."""
    p = PARAMETERS[name]
    facts = [p.unit] if p.unit not in ('', '1') else []
    if p.range is not None:
        facts.append(range_text(name))
    if p.choices is not None:
        facts.append(' | '.join(p.choices))
    if p.read_only:
        facts.append('read-only')
    return p.doc + (f' [{"; ".join(facts)}]' if facts else '')


def _real(x):
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def coerce(name, value):
    """``value`` as the type of parameter ``name`` (ints into floats); ConfigError otherwise."""
    default = PARAMETERS[name].default
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(default, int):
        if isinstance(value, numbers.Integral) and not isinstance(value, bool):
            return int(value)
    elif isinstance(default, float):
        if _real(value):
            return float(value)
    elif isinstance(default, str):
        if isinstance(value, str):
            return value
    else:
        if (isinstance(value, (list, tuple, array)) and len(value) == len(default)
                and all(_real(x) for x in value)):
            return [float(x) for x in value]
        raise ConfigError(f'parameter {name!r} must be a list of {len(default)} numbers, got {value!r}')
    want = 'a number' if isinstance(default, float) else f'a {type_name(name)}'
    raise ConfigError(f'parameter {name!r} must be {want}, got {type(value).__name__} {value!r}')


def check_range(name, value):
    """ConfigError when a numeric parameter is outside its declared range (NaN is outside)."""
    rng = PARAMETERS[name].range
    if rng is not None and not rng[0] <= value <= rng[1]:
        raise ConfigError(f'parameter {name!r} = {value!r} is outside [{_number(rng[0])}, {_number(rng[1])}]')


def check_value(name, value):
    """ConfigError when a coerced value is outside its range, not one of its choices, or an array
    with a non-finite element."""
    p = PARAMETERS[name]
    if p.range is not None:
        check_range(name, value)
    elif p.choices is not None and value not in p.choices:
        raise ConfigError(f'parameter {name!r} = {value!r}: choose one of {", ".join(p.choices)}')
    elif isinstance(value, list) and not all(math.isfinite(x) for x in value):
        raise ConfigError(f'parameter {name!r} = {value!r} must hold finite numbers')


def validate(name, value):
    """``value`` coerced to parameter ``name``'s type and checked (``check_value``): the one rule of
    the node, the params reader and the config objects."""
    value = coerce(name, value)
    check_value(name, value)
    return value


def section(first):
    """The names of the parameters in the section that ``first`` opens (``SECTIONS``), in order."""
    names = list(PARAMETERS)
    starts = sorted(names.index(k) for k in SECTIONS) + [len(names)]
    a = names.index(first)
    return names[a:starts[starts.index(a) + 1]]


_PY_TYPES = {'bool': bool, 'int': int, 'float': float, 'string': str}


def config_fields(first, **defaults):
    """Class decorator, under ``@dataclass``: one field per parameter of section ``first``, typed and
    defaulted from the schema (``defaults`` override a default), so a config class lists no name."""
    def add(cls):
        own = dict(cls.__dict__.get('__annotations__', {}))
        ann = {}
        for name in section(first):
            ann[name] = _PY_TYPES.get(type_name(name), tuple)
            setattr(cls, name, defaults.get(name, field_default(name)))
        cls.__annotations__ = {**ann, **own}
        return cls
    return add


def validate_fields(config):
    """Every field of a frozen config dataclass validated and stored as its type (arrays as tuples)."""
    for f in fields(config):
        v = validate(f.name, getattr(config, f.name))
        object.__setattr__(config, f.name, tuple(v) if isinstance(v, list) else v)


def initial_attitude_set(values):
    """Those of ``INITIAL_ATTITUDE_KEYS`` a parameter dict sets (not at their defaults; a missing
    key is at its default): none set, and with correction on the data gives the attitude."""
    out = set()
    for k in INITIAL_ATTITUDE_KEYS:
        d = PARAMETERS[k].default
        v = values.get(k, d)
        if isinstance(d, list):
            v, d = tuple(float(x) for x in v), tuple(d)
        if v != d:
            out.add(k)
    return out


def unknown_keys_warning(keys, where):
    """A warning for keys that are not parameters of the node ('' when there are none)."""
    # qos_overrides.<topic>.* are rclpy's (QoSOverridingOptions), declared with the endpoints
    unknown = sorted(set(keys) - set(PARAMETERS) - set(ROS_KEYS) - {k for k in keys if str(k).startswith(QOS_PREFIX)})
    if not unknown:
        return ''
    hints = []
    for k in unknown:
        close = difflib.get_close_matches(k, PARAMETERS, n=1)
        hints.append(f'{k!r}' + (f' (did you mean {close[0]!r}?)' if close else ''))
    return f'{where}: ignoring unknown parameters {", ".join(hints)}'
