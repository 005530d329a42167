# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's input bookkeeping (frames_kin/ros/health.py): the throttled warnings, on a clock
the test sets, and the diagnostics thresholds at 0.8x and 1.2x.

Oracles: the throttling rule as documented (at most one line per reason every ``period`` s,
with the count of the ones held back) played on a hand-set clock, and diagnostic_updater's
FrequencyStatus rule (min and max = target (1 -/+ tolerance)) computed here."""
import pytest

from frames_kin.ros.health import EventLog, frequency_status, judge, RefusalLog


class Clock:
    """A clock the test moves."""

    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_one_warning_per_reason_and_period_with_the_count_held_back():
    clock, lines = Clock(), []
    log = EventLog(lines.append, period=5.0, clock=clock)
    log.event('saturated')                       # the first goes out at once
    for _ in range(9):
        clock.t += 0.4                           # 3.6 s: held back
        log.event('saturated')
    log.event('no_rates')                        # another reason has its own period
    assert len(lines) == 2 and 'saturated' in lines[0] and 'no_rates' in lines[1], lines
    clock.t += 1.0                               # 4.6 s after the first: still held
    log.event('saturated')
    assert len(lines) == 2
    clock.t += 0.5                               # 5.1 s: out, with the ones held back counted
    log.event('saturated')
    assert len(lines) == 3 and '(11 since the last message)' in lines[2], lines
    clock.t += 0.1
    log.event('saturated')
    assert len(lines) == 3


def test_refused_tf_edges_are_gathered_within_the_period():
    clock, lines = Clock(), []
    log = RefusalLog(lines.append, period=5.0, clock=clock)
    edge = [('invalid', 'map', 'odom', 'bad quaternion')]
    log.add(edge)
    assert len(lines) == 1
    for _ in range(4):
        clock.t += 1.0
        log.add(edge)
    assert len(lines) == 1                       # 4 s: gathered
    clock.t += 1.5
    log.flush()                                  # 5.5 s: the diagnostics timer sends them
    assert len(lines) == 2 and '4 messages' in lines[1] and '(x4)' in lines[1], lines
    log.flush()
    assert len(lines) == 2                       # nothing left


@pytest.mark.parametrize('factor', [0.8, 1.2])
def test_no_data_timeout_at_each_side(factor):
    timeout = 2.0
    level, msg = judge(10, 10, factor * timeout, timeout, True)
    assert (level, msg) == ((1, 'no IMU data') if factor > 1.0 else (0, 'integrating'))


@pytest.mark.parametrize('side', ['low', 'high'])
@pytest.mark.parametrize('factor', [0.8, 1.2])
def test_frequency_tolerance_at_each_side(side, factor):
    # the frequency off the target by factor x the tolerance, below or above it
    target, tol, window = 200.0, 0.1, 2.0
    freq = target * (1.0 - factor * tol) if side == 'low' else target * (1.0 + factor * tol)
    level, msg, values = frequency_status(round(freq * window), window, 10_000, target, tol)
    if factor < 1.0:
        assert (level, msg) == (0, 'Desired frequency met')
    else:
        assert (level, msg) == (1, f'Frequency too {side}.')
    got = dict(values)
    assert float(got['Minimum acceptable frequency (Hz)']) == pytest.approx(target * (1 - tol))
    assert float(got['Maximum acceptable frequency (Hz)']) == pytest.approx(target * (1 + tol))
