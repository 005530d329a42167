# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""TF on the wire for attitude_node: ``/tf_static`` and ``/tf`` into the frame tree
(``tf_listen``), the attitude out on ``/tf`` (``publish_tf``), the frames file's static edges
on ``/tf_static`` (``publish_tf_static``). Messages only; the rules are core.frames.tf_ingest's.

QoS as tf2 uses it: ``/tf`` reliable, volatile, depth 100; ``/tf_static`` reliable, transient
local (late joiners get it), depth 100 for the listener and 1 for the broadcaster.
"""
from geometry_msgs.msg import TransformStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

from .health import RefusalLog
from ..cdr import TfEncoder
from ..core.frames.tf_echo import TfEcho
from ..core.frames.tf_ingest import REASONS, static_edges, TfIngest, TfRejected

__all__ = ['TfBridge', 'TF_COUNTS']

#: Diagnostics counters of the bridge.
TF_COUNTS = tuple(f'tf_{r}' for r in REASONS) + ('tf_received', 'tf_published', 'tf_unpublished', 'tf_own')

DYNAMIC_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                         history=HistoryPolicy.KEEP_LAST, depth=100)
_STATIC_IN = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                        history=HistoryPolicy.KEEP_LAST, depth=100)
_STATIC_OUT = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         history=HistoryPolicy.KEEP_LAST, depth=1)


def _stamp_ns(h):
    return h.stamp.sec * 1_000_000_000 + h.stamp.nanosec


def _transform(msg, parent, child, stamp_ns, q, p):
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.header.stamp.sec, t.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = p
    r = t.transform.rotation
    r.w, r.x, r.y, r.z = q
    msg.transforms.append(t)


class TfBridge:
    """Created by the node when any TF parameter is on."""

    def __init__(self, node, tree, p, events):
        """``p``: the node's parameters; ``events``: its EventLog (throttled warnings)."""
        self.node, self.tree, self.events = node, tree, events
        self.counts = dict.fromkeys(TF_COUNTS, 0)
        self.echo = TfEcho()                  # our own output read back is not TF input
        self.refusals = RefusalLog(lambda text: node.get_logger().warn(text))
        self.waiting = None                   # why /tf is not published, while it is not
        self.ingest = TfIngest(tree, protected=(p['body_frame'],))
        self.parent, self.child = p['tf_parent_frame'], p['tf_child_frame']
        self.pub = node.create_publisher(TFMessage, '/tf', DYNAMIC_QOS) if p['publish_tf'] else None
        self._enc = TfEncoder(self.parent, self.child)
        self.subs = []
        if p['tf_listen']:
            self.subs = [node.create_subscription(TFMessage, '/tf_static', lambda m: self._on_tf(m, True), _STATIC_IN),
                         node.create_subscription(TFMessage, '/tf', lambda m: self._on_tf(m, False), DYNAMIC_QOS)]
        self.static_pub = None
        if p['publish_tf_static']:
            self.static_pub = node.create_publisher(TFMessage, '/tf_static', _STATIC_OUT)
            ends = (self.parent, self.child) if p['publish_tf'] else ()
            edges = static_edges(self.tree, *ends)
            self.echo.sent_static(edges)
            self.static_pub.publish(self._message(edges, node.get_clock().now().nanoseconds))

    @staticmethod
    def static_message(tree, stamp_ns, tf_parent=None, tf_child=None):
        """The tree's static edges (the frames file's) as one TFMessage; hung off the /tf edge
        ``tf_parent`` -> ``tf_child`` when given (core.frames.tf_ingest.static_edges)."""
        return TfBridge._message(static_edges(tree, tf_parent, tf_child), stamp_ns)

    @staticmethod
    def _message(edges, stamp_ns):
        msg = TFMessage()
        for parent, child, q, p in edges:
            _transform(msg, parent, child, stamp_ns, q, p)
        return msg

    def _on_tf(self, msg, static):
        refused = []
        for t in msg.transforms:
            self.counts['tf_received'] += 1
            tr, r = t.transform.translation, t.transform.rotation
            parent, child, stamp = t.header.frame_id, t.child_frame_id, _stamp_ns(t.header)
            p, q = (tr.x, tr.y, tr.z), (r.w, r.x, r.y, r.z)
            if self.echo.is_own(parent, child, stamp, p, q, static):
                self.counts['tf_own'] += 1
                continue
            try:
                self.ingest.add(parent, child, stamp, p, q, static)
            except TfRejected as exc:
                self.counts[f'tf_{exc.reason}'] += 1
                refused.append((exc.reason, parent, child, str(exc)))
        self.refusals.add(refused)            # every refused edge named, one WARN per message

    def publish(self, stamp_ns, edge, why=None):
        """The attitude as ``tf_child_frame`` in ``tf_parent_frame`` at the sample's stamp:
        ``edge`` ((x, y, z), (w, x, y, z)) from ``core.processing.tf_out``, None while TF has
        not given a frame of the path (``why`` names it: diagnostics WARN, a throttled log)."""
        if edge is None:
            self.counts['tf_unpublished'] += 1
            self.waiting = why or 'the tf_parent_frame -> tf_child_frame path is not known'
            self.events.event('tf_unpublished', self.waiting)
            return
        self.waiting = None
        self.echo.sent(self.parent, self.child, stamp_ns, edge[0], edge[1])
        self.pub.publish(self._enc.encode(stamp_ns, edge[0], edge[1]))       # serialized, as the other outputs
        self.counts['tf_published'] += 1
