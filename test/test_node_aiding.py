# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node with correction on, over real DDS: the same numbers as the core's batch path
(the replay's) on the same messages, the filter's covariance in imu/data, imu/mag optional."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import incl_head_deg, simulate, wobble
from support.rosclient import quat, Running, stamp_ns

T0 = 1_700_000_000_000_000_000
AHEAD = 5
FLIP = np.array([1.0, -1.0, -1.0])     # imu_link in frd (frames.yaml): 180 deg about x, exact in floats


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


def _send(c, pub_mag, stamps, gyro, f, m, held=0):
    # the fields run AHEAD samples ahead of the IMU messages: each is applied before the first
    # IMU sample later than its stamp, so it has AHEAD + 1 sample periods to arrive (DDS does not
    # order two topics; on a busy machine one message may lag the other by milliseconds)
    from sensor_msgs.msg import MagneticField
    n0, i0 = len(c.pose), len(c.imu)

    def field(k):
        msg = MagneticField()
        msg.header.frame_id = 'imu_link'
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamps[k]), 1_000_000_000)
        msg.magnetic_field.x, msg.magnetic_field.y, msg.magnetic_field.z = (float(x) for x in m[k] * FLIP)
        pub_mag.publish(msg)
    if pub_mag is not None:
        for k in range(min(AHEAD, len(stamps))):
            field(k)
    for k in range(len(stamps)):
        if pub_mag is not None and k + AHEAD < len(stamps):
            field(k + AHEAD)
        c.send(int(stamps[k]), gyro[k] * FLIP, accel=tuple(f[k] * FLIP))
        c.spin(0.004)
    # every topic the tests read: the last imu/data may come a moment after the last pose
    # (but `held`: the samples held back before a heading is known)
    n = len(stamps) - held
    return c.spin(10.0, lambda: len(c.pose) >= n0 + n and len(c.imu) >= i0 + n)


@pytest.mark.parametrize('with_mag', [True, False], ids=['mag', 'no_mag'])
def test_gravity_mag_node_equals_the_batch_path(ros, with_mag):
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import MagneticField
    stamps, gyro, f, m, Rt = simulate(6.0, omega=wobble, R0=Rotation.from_euler('ZYX', [30, 10, -5], degrees=True))
    stamps = stamps - stamps[0] + T0
    n = Running(ros, '-p', 'correction:=gravity_mag')
    pub = ros.create_publisher(MagneticField, 'imu/mag', qos_profile_sensor_data) if with_mag else None
    try:
        c = n.c
        if pub is not None:
            assert c.spin(20.0, lambda: pub.get_subscription_count() > 0)
        # without a field the first mag_max_age (0.5 s) is held back, waiting for one
        held = 0 if with_mag else int(np.count_nonzero(stamps - stamps[0] <= 500_000_000))
        assert _send(c, pub, stamps, gyro, f, m, held)
        # the batch path on the values the node received (the messages carry float64 exactly),
        # each field queued where _send sent it: AHEAD samples before its IMU sample
        q, status, _, sd, counts = filter_run(
            stamps, gyro, IntegratorConfig(rate_model='average'), AidingConfig(correction='gravity_mag'), accel=f,
            mag_stamps=stamps if with_mag else None, mag_fields=m if with_mag else None,
            mag_before=np.maximum(np.arange(len(stamps)) - AHEAD, 0) if with_mag else None)
        out = status != 'awaiting_heading'
        assert np.count_nonzero(~out) == held and out[held:].all()
        q, sd, Rt = q[out], sd[out], Rt[np.nonzero(out)[0]]
        assert [stamp_ns(p.header) for p in c.pose] == stamps[out].tolist()
        got = np.array([quat(p.pose.orientation) for p in c.pose])
        assert np.abs(got - q).max() < 1e-12, np.abs(got - q).max()
        # imu/data carries the filter's own covariance, diagonal, about ENU's axes
        cov = np.array([msg.orientation_covariance for msg in c.imu])
        np.testing.assert_allclose(cov[:, 0], sd[:, 0] ** 2, rtol=1e-12)
        np.testing.assert_allclose(cov[:, 4], sd[:, 0] ** 2, rtol=1e-12)
        np.testing.assert_allclose(cov[:, 8], sd[:, 1] ** 2, rtol=1e-12)
        assert np.all(cov[:, [1, 2, 3, 5, 6, 7]] == 0.0)
        # and the attitude itself is right: levelled from the data, north from the field
        R = Rotation.from_quat(got[:, [1, 2, 3, 0]])
        incl, head = incl_head_deg(R, Rt)
        assert incl[-1] < 0.05
        if with_mag:
            assert head[-1] < 0.05
        else:
            assert head[-1] > 20.0                     # no north without the field: 30 deg off
        # the diagnostics say what the aiding does
        n0 = len(c.diag)
        assert c.spin(5.0, lambda: len(c.diag) > n0 + 1)
        v = c.values()
        assert v['correction'] == 'gravity_mag' and v['rate_model'] == 'average'
        if with_mag:
            assert int(v['mag_received']) == len(stamps)
            # the last period that received fields says what was done with them; a later period
            # that got only the last IMU samples (the fields go AHEAD) says they stopped
            seen = [{kv.key: kv.value for kv in d.values}.get('mag_status') for d in c.diag]
            took = [s for s in seen if s is not None and not s.startswith('no imu/mag samples')]
            assert took and took[-1] in ('applied', 'disturbed: rejected'), seen
            assert v['mag_status'] in took[-1:] + [f'no imu/mag samples in the last period ({len(stamps)} before): '
                                                   'gravity only'], v['mag_status']
            taken = int(v['count_mag_applied']) + int(v['count_mag_rejected'])
            assert taken == counts['mag_applied'] + counts['mag_rejected']
        else:
            assert v['mag_status'] == 'no imu/mag samples: gravity only'
            assert 'gravity only' in c.diag[-1].message
        assert float(v['inclination_stddev_deg']) == pytest.approx(math.degrees(sd[-1, 0]), rel=1e-3)
    finally:
        if pub is not None:
            ros.destroy_publisher(pub)
        n.close()


def test_correction_is_read_only_and_bad_aiding_values_are_refused(ros):
    n = Running(ros, '-p', 'correction:=gravity')
    try:
        r = n.c.set_params(correction='none')
        assert not r[0].successful and 'read-only' in r[0].reason
        r = n.c.set_params(accel_time_constant=-1.0)
        assert not r[0].successful and 'accel_time_constant' in r[0].reason
        r = n.c.set_params(accel_time_constant=1.5)
        assert r[0].successful
        assert n.c.get_param('accel_time_constant') == 1.5
    finally:
        n.close()
