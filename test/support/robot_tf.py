# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A robot in its own process, driven by JSON lines on stdin: a robot_state_publisher stand-in
(the URDF's edges on /tf_static, latched, ``base_link`` the root) and a localiser stand-in
(``odom -> base_link`` on /tf at 50 Hz, its stamps the wall clock), each as its own node.

Commands: ``{"static": [[parent, child, [x, y, z], [w, x, y, z]], ...]}`` publishes that set
on /tf_static (it replaces the last, as robot_state_publisher does when the URDF changes);
``{"odom": true}`` / ``{"odom": false}`` starts / stops the localiser; ``{"quit": true}``.
Each command is answered with one line on stdout (``ok <command>``) once done.
"""
import json
import math
import os
import subprocess
import sys
import threading
import time

ROOT = 'base_link'


def spawn():
    """This script in its own process (loopback DDS), once its nodes exist."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    p = subprocess.Popen([sys.executable, __file__], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().startswith('robot_tf up')
    return p


def command(p, **cmd):
    """Send one command and wait for its answer."""
    p.stdin.write(json.dumps(cmd) + '\n')
    p.stdin.flush()
    line = p.stdout.readline()
    assert line.startswith('ok'), line
    return line


def stop(p):
    """Quit, then end it by its PID if it does not."""
    try:
        command(p, quit=True)
    except (BrokenPipeError, AssertionError, ValueError):
        pass
    try:
        p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait(timeout=10)


def _tf(parent, child, stamp_ns, p, q):
    from geometry_msgs.msg import TransformStamped
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.header.stamp.sec, t.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (float(x) for x in p)
    r = t.transform.rotation
    r.w, r.x, r.y, r.z = (float(x) for x in q)
    return t


def main():
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from tf2_msgs.msg import TFMessage

    from frames_kin.ros.tf_bridge import DYNAMIC_QOS, STATIC_QOS
    rclpy.init()
    rsp = rclpy.create_node('robot_state_publisher')
    loc = rclpy.create_node('localiser')
    static = rsp.create_publisher(TFMessage, '/tf_static', STATIC_QOS)
    dyn = loc.create_publisher(TFMessage, '/tf', DYNAMIC_QOS)
    state = {'odom': False}

    def odom():
        if state['odom']:
            now = loc.get_clock().now().nanoseconds
            a = 0.2 * math.sin(now * 1e-9)
            dyn.publish(TFMessage(transforms=[_tf('odom', ROOT, now, (1.0, 2.0, 0.0),
                                                  (math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)))]))

    loc.create_timer(0.02, odom)
    ex = SingleThreadedExecutor()
    ex.add_node(rsp)
    ex.add_node(loc)

    def spin():
        try:
            ex.spin()
        except Exception:                   # ExternalShutdownException at quit
            pass

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    print('robot_tf up', flush=True)
    for line in sys.stdin:
        cmd = json.loads(line)
        if 'static' in cmd:
            now = rsp.get_clock().now().nanoseconds
            static.publish(TFMessage(transforms=[_tf(a, b, now, p, q) for a, b, p, q in cmd['static']]))
        if 'odom' in cmd:
            state['odom'] = bool(cmd['odom'])
            time.sleep(0.05)               # the timer has seen it: no message after the answer
        print(f'ok {sorted(cmd)}', flush=True)
        if cmd.get('quit'):
            break
    rclpy.try_shutdown()                    # wakes the executor's wait: spin returns
    spinner.join(timeout=5.0)
    ex.shutdown(timeout_sec=1.0)
    rsp.destroy_node()
    loc.destroy_node()


if __name__ == '__main__':
    main()
