# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Shared test set-up: loopback-only DDS with a domain of this session, and the fixtures (the
helpers themselves are in support/)."""
import os
import random

import pytest

from support.env import require_ros, unavailable, worker

# Every rclpy process of the test session (this one and the nodes it starts) stays on loopback.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(random.Random(os.getpid()).randint(10, 99)))
# Each pytest-xdist worker (scripts/test.sh runs two) gets a domain of its own, the session's
# moved by a fixed share of 10..99 per worker: two workers' nodes never meet on DDS.
if 'PYTEST_XDIST_WORKER' in os.environ:
    _i, _n = worker()
    os.environ['ROS_DOMAIN_ID'] = str(10 + (int(os.environ['ROS_DOMAIN_ID']) - 10 + _i * (90 // _n)) % 90)


@pytest.fixture
def need_kernels():
    """The compiled kernels (frames_kin.core._kernels): skip where they are not built."""
    from frames_kin.core._native import kernels
    if kernels is None:
        unavailable('frames_kin.core._kernels is not built (no C compiler at build time, or '
                    'FRAMES_KIN_PURE_PYTHON=1); the pure-Python paths are in use')


@pytest.fixture(params=('batch', 'step', 'python'))
def filter_path(request):
    """The test on each of the aided filter's paths (support.aiding.FILTER_PATHS): the compiled
    ones need the kernels (and fail, not skip, in CI without them)."""
    from support import aiding
    if request.param != 'python':
        request.getfixturevalue('need_kernels')
    aiding.set_filter_path(request.param)
    yield request.param
    aiding.set_filter_path('batch')


@pytest.fixture(params=('compiled', 'python'))
def node_path(request):
    """The environment of a node process on each of its paths: the compiled step where built, or
    every compiled path off (FRAMES_KIN_PURE_PYTHON=1)."""
    if request.param == 'compiled':
        request.getfixturevalue('need_kernels')
        return {}
    return {'FRAMES_KIN_PURE_PYTHON': '1'}


@pytest.fixture(scope='module')
def ros_node(request):
    """An rclpy context and a client node for one test module (named after the module)."""
    require_ros()
    import rclpy
    from rclpy.node import Node
    rclpy.init()
    node = Node(f'frames_kin_{request.module.__name__.split(".")[-1]}_client')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture(scope='module')
def ros_context():
    """An rclpy context for one test module; the rclpy module itself."""
    require_ros()
    import rclpy
    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


def pytest_terminal_summary(terminalreporter):
    """One line at the end of every run: how many tests skipped, by reason (CI must show 0)."""
    skipped = terminalreporter.stats.get('skipped', [])
    reasons = {}
    for rep in skipped:
        why = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        why = why.removeprefix('Skipped: ')
        reasons[why] = reasons.get(why, 0) + 1
    text = '; '.join(f'{n} x {why}' for why, n in sorted(reasons.items(), key=lambda kv: -kv[1]))
    terminalreporter.write_line(f'skips: {len(skipped)}' + (f' ({text})' if text else ''))
