# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-replay: run a bag's IMU messages through the node's integrator, offline.

Writes the node's output topics into a new rosbag2 bag and/or compares the attitude with a
reference bag or a ground-truth topic. Exit codes: 0 done (within tolerance), 1 outside the
tolerance, 2 bad input or output (nothing half-written is left behind).
"""
import argparse
import math
import os
import pathlib
import sys
import tempfile

import numpy as np

from . import bagio
from .errors import ToolError
from .. import __version__
from ..core.aiding import orientation_variances
from ..core.errors import FramesKinError
from ..paths import share_file
from ..ros.params import resolved_rate_model

EPILOG = """examples:
  frames-kin-replay in_bag --output out_bag
  frames-kin-replay in_bag --compare ref_bag --tolerance-deg 1e-9
  frames-kin-replay in_bag --truth-topic /ground_truth/pose --init-from-truth \\
      --bias-from-rest 30 --tolerance-deg 5 --at 10,30,60 --plot err.png
  frames-kin-replay in_bag --truth-topic /ground_truth/pose --estimate-time-offset
"""


def _times(text):
    try:
        out = [float(a) for a in text.split(',') if a.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected comma-separated seconds, got {text!r}') from None
    if not all(math.isfinite(a) and a >= 0.0 for a in out):
        raise argparse.ArgumentTypeError(f'times must be finite and >= 0, got {text!r}')
    return out


def _nonneg(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not (math.isfinite(v) and v >= 0.0):
        raise argparse.ArgumentTypeError(f'must be finite and >= 0, got {text!r}')
    return v


def _positive(text):
    v = _nonneg(text)
    if v <= 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text!r}')
    return v


def parser():
    """The command line."""
    ap = argparse.ArgumentParser(prog='frames-kin-replay', description=__doc__.split('\n\n')[0],
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('in_bag', help='input bag folder or file (rosbag2 sqlite3/MCAP, or ROS 1 .bag)')
    ap.add_argument('--output', '-o', help='output rosbag2 bag to write (/attitude/pose, /attitude/euler, '
                    '/attitude/twist, /imu/data, /attitude/pose_enu); omit for compare-only')
    ap.add_argument('--params', help='ROS parameter YAML of attitude_node (default: the installed '
                    'config/params.yaml)')
    ap.add_argument('--node', metavar='FQN', help='node whose section of --params applies, e.g. '
                    '/robot1/attitude_node (default: the one attitude_node the file names)')
    ap.add_argument('--frames', help='frames YAML (default: frames_file of the params, else the installed one)')
    ap.add_argument('--imu-topic', default='/imu/data_raw', help='sensor_msgs/Imu topic (default %(default)s)')
    ap.add_argument('--mag-topic', default=None, help='sensor_msgs/MagneticField topic read with '
                    'correction: gravity_mag (default /imu/mag; when the bag has none: gravity only, '
                    'with a warning)')
    ap.add_argument('--compare', metavar='REF_BAG', help='compare /attitude/pose with this reference bag')
    ap.add_argument('--truth-topic', help='compare the IMU frame orientation with this PoseStamped/'
                    'QuaternionStamped topic of the input bag (with --compare: only for '
                    '--init-from-truth and --estimate-time-offset)')
    ap.add_argument('--truth-frame', metavar='FRAME', help='frame of the frames file the truth is '
                    'expressed in, e.g. enu (default: world_frame; the truth header.frame_id must be '
                    'in the frames file to be taken instead)')
    ap.add_argument('--init-from-truth', action='store_true',
                    help='start from the first truth orientation (with --truth-topic)')
    ap.add_argument('--bias-from-rest', type=_positive, metavar='SECONDS',
                    help='estimate the gyro bias over this rest period at the start of the bag '
                    '(sets bias_estimation_duration)')
    ap.add_argument('--estimate-time-offset', action='store_true',
                    help='estimate gyro_time_offset against --truth-topic and print it (alone: only that)')
    ap.add_argument('--tolerance-deg', type=_nonneg, default=None,
                    help='largest attitude error accepted (deg, with --compare or --truth-topic); exit 1 beyond it')
    ap.add_argument('--at', type=_times, default=[], help='comma-separated times (s after the first '
                    'compared sample) to report the error at')
    ap.add_argument('--plot', metavar='FILE.png', help='write Euler angles and error against time (with '
                    'correction on and a truth topic, the gyro-only run beside it)')
    ap.add_argument('--overwrite', action='store_true', help='replace an existing --output')
    ap.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap', help='output storage (%(default)s)')
    ap.add_argument('--quiet', action='store_true', help='no progress bar')
    ap.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    return ap


class Progress:
    """A one-line progress bar on a TTY; silent otherwise."""

    def __init__(self, total, label, quiet=False):
        """``total`` messages expected."""
        self.total, self.label = max(int(total), 1), label
        self.on = not quiet and sys.stderr.isatty()
        self.step = max(self.total // 100, 1)

    def __call__(self, k):
        """Report k done."""
        if self.on and (k % self.step == 0 or k == self.total):
            f = min(k / self.total, 1.0)
            sys.stderr.write(f'\r{self.label} [{"#" * int(40 * f):40s}] {100 * f:5.1f}%')
            if k >= self.total:
                sys.stderr.write('\n')
            sys.stderr.flush()


def load_params(path, node=None):
    """Node parameters from a YAML (ToolError on problems); warnings go to stderr."""
    from ..ros.params import load_params_yaml
    try:
        values, warnings = load_params_yaml(path, node)
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    for w in warnings:
        print(f'frames-kin-replay: warning: {w}', file=sys.stderr)
    return values


def main(argv=None):
    """Entry point; returns the exit code."""
    args = parser().parse_args(argv)
    try:
        return replay(args)
    except ToolError as exc:
        print(f'frames-kin-replay: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('frames-kin-replay: interrupted; nothing written', file=sys.stderr)
        return 2


def check_args(args):
    """Refuse option combinations that would do nothing or be ignored, before any work."""
    comparing = bool(args.compare or args.truth_topic)
    for opt, val in (('--plot', args.plot), ('--tolerance-deg', args.tolerance_deg),
                     ('--at', args.at or None)):
        if val is not None and not comparing:
            raise ToolError(f'{opt} needs --compare or --truth-topic')
    if not (args.output or comparing):
        raise ToolError('nothing to do: give --output, --compare or --truth-topic')
    if args.truth_frame and not args.truth_topic:
        raise ToolError('--truth-frame needs --truth-topic')
    if args.init_from_truth and not args.truth_topic:
        raise ToolError('--init-from-truth needs --truth-topic')
    if args.estimate_time_offset and not args.truth_topic:
        raise ToolError('--estimate-time-offset needs --truth-topic')
    if args.plot:
        bagio.check_writable_folder(pathlib.Path(args.plot).resolve().parent, '--plot: folder')


def replay(args):
    """Do the work of ``main``."""
    from ..ros.params import config_warnings
    from . import pipeline
    check_args(args)
    params = load_params(args.params or share_file('config', 'params.yaml'), args.node)
    if args.bias_from_rest is not None:
        params['bias_estimation_duration'] = args.bias_from_rest
        params['moving_start'] = 'raise'
    for w in config_warnings(params):
        print(f'frames-kin-replay: warning: {w}', file=sys.stderr)
    frames = args.frames or params.get('frames_file') or share_file('config', 'frames.yaml')
    writer = bagio.AtomicBag(args.output, args.overwrite, args.storage) if args.output else None
    with bagio.open_reader(args.in_bag) as reader:
        wanted = {args.imu_topic: (bagio.IMU,)}
        if args.truth_topic:
            if args.truth_topic == args.imu_topic:
                raise ToolError('--truth-topic must differ from --imu-topic')
            wanted[args.truth_topic] = (bagio.POSE, bagio.QSTAMPED)
        mag_topic = _mag_topic(args, params, reader)
        if mag_topic:
            if mag_topic in wanted:
                raise ToolError('--mag-topic must differ from --imu-topic and --truth-topic')
            wanted[mag_topic] = (bagio.MAG,)
        total = sum(c.msgcount for t in wanted for c in bagio.connection(reader, t, wanted[t]))
        raw = bagio.read_raw(reader, wanted, Progress(total, 'reading', args.quiet))
        imu = bagio.read_imu(reader, args.imu_topic, raws=raw[args.imu_topic][1])
        truth = (bagio.read_orientations(reader, args.truth_topic, *raw[args.truth_topic][::-1])
                 if args.truth_topic else None)
        mag = bagio.read_mag(reader, mag_topic, raw[mag_topic][1]) if mag_topic else None
        tf_static = bagio.read_tf_static(reader) if params.get('tf_listen') else ()
    if truth is not None:
        truth = truth_in_world(truth, args.truth_frame, params, frames)
    if args.estimate_time_offset:
        print_time_offset(imu, truth, params)
        if not (args.output or args.compare or args.init_from_truth or args.plot or args.at
                or args.tolerance_deg is not None):
            return 0                   # the estimate was all that was asked for
    q0 = None
    if args.init_from_truth:
        q0, imu = start_from_truth(args, imu, truth, params, frames)
    res = pipeline.run(imu, params, frames, initial_q=q0, mag=mag, tf_static=tf_static)
    corr = res.params['correction']
    print(f'frames-kin-replay: {len(imu.stamps)} IMU messages, {len(res.stamps)} attitudes '
          f'({res.params["integrator"]}, {resolved_rate_model(res.params)} rates'
          + (f', correction {corr}' if corr != 'none' else '') + '); counts: '
          + ', '.join(f'{k} {v}' for k, v in sorted(res.counts.items()) if v))
    if args.bias_from_rest is not None and res.integrated == 0:
        span = (imu.stamps[-1] - imu.stamps[0]) * 1e-9 if len(imu.stamps) else 0.0
        raise ToolError(f'--bias-from-rest {args.bias_from_rest:g} s is not shorter than the IMU data '
                        f'({span:.3f} s): nothing was integrated')
    rc = 0
    report = None
    if args.compare or truth is not None:
        others = []
        if truth is not None and not args.compare and corr != 'none':
            others.append(gyro_only(args, imu, params, frames, truth, tf_static))
        report = compare_outputs(args, res, truth, others)
        rc = report['rc']
    if writer is not None:
        write_outputs(writer, imu, res, args.quiet)
        print(f'frames-kin-replay: wrote {args.output}')
    if report is not None:
        for line in report['lines']:
            print(line)
        if args.plot:
            write_plot(args.plot, report)
            print(f'compare: plot written to {args.plot}')
    # what a regression suite reads back (tools/case.py)
    args.result = {'rc': rc, 'counts': dict(res.counts), 'attitudes': int(len(res.stamps)),
                   'summary': None if report is None else report['summary'],
                   'label': None if report is None else report['label']}
    return rc


def gyro_only(args, imu, params, frames, truth, tf_static):
    """(label, result): the same run with ``correction: none``, started from the truth, so the
    report and the plot show what the aiding adds (the data README's gyro-only set-up)."""
    from . import pipeline
    q0, imu = start_from_truth(args, imu, truth, params, frames)
    res = pipeline.run(imu, {**params, 'correction': 'none'}, frames, initial_q=q0, tf_static=tf_static)
    return 'gyro only (correction none, same parameters, from the truth)', res


def compare_outputs(args, res, truth, others=()):
    """Errors against the reference or the truth (and those of ``others``, (label, result)
    pairs run beside it); ToolError for a figure that cannot be had."""
    from . import compare
    if args.compare:
        with bagio.open_reader(args.compare) as r:
            ref_t, ref_q, _ = bagio.read_orientations(r, '/attitude/pose')
        est_q, label = res.q, f'reference {args.compare}'
    else:
        ref_t, ref_q, _ = truth
        est_q, label = res.q_imu_world, f'truth {args.truth_topic}'

    def against_ref(stamps, q):
        ia, ib = compare.match(stamps, ref_t)
        return ia, ib, compare.errors_deg(q[ia], ref_q[ib])
    ia, ib, err = against_ref(res.stamps, est_q)
    if len(ia) == 0:
        raise ToolError('no stamps in common between the output and the reference')
    t_s = (res.stamps[ia] - res.stamps[ia][0]) * 1e-9
    s = compare.summary(t_s, err, args.at)
    missing = [a for a in args.at if a not in s['at']]
    if missing:
        raise ToolError(f'--at {", ".join(f"{a:g}" for a in missing)} s: past the compared data '
                        f'(the last common sample is at {t_s[-1]:.3f} s)')
    lines = [f'compare: {s["samples"]} samples against {label}: max {s["max_deg"]:.6g} deg, '
             f'RMS {s["rms_deg"]:.6g} deg']
    if res.params.get('correction', 'none') != 'none':
        head, incl = compare.heading_inclination_deg(est_q[ia], ref_q[ib])
        lines.append(f'compare: RMS inclination {math.sqrt(np.mean(incl ** 2)):.6g} deg, heading '
                     f'{math.sqrt(np.mean(head ** 2)):.6g} deg (world z vertical)')
    for a, (tt, e) in s['at'].items():
        lines.append(f'compare: at {a:g} s (sample at {tt:.3f} s): {e:.6g} deg')
    curves = []
    for name, other in others:
        ja, _, e = against_ref(other.stamps, other.q_imu_world)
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
        lines.append(f'compare: {"within" if ok else "OUTSIDE"} tolerance {args.tolerance_deg:g} deg')
        rc = 0 if ok else 1
    return {'rc': rc, 'lines': lines, 'summary': s, 't_s': t_s, 'est': est_q[ia], 'ref': ref_q[ib],
            'err': err, 'label': label, 'others': curves}


def write_plot(path, report):
    """The plot into a temporary file next to ``path``, renamed onto it when whole."""
    from . import compare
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


def print_time_offset(imu, truth, params):
    """Estimate gyro_time_offset against the truth and print the line for the params file."""
    from ..core.timing import estimate_time_offset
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


def truth_in_world(truth, frame, params, frames):
    """The truth orientations re-expressed in world_frame: from ``frame`` (--truth-frame), else
    from the truth's header.frame_id when the frames file has it, else taken as world_frame."""
    from ..core.frames_config import load_frames
    from ..core.quaternion import _mul_np
    t_t, q_t, header = truth
    world = params.get('world_frame', 'ned')
    try:
        tree = load_frames(frames)
        src = frame or (header if header and tree.has_frame(header) else world)
        q_w = np.asarray(tree.lookup(world, src).q)
    except FramesKinError as exc:
        raise ToolError(f'--truth-frame: {exc}') from None
    if src == world:
        return truth
    return t_t, _mul_np(q_w[None, :], q_t), world


def start_from_truth(args, imu, truth, params, frames):
    """(q_frd_ned, imu): the truth's first orientation, and the IMU data from there on (all of
    it with ``--bias-from-rest``: then the bag's start is the rest period)."""
    q0, first = init_from_truth(imu, truth, params, frames)
    return q0, (imu if args.bias_from_rest is not None else imu.tail(first))


def init_from_truth(imu, truth, params, frames):
    """(q_frd_ned, k): the IMU frame starts at the first truth orientation (truth world = ned)
    at IMU message k, the first one not before the truth."""
    from ..core.frames_config import load_frames
    from ..core.quaternion import conjugate, multiply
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


def _mag_topic(args, params, reader):
    """The magnetometer topic to read ('' for none): gravity_mag only; a missing default topic
    is a warning (gravity only, as the node without imu/mag), a missing named one an error."""
    if params.get('correction') != 'gravity_mag':
        if args.mag_topic:
            raise ToolError('--mag-topic needs correction: gravity_mag (it is '
                            f"{params.get('correction', 'none')!r})")
        return ''
    topic = args.mag_topic or '/imu/mag'
    if not args.mag_topic and not any(c.topic == topic for c in reader.connections):
        print(f'frames-kin-replay: warning: correction gravity_mag but the bag has no {topic}: '
              'gravity only (give --mag-topic)', file=sys.stderr)
        return ''
    return topic


def tf_out(res, p, keep):
    """(q, p) of tf_child_frame in tf_parent_frame at the kept samples: static parent-of-world
    and body-to-child edges around the integrator's attitude (ToolError otherwise)."""
    from ..core.quaternion import _mul_np
    tree, world, body = res.tree, p['world_frame'], p['body_frame']
    try:
        m_pw = tree.lookup(p['tf_parent_frame'], world)
        m_bc = tree.lookup(body, p['tf_child_frame'])
    except FramesKinError as exc:
        raise ToolError(f'publish_tf: {exc}') from None
    if not (tree.is_static(p['tf_parent_frame'], world) and tree.is_static(body, p['tf_child_frame'])):
        raise ToolError('publish_tf: the replay writes /tf only for static edges around the attitude')
    q_wb = res.q[keep]
    q = _mul_np(_mul_np(np.asarray(m_pw.q)[None, :], q_wb), np.asarray(m_bc.q)[None, :])
    from ..core.quaternion import rotate_vector
    pos = np.asarray(m_pw.p)[None, :] + rotate_vector(_mul_np(np.asarray(m_pw.q)[None, :], q_wb),
                                                      np.broadcast_to(np.asarray(m_bc.p), (len(q_wb), 3)))
    q = np.where(q[:, :1] < 0.0, -q, q)                 # w >= 0, as attitude/pose_enu
    return q, pos


def write_outputs(writer, imu, res, quiet=False):
    """The node's output topics, same stamps as the inputs, into the atomic bag
    (every ``output_decimation``-th accepted sample, as the node publishes)."""
    p = res.params
    keep = np.arange(len(res.stamps))[p.get('output_decimation', 1) - 1::p.get('output_decimation', 1)]
    n = len(keep)
    stamps_a = res.stamps[keep]
    q = res.q[keep]
    pose = np.zeros((n, 7))
    pose[:, 3:] = q[:, [1, 2, 3, 0]]
    twist = np.zeros((n, 6))
    twist[:, 3:] = res.w[keep]
    imu_d = imu.raw_doubles[res.index[keep]].copy()
    imu_d[:, 0:4] = res.q_imu[keep][:, [1, 2, 3, 0]]
    if res.stddev is None:
        var = p['orientation_stddev'] ** 2
        imu_d[:, 4:13] = [var, 0, 0, 0, var, 0, 0, 0, var]
    else:
        imu_d[:, 4:13] = 0.0
        imu_d[:, [4, 8, 12]] = orientation_variances(res.stddev[keep])
    bar = Progress(n, 'writing', quiet)
    with writer as w:
        topics = [('/attitude/pose', bagio.POSE, p['world_frame'], pose),
                  ('/attitude/euler', bagio.V3STAMPED, p['body_frame'], res.euler[keep]),
                  ('/attitude/twist', bagio.TWIST, p['body_frame'], twist)]
        if p['publish_enu']:
            enu = np.zeros((n, 7))
            enu[:, 3:] = np.asarray(res.q_enu)[keep][:, [1, 2, 3, 0]]
            topics.append(('/attitude/pose_enu', bagio.POSE, 'enu', enu))
        encoded = []
        for topic, typ, frame, dbl in topics:
            w.add(topic, typ)
            encoded.append((topic, bagio.encode_stamped(stamps_a, frame, dbl)))
        w.add('/imu/data', bagio.IMU)
        frames = res.frames[keep]
        by_frame = {}
        for f in set(frames.tolist()):
            sel = np.nonzero(frames == f)[0]
            for i, m in zip(sel, bagio.encode_stamped(stamps_a[sel], f, imu_d[sel])):
                by_frame[i] = m
        encoded.append(('/imu/data', [by_frame[i] for i in range(n)]))
        if p.get('publish_tf'):
            w.add('/tf', bagio.TF)
            encoded.append(('/tf', bagio.encode_tf(stamps_a, p['tf_parent_frame'], p['tf_child_frame'],
                                                   *tf_out(res, p, keep))))
        if p.get('publish_tf_static') and n:
            from ..core.tf_ingest import static_edges
            w.add('/tf_static', bagio.TF)
            ends = (p['tf_parent_frame'], p['tf_child_frame']) if p.get('publish_tf') else ()
            t0 = int(stamps_a[0])
            w.write('/tf_static', t0, bagio.encode_tf_many(t0, static_edges(res.tree, *ends)))
        stamps = stamps_a.tolist()
        for k in range(n):
            for topic, msgs in encoded:
                w.write(topic, stamps[k], msgs[k])
            bar(k + 1)


if __name__ == '__main__':
    sys.exit(main())
