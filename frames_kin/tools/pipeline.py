# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's processing, offline: frame-id mounting, the integrator, and every output.

Same rules and the same core code as attitude_node (``ros/node.py``): rates in the message's
frame are rotated into the body frame through the frame tree, unknown frames are rejected,
and ``core.batch.propagate`` runs the integrator (bit-for-bit the sequential rules, within
1e-13 of the per-sample path).
"""
import numpy as np

from .errors import ToolError
from ..core.batch import propagate
from ..core.errors import FramesKinError
from ..core.euler import euler_from_quaternion
from ..core.frames_config import load_frames
from ..core.integrator import ACCEPTED_STATUSES
from ..core.quaternion import _mul_np, rotate_vector
from ..core.rosframes import q_flu_enu_from_q_frd_ned
from ..ros.params import config_errors, defaults, integrator_config


class Result:
    """Outputs for the published samples (index into the input with ``index``)."""

    def __init__(self, **kw):
        """Plain attribute bag."""
        self.__dict__.update(kw)


def run(imu, params, frames_file, initial_q=None):
    """Integrate an ``ImuArrays`` with node parameters; returns a ``Result``.

    ``initial_q`` (w, x, y, z) overrides the configured initial attitude (``--init-from-truth``).
    """
    p = defaults()
    p.update(params)
    if initial_q is not None:
        p['initial_attitude_source'] = 'quaternion'
        p['initial_quaternion'] = list(initial_q)
        p['initial_euler_deg'] = [0.0, 0.0, 0.0]
    try:
        cfg = integrator_config(p)
        config_errors(p)
        tree = load_frames(frames_file, history_s=p['history_s'])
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
    try:
        q, status, w_body = propagate(imu.stamps[idx], rates[idx], cfg, accel=accel[idx],
                                      rates_valid=imu.rates_valid[idx], with_rates=True)
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    status = status.astype(str)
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
    return Result(index=out_idx, stamps=imu.stamps[out_idx], q=q, w=w_body, euler=euler, q_imu=q_imu,
                  q_imu_world=q_imu_world, q_enu=q_flu_enu_from_q_frd_ned(q) if len(q) else q,
                  frames=fr_out, params=p, counts=counts, tree=tree, integrated=integrated)
