# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""From parameter values to the core's config objects, and the combinations one parameter
would silently cancel (refused: ``config_errors``; warned about: ``config_warnings``)."""
from dataclasses import fields

from .schema import AUTO_RATE_MODEL, defaults, initial_attitude_set, PARAMETERS, validate
from ..attitude.aiding import AidingConfig
from ..attitude.integrator import IntegratorConfig
from ..errors import ConfigError

__all__ = ['aiding_config', 'config_errors', 'config_warnings', 'diagnostics_period', 'explicit_initial',
           'integrator_config',
           'resolved_rate_model']

INTEGRATOR_KEYS = tuple(f.name for f in fields(IntegratorConfig))
AIDING_KEYS = tuple(f.name for f in fields(AidingConfig))


def resolved_rate_model(values):
    """``rate_model`` with ``auto`` resolved by ``correction`` (schema.AUTO_RATE_MODEL):
    ``instantaneous`` for pure propagation, ``average`` with correction on (docs/aiding.md)."""
    m = values.get('rate_model', PARAMETERS['rate_model'].default)
    if m != 'auto':
        return m
    return AUTO_RATE_MODEL[validate('correction', values.get('correction', PARAMETERS['correction'].default))]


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
    return bool(initial_attitude_set(values))


def diagnostics_period(values):
    """The diagnostics period: ``diagnostics_period``, or diagnostic_updater's
    ``diagnostic_updater.period`` when only that one is set (config_errors refuses both)."""
    v, d = dict(defaults(), **values), PARAMETERS['diagnostics_period'].default
    std = v['diagnostic_updater.period']
    return std if v['diagnostics_period'] == d and std != d else v['diagnostics_period']


def config_errors(values):
    """Combinations refused because one parameter would silently cancel another."""
    v = dict(defaults(), **values)
    d = PARAMETERS['diagnostics_period'].default
    if d != v['diagnostics_period'] != v['diagnostic_updater.period'] != d:
        raise ConfigError(f"diagnostics_period {v['diagnostics_period']:g} s and diagnostic_updater.period "
                          f"{v['diagnostic_updater.period']:g} s are both set: set one of them")
    if v['bias_estimation_duration'] > 0.0 and any(b != 0.0 for b in v['gyro_bias']):
        raise ConfigError(f"gyro_bias {v['gyro_bias']} is set but bias_estimation_duration "
                          f"{v['bias_estimation_duration']:g} s replaces it with the rest-period "
                          'estimate: set one of them')
    s = v['mag_soft_iron']
    det = (s[0] * (s[4] * s[8] - s[5] * s[7]) - s[1] * (s[3] * s[8] - s[5] * s[6])
           + s[2] * (s[3] * s[7] - s[4] * s[6]))
    if not det > 0.0:       # a singular S flattens the field, a negative one mirrors the heading
        raise ConfigError(f'mag_soft_iron {s} has determinant {det:g}: it must be > 0 (a calibration '
                          'neither flattens nor mirrors the field)')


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
    iron = [k for k in ('mag_hard_iron', 'mag_soft_iron') if v[k] != d[k]]
    if iron and v['correction'] != 'gravity_mag':
        out.append(f"{', '.join(iron)} {'has' if len(iron) == 1 else 'have'} no effect: correction is "
                   f"{v['correction']!r}, not 'gravity_mag'")
    if any(abs(x) > 1e-3 for x in v['mag_hard_iron']):
        out.append(f"mag_hard_iron {v['mag_hard_iron']} is over 1 mT (the Earth's field is 25-65 uT): it is in "
                   'tesla, as sensor_msgs/MagneticField')
    if v['constant_dt'] > 0.0 and v['max_dt'] != d['max_dt']:
        out.append(f"max_dt has no effect: constant_dt {v['constant_dt']:g} s integrates every "
                   'sample with that step, gaps included')
    return out


def new_warnings(old, values):
    """``config_warnings(values)`` that ``old`` did not give: what a runtime set warns about, once
    per change (a warning already given stays quiet on later, unrelated sets)."""
    before = set(config_warnings(old))
    return [w for w in config_warnings(values) if w not in before]
