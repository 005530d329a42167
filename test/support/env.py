# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""What the tests and benchmarks need around them: the repository, the shared real-IMU bags,
the helper scripts' folder, ROS; absent, a skip (a failure under CI=true)."""
import os
import pathlib

SUPPORT = pathlib.Path(__file__).resolve().parent      # the helpers started as scripts live here
REPO = SUPPORT.parents[1]
DATA = REPO.parent / 'shared' / 'data' / 'real'


def unavailable(msg):
    """Something a test needs is missing: skip with ``msg``, or fail under CI=true (where all of
    it must be there)."""
    import pytest
    if os.environ.get('CI') == 'true':
        pytest.fail(msg)
    pytest.skip(msg)


def require_data():
    """The shared real-IMU bags: skip with the reason where absent, fail under CI=true."""
    if DATA.is_dir():
        return DATA
    unavailable(f'real IMU bags not found at {DATA} (they live in ../shared/data beside the repo)')


def require_ros():
    """rclpy and the built interfaces; under CI=true their absence is a failure."""
    try:
        import rclpy  # noqa: F401
        from frames_kin_interfaces.srv import TransformVector  # noqa: F401
    except ImportError as exc:
        unavailable(f'ROS 2 environment not available ({exc}); run scripts/test.sh')


def worker():
    """(index, count) of this pytest-xdist worker, (0, 1) without xdist."""
    name = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
    return int(name[2:]), int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1'))


def domain_id(base, span):
    """A ROS domain in ``[base, base + span)`` that no other worker of this run uses: the span is
    split between the workers, and the caller's part taken at random."""
    import random
    i, n = worker()
    part = max(1, span // n)
    return base + i * part + random.randrange(part)
