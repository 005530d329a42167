"""The README's main job: attitude_node in its own process, fed a simulated coning motion over
DDS (loopback), ``transform_vector`` called for a point, a vector and a velocity, and a report
of the attitude error against the exact attitude. Exit 0 when all of that worked."""
import math
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

from ..core import quaternion as Q


def exact_coning(t, om=2 * math.pi * 0.5, beta=math.radians(15)):
    """Classical coning: exact q_frd_ned and body rates (rad/s) at times t (s)."""
    a = np.stack([np.cos(om * t / 2), 0 * t, 0 * t, np.sin(om * t / 2)], axis=1)
    b = np.array([math.cos(beta / 2), math.sin(beta / 2), 0.0, 0.0])
    q = Q._mul_np(Q._mul_np(a, b[None, :]), a * np.array([1, -1, -1, -1]))
    w = np.stack([-om * math.sin(beta) * np.sin(om * t), om * math.sin(beta) * np.cos(om * t),
                  np.full_like(t, om * (math.cos(beta) - 1))], axis=1)
    return q, w


def main(argv=None):
    """Run the demo; returns the exit code."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', str(40 + os.getpid() % 40))
    import rclpy
    from ament_index_python.packages import get_package_prefix
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu

    from frames_kin_interfaces.srv import TransformVector

    exe = pathlib.Path(get_package_prefix('frames_kin')) / 'lib' / 'frames_kin' / 'attitude_node'
    hz, seconds = 100.0, 6.0
    t = np.arange(int(hz * seconds)) / hz
    q_true, w = exact_coning(t)
    q0 = q_true[0]
    proc = subprocess.Popen([str(exe), '--ros-args', '-p', 'initial_attitude_source:=quaternion',
                             '-p', f'initial_quaternion:=[{q0[0]}, {q0[1]}, {q0[2]}, {q0[3]}]',
                             '-p', 'imu_frame:=imu_frd'], stderr=subprocess.DEVNULL)
    rclpy.init()
    node = Node('frames_kin_demo')
    poses = {}
    node.create_subscription(PoseStamped, 'attitude/pose',
                             lambda m: poses.__setitem__(m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec,
                                                         m.pose.orientation), 1000)
    diag = []
    from diagnostic_msgs.msg import DiagnosticArray
    node.create_subscription(DiagnosticArray, '/diagnostics', diag.append, 10)
    pub = node.create_publisher(Imu, 'imu/data_raw', qos_profile_sensor_data)
    cli = node.create_client(TransformVector, 'transform_vector')
    ok = True
    try:
        t_end = time.monotonic() + 20
        while time.monotonic() < t_end and not (pub.get_subscription_count() and cli.service_is_ready()):
            rclpy.spin_once(node, timeout_sec=0.05)
        if not cli.service_is_ready():
            print('demo: attitude_node did not come up', file=sys.stderr)
            return 1
        t_end = time.monotonic() + 1.5
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
        t0 = 1_700_000_000_000_000_000
        stamps = [t0 + int(round(x * 1e9)) for x in t]
        for k, s in enumerate(stamps):
            m = Imu()
            m.header.frame_id = 'imu_frd'
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(s, 10 ** 9)
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = map(float, w[k])
            pub.publish(m)
            tick = time.monotonic() + 1.0 / hz       # real-time pace, like a driver
            while time.monotonic() < tick:
                rclpy.spin_once(node, timeout_sec=max(0.0, tick - time.monotonic()))
        t_end = time.monotonic() + 3
        n_diag = len(diag)
        while time.monotonic() < t_end and (stamps[-1] not in poses or len(diag) <= n_diag):
            rclpy.spin_once(node, timeout_sec=0.05)
        print(f'demo: sent {len(stamps)} IMU samples at {hz:g} Hz, received {len(poses)} attitudes')
        if diag:
            d = {kv.key: kv.value for kv in diag[-1].status[0].values}
            print('demo: node diagnostics:', {k: d[k] for k in ('received', 'count_accepted', 'rejected')})
        if stamps[-1] not in poses:
            print('demo: the last attitude did not arrive', file=sys.stderr)
            return 1
        o = poses[stamps[-1]]
        err = math.degrees(Q.angle_between((o.w, o.x, o.y, o.z), tuple(q_true[-1])))
        print(f'demo: attitude error against the exact coning attitude after {seconds:g} s: {err:.2e} deg')
        ok &= err < 0.05
        for kind, name in ((0, 'POINT'), (1, 'VECTOR'), (2, 'VELOCITY')):
            req = TransformVector.Request(source_frame='imu_link', target_frame='enu', kind=kind)
            req.vector.x, req.vector.y, req.vector.z = 1.0, 0.0, 0.0
            req.point.x = 1.0
            fut = cli.call_async(req)
            rclpy.spin_until_future_complete(node, fut, timeout_sec=5)
            r = fut.result()
            if r is None or not r.success:
                print(f'demo: transform_vector {name} failed: {r.message if r else "timeout"}', file=sys.stderr)
                ok = False
                continue
            print(f'demo: transform_vector {name:8s} imu_link (1, 0, 0) -> enu '
                  f'({r.vector.x:+.6f}, {r.vector.y:+.6f}, {r.vector.z:+.6f})')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
    print('demo: OK' if ok else 'demo: FAILED')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
