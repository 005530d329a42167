# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``replay(options) -> ReplayResult``: a bag through the node's rules (core.processing), the
output bag, the comparison; what frames-kin-regress calls for each case."""
from dataclasses import dataclass, field
import sys

from .options import check
from .report import compare_outputs, write_plot
from .truth import print_time_offset, start_from_truth, truth_in_world
from .write import Progress, write_outputs
from .. import bagio
from ..errors import ToolError
from ...core.config import config_warnings, resolved_rate_model
from ...core.errors import FramesKinError
from ...paths import share_file

__all__ = ['replay', 'ReplayResult']


@dataclass
class ReplayResult:
    """What a replay gives: ``rc`` (0 done or within the tolerance, 1 outside it), the node's
    ``counts``, the number of ``attitudes``, and with a comparison its ``summary`` (max_deg,
    rms_deg, samples, at) and ``label``."""

    rc: int = 0
    counts: dict = field(default_factory=dict)
    attitudes: int = 0
    summary: dict = None
    label: str = None


def load_params(path, node=None):
    """Node parameters from a YAML (ToolError on problems); warnings go to stderr."""
    from ...core.config import load_params_yaml
    try:
        values, warnings = load_params_yaml(path, node)
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    for w in warnings:
        print(f'frames-kin-replay: warning: {w}', file=sys.stderr)
    return values


def replay(args):
    """A bag through the node's rules with the options ``args`` (``options.parse``); prints what
    the command prints, returns a ``ReplayResult`` (ToolError for bad input: nothing written)."""
    from .. import pipeline
    check(args)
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
        imu = bagio.read_imu(reader, args.imu_topic, raws=raw[args.imu_topic][1],
                             record_ns=raw.record_ns[args.imu_topic])
        truth = (bagio.read_orientations(reader, args.truth_topic, *raw[args.truth_topic][::-1])
                 if args.truth_topic else None)
        mag = bagio.read_mag(reader, mag_topic, raw[mag_topic][1], raw.record_ns[mag_topic]) if mag_topic else None
        tf_static = bagio.read_tf_static(reader) if params.get('tf_listen') else ()
    if truth is not None:
        truth = truth_in_world(truth, args.truth_frame, params, frames,
                               relative=args.init_from_truth and params.get('correction', 'none') == 'none')
    if args.estimate_time_offset:
        print_time_offset(imu, truth, params)
        if not (args.output or args.compare or args.init_from_truth or args.plot or args.at
                or args.tolerance_deg is not None):
            return ReplayResult()      # the estimate was all that was asked for
    q0 = None
    if args.init_from_truth:
        q0, imu = start_from_truth(args, imu, truth, params, frames)
    res = pipeline.run(imu, params, frames, initial_q=q0, mag=mag, tf_static=tf_static, offline=args.offline)
    corr = res.params['correction']
    print(f'frames-kin-replay: {len(imu.stamps)} IMU messages, {len(res.stamps)} attitudes '
          f'({res.params["integrator"]}, {resolved_rate_model(res.params)} rates'
          + (f', correction {corr}' if corr != 'none' else '')
          + (', OFFLINE: acausal, each attitude from the whole bag (not what the node publishes)'
             if res.offline else '') + '); counts: '
          + ', '.join(f'{k} {v}' for k, v in sorted(res.counts.items()) if v))
    if args.bias_from_rest is not None and res.integrated == 0:
        span = (imu.stamps[-1] - imu.stamps[0]) * 1e-9 if len(imu.stamps) else 0.0
        raise ToolError(f'--bias-from-rest {args.bias_from_rest:g} s is not shorter than the IMU data '
                        f'({span:.3f} s): nothing was integrated')
    if len(res.stamps) == 0:
        # every sample rejected (or held by the rest period): a run that produced nothing fails,
        # so that a CI job does not pass on it; nothing is written
        why = ', '.join(f'{k} {v}' for k, v in sorted(res.counts.items()) if v and k != 'accepted') or 'none'
        raise ToolError(f'no attitude from the {len(imu.stamps)} IMU messages (counts: {why}); nothing written')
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
    return ReplayResult(rc, dict(res.counts), int(len(res.stamps)), None if report is None else report['summary'],
                        None if report is None else report['label'])


def gyro_only(args, imu, params, frames, truth, tf_static):
    """(label, result): the same run with ``correction: none``, started from the truth, so the
    report and the plot show what the aiding adds (the data README's gyro-only set-up)."""
    from .. import pipeline
    q0, imu = start_from_truth(args, imu, truth, params, frames)
    res = pipeline.run(imu, {**params, 'correction': 'none'}, frames, initial_q=q0, tf_static=tf_static)
    return 'gyro only (correction none, same parameters, from the truth)', res


def _mag_topic(args, params, reader):
    """The magnetometer topic to read ('' for none): gravity_mag only; a missing default topic
    is a warning (gravity only, as the node without imu/mag), a missing named one an error."""
    if params.get('correction') != 'gravity_mag':
        if args.mag_topic:
            raise ToolError('--mag-topic needs correction: gravity_mag (it is '
                            f"{params.get('correction', 'none')!r})")
        return ''
    topic = args.mag_topic or '/imu/mag'
    cons = [c for c in reader.connections if c.topic == topic]
    if not args.mag_topic and not cons:
        print(f'frames-kin-replay: warning: correction gravity_mag but the bag has no {topic}: '
              'gravity only (give --mag-topic)', file=sys.stderr)
        return ''
    if cons and not sum(c.msgcount for c in bagio.connection(reader, topic, (bagio.MAG,))):
        # what `ros2 bag record -a` leaves when the magnetometer never published: the node
        # runs gravity only then, and so does the replay
        print(f'frames-kin-replay: warning: correction gravity_mag but {topic} has no messages: '
              'gravity only', file=sys.stderr)
        return ''
    return topic
