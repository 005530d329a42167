# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A lean loop for the node's hot entities: serialized messages and service requests taken in a
thread of their own, all that are ready at each wake-up, without the executor.

rclpy's executors rebuild a wait set in Python at every wake-up and run each callback as a
task: at 400 Hz that costs more CPU than everything attitude_node does with a sample, and a
service answered through them waits behind that work. The pump keeps one wait set (its
subscriptions, its services and a guard condition to stop it), takes every ready message as
bytes into ``callback(raw)`` and answers every ready request with ``callback(request,
response)``. The entities belong to the node (they show in the graph under its name) but are
not in ``node.subscriptions`` or ``node.services``, so the executor, which serves the
parameters and the timer, never sees them.
"""
import copy
import threading
import time

from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import qos_profile_services_default
from rclpy.qos_overriding_options import _declare_qos_parameters
from rclpy.subscription import Subscription
from rclpy.type_support import check_for_type_support

__all__ = ['Pump']

_WAKE_NS = 200_000_000          # also wake every 0.2 s to notice a shut-down context
_POLL_S = 0.0005                # during a burst of samples, look for requests this often


class _Sub:
    __slots__ = ('handle', 'type', 'callback', 'taken')

    def __init__(self, handle, msg_type, callback):
        self.handle, self.type, self.callback, self.taken = handle, msg_type, callback, 0


class _Srv:
    __slots__ = ('handle', 'type', 'callback', 'served', 'take_type')

    def __init__(self, handle, srv_type, callback, take_type):
        self.handle, self.type, self.callback, self.served = handle, srv_type, callback, 0
        self.take_type = take_type


class Pump:
    """One thread serving subscriptions (serialized messages) and services of ``node``."""

    def __init__(self, node, on_error=None):
        """Entities are added before ``start``; ``on_error(exc)`` is told of a callback's
        exception (the pump goes on)."""
        self._node = node
        self._context = node.context
        self._on_error = on_error
        self._subs = []
        self._srvs = []
        self._gc = GuardCondition(None, None, context=self._context)
        self._stop = self._stopped = False
        self._thread = threading.Thread(target=self._run, name='frames_kin pump', daemon=True)

    def add_subscription(self, msg_type, topic, qos, callback, qos_overriding_options=None):
        """Take ``msg_type`` messages of ``topic`` (expanded and remapped by rcl as usual) as bytes.

        ``qos_overriding_options``: as ``Node.create_subscription``'s, rclpy's own helper declares
        ``qos_overrides.<resolved topic>.subscription.<policy>`` and applies them to a copy of ``qos``."""
        check_for_type_support(msg_type)
        if qos_overriding_options is not None:
            qos = copy.copy(qos)
            _declare_qos_parameters(Subscription, self._node, self._node.resolve_topic_name(topic), qos,
                                    qos_overriding_options)
        with self._node.handle:
            h = _rclpy.Subscription(self._node.handle, msg_type, topic, qos.get_c_qos_profile())
        self._subs.append(_Sub(h, msg_type, callback))
        return h

    def add_service(self, srv_type, name, callback, qos=qos_profile_services_default, take_type=None):
        """Serve ``srv_type`` under ``name``: ``callback(request, response)`` returns the response.

        With ``take_type`` (a class with rclpy's converter attributes, see srvconv.py) requests
        are taken as that type and ``callback(request)`` returns what to send."""
        check_for_type_support(srv_type)
        with self._node.handle:
            h = _rclpy.Service(self._node.handle, srv_type, name, qos.get_c_qos_profile())
        self._srvs.append(_Srv(h, srv_type, callback, take_type))
        return h

    @property
    def served(self):
        """Requests answered so far, over every service."""
        return sum(s.served for s in self._srvs)

    @property
    def taken(self):
        """Messages taken so far, over every subscription."""
        return sum(s.taken for s in self._subs)

    def publisher_count(self, index=0):
        """Publishers matched with subscription ``index``."""
        return self._subs[index].handle.get_publisher_count()

    def start(self):
        """Start serving."""
        self._thread.start()

    def stop(self, timeout=2.0):
        """Stop the thread (waits up to ``timeout`` s) and destroy the entities; a second call
        does nothing. Safe from a context's on_shutdown callback: the thread never asks the
        context anything once stopping (its lock is held during those callbacks)."""
        if self._stopped:
            return
        self._stopped = self._stop = True
        try:
            self._gc.trigger()
        except Exception:            # the context may be shut down already
            pass
        if self._thread.is_alive():
            self._thread.join(timeout)
        for e in self._subs + self._srvs:
            e.handle.destroy_when_not_in_use()
        self._gc.destroy()

    def _down(self):
        # stopping, or the context shut down; never asks the context while stopping
        return self._stop or not self._context.ok()

    def _error(self, exc):
        if not self._down() and self._on_error is not None:
            self._on_error(exc)

    def _run(self):
        subs, srvs = self._subs, self._srvs
        try:
            ws = _rclpy.WaitSet(len(subs), 1, 0, 0, len(srvs), 0, self._context.handle)
        except Exception as exc:          # shut down before the thread got going
            self._error(exc)
            return
        gc = self._gc.handle
        while not self._stop:
            try:
                ws.clear_entities()
                for s in subs:
                    ws.add_subscription(s.handle)
                for s in srvs:
                    ws.add_service(s.handle)
                ws.add_guard_condition(gc)
                ws.wait(_WAKE_NS)
            except Exception:             # the context was shut down under us
                return
            for i, s in enumerate(srvs):      # requests first: a caller is waiting
                if ws.is_ready('service', i) and not self._serve(s):
                    return
            ready = [s for i, s in enumerate(subs) if ws.is_ready('subscription', i)]
            if ready and not self._drain(ready):
                return

    def _take(self, s, heads):
        """One message of ``s`` into ``heads`` (by its source timestamp); False to stop."""
        try:
            got = s.handle.take_message(s.type, True)
        except Exception:
            return False
        if got is not None:
            heads[s] = (got[1]['source_timestamp'], got[0])
        return True

    def _drain(self, ready):
        """Every ready message to its callback, across the topics in the order they were
        published (source timestamps): a magnetometer field published before an IMU sample
        reaches the rules before it even when this thread fell behind both topics, as the
        replay takes them in record order (a topic drained whole first would hold the fields
        back behind the IMU's backlog)."""
        heads = {}
        for s in ready:
            if not self._take(s, heads):
                return False
        polled = None
        while heads and not self._stop:
            s = min(heads, key=lambda k: heads[k][0]) if len(heads) > 1 else next(iter(heads))
            raw = heads.pop(s)[1]
            s.taken += 1
            try:
                s.callback(raw)
            except Exception as exc:
                if self._down():
                    return False
                self._error(exc)
            if not self._take(s, heads):
                return False
            if not heads:
                # the other topics once more: a driver sends the field just before its IMU
                # sample, which has often come meanwhile (one wake-up for both, not two)
                for t in self._subs:
                    if t is not s and not self._take(t, heads):
                        return False
                if not heads:
                    break
            # a burst (the driver, or this thread, fell behind): a request that came meanwhile
            # is answered between two samples once _POLL_S has passed, not after the burst (a
            # poll of the services costs about 2 us each), and the topics found empty are looked
            # at again (also when the topics take turns, a field then its sample: never a loop
            # that starves the services); one sample per wake-up, the usual case, costs nothing more
            now = time.monotonic()
            if polled is None:
                polled = now
            elif now - polled >= _POLL_S:
                if not self._serve_all():
                    return False
                polled = now
            for t in self._subs:
                if t not in heads and not self._take(t, heads):
                    return False
        return not self._stop

    def _serve_all(self):
        for s in self._srvs:
            if not self._serve(s):
                return False
        return True

    def _serve(self, s):
        take_type = s.take_type or s.type.Request
        while not self._stop:
            try:
                got = s.handle.service_take_request(take_type)
            except Exception:
                return False
            if got is None or got[0] is None or got[1] is None:     # nothing (left) to take
                return True
            req, header = got
            try:
                res = s.callback(req) if s.take_type else s.callback(req, s.type.Response())
            except Exception as exc:
                if self._down():
                    return False
                self._error(exc)
                res = _failed(s.type.Response(), exc)      # a caller never waits for nothing
            if not self._send(s, res, header.request_id):
                return False
        return False

    def _send(self, s, res, request_id):
        """Send ``res``; where rclpy cannot convert it, a failure response instead (False once
        the context is down)."""
        for retry in (True, False):
            try:
                s.handle.service_send_response(res, request_id)
                s.served += 1
                return True
            except Exception as exc:
                if self._down():
                    return False
                self._error(exc)
                if not (retry and isinstance(exc, _CONVERSION_ERRORS)):     # the transport: no second try
                    return True
                res = _failed(s.type.Response(), exc)
        return True


#: what rclpy raises when it cannot convert a response (a field of the wrong type or range)
_CONVERSION_ERRORS = (TypeError, ValueError, OverflowError, AssertionError)


def _failed(res, exc):
    """A response saying what went wrong, where the type has success/message fields."""
    if hasattr(res, 'success'):
        res.success = False
    if hasattr(res, 'message'):
        res.message = f'internal error: {type(exc).__name__}: {exc}'
    return res
