# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The frame tree (tf2's registry without ROS) and what fills it.

- ``frame_tree``: ``FrameTree``, named frames with one parent each and lookups through the tree;
- ``frames_config``: the frames YAML (config/frames.yaml) into a ``FrameTree``;
- ``tf_ingest``: TF's edges into the tree with tf2's rules; ``static_edges`` for /tf_static.
"""
