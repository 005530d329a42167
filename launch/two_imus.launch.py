# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Two IMUs, one attitude node each, in namespaces imu_front and imu_rear (attitude.launch.py twice).

Each takes <namespace>/imu/data_raw and publishes <namespace>/attitude/pose ...; the params
file's /** section applies to both.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration

NAMESPACES = ('imu_front', 'imu_rear')


def generate_launch_description():
    """attitude.launch.py in each namespace, with the shared arguments passed through."""
    share = get_package_share_directory('frames_kin')
    shared = ('params_file', 'frames_file', 'use_sim_time', 'log_level', 'use_lifecycle', 'autostart')
    actions = [DeclareLaunchArgument('params_file', default_value=os.path.join(share, 'config', 'params.yaml')),
               DeclareLaunchArgument('frames_file', default_value=os.path.join(share, 'config', 'frames.yaml')),
               DeclareLaunchArgument('use_sim_time', default_value='false'),
               DeclareLaunchArgument('log_level', default_value='info'),
               DeclareLaunchArgument('use_lifecycle', default_value='false'),
               DeclareLaunchArgument('autostart', default_value='true')]
    for ns in NAMESPACES:
        args = {name: LaunchConfiguration(name) for name in shared}
        args['namespace'] = ns
        # scoped: each include's arguments stay its own
        actions.append(GroupAction([IncludeLaunchDescription(
            PythonLaunchDescriptionSource(os.path.join(share, 'launch', 'attitude.launch.py')),
            launch_arguments=args.items())]))
    return LaunchDescription(actions)
