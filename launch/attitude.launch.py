# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node (or attitude_lifecycle_node) with nav2_bringup's launch arguments (standard launch_ros API).

ros2 launch frames_kin attitude.launch.py namespace:=imu_front imu_topic:=/camera/imu use_lifecycle:=true
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

#: (name, default, description) of every argument; the shared config files are filled in below
ARGUMENTS = [
    ('namespace', '', 'top-level namespace: the node, its topics and services under it'),
    ('use_sim_time', 'false', 'take time from /clock (bag replay)'),
    ('params_file', None, 'ROS parameter YAML for the node (sections /** apply in any namespace)'),
    ('frames_file', None, 'frame-tree YAML'),
    ('log_level', 'info', 'log level (debug, info, warn, error, fatal)'),
    ('use_lifecycle', 'false', 'run attitude_lifecycle_node (managed: configure, activate)'),
    ('autostart', 'true', 'with use_lifecycle: configure and activate at start'),
    ('imu_topic', 'imu/data_raw', 'the IMU input, remapped (relative names are in the namespace)'),
    ('mag_topic', 'imu/mag', 'the magnetometer input, remapped (correction gravity_mag)'),
]


def generate_launch_description():
    """The node with both config files, namespaced, remapped; override any argument with name:=value."""
    share = get_package_share_directory('frames_kin')
    files = {'params_file': os.path.join(share, 'config', 'params.yaml'),
             'frames_file': os.path.join(share, 'config', 'frames.yaml')}
    cfg = {name: LaunchConfiguration(name) for name, _, _ in ARGUMENTS}
    actions = [DeclareLaunchArgument(name, default_value=files.get(name) if default is None else default,
                                     description=doc) for name, default, doc in ARGUMENTS]
    for exe, condition in (('attitude_node', UnlessCondition(cfg['use_lifecycle'])),
                           ('attitude_lifecycle_node', IfCondition(cfg['use_lifecycle']))):
        actions.append(Node(
            package='frames_kin', executable=exe, name='attitude_node', namespace=cfg['namespace'],
            output='screen', condition=condition,
            parameters=[cfg['params_file'], {'frames_file': cfg['frames_file'],
                                             'use_sim_time': cfg['use_sim_time'],
                                             'autostart': cfg['autostart']}],
            remappings=[('imu/data_raw', cfg['imu_topic']), ('imu/mag', cfg['mag_topic'])],
            arguments=['--ros-args', '--log-level', cfg['log_level']]))
    return LaunchDescription(actions)
