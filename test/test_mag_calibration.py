# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Magnetometers as robots have them (issue 29 item 3): the shared BROAD fields distorted with a
known hard-iron offset and a known soft-iron matrix, fitted back by frames-kin-calibrate-mag
(core/attitude/mag_calibration.py) and corrected by the node's mag_hard_iron / mag_soft_iron.
The oracles are the known distortion (numpy) and BROAD's ground truth."""
import copy
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin import cdr
from frames_kin.core.attitude import mag_calibration as mc
from frames_kin.core.config import load_params_yaml, validate
from frames_kin.core.errors import ConfigError
from frames_kin.paths import share_file
from frames_kin.tools import bagio, pipeline
from support.aiding import BROAD, broad_score, broad_trial, incl_head_deg, R_ENU_NED, simulate, wobble
from support.env import DATA, REPO
from support.node_replay import params_file, replay, same, through_node

#: the known distortion m_raw = D m + h, in the messages' frame (imu_link): D symmetric, so that
#: its inverse is what a symmetric S can recover
D = np.array([[1.10, 0.05, -0.03], [0.05, 0.92, 0.04], [-0.03, 0.04, 1.02]])
H = np.array([20e-6, -12e-6, 8e-6])                # tesla, about half the Earth's field
FLIP = np.array([1.0, -1.0, -1.0])                 # frd <-> imu_link (flu): the frames file's mounting


def distort(fields):
    return fields @ D.T + H


def expected_soft_iron(fields):
    # the fit maps the ellipsoid onto a sphere of the mean norm of the centred raw fields
    # (|D m|), so the S that undoes D is D^-1 at that scale
    return np.linalg.inv(D) * np.mean(np.linalg.norm(fields @ D.T, axis=1)) / np.mean(np.linalg.norm(fields, axis=1))


def cal_params(fit):
    return {'mag_hard_iron': fit.hard_iron.tolist(), 'mag_soft_iron': np.ravel(fit.soft_iron).tolist()}


@pytest.fixture(scope='module')
def trials():
    return {name: broad_trial(name) for name in BROAD}


@pytest.fixture(scope='module')
def fit02(trials):
    # BROAD 02 turns the rig through most directions; 11 (translations) does not (refused below):
    # the same sensor's calibration serves both, as a robot's does
    return mc.fit(distort(trials[BROAD[0]][1].fields))


def test_fit_recovers_the_known_distortion(trials, fit02):
    m = trials[BROAD[0]][1].fields
    norm = np.mean(np.linalg.norm(m, axis=1))
    h_err = np.linalg.norm(fit02.hard_iron - H) / norm
    s_err = np.abs(fit02.soft_iron - expected_soft_iron(m)).max()
    assert h_err < 0.02 and s_err < 0.02, (h_err, s_err)
    assert np.array_equal(fit02.soft_iron, fit02.soft_iron.T)
    assert fit02.residual < 0.03 and fit02.coverage.share >= mc.MIN_CELLS_SHARE, fit02


def _score(imu, mag, truth, meta, params):
    res = pipeline.run(imu, {'correction': 'gravity_mag', **params}, share_file('config', 'frames.yaml'), mag=mag)
    R = R_ENU_NED * Rotation.from_quat(res.q_imu_world[:, [1, 2, 3, 0]])
    return broad_score(imu.stamps, R, truth, meta, res.index)[0][0]


@pytest.mark.parametrize('name', BROAD)
def test_gravity_mag_calibrated_as_good_as_undistorted(trials, fit02, name):
    imu, mag, truth, meta = trials[name]
    bent = copy.copy(mag)
    bent.fields = distort(mag.fields)
    clean = _score(imu, mag, truth, meta, {})
    uncal = _score(imu, bent, truth, meta, {})
    cal = _score(imu, bent, truth, meta, cal_params(fit02))
    # the exact inverse restores the undistorted result: the parameters are applied where the
    # distortion was (the messages' frame, before the mounting)
    exact = _score(imu, bent, truth, meta, {'mag_hard_iron': H.tolist(),
                                            'mag_soft_iron': np.ravel(expected_soft_iron(mag.fields)).tolist()})
    assert exact == pytest.approx(clean, rel=1e-6), (exact, clean)
    # fitted: no worse than 2 % above the undistorted total RMS (BROAD's own fields carry some
    # soft iron of their own, which the fit removes too: on 02 it comes out better)
    msg = f'{name}: total RMS undistorted {clean:.3f}, calibrated {cal:.3f}, uncalibrated {uncal:.3f} deg'
    assert cal <= 1.02 * clean, msg
    assert uncal > 20.0 * clean, msg                # far worse: the heading is lost
    print(msg + f' ({uncal / clean:.0f}x worse uncalibrated)')


