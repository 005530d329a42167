# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Shared test set-up: loopback-only DDS with a domain of this session, the real-data path."""
import os
import pathlib
import random

import pytest

# Every rclpy process of the test session (this one and the nodes it starts) stays on loopback.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(random.Random(os.getpid()).randint(10, 99)))

REPO = pathlib.Path(__file__).resolve().parents[1]
DATA = REPO.parent / 'shared' / 'data' / 'real'


def unavailable(msg):
    """Something a test needs is missing: skip with ``msg``, or fail under CI=true (where all of
    it must be there)."""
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
