# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Python clients of attitude_node for other nodes.

- ``FrameClient(node)``: ``transform_point / transform_vector / transform_velocity`` through the
  ``transform_vector`` service, one call at a time, answered in about the service's own time
  (it waits on the response itself instead of through an executor: with rclpy 7.1,
  ``rclpy.spin_until_future_complete`` leaves tasks on the executor at every call and gets
  slower with each, docs/node.md). Errors are raised typed, with the service's message.
- ``FrameListener(node)``: the same queries answered locally from a copy of the node's frame
  tree (``core.FrameTree``): the static part fetched once with ``list_frames``, the attitude
  from ``attitude/pose`` and ``attitude/twist`` as they are published, the node's dynamic
  edges from ``/tf`` as they are published there. No round trip; what tf2's
  ``TransformListener`` is to ``lookup_transform``. A latest-time query on data older than
  ``max_age_s`` raises ``StaleDataError``.

Neither touches the caller's executor: their endpoints are the node's but are served on their
own wait sets (the listener in a thread of its own), so they work whether or not, and however,
the caller spins.
"""
import threading
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import qos_profile_services_default, QoSProfile, ReliabilityPolicy
from rclpy.type_support import check_for_type_support

from .. import cdr
from ..core import errors
from ..core.frames.frame_tree import FrameTree

__all__ = ['FrameClient', 'FrameListener', 'RESPONSE_QOS', 'ServiceUnavailable', 'ServiceTimeout',
           'TransformFailed']

#: The clients' QoS: the services default with a response history of 100 instead of 10.
#: rmw_fastrtps sends every response of a service to every client of it, and each client's
#: reader keeps the last ``depth`` of them until its own is picked out. With several clients
#: calling at once on a loaded machine, 10 is not enough: 8 clients with one core busy lost
#: 28 of about 2150 calls with depth 10, none of about 910 with 100 (docs/node.md).
RESPONSE_QOS = QoSProfile(history=qos_profile_services_default.history, depth=100,
                          reliability=qos_profile_services_default.reliability,
                          durability=qos_profile_services_default.durability)


class TransformFailed(errors.TransformError):
    """The service refused the request; ``message`` is its reason."""


class ServiceUnavailable(errors.FramesKinError, ConnectionError):
    """No attitude_node answers the service (not started, other namespace or domain)."""


class ServiceTimeout(errors.FramesKinError, TimeoutError):
    """The service did not answer within the timeout."""


def _error_from(res):
    # the answer's error_code (tf2_msgs/TF2Error's numbers) gives the type, its message the text
    # ("<ExceptionType>: <reason>", the type's name dropped)
    exc = errors.error_from_code(res.error_code, res.message.partition(': ')[2] or res.message)
    return TransformFailed(res.message) if type(exc) is errors.TransformError else exc


def _stamp_ns(stamp):
    """None, int ns, builtin_interfaces Time or rclpy Time -> int ns (0 = latest)."""
    if stamp is None:
        return 0
    if isinstance(stamp, int):
        return stamp
    if hasattr(stamp, 'nanoseconds'):
        return int(stamp.nanoseconds)
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class _RawClient:
    """A service client of the node that waits on its own wait set (not in node.clients)."""

    def __init__(self, node, srv_type, name):
        check_for_type_support(srv_type)
        self._type = srv_type
        self._context = node.context
        with node.handle:
            self._cli = _rclpy.Client(node.handle, srv_type, name, RESPONSE_QOS.get_c_qos_profile())
        self._ws = _rclpy.WaitSet(0, 0, 0, 1, 0, 0, self._context.handle)
        self._lock = threading.Lock()
        self.name = name

    def ready(self):
        """True once a server is matched."""
        return self._cli.service_server_is_available()

    def wait_for_service(self, timeout):
        """Until a server is matched (True) or ``timeout`` s pass (False)."""
        t_end = time.monotonic() + timeout
        while not self.ready():
            if time.monotonic() >= t_end:
                return False
            time.sleep(0.01)
        return True

    def call(self, request, timeout):
        """The response, or ServiceUnavailable / ServiceTimeout."""
        with self._lock:
            if not self.ready():
                raise ServiceUnavailable(f'no server for {self.name} (is attitude_node running, in this '
                                         'namespace and ROS_DOMAIN_ID?)')
            seq = self._cli.send_request(request)
            t_end = time.monotonic() + timeout
            while True:
                left = t_end - time.monotonic()
                if left <= 0:
                    raise ServiceTimeout(f'{self.name} did not answer within {timeout:g} s')
                self._ws.clear_entities()
                self._ws.add_client(self._cli)
                self._ws.wait(int(left * 1e9))
                while True:
                    header, res = self._cli.take_response(self._type.Response)
                    if header is None:
                        break
                    if header.request_id.sequence_number == seq:
                        return res
                    # an answer to an earlier call that timed out: dropped

    def destroy(self):
        """Release the client."""
        self._cli.destroy_when_not_in_use()
        self._ws.destroy_when_not_in_use()


class FrameClient:
    """Calls attitude_node's ``transform_vector``; one typed method per kind of quantity.

    ``FrameClient(node, service='transform_vector')``: ``service`` is resolved like any
    service name of ``node`` (its namespace and remaps apply). Thread-safe; calls are serial.
    """

    def __init__(self, node, service='transform_vector'):
        """Create the client on ``node`` (nothing is sent until the first call)."""
        from frames_kin_interfaces.srv import TransformVector
        self._TV = TransformVector
        self._cli = _RawClient(node, TransformVector, service)
        self.last_stamp_ns = None

    def wait_for_service(self, timeout=10.0):
        """Until attitude_node's service is matched (True), or ``timeout`` s (False)."""
        return self._cli.wait_for_service(timeout)

    def _call(self, kind, source, target, xyz, point, stamp, timeout):
        req = self._TV.Request(source_frame=source, target_frame=target, kind=kind)
        req.vector.x, req.vector.y, req.vector.z = (float(c) for c in xyz)
        req.point.x, req.point.y, req.point.z = (float(c) for c in point)
        req.stamp.sec, req.stamp.nanosec = divmod(_stamp_ns(stamp), 1_000_000_000)
        res = self._cli.call(req, timeout)
        if not res.success:
            raise _error_from(res)
        self.last_stamp_ns = res.stamp.sec * 1_000_000_000 + res.stamp.nanosec
        return (res.vector.x, res.vector.y, res.vector.z)

    def transform_point(self, source, target, xyz, stamp=None, timeout=1.0):
        """A position in ``source`` -> ``target`` coordinates (m): rotation and translation.

        ``stamp``: None (the latest), int ns, or a Time. Raises FrameLookupError,
        ConnectivityError, ExtrapolationError, InvalidInputError (with the service's message),
        ServiceUnavailable or ServiceTimeout.
        """
        return self._call(0, source, target, xyz, (0.0, 0.0, 0.0), stamp, timeout)

    def transform_vector(self, source, target, xyz, stamp=None, timeout=1.0):
        """A free vector (direction, force, angular velocity): rotation only."""
        return self._call(1, source, target, xyz, (0.0, 0.0, 0.0), stamp, timeout)

    def transform_velocity(self, source, target, xyz, point=(0.0, 0.0, 0.0), stamp=None, timeout=1.0):
        """Velocity ``xyz`` (m/s, seen from ``source``) of a point at ``point`` (m, in ``source``),
        as seen from ``target`` in its coordinates (transport theorem)."""
        return self._call(2, source, target, xyz, point, stamp, timeout)

    def destroy(self):
        """Release the client."""
        self._cli.destroy()


