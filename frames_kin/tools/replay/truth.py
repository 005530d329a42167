# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The truth topic of a recording: re-expressed in the world frame, the start taken from it,
and the gyro's time offset measured against it."""
import numpy as np

from ..errors import ToolError
from ...core.config import resolved_rate_model
from ...core.errors import FramesKinError

__all__ = ['init_from_truth', 'print_time_offset', 'start_from_truth', 'truth_in_world']


def print_time_offset(imu, truth, params):
    """Estimate gyro_time_offset against the truth and print the line for the params file."""
    from ...core.attitude.timing import estimate_time_offset
    t_t, q_t, _ = truth
    model = resolved_rate_model(params)
    try:
        off, d = estimate_time_offset(imu.stamps, imu.rates, t_t, q_t, rate_model=model)
    except FramesKinError as exc:
        raise ToolError(f'--estimate-time-offset: {exc}') from None
    edge = ' (at the edge of the searched range)' if d['at_search_edge'] else ''
    print(f'time offset: the gyro lags the truth by {d["lag_samples"]:.3f} samples of '
          f'{d["period_s"] * 1e3:.4g} ms{edge} ({d["intervals"]} moving truth intervals; RMS rate '
          f'difference {d["rms_rad_s"]:.4g} rad/s, {d["rms_at_zero_rad_s"]:.4g} at zero lag)')
    print(f'time offset: for rate_model {model}, put in the params file:  gyro_time_offset: {off:.6f}')


def truth_in_world(truth, frame, params, frames, relative=False):
    """The truth orientations re-expressed in world_frame: from ``frame`` (--truth-frame), else
    from the truth's header.frame_id, which the frames file must have (ToolError naming its
    frames); an empty header.frame_id is taken as world_frame with a warning.

    ``relative``: the result does not depend on the truth's world (started from the truth, gyro
    only: every error is a rotation relative to it), so an unknown one is a warning only."""
    import sys
    from ...core.frames.frames_config import load_frames
    from ...core.geometry.quaternion import multiply_arrays
    t_t, q_t, header = truth
    world = params.get('world_frame', 'ned')
    try:
        tree = load_frames(frames)
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    src = frame or header or world
    if not frame and header and not tree.has_frame(header):
        # taken as world_frame, an ENU truth read as NED was 180 deg off with no word
        known = ', '.join(tree.frames())
        if not relative:
            raise ToolError(f"the truth's header.frame_id {header!r} is not in the frames file (frames: {known}): "
                            'give --truth-frame FRAME, the frame of the frames file it is expressed in')
        print(f"frames-kin-replay: warning: the truth's header.frame_id {header!r} is not in the frames file "
              f'(frames: {known}); taken as {world} (harmless here: started from the truth, gyro only)',
              file=sys.stderr)
        src = world
    elif not frame and not header:
        print(f'frames-kin-replay: warning: the truth has no header.frame_id: taken as {world} '
              '(give --truth-frame)', file=sys.stderr)
    try:
        q_w = np.asarray(tree.lookup(world, src).q)
    except FramesKinError as exc:
        raise ToolError(f'--truth-frame: {exc}') from None
    if src == world:
        return truth
    return t_t, multiply_arrays(q_w[None, :], q_t), world


def start_from_truth(args, imu, truth, params, frames):
    """(q_frd_ned, imu): the truth's first orientation, and the IMU data from there on (all of
    it with ``--bias-from-rest``: then the bag's start is the rest period)."""
    q0, first = init_from_truth(imu, truth, params, frames)
    return q0, (imu if args.bias_from_rest is not None else imu.tail(first))


def init_from_truth(imu, truth, params, frames):
    """(q_frd_ned, k): the IMU frame starts at the first truth orientation (truth world = ned)
    at IMU message k, the first one not before the truth."""
    from ...core.frames.frames_config import load_frames
    from ...core.geometry.quaternion import conjugate, multiply
    t_t, q_t, _ = truth
    try:
        tree = load_frames(frames)
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    frame = params.get('imu_frame') or imu.frame_ids[0]
    try:
        q_imu_frd = tree.lookup(params.get('body_frame', 'frd'), frame).q
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    k = int(np.searchsorted(imu.stamps, t_t[0]))
    if k >= len(imu.stamps):
        raise ToolError('the truth starts after the last IMU message')
    return multiply(tuple(q_t[0]), conjugate(q_imu_frd)), k
