# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The bare peer of attitude_node for benchmarks: Imu in, PoseStamped out, no maths."""
import os
import sys

from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu


def main():
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    rclpy.init()
    node = rclpy.create_node('echo_node')
    pub = node.create_publisher(PoseStamped, 'attitude/pose', 10)

    def cb(msg):
        out = PoseStamped()
        out.header = msg.header
        pub.publish(out)
    node.create_subscription(Imu, 'imu/data_raw', cb, qos_profile_sensor_data)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
