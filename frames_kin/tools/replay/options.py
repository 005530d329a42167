# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-replay's options: the command line (``parser``), options from it (``parse``),
from a mapping of option names (``from_values``, what a regression suite gives), and the
combinations refused before any work (``check``). The options are an ``argparse.Namespace``."""
import argparse
import math
import pathlib

from .. import bagio
from ..errors import ToolError
from ... import __version__

__all__ = ['check', 'from_values', 'parse', 'parser']

EPILOG = """examples:
  frames-kin-replay in_bag --output out_bag
  frames-kin-replay in_bag --compare ref_bag --tolerance-deg 1e-9
  frames-kin-replay in_bag --truth-topic /ground_truth/pose --init-from-truth \\
      --bias-from-rest 30 --tolerance-deg 9 --at 46,66,96,156 --plot err.png
  frames-kin-replay in_bag --truth-topic /ground_truth/pose --estimate-time-offset
  frames-kin-replay in_bag --offline --output reference_bag    # correction on in --params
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


DESCRIPTION = "run a bag's IMU messages through the node's rules, offline"


def parser():
    """The command line."""
    ap = argparse.ArgumentParser(prog='frames-kin-replay', description=DESCRIPTION,
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('in_bag', help='input bag folder or file (rosbag2 sqlite3/MCAP, or ROS 1 .bag)')
    ap.add_argument('--output', '-o', help='output rosbag2 bag to write (/attitude/pose, /attitude/euler, '
                    '/attitude/twist, /imu/data, /attitude/pose_enu; with correction on /imu/linear_acceleration and '
                    '/imu/linear_acceleration_world); omit for compare-only')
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
                    "expressed in, e.g. enu (default: the truth's header.frame_id; one the frames file does "
                    'not have is refused, except started from the truth with correction none, where it is '
                    'taken as world_frame)')
    ap.add_argument('--init-from-truth', action='store_true',
                    help='start from the first truth orientation (with --truth-topic)')
    ap.add_argument('--bias-from-rest', type=_positive, metavar='SECONDS',
                    help='estimate the gyro bias over this rest period at the start of the bag '
                    '(sets bias_estimation_duration)')
    ap.add_argument('--offline', action='store_true',
                    help='the offline (acausal) estimate: every attitude from the whole bag, future samples '
                    'included (forward-backward bias, smoothed inclination and heading); a reference for '
                    'bags without truth, not what the node publishes (needs correction gravity or gravity_mag)')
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


def parse(argv):
    """The options of a command line (ToolError for a bad one, where argparse would exit)."""
    try:
        return parser().parse_args([str(a) for a in argv])
    except SystemExit:
        raise ToolError(f'bad options: {" ".join(str(a) for a in argv)}') from None


def from_values(bag, values):
    """The options of ``bag`` and ``{option: value}`` (underscores, as ``args`` names them; a
    list for a comma-separated option; True for a flag); ToolError for an unknown name."""
    acts = {a.dest: a for a in parser()._actions if a.option_strings and a.dest not in ('help', 'version')}
    argv = [str(bag)]
    for key, v in values.items():
        act = acts.get(key)
        if act is None:
            raise ToolError(f'{key!r} is not a frames-kin-replay option')
        flag = next(o for o in act.option_strings if o.startswith('--'))
        if act.nargs == 0:                                  # store_true
            if not isinstance(v, bool):
                raise ToolError(f'{key} must be true or false, got {v!r}')
            if v:
                argv.append(flag)
            continue
        if isinstance(v, (list, tuple)):
            v = ','.join(f'{x:g}' if isinstance(x, float) else str(x) for x in v)
        elif isinstance(v, bool) or v is None:
            raise ToolError(f'{key} must be a value, got {v!r}')
        argv += [flag, str(v)]
    return argv


def check(args):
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
