# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-replay says the truth about what it did (issue 32, items 10, 20, 21, 23): an empty
magnetometer topic, a run where every sample is refused, a truth in a frame it does not know,
the heading it cannot observe under ``correction: gravity``, and a reader that goes away."""
import os
import subprocess
import sys

import numpy as np
from scipy.spatial.transform import Rotation

from frames_kin.core.frames.frames_config import load_frames
from frames_kin.tools import bagio
from frames_kin.tools.replay import main as replay
from frames_kin.tools.simulate import main as simulate
from support.env import REPO

FRAMES = REPO / 'config' / 'frames.yaml'


def _sim(tmp_path, name='sim', scenario='tumbling', extra=()):
    bag = tmp_path / name
    assert simulate([scenario, '-o', str(bag), '--duration', '4', '--rate', '100', '--rest', '1', *extra]) == 0
    return bag


def _copy(src, dst, drop=(), empty=(), truth_frame=None):
    """``src`` into ``dst`` with the topics ``drop`` left out, ``empty`` kept with no messages,
    and the truth's header.frame_id replaced by ``truth_frame``."""
    from rosbags.highlevel import AnyReader
    with AnyReader([src]) as r, bagio.AtomicBag(dst) as out:
        cons = [c for c in r.connections if c.topic not in drop]
        for c in cons:
            out.add(c.topic, c.msgtype)
        for c, t, raw in r.messages(connections=[c for c in cons if c.topic not in empty]):
            if truth_frame and c.topic == '/ground_truth/pose':
                m = r.deserialize(raw, c.msgtype)
                p, o = m.pose.position, m.pose.orientation
                stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                raw = bagio.encode_stamped(np.array([stamp]), truth_frame,
                                           np.array([[p.x, p.y, p.z, o.x, o.y, o.z, o.w]]))[0]
            out.write(c.topic, t, raw)
    return dst


def _params(tmp_path, **values):
    p = tmp_path / 'params.yaml'
    p.write_text('/**:\n  ros__parameters:\n' + ''.join(f'    {k}: {v}\n' for k, v in values.items()))
    return str(p)


def _poses(bag, topic='/attitude/pose'):
    with bagio.open_reader(bag) as r:
        return bagio.read_orientations(r, topic)


def test_an_empty_mag_topic_runs_gravity_only_with_a_warning(tmp_path, capsys):
    src = _sim(tmp_path)
    empty = _copy(src, tmp_path / 'empty_mag', empty=('/imu/mag',))
    absent = _copy(src, tmp_path / 'no_mag', drop=('/imu/mag',))
    params = _params(tmp_path, correction='gravity_mag')
    assert replay([str(empty), '--params', params, '-o', str(tmp_path / 'out_empty'), '--quiet']) == 0
    err = capsys.readouterr().err
    assert 'warning: correction gravity_mag but /imu/mag has no messages: gravity only' in err, err
    assert replay([str(absent), '--params', params, '-o', str(tmp_path / 'out_absent'), '--quiet']) == 0
    assert 'has no /imu/mag: gravity only' in capsys.readouterr().err
    # the oracle: the same as a bag without the topic, and as correction gravity itself but for
    # the first mag_max_age (0.5 s), held back waiting for a first field
    assert replay([str(src), '--params', _params(tmp_path, correction='gravity'), '-o', str(tmp_path / 'out_g'),
                   '--quiet']) == 0
    t_e, q_e, _ = _poses(tmp_path / 'out_empty')
    t_a, q_a, _ = _poses(tmp_path / 'out_absent')
    assert np.array_equal(t_e, t_a) and np.array_equal(q_e, q_a)
    t_g, q_g, _ = _poses(tmp_path / 'out_g')
    held = t_g - t_g[0] <= 500_000_000
    assert np.array_equal(t_e, t_g[~held]) and np.array_equal(q_e, q_g[~held])


def test_every_sample_refused_fails_and_writes_nothing(tmp_path, capsys):
    bag = _sim(tmp_path, extra=('--frame-id', 'no_such_frame'))
    with bagio.open_reader(bag) as r:
        n = len(bagio.read_imu(r, '/imu/data_raw').stamps)
    out_dir = tmp_path / 'outs'
    out_dir.mkdir()
    assert replay([str(bag), '-o', str(out_dir / 'o'), '--quiet']) == 2
    err = capsys.readouterr().err
    assert f'error: no attitude from the {n} IMU messages (counts: unknown_frame {n}); nothing written' in err, err
    assert list(out_dir.iterdir()) == []


