# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""QoS overrides (rclpy's QoSOverridingOptions) over real DDS: an IMU driver that publishes
reliable and transient local before the node starts (a latched recording) gives the default
sensor-data subscription nothing; the overrides from a params file make the node take every
sample, and make attitude/pose transient local for a late subscriber."""
import numpy as np
import pytest

from support.rosclient import Client, offline, quat, Running, stamp_ns, stream
from support.rosproc import NodeProcess

N = 300
OVERRIDES = """/**:
  ros__parameters:
    qos_overrides:
      /imu/data_raw:
        subscription:
          reliability: reliable
          durability: transient_local
          depth: 300
      /attitude/pose:
        publisher:
          durability: transient_local
          depth: 50
"""


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


def _latched_driver(ros, samples):
    """A reliable, transient-local IMU publisher that has published every sample already."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu
    qos = QoSProfile(depth=len(samples), reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = ros.create_publisher(Imu, 'imu/data_raw', qos)
    for s, w in samples:
        m = Imu()
        m.header.frame_id = 'imu_link'
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(s, 1_000_000_000)
        m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
        m.linear_acceleration.z = 9.81
        m.orientation_covariance[0] = -1.0
        pub.publish(m)
    return pub


def _qos_params(c, topic, kind):
    names = [f'qos_overrides.{topic}.{kind}.{p}' for p in ('reliability', 'durability', 'depth', 'history')]
    return {n.rsplit('.', 1)[1]: c.get_param(n) for n in names}


def test_default_sensor_qos_misses_a_latched_driver(ros):
    samples = stream(N)
    pub = _latched_driver(ros, samples)
    n = Running(ros)
    try:
        c = n.c
        # the node matched the driver (2 publishers: the driver and the client's) ...
        assert c.spin(10.0, lambda: int(c.values().get('imu_publishers', 0)) >= 2), c.values()
        k0 = len(c.diag)
        assert c.spin(10.0, lambda: len(c.diag) >= k0 + 5)     # a whole second of diagnostics
        # ... and got none of its history: best effort, volatile (REP-2003 sensor data)
        assert c.values()['received'] == '0' and not c.pose
        assert _qos_params(c, '/imu/data_raw', 'subscription') == {
            'reliability': 'best_effort', 'durability': 'volatile', 'depth': 200, 'history': 'keep_last'}
        for topic in ('/attitude/pose', '/attitude/euler', '/attitude/twist', '/imu/data', '/attitude/pose_enu'):
            assert _qos_params(c, topic, 'publisher') == {
                'reliability': 'reliable', 'durability': 'volatile', 'depth': 100, 'history': 'keep_last'}, topic
    finally:
        n.close()
        ros.destroy_publisher(pub)


def test_overrides_from_the_params_file_take_the_latched_samples(ros, tmp_path):
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    samples = stream(N)
    pub = _latched_driver(ros, samples)
    f = tmp_path / 'qos.yaml'
    f.write_text(OVERRIDES)
    # not Running: its best-effort test publisher no longer matches a reliable subscription
    proc = NodeProcess('--params-file', str(f))
    c = Client(ros)
    late = None
    try:
        assert proc.wait_up(), proc.err
        assert c.spin(20.0, lambda: len(c.pose) >= N), len(c.pose)
        assert [stamp_ns(m.header) for m in c.pose] == [s for s, _ in samples]
        ref, _ = offline(samples)
        assert max(np.abs(np.array(quat(m.pose.orientation)) - q).max() for m, (q, _) in zip(c.pose, ref)) < 1e-12
        assert _qos_params(c, '/imu/data_raw', 'subscription') == {
            'reliability': 'reliable', 'durability': 'transient_local', 'depth': 300, 'history': 'keep_last'}
        assert _qos_params(c, '/attitude/pose', 'publisher')['durability'] == 'transient_local'
        assert 'unknown parameters' not in proc.err
        # the output override: a late transient-local subscriber gets the last `depth` poses
        got = []
        late = ros.create_subscription(PoseStamped, 'attitude/pose', got.append,
                                       QoSProfile(depth=N, reliability=ReliabilityPolicy.RELIABLE,
                                                  durability=DurabilityPolicy.TRANSIENT_LOCAL))
        assert c.spin(10.0, lambda: len(got) >= 50)
        c.spin(0.5)
        assert [stamp_ns(m.header) for m in got] == [s for s, _ in samples[-50:]]
    finally:
        if late is not None:
            ros.destroy_subscription(late)
        c.destroy()
        _, rc, _, err = proc.stop()
        ros.destroy_publisher(pub)
    assert rc == 0 and 'Traceback' not in err, err
