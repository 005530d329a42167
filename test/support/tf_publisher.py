# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A robot_state_publisher stand-in in its own process: /tf_static (transient local) with
flu -> base_link (identity, as the frames file has it) and base_link -> camera_link (translated
and rotated), then base_link -> lidar on /tf at 50 Hz turning about z at OMEGA rad/s, stamps
T0 + k * 20 ms. Usage: tf_publisher.py T0_NS SECONDS [bad]. With ``bad`` it also publishes
every kind of bad transform in one message (BAD: parent, child and the reason the node
gives), and a flood of 10 000 in another."""
import math
import os
import subprocess
import sys
import time

from geometry_msgs.msg import TransformStamped
import rclpy
from tf2_msgs.msg import TFMessage

from frames_kin.ros.tf_bridge import DYNAMIC_QOS, STATIC_QOS

OMEGA = 0.1
CAMERA = ((0.3, -0.1, 0.5), (math.cos(0.3), 0.0, math.sin(0.3), 0.0))   # 0.6 rad about y, (w, x, y, z)
# flu is the default tf_child_frame: another node's parent for it is not taken, and not a
# refusal either (other_parent: the second-parent guard of ros/tf_bridge.py)
BAD = (('imu_link', 'camera_link', 'conflicting_parent'), ('camera_link', 'flu', 'other_parent'),
       ('camera_link', 'ned', 'cycle'), ('camera_link', 'cam2', 'invalid'), ('camera_link', 'cam3', 'invalid'),
       ('camera_link', 'cam5', 'invalid'), ('', 'cam4', 'invalid'), ('ned', 'frd', 'protected'),
       ('frd', 'flu', 'other_parent'))


def spawn(t0, seconds, bad=False):
    """This script in its own process (loopback DDS), once it has published /tf_static."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    p = subprocess.Popen([sys.executable, __file__, str(t0), str(seconds)] + (['bad'] if bad else []),
                         stdout=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().startswith('tf_publisher up')
    return p


def tf(parent, child, stamp, p, q):
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.header.stamp.sec, t.header.stamp.nanosec = divmod(int(stamp), 1_000_000_000)
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = p
    t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z = q
    return t


def lidar_q(stamp, t0):
    a = OMEGA * (stamp - t0) * 1e-9
    return (math.cos(a / 2), 0.0, 0.0, math.sin(a / 2))


def main():
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    t0, seconds = int(sys.argv[1]), float(sys.argv[2])
    bad = len(sys.argv) > 3 and sys.argv[3] == 'bad'
    rclpy.init()
    node = rclpy.create_node('tf_publisher')
    static = node.create_publisher(TFMessage, '/tf_static', STATIC_QOS)
    dyn = node.create_publisher(TFMessage, '/tf', DYNAMIC_QOS)
    static.publish(TFMessage(transforms=[tf('flu', 'base_link', t0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
                                         tf('base_link', 'camera_link', t0, *CAMERA)]))
    print('tf_publisher up', flush=True)
    if bad:
        t_end = time.monotonic() + 30                # /tf is volatile: wait for the listener
        while dyn.get_subscription_count() == 0 and time.monotonic() < t_end:
            time.sleep(0.02)
        time.sleep(0.5)
        nan = float('nan')
        msgs = [tf('imu_link', 'camera_link', t0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),        # a second parent
                tf('camera_link', 'flu', t0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),   # flu's parent is the file's
                tf('camera_link', 'ned', t0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),   # a cycle (ned is the root)
                tf('camera_link', 'cam2', t0, (nan, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),          # NaN
                tf('camera_link', 'cam3', t0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)),            # zero quaternion
                tf('camera_link', 'cam5', t0, (0.0, 0.0, 0.0), (0.9, 0.0, 0.0, 0.0)),            # norm 0.9
                tf('', 'cam4', t0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),                       # empty frame id
                tf('ned', 'frd', t0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),                     # the integrator's edge
                tf('frd', 'flu', t0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0))]             # disagrees with the file
        dyn.publish(TFMessage(transforms=msgs))
        one = (1.0, 0.0, 0.0, 0.0)
        dyn.publish(TFMessage(transforms=[tf('camera_link', f'flood_{k}', t0, (0.0, 0.0, float(k)), one)
                                          for k in range(10_000)]))
    n = int(seconds * 50)
    start = time.monotonic()
    for k in range(n):
        s = t0 + k * 20_000_000
        dyn.publish(TFMessage(transforms=[tf('base_link', 'lidar', s, (0.1, 0.0, 0.2), lidar_q(s, t0))]))
        d = start + (k + 1) * 0.02 - time.monotonic()
        if d > 0:
            time.sleep(d)
    print('tf_publisher done', flush=True)
    time.sleep(1.0)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
