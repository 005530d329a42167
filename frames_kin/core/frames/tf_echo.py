# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A node's own TF output, known again when it comes back on its own TF input (no ROS here).

With ``tf_listen`` and ``publish_tf`` / ``publish_tf_static`` the node's subscriptions receive
what its publishers send. Read back, its ``/tf_static`` (the file's edges turned to hang off the
``/tf`` edge: ``enu -> ned``, ``flu -> frd``, ...) would be refused as cycles, second parents and
writes to the integrator's edge, and counted and warned about as faults.

Why by content and not by publisher: rclpy (Jazzy) gives a subscription callback no publisher
gid (its message info has the timestamps and sequence numbers only) and has no
``ignore_local_publications``; the content is exact (CDR carries the doubles bit for bit, and
the node publishes from the very tuples it remembers here). A transform equal to one the node
sent tells the tree nothing new, whoever sent it, so dropping it is right in every case; one
that differs (another publisher of the same edge) still goes through tf2's rules and is refused
and named as it should be.
"""
import collections
import threading

__all__ = ['TfEcho']


class TfEcho:
    """What the node sent: its static edges, and its ``/tf`` edge over the last ``keep`` stamps."""

    def __init__(self, keep=2048):
        """``keep``: ``/tf`` samples remembered (2048: 5 s at 400 Hz, far more than an echo's delay)."""
        self._static = {}                          # (parent, child) -> (p, q)
        self._dynamic = collections.OrderedDict()  # (parent, child, stamp ns) -> (p, q)
        self._keep = keep
        self._lock = threading.Lock()             # the IMU thread sends, the executor receives

    def sent_static(self, edges):
        """The ``/tf_static`` message sent: (parent, child, q (w, x, y, z), p m) each (it replaces
        the last one, as a transient-local depth-1 publisher does)."""
        with self._lock:
            self._static = {(a, b): (tuple(p), tuple(q)) for a, b, q, p in edges}

    def sent(self, parent, child, stamp_ns, p, q):
        """One ``/tf`` transform sent: ``p`` m, ``q`` (w, x, y, z)."""
        with self._lock:
            d = self._dynamic
            d[(parent, child, int(stamp_ns))] = (tuple(p), tuple(q))
            if len(d) > self._keep:
                d.popitem(last=False)

    def is_own(self, parent, child, stamp_ns, p, q, static):
        """True when this transform is one the node sent (frame ids with any leading ``/`` dropped)."""
        parent, child = str(parent).lstrip('/'), str(child).lstrip('/')
        with self._lock:
            got = self._static.get((parent, child)) if static else self._dynamic.get((parent, child, int(stamp_ns)))
        return got is not None and got == (tuple(p), tuple(q))
