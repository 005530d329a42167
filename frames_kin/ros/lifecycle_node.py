# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_lifecycle_node: attitude_node behind the managed states (rclpy.lifecycle), the same
body (node.AttitudeBody), set up and released by the transitions:

- configure: the parameters and the frames file are read, the outputs created (a bad frames file
  or parameter: the transition fails, the node stays unconfigured and logs why);
- activate: the IMU subscriptions, the services and the diagnostics start;
- deactivate: input, services and output stop; the attitude, bias and frame tree are kept;
- cleanup, shutdown: everything is released (the parameters stay declared).

``autostart: true`` drives it to active at start, as nav2's lifecycle_manager does.
"""
import sys

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from .node import AttitudeBody, run
from ..core.config import describe, NODE_NAME, PARAMETERS
from ..core.errors import FramesKinError

__all__ = ['AttitudeLifecycleNode', 'main']


class AttitudeLifecycleNode(AttitudeBody, LifecycleNode):
    """attitude_node as a managed node; starts unconfigured (or active with ``autostart``)."""

    def __init__(self, **kwargs):
        """Only ``autostart`` is read here; the rest at configure."""
        super().__init__(NODE_NAME, **kwargs)
        d = ParameterDescriptor(description=describe('autostart'), read_only=True)
        self.autostart = self.declare_parameter('autostart', PARAMETERS['autostart'].default, d).value

    def on_configure(self, state):
        """Parameters and frames read, outputs created; FAILURE (and why, in the log) on a bad one."""
        try:
            self._setup()
        except FramesKinError as exc:
            self.get_logger().error(f'configure failed: {exc}')
            self._release()
            return TransitionCallbackReturn.FAILURE
        self.get_logger().info('configured')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        """Subscriptions, services and diagnostics start."""
        self._open_input()
        self.pump.start()
        self.log_up()
        return super().on_activate(state)

    def on_deactivate(self, state):
        """Input and output stop; the state is kept for the next activate."""
        self._close_input()
        self.get_logger().info('deactivated: attitude kept')
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        """Everything of configure released."""
        self._release()
        self.get_logger().info('cleaned up')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """From any state: everything released."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        """A transition raised: release, back to unconfigured."""
        self._release()
        return TransitionCallbackReturn.SUCCESS


def _autostart(node):
    if not node.autostart:
        node.get_logger().info('unconfigured: waiting for configure (lifecycle change_state)')
        return
    if node.trigger_configure() == TransitionCallbackReturn.SUCCESS:
        node.trigger_activate()


def main(args=None):
    """Entry point of ``ros2 run frames_kin attitude_lifecycle_node``."""
    return run(args, AttitudeLifecycleNode, _autostart, 'attitude_lifecycle_node')


if __name__ == '__main__':
    sys.exit(main())
