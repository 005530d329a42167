# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The README's main job, end to end on this machine.

1. ``frames-kin-simulate manoeuvre`` writes a bag with IMU rates and the exact attitude;
2. ``attitude_node`` starts as its own process (as ``ros2 run`` would) with ``use_sim_time``;
3. ``frames-kin-play`` publishes the bag into it with ``/clock``;
4. the node's output is recorded into a bag;
5. ``transform_vector`` is called for a point, a vector and a velocity;
6. a report of the attitude error against the exact attitude is printed and a plot written.
Exit 0 when all of that worked. Everything lands in ``out/demo/`` (or ``--out``).
"""
import argparse
import os
import pathlib
import subprocess
import sys
import time

import numpy as np


def main(argv=None):
    """Run the demo; returns the exit code."""
    ap = argparse.ArgumentParser(prog='frames-kin-demo', description=__doc__.split('\n')[0])
    ap.add_argument('--out', default='out/demo', help='output folder (default %(default)s)')
    ap.add_argument('--duration', type=float, default=24.0, help='seconds of manoeuvre (default %(default)s)')
    ap.add_argument('--rate-factor', type=float, default=2.0, help='play speed (default %(default)s)')
    a = ap.parse_args(argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', str(40 + os.getpid() % 40))
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    from . import bagio, compare
    from .simulate import main as simulate
    sim = out / 'manoeuvre_imu'
    if simulate(['manoeuvre', '-o', str(sim), '--rate', '100', '--duration', str(a.duration), '--overwrite']):
        return 1
    with bagio.open_reader(sim) as r:
        t_truth, q_truth, _ = bagio.read_orientations(r, '/ground_truth/pose')
    q0 = q_truth[0]

    import rclpy
    from ament_index_python.packages import get_package_prefix
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node

    from frames_kin_interfaces.srv import TransformVector
    exe = pathlib.Path(get_package_prefix('frames_kin')) / 'lib' / 'frames_kin' / 'attitude_node'
    node_proc = subprocess.Popen([str(exe), '--ros-args', '-p', 'use_sim_time:=true',
                                  '-p', 'initial_attitude_source:=quaternion',
                                  '-p', f'initial_quaternion:=[{q0[0]}, {q0[1]}, {q0[2]}, {q0[3]}]'],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    rclpy.init()
    node = Node('frames_kin_demo')
    poses = {}
    node.create_subscription(PoseStamped, 'attitude/pose', lambda m: poses.__setitem__(
        m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec, m), 10000)
    cli = node.create_client(TransformVector, 'transform_vector')
    ok = True
    play = None
    try:
        if not cli.wait_for_service(timeout_sec=30):
            print('demo: attitude_node did not come up', file=sys.stderr)
            return 1
        play = subprocess.Popen([sys.executable, '-m', 'frames_kin.tools.play', str(sim), '--topics',
                                 '/imu/data_raw', '--rate', str(a.rate_factor), '--wait-subscribers', '1'],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        t_end = time.monotonic() + a.duration / a.rate_factor + 60
        while play.poll() is None and time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
        t_end = time.monotonic() + 3
        while time.monotonic() < t_end and len(poses) < len(t_truth):
            rclpy.spin_once(node, timeout_sec=0.05)
        if play.returncode != 0:
            print(f'demo: frames-kin-play failed: {play.stderr.read()}', file=sys.stderr)
            return 1
        print(f'demo: played {len(t_truth)} IMU messages into attitude_node, recorded {len(poses)} attitudes')
        stamps = np.array(sorted(poses), dtype=np.int64)
        if len(stamps) < 0.99 * len(t_truth):
            print('demo: too many samples lost on the way', file=sys.stderr)
            ok = False
        rec = out / 'node_output'
        with bagio.AtomicBag(rec, overwrite=True) as bag:
            bag.add('/attitude/pose', bagio.POSE)
            from rclpy.serialization import serialize_message
            for s in stamps.tolist():
                bag.write('/attitude/pose', s, serialize_message(poses[s]))
        print(f'demo: node output recorded in {rec}')
        q_est = np.array([(poses[s].pose.orientation.w, poses[s].pose.orientation.x,
                           poses[s].pose.orientation.y, poses[s].pose.orientation.z) for s in stamps.tolist()])
        ia, ib = compare.match(stamps, t_truth)
        err = compare.errors_deg(q_est[ia], q_truth[ib])
        t_s = (stamps[ia] - stamps[0]) * 1e-9
        s = compare.summary(t_s, err, (5.0, 10.0, 20.0))
        print(f'demo: attitude error against the exact attitude: max {s["max_deg"]:.3g} deg, '
              f'RMS {s["rms_deg"]:.3g} deg over {s["samples"]} samples')
        for at, (tt, e) in s['at'].items():
            print(f'demo:   at {at:g} s: {e:.3g} deg')
        ok &= s['max_deg'] < 0.05
        png = out / 'attitude.png'
        compare.plot(png, t_s, q_est[ia], q_truth[ib], err, 'exact attitude')
        print(f'demo: plot written to {png}')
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
            print(f'demo: transform_vector {name:8s} (1, 0, 0) in imu_link -> enu: '
                  f'({r.vector.x:+.6f}, {r.vector.y:+.6f}, {r.vector.z:+.6f})')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if play is not None and play.poll() is None:
            play.terminate()
        node_proc.terminate()
        try:
            node_proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            node_proc.kill()
    print('demo: OK' if ok else 'demo: FAILED')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
