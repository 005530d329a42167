# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's rules over a whole recording (frames-kin-replay), the array forms of the rules
``stream.Processor`` applies a sample at a time, in the same order:

start-up checks; the sensor frame and its mounting (an unknown frame is counted, a non-finite
value passes to the integrator's and the filter's own rules); the integrator (``correction:
none``) or the filter, in C where built (bit for bit the per-sample path); the outputs of
every accepted sample and the ``output_decimation`` choice of those that go out.

``offline=True`` (frames-kin-replay --offline) puts ``attitude.offline.offline_run`` in the
filter's place: the same samples accepted, every attitude estimated from the whole recording
(acausal), every other rule as above.
"""
import numpy as np

from . import decimation
from .enu import EnuPose
from .imu_data import covariance_rows, ImuDataOrientation
from .linear_accel import LinearAccel
from .mounting import FrameWait, mag_override, Mounts, override_warnings, rotate_rows, sensor_frames
from .startup import check_frames
from .stream import NODE_REJECTS, shown_counts
from .tf_out import TfOut
from ..attitude.batch import filter_run, propagate
from ..attitude.integrator import ACCEPTED_STATUSES
from ..attitude.mag_calibration import correct_fields, from_params
from ..attitude.offline import offline_run
from ..config import aiding_config, config_errors, defaults, explicit_initial, integrator_config
from ..errors import ConfigError
from ..frames.frames_config import load_frames
from ..frames.tf_ingest import for_params, published_static, replaced_text, static_edges, TfRejected
from ..geometry.euler import euler321_from_quaternion
from ..geometry.quaternion import multiply_arrays

__all__ = ['Outputs', 'Result', 'run']

_INTEGRATED = ('accepted', 'time_jump_reset', 'gap_restart')


class Result:
    """Every accepted sample: ``index`` into the input, ``stamps``, ``q`` (N, 4) q_frd_ned,
    ``w`` (N, 3) rad/s, ``frames`` and ``q_mount`` of the sensor, ``accel`` (N, 3) m/s^2 the
    specific force in the sensor's frame, ``q_imu_world`` (the sensor frame in world_frame, for
    truth comparisons), ``stddev`` (N, 2) rad or None; ``counts``
    (the node's ``count_*``), ``integrated``, ``params``, ``tree``, ``static_out`` (the /tf_static
    edges of publish_tf_static: the frames file's less those the input's /tf_static has), ``warnings``,
    ``offline`` (the attitudes are the acausal estimate of ``attitude.offline``)."""

    def __init__(self, **kw):
        """Plain attribute bag."""
        self.__dict__.update(kw)

    def outputs(self):
        """The ``Outputs`` of the samples that go out (``output_decimation``)."""
        return Outputs(self, decimation.kept(len(self.stamps), self.params['output_decimation']))


class Outputs:
    """What the node publishes for the kept samples ``keep`` (indices into the Result):
    ``stamps``, ``q``, ``w``, ``euler`` (N, 3) rad, ``index`` into the input, ``frames``,
    ``imu_q`` (N, 4) and ``imu_cov`` (N, 9) of imu/data, ``enu_q`` (N, 4) or None,
    ``tf`` ((N, 3), (N, 4)) or None; with correction on ``lin_acc`` and ``lin_acc_world``
    (N, 3) m/s^2 and ``lin_ok`` (N,) the rows that go out (else all three None)."""

    def __init__(self, res, keep):
        """Computed with the same rule objects as the node's (``imu_data``, ``enu``, ``tf_out``)."""
        p, tree = res.params, res.tree
        self.keep = keep
        self.stamps, self.q, self.w = res.stamps[keep], res.q[keep], res.w[keep]
        self.index, self.frames = res.index[keep], res.frames[keep]
        self.euler = euler321_from_quaternion(self.q) if len(keep) else np.zeros((0, 3))
        self.imu_q = ImuDataOrientation(tree, p).rows(self.q, res.q_mount[keep])
        self.imu_cov = covariance_rows(None if res.stddev is None else res.stddev[keep],
                                       p['orientation_stddev'], len(keep))
        enu = EnuPose(tree, p)
        self.enu_q = enu.rows(self.q) if enu.on else None
        self.tf = TfOut(tree, p).rows(self.q) if p['publish_tf'] else None
        self.lin_acc = self.lin_acc_world = self.lin_ok = None
        if LinearAccel(p).on:
            self.lin_acc, self.lin_ok = LinearAccel.rows(self.q, res.q_mount[keep], res.accel[keep])
            self.lin_acc_world = LinearAccel.world_rows(self.imu_q, self.lin_acc)


def _tree(p, frames_file, tf_static, counts, warnings):
    # (tree, the /tf_static edges publish_tf_static sends): the file's, less those TF gives (the node's rule)
    tree = load_frames(frames_file, history_s=p['history_s'])
    ends = (p['tf_parent_frame'], p['tf_child_frame']) if p['publish_tf'] else ()
    static_out = static_edges(tree, *ends) if p['publish_tf_static'] else []
    if tf_static:
        ing = for_params(tree, p)                 # the node's rules (ros/tf_bridge.py)
        for parent, child, pos, q in tf_static:
            counts['tf_received'] = counts.get('tf_received', 0) + 1
            try:
                if ing.add(parent, child, 0, pos, q, True) == 'replaced':
                    warnings.append(replaced_text(parent, child, ing.replaced[child], '/tf_static'))
            except TfRejected as exc:
                counts[f'tf_{exc.reason}'] = counts.get(f'tf_{exc.reason}', 0) + 1
                warnings.append(f'/tf_static: {exc}')
    return tree, published_static(static_out, {str(e[1]).lstrip('/') for e in tf_static})


