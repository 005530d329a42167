# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""TF on the wire for attitude_node: ``/tf_static`` and ``/tf`` into the frame tree
(``tf_listen``), the attitude out on ``/tf`` (``publish_tf``), the frames file's static edges
on ``/tf_static`` (``publish_tf_static``). Messages only; the rules are core.frames.tf_ingest's.

QoS as tf2 uses it: ``/tf`` reliable, volatile, depth 100; ``/tf_static`` reliable, transient
local (late joiners get it), depth 100 for the listener and 1 for the broadcaster.

Never a second parent (tf2's rule across nodes): with ``tf_listen``, an edge for
``tf_child_frame`` from another node (any TF transform for it that this node did not send)
holds this node's ``/tf`` edge until ``tf_yield_timeout`` s after the last one, and the first
``tf_yield_timeout`` s after start too, so that a localiser running before the node is heard
before the node publishes. ``publish_tf_static`` republishes its set without the children that
another node publishes (on ``/tf_static``, or on ``/tf`` with ``tf_listen``).
"""
import time

from geometry_msgs.msg import TransformStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

from .health import RefusalLog
from ..cdr import TfEncoder
from ..core.frames.tf_echo import TfEcho
from ..core.frames.tf_ingest import for_params, published_static, REASONS, replaced_text, static_edges, TfRejected

__all__ = ['TfBridge', 'TF_COUNTS']

#: Diagnostics counters of the bridge.
TF_COUNTS = tuple(f'tf_{r}' for r in REASONS) + ('tf_received', 'tf_published', 'tf_unpublished', 'tf_own',
                                                 'tf_other_parent', 'tf_held', 'tf_static_left_out')

DYNAMIC_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                         history=HistoryPolicy.KEEP_LAST, depth=100)
_STATIC_IN = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                        history=HistoryPolicy.KEEP_LAST, depth=100)
#: what tf2 and robot_state_publisher use: /tf_static latched, /tf reliable
STATIC_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                        history=HistoryPolicy.KEEP_LAST, depth=1)


def _steady():
    from rclpy.clock import Clock, ClockType
    return Clock(clock_type=ClockType.STEADY_TIME)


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
        self.log = node.get_logger()
        self.counts = dict.fromkeys(TF_COUNTS, 0)
        self.echo = TfEcho()                  # our own output read back is not TF input
        self.refusals = RefusalLog(lambda text: node.get_logger().warn(text))
        self.waiting = None                   # why /tf is not published, while it is not
        self.listen = p['tf_listen']
        self.ingest = for_params(tree, p)
        self.parent, self.child = p['tf_parent_frame'], p['tf_child_frame']
        self.pub = node.create_publisher(TFMessage, '/tf', DYNAMIC_QOS) if p['publish_tf'] else None
        self._enc = TfEncoder(self.parent, self.child)
        # the second-parent guard: (other parent, monotonic time of its last edge) or None
        self.timeout = p['tf_yield_timeout']
        self.other = None
        self.held = self.pub is not None and self.listen and self.timeout > 0.0
        self._start = time.monotonic()
        self.subs = []
        if self.listen:
            self.subs = [node.create_subscription(TFMessage, '/tf_static', lambda m: self._on_tf(m, True), _STATIC_IN),
                         node.create_subscription(TFMessage, '/tf', lambda m: self._on_tf(m, False), DYNAMIC_QOS)]
        self.static_pub = None
        self._static_all, self._left_out, self._static_children = [], {}, frozenset()
        if p['publish_tf_static']:
            self.static_pub = node.create_publisher(TFMessage, '/tf_static', STATIC_QOS)
            ends = (self.parent, self.child) if p['publish_tf'] else ()
            self._static_all = static_edges(self.tree, *ends)     # the file's: before any TF is taken
            self._static_children = frozenset(e[1] for e in self._static_all)
            self.echo.sent_static(self._static_all)       # the full set stays ours when reduced
            if not self.listen:                           # only to hear who else publishes which edge
                self.subs.append(node.create_subscription(TFMessage, '/tf_static',
                                                          lambda m: self._on_tf(m, True), _STATIC_IN))
        # the first tf_yield_timeout s: others' edges heard before ours go out (a late joiner)
        self.static_held = self.static_pub is not None and self.timeout > 0.0
        if not self.static_held and self.static_pub is not None:
            self._publish_static()
        self._warm, self._n_pubs = self.held or self.static_held, -1
        if (self.pub is not None and self.listen) or self.static_pub is not None:
            self._timer = node.create_timer(0.1, self._tick, clock=_steady())

    def _publish_static(self):
        edges = published_static(self._static_all, self._left_out)
        self.counts['tf_static_left_out'] = len(self._static_all) - len(edges)
        self.static_pub.publish(self._message(edges, self.node.get_clock().now().nanoseconds))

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
            child = child.lstrip('/')
            if child in self._static_children and child not in self._left_out:
                self._leave_out(parent.lstrip('/'), child, static)
            if not self.listen:
                continue
            if child == self.child:           # another node's parent for our /tf child: never two
                self._other_parent(parent.lstrip('/'))
                continue
            try:
                if self.ingest.add(parent, child, stamp, p, q, static) == 'replaced':
                    self.log.info(replaced_text(parent, child, self.ingest.replaced[child.lstrip('/')],
                                                '/tf_static' if static else '/tf'))
            except TfRejected as exc:
                self.counts[f'tf_{exc.reason}'] += 1
                refused.append((exc.reason, parent, child, str(exc)))
        self.refusals.add(refused)            # every refused edge named, one WARN per message

    def _leave_out(self, parent, child, static):
        # another node publishes ``child``: our /tf_static goes again without it (latched)
        self._left_out[child] = parent
        if self.static_held:
            return                            # the first message goes out without it
        self.log.warn(f'/tf_static: {parent!r} -> {child!r} is published by another node '
                      f"({'/tf_static' if static else '/tf'}); this node's edge for {child!r} is left out "
                      'of its /tf_static from now on')
        self._publish_static()

    def _other_parent(self, parent):
        now = time.monotonic()
        self.counts['tf_other_parent'] += 1
        if self.other is None:
            what = (f'this node stops publishing {self.parent!r} -> {self.child!r} on /tf until {self.timeout:g} s '
                    'after its last one (tf_yield_timeout)') if self.pub is not None else 'its edge is not taken'
            self.log.warn(f'TF: another node publishes {parent!r} -> {self.child!r} (tf_child_frame); {what}')
        self.other = (parent, now)
        self.held = self.pub is not None

    def _tick(self):
        """Steady 10 Hz: end the start hold (tf_yield_timeout s with no new TF publisher
        discovered: discovery here takes up to 2.6 s) and a yield whose other node went quiet."""
        now = time.monotonic()
        if self.other is not None and now - self.other[1] >= self.timeout:
            self.log.info(f'TF: no {self.other[0]!r} -> {self.child!r} from another node for {self.timeout:g} s: '
                          f'publishing {self.parent!r} -> {self.child!r} on /tf again')
            self.other = None
        if self._warm:
            n = self.node.count_publishers('/tf') + self.node.count_publishers('/tf_static')
            if n != self._n_pubs:             # a publisher just discovered: its data may follow
                self._n_pubs, self._start = n, now
            if now - self._start < self.timeout:
                return
            self._warm = False
            if self.static_held:
                self.static_held = False
                if self._left_out:
                    self.log.warn('/tf_static: left out, published by another node: '
                                  + ', '.join(f'{p!r} -> {c!r}' for c, p in sorted(self._left_out.items())))
                self._publish_static()
        if self.other is None:
            self.held = False

    def yielding(self):
        """The diagnostics text while another node's parent holds our /tf edge, else None."""
        o = self.other
        if o is None or self.pub is None:
            return None
        return (f'/tf not published: another node publishes {o[0]!r} -> {self.child!r} (tf_child_frame) '
                f'{time.monotonic() - o[1]:.1f} s ago; resumes {self.timeout:g} s after its last')

    def publish(self, stamp_ns, edge, why=None):
        """The attitude as ``tf_child_frame`` in ``tf_parent_frame`` at the sample's stamp:
        ``edge`` ((x, y, z), (w, x, y, z)) from ``core.processing.tf_out``, None while TF has
        not given a frame of the path (``why`` names it: diagnostics WARN, a throttled log)."""
        if self.held:                         # the second-parent guard (one flag on the hot path)
            self.counts['tf_held'] += 1
            return
        if edge is None:
            self.counts['tf_unpublished'] += 1
            self.waiting = why or 'the tf_parent_frame -> tf_child_frame path is not known'
            self.events.event('tf_unpublished', self.waiting)
            return
        self.waiting = None
        if self.listen:                       # only a node that listens reads it back
            self.echo.sent(self.parent, self.child, stamp_ns, edge[0], edge[1])
        self.pub.publish(self._enc.encode(stamp_ns, edge[0], edge[1]))       # serialized, as the other outputs
        self.counts['tf_published'] += 1