class FrameListener:
    """A local copy of attitude_node's frame tree, kept current from its topics.

    ``FrameListener(node, prefix='', history_s=10.0, timeout=10.0, max_age_s=1.0)``:
    ``prefix`` is where the node's names live (its namespace, e.g. ``/robot1``; '' for names
    relative to ``node``). ``wait(timeout)`` blocks until the static tree is fetched and one
    attitude sample has arrived. Queries are those of ``FrameClient`` but answered from
    ``tree`` (a ``core.FrameTree``), raising the core's FrameLookupError, ConnectivityError or
    ExtrapolationError. ``history_s`` bounds the samples kept for stamped lookups, like the
    node's own parameter.

    Moving edges: the attitude (``body_frame`` in ``world_frame``) from ``attitude/pose`` and
    ``attitude/twist``; the node's dynamic edges that came from ``/tf`` (``tf_listen``) from
    ``/tf`` itself, for the frames and parents the node's tree had at the last ``refresh()``
    (a frame that reached the node later is known after the next ``refresh()``).

    Staleness: a query at the latest time (``stamp`` None or 0) whose path crosses a moving
    edge that received nothing for more than ``max_age_s`` s (wall time, so bags and sim time
    alike) raises ``StaleDataError`` (an ExtrapolationError) instead of answering with the last
    attitude as if it were current: the node is down or its output stopped. None turns the
    check off. A query at an explicit stamp is answered from the history as it is.

    Shutdown: the listener stops its thread and releases its endpoints when the node's context
    shuts down (``rclpy.shutdown()``), so ``destroy()`` is optional there.
    """

    def __init__(self, node, prefix='', history_s=10.0, timeout=10.0, max_age_s=1.0):
        """Fetch the static tree now (``ServiceUnavailable`` if the node does not answer within
        ``timeout``) and start the thread that follows the attitude and /tf."""
        from geometry_msgs.msg import PoseStamped, TwistStamped
        from tf2_msgs.msg import TFMessage

        from frames_kin_interfaces.srv import ListFrames
        from .pump import Pump
        from .tf_bridge import DYNAMIC_QOS
        if max_age_s is not None and not max_age_s > 0:
            raise errors.InvalidInputError(f'FrameListener: max_age_s must be > 0 or None, got {max_age_s!r}')
        p = (prefix.rstrip('/') + '/') if prefix else ''
        self._history_s = history_s
        self.max_age_s = max_age_s
        self._lf = _RawClient(node, ListFrames, p + 'list_frames')
        self._ListFrames = ListFrames
        self._lock = threading.Lock()
        self._pending = {}                # stamp -> (q or None, w or None) until both came
        self._rx = {}                     # moving child frame -> time.monotonic() of its last sample
        self._dynamic = {}                # TF-fed dynamic child -> its parent
        self._moving = {}                 # (target, source) -> (tree version, moving edges of the path)
        self.samples = 0
        self._got = threading.Event()
        self.tree = None
        self.world = self.body = None
        self._destroyed = False
        if not self._lf.wait_for_service(timeout):
            raise ServiceUnavailable(f'no attitude_node answers {self._lf.name} within {timeout:g} s')
        self.refresh(timeout)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self._pump = Pump(node)
        self._pump.add_subscription(PoseStamped, p + 'attitude/pose', qos, self._on_pose)
        self._pump.add_subscription(TwistStamped, p + 'attitude/twist', qos, self._on_twist)
        self._pump.add_subscription(TFMessage, '/tf', DYNAMIC_QOS, self._on_tf)
        self._pump.start()
        # without this, rclpy.shutdown() with the thread still in its wait set aborts the
        # process at exit (std::terminate, rc 134); the context holds a weak reference only
        node.context.on_shutdown(self._on_shutdown)

    def refresh(self, timeout=10.0):
        """Fetch the node's frames again (e.g. after frames arrived from TF at the node)."""
        from ..core.yamlio import safe_load
        res = self._lf.call(self._ListFrames.Request(), timeout)
        d = safe_load(res.yaml) or {}
        tree = FrameTree(history_s=self._history_s)
        dynamic = {}
        # parents before children: a frame is added once its parent is known (or is a root)
        todo = dict(d)
        known = {f for f, par in zip(res.frames, res.parents) if not par}
        while todo:
            ready = [c for c, e in todo.items() if e['parent'] in known or e['parent'] not in todo]
            if not ready:
                raise errors.FrameTreeError(f'list_frames returned a tree that does not close: {sorted(todo)}')
            for c in sorted(ready):
                e = todo.pop(c)
                q, pp = tuple(e['quaternion_wxyz']), tuple(e['translation'])
                if e['kind'] == 'dynamic':
                    tree.add_frame(c, e['parent'], dynamic=True)
                    dynamic[c] = e['parent']
                elif e['kind'] == 'rate':
                    tree.add_frame(c, e['parent'], q, pp, w=tuple(e['angular_velocity']),
                                   v=tuple(e['velocity']), t_ref_ns=int(e['t_ref_ns']))
                else:
                    tree.add_frame(c, e['parent'], q, pp)
                known.add(c)
        with self._lock:
            old = self.tree
            self.tree = tree
            if old is not None:                   # keep what was received on every moving edge
                for c, parent in dynamic.items():
                    if old.has_frame(c) and old.parent(c) == parent:
                        for smp in list(old._edges[c].hist):
                            tree.set_dynamic(c, *smp)
            self._dynamic = dynamic
            self._moving = {}                     # versions are the old tree's

    def wait(self, timeout=10.0):
        """Until an attitude sample has arrived (True) or ``timeout`` s passed (False)."""
        return self._got.wait(timeout)

    def _on_pose(self, raw):
        d = cdr.decode_stamped(raw, 7)
        if d is None:
            return
        stamp, frame, v = d
        self._join(stamp, 0, (v[6], v[3], v[4], v[5]), world=frame)

    def _on_twist(self, raw):
        d = cdr.decode_stamped(raw, 6)
        if d is None:
            return
        stamp, frame, v = d
        self._join(stamp, 1, (v[3], v[4], v[5]), body=frame)

    def _on_tf(self, raw):
        # the node's TF-fed dynamic edges; anything else on /tf (the node's own publish_tf
        # output, edges the node refused or does not know) is not in the copy and is skipped
        msg = cdr.decode_tf(raw)
        if not msg:
            return
        now = time.monotonic()
        with self._lock:
            for stamp, parent, child, p, q in msg:
                parent, child = parent.lstrip('/'), child.lstrip('/')
                if child == self.body or self._dynamic.get(child) != parent:
                    continue
                try:
                    self.tree.set_dynamic(child, stamp, q, p)
                except errors.FramesKinError:             # older than the newest, or bad values
                    continue                              # (the node refuses them too)
                self._rx[child] = now

    def _join(self, stamp, i, value, world=None, body=None):
        with self._lock:
            if world is not None:
                self.world = world
            if body is not None:
                self.body = body
            got = self._pending.setdefault(stamp, [None, None])
            got[i] = value
            if got[0] is None or got[1] is None or self.body is None:
                if len(self._pending) > 64:              # a partner that never came
                    for s in sorted(self._pending)[:-32]:
                        del self._pending[s]
                return
            del self._pending[stamp]
            q, w = got
            try:
                self.tree.set_dynamic(self.body, stamp, q, w=w)
            except errors.ExtrapolationError:            # the node reset: stamps went back
                self.tree.clear_history(self.body)
                self.tree.set_dynamic(self.body, stamp, q, w=w)
            self._rx[self.body] = time.monotonic()
            self.samples += 1
        self._got.set()

    def _stamp(self, target, source, stamp):
        """The stamp to query at; at the latest, StaleDataError when a moving edge of the path
        has been silent for more than max_age_s."""
        ns = 0 if stamp is None else _stamp_ns(stamp)
        if ns == 0 and self.max_age_s is not None:
            tree = self.tree
            got = self._moving.get((target, source))
            if got is None or got[0] != tree.version:          # per pair until the tree changes: ~0.3 us a query
                got = self._moving[(target, source)] = (tree.version, tree.moving_edges(target, source))
            now = time.monotonic()
            for f in got[1]:
                t = self._rx.get(f)
                if t is not None and now - t > self.max_age_s:
                    raise errors.StaleDataError(
                        f'the latest {f!r} in {self.tree.parent(f)!r} was received {now - t:.3g} s ago, more than '
                        f'max_age_s {self.max_age_s:g} s (is attitude_node, or the /tf source, still running?)')
        return ns

    def transform_point(self, source, target, xyz, stamp=None):
        """A position, source -> target (the core's ``FrameTree.transform_point``)."""
        return self.tree.transform_point(target, source, xyz, self._stamp(target, source, stamp))

    def transform_vector(self, source, target, xyz, stamp=None):
        """A free vector, source -> target (rotation only)."""
        return self.tree.transform_vector(target, source, xyz, self._stamp(target, source, stamp))

    def transform_velocity(self, source, target, xyz, point=(0.0, 0.0, 0.0), stamp=None):
        """A velocity at ``point``, source -> target (transport theorem)."""
        return self.tree.transform_velocity(target, source, xyz, point, self._stamp(target, source, stamp))

    def lookup(self, target, source, stamp=None):
        """The core ``Motion`` of ``source`` in ``target`` (tf2's order: target first)."""
        return self.tree.lookup(target, source, self._stamp(target, source, stamp))

    def _on_shutdown(self):
        self.destroy()

    def destroy(self):
        """Stop following and release the endpoints (again: nothing)."""
        if self._destroyed:
            return
        self._destroyed = True
        self._pump.stop()
        self._lf.destroy()
