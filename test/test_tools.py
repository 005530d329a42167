# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Bag tools: golden regression, real data, faults, simulator exactness, replay vs node."""
import shutil
import subprocess
import sys

import numpy as np
import pytest

from frames_kin.core.geometry import quaternion as Q
from frames_kin.core.motions import SCENARIOS
from frames_kin.tools import bagio
from frames_kin.tools.replay import main as replay
from frames_kin.tools.simulate import main as simulate
from support.env import REPO, require_data, require_ros

DATA = REPO / 'test' / 'data'


def read_pose(path, topic='/attitude/pose'):
    with bagio.open_reader(path) as r:
        return bagio.read_orientations(r, topic)


@pytest.mark.parametrize('name', sorted(SCENARIOS))
def test_scenario_rates_match_the_attitude(name):
    # w = 2 q* dq/dt by central differences: the "exact attitude" is exact for its rates
    t = np.linspace(0.3, 25.0, 60)
    h = 1e-6
    q, w = SCENARIOS[name](t)
    dq = (SCENARIOS[name](t + h)[0] - SCENARIOS[name](t - h)[0]) / (2 * h)
    w_fd = 2 * Q.multiply_arrays(q * np.array([1, -1, -1, -1]), dq)[:, 1:]
    np.testing.assert_allclose(w, w_fd, atol=1e-7)


def test_golden_coning(tmp_path, capsys):
    out = tmp_path / 'out'
    rc = replay([str(DATA / 'coning_100hz'), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                 '--tolerance-deg', '1e-3', '-o', str(out), '--quiet'])
    assert rc == 0
    t_new, q_new, frame = read_pose(out)
    t_ref, q_ref, _ = read_pose(DATA / 'coning_100hz_ref')
    assert frame == 'ned' and np.array_equal(t_new, t_ref)
    assert np.max(np.degrees(Q.angle_between(q_new, q_ref))) < 1e-10
    # with the reference bag as the reference: within 1e-9 deg
    assert replay([str(DATA / 'coning_100hz'), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                   '--compare', str(DATA / 'coning_100hz_ref'), '--tolerance-deg', '1e-9']) == 0
    # all output topics, same stamps as the input
    with bagio.open_reader(out) as r:
        topics = {c.topic: c.msgtype for c in r.connections}
        imu = bagio.read_imu(r, '/imu/data')
        eul = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(
            connections=[c for c in r.connections if c.topic == '/attitude/euler'])]
    assert topics == {'/attitude/pose': bagio.POSE, '/attitude/euler': bagio.V3STAMPED,
                      '/attitude/twist': bagio.TWIST, '/imu/data': bagio.IMU, '/attitude/pose_enu': bagio.POSE}
    assert np.array_equal(imu.stamps, t_ref)
    from frames_kin.core.geometry.euler import euler321_from_quaternion
    for m, q in zip(eul, q_new):
        assert (m.vector.x, m.vector.y, m.vector.z) == pytest.approx(euler321_from_quaternion(tuple(q)), abs=1e-12)


def test_golden_noisy_with_bias_from_rest(tmp_path):
    out = tmp_path / 'out'
    rc = replay([str(DATA / 'tumbling_noisy'), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                 '--bias-from-rest', '0.9', '--tolerance-deg', '0.1', '-o', str(out), '--quiet'])
    assert rc == 0
    _, q_new, _ = read_pose(out)
    _, q_ref, _ = read_pose(DATA / 'tumbling_noisy_ref')
    assert np.max(np.degrees(Q.angle_between(q_new, q_ref))) < 1e-10


def test_tolerance_exit_codes():
    args = [str(DATA / 'coning_100hz'), '--truth-topic', '/ground_truth/pose']
    assert replay(args + ['--tolerance-deg', '0.5']) == 1          # not initialised from truth: 10 deg off
    assert replay(args + ['--init-from-truth', '--tolerance-deg', '0.5']) == 0


def test_compare_exits_1_on_a_real_difference(tmp_path, capsys):
    # a reference made with another integrator differs by about 1e-3 deg: outside 1e-9
    p = tmp_path / 'p.yaml'
    p.write_text('/**:\n  ros__parameters:\n    integrator: exp\n')
    ref = tmp_path / 'ref_exp'
    assert replay([str(DATA / 'coning_100hz'), '--params', str(p), '-o', str(ref), '--quiet']) == 0
    capsys.readouterr()
    assert replay([str(DATA / 'coning_100hz'), '--compare', str(ref), '--tolerance-deg', '1e-9']) == 1
    out = capsys.readouterr().out
    assert 'OUTSIDE tolerance 1e-09 deg' in out
    got = float(out.split('max ')[1].split(' deg')[0])
    assert 1e-4 < got < 1.0, out
    assert replay([str(DATA / 'coning_100hz'), '--compare', str(ref), '--tolerance-deg', str(2 * got)]) == 0


