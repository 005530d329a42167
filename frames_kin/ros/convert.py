# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Messages <-> core types. ROS quaternions are (x, y, z, w); the core's are (w, x, y, z)."""


def stamp_to_ns(stamp):
    """builtin_interfaces/Time -> int ns."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def ns_to_stamp(ns, msg_type):
    """int ns -> a builtin_interfaces/Time of ``msg_type``."""
    t = msg_type()
    t.sec, t.nanosec = divmod(int(ns), 1_000_000_000)
    return t


def quat_from_msg(m):
    """geometry_msgs/Quaternion -> (w, x, y, z)."""
    return (m.w, m.x, m.y, m.z)


def quat_to_msg(q, msg):
    """(w, x, y, z) into a geometry_msgs/Quaternion, returned."""
    msg.w, msg.x, msg.y, msg.z = (float(c) for c in q)
    return msg


def vec_from_msg(m):
    """geometry_msgs/Vector3 or Point -> (x, y, z)."""
    return (m.x, m.y, m.z)


def vec_to_msg(v, msg):
    """(x, y, z) into a Vector3/Point, returned."""
    msg.x, msg.y, msg.z = (float(c) for c in v)
    return msg
