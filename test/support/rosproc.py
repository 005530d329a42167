# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Start attitude_node exactly as ``ros2 run frames_kin attitude_node`` does, in its own process."""
import os
import pathlib
import re
import signal
import subprocess
import threading
import time


def node_executable(name='attitude_node'):
    """``ros2 run``'s choice: <prefix>/lib/frames_kin/<name> of the ament index, or (for
    attitude_node) the executable in FRAMES_KIN_NODE_EXE (to run these tests against another build)."""
    other = os.environ.get('FRAMES_KIN_NODE_EXE')
    if other and name == 'attitude_node':
        return other
    from ament_index_python.packages import get_package_prefix
    exe = pathlib.Path(get_package_prefix('frames_kin')) / 'lib' / 'frames_kin' / name
    assert exe.is_file() and os.access(exe, os.X_OK), exe
    return str(exe)


class NodeProcess:
    """attitude_node with ``--ros-args`` args; its output is read as it comes (``wait_for``);
    stop() ends it by PID with a timeout."""

    def __init__(self, *ros_args, env=None, args=(), exe='attitude_node'):
        e = dict(os.environ)
        e.update(env or {})
        e['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        e.setdefault('PYTHONUNBUFFERED', '1')
        e.setdefault('PYTHONFAULTHANDLER', '1')        # a hung exit shows its threads (stop)
        self.proc = subprocess.Popen([node_executable(exe), *args, '--ros-args', *ros_args], env=e,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self._out, self._err = [], []
        self._cv = threading.Condition()
        self._readers = [threading.Thread(target=self._read, args=(f, buf), daemon=True)
                         for f, buf in ((self.proc.stdout, self._out), (self.proc.stderr, self._err))]
        for t in self._readers:
            t.start()

    def _read(self, f, buf):
        for line in f:
            with self._cv:
                buf.append(line)
                self._cv.notify_all()

    @property
    def err(self):
        """stderr so far."""
        with self._cv:
            return ''.join(self._err)

    def wait_for(self, pattern, timeout=30.0):
        """Until a stderr line matches ``pattern`` (regex) or the process ends; the match or None."""
        rx = re.compile(pattern)
        t_end = time.monotonic() + timeout
        seen = 0
        with self._cv:
            while True:
                for line in self._err[seen:]:
                    m = rx.search(line)
                    if m:
                        return m
                seen = len(self._err)
                left = t_end - time.monotonic()
                if left <= 0 or (self.proc.poll() is not None and not any(t.is_alive() for t in self._readers)):
                    return None
                self._cv.wait(min(left, 0.1))

    def wait_up(self, timeout=30.0):
        """Until the node's start-up line (or its exit); True when it is up."""
        return self.wait_for(r'attitude_node up', timeout) is not None

    def stop(self, sig=signal.SIGTERM, timeout=5.0):
        """Send ``sig``; return (seconds to exit, returncode, stdout, stderr). Not gone within
        ``timeout`` s: SIGABRT (its threads' stacks in stderr), then SIGKILL."""
        t0 = time.monotonic()
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            # SIGABRT first: faulthandler writes every thread's stack to stderr (the test's
            # message shows where the exit hung), then the kill
            self.proc.send_signal(signal.SIGABRT)
            try:
                self.proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        dt = time.monotonic() - t0
        for t in self._readers:
            t.join(timeout=5)
        with self._cv:
            return dt, self.proc.returncode, ''.join(self._out), ''.join(self._err)
