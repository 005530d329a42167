# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A lean subscription: serialized messages taken in a thread of their own, all that are ready
at each wake-up, without the executor.

rclpy's executors rebuild a wait set in Python at every wake-up and run each callback as a
task: at 400 Hz that costs more CPU than everything attitude_node does with a sample. The
pump keeps one wait set (this subscription and a guard condition to stop it), takes every
ready message as bytes and hands it to ``callback(raw)``. The subscription belongs to the
node (it shows in the graph under the node's name) but is not in ``node.subscriptions``, so
the executor, which serves the services, never sees it.
"""
import threading

from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.type_support import check_for_type_support

__all__ = ['Pump']

_WAKE_NS = 200_000_000          # also wake every 0.2 s to notice a shut-down context


class Pump:
    """Thread taking ``msg_type`` messages of ``topic`` as bytes into ``callback``."""

    def __init__(self, node, msg_type, topic, qos, callback, on_error=None):
        """Create the subscription on ``node`` (not started: call ``start``).

        ``on_error(exc)`` is called for an exception raised by ``callback``; the pump goes on.
        """
        check_for_type_support(msg_type)
        self._node = node
        self._type = msg_type
        self._callback = callback
        self._on_error = on_error
        self._context = node.context
        with node.handle:
            # rcl expands the name (namespace, remaps) as for any subscription of the node
            self._sub = _rclpy.Subscription(node.handle, msg_type, topic, qos.get_c_qos_profile())
        self._gc = GuardCondition(None, None, context=self._context)
        self._stop = False
        self._thread = threading.Thread(target=self._run, name=f'pump {topic}', daemon=True)
        self.taken = 0

    @property
    def topic_name(self):
        """The resolved topic name."""
        return self._sub.get_topic_name()

    def get_publisher_count(self):
        """Publishers matched with the subscription."""
        return self._sub.get_publisher_count()

    def start(self):
        """Start taking messages."""
        self._thread.start()

    def stop(self, timeout=2.0):
        """Stop the thread (waits up to ``timeout`` s) and destroy the subscription."""
        self._stop = True
        try:
            self._gc.trigger()
        except Exception:            # the context may be shut down already
            pass
        if self._thread.is_alive():
            self._thread.join(timeout)
        self._sub.destroy_when_not_in_use()
        self._gc.destroy()

    def _run(self):
        try:
            ws = _rclpy.WaitSet(1, 1, 0, 0, 0, 0, self._context.handle)
        except Exception as exc:          # shut down before the thread got going
            if self._context.ok() and self._on_error is not None:
                self._on_error(exc)
            return
        sub, gc, take, typ, cb = self._sub, self._gc.handle, self._sub.take_message, self._type, self._callback
        while not self._stop:
            try:
                ws.clear_entities()
                ws.add_subscription(sub)
                ws.add_guard_condition(gc)
                ws.wait(_WAKE_NS)
            except Exception:        # the context was shut down under us
                return
            while not self._stop:
                try:
                    got = take(typ, True)
                except Exception:
                    return
                if got is None:
                    break
                self.taken += 1
                try:
                    cb(got[0])
                except Exception as exc:
                    if not self._context.ok():
                        return
                    if self._on_error is not None:
                        self._on_error(exc)
