# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""What attitude_node says about its input: the diagnostics level over a recent window, and
one throttled warning per kind of rejected sample or event (as imu_tools and
robot_localization log them). Bookkeeping only, no rclpy."""
import time

from ..core.processing.status import MAG_UNUSABLE

__all__ = ['EventLog', 'frequency_status', 'RefusalLog', 'Window', 'judge']

#: Why a sample was dropped or an integration restarted, in words for the log.
REASON_TEXT = {
    'no_rates': 'angular_velocity_covariance[0] is -1 (no rates in the message)',
    'non_finite': 'NaN or infinite angular velocity',
    'tf_invalid': 'refused (empty or bad frame id, NaN, or a quaternion off unit norm)',
    'tf_conflicting_parent': 'refused: a frame has one parent',
    'tf_cycle': 'refused: it would close a cycle',
    'tf_conflict_with_file': 'refused: it disagrees with the frames file',
    'tf_protected': "refused: the integrator's own edge",
    'tf_old_data': 'refused: older than the newest sample of its edge (TF_OLD_DATA)',
    'tf_unpublished': 'nothing published on /tf: a frame between tf_parent_frame and tf_child_frame is '
                      'not in the frame tree yet (it should come from TF)',
    'zero_stamp': 'header.stamp is zero or before 1970 (negative)',
    'duplicate_stamp': 'same stamp as the previous sample',
    'backwards_stamp': 'stamp older than the previous sample (less than time_jump_threshold back)',
    'saturated': 'an axis beyond max_rate (gyro saturated)',
    'unknown_frame': 'header.frame_id (or imu_frame) is not in the frame tree',
    'malformed': 'the message could not be decoded',
    'time_jump_reset': 'stamps jumped back beyond time_jump_threshold (driver restart or bag '
                       'loop): attitude reset to the initial attitude',
    'gap_restart': 'gap longer than max_dt: not integrated across, integration restarted',
    'moving_start': 'not at rest during the bias rest period: the rest period starts again',
    **{k: f'field {why}: dropped' for k, why in MAG_UNUSABLE.items()},
}


class EventLog:
    """At most one message per reason every ``period`` s, with the count since the last one."""

    def __init__(self, log, period=5.0, clock=time.monotonic):
        """``log(text)`` writes one line (the node's WARN)."""
        self._log, self._period, self._clock = log, period, clock
        self._last = {}
        self._pending = {}

    def event(self, reason, detail=''):
        """Count one occurrence; log it unless this reason was logged less than ``period`` ago."""
        now = self._clock()
        n = self._pending.get(reason, 0) + 1
        last = self._last.get(reason)
        if last is not None and now - last < self._period:
            self._pending[reason] = n
            return
        self._pending[reason] = 0
        self._last[reason] = now
        more = f' ({n} since the last message)' if n > 1 else ''
        what = 'TF' if reason.startswith('tf_') else 'magnetometer' if reason.startswith('mag_') else 'IMU sample'
        self._log(f'{what} {reason}: {REASON_TEXT.get(reason, reason)}{more}'
                  + (f'; {detail}' if detail else ''))


class RefusalLog:
    """Refused TF edges, each named: one WARN per message with refusals, listing every refused
    edge with its reason; within ``period`` s of the last WARN they are gathered (with a count
    per edge) and named in the next one, which ``flush`` (the diagnostics timer) sends when no
    message comes. At most ``limit`` edges are named in a WARN, the rest are counted."""

    def __init__(self, log, period=5.0, limit=20, clock=time.monotonic):
        """``log(text)`` writes one line (the node's WARN)."""
        self._log, self._period, self._limit, self._clock = log, period, limit, clock
        self._last = None
        self._pending = {}                  # (reason, parent, child) -> [count, message]
        self._messages = 0

    def add(self, refused):
        """The refusals of one message: (reason, parent, child, message) each."""
        if not refused:
            return
        self._messages += 1
        for reason, parent, child, message in refused:
            got = self._pending.setdefault((reason, parent, child), [0, message])
            got[0] += 1
        self.flush()

    def flush(self):
        """Send what was gathered, unless a WARN went out less than ``period`` s ago."""
        now = self._clock()
        if not self._pending or (self._last is not None and now - self._last < self._period):
            return
        items = list(self._pending.items())
        n_msg = self._messages
        self._pending, self._messages, self._last = {}, 0, now
        named = [f'tf_{r}: {msg}' + (f' (x{n})' if n > 1 else '') for (r, _, _), (n, msg) in items[:self._limit]]
        more = len(items) - self._limit
        what = 'one message' if n_msg == 1 else f'{n_msg} messages'
        self._log(f'TF: {len(items)} edge(s) refused in {what}: ' + '; '.join(named)
                  + (f'; and {more} more edge(s)' if more > 0 else ''))


class Window:
    """Samples received and accepted since the last diagnostics message."""

    __slots__ = ('received', 'accepted')

    def __init__(self):
        """Empty."""
        self.received = 0
        self.accepted = 0

    def take(self):
        """(received, accepted) since the last call; starts a new window."""
        out = (self.received, self.accepted)
        self.received = self.accepted = 0
        return out


def judge(received, accepted, since_last_s, no_data_timeout, initialized):
    """(level, message) of the diagnostics status: 0 OK, 1 WARN, 2 ERROR (DiagnosticStatus).

    Judged over the last window: ERROR when every sample of it was rejected; WARN when no
    sample came for ``no_data_timeout`` s, or while the rest period (bias estimation,
    levelling) holds the attitude.
    """
    if received and not accepted:
        return 2, f'all {received} IMU samples of the last period rejected'
    if since_last_s > no_data_timeout:
        return 1, 'no IMU data'
    if not initialized:
        return 1, 'initializing: rest period for bias estimation / levelling, attitude held'
    return 0, 'integrating'


def frequency_status(events, window_s, total, target_hz, tolerance):
    """(level, message, [(key, value)]) of the IMU input as diagnostic_updater's FrequencyStatus
    judges a topic with min = max = ``target_hz`` (0: no target) and ``tolerance``: the same key
    names and messages, so rqt_robot_monitor and diagnostic_aggregator read it as theirs. The
    window is the last diagnostics period (``window_s`` long, ``events`` samples in it)."""
    freq = events / window_s if window_s > 0 else 0.0
    values = [('Events in window', f'{events}'), ('Events since startup', f'{total}'),
              ('Duration of window (s)', f'{window_s:f}'), ('Actual frequency (Hz)', f'{freq:f}')]
    lo, hi = target_hz * (1 - tolerance), target_hz * (1 + tolerance)
    if target_hz > 0:
        values += [('Target frequency (Hz)', f'{target_hz:f}'), ('Minimum acceptable frequency (Hz)', f'{lo:f}'),
                   ('Maximum acceptable frequency (Hz)', f'{hi:f}')]
    if events == 0:
        return 2, 'No events recorded.', values
    if target_hz > 0 and freq < lo:
        return 1, 'Frequency too low.', values
    if target_hz > 0 and freq > hi:
        return 1, 'Frequency too high.', values
    return 0, 'Desired frequency met', values
