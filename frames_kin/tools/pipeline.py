# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's processing, offline: frame-id mounting, the integrator, and every output.

Same rules and the same core code as attitude_node (``ros/node.py``): rates in the message's
frame are rotated into the body frame through the frame tree, unknown frames are rejected,
and ``core.batch.propagate`` runs the integrator (bit-for-bit the sequential rules, within
1e-13 of the per-sample path).
"""
import sys

import numpy as np

from .errors import ToolError
from ..core.aiding import FILTER_COUNTS
from ..core.batch import filter_run, propagate
from ..core.errors import FramesKinError
from ..core.euler import euler_from_quaternion
from ..core.frames_config import load_frames
from ..core.integrator import ACCEPTED_STATUSES
from ..core.quaternion import _mul_np, rotate_vector
from ..core.rosframes import q_flu_enu_from_q_frd_ned
from ..ros.params import aiding_config, config_errors, defaults, explicit_initial, integrator_config


class Result:
    """Outputs for the published samples (index into the input with ``index``)."""

    def __init__(self, **kw):
        """Plain attribute bag."""
        self.__dict__.update(kw)


def run(imu, params, frames_file, initial_q=None, mag=None, tf_static=()):
    """Integrate an ``ImuArrays`` with node parameters; returns a ``Result``.

    ``initial_q`` (w, x, y, z) overrides the configured initial attitude (``--init-from-truth``).
    ``mag``: a ``MagArrays`` for ``correction: gravity_mag`` (None: gravity only, as the node
    without magnetometer messages). ``tf_static``: (parent, child, p, q) edges of the bag's
    ``/tf_static`` (with ``tf_listen``), taken by the node's rules.
    """
    p = defaults()
    p.update(params)
    if initial_q is not None:
        p['initial_attitude_source'] = 'quaternion'
        p['initial_quaternion'] = list(initial_q)
        p['initial_euler_deg'] = [0.0, 0.0, 0.0]
    try:
        cfg = integrator_config(p)
        aid = aiding_config(p)
        config_errors(p)
        tree = load_frames(frames_file, history_s=p['history_s'])
        if tf_static:
            from ..core.tf_ingest import TfIngest, TfRejected
            ing = TfIngest(tree, protected=(p['body_frame'],))
            for parent, child, pos, q in tf_static:
                try:
                    ing.add(parent, child, 0, pos, q, True)
                except TfRejected as exc:
                    print(f'frames-kin-replay: warning: /tf_static: {exc}', file=sys.stderr)
        for f in (p['world_frame'], p['body_frame']):
            if not tree.has_frame(f):
                raise ToolError(f'frame {f!r} (world_frame/body_frame) is not in {frames_file}')
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    body, world = p['body_frame'], p['world_frame']
    n = len(imu.stamps)
    frames = imu.frame_ids if not p['imu_frame'] else np.full(n, p['imu_frame'], dtype=object)
    known = np.zeros(n, dtype=bool)
    rates = np.empty((n, 3))
    accel = np.empty((n, 3))
    q_mount = {}
    for f in set(frames.tolist()):
        sel = frames == f
        try:
            m = tree.lookup(body, f)
        except FramesKinError:
            continue
        q_mount[f] = m.q
        known[sel] = True
        rates[sel] = rotate_vector(np.asarray(m.q), imu.rates[sel])
        accel[sel] = rotate_vector(np.asarray(m.q), np.nan_to_num(imu.accel[sel]))
    idx = np.nonzero(known)[0]
    stddev, fcounts = None, {}
    try:
        if aid.correction == 'none':
            q, status, w_body = propagate(imu.stamps[idx], rates[idx], cfg, accel=accel[idx],
                                          rates_valid=imu.rates_valid[idx], with_rates=True)
        else:
            ms, mf, fcounts['mag_unknown_frame'] = _mag_in_body(mag, tree, body, aid)
            q, status, w_body, stddev, c = filter_run(
                imu.stamps[idx], rates[idx], cfg, aid, accel=accel[idx], rates_valid=imu.rates_valid[idx],
                mag_stamps=ms, mag_fields=mf, explicit_initial=explicit_initial(p), initial_q=initial_q)
            fcounts.update((k, v) for k, v in c.items() if k in FILTER_COUNTS)
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    status = status.astype(str)
    if stddev is not None:
        stddev = stddev[np.isin(status, ACCEPTED_STATUSES)]
    pub = np.isin(status, ACCEPTED_STATUSES)
    out_idx = idx[pub]
    q = q[pub]
    w_body = w_body[pub]
    integrated = int(np.count_nonzero(np.isin(status, ('accepted', 'time_jump_reset', 'gap_restart'))))
    euler = euler_from_quaternion(q, 'XYZ', extrinsic=True) if len(q) else np.zeros((0, 3))
    try:
        q_world_ned = np.asarray(tree.lookup(p['imu_data_world_frame'], world).q)
    except FramesKinError as exc:
        raise ToolError(f'imu_data_world_frame: {exc}') from None
    q_imu = np.empty_like(q)             # the IMU frame in imu_data_world_frame (imu/data)
    q_imu_world = np.empty_like(q)       # the IMU frame in world_frame (truth comparisons)
    fr_out = frames[out_idx]
    for f, qm in q_mount.items():
        sel = fr_out == f
        q_imu_world[sel] = _mul_np(q[sel], np.asarray(qm)[None, :])
        q_imu[sel] = _mul_np(q_world_ned[None, :], q_imu_world[sel])
    counts = {str(s): int(c) for s, c in zip(*np.unique(status, return_counts=True))}
    counts['unknown_frame'] = int(n - len(idx))
    counts.update(fcounts)
    return Result(index=out_idx, stamps=imu.stamps[out_idx], q=q, w=w_body, euler=euler, q_imu=q_imu,
                  q_imu_world=q_imu_world, q_enu=q_flu_enu_from_q_frd_ned(q) if len(q) else q,
                  frames=fr_out, params=p, counts=counts, tree=tree, integrated=integrated,
                  stddev=stddev)


def _mag_in_body(mag, tree, body, aid):
    """Magnetometer stamps and fields in the body frame (mounting through the frame tree, as
    for the rates); samples of an unknown frame are counted and left out."""
    if mag is None or aid.correction != 'gravity_mag' or not len(mag.stamps):
        return None, None, 0
    fields = np.empty_like(mag.fields)
    keep = np.zeros(len(mag.stamps), dtype=bool)
    for f in set(mag.frame_ids.tolist()):
        sel = mag.frame_ids == f
        try:
            m = tree.lookup(body, f)
        except FramesKinError:
            continue
        keep[sel] = True
        fields[sel] = rotate_vector(np.asarray(m.q), mag.fields[sel])
    return mag.stamps[keep], fields[keep], int(np.count_nonzero(~keep))
