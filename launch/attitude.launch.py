# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Start attitude_node with config/params.yaml and config/frames.yaml (standard launch_ros API)."""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """attitude_node with both config files; override with params_file:=... frames_file:=..."""
    share = get_package_share_directory('frames_kin')
    params = LaunchConfiguration('params_file')
    frames = LaunchConfiguration('frames_file')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=os.path.join(share, 'config', 'params.yaml'),
                              description='ROS parameter YAML for attitude_node'),
        DeclareLaunchArgument('frames_file', default_value=os.path.join(share, 'config', 'frames.yaml'),
                              description='frame-tree YAML'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='take time from /clock (bag replay)'),
        Node(package='frames_kin', executable='attitude_node', name='attitude_node', output='screen',
             parameters=[params, {'frames_file': frames,
                                  'use_sim_time': LaunchConfiguration('use_sim_time')}]),
    ])