def test_deterministic(tmp_path):
    for k in (1, 2):
        assert replay([str(DATA / 'tumbling_noisy'), '-o', str(tmp_path / f'o{k}'), '--quiet']) == 0
    assert np.array_equal(read_pose(tmp_path / 'o1')[1], read_pose(tmp_path / 'o2')[1])


def test_sqlite3_output_and_plot(tmp_path):
    out, png = tmp_path / 'o', tmp_path / 'p.png'
    assert replay([str(DATA / 'coning_100hz'), '-o', str(out), '--storage', 'sqlite3', '--quiet',
                   '--truth-topic', '/ground_truth/pose', '--plot', str(png)]) == 0
    assert any(p.suffix == '.db3' for p in out.iterdir())
    assert png.read_bytes()[:4] == b'\x89PNG' and png.stat().st_size > 20000
    assert leftovers(tmp_path) == ['o', 'p.png']            # no temporary file left


def test_plot_holds_the_plotted_data_and_breaks_at_wraps():
    # the figure's lines hold the Euler angles of both attitudes; a roll that wraps through
    # +-180 deg gets a gap, not a vertical stroke across the panel
    from frames_kin.core.geometry.euler import quaternion_from_euler321
    from frames_kin.tools import compare
    t = np.linspace(0.0, 4.0, 401)
    roll = np.radians(170.0 + 20.0 * t)                      # crosses 180 deg at t = 0.5 s
    q_ref = np.array([quaternion_from_euler321(r, 0.1, -0.2) for r in roll])
    q_est = np.array([quaternion_from_euler321(r + 0.01, 0.1, -0.2) for r in roll])
    err = np.degrees(Q.angle_between(q_est, q_ref))
    fig = compare.figure(t, q_est, q_ref, err, 'truth')
    try:
        ref_line, est_line = fig.axes[0].lines[:2]
        y = ref_line.get_ydata()
        finite = y[np.isfinite(y)]
        assert np.isnan(y).sum() >= 1 and np.all(np.abs(np.diff(finite[:40])) < 5.0)
        want = np.degrees(roll)
        np.testing.assert_allclose((finite - want + 180.0) % 360.0 - 180.0, 0.0, atol=1e-9)
        assert len(est_line.get_xdata()) == len(y)
        np.testing.assert_allclose(fig.axes[3].lines[0].get_ydata(), err)
        np.testing.assert_allclose(fig.axes[1].lines[0].get_ydata(), np.degrees(0.1), atol=1e-9)
    finally:
        import matplotlib.pyplot as plt
        plt.close(fig)
    # estimators run beside it: their errors in the error panel, with their labels
    fig = compare.figure(t, q_est, q_ref, err, 'truth', [('gyro only', t[::2], 3.0 * err[::2])])
    try:
        other = fig.axes[3].lines[1]
        assert other.get_label() == 'gyro only'
        np.testing.assert_allclose(other.get_xdata(), t[::2])
        np.testing.assert_allclose(other.get_ydata(), 3.0 * err[::2])
    finally:
        plt.close(fig)


# --- faults: exit 2, clear message, nothing left behind --------------------------------------------

def leftovers(folder):
    return sorted(p.name for p in folder.iterdir())


