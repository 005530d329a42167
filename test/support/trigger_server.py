# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The bare peers of attitude_node's services for benchmarks, alone in their own process on
rclpy's SingleThreadedExecutor: a std_srvs/Trigger server (``bare_trigger``) and a
TransformVector server with a constant answer (``bare_transform_vector``), which shows what the
message type itself costs a client."""
import os
import sys

import rclpy
from std_srvs.srv import Trigger
from serve import spin  # noqa: I100 (the helper beside this script)


def main():
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    rclpy.init()
    node = rclpy.create_node('trigger_server')

    def cb(req, res):
        res.success, res.message = True, 'ok'
        return res
    node.create_service(Trigger, 'bare_trigger', cb)
    from frames_kin_interfaces.srv import TransformVector

    def tv(req, res):
        res.success = True
        res.vector.x, res.vector.y, res.vector.z = req.vector.x, req.vector.y, req.vector.z
        return res
    node.create_service(TransformVector, 'bare_transform_vector', tv)
    return spin(node, 'trigger_server up')


if __name__ == '__main__':
    sys.exit(main())
