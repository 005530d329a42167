# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The aiding's diagnostics say what happened (issue 32, item 9): over real DDS, a node with
``correction: gravity_mag`` fed fields that cannot be used (stale, NaN, unknown frame) and an
accelerometer that reads zero; the oracle is what the test sent."""
import math

import pytest

from frames_kin.core.processing.status import AidingStatus, MAG_UNUSABLE
from support.rosclient import Running

T0 = 1_700_000_000_000_000_000
DT = 5_000_000                                   # 200 Hz
M_IMU_LINK = (0.2e-4, -0.0, -0.4e-4)             # a field at rest, identity attitude, in imu_link axes


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


def _phase(c, pub, k, field, until, accel=(0.0, 0.0, 9.81), diags=3, timeout=30.0):
    """Send IMU samples k, k+1, ... (and ``field(k)`` -> (stamp, frame, xyz) or None) until
    ``diags`` diagnostics messages came (the last covers this phase only) and the last status
    (level, message, values) satisfies ``until``; the next k (AssertionError after ``timeout``)."""
    import time
    from sensor_msgs.msg import MagneticField
    n0, t_end = len(c.diag), time.monotonic() + timeout
    while len(c.diag) < n0 + diags or not until(*_status(c)):
        assert time.monotonic() < t_end, f'not seen within {timeout:g} s; last status {_status(c)}'
        f = field(k)
        if f is not None:
            m = MagneticField()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(f[0], 1_000_000_000)
            m.header.frame_id = f[1]
            m.magnetic_field.x, m.magnetic_field.y, m.magnetic_field.z = f[2]
            pub.publish(m)
        c.send(T0 + k * DT, (0.0, 0.0, 0.0), accel=accel)
        c.spin(0.004)
        k += 1
    return k


def _status(c):
    if not c.diag:
        return None, '', {}
    st = c.diag[-1]
    return st.level[0] if isinstance(st.level, bytes) else st.level, st.message, c.values()


def test_the_aiding_status_names_what_went_wrong(ros, node_path):
    # node_path: the node on its compiled per-sample step and on the Python step
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import MagneticField
    n = Running(ros, '-p', 'correction:=gravity_mag', '-p', 'mag_max_age:=0.5', env=node_path)
    pub = ros.create_publisher(MagneticField, 'imu/mag', qos_profile_sensor_data)
    try:
        c = n.c
        assert c.spin(20.0, lambda: pub.get_subscription_count() > 0)
        # every field stamped 1 s before its IMU sample: older than mag_max_age, none applied
        k = _phase(c, pub, 0, lambda k: (T0 + k * DT - 1_000_000_000, 'imu_link', M_IMU_LINK),
                   lambda level, msg, v: level == 1)
        level, msg, v = _status(c)
        assert v['count_mag_applied'] == '0'                        # the oracle: none could be applied
        assert v['filter_step'] == ('python' if node_path else 'compiled'), v
        assert v['mag_status'].startswith('none usable') and MAG_UNUSABLE['mag_stale'] in v['mag_status'], v
        assert level == 1 and 'stale' in msg, (level, msg)
        # then clean fields: at the IMU's stamps, in its frame
        k = _phase(c, pub, k, lambda k: (T0 + k * DT, 'imu_link', M_IMU_LINK), lambda level, msg, v: level == 0)
        level, msg, v = _status(c)
        # (a clean field at rest is taken as a disturbance today: issue 32, item 2)
        assert v['mag_status'] in ('applied', 'disturbed: rejected') and level == 0, (level, msg, v)
        # NaN fields: received, counted, and said so (not "no imu/mag samples")
        k = _phase(c, pub, k, lambda k: (T0 + k * DT, 'imu_link', (math.nan, 0.0, 0.0)),
                   lambda level, msg, v: 'mag_invalid' in msg)
        level, msg, v = _status(c)
        assert level == 1 and MAG_UNUSABLE['mag_invalid'] in msg and 'no imu/mag samples' not in msg, (level, msg)
        assert int(v['mag_received']) > 0 and int(v['count_mag_invalid']) > 0
        # a frame the tree does not know
        k = _phase(c, pub, k, lambda k: (T0 + k * DT, 'nowhere', M_IMU_LINK),
                   lambda level, msg, v: 'mag_unknown_frame' in msg)
        level, msg, v = _status(c)
        assert level == 1 and MAG_UNUSABLE['mag_unknown_frame'] in msg, (level, msg)
        # the accelerometer reads zero: no roll/pitch correction, the inclination sigma grows
        sigma0 = float(v['inclination_stddev_deg'])
        k = _phase(c, pub, k, lambda k: None, lambda level, msg, v: 'accelerometer' in msg,
                   accel=(0.0, 0.0, 0.0), diags=6)
        level, msg, v = _status(c)
        assert float(v['inclination_stddev_deg']) > sigma0
        assert level == 1 and 'accelerometer' in msg and 'zero or non-finite' in msg, (level, msg, v)
        # with no field for a whole period while the IMU goes on, the magnetometer says so
        assert v['mag_status'].startswith('no imu/mag samples in the last period'), v['mag_status']
        # the WARN line names the cause
        assert n.proc.wait_for(r'magnetometer mag_invalid: field NaN, infinite or zero', 5.0), n.proc.err
    finally:
        ros.destroy_publisher(pub)
        n.close()


def test_a_period_without_news_keeps_the_last_status():
    # no sample at all in a period (the stream ended): the last judgement stands, no new WARN
    s = AidingStatus()
    counts = dict.fromkeys(('accel_missing', 'accel_rejected', 'mag_applied', 'mag_rejected', *MAG_UNUSABLE), 0)
    assert s.judge(counts, 0, 0) == (0, ['no imu/mag samples: gravity only'])
    counts['mag_applied'] = 10
    assert s.judge(counts, 10, 10) == (0, []) and s.mag_status == 'applied'
    assert s.judge(counts, 0, 10) == (0, []) and s.mag_status == 'applied'
    counts['mag_stale'] = 5
    level, texts = s.judge(counts, 5, 15)
    want = 'none usable: 5 received, 5 older than mag_max_age at their IMU sample (mag_stale): gravity only'
    assert level == 1 and s.mag_status == want and texts == ['magnetometer ' + want]
