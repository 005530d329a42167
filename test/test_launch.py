# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The launch files (nav2_bringup's arguments) without ``ros2 launch``: run with stand-ins for
launch/launch_ros (support/launch_stub.py), their arguments checked and turned into the command
lines launch_ros would start; those processes then run over real DDS: two IMUs in two
namespaces (lifecycle, autostart), and one node namespaced with its IMU topic remapped."""
import numpy as np
import pytest

from support.env import REPO
from support.launch_stub import commands
from support.rosclient import Client, offline, quat, stamp_ns, stream, T0
from support.rosproc import NodeProcess

MAIN = REPO / 'launch' / 'attitude.launch.py'
TWO = REPO / 'launch' / 'two_imus.launch.py'
ARGS = {'namespace', 'use_sim_time', 'params_file', 'frames_file', 'log_level', 'autostart', 'use_lifecycle',
        'imu_topic', 'mag_topic'}


def _opts(ros_args, flag):
    return [ros_args[i + 1] for i, a in enumerate(ros_args) if a == flag]


def test_arguments_and_the_command_lines_they_give():
    declared, cmds = commands(MAIN, share=REPO)
    assert set(declared) == ARGS and len(declared) == len(ARGS)
    [(exe, args, ros)] = cmds
    assert exe == 'attitude_node' and args == ['--ros-args', '--log-level', 'info']
    assert _opts(ros, '--params-file') == [str(REPO / 'config' / 'params.yaml')]
    assert set(_opts(ros, '-p')) == {f"frames_file:={REPO / 'config' / 'frames.yaml'}", 'use_sim_time:=false',
                                     'autostart:=true'}
    assert set(_opts(ros, '-r')) == {'__node:=attitude_node', 'imu/data_raw:=imu/data_raw', 'imu/mag:=imu/mag'}
    _, cmds = commands(MAIN, {'namespace': 'robot1', 'use_lifecycle': 'true', 'autostart': 'false',
                              'imu_topic': '/camera/imu', 'log_level': 'debug', 'use_sim_time': 'true',
                              'params_file': '/p.yaml', 'frames_file': '/f.yaml'}, share=REPO)
    [(exe, args, ros)] = cmds
    assert exe == 'attitude_lifecycle_node' and args[-1] == 'debug'
    assert '__ns:=/robot1' in _opts(ros, '-r') and 'imu/data_raw:=/camera/imu' in _opts(ros, '-r')
    assert _opts(ros, '--params-file') == ['/p.yaml']
    assert {'frames_file:=/f.yaml', 'use_sim_time:=true', 'autostart:=false'} <= set(_opts(ros, '-p'))
    with pytest.raises(ValueError):
        commands(MAIN, {'use_lifecycle': 'maybe'}, share=REPO)
    # two IMUs: the same node twice, one namespace each, the shared arguments passed through
    _, cmds = commands(TWO, {'use_lifecycle': 'true', 'log_level': 'warn'}, share=REPO)
    assert [c[0] for c in cmds] == ['attitude_lifecycle_node'] * 2
    ns = [[r for r in _opts(c[2], '-r') if r.startswith('__ns')] for c in cmds]
    assert ns == [['__ns:=/imu_front'], ['__ns:=/imu_rear']]
    assert all(c[1][-1] == 'warn' for c in cmds)


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


def _spawn(cmds):
    return [NodeProcess(*ros_args, '-p', 'diagnostics_period:=0.2', args=args, exe=exe) for exe, args, ros_args in cmds]


def _stop(procs):
    errs = []
    for p in procs:
        _, rc, _, err = p.stop()
        errs.append(err)
        assert rc == 0 and 'Traceback' not in err, err
    return errs


def test_two_imus_in_two_namespaces_over_dds(ros):
    from ament_index_python.packages import get_package_share_directory
    import pathlib
    two = pathlib.Path(get_package_share_directory('frames_kin')) / 'launch' / 'two_imus.launch.py'
    _, cmds = commands(two, {'use_lifecycle': 'true'})       # autostart's default drives them to active
    procs = _spawn(cmds)
    clients = []
    try:
        assert all(p.wait_up() for p in procs), [p.err for p in procs]
        clients = [Client(ros, ns=ns) for ns in ('/imu_front', '/imu_rear')]
        for c in clients:
            c.wait_ready()
        # a different stream into each: each namespace's attitude is its own stream's
        runs = [stream(120), stream(120, hz=100.0, t0=T0 + 7_000_000_000)]
        for c, samples in zip(clients, runs):
            assert c.send_stream(samples)
        for c, samples in zip(clients, runs):
            assert [stamp_ns(m.header) for m in c.pose] == [s for s, _ in samples]
            ref, _ = offline(samples)
            assert max(np.abs(np.array(quat(m.pose.orientation)) - q).max() for m, (q, _) in zip(c.pose, ref)) < 1e-12
    finally:
        for c in clients:
            c.destroy()
        _stop(procs)


def test_namespace_remap_and_log_level_over_dds(ros):
    from ament_index_python.packages import get_package_share_directory
    import pathlib
    from sensor_msgs.msg import Imu
    from rclpy.qos import qos_profile_sensor_data
    main = pathlib.Path(get_package_share_directory('frames_kin')) / 'launch' / 'attitude.launch.py'
    _, cmds = commands(main, {'namespace': 'robot1', 'imu_topic': '/sensors/imu_a', 'log_level': 'debug'})
    procs = _spawn(cmds)
    c = None
    try:
        assert procs[0].wait_up(), procs[0].err
        c = Client(ros, ns='/robot1')
        c.node.destroy_publisher(c.pub)
        c.pub = ros.create_publisher(Imu, '/sensors/imu_a', qos_profile_sensor_data)   # the remapped input
        c.wait_ready()
        samples = stream(80)
        assert c.send_stream(samples)
        assert [stamp_ns(m.header) for m in c.pose] == [s for s, _ in samples]
        assert ros.count_subscribers('/robot1/imu/data_raw') == 0
    finally:
        if c is not None:
            c.destroy()
        err = _stop(procs)[0]
    assert '[DEBUG]' in err
