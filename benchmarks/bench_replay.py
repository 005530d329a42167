# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 7: replay throughput against what rosbags alone needs to read and deserialize the bag."""
import pathlib
import shutil
import tempfile

from common import per_run, rate, Table
from frames_kin.tools import bagio
from frames_kin.tools.replay import main as replay
from frames_kin.tools.simulate import main as simulate


def run():
    """Return the table."""
    tmp = pathlib.Path(tempfile.mkdtemp())
    try:
        bag = tmp / 'in'
        simulate(['coning', '-o', str(bag), '--duration', '200', '--rate', '500'])
        n = 100001

        def rosbags_only():
            with bagio.open_reader(bag) as r:
                cons = [c for c in r.connections if c.topic == '/imu/data_raw']
                for con, ts, raw in r.messages(connections=cons):
                    r.deserialize(raw, con.msgtype)

        def replay_out():
            replay([str(bag), '-o', str(tmp / 'out'), '--overwrite', '--quiet'])

        def compare_only():
            replay([str(bag), '--truth-topic', '/ground_truth/pose', '--init-from-truth', '--quiet'])
        base_t = per_run(rosbags_only, repeat=3)
        full_t = per_run(replay_out, repeat=3)
        comp_t = per_run(compare_only, repeat=3)
        base, full, comp = base_t[0], full_t[0], comp_t[0]
        t = Table('Bag replay throughput (issue 7)',
                  f'{n} Imu messages (simulated coning, 500 Hz, MCAP). "rosbags alone" reads and deserializes '
                  'the Imu topic with rosbags. Targets: replay with an output bag >= 0.5x, compare-only >= 2x.')
        t.add('replay writing 4 output topics', rate(n, full_t), f'rosbags alone {rate(n, base_t)}',
              f'{base / full:.2f}x', '>= 0.5x', base / full >= 0.5)
        t.add('compare-only (truth topic, no output)', rate(n, comp_t), f'rosbags alone {rate(n, base_t)}',
              f'{base / comp:.2f}x', '>= 2x', base / comp >= 2)
        return [t]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
