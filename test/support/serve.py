# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The end of the bare peer scripts (echo_node.py, trigger_server.py): spin the node on a
SingleThreadedExecutor, say it is up, and shut down cleanly on SIGINT or SIGTERM."""
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def spin(node, banner):
    """Serve ``node`` until shutdown; ``banner`` is printed once serving (tests wait on it)."""
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    print(banner, flush=True)
    try:
        # with a wake-up, as attitude_node's run(): a SIGTERM was seen to leave spin() waiting
        # for good (this server, in a benchmark run)
        while ex.context.ok():
            ex.spin_once(timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