def test_too_few_directions_is_refused(trials):
    imu, mag, truth, meta = trials[BROAD[0]]
    rest = meta['rest_period']['index_range'][1] + 1
    with pytest.raises(mc.CalibrationError, match='too few directions'):
        mc.fit(distort(mag.fields[:rest]))                      # the rest before the motion
    with pytest.raises(mc.CalibrationError, match='too few directions'):
        mc.fit(distort(trials[BROAD[1]][1].fields))            # slow translations, little turning
    # a level turn: the field draws a circle, which many ellipsoids pass through
    _, _, _, m, _ = simulate(30.0, 100.0, omega=lambda t: (0.0, 0.0, 0.5))
    noisy = distort(m) + 1e-7 * np.random.default_rng(1).normal(size=m.shape)
    with pytest.raises(mc.CalibrationError, match='too few directions.*eigenvalue ratio 0.00'):
        mc.fit(noisy)


def test_fit_needs_enough_fields():
    with pytest.raises(mc.CalibrationError, match='at least 100'):
        mc.fit(np.full((50, 3), 1e-5))


def test_coverage_of_a_full_sphere_and_of_a_cap():
    u = mc.fibonacci_directions(2000)
    full = mc.coverage(u)
    assert full.cells == 20 and full.eigen_ratio > 0.95
    cap = mc.coverage(u[u[:, 2] > 0.5])
    assert cap.share < mc.MIN_CELLS_SHARE, cap


def test_soft_iron_must_keep_the_field_whole():
    from frames_kin.core.config import config_errors
    with pytest.raises(ConfigError, match='determinant'):
        config_errors({'mag_soft_iron': [1.0, 0, 0, 0, 1.0, 0, 0, 0, 0.0]})
    with pytest.raises(ConfigError, match='determinant'):
        config_errors({'mag_soft_iron': [-1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]})
    with pytest.raises(ConfigError, match='list of 9'):
        validate('mag_soft_iron', [1.0, 0.0, 0.0])


def _write_bag(path, stamps, imu_raws, fields):
    # every IMU message as recorded, then the magnetometer's of the same stamp (stamped imu_link)
    md = np.zeros((len(fields), 12))
    md[:, :3] = fields
    mags = bagio.encode_stamped(stamps, 'imu_link', md)
    with bagio.AtomicBag(path) as bag:
        bag.add('/imu/data_raw', bagio.IMU)
        bag.add('/imu/mag', bagio.MAG)
        for k, s in enumerate(stamps.tolist()):
            bag.write('/imu/data_raw', s, imu_raws[k])
            bag.write('/imu/mag', s, mags[k])
    return path


def _calibrate(bag, out, *extra):
    return subprocess.run([sys.executable, '-m', 'frames_kin.tools.calibrate_mag', str(bag), '--output', str(out),
                           *extra], cwd=REPO, capture_output=True, text=True, timeout=120)


def _poses(raws):
    rows = [cdr.decode_stamped(r, 7) for r in raws]
    return np.array([r[0] for r in rows]), np.array([r[2][3:7] for r in rows])       # x, y, z, w


def test_tool_yaml_round_trips_through_the_replay(tmp_path, trials, fit02):
    imu, mag, truth, meta = trials[BROAD[0]]
    with bagio.open_reader(DATA / BROAD[0]) as r:
        raws = bagio.read_raw(r, {'/imu/data_raw': (bagio.IMU,)})['/imu/data_raw'][1]
    bag = _write_bag(tmp_path / 'distorted', imu.stamps, raws, distort(mag.fields))
    out = tmp_path / 'cal.yaml'
    r = _calibrate(bag, out)
    assert r.returncode == 0, r.stderr
    assert 'residual' in r.stdout and 'direction cells' in r.stdout and 'eigenvalue ratio' in r.stdout, r.stdout
    values, warnings = load_params_yaml(out)
    assert not warnings and set(values) == {'mag_hard_iron', 'mag_soft_iron'}
    # the YAML holds the fit exactly (repr round-trips a double) and passes the node's checks
    assert values == {k: validate(k, v) for k, v in cal_params(fit02).items()}
    r2 = _calibrate(bag, out)
    assert r2.returncode == 2 and 'exists' in r2.stderr
    # the replay reads it (a user adds their settings to the section)
    params = tmp_path / 'params.yaml'
    params.write_text(out.read_text() + '    correction: gravity_mag\n')
    got, _ = replay(bag, params, tmp_path / 'replayed')
    st, q = _poses(got['/attitude/pose'])
    bent = copy.copy(mag)
    bent.fields = distort(mag.fields)
    res = pipeline.run(imu, {'correction': 'gravity_mag', **values}, share_file('config', 'frames.yaml'), mag=bent)
    assert np.array_equal(st, res.stamps)
    assert np.abs(q - res.q[:, [1, 2, 3, 0]]).max() < 1e-12


