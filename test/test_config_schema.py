# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The one parameter schema (issue 27): the node's checks and the core's config objects accept and
refuse the same values, at each end of every range and for every choice; the shipped params file
and the docs' table are the schema's; the config objects take their defaults from it."""
from dataclasses import fields
import math
import subprocess
import sys

import pytest

from frames_kin.core.attitude import mag_heading
from frames_kin.core.attitude.aiding import AidingConfig, AttitudeFilter, initial_attitude_explicit
from frames_kin.core.attitude.integrator import IntegratorConfig
from frames_kin.core.config import (aiding_config, defaults, explicit_initial, integrator_config, load_params_yaml,
                                    PARAMETERS, resolved_rate_model, validate)
from frames_kin.core.config.render import COMMAND, FILES
from frames_kin.core.config.schema import AUTO_RATE_MODEL, field_default, SECTIONS
from frames_kin.core.errors import ConfigError
from support.env import REPO

# The contract, written here apart from the schema so that a range changed there fails a test:
# inclusive ranges of the numeric parameters, and the choices of the string enums.
RANGES = {
    'gyro_time_offset': (-1.0, 1.0), 'leveling_duration': (0.0, 60.0), 'bias_estimation_duration': (0.0, 600.0),
    'stationarity_max_std': (1e-6, 10.0), 'latitude_deg': (-90.0, 90.0), 'constant_dt': (0.0, 10.0),
    'max_dt': (1e-6, 3600.0), 'time_jump_threshold': (1e-6, 1e6), 'max_rate': (1e-3, 1e4),
    'dcm_orthonormalize_every': (1, 100000),
    'magnetic_declination_deg': (-180.0, 180.0), 'accel_time_constant': (1e-3, 1e4),
    'mag_time_constant': (1e-3, 1e4), 'mag_bias_time_constant': (0.0, 1e5), 'accel_rejection_deg': (0.0, 89.0),
    'accel_rejection_time': (0.0, 600.0),
    'accel_release_velocity': (0.0, 100.0), 'bias_sigma_init': (1e-9, 1.0), 'bias_forgetting_time': (1e-3, 1e6),
    'bias_clip': (0.0, 1.0), 'bias_sigma_motion': (1e-9, 1.0), 'bias_vertical_factor': (0.0, 1.0),
    'bias_sigma_rest': (1e-9, 1.0), 'rest_time_constant': (1e-3, 100.0), 'rest_gyro_threshold': (0.0, 10.0),
    'rest_accel_threshold': (0.0, 100.0), 'rest_min_duration': (0.0, 600.0), 'mag_norm_threshold': (0.0, 10.0),
    'mag_dip_threshold_deg': (0.0, 180.0), 'mag_max_rejection_time': (0.0, 1e5), 'mag_new_min_rate': (0.0, 10.0),
    'mag_max_age': (1e-3, 60.0), 'accel_stddev_floor_deg': (0.0, 90.0), 'mag_stddev_floor_deg': (0.0, 180.0),
    'history_s': (0.01, 3600.0), 'orientation_stddev': (0.0, 10.0), 'diagnostics_period': (0.05, 60.0),
    'tf_frame_wait': (0.0, 3600.0), 'tf_yield_timeout': (0.0, 3600.0),
    'no_data_timeout': (0.01, 3600.0), 'output_decimation': (1, 100000),
    'diagnostic_updater.period': (0.05, 60.0), 'expected_rate': (0.0, 100000.0), 'rate_tolerance': (0.0, 1.0),
}
CHOICES = {
    'integrator': ('magnus6', 'magnus4', 'exp', 'rk4', 'euler', 'dcm', 'euler_angles'),
    'rate_model': ('auto', 'instantaneous', 'average'),
    'initial_attitude_source': ('auto', 'euler', 'quaternion', 'accelerometer'),
    'moving_start': ('retry', 'raise'),
    'correction': ('none', 'gravity', 'gravity_mag'),
}
CONFIG_KEYS = {f.name for f in fields(IntegratorConfig)} | {f.name for f in fields(AidingConfig)}


def node_accepts(name, value):
    # what attitude_node runs on a value, at start (_declare_parameters) and on a change (_on_params)
    try:
        validate(name, value)
    except ConfigError:
        return False
    return True


def config_accepts(name, value):
    # the core's config objects built from the parameters with this one value
    v = dict(defaults(), **{name: value})
    try:
        integrator_config(v)
        aiding_config(v)
    except ConfigError:
        return False
    return True


def just_outside(lo, hi):
    if isinstance(lo, int):
        return lo - 1, hi + 1
    return math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)


def test_the_contract_covers_every_range_and_choice():
    assert set(RANGES) == {n for n, p in PARAMETERS.items() if p.range is not None}
    assert set(CHOICES) == {n for n, p in PARAMETERS.items() if p.choices is not None}


@pytest.mark.parametrize('name', sorted(RANGES))
def test_each_end_of_a_range_is_accepted_and_just_beyond_refused_alike(name):
    lo, hi = RANGES[name]
    below, above = just_outside(lo, hi)
    checks = [node_accepts] + ([config_accepts] if name in CONFIG_KEYS else [])
    for accepts in checks:
        assert accepts(name, lo) and accepts(name, hi), (accepts.__name__, name, lo, hi)
        assert not accepts(name, below) and not accepts(name, above), (accepts.__name__, name, below, above)
        if isinstance(lo, float):
            assert not accepts(name, math.nan) and not accepts(name, math.inf), (accepts.__name__, name)


@pytest.mark.parametrize('name', sorted(CHOICES))
def test_every_choice_is_accepted_and_another_refused_alike(name):
    for accepts in (node_accepts, config_accepts):
        for choice in CHOICES[name]:
            assert accepts(name, choice), (accepts.__name__, name, choice)
        assert not accepts(name, 'kalman') and not accepts(name, CHOICES[name][0].upper()), (accepts.__name__, name)


def test_arrays_need_their_length_and_finite_numbers_alike():
    for name, n in (('initial_euler_deg', 3), ('initial_quaternion', 4), ('gyro_bias', 3)):
        good = [1.0] + [0.0] * (n - 1)
        for accepts in (node_accepts, config_accepts):
            assert accepts(name, good) and accepts(name, tuple(good)), (accepts.__name__, name)
            for bad in (good[:-1], good + [0.0], [math.nan] + good[1:], [1.0, 'x'] + good[2:]):
                assert not accepts(name, bad), (accepts.__name__, name, bad)


def test_the_config_objects_take_their_defaults_from_the_schema():
    for cls in (IntegratorConfig, AidingConfig):
        for f in fields(cls):
            if f.name != 'rate_model':
                assert f.default == field_default(f.name), (cls.__name__, f.name, f.default)
    # rate_model: auto in the schema; the object takes resolved models only, auto as resolved for correction none
    assert PARAMETERS['rate_model'].default == 'auto' and PARAMETERS['correction'].default == 'none'
    assert IntegratorConfig().rate_model == 'instantaneous' == resolved_rate_model(defaults())
    assert resolved_rate_model({'correction': 'gravity'}) == 'average'
    assert set(AUTO_RATE_MODEL) == set(CHOICES['correction'])
    with pytest.raises(ConfigError, match="'rate_model'"):
        IntegratorConfig(rate_model='auto')


def test_every_number_has_a_unit_and_every_default_is_valid():
    for name, p in PARAMETERS.items():
        numeric = not isinstance(p.default, (str, bool))
        assert bool(p.unit) == numeric, (name, p.unit)
        assert p.range is None or numeric, name
        assert p.choices is None or isinstance(p.default, str), name
        assert validate(name, p.default) == p.default, name
        assert p.doc and '\n' not in p.doc, name
    assert set(SECTIONS) <= set(PARAMETERS) and next(iter(PARAMETERS)) in SECTIONS


def test_whether_an_initial_attitude_is_set_is_decided_once():
    cases = [({}, False), ({'initial_attitude_source': 'auto'}, False), ({'initial_euler_deg': [0, 0, 0]}, False),
             ({'initial_quaternion': (1, 0, 0, 0)}, False), ({'initial_euler_deg': [0, 0, 90]}, True),
             ({'initial_quaternion': [0.0, 1.0, 0.0, 0.0]}, True), ({'initial_attitude_source': 'accelerometer'}, True)]
    for values, want in cases:
        assert initial_attitude_explicit(values) is want and explicit_initial(values) is want, values
    # the integrator's auto source reads the same: a set quaternion is taken, a set yaw too
    assert IntegratorConfig(initial_quaternion=(0.0, 1.0, 0.0, 0.0)).initial_attitude_source == 'quaternion'
    assert IntegratorConfig(initial_euler_deg=(0, 0, 90)).initial_attitude_source == 'euler'
    with pytest.raises(ConfigError, match='both set'):
        IntegratorConfig(initial_quaternion=(0.0, 1.0, 0.0, 0.0), initial_euler_deg=(0, 0, 90))


def test_the_heading_filter_gets_vqfs_magnetometer_constants():
    # VQF's published defaults (magCurrentTau, magRefTau, magNewTime, magNewFirstTime,
    # magMinUndisturbedTime, magRejectionFactor), as the C twin's parameter block reads them
    m = AttitudeFilter(aiding=AidingConfig(correction='gravity_mag')).mag
    got = (m.current_tau, m.ref_tau, m.new_time, m.new_first_time, m.min_undisturbed_time, m.rejection_factor)
    assert got == (0.05, 20.0, 20.0, 5.0, 0.5, 2.0)
    assert got == (mag_heading.CURRENT_TAU, mag_heading.REF_TAU, mag_heading.NEW_TIME, mag_heading.NEW_FIRST_TIME,
                   mag_heading.MIN_UNDISTURBED_TIME, mag_heading.REJECTION_FACTOR)


@pytest.mark.parametrize('rel', sorted(FILES))
def test_the_committed_file_is_rendered_from_the_schema(rel):
    text = (REPO / rel).read_text(encoding='utf-8')
    assert text == FILES[rel](), f"{rel} is not the schema's: run `{COMMAND}` from the repository root"


def test_the_shipped_params_file_gives_every_parameter_its_default():
    values, warnings = load_params_yaml(REPO / 'config' / 'params.yaml')
    assert values == defaults() and not warnings, (set(values) ^ set(defaults()), warnings)
    above = ''                               # the comment line just above, if any
    for line in (REPO / 'config' / 'params.yaml').read_text().splitlines():
        key = line.split(':', 1)[0].strip()
        if key in PARAMETERS:
            assert ('read-only' in line or 'read-only' in above) == PARAMETERS[key].read_only, line
        above = line if line.strip().startswith('#') else ''


@pytest.mark.parametrize('first', ['frames_kin.core.attitude.integrator', 'frames_kin.core.attitude.aiding',
                                   'frames_kin.core.config', 'frames_kin.core.config.resolve', 'frames_kin.ros.params'])
def test_each_side_of_the_schema_imports_first(first):
    # integrator.py and aiding.py import the schema through config/, whose resolve.py imports them
    code = (f'import {first}\nfrom frames_kin.core.config import integrator_config\n'
            "assert integrator_config({'correction': 'gravity'}).rate_model == 'average'\n")
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert r.returncode == 0, r.stderr[-3000:]