def _arrival(imu, idx, mag, keep):
    """The IMU sample (index into ``idx``) each kept field arrives before, from the record times
    (a field recorded with an IMU message, after it: as a node drains them), or None (the
    filter's stamp rule) where the recording has none."""
    ri, rm = getattr(imu, 'record_ns', None), getattr(mag, 'record_ns', None)
    if ri is None or rm is None:
        return None
    return np.maximum.accumulate(np.searchsorted(ri[idx], rm[keep], side='right'))


def run(imu, params, frames_file, initial_q=None, mag=None, tf_static=(), offline=False):
    """A recording through the node's rules; returns a ``Result``.

    ``imu``: columns of an Imu topic (``stamps`` (N,) int ns, ``rates``, ``accel`` (N, 3) in the
    messages' frames, ``rates_valid``, ``frame_ids``); ``params``: node parameters (the rest at
    their defaults); ``initial_q`` (w, x, y, z): the start attitude instead of the configured
    one; ``mag``: columns of a MagneticField topic (``stamps``, ``fields``, ``frame_ids``) for
    ``gravity_mag``, queued as they arrive (their ``record_ns`` against the IMU's, where both
    have them: as ``frames-kin-play`` delivers them to a node); ``tf_static``: (parent, child,
    p, q) edges taken as the node takes /tf_static with ``tf_listen``; ``offline``: the
    offline estimate instead of the filter (needs a correction). Raises FramesKinError
    (ConfigError for parameters and frames).
    """
    p = defaults()
    p.update(params)
    if initial_q is not None:
        p['initial_attitude_source'] = 'quaternion'
        p['initial_quaternion'] = list(initial_q)
        p['initial_euler_deg'] = [0.0, 0.0, 0.0]
    cfg, aid = integrator_config(p), aiding_config(p)
    config_errors(p)
    if offline and aid.correction == 'none':
        raise ConfigError("offline: needs correction 'gravity' or 'gravity_mag' (with none there is "
                          'nothing to smooth: the gyro alone is the same forward or backward)')
    counts, warnings = {}, []
    tree, static_out = _tree(p, frames_file, tf_static if p['tf_listen'] else (), counts, warnings)
    check_frames(tree, p)
    enu = EnuPose(tree, p)
    if enu.warning:
        warnings.append(enu.warning)
    frames = sensor_frames(imu.frame_ids, p['imu_frame'])
    warnings += override_warnings(imu.frame_ids, p['imu_frame'])
    mounts = Mounts(tree, p['body_frame'])
    q_m, known = mounts.rows(frames)
    idx = np.nonzero(known)[0]
    rates, accel = rotate_rows(q_m[idx], imu.rates[idx]), rotate_rows(q_m[idx], imu.accel[idx])
    stddev = None
    if aid.correction == 'none':
        q, status, w = propagate(imu.stamps[idx], rates, cfg, accel=accel, rates_valid=imu.rates_valid[idx],
                                 with_rates=True, counts=counts)
    else:
        ms = mf = mb = None
        n_mag_unknown = 0
        if mag is not None and aid.correction == 'gravity_mag' and len(mag.stamps):
            override, name = mag_override(p)
            warnings += override_warnings(mag.frame_ids, override, 'imu/mag', name)
            mq, mk = mounts.rows(sensor_frames(mag.frame_ids, override))
            fields, cal = mag.fields[mk], from_params(p)
            if cal is not None:         # in the message's frame, before the mounting (stream.Processor.mag)
                fields = correct_fields(cal, fields)
            ms, mf = mag.stamps[mk], rotate_rows(mq[mk], fields)
            n_mag_unknown = int(np.count_nonzero(~mk))
            mb = _arrival(imu, idx, mag, mk)
        out = (offline_run if offline else filter_run)(
            imu.stamps[idx], rates, cfg, aid, accel=accel, rates_valid=imu.rates_valid[idx],
            mag_stamps=ms, mag_fields=mf, explicit_initial=explicit_initial(p), initial_q=initial_q,
            mag_before=mb)
        q, status, w, stddev, c = out[:5]
        counts.update(c)
        counts['mag_unknown_frame'] = n_mag_unknown
    status = status.astype(str)
    pub = np.isin(status, ACCEPTED_STATUSES)
    waiting, unknown = FrameWait(p).rows(imu.stamps, ~known)
    counts['unknown_frame'] = unknown
    if p['tf_listen']:
        counts['frame_waiting'] = waiting
    for k in NODE_REJECTS:
        counts.setdefault(k, 0)
    shown_counts(counts, aid.correction != 'none')
    out_idx = idx[pub]
    q, w = q[pub], w[pub]
    q_mount = q_m[out_idx]
    return Result(index=out_idx, stamps=imu.stamps[out_idx], q=q, w=w, frames=frames[out_idx],
                  q_mount=q_mount, accel=imu.accel[out_idx], q_imu_world=multiply_arrays(q, q_mount),
                  stddev=None if stddev is None else stddev[pub],
                  counts=counts, integrated=int(np.count_nonzero(np.isin(status, _INTEGRATED))), params=p,
                  tree=tree, static_out=static_out, warnings=warnings, offline=bool(offline))
