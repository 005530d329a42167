# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""/diagnostics as ROS tools read them (REP-107, diagnostic_updater's conventions), over real DDS:
the FrequencyStatus of the IMU input with diagnostic_updater's key names and verdicts, checked
against the send times this process recorded; the hardware_id is the IMU's frame; the period
parameter under diagnostic_updater's name."""
import statistics
import time

import pytest

from support.rosclient import Client, Running, stamp_ns, T0
from support.rosproc import NodeProcess

KEYS = ['Events in window', 'Events since startup', 'Duration of window (s)', 'Actual frequency (Hz)',
        'Target frequency (Hz)', 'Minimum acceptable frequency (Hz)', 'Maximum acceptable frequency (Hz)']


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


def _paced(c, hz, seconds, sent):
    """Publish at ``hz`` by the wall clock for ``seconds``, spinning between; wall send times into ``sent``."""
    t0 = time.monotonic()
    i = 0
    while time.monotonic() - t0 < seconds:
        due = t0 + i / hz
        c.spin(max(0.0, due - time.monotonic()))
        c.send(T0 + len(sent) * 5_000_000, (0.01, 0.0, 0.0))
        sent.append(time.time())
        i += 1


def _check(st, header, sent, target, tol):
    """One topic status against the send times and diagnostic_updater's rule."""
    v = {kv.key: kv.value for kv in st.values}
    assert list(v) == KEYS, list(v)
    events, window, freq = int(v['Events in window']), float(v['Duration of window (s)']), \
        float(v['Actual frequency (Hz)'])
    assert freq == pytest.approx(events / window, rel=1e-5)
    end = stamp_ns(header) / 1e9
    mine = sum(1 for t in sent if end - window < t <= end)       # what this process sent in that window
    assert abs(events - mine) <= 3 + 0.02 * mine, (events, mine)
    lo, hi = target * (1 - tol), target * (1 + tol)
    assert (float(v['Target frequency (Hz)']), float(v['Minimum acceptable frequency (Hz)']),
            float(v['Maximum acceptable frequency (Hz)'])) == pytest.approx((target, lo, hi))
    want = (0, 'Desired frequency met') if lo <= freq <= hi else (1, 'Frequency too low.' if freq < lo
                                                                  else 'Frequency too high.')
    assert (st.level[0], st.message) == want
    return freq, int(v['Events since startup'])


def test_frequency_status_and_hardware_id(ros):
    from diagnostic_msgs.msg import DiagnosticArray
    arrays = []
    sub = ros.create_subscription(DiagnosticArray, '/diagnostics', arrays.append, 100)
    n = Running(ros, '-p', 'expected_rate:=100.0', '-p', 'rate_tolerance:=0.3', diag=1.0)
    try:
        c = n.c
        assert c.spin(5.0, lambda: c.freq), 'no topic status'
        st = c.freq[-1]
        assert st.name == '/attitude_node: /imu/data_raw topic status'
        assert (st.level[0], st.message, st.hardware_id) == (2, 'No events recorded.', 'none')
        sent = []
        for hz, want_level in ((100.0, 0), (30.0, 1)):
            k = len(arrays)
            _paced(c, hz, 3.2, sent)
            assert c.spin(5.0, lambda: len(arrays) >= k + 3)
            # the last status whose window lies wholly within this rate's stretch
            last = [a for a in arrays[k:] for s in a.status if s.name.endswith('topic status')][-2]
            st = [s for s in last.status if s.name.endswith('topic status')][0]
            freq, total = _check(st, last.header, sent, 100.0, 0.3)
            assert st.level[0] == want_level, (hz, freq)
            assert abs(freq - hz) < 0.2 * hz, (hz, freq)
            # REP-107: both statuses name the hardware, the IMU by its frame
            assert {s.hardware_id for s in last.status} == {'imu_link'}
        assert c.spin(5.0, lambda: c.values().get('received') == str(len(sent)))
        assert int({kv.key: kv.value for kv in c.freq[-1].values}['Events since startup']) == len(sent)
    finally:
        ros.destroy_subscription(sub)
        n.close()


def test_diagnostic_updater_period_is_the_period(ros):
    from diagnostic_msgs.msg import DiagnosticArray
    arrays = []
    sub = ros.create_subscription(DiagnosticArray, '/diagnostics', arrays.append, 100)
    proc = NodeProcess('-p', 'diagnostic_updater.period:=0.25')
    c = Client(ros)
    try:
        assert proc.wait_up(), proc.err
        assert c.spin(20.0, lambda: len(arrays) >= 9), len(arrays)
        t = [stamp_ns(a.header) / 1e9 for a in arrays]
        assert statistics.median(b - a for a, b in zip(t, t[1:])) == pytest.approx(0.25, abs=0.03)
        assert c.get_param('diagnostic_updater.period') == 0.25
    finally:
        ros.destroy_subscription(sub)
        c.destroy()
        _, rc, _, err = proc.stop()
    assert rc == 0 and 'Traceback' not in err, err
    # both names set to different periods: refused, naming both
    both = NodeProcess('-p', 'diagnostic_updater.period:=0.25', '-p', 'diagnostics_period:=0.5')
    both.proc.wait(timeout=30)
    _, rc, _, err = both.stop()
    assert rc == 2 and 'diagnostics_period 0.5 s and diagnostic_updater.period 0.25 s' in err, err
