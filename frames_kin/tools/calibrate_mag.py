# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-calibrate-mag: hard- and soft-iron calibration of a magnetometer from a bag.

Fits ``m_cal = S (m - h)`` to the bag's MagneticField messages (core/attitude/mag_calibration.py:
an ellipsoid by least squares, S its symmetric square root), prints the fit quality and the
coverage of directions, and writes a params YAML with ``mag_hard_iron`` and ``mag_soft_iron``
that attitude_node (--params-file) and frames-kin-replay (--params) read. The bag must turn the
sensor through many attitudes (not only about one axis); otherwise it is refused, saying why.
Exit codes: 0 written, 2 bad input or too few directions (nothing written).
"""
import argparse
import math
import os
import pathlib
import sys
import tempfile

import numpy as np

from . import bagio
from .errors import broken_pipe, ToolError
from .. import __version__
from ..core.attitude import mag_calibration
from ..core.config import config_errors, validate
from ..core.errors import FramesKinError

__all__ = ['main', 'parser', 'params_text']


def parser():
    """The command line."""
    ap = argparse.ArgumentParser(prog='frames-kin-calibrate-mag', description=__doc__.split('\n\n')[0])
    ap.add_argument('bag', help='rosbag2 bag with sensor_msgs/MagneticField messages at varied attitudes')
    ap.add_argument('--topic', default='/imu/mag', help='magnetometer topic (default %(default)s)')
    ap.add_argument('--output', '-o', default='mag_calibration.yaml',
                    help='params YAML to write (default %(default)s)')
    ap.add_argument('--overwrite', action='store_true', help='replace an existing output')
    ap.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    return ap


def _floats(v):
    # repr round-trips a double exactly
    return '[' + ', '.join(repr(float(x)) for x in v) + ']'


def params_text(fit, source):
    """The params YAML of a ``mag_calibration.Fit`` (comments say where it came from)."""
    c = fit.coverage
    return (f'# frames-kin-calibrate-mag {source}: {fit.n} fields, |m_cal| residual {100 * fit.residual:.2f} % '
            f'RMS, {c.cells} of {c.n_cells} direction cells, eigenvalue ratio {c.eigen_ratio:.3f}\n'
            "# m_cal = S (m - h) in the magnetometer messages' own frame (mag_hard_iron h in tesla, "
            'mag_soft_iron S row-major)\n'
            '/**:\n  ros__parameters:\n'
            f'    mag_hard_iron: {_floats(fit.hard_iron)}\n'
            f'    mag_soft_iron: {_floats(np.ravel(fit.soft_iron))}\n')


def _check_output(path, overwrite):
    # before the fit: a refused output costs no reading
    path = pathlib.Path(path)
    if path.is_dir():
        raise ToolError(f'output {path} is a folder')
    if path.exists() and not overwrite:
        raise ToolError(f'output {path} exists; pass --overwrite to replace it')
    bagio.check_writable_folder(path.resolve().parent, 'output folder')


def _write(path, text):
    # into a temporary file beside it, renamed on success: never half a file
    folder = pathlib.Path(path).resolve().parent
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix='.' + pathlib.Path(path).name + '.', dir=folder)
        with os.fdopen(fd, 'w', encoding='utf-8') as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise ToolError(f'cannot write {path}: {exc.strerror or exc}') from None
    except BaseException:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _read(bag, topic):
    # fields (N, 3) tesla and the messages' frame id
    try:
        with bagio.open_reader(bag) as r:
            if not any(c.topic == topic for c in r.connections):
                have = ', '.join(sorted({c.topic for c in r.connections})) or 'none'
                raise ToolError(f'bag {bag} has no topic {topic} (topics: {have}); choose one with --topic')
            mag = bagio.read_mag(r, topic)
    except FramesKinError:
        raise
    except Exception as exc:            # rosbags' own errors: a folder that is no bag, a broken file
        raise ToolError(f'cannot read bag {bag}: {exc}') from None
    frames = sorted(set(mag.frame_ids.tolist()))
    if len(frames) > 1:
        raise ToolError(f'{topic} has several frame ids ({", ".join(frames)}): one calibration is for one sensor')
    return mag.fields, frames[0] if frames else ''


def main(argv=None):
    """Entry point; returns the exit code."""
    a = parser().parse_args(argv)
    try:
        _check_output(a.output, a.overwrite)
        fields, frame = _read(a.bag, a.topic)
        try:
            fit = mag_calibration.fit(fields)
        except mag_calibration.CalibrationError as exc:
            raise ToolError(f'{a.topic}: {exc}; nothing written') from None
        values = {'mag_hard_iron': validate('mag_hard_iron', fit.hard_iron.tolist()),
                  'mag_soft_iron': validate('mag_soft_iron', np.ravel(fit.soft_iron).tolist())}
        config_errors(values)
        raw = np.linalg.norm(fields[np.all(np.isfinite(fields), axis=1)], axis=1)
        raw = raw[raw > 0]
        c = fit.coverage
        print(f'frames-kin-calibrate-mag: {fit.n} fields of {a.topic} (frame {frame!r})')
        print(f'  hard iron h [uT]: {" ".join(f"{1e6 * x:.3f}" for x in fit.hard_iron)}')
        for k, row in enumerate(fit.soft_iron):
            print(f'  {"soft iron S:" if k == 0 else "":12s} {" ".join(f"{x:8.5f}" for x in row)}')
        print(f'  fit: |m_cal| residual {100 * fit.residual:.2f} % RMS of its mean {1e6 * fit.radius:.2f} uT '
              f'(raw |m|: {100 * float(np.std(raw) / np.mean(raw)):.2f} %)')
        print(f'  coverage: {c.cells} of {c.n_cells} direction cells (at least '
              f'{math.ceil(mag_calibration.MIN_CELLS_SHARE * c.n_cells)}), eigenvalue ratio {c.eigen_ratio:.3f} '
              f'(at least {mag_calibration.MIN_EIGEN_RATIO:g})')
        _write(a.output, params_text(fit, pathlib.Path(a.bag).name))
        print(f'  -> {a.output} (attitude_node --params-file, frames-kin-replay --params)')
    except (ToolError, FramesKinError) as exc:
        print(f'frames-kin-calibrate-mag: error: {exc}', file=sys.stderr)
        return 2
    except BrokenPipeError:
        return broken_pipe()
    return 0


if __name__ == '__main__':
    sys.exit(main())