def test_a_truth_frame_it_does_not_know_is_refused(tmp_path, capsys):
    src = _sim(tmp_path)
    bag = _copy(src, tmp_path / 'truth_world_enu', truth_frame='world_enu')
    known = load_frames(FRAMES).frames()
    aided = _params(tmp_path, correction='gravity')
    assert replay([str(bag), '--params', aided, '--truth-topic', '/ground_truth/pose']) == 2
    err = capsys.readouterr().err
    assert "the truth's header.frame_id 'world_enu' is not in the frames file" in err and '--truth-frame' in err, err
    assert f"(frames: {', '.join(known)})" in err
    # named, it is taken (the simulated truth is in ned): the inclination error is small
    assert replay([str(bag), '--params', aided, '--truth-topic', '/ground_truth/pose', '--truth-frame', 'ned',
                   '--tolerance-deg', '2']) == 0
    capsys.readouterr()
    # started from the truth with the gyro alone, the truth's world does not matter: a warning
    assert replay([str(bag), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                   '--tolerance-deg', '0.1']) == 0
    assert "warning: the truth's header.frame_id 'world_enu' is not in the frames file" in capsys.readouterr().err


def _inclination_deg(q_est, q_ref):
    # the independent oracle: the angle between the world's vertical seen in each body
    def down(q):
        return Rotation.from_quat(np.asarray(q)[:, [1, 2, 3, 0]]).inv().apply([0.0, 0.0, 1.0])
    c = np.clip(np.einsum('ij,ij->i', down(q_est), down(q_ref)), -1.0, 1.0)
    return np.degrees(np.arccos(c))


def test_correction_gravity_compares_the_inclination_only(tmp_path, capsys):
    # yaw starts 90 deg off (accelerometer levelling, yaw from initial_euler_deg): unobservable
    bag = _sim(tmp_path, scenario='constant_rate')
    params = _params(tmp_path, correction='gravity', initial_attitude_source='accelerometer',
                     initial_euler_deg='[0.0, 0.0, 90.0]')
    out = tmp_path / 'out'
    rc = replay([str(bag), '--params', params, '--truth-topic', '/ground_truth/pose', '--tolerance-deg', '1',
                 '-o', str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert 'inclination only: with correction gravity the heading is unobservable' in text
    assert 'within tolerance 1 deg (inclination)' in text
    t_e, q_e, _ = _poses(out)
    t_t, q_t, _ = _poses(bag, '/ground_truth/pose')
    common, ia, ib = np.intersect1d(t_e, t_t, return_indices=True)
    incl = _inclination_deg(q_e[ia], q_t[ib])           # imu_frd is frd in frames.yaml
    total = np.degrees(2 * np.arccos(np.clip(np.abs(np.einsum('ij,ij->i', q_e[ia], q_t[ib])), 0, 1)))
    assert total.max() > 80.0                           # what was compared before
    line = next(x for x in text.splitlines() if x.startswith('compare:') and 'samples against' in x)
    got_max = float(line.split('max ')[1].split(' deg')[0])
    got_rms = float(line.split('RMS ')[1].split(' deg')[0])
    assert abs(got_max - incl.max()) < 1e-4 and abs(got_rms - np.sqrt(np.mean(incl ** 2))) < 1e-4, (line, incl.max())
    # the regression case reports the same, and says what it compared
    from frames_kin.tools.regress.case import run_case
    res = run_case({'name': 'g', 'argv': [str(bag), '--params', params, '--truth-topic', '/ground_truth/pose',
                                          '--tolerance-deg', '1']})
    assert res['status'] == 'passed' and '(inclination)' in res['message'], res
    assert res['figures']['compared'] == 'inclination' and abs(res['figures']['max_deg'] - incl.max()) < 1e-4


def test_a_closed_stdout_ends_the_replay_quietly(tmp_path):
    bag = _sim(tmp_path)
    r_fd, w_fd = os.pipe()
    os.close(r_fd)                      # the reader is gone before the first line (`| head -0`)
    try:
        p = subprocess.run([sys.executable, '-m', 'frames_kin.tools.replay', str(bag), '-o', str(tmp_path / 'o')],
                           stdout=w_fd, stderr=subprocess.PIPE, text=True, timeout=120, cwd=REPO)
    finally:
        os.close(w_fd)
    assert p.returncode == 141 and p.stderr == '', (p.returncode, p.stderr)
    assert not (tmp_path / 'o').exists() and [x.name for x in tmp_path.iterdir()] == ['sim']
