# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The comparison of a replay with a reference bag or the truth: the figures, the lines
printed, and the plot (written whole or not at all)."""
import math
import os
import pathlib
import tempfile

import numpy as np

from .. import bagio
from ..errors import ToolError

__all__ = ['compare_outputs', 'compared', 'write_plot']


def compare_outputs(args, res, truth, others=()):
    """Errors against the reference or the truth (and those of ``others``, (label, result)
    pairs run beside it); ToolError for a figure that cannot be had."""
    from .. import compare
    if args.compare:
        with bagio.open_reader(args.compare) as r:
            ref_t, ref_q, _ = bagio.read_orientations(r, '/attitude/pose')
        est_q, label = res.q, f'reference {args.compare}'
    else:
        ref_t, ref_q, _ = truth
        est_q, label = res.q_imu_world, f'truth {args.truth_topic}'
    if getattr(res, 'offline', False):
        label += ' (offline estimate, acausal)'
    measure = compared(args, res.params)
    if measure == 'inclination':
        label += ' (inclination only: with correction gravity the heading is unobservable)'

    def against_ref(stamps, q, what=measure):
        ia, ib = compare.match(stamps, ref_t)
        if what == 'inclination':
            return ia, ib, compare.heading_inclination_deg(q[ia], ref_q[ib])[1]
        return ia, ib, compare.errors_deg(q[ia], ref_q[ib])
    ia, ib, err = against_ref(res.stamps, est_q)
    if len(ia) == 0:
        raise ToolError('no stamps in common between the output and the reference')
    t_s = (res.stamps[ia] - res.stamps[ia][0]) * 1e-9
    s = compare.summary(t_s, err, args.at)
    s['compared'] = measure
    missing = [a for a in args.at if a not in s['at']]
    if missing:
        raise ToolError(f'--at {", ".join(f"{a:g}" for a in missing)} s: past the compared data '
                        f'(the last common sample is at {t_s[-1]:.3f} s)')
    lines = [f'compare: {s["samples"]} samples against {label}: max {s["max_deg"]:.6g} deg, '
             f'RMS {s["rms_deg"]:.6g} deg' + (' (inclination)' if measure == 'inclination' else '')]
    if res.params.get('correction', 'none') != 'none':
        head, incl = compare.heading_inclination_deg(est_q[ia], ref_q[ib])
        lines.append(f'compare: RMS inclination {math.sqrt(np.mean(incl ** 2)):.6g} deg, heading '
                     f'{math.sqrt(np.mean(head ** 2)):.6g} deg (world z vertical)')
    for a, (tt, e) in s['at'].items():
        lines.append(f'compare: at {a:g} s (sample at {tt:.3f} s): {e:.6g} deg')
    curves = []
    for name, other in others:
        # the gyro alone starts from the truth: its heading is known, its whole error counts
        ja, _, e = against_ref(other.stamps, other.q_imu_world, 'attitude')
        if len(ja) == 0:
            continue
        t_o = (other.stamps[ja] - res.stamps[ia][0]) * 1e-9
        so = compare.summary(t_o, e, args.at)
        lines.append(f'compare: {name}: max {so["max_deg"]:.6g} deg, RMS {so["rms_deg"]:.6g} deg'
                     + ''.join(f'; at {a:g} s {v:.6g} deg' for a, (_, v) in so['at'].items()))
        curves.append((name, t_o, e))
    rc = 0
    if args.tolerance_deg is not None:
        ok = s['max_deg'] <= args.tolerance_deg
        lines.append(f'compare: {"within" if ok else "OUTSIDE"} tolerance {args.tolerance_deg:g} deg'
                     + (' (inclination)' if measure == 'inclination' else ''))
        rc = 0 if ok else 1
    return {'rc': rc, 'lines': lines, 'summary': s, 't_s': t_s, 'est': est_q[ia], 'ref': ref_q[ib],
            'err': err, 'label': label, 'others': curves}


def compared(args, params):
    """What a comparison measures: ``inclination`` against a truth with ``correction: gravity``
    (the heading is unobservable there: it drifts from wherever it started, and a total error
    of ~90 deg says nothing), else the whole ``attitude``."""
    truth = not args.compare
    return 'inclination' if truth and params.get('correction', 'none') == 'gravity' else 'attitude'


def write_plot(path, report):
    """The plot into a temporary file next to ``path``, renamed onto it when whole."""
    from .. import compare
    target = pathlib.Path(path)
    target.resolve().parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix='.' + target.name + '.', suffix='.png', dir=target.resolve().parent)
    os.close(fd)
    try:
        compare.plot(tmp, report['t_s'], report['est'], report['ref'], report['err'], report['label'],
                     report['others'])
        os.replace(tmp, target)
    except OSError as exc:
        raise ToolError(f'--plot {path}: {exc.strerror or exc}') from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
