# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 5: leaf-to-leaf lookups in an 11-frame tree against pytransform3d's TransformManager,
and the cost of writing a dynamic edge."""
import numpy as np

from common import per_call, Table, us
from frames_kin.core.frames.frame_tree import FrameTree


def build():
    from pytransform3d.transform_manager import TransformManager
    from pytransform3d.transformations import transform_from_pq
    rng = np.random.default_rng(5)
    ours = FrameTree()
    fast = TransformManager(strict_check=False, check=False)
    default = TransformManager()
    edges = [('a1', 'root'), ('a2', 'a1'), ('a3', 'a2'), ('a4', 'a3'), ('a5', 'a4'),
             ('b1', 'root'), ('b2', 'b1'), ('b3', 'b2'), ('b4', 'b3'), ('b5', 'b4')]
    for child, parent in edges:
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        p = rng.normal(size=3)
        ours.add_frame(child, parent, tuple(q), tuple(p))
        for tm in (fast, default):
            tm.add_transform(child, parent, transform_from_pq(np.r_[p, q]))
    return ours, fast, default


def run():
    """Return the table."""
    t = Table('Frame tree (issue 5)',
              '11 frames, two branches of depth 5 under one root; leaf-to-leaf lookup a5 <- b5 (static edges; '
              'frames_kin caches the composed result until the tree changes). Targets: >= 5x faster than '
              'TransformManager(strict_check=False, check=False), >= 50x faster than its defaults; a dynamic '
              'edge update under 2 us.')
    ours, fast, default = build()
    o = per_call(lambda: ours.lookup('a5', 'b5'), 20000)
    f = per_call(lambda: fast.get_transform('b5', 'a5'), 2000)
    d = per_call(lambda: default.get_transform('b5', 'a5'), 500)
    t.add('leaf-to-leaf lookup vs TransformManager(check=False)', us(o), us(f), f'{f[0] / o[0]:.0f}x',
          '>= 5x', f[0] / o[0] >= 5)
    t.add('leaf-to-leaf lookup vs TransformManager()', us(o), us(d), f'{d[0] / o[0]:.0f}x', '>= 50x',
          d[0] / o[0] >= 50)
    # with a dynamic edge on the path the result is composed on every call
    tree = FrameTree(history_s=1e6)
    tree.add_frame('b1', 'root', dynamic=True)
    for child, parent in [('b2', 'b1'), ('b3', 'b2'), ('b4', 'b3'), ('b5', 'b4'), ('a1', 'root'), ('a2', 'a1'),
                          ('a3', 'a2'), ('a4', 'a3'), ('a5', 'a4')]:
        tree.add_frame(child, parent, (1.0, 0.0, 0.0, 0.0), (0.1, 0.2, 0.3))
    k = [1]
    q = (0.9998, 0.02, 0.0, 0.0)

    def update():
        k[0] += 1
        tree.set_dynamic('b1', k[0], q)
    u = per_call(update, 100000)
    t.add('dynamic edge update (set_dynamic)', us(u), '-', '-', '< 2 us', u[0] < 2e-6)
    dl = per_call(lambda: tree.lookup('a5', 'b5'), 5000)
    t.add('leaf-to-leaf lookup, dynamic edge on the path, vs TransformManager(check=False)', us(dl), us(f),
          f'{f[0] / dl[0]:.1f}x', '-', None)
    # the same two branches arriving over TF (issue 16): TfIngest puts them in, a /tf-fed
    # dynamic edge at the top of one branch, and lookups through them
    from frames_kin.core.frames.tf_ingest import TfIngest
    tf_tree = FrameTree(history_s=1e6)
    ing = TfIngest(tf_tree)
    ing.add('root', 'b1', 1, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), False)
    for child, parent in [('b2', 'b1'), ('b3', 'b2'), ('b4', 'b3'), ('b5', 'b4'), ('a1', 'root'), ('a2', 'a1'),
                          ('a3', 'a2'), ('a4', 'a3'), ('a5', 'a4')]:
        ing.add(parent, child, 0, (0.1, 0.2, 0.3), (1.0, 0.0, 0.0, 0.0), True)
    k2 = [1]

    def tf_update():
        k2[0] += 1
        ing.add('root', 'b1', k2[0], (0.0, 0.0, 0.0), q, False)
    tu = per_call(tf_update, 50000)
    t.add('a /tf transform into the tree (TfIngest, issue 16)', us(tu), '-', '-', '-', None)
    tl = per_call(lambda: tf_tree.lookup('a5', 'b5'), 5000)
    t.add('leaf-to-leaf lookup through TF-fed frames (issue 16) vs TransformManager(check=False)', us(tl), us(f),
          f'{f[0] / tl[0]:.1f}x', '>= 1x', f[0] >= tl[0])
    return [t]