def test_missing_topic_lists_topics(tmp_path, capsys):
    assert replay([str(DATA / 'coning_100hz'), '--imu-topic', '/nope', '-o', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert '/nope is not in the bag' in err and '/imu/data_raw (sensor_msgs/msg/Imu)' in err
    assert leftovers(tmp_path) == []


def test_wrong_type(tmp_path, capsys):
    assert replay([str(DATA / 'coning_100hz'), '--imu-topic', '/ground_truth/pose', '-o', str(tmp_path / 'o')]) == 2
    assert 'expected sensor_msgs/msg/Imu' in capsys.readouterr().err
    assert leftovers(tmp_path) == []


def test_existing_output_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / 'o'
    out.mkdir()
    (out / 'keep.txt').write_text('mine')
    assert replay([str(DATA / 'coning_100hz'), '-o', str(out), '--quiet']) == 2
    assert '--overwrite' in capsys.readouterr().err and (out / 'keep.txt').read_text() == 'mine'
    assert replay([str(DATA / 'coning_100hz'), '-o', str(out), '--overwrite', '--quiet']) == 0
    assert not (out / 'keep.txt').exists() and (out / 'metadata.yaml').exists()


def test_unwritable_output(tmp_path, capsys):
    (tmp_path / 'a_file').write_text('in the way')
    assert replay([str(DATA / 'coning_100hz'), '-o', str(tmp_path / 'a_file' / 'out')]) == 2
    assert 'not writable' in capsys.readouterr().err
    assert leftovers(tmp_path) == ['a_file']
    # missing folders are made for a writable place
    assert replay([str(DATA / 'coning_100hz'), '-o', str(tmp_path / 'new' / 'dir' / 'out'), '--quiet']) == 0
    assert (tmp_path / 'new' / 'dir' / 'out' / 'metadata.yaml').exists()


@pytest.mark.parametrize('extra,pattern', [
    (['--plot', 'P'], '--plot needs --compare or --truth-topic'),          # left its output bag behind
    (['--tolerance-deg', '1'], '--tolerance-deg needs --compare'),          # was silently ignored
    (['--at', '5'], '--at needs --compare'),
    (['--truth-topic', '/ground_truth/pose', '--plot', 'F/p.png'], '--plot: folder'),
    (['--truth-topic', '/ground_truth/pose', '--at', '1,200'], '--at 200 s: past the compared data'),
    (['--truth-topic', '/ground_truth/pose', '--bias-from-rest', '10'], 'is not shorter than the IMU data'),
    (['--estimate-time-offset'], '--estimate-time-offset needs --truth-topic'),
])
def test_bad_options_exit_2_before_writing_anything(tmp_path, capsys, extra, pattern):
    # found in use: each of these wrote an output, ignored the option or exited 0
    (tmp_path / 'F').write_text('a file where a folder should be')
    extra = [str(tmp_path / 'p.png') if a == 'P' else (str(tmp_path / a) if a.startswith('F/') else a) for a in extra]
    rc = replay([str(DATA / 'coning_100hz'), '-o', str(tmp_path / 'o'), '--quiet'] + extra)
    err = capsys.readouterr().err
    assert rc == 2 and pattern in err, err
    assert leftovers(tmp_path) == ['F']


def test_unparsable_options_exit_2_with_a_message():
    for args in (['--at', '5,abc'], ['--at', '-1'], ['--tolerance-deg', 'nan'], ['--bias-from-rest', '0']):
        r = subprocess.run([sys.executable, '-m', 'frames_kin.tools.replay', str(DATA / 'coning_100hz'),
                            '--truth-topic', '/ground_truth/pose'] + args, capture_output=True, text=True,
                           timeout=60, cwd=REPO)
        assert r.returncode == 2 and 'error:' in r.stderr and 'Traceback' not in r.stderr, (args, r.stderr)


@pytest.mark.parametrize('args', [['--duration', 'inf'], ['--rate', 'nan'], ['--duration', '1e9', '--rate', '1000']])
def test_simulate_refuses_impossible_sizes(tmp_path, args):
    r = subprocess.run([sys.executable, '-m', 'frames_kin.tools.simulate', 'coning', '-o', str(tmp_path / 'b')] + args,
                       capture_output=True, text=True, timeout=60, cwd=REPO)
    assert r.returncode == 2 and 'error:' in r.stderr and 'Traceback' not in r.stderr, r.stderr
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize('damage', ['truncate', 'garbage', 'no_metadata'])
def test_corrupt_or_truncated_bag(tmp_path, capsys, damage):
    bag = tmp_path / 'bag'
    shutil.copytree(DATA / 'coning_100hz', bag)
    mcap = next(bag.glob('*.mcap'))
    data = mcap.read_bytes()
    if damage == 'truncate':
        mcap.write_bytes(data[:len(data) // 2])
    elif damage == 'garbage':
        mcap.write_bytes(data[:200] + bytes(range(256)) * 40 + data[200 + 10240:])
    else:
        (bag / 'metadata.yaml').unlink()
    out = tmp_path / 'out'
    rc = replay([str(bag), '-o', str(out), '--quiet'])
    assert rc == 2, capsys.readouterr()
    assert 'error:' in capsys.readouterr().err
    assert not out.exists() and leftovers(tmp_path) == ['bag']


def test_bad_params_file(tmp_path, capsys):
    p = tmp_path / 'p.yaml'
    p.write_text('attitude_node:\n  ros__parameters:\n    integrator: rk45\n')
    assert replay([str(DATA / 'coning_100hz'), '--params', str(p), '-o', str(tmp_path / 'o')]) == 2
    assert "'integrator'" in capsys.readouterr().err
    # an unknown key is warned about with the closest name, as the node warns (and goes on)
    p.write_text('attitude_node:\n  ros__parameters:\n    integratr: exp\n')
    assert replay([str(DATA / 'coning_100hz'), '--params', str(p), '-o', str(tmp_path / 'o')]) == 0
    err = capsys.readouterr().err
    assert "unknown parameters 'integratr' (did you mean 'integrator'?)" in err, err


def test_cli_help_and_version():
    for mod in ('replay', 'simulate', 'play'):
        r = subprocess.run([sys.executable, '-m', f'frames_kin.tools.{mod}', '--help'], capture_output=True,
                           text=True, timeout=60, cwd=REPO)
        assert r.returncode == 0 and 'usage:' in r.stdout
        r = subprocess.run([sys.executable, '-m', f'frames_kin.tools.{mod}', '--version'], capture_output=True,
                           text=True, timeout=60, cwd=REPO)
        assert r.returncode == 0 and '0.1.0' in r.stdout


# --- the simulator ---------------------------------------------------------------------------------

@pytest.mark.parametrize('scenario', sorted(SCENARIOS))
def test_simulated_bags_replay_to_their_truth(tmp_path, scenario):
    bag = tmp_path / scenario
    assert simulate([scenario, '-o', str(bag), '--duration', '4', '--rate', '200']) == 0
    assert replay([str(bag), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                   '--tolerance-deg', '1e-3']) == 0


def test_simulator_noise_bias_quantisation(tmp_path):
    bag = tmp_path / 'b'
    assert simulate(['constant_rate', '-o', str(bag), '--duration', '2', '--gyro-bias', '0.1,0,0',
                     '--quantization', '0.01', '--gyro-noise', '0.001', '--seed', '3']) == 0
    with bagio.open_reader(bag) as r:
        imu = bagio.read_imu(r, '/imu/data_raw')
    q = imu.rates / 0.01
    np.testing.assert_allclose(q, np.round(q), atol=1e-9)
    np.testing.assert_allclose(imu.rates.mean(axis=0), np.array([0.3, -0.2, 0.5]) + [0.1, 0, 0], atol=0.01)
    assert simulate(['coning', '-o', str(bag)]) == 2                      # exists


def test_simulator_seed_and_noise_statistics(tmp_path):
    # no quantisation here, so the noise is seen as it is drawn: std and mean per axis, whiteness,
    # the same samples for the same seed and other ones for another seed
    def rates(name, seed):
        b = tmp_path / name
        assert simulate(['constant_rate', '-o', str(b), '--duration', '100', '--rate', '100', '--gyro-noise', '0.02',
                         '--seed', str(seed)]) == 0
        with bagio.open_reader(b) as r:
            return bagio.read_imu(r, '/imu/data_raw').rates - np.array([0.3, -0.2, 0.5])
    a, a2, b = rates('a', 5), rates('a2', 5), rates('b', 6)
    assert np.array_equal(a, a2) and not np.allclose(a, b)
    n = len(a)
    assert n == 10001
    np.testing.assert_allclose(a.std(axis=0), 0.02, rtol=4 * 0.02 / np.sqrt(2 * n) / 0.02)   # 4 sigma of the std
    np.testing.assert_allclose(a.mean(axis=0), 0.0, atol=4 * 0.02 / np.sqrt(n))
    lag1 = [np.corrcoef(a[:-1, i], a[1:, i])[0, 1] for i in range(3)]
    assert max(abs(x) for x in lag1) < 4 / np.sqrt(n)                    # white


# --- real data ---------------------------------------------------------------------------------------

def real_at(meta, secs):
    """--at times (s after the first compared sample) of motion start + secs."""
    t_motion = meta['motion_start']['time_s']
    gt_first = meta['topics']['/ground_truth/pose']['first_stamp_ns'] - meta['timing']['start_epoch_s'] * 10 ** 9
    return [t_motion - gt_first * 1e-9 + s for s in secs]


def replay_errors(capsys, args):
    rc = replay(args + ['--quiet'])
    out = capsys.readouterr().out
    assert rc == 0, out
    return [float(line.rsplit(':', 1)[1].split()[0]) for line in out.splitlines() if line.startswith('compare: at')]


@pytest.mark.parametrize('name', ['broad_02_undisturbed_slow_rotation_B', 'broad_11_undisturbed_slow_translation_B',
                                  'repoimu_tstick'])
def test_replay_reproduces_the_data_readme_figures(name, capsys, tmp_path):
    # the tool, not only the harness: exp with the rest-period bias from the first truth sample
    import yaml
    from support.realdata import README_FIGURES
    data = require_data()
    meta = yaml.safe_load((data / name / 'truth_meta.yaml').read_text())
    params = tmp_path / 'p.yaml'
    bx, by, bz = meta['rest_period']['gyro_bias_rad_s']          # imu_link (FLU) axes -> frd
    params.write_text('/**:\n  ros__parameters:\n    integrator: exp\n    gyro_bias: %r\n' % ([bx, -by, -bz],))
    want = README_FIGURES[name]
    at = real_at(meta, (10, 30, 60, 120)[:len(want)])
    errs = replay_errors(capsys, [str(data / name), '--params', str(params), '--truth-topic', '/ground_truth/pose',
                                  '--init-from-truth', '--at', ','.join(f'{a:.4f}' for a in at)])
    assert len(errs) == len(want)
    for e, w in zip(errs, want):
        assert abs(e - w) <= 0.01, (errs, want)


# Change detection, not accuracy: the default replay with the node's own rest-period rule
# (--bias-from-rest S from the start of the bag), figures of docs/accuracy.md at 10/30/60 s.
REAL = {'broad_02_undisturbed_slow_rotation_B': (40.0, (1.23, 1.43, 3.82)),
        'broad_11_undisturbed_slow_translation_B': (32.0, (1.07, 2.47, 3.90)),
        'repoimu_tstick': (3.0, (1.31, 1.31, 1.19))}


@pytest.mark.parametrize('name', sorted(REAL))
def test_change_detection_replay_with_bias_from_rest(name, capsys):
    import yaml
    data = require_data()
    meta = yaml.safe_load((data / name / 'truth_meta.yaml').read_text())
    rest, published = REAL[name]
    errs = replay_errors(capsys, [str(data / name), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                                  '--bias-from-rest', str(rest),
                                  '--at', ','.join(f'{a:.4f}' for a in real_at(meta, (10, 30, 60)))])
    assert len(errs) == 3
    for e, p in zip(errs, published):
        assert abs(e - p) <= 0.02, (errs, published)


# the node against the replay over DDS: test_node_equals_replay.py

def test_readme_main_job_demo(tmp_path):
    # the README's first command runs this end to end (simulate, node, play, record, services, report)
    require_ros()
    r = subprocess.run([sys.executable, '-m', 'frames_kin.tools.demo', '--out', str(tmp_path), '--duration', '8'],
                       cwd=REPO, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stdout + r.stderr
    assert 'demo: OK' in r.stdout and 'transform_vector VELOCITY' in r.stdout
    assert (tmp_path / 'attitude.png').stat().st_size > 20000 and (tmp_path / 'node_output' / 'metadata.yaml').exists()


@pytest.mark.parametrize('bag', ['golden', 'real'])
def test_fast_mcap_reader_equals_rosbags(bag, tmp_path):
    from frames_kin.tools.fastmcap import McapFormatError, read_payloads, read_topics
    path = DATA / 'coning_100hz' if bag == 'golden' else require_data() / 'repoimu_tstick'   # real: zstd chunks
    topics = {'/imu/data_raw', '/ground_truth/pose'}
    fast = read_payloads(next(path.glob('*.mcap')), topics)
    indexed = read_topics(next(path.glob('*.mcap')), topics)
    with bagio.open_reader(path) as r:
        ref = {t: [] for t in topics}
        for con, ts, raw in r.messages(connections=[c for c in r.connections if c.topic in topics]):
            ref[con.topic].append((ts, bytes(raw)))
    for t in topics:
        assert sorted(fast[t]) == sorted(ref[t]) and len(fast[t]) > 100
        lt, block = indexed[t]                 # fixed-size messages: one (N, L) block, in file order
        assert isinstance(block, np.ndarray) and block.shape[0] == len(fast[t])
        assert list(zip(lt.tolist(), (row.tobytes() for row in block))) == fast[t]
    data = next(path.glob('*.mcap')).read_bytes()
    trunc = tmp_path / '_trunc.mcap'
    trunc.write_bytes(data[:len(data) // 2])
    for reader in (read_payloads, read_topics):
        with pytest.raises(McapFormatError):
            reader(trunc, topics)


def test_fast_mcap_reader_messages_of_varying_length(tmp_path):
    # frame ids of two lengths on one topic (a list of bytes, not a block) and a second topic
    # interleaved with it: the indexed reader gives what rosbags reads, in file order
    from rosbags.rosbag2 import StoragePlugin, Writer
    from frames_kin.tools.fastmcap import read_topics
    ts = bagio.typestore()
    names = ('sensor_msgs/msg/Imu', 'std_msgs/msg/Header', 'builtin_interfaces/msg/Time')
    Imu, Header, Time = (ts.types[n] for n in names)
    z3, z9 = ts.types['geometry_msgs/msg/Vector3'](0.0, 0.0, 0.0), np.zeros(9)
    q = ts.types['geometry_msgs/msg/Quaternion'](0.0, 0.0, 0.0, 1.0)
    bag = tmp_path / 'mixed'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        a = w.add_connection('/imu/data_raw', Imu.__msgtype__, typestore=ts)
        b = w.add_connection('/other', Imu.__msgtype__, typestore=ts)
        for k in range(500):
            m = Imu(Header(Time(1, k), 'imu' if k % 3 else 'imu_link_long'), q, z9, z3, z9, z3, z9)
            w.write(a if k % 7 else b, 1000 + k, ts.serialize_cdr(m, Imu.__msgtype__))
    mcap = next(bag.glob('*.mcap'))
    got = read_topics(mcap, {'/imu/data_raw', '/other'})
    with bagio.open_reader(bag) as r:
        for con in r.connections:
            want = [(t, bytes(raw)) for _, t, raw in r.messages(connections=[con])]
            lt, msgs = got[con.topic]
            assert isinstance(msgs, list) and list(zip(lt.tolist(), msgs)) == want and len(want) > 50


def test_sqlite3_and_ros1_input_bags(tmp_path):
    # rosbag2 sqlite3 input: the replay's own sqlite3 output, its /imu/data topic as the input
    out = tmp_path / 'sq'
    assert replay([str(DATA / 'coning_100hz'), '-o', str(out), '--storage', 'sqlite3', '--quiet']) == 0
    assert replay([str(out), '--imu-topic', '/imu/data', '-o', str(tmp_path / 'sq_out'), '--quiet']) == 0
    # a ROS 1 bag with the same Imu messages (ROS 1 serialization), through rosbags' reader
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.typesys import get_typestore, Stores
    ts1 = get_typestore(Stores.ROS1_NOETIC)
    ts2 = bagio.typestore()
    ros1 = tmp_path / 'in.bag'
    with bagio.open_reader(DATA / 'coning_100hz') as r, Writer1(ros1) as w:
        con = w.add_connection('/imu/data_raw', bagio.IMU, typestore=ts1)
        for c, ts, raw in r.messages(connections=[c for c in r.connections if c.topic == '/imu/data_raw']):
            w.write(con, ts, ts2.cdr_to_ros1(bytes(raw), bagio.IMU))
    assert replay([str(ros1), '-o', str(tmp_path / 'r1_out'), '--quiet']) == 0
    assert replay([str(DATA / 'coning_100hz'), '-o', str(tmp_path / 'r2_out'), '--quiet']) == 0
    _, q1, _ = read_pose(tmp_path / 'r1_out')
    _, q2, _ = read_pose(tmp_path / 'r2_out')
    np.testing.assert_array_equal(q1, q2)


def test_a_rosbag2_folder_named_dot_bag_is_read_as_rosbag2(tmp_path):
    # rosbags alone takes any name ending .bag for ROS 1 ("Is a directory"); the ROS 1 file of
    # the test above still reads as ROS 1
    named = tmp_path / 'rec.bag'
    shutil.copytree(DATA / 'coning_100hz', named)
    assert replay([str(named), '-o', str(tmp_path / 'a'), '--quiet']) == 0
    assert replay([str(DATA / 'coning_100hz'), '-o', str(tmp_path / 'b'), '--quiet']) == 0
    for f in ('bag.mcap', 'metadata.yaml'):
        assert (tmp_path / 'a' / f).read_bytes() == (tmp_path / 'b' / f).read_bytes()
