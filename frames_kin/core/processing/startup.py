# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The frame checks made before the first sample (node start, replay start, runtime sets).

A typo in a frame parameter would otherwise reject every sample or blank an output without
a word; these name the parameter instead (``ConfigError``).
"""
from ..errors import ConfigError, ExtrapolationError, FramesKinError

__all__ = ['check_frames', 'check_output_frames']


def check_frames(tree, p):
    """Every check of the start: world and body frames, the sensor and output frames, and the
    ``/tf`` edge's ends when TF cannot bring them later (``tf_listen`` off)."""
    world, body = p['world_frame'], p['body_frame']
    for f in (world, body):
        if not tree.has_frame(f):
            raise ConfigError(f'frame {f!r} (world_frame/body_frame) is not in the frames file')
    if tree.parent(body) != world:
        raise ConfigError(f'body_frame {body!r} must be a dynamic child of world_frame {world!r} '
                          'in the frames file')
    check_output_frames(tree, p)
    if p['publish_tf'] and not p['tf_listen']:
        try:
            tree.lookup(p['tf_parent_frame'], p['tf_child_frame'])
        except ExtrapolationError:
            pass                          # connected; the attitude comes with the data
        except FramesKinError as exc:
            raise ConfigError(f"publish_tf: tf_parent_frame {p['tf_parent_frame']!r} / tf_child_frame "
                              f"{p['tf_child_frame']!r}: {exc}") from None


def check_output_frames(tree, p):
    """The checks of the parameters that may change at runtime: ``imu_frame`` is connected to
    the body and ``imu_data_world_frame`` to the world."""
    checks = [('imu_data_world_frame', p['imu_data_world_frame'], p['world_frame'])]
    if p['imu_frame']:
        checks.append(('imu_frame', p['imu_frame'], p['body_frame']))
    for name, frame, other in checks:
        try:
            tree.lookup(other, frame)
        except FramesKinError as exc:
            raise ConfigError(f'{name} {frame!r}: {exc}') from None