def test_tool_refuses_a_planar_turn_and_writes_nothing(tmp_path):
    bag = tmp_path / 'turn'
    r = subprocess.run([sys.executable, '-m', 'frames_kin.tools.simulate', 'constant_rate', '--output', str(bag),
                        '--duration', '20', '--rate', '50'], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = tmp_path / 'cal.yaml'
    r = _calibrate(bag, out)
    assert r.returncode == 2 and 'too few directions' in r.stderr and 'nothing written' in r.stderr, r.stderr
    assert not out.exists() and not list(tmp_path.glob('.cal.yaml*'))
    r = _calibrate(bag, out, '--topic', '/nope')
    assert r.returncode == 2 and 'no topic /nope' in r.stderr, r.stderr


def test_node_applies_the_calibration(ros_node, tmp_path):
    # a tumble at 100 Hz with the known distortion in the messages' frame: the tool's YAML into
    # a real attitude_node process over DDS gives the replay's outputs, and the heading holds
    hz = 100.0
    stamps, gyro, f, m, Rt = simulate(40.0, hz, omega=lambda t: tuple(2.0 * x for x in wobble(t)))
    n = len(stamps)
    d = np.zeros((n, 37))
    d[:, 4] = -1.0                                      # no orientation
    d[:, 13:16], d[:, 25:28] = gyro * FLIP, f * FLIP
    bag = _write_bag(tmp_path / 'tumble', stamps, bagio.encode_stamped(stamps, 'imu_link', d), distort(m * FLIP))
    cal = tmp_path / 'cal.yaml'
    r = _calibrate(bag, cal)
    assert r.returncode == 0, r.stderr
    params = tmp_path / 'params.yaml'
    params.write_text(cal.read_text() + '    correction: gravity_mag\n')
    out, counts = replay(bag, params, tmp_path / 'replayed')
    counts = {k: counts.get(k, 0) for k in ('mag_applied', 'mag_rejected', 'mag_stale', 'awaiting_heading')} | counts
    node_out, diag, _ = through_node(ros_node, bag, params, n)
    same(node_out, out, diag, counts)
    uncal, _ = replay(bag, params_file(tmp_path / 'uncal.yaml', {'correction': 'gravity_mag'}), tmp_path / 'u')

    def heading(raws):
        st, q = _poses(raws)
        idx = np.searchsorted(stamps, st)
        late = (st - stamps[0]) * 1e-9 > 20.0                 # after the start-up
        return incl_head_deg(Rotation.from_quat(q), Rt[idx])[1][late].max()
    h_cal, h_uncal = heading(node_out['/attitude/pose']), heading(uncal['/attitude/pose'])
    assert h_cal < 2.0 and h_uncal > 5.0, (h_cal, h_uncal)


def test_defaults_touch_no_field_and_settings_are_warned_about():
    from frames_kin.core.config import config_warnings, defaults
    assert mc.from_params(defaults()) is None          # the node and the replay skip the correction
    cal = {'mag_hard_iron': [0.0, 0.0, 0.0], 'mag_soft_iron': [1.0, 0.1, 0, 0.1, 1.0, 0, 0, 0, 1.0]}
    assert any('no effect' in w and 'mag_soft_iron' in w for w in config_warnings({'correction': 'gravity', **cal}))
    assert not any('mag_' in w for w in config_warnings({'correction': 'gravity_mag', **cal}))
    assert any('tesla' in w for w in config_warnings({'correction': 'gravity_mag', 'mag_hard_iron': [20.0, 0, 0]}))
    # one field, as the node corrects it, equals the rows the replay corrects
    f = np.random.default_rng(3).normal(size=(5, 3)) * 3e-5
    c = mc.from_params(cal)
    rows = np.stack(mc.correct(c, f[:, 0], f[:, 1], f[:, 2]), axis=1)
    assert all(tuple(rows[k]) == mc.correct(c, *map(float, f[k])) for k in range(5))


def test_both_forms_correct_as_numpy_and_leave_a_zero_field_zero():
    # S (m - h) by numpy; a zero field (a driver's "no reading") stays zero in both forms, so the
    # filter counts it as mag_invalid instead of taking -S h for a field
    rng = np.random.default_rng(7)
    fields = rng.normal(0.0, 30e-6, (50, 3))
    fields[[3, 17]] = 0.0
    S = np.linalg.inv(D)
    cal = (tuple(H), tuple(S.ravel()))
    want = (fields - H) @ S.T
    want[[3, 17]] = 0.0
    got = mc.correct_fields(cal, fields)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-18)
    assert np.array_equal(got[[3, 17]], np.zeros((2, 3)))
    one = np.array([mc.correct_field(cal, tuple(f)) for f in fields.tolist()])
    assert np.array_equal(one, got)                   # the node's form: the same bits
    assert mc.correct_field(cal, (0.0, 0.0, 0.0)) == (0.0, 0.0, 0.0)
    assert not np.shares_memory(got, fields)
