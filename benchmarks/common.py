# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Timing helpers: every figure is measured several times in one run; min and median reported."""
import platform
import statistics
import subprocess
import sys
import time


def per_call(fn, n, repeat=5):
    """Seconds per call of ``fn()`` (a loop of n calls), min and median over ``repeat`` runs."""
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        runs.append((time.perf_counter() - t0) / n)
    return min(runs), statistics.median(runs)


def per_run(fn, repeat=5):
    """Seconds per ``fn()`` call, min and median."""
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return min(runs), statistics.median(runs)


def scaled(t, k):
    """A (min, median) pair times k."""
    return (t[0] * k, t[1] * k)


def ms(t):
    """A (min, median) pair of seconds as milliseconds."""
    return f'{t[0] * 1e3:.3g} ms (median {t[1] * 1e3:.3g})'


def rate(n, t, unit='msg/s'):
    """n events in a (min, median) pair of seconds, as best (median) rate."""
    return f'{n / t[0]:.0f} {unit} (median {n / t[1]:.0f})'


def machine():
    """A line about the machine and the versions that matter."""
    import numpy
    vers = {'python': platform.python_version(), 'numpy': numpy.__version__}
    from importlib.metadata import PackageNotFoundError, version
    for mod in ('scipy', 'transforms3d', 'pytransform3d', 'ahrs', 'rosbags', 'ros-jazzy-rclpy'):
        try:
            vers[mod] = version(mod)
        except PackageNotFoundError:
            vers[mod] = 'absent'
    try:
        cpu = next(line.split(':', 1)[1].strip() for line in open('/proc/cpuinfo') if line.startswith('model name'))
    except (OSError, StopIteration):
        cpu = platform.processor()
    nproc = subprocess.run(['nproc'], capture_output=True, text=True).stdout.strip()
    return f'{cpu}, {nproc} cores, {platform.system()} {platform.release()}; ' + \
        ', '.join(f'{k} {v}' for k, v in vers.items()) + f'; {sys.executable}'


class Steal:
    """The share of CPU time the hypervisor gave this VM's cores to other guests (``steal`` in
    /proc/stat) since construction: a run with much of it measures the host, not the code."""

    def __init__(self):
        self._t0 = self._read()

    @staticmethod
    def _read():
        try:
            with open('/proc/stat') as f:
                v = [int(x) for x in f.readline().split()[1:]]
        except (OSError, ValueError):
            return None
        return v[7] if len(v) > 7 else 0, sum(v[:8])

    def fraction(self):
        """Steal / all CPU time since construction (nan where /proc/stat is not there)."""
        t1 = self._read()
        if self._t0 is None or t1 is None or t1[1] == self._t0[1]:
            return float('nan')
        return (t1[0] - self._t0[0]) / (t1[1] - self._t0[1])


class Table:
    """Rows of (figure, ours, peer, ratio, target, met)."""

    def __init__(self, title, note=''):
        """A section of docs/benchmarks.md."""
        self.title, self.note, self.rows = title, note, []

    def add(self, figure, ours, peer, ratio, target, met):
        """One row; ``met`` is True/False/None (no target)."""
        self.rows.append((figure, ours, peer, ratio, target, {True: 'yes', False: 'NO', None: '-'}[met]))
        print(f'  {figure}: {ours} | {peer} | {ratio} | {target} | {self.rows[-1][-1]}', flush=True)

    def markdown(self):
        """The section as Markdown."""
        out = [f'## {self.title}', '']
        if self.note:
            out += [self.note, '']
        out += ['| figure | frames_kin | peer | ratio | target | met |', '|---|---|---|---|---|---|']
        out += ['| ' + ' | '.join(str(c) for c in r) + ' |' for r in self.rows]
        return '\n'.join(out) + '\n'


def us(t):
    """Seconds as microseconds; a (min, median) pair as 'min (median m)'."""
    if isinstance(t, tuple):
        return f'{t[0] * 1e6:.3g} us (median {t[1] * 1e6:.3g})'
    return f'{t * 1e6:.3g} us'
