# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""An IMU driver in its own process for load tests and benchmarks: publishes sensor_msgs/Imu on
imu/data_raw at RATE Hz for SECONDS s (coning rates, frame imu_link), paced on the monotonic
clock, after a subscriber has matched; with MAG_EVERY > 0 also sensor_msgs/MagneticField on
imu/mag with every MAG_EVERY-th sample (its stamp, a constant field in imu_link). Usage:
imu_publisher.py RATE SECONDS [T0_NS] [MAG_EVERY]."""
import math
import os
import sys
import time

import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, MagneticField


def main():
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    rate, seconds = float(sys.argv[1]), float(sys.argv[2])
    t0 = int(sys.argv[3]) if len(sys.argv) > 3 else 1_750_000_000_000_000_000
    mag_every = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    rclpy.init()
    node = rclpy.create_node('imu_load')
    pub = node.create_publisher(Imu, 'imu/data_raw', qos_profile_sensor_data)
    mag_pub = node.create_publisher(MagneticField, 'imu/mag', qos_profile_sensor_data) if mag_every else None
    mm = MagneticField()
    mm.header.frame_id = 'imu_link'
    mm.magnetic_field.x, mm.magnetic_field.z = 0.2e-4, -0.4e-4      # north and down, level, in flu axes
    t_end = time.monotonic() + 30
    while (pub.get_subscription_count() == 0 or (mag_pub and mag_pub.get_subscription_count() == 0)) \
            and time.monotonic() < t_end:
        time.sleep(0.02)
    print('imu_publisher matched', flush=True)
    m = Imu()
    m.header.frame_id = 'imu_link'
    m.orientation_covariance[0] = -1.0
    m.linear_acceleration.z = 9.81       # level: the aiding has a specific force to use
    n = int(rate * seconds)
    start = time.monotonic()
    try:
        for k in range(n):
            s = t0 + int(round(k * 1e9 / rate))
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(s, 1_000_000_000)
            a = 2 * math.pi * 0.5 * k / rate
            w = (0.3 * math.cos(a), 0.3 * math.sin(a), 0.05)
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
            d = start + k / rate - time.monotonic()
            if d > 0:
                time.sleep(d)
            if mag_pub is not None and k % mag_every == 0:
                mm.header.stamp = m.header.stamp
                mag_pub.publish(mm)        # before its IMU sample, as a driver of both sends them
            pub.publish(m)
    except KeyboardInterrupt:
        pass
    except Exception:
        if rclpy.ok():
            raise                      # not the SIGTERM that shut the context down under us
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(f'imu_publisher sent {n}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
