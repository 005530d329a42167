# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The bare peer of attitude_node for benchmarks: Imu in, PoseStamped out, no maths.

``echo_node.py``: the plain rclpy way (message classes, one callback per message on a
SingleThreadedExecutor). ``echo_node.py --raw``: the same with ``raw=True`` and a pre-serialized
output (the stamp patched in), the cheapest an rclpy node can echo."""
import os
import sys

from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu
from serve import spin  # noqa: I100 (the helper beside this script)


def main():
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    raw = '--raw' in sys.argv[1:]
    rclpy.init()
    node = rclpy.create_node('echo_node')
    pub = node.create_publisher(PoseStamped, 'attitude/pose', 10)
    if raw:
        template = bytearray(serialize_message(PoseStamped()))

        def cb(msg):                  # msg: the Imu's CDR bytes; the stamp sits at bytes 4..12
            template[4:12] = msg[4:12]
            pub.publish(bytes(template))
    else:
        def cb(msg):
            out = PoseStamped()
            out.header = msg.header
            pub.publish(out)
    node.create_subscription(Imu, 'imu/data_raw', cb, qos_profile_sensor_data, raw=raw)
    return spin(node, 'echo_node up')


if __name__ == '__main__':
    sys.exit(main())
