# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-play: publish a bag into the live ROS graph, with /clock, at a rate factor.

For feeding attitude_node from a bag where ``ros2 bag play`` is not installed. Messages go out
as the bag's serialized CDR (no re-encoding), each with ``/clock`` set to its record time
first, so nodes with ``use_sim_time:=true`` follow the bag. DDS discovery stays on this host
unless ROS_AUTOMATIC_DISCOVERY_RANGE is set otherwise in the environment.
"""
import argparse
import importlib
import os
import sys
import time

from . import bagio
from .errors import ToolError
from .. import __version__


def parser():
    """The command line."""
    ap = argparse.ArgumentParser(prog='frames-kin-play', description=__doc__.split('\n\n')[0])
    ap.add_argument('bag', help='bag to play (rosbag2 sqlite3/MCAP or ROS 1)')
    ap.add_argument('--rate', type=float, default=1.0, help='speed factor (default %(default)s)')
    ap.add_argument('--loop', action='store_true', help='start again at the end (until interrupted)')
    ap.add_argument('--topics', nargs='+', help='only these topics (default: all)')
    ap.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    ap.add_argument('--wait-subscribers', type=int, default=1, metavar='N',
                    help='before playing, wait (up to --wait-timeout s) until a played topic (or each '
                    '--wait-for topic) has N subscribers; 0 plays at once (default %(default)s)')
    ap.add_argument('--wait-for', nargs='+', metavar='TOPIC', default=None,
                    help='topics that must have the subscribers (default: any played topic)')
    ap.add_argument('--wait-timeout', type=float, default=30.0,
                    help='seconds to wait for subscribers, then play anyway with a warning (default %(default)s)')
    ap.add_argument('--settle', type=float, default=1.0,
                    help='seconds between the match and the first message, for the subscriber side of '
                    'discovery to match too (default %(default)s)')
    ap.add_argument('--linger', type=float, default=0.5,
                    help='seconds to stay up after the last message, so it is delivered (default %(default)s)')
    ap.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    return ap


def ros_type(msgtype):
    """The rclpy class of 'pkg/msg/Name'."""
    pkg, kind, name = msgtype.split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ImportError, AttributeError):
        raise ToolError(f'message type {msgtype} is not available in this ROS environment') from None


def main(argv=None):
    """Entry point; returns the exit code."""
    a = parser().parse_args(argv)
    import math
    if not (a.rate > 0 and math.isfinite(a.rate)):
        print('frames-kin-play: error: --rate must be finite and > 0', file=sys.stderr)
        return 2
    if a.wait_subscribers < 0 or not (a.wait_timeout >= 0 and a.settle >= 0 and a.linger >= 0):
        print('frames-kin-play: error: --wait-subscribers, --wait-timeout, --settle and --linger '
              'must be >= 0', file=sys.stderr)
        return 2
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        with bagio.open_reader(a.bag) as reader:
            cons = [c for c in reader.connections if not a.topics or c.topic in a.topics]
            if not cons:
                raise ToolError('no topics to play; topics: '
                                + ', '.join(c.topic for c in reader.connections))
            missing = set(a.wait_for or ()) - {c.topic for c in cons}
            if missing:
                raise ToolError(f'--wait-for {", ".join(sorted(missing))}: not among the played topics')
            msgs = [(con.topic, ts, bytes(raw)) for con, ts, raw in bagio.iter_messages(reader, cons, 'the bag')]
            types = {c.topic: c.msgtype for c in cons}
    except ToolError as exc:
        print(f'frames-kin-play: error: {exc}', file=sys.stderr)
        return 2
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    rclpy.init()
    node = rclpy.create_node('frames_kin_play')
    try:
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        pubs = {t: node.create_publisher(ros_type(m), t, qos) for t, m in types.items()}
        clock = None if a.no_clock else node.create_publisher(Clock, '/clock', 10)
        if a.wait_subscribers:
            t_end = time.monotonic() + a.wait_timeout
            watch = [pubs[t] for t in a.wait_for] if a.wait_for else list(pubs.values())
            need = min if a.wait_for else max

            def matched():
                return need(p.get_subscription_count() for p in watch)
            while time.monotonic() < t_end and matched() < a.wait_subscribers:
                rclpy.spin_once(node, timeout_sec=0.05)
            if matched() < a.wait_subscribers:
                print(f'frames-kin-play: warning: fewer than {a.wait_subscribers} subscribers after '
                      f'{a.wait_timeout:g} s; playing anyway', file=sys.stderr)
            else:
                time.sleep(a.settle)   # discovery is per side: let the subscriber match us too
        n = 0
        while True:
            t0_bag, t0 = msgs[0][1], time.monotonic()
            for topic, ts, raw in msgs:
                delay = (ts - t0_bag) * 1e-9 / a.rate - (time.monotonic() - t0)
                if delay > 0:
                    time.sleep(delay)
                if clock is not None:
                    c = Clock()
                    c.clock.sec, c.clock.nanosec = divmod(ts, 1_000_000_000)
                    clock.publish(c)
                pubs[topic].publish(raw)
                n += 1
            if not a.loop:
                break
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=a.linger))
        time.sleep(a.linger)     # DDS sends asynchronously: an exit right away can drop the last samples
        print(f'frames-kin-play: published {n} messages from {a.bag}')
        return 0
    except ToolError as exc:
        print(f'frames-kin-play: error: {exc}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
