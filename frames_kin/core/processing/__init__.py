# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's rules, without ROS: one module per rule, its single-sample and array forms side
by side, and the two drivers that apply them in the node's order.

- ``startup``: the frame checks made before any sample;
- ``mounting``: the sensor's frame and its mounting in the body (rates, specific force, fields);
- ``imu_data``: the orientation and covariance written into ``imu/data``;
- ``enu``: ``attitude/pose_enu``; ``tf_out``: the ``/tf`` edge; ``decimation``: which samples go out;
- ``linear_accel``: ``imu/linear_acceleration`` and ``_world`` (correction on);
- ``services``: transform_vector and set_attitude requests checked and answered;
- ``stream.Processor``: a sample at a time (attitude_node);
- ``arrays.run``: a recording at once (frames-kin-replay), the same numbers.

The node keeps only rclpy wiring and the replay only bag reading and writing; a test holds the
two equal over real DDS on every output topic (test/test_node_equals_replay.py).
"""
from .arrays import Result, run
from .stream import Processor

__all__ = ['Processor', 'Result', 'run']
