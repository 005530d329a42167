# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""What the aiding did over the last diagnostics period, in words, and the level it calls for.

Judged from the counts' growth over the period (not from what happened once): a status that
said ``applied`` after the first field while every later one was dropped as stale, or ``no
imu/mag samples`` while 1501 invalid ones came, misled (issue 32, item 9). The node publishes
what ``AidingStatus.judge`` returns; the rules are here.
"""

__all__ = ['AidingStatus', 'MAG_UNUSABLE', 'NO_MAG']

#: The magnetometer's drops that are not a disturbance (the field never reached the heading),
#: with the cause in words.
MAG_UNUSABLE = {
    'mag_invalid': 'NaN, infinite or zero',
    'mag_unknown_frame': 'header.frame_id not in the frame tree',
    'mag_malformed': 'not decodable',
    'mag_stale': 'older than mag_max_age at their IMU sample',
    'mag_out_of_order': 'stamp not after the previous field',
    'mag_wrong_axes': "turning with the IMU, so not in the IMU's axes (check mag_frame and the driver's frame_id)",
}
#: The status before any field came.
NO_MAG = 'no imu/mag samples: gravity only'


class AidingStatus:
    """Remembers the counts at the last ``judge`` call: each call judges the period since."""

    def __init__(self):
        """No period judged yet."""
        self._last = {}
        self._mag_rx = 0
        self.mag_status = NO_MAG

    def _delta(self, counts, key):
        return counts.get(key, 0) - self._last.get(key, 0)

    def judge(self, counts, accepted, mag_rx=None, incl_sigma_deg=None):
        """(level, texts) for the period since the last call: level 0 OK or 1 WARN, the texts to
        add to the status message; ``self.mag_status`` is the magnetometer's state.

        ``counts``: the node's ``count_*`` values (totals); ``accepted``: IMU samples accepted in
        the period; ``mag_rx``: fields received in total (None: no magnetometer);
        ``incl_sigma_deg``: the inclination 1-sigma now (deg)."""
        level, texts = 0, []
        d = {k: self._delta(counts, k) for k in ('accel_missing', 'accel_rejected', 'mag_applied', 'mag_rejected',
                                                 *MAG_UNUSABLE)}
        # every sample of the period without a usable specific force: no gravity correction
        lost = d['accel_missing'] + d['accel_rejected']
        if accepted and lost >= accepted:
            why = 'zero or non-finite' if d['accel_missing'] >= d['accel_rejected'] else 'beyond accel_rejection_deg'
            sigma = '' if incl_sigma_deg is None else f' (inclination sigma {incl_sigma_deg:.3g} deg)'
            level = 1
            texts.append(f'accelerometer: all {accepted} specific forces of the last period {why}: '
                         f'roll/pitch not corrected{sigma}')
        if mag_rx is not None:
            lvl, text = self._mag(d, mag_rx - self._mag_rx, mag_rx, accepted)
            level = max(level, lvl)
            if text:
                texts.append(text)
            self._mag_rx = mag_rx
        self._last = dict(counts)
        return level, texts

    def _mag(self, d, rx, total, accepted):
        # (level, text for the message) and self.mag_status from the period's field counts
        if total == 0:
            self.mag_status = NO_MAG
            return 0, NO_MAG
        if rx == 0:
            if accepted:            # the IMU goes on without fields: say since when it is gravity only
                self.mag_status = f'no imu/mag samples in the last period ({total} before): gravity only'
                return 1, self.mag_status
            return 0, ''            # nothing came at all: the last period's status stands
        if d['mag_applied'] > 0:
            self.mag_status = 'applied'
            return 0, ''
        if d['mag_rejected'] > 0:
            self.mag_status = 'disturbed: rejected'
            return 0, ''
        bad = {k: n for k, n in d.items() if k in MAG_UNUSABLE and n > 0}
        if not bad:
            return 0, ''            # queued for an IMU sample still to come
        causes = ', '.join(f'{n} {MAG_UNUSABLE[k]} ({k})' for k, n in bad.items())
        self.mag_status = f'none usable: {rx} received, {causes}: gravity only'
        return 1, 'magnetometer ' + self.mag_status
