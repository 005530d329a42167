# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Start attitude_node exactly as ``ros2 run frames_kin attitude_node`` does, in its own process."""
import os
import pathlib
import signal
import subprocess
import time


def node_executable():
    from ament_index_python.packages import get_package_prefix
    exe = pathlib.Path(get_package_prefix('frames_kin')) / 'lib' / 'frames_kin' / 'attitude_node'
    assert exe.is_file() and os.access(exe, os.X_OK), exe
    return str(exe)


class NodeProcess:
    """attitude_node with ``--ros-args`` args; stop() ends it by PID with a timeout."""

    def __init__(self, *ros_args, env=None):
        e = dict(os.environ)
        e.update(env or {})
        e['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        e.setdefault('PYTHONUNBUFFERED', '1')
        self.proc = subprocess.Popen([node_executable(), '--ros-args', *ros_args], env=e,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def stop(self, sig=signal.SIGTERM, timeout=5.0):
        """Send ``sig``; return (seconds to exit, returncode, stdout, stderr)."""
        t0 = time.monotonic()
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate(timeout=5)
        return time.monotonic() - t0, self.proc.returncode, out, err
