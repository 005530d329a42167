# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Helpers of the tests and the benchmarks, one module each (``from support.X import ...``):
env (the repo, the real data, ROS; skip or fail where absent), rosproc and rosclient (a running
attitude_node and its test client), loadgen (load over DDS), realdata and aiding (the shared
recordings and their scores), motions, dask_cluster; and the peers started as processes by
path: echo_node, imu_publisher, tf_publisher, trigger_server. Nothing runs here: the benchmarks
import this folder through benchmarks/support, which does not run this file."""
