# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_lifecycle_node over real DDS, driven through its lifecycle services (change_state,
get_state) from this process: every transition, what exists in each state (read from the ROS
graph, not from the node), the attitude kept over deactivate/activate (checked against the core
run offline on the whole stream), and a configure that fails on a bad frames file."""
import numpy as np
import pytest

from support.rosclient import Client, offline, quat, stamp_ns, stream
from support.rosproc import NodeProcess

FQN = '/attitude_node'


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


class Lifecycle:
    """change_state / get_state of a managed node, as any lifecycle client calls them."""

    def __init__(self, ros, c, fqn=FQN):
        from lifecycle_msgs.srv import ChangeState, GetState
        self.c, self.ros = c, ros
        self.ChangeState, self.GetState = ChangeState, GetState
        self.cs = ros.create_client(ChangeState, f'{fqn}/change_state')
        self.gs = ros.create_client(GetState, f'{fqn}/get_state')
        assert c.spin(20.0, lambda: self.cs.service_is_ready() and self.gs.service_is_ready())
        # service_is_ready says the node's request readers see us; on a loaded machine the node
        # may not yet see our response readers, and Fast DDS then drops its reply ("failed to
        # send response (timeout)"). Probe both services with requests that change nothing (a
        # get_state; a transition label that does not exist) until each is answered once.
        probe = ChangeState.Request()
        probe.transition.label = 'no_such_transition'
        for client, req in ((self.gs, GetState.Request()), (self.cs, probe)):
            assert any(self._answered(client, req) for _ in range(10)), f'{client.srv_name} never answered'

    def _answered(self, client, req, timeout=2.0):
        fut = client.call_async(req)
        self.c.spin(timeout, fut.done)
        return fut.done()

    def state(self):
        return self.c.call(self.gs, self.GetState.Request()).current_state.label

    def change(self, transition_id):
        req = self.ChangeState.Request()
        req.transition.id = transition_id
        return self.c.call(self.cs, req).success

    def destroy(self):
        self.ros.destroy_client(self.cs)
        self.ros.destroy_client(self.gs)


def _graph(ros, c):
    """What the graph shows of the node: pose publishers, IMU subscribers, transform_vector."""
    c.spin(0.05)
    return (ros.count_publishers('/attitude/pose'), ros.count_subscribers('/imu/data_raw'),
            c.tv.service_is_ready())


class Managed:
    """A managed node process, a client and (once ``connect``ed) its lifecycle client; on a clean
    exit of the block the process must have ended with 0 and no traceback (``err`` its log)."""

    def __init__(self, ros, *args):
        self.ros, self.proc, self.c, self.lc, self.err = ros, NodeProcess(*args, exe='attitude_lifecycle_node'), \
            Client(ros), None, ''

    def connect(self):
        self.lc = Lifecycle(self.ros, self.c)
        return self.lc

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if self.lc is not None:
            self.lc.destroy()
        self.c.destroy()
        _, rc, _, self.err = self.proc.stop()
        if exc_type is None:
            assert rc == 0 and 'Traceback' not in self.err, self.err


def _wait_graph(ros, c, want, timeout=15.0):
    assert c.spin(timeout, lambda: _graph(ros, c) == want), (_graph(ros, c), want)


def test_every_transition_over_dds(ros):
    from lifecycle_msgs.msg import Transition as T
    with Managed(ros, '-p', 'diagnostics_period:=0.2') as m:
        proc, c = m.proc, m.c
        assert proc.wait_for('waiting for configure', 30.0), proc.err
        lc = m.connect()
        assert lc.state() == 'unconfigured'
        _wait_graph(ros, c, (0, 0, False))
        assert lc.change(T.TRANSITION_CONFIGURE) and lc.state() == 'inactive'
        _wait_graph(ros, c, (1, 0, False))             # outputs exist, no input, no services
        assert lc.change(T.TRANSITION_ACTIVATE) and lc.state() == 'active'
        _wait_graph(ros, c, (1, 1, True))
        c.wait_ready()
        samples = stream(200)
        first, second = samples[:100], samples[100:]
        assert c.send_stream(first)
        # deactivate: input and output stop ...
        assert lc.change(T.TRANSITION_DEACTIVATE) and lc.state() == 'inactive'
        _wait_graph(ros, c, (1, 0, False))
        n0 = len(c.pose)
        for s, w in second[:20]:
            c.send(s, w)
        c.spin(1.0)
        assert len(c.pose) == n0
        # ... and the state is kept: activated again, the rest of the stream continues the
        # attitude the first part left (the core offline on the whole stream, minus the 20 lost)
        assert lc.change(T.TRANSITION_ACTIVATE) and lc.state() == 'active'
        _wait_graph(ros, c, (1, 1, True))
        c.wait_ready()
        kept = first + second[20:]
        assert c.send_stream(second[20:])
        assert [stamp_ns(m.header) for m in c.pose] == [s for s, _ in kept]
        ref, _ = offline(kept)
        err = max(np.abs(np.array(quat(m.pose.orientation)) - q).max() for m, (q, _) in zip(c.pose, ref))
        assert err < 1e-12, err
        assert lc.change(T.TRANSITION_DEACTIVATE) and lc.change(T.TRANSITION_CLEANUP)
        assert lc.state() == 'unconfigured'
        _wait_graph(ros, c, (0, 0, False))             # everything released
        # configure again after cleanup, then shut down from inactive
        assert lc.change(T.TRANSITION_CONFIGURE) and lc.state() == 'inactive'
        _wait_graph(ros, c, (1, 0, False))
        assert lc.change(T.TRANSITION_INACTIVE_SHUTDOWN) and lc.state() == 'finalized'
        _wait_graph(ros, c, (0, 0, False))
    for word in ('configured', 'attitude_node up', 'deactivated: attitude kept', 'cleaned up'):
        assert word in m.err, word


def test_failed_configure_reports_why_and_stays_unconfigured(ros, tmp_path):
    from lifecycle_msgs.msg import Transition as T
    bad = tmp_path / 'frames.yaml'
    bad.write_text('frames:\n  imu_link: {parent: nowhere, rpy_deg: [0, 0, 0]\n')     # not YAML
    with Managed(ros, '-p', f'frames_file:={bad}') as m:
        proc, c = m.proc, m.c
        assert proc.wait_for('waiting for configure', 30.0), proc.err
        lc = m.connect()
        assert not lc.change(T.TRANSITION_CONFIGURE)
        assert lc.state() == 'unconfigured'
        line = proc.wait_for('configure failed: .*', 10.0)
        assert line and str(bad) in line.group(0), proc.err
        _wait_graph(ros, c, (0, 0, False))
        assert proc.proc.poll() is None                 # still there, for a configure with a good file


def test_autostart_drives_it_to_active(ros):
    with Managed(ros, '-p', 'autostart:=true', '-p', 'diagnostics_period:=0.2') as m:
        proc, c = m.proc, m.c
        assert proc.wait_up(), proc.err
        lc = m.connect()
        assert lc.state() == 'active'
        c.wait_ready()
        samples = stream(50)
        assert c.send_stream(samples)
        assert [stamp_ns(x.header) for x in c.pose] == [s for s, _ in samples]
