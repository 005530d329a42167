# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``output_decimation: N`` (core/processing/decimation.py): every accepted sample integrated,
the N-th, 2N-th, ... published, by the node over DDS and by the replay's array form.

Oracles: the rule as documented, counted here sample by sample, and the core integrator run
offline on every sample (so the published attitudes are those of an undecimated
integration at the kept stamps)."""
import types

import numpy as np
import pytest

from frames_kin.core.processing import arrays
from support.rosclient import FRAMES, offline, quat, Running, stamp_ns, stream


def _kept(n, every):
    # the documented rule: the k-th accepted sample (1-based) goes out when k is a multiple of N
    return [k for k in range(n) if (k + 1) % every == 0]


def test_the_node_publishes_every_nth_sample_over_dds(ros_node):
    every = 3
    samples = stream(n=61)
    with Running(ros_node, '-p', 'integrator:=magnus4', '-p', f'output_decimation:={every}') as n:
        c = n.c
        assert c.send_stream(samples, expect=len(_kept(len(samples), every)))
        c.spin(0.5)                              # nothing more comes
        keep = _kept(len(samples), every)
        for name, topic in (('pose', c.pose), ('euler', c.euler), ('imu/data', c.imu), ('pose_enu', c.enu),
                            ('twist', c.twist)):
            got = [stamp_ns(m.header) for m in topic]
            assert got == [samples[k][0] for k in keep], (name, len(got))
        ref, _ = offline(samples, integrator='magnus4')
        for m, k in zip(c.pose, keep):
            assert np.abs(np.array(quat(m.pose.orientation)) - ref[k][0]).max() < 1e-12


@pytest.mark.parametrize('every', [1, 4, 7])
def test_the_replay_keeps_the_same_samples(every):
    samples = stream(n=100)
    imu = types.SimpleNamespace(stamps=np.array([s for s, _ in samples], dtype=np.int64),
                                rates=np.array([w for _, w in samples], dtype=float),
                                accel=np.tile([0.0, 0.0, 9.81], (len(samples), 1)),
                                rates_valid=np.ones(len(samples), dtype=bool),
                                frame_ids=np.array(['imu_link'] * len(samples), dtype=object))
    res = arrays.run(imu, {'integrator': 'magnus4', 'output_decimation': every}, str(FRAMES))
    out = res.outputs()
    keep = _kept(len(samples), every)
    assert out.stamps.tolist() == [samples[k][0] for k in keep]
    ref, _ = offline(samples, integrator='magnus4')
    assert np.abs(out.q - np.array([ref[k][0] for k in keep])).max() < 1e-12
