# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The ``/tf`` edge of ``publish_tf`` (core/processing/tf_out.py), in the node's per-sample form
(``edge``) and the replay's array form (``rows``), against scipy.

Oracle: the chain written out with scipy rotations from the frames file's numbers: the child in
the parent is R_parent_world . R_world_body(attitude) . R_body_child, at p_parent_world +
R_parent_world R_world_body p_body_child; the rotation's sign with w >= 0 (as pose_enu)."""
import numpy as np
from scipy.spatial.transform import Rotation

from frames_kin.core.frames.frames_config import load_frames
from frames_kin.core.processing.tf_out import TfOut

FRAMES = """frames:
  - {name: frd, parent: ned, dynamic: true}
  - {name: enu, parent: ned, rotation: {quaternion: [0.0, 0.7071067811865476, 0.7071067811865476, 0.0]}}
  - {name: odom, parent: enu, translation: [1.0, -2.0, 0.5], rotation: {euler_deg: [15.0, 0.0, 0.0], sequence: ZYX}}
  - name: base_link
    parent: frd
    translation: [0.12, -0.34, 0.05]
    rotation: {euler_deg: [30.0, -20.0, 10.0], sequence: ZYX}
"""


def _scipy(q_wxyz):
    q = np.asarray(q_wxyz)
    return Rotation.from_quat(q[..., [1, 2, 3, 0]])


def test_the_edge_and_its_rows_against_scipy(tmp_path):
    f = tmp_path / 'frames.yaml'
    f.write_text(FRAMES)
    tree = load_frames(str(f))
    p = {'tf_parent_frame': 'ned', 'tf_child_frame': 'base_link', 'world_frame': 'ned', 'body_frame': 'frd'}
    out = TfOut(tree, p)
    att = Rotation.random(200, random_state=5)                      # R_ned_frd
    q = np.roll(att.as_quat(), 1, axis=1)                           # (w, x, y, z)
    R_frd_base = Rotation.from_euler('ZYX', [30.0, -20.0, 10.0], degrees=True)
    p_frd_base = np.array([0.12, -0.34, 0.05])
    want_R = att * R_frd_base
    want_p = att.apply(p_frd_base)
    pos, rot = out.rows(q)
    assert np.all(rot[:, 0] >= 0.0)
    assert np.max((_scipy(rot).inv() * want_R).magnitude()) < 1e-12
    assert np.abs(pos - want_p).max() < 1e-12
    for k in range(len(q)):
        pk, qk = out.edge(tuple(q[k]), 1_000 + k)
        assert qk[0] >= 0.0 and np.allclose(qk, rot[k], atol=1e-15) and np.allclose(pk, pos[k], atol=1e-15)


def test_a_parent_with_an_offset_of_its_own(tmp_path):
    f = tmp_path / 'frames.yaml'
    f.write_text(FRAMES)
    tree = load_frames(str(f))
    p = {'tf_parent_frame': 'odom', 'tf_child_frame': 'base_link', 'world_frame': 'ned', 'body_frame': 'frd'}
    att = Rotation.random(50, random_state=6)
    q = np.roll(att.as_quat(), 1, axis=1)
    R_enu_ned = Rotation.from_rotvec(np.pi * np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0))
    R_enu_odom = Rotation.from_euler('ZYX', [15.0, 0.0, 0.0], degrees=True)
    p_enu_odom = np.array([1.0, -2.0, 0.5])
    R_odom_ned = R_enu_odom.inv() * R_enu_ned
    p_odom_ned = -R_enu_odom.inv().apply(p_enu_odom)                 # the ned origin in odom
    R_frd_base = Rotation.from_euler('ZYX', [30.0, -20.0, 10.0], degrees=True)
    want_R = R_odom_ned * att * R_frd_base
    want_p = p_odom_ned + (R_odom_ned * att).apply([0.12, -0.34, 0.05])
    pos, rot = TfOut(tree, p).rows(q)
    assert np.all(rot[:, 0] >= 0.0)
    assert np.max((_scipy(rot).inv() * want_R).magnitude()) < 1e-12
    assert np.abs(pos - want_p).max() < 1e-12
