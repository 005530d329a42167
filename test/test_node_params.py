# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node's parameters through ROS: changes while data flows (every parameter, every
method, compiled and pure-Python paths), types as ROS hands them over, behaviour that must
change, refusals with reasons, conflicting settings, namespaces, diagnostics."""
import math
import subprocess

import numpy as np
import pytest

from frames_kin.core.attitude.integrator import METHODS
from frames_kin.core.geometry import quaternion as Q
from frames_kin.core.geometry.euler import quaternion_from_euler321
from frames_kin.core.geometry.kinematics import earth_rate_ned
from frames_kin.ros.params import coerce, PARAMETERS
from support.env import REPO, require_ros
from support.rosclient import offline, quat, Running, stamp_ns, stream
from support.rosproc import NodeProcess

T0 = 1_800_000_000_000_000_000


@pytest.fixture(scope='module')
def ros():
    require_ros()
    import rclpy
    from rclpy.node import Node
    rclpy.init()
    node = Node('frames_kin_param_client')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


# A changed value for every runtime-settable parameter (types as `ros2 param set` sends them).
CHANGES = [
    ('rate_model', 'average'), ('gyro_time_offset', -0.004), ('initial_euler_deg', [0, 0, 90]),
    ('initial_quaternion', [1.0, 0.0, 0.0, 0.0]), ('leveling_duration', 1), ('gyro_bias', [0.001, 0.0, -0.001]),
    ('stationarity_max_std', 0.5), ('earth_rate', True), ('latitude_deg', 45), ('constant_dt', 0.005),
    ('constant_dt', 0.0), ('max_dt', 0.25), ('time_jump_threshold', 2.0), ('max_rate', 30),
    ('dcm_orthonormalize_every', 5), ('imu_frame', 'imu_frd'), ('imu_frame', ''), ('mag_frame', 'imu_frd'),
    ('mag_frame', ''),
    ('imu_data_world_frame', 'ned'), ('publish_enu', False), ('orientation_stddev', 0.02),
    ('no_data_timeout', 2.0), ('output_decimation', 2), ('output_decimation', 1), ('rate_model', 'instantaneous'),
    ('expected_rate', 200), ('rate_tolerance', 0.2),
    ('initial_attitude_source', 'euler'), ('bias_estimation_duration', 0.0),
    # the aiding's settings (correction itself is read-only)
    ('magnetic_declination_deg', 3), ('accel_time_constant', 2.0), ('mag_time_constant', 5),
    ('mag_bias_time_constant', 0.0), ('mag_bias_time_constant', 12),
    ('accel_rejection_deg', 10.0), ('accel_rejection_time', 1.0), ('accel_release_velocity', 0.3),
    ('online_bias', False), ('online_bias', True), ('bias_sigma_init', 0.01), ('bias_forgetting_time', 50),
    ('bias_clip', 0.05), ('bias_sigma_motion', 0.002), ('bias_vertical_factor', 0.001), ('bias_sigma_rest', 0.001),
    ('rest_time_constant', 1), ('rest_gyro_threshold', 0.05), ('rest_accel_threshold', 0.4),
    ('rest_min_duration', 2), ('mag_rejection', False), ('mag_norm_threshold', 0.2), ('mag_dip_threshold_deg', 5),
    ('mag_max_rejection_time', 30), ('mag_new_min_rate', 0.0), ('mag_max_age', 1), ('accel_stddev_floor_deg', 1),
    ('mag_stddev_floor_deg', 3), ('mag_hard_iron', [1e-6, 0, -2e-6]),
    ('mag_soft_iron', [1.1, 0, 0, 0, 0.9, 0, 0, 0, 1]),
]


def test_every_runtime_parameter_is_in_the_sweep():
    runtime = {n for n, v in PARAMETERS.items() if not v[2]} - {'integrator'}
    assert runtime == {n for n, _ in CHANGES}, runtime ^ {n for n, _ in CHANGES}


def test_the_shipped_params_file_lists_every_parameter_at_its_default():
    # The README says config/params.yaml lists every parameter with its default; found in use,
    # output_decimation was missing. Read-only ones say so in their comment or section.
    import yaml
    text = (REPO / 'config' / 'params.yaml').read_text()
    values = yaml.safe_load(text)['/**']['ros__parameters']
    assert set(values) == set(PARAMETERS), set(values) ^ set(PARAMETERS)
    for name, (default, *_rest) in PARAMETERS.items():
        assert coerce(name, values[name]) == default, (name, values[name], default)
    section = ''
    for line in text.splitlines():
        if line.strip().startswith('#'):
            section = line
        key = line.split(':', 1)[0].strip()
        if key in PARAMETERS and PARAMETERS[key][2]:
            assert 'read-only' in line or 'read-only' in section, line


@pytest.mark.parametrize('pure,correction', [(False, 'none'), (True, 'none'), (False, 'gravity_mag')],
                         ids=['compiled', 'pure_python', 'compiled_gravity_mag'])
def test_parameter_changes_while_streaming_never_kill_the_node(ros, pure, correction):
    # Found in use: SetParameters max_rate / integrator while IMU data flowed answered
    # successful, then the node died on the next sample (AttributeError, IndexError).
    # gravity_mag: the compiled filter step across every change (the gate hands it to the
    # Python step and back: test_filter_kernel holds the two equal across the same changes)
    env = {'FRAMES_KIN_PURE_PYTHON': '1'} if pure else {}
    n = Running(ros, '-p', f'correction:={correction}', env=env)
    try:
        c = n.c
        t0 = T0
        for method in METHODS:
            r = c.set_params(integrator=method)
            assert r[0].successful, r[0].reason
            for name, value in CHANGES:
                r = c.set_params(**{name: value})
                assert r[0].successful, (method, name, value, r[0].reason)
                samples = stream(6, t0=t0)
                t0 += 40_000_000
                c.send_stream(samples, timeout=5.0, expect=0)
                assert n.proc.proc.poll() is None, (method, name, n.proc.err)
            # the node still integrates: a pose for the last sample, at its stamp
            samples = stream(10, t0=t0)
            t0 += 100_000_000
            assert c.send_stream(samples)
            assert stamp_ns(c.pose[-1].header) == samples[-1][0]
        assert int(c.values().get('count_accepted', 0)) > 500
    finally:
        err = n.close()
    assert '[ERROR]' not in err


def test_array_and_integer_parameters_are_accepted_as_ros_sends_them(ros):
    # rclpy hands double arrays over as array.array: they were always refused ("must be a list")
    n = Running(ros, '-p', 'max_rate:=35', '-p', 'initial_euler_deg:=[0,0,90]')
    try:
        c = n.c
        assert c.get_param('max_rate') == 35.0 and isinstance(c.get_param('max_rate'), float)
        assert list(c.get_param('initial_euler_deg')) == [0.0, 0.0, 90.0]
        assert c.send_stream([(T0, (0.0, 0.0, 0.0))])
        q90 = quaternion_from_euler321(0.0, 0.0, math.radians(90))
        assert Q.angle_between(quat(c.pose[-1].pose.orientation), q90) < 1e-12     # the integer yaw took effect
        for name, value in (('initial_euler_deg', [1.0, 2.0, 3.0]), ('initial_euler_deg', [0, 0, 45]),
                            ('gyro_bias', [0.01, 0.0, 0.0]), ('initial_euler_deg', [0.0, 0.0, 0.0]),
                            ('initial_quaternion', [0.0, 0.0, 0.0, 1.0])):
            r = c.set_params(**{name: value})
            assert r[0].successful, (name, r[0].reason, c.get_param('initial_attitude_source'))
        # gyro_bias applies at once: a gyro reading exactly that bias leaves the attitude still
        samples = [(T0 + 1_000_000_000 + k * 5_000_000, (0.01, 0.0, 0.0)) for k in range(100)]
        assert c.send_stream(samples)
        q_a = quat(c.pose[-100].pose.orientation)
        assert Q.angle_between(quat(c.pose[-1].pose.orientation), q_a) < 1e-12
        assert c.spin(5.0, lambda: c.values().get('bias_rad_s') == '0.01 0 0'), c.values()
    finally:
        n.close()


def test_runtime_changes_change_behaviour(ros):
    n = Running(ros)
    try:
        c = n.c
        t0 = T0
        samples = stream(40, t0=t0)
        assert c.send_stream(samples)
        # imu_frame: the same messages (frame_id imu_link, FLU axes) read as FRD axes
        assert c.set_params(imu_frame='imu_frd')[0].successful
        more = stream(40, t0=t0 + 1_000_000_000)
        assert c.send_stream(more)
        q_first = quat(c.pose[-40].pose.orientation)
        ref, _ = offline(more, frame='imu_frd', q0=None)
        rel = Q.multiply(Q.conjugate(q_first), quat(c.pose[-1].pose.orientation))
        rel_ref = Q.multiply(Q.conjugate(ref[0][0]), ref[-1][0])
        ref_flu, _ = offline(more, frame='imu_link')
        rel_flu = Q.multiply(Q.conjugate(ref_flu[0][0]), ref_flu[-1][0])
        assert Q.angle_between(rel, rel_ref) < 1e-3 < Q.angle_between(rel, rel_flu)
        assert n.proc.wait_for("imu_frame 'imu_frd' overrides header.frame_id 'imu_link'", 5.0)
        assert c.set_params(imu_frame='')[0].successful
        # imu_data_world_frame ned: imu/data is imu_link in ned
        assert c.set_params(imu_data_world_frame='ned')[0].successful
        s = t0 + 2_000_000_000
        assert c.send_stream([(s, (0.0, 0.0, 0.0))])
        assert c.spin(3.0, lambda: stamp_ns(c.imu[-1].header) == s)
        q_pose = quat(c.pose[-1].pose.orientation)
        want = Q.multiply(q_pose, (0.0, 1.0, 0.0, 0.0))            # frd -> imu_link: 180 deg about x
        assert Q.angle_between(quat(c.imu[-1].orientation), want) < 1e-12
        # orientation_stddev into the covariance; publish_enu false stops attitude/pose_enu
        assert c.set_params(orientation_stddev=0.05, publish_enu=False)[0].successful
        n_enu = len(c.enu)
        s += 5_000_000
        assert c.send_stream([(s, (0.0, 0.0, 0.0))])
        assert c.spin(3.0, lambda: stamp_ns(c.imu[-1].header) == s)
        assert c.imu[-1].orientation_covariance[0] == pytest.approx(0.0025)
        c.spin(0.5)
        assert len(c.enu) == n_enu
        # constant_dt: every sample is one 10 ms step, whatever its stamp
        assert c.set_params(constant_dt=0.01, integrator='exp')[0].successful
        q0 = quat(c.pose[-1].pose.orientation)
        s += 1_000_000
        assert c.send_stream([(s + k, (0.0, 0.0, 1.0)) for k in range(1, 11)])   # stamps 1 ns apart
        rel = Q.multiply(Q.conjugate(q0), quat(c.pose[-1].pose.orientation))
        # imu_link is FLU: a +z rate is -z in frd; 10 steps of 10 ms at 1 rad/s (the first
        # holds the rate of the last sample before the change: 0)
        assert Q.angle_between(rel, Q.quaternion_from_rotation_vector((0.0, 0.0, -0.09))) < 1e-9
        assert c.set_params(constant_dt=0.0)[0].successful
        # earth_rate: a level gyro at rest measuring the Earth rate (frd = ned) stays still
        assert c.set_params(earth_rate=True, latitude_deg=45.0, imu_frame='imu_frd')[0].successful
        assert c.call(c.reset, c.Trigger.Request()).success
        w_e = earth_rate_ned(math.radians(45.0))
        s += 1_000_000_000
        assert c.send_stream([(s + k * 10_000_000, w_e) for k in range(200)])
        assert Q.angle_between(quat(c.pose[-1].pose.orientation), (1.0, 0.0, 0.0, 0.0)) < 1e-12
        assert c.set_params(earth_rate=False)[0].successful
        s += 2_000_000_000
        assert c.send_stream([(s + k * 10_000_000, w_e) for k in range(200)])
        assert Q.angle_between(quat(c.pose[-1].pose.orientation), (1.0, 0.0, 0.0, 0.0)) > 1e-6
        # bias rest period set at runtime: applies at the next reset; diagnostics WARN
        # while it runs, then the bias is the rest-period mean
        assert c.set_params(bias_estimation_duration=0.5, stationarity_max_std=0.5)[0].successful
        assert c.call(c.reset, c.Trigger.Request()).success
        s += 2_000_000_000
        bias = (0.002, -0.001, 0.003)
        for k in range(60):
            c.send(s + k * 10_000_000, bias, frame='imu_frd')
            c.spin(0.004)
        assert c.spin(5.0, lambda: c.diag[-1].level == b'\x00' and c.values().get('initialized') == 'True'
                      and c.values().get('bias_rad_s') == '0.002 -0.001 0.003'), (c.values(), c.diag[-1].message)
        # no_data_timeout: WARN "no IMU data" after the timeout
        assert c.set_params(no_data_timeout=0.3)[0].successful
        assert c.spin(5.0, lambda: c.diag[-1].level == b'\x01' and c.diag[-1].message == 'no IMU data')
        # every read-only parameter is refused with its reason
        for name in [k for k, v in PARAMETERS.items() if v[2]]:
            value = PARAMETERS[name][0]
            new = (value + 1.0) if isinstance(value, float) else ('x' if isinstance(value, str) else value)
            r = c.set_params(**{name: new})
            assert not r[0].successful and 'read-only' in r[0].reason, (name, r[0].reason)
        # refusals with the parameter's name: type, range, unknown frame, conflicts
        for kw, pattern in (({'max_rate': 'fast'}, "'max_rate' must be a number"),
                            ({'max_dt': -1.0}, "'max_dt'"),
                            ({'integrator': 'rk45'}, "'integrator'"),
                            ({'imu_frame': 'nonexistent'}, "imu_frame 'nonexistent'"),
                            ({'imu_data_world_frame': 'nowhere'}, "imu_data_world_frame 'nowhere'"),
                            ({'gyro_bias': [0.1, 0.0, 0.0]}, 'gyro_bias'),
                            ({'initial_quaternion': [0.0, 0.0, 0.0, 1.0], 'initial_attitude_source': 'euler'},
                             'initial_quaternion is set')):
            r = c.set_params(**kw)     # rclpy applies a request's parameters one by one
            assert any(not x.successful and pattern in x.reason for x in r), (kw, [x.reason for x in r])
    finally:
        n.close()


def test_diagnostics_levels_window_and_name(ros):
    # ERROR is judged over the last window: 50 good then 300 saturated samples must report it
    n = Running(ros, ns='/robot7', diag=0.3)
    try:
        c = n.c
        assert c.diag and c.diag[-1].name == '/robot7/attitude_node: attitude integrator'
        assert c.diag[-1].level == b'\x01' and c.diag[-1].message == 'no IMU data'
        assert c.send_stream(stream(50, t0=T0))
        assert c.spin(3.0, lambda: c.diag[-1].level == b'\x00' and c.diag[-1].message == 'integrating')
        for k in range(300):
            c.send(T0 + 1_000_000_000 + k * 5_000_000, (100.0, 0.0, 0.0))
            c.spin(0.003)
        assert c.spin(3.0, lambda: c.diag[-1].level == b'\x02' and 'rejected' in c.diag[-1].message), \
            (c.diag[-1].level, c.diag[-1].message)
        assert c.spin(3.0, lambda: c.values()['count_saturated'] == '300'), c.values()
        v = c.values()
        assert v['count_saturated'] == '300' and v['received'] == '350' and v['count_accepted'] == '50', v
        assert v['rejected'] == '300' and v['integrator'] == 'magnus6' and v['initialized'] == 'True'
    finally:
        n.close()


def test_moving_start_warns_while_initialising(ros):
    n = Running(ros, '-p', 'bias_estimation_duration:=0.5', diag=0.3)
    try:
        c = n.c
        for k in range(300):
            c.send(T0 + k * 5_000_000, (0.5 * math.sin(k / 5.0), 0.0, 0.0))
            c.spin(0.003)
        assert c.spin(3.0, lambda: c.diag[-1].level == b'\x01' and c.diag[-1].message.startswith('initializing'))
        assert c.values()['initialized'] == 'False' and int(c.values()['count_moving_start']) >= 1
        assert n.proc.wait_for(r'IMU sample moving_start', 5.0) or n.proc.wait_for('moving start', 1.0)
    finally:
        n.close()


def test_diagnostics_go_on_in_wall_time_when_clock_stops(ros):
    from rosgraph_msgs.msg import Clock
    n = Running(ros, '-p', 'use_sim_time:=true', '-p', 'no_data_timeout:=0.3', diag=0.2)
    clock = ros.create_publisher(Clock, '/clock', 10)
    try:
        c = n.c
        m = Clock()
        m.clock.sec = 1_800_000_000
        clock.publish(m)
        assert c.send_stream(stream(20, t0=T0))
        k0 = len(c.diag)                      # /clock never moves again: status still comes
        assert c.spin(5.0, lambda: len(c.diag) > k0 + 5 and c.diag[-1].message == 'no IMU data')
    finally:
        ros.destroy_publisher(clock)
        n.close()


def test_events_are_logged_with_their_reason(ros):
    n = Running(ros, '-p', 'integrator:=exp')
    try:
        c = n.c
        s = T0
        assert c.send_stream(stream(20, t0=s))
        assert c.send_stream(stream(5, t0=s + 2_500_000_000))                 # a 2 s drop-out
        assert n.proc.wait_for(r'\[WARN\].*gap_restart.*gap of 2\.', 5.0), n.proc.err
        assert c.send_stream(stream(5, t0=1_000_000_000))                      # a driver restart: boot-time stamps
        assert n.proc.wait_for(r'\[WARN\].*time_jump_reset.*driver restart', 5.0), n.proc.err
    finally:
        n.close()


@pytest.mark.parametrize('args,pattern', [
    (('-p', 'integrator:=rk45'), "'integrator'"),
    (('-p', 'initial_quaternion:=[2.0, 0.0, 0.0, 0.0]'), "'initial_quaternion'"),
    (('-p', 'imu_frame:=nonexistent'), "imu_frame 'nonexistent'"),
    (('-p', 'imu_data_world_frame:=nowhere'), "imu_data_world_frame 'nowhere'"),
    (('-p', 'max_rate:=fast'), "'max_rate' must be a number"),
    (('-p', 'initial_quaternion:=[0.0, 0.0, 0.0, 1.0]', '-p', 'initial_attitude_source:=euler'),
     'initial_quaternion is set'),
    (('-p', 'gyro_bias:=[0.1, 0.0, 0.0]', '-p', 'bias_estimation_duration:=5.0'), 'gyro_bias'),
])
def test_bad_config_stops_at_start_with_one_line(ros, args, pattern):
    proc = NodeProcess(*args)
    proc.proc.wait(timeout=30)
    _, rc, out, err = proc.stop()
    assert rc == 2 and pattern in err and 'Traceback' not in err, (rc, err)


def test_frames_file_with_a_typo_in_a_parent_is_refused(ros, tmp_path):
    f = tmp_path / 'frames.yaml'
    f.write_text('frames:\n  - {name: frd, parent: ned, dynamic: true}\n  - {name: imu_link, parent: frdd}\n')
    proc = NodeProcess('-p', f'frames_file:={f}')
    proc.proc.wait(timeout=30)
    _, rc, out, err = proc.stop()
    assert rc == 2 and "'frdd' (parent of 'imu_link'; did you mean 'frd'?)" in err, err
    f.write_text('frames:\n  - {name: frd, parent: ned, dynamic: true}\n  - {name: a, parent: b}\n'
                 '  - {name: b, parent: a}\n')
    proc = NodeProcess('-p', f'frames_file:={f}')
    proc.proc.wait(timeout=30)
    _, rc, out, err = proc.stop()
    assert rc == 2 and "frames[2] 'b'" in err and 'cycle' in err, err


def test_base_link_frame_id_is_taken(ros):
    # REP-105's body frame: 100 % of such samples were rejected with the default frames file
    n = Running(ros)
    try:
        c = n.c
        samples = stream(30, t0=T0)
        assert c.send_stream(samples, frame='base_link')
        ref, _ = offline(samples, frame='base_link')
        assert np.abs(np.array(quat(c.pose[-1].pose.orientation)) - ref[-1][0]).max() < 1e-12
        assert c.values().get('count_unknown_frame') == '0'
    finally:
        n.close()


def test_namespaced_params_file_and_unknown_keys(ros, tmp_path):
    # the node and the replay read the same file the same way
    p = tmp_path / 'params.yaml'
    p.write_text('/robot1/attitude_node:\n  ros__parameters:\n    integrator: exp\n    max_rate: 20\n'
                 '    intergator_typo: 1\n/**:\n  ros__parameters:\n    orientation_stddev: 0.03\n')
    n = Running(ros, '--params-file', str(p), ns='/robot1')
    try:
        assert n.c.get_param('integrator') == 'exp' and n.c.get_param('max_rate') == 20.0
        assert n.c.get_param('orientation_stddev') == 0.03
        assert n.proc.wait_for(r"unknown parameters 'intergator_typo' \(did you mean 'integrator'\?\)", 5.0)
    finally:
        n.close()
    bag = REPO / 'test' / 'data' / 'coning_100hz'
    r = subprocess.run(['python', '-m', 'frames_kin.tools.replay', str(bag), '--params', str(p),
                        '--truth-topic', '/ground_truth/pose'], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 0 and '(exp, instantaneous rates)' in r.stdout, r.stdout + r.stderr
    assert "unknown parameters 'intergator_typo' (did you mean 'integrator'?)" in r.stderr
    # the shipped file applies under any namespace (/**)
    share = REPO / 'config' / 'params.yaml'
    n = Running(ros, '--params-file', str(share), ns='/robot2')
    try:
        assert n.c.get_param('integrator') == 'magnus6'
    finally:
        n.close()


def test_a_set_value_takes_effect_and_an_ineffective_one_is_named(ros, tmp_path):
    # Found in use: a params file setting only initial_quaternion was ignored (the source stayed
    # euler) and the node started 45 deg off, saying nothing.
    q45 = quaternion_from_euler321(0.0, 0.0, math.radians(45))
    p = tmp_path / 'params.yaml'
    p.write_text('/**:\n  ros__parameters:\n    initial_quaternion: [%r, %r, %r, %r]\n    leveling_duration: 2.0\n'
                 '    latitude_deg: 52.5\n' % q45)
    n = Running(ros, '--params-file', str(p))
    try:
        assert n.c.send_stream([(T0, (0.0, 0.0, 0.0))])
        assert Q.angle_between(quat(n.c.pose[-1].pose.orientation), q45) < 1e-12
        assert n.proc.wait_for("leveling_duration 2 s has no effect: initial_attitude_source is 'quaternion'", 5)
        assert n.proc.wait_for('latitude_deg 52.5 has no effect: earth_rate is false', 5)
    finally:
        n.close()
    bag = REPO / 'test' / 'data' / 'coning_100hz'
    r = subprocess.run(['python', '-m', 'frames_kin.tools.replay', str(bag), '--params', str(p), '--output',
                        str(tmp_path / 'out')], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "leveling_duration 2 s has no effect: initial_attitude_source is 'quaternion'" in r.stderr
    from frames_kin.tools import bagio
    with bagio.open_reader(tmp_path / 'out') as rd:
        _, q, _ = bagio.read_orientations(rd, '/attitude/pose')
    first = tuple(q[0])
    # the bag's first sample is integrated from q45 only after its first step: the start holds it
    assert Q.angle_between(first, q45) < 1e-12
