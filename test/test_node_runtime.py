# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node's first minutes and its runtime parameters (issue 32, items 23 and 24), in
its own process over real DDS: ``--help``, the start-up line, warnings once per change, the
declared types kept, and ``use_sim_time`` switched at runtime without a reset."""
import subprocess

import numpy as np
import pytest

from support.env import require_ros
from support.rosclient import offline, quat, Running, stream
from support.rosproc import node_executable


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


def test_help_prints_the_usage_and_exits_0():
    require_ros()
    from frames_kin.paths import share_file
    r = subprocess.run([node_executable(), '--help'], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith('usage: ros2 run frames_kin attitude_node') and 'docs/parameters.md' in r.stdout
    assert str(share_file('config', 'params.yaml')) in r.stdout and share_file('config', 'params.yaml').is_file()
    assert 'attitude_node up' not in r.stderr + r.stdout          # it did not start


def test_startup_line_says_the_correction_and_warnings_come_once_per_change(ros):
    with Running(ros, '-p', 'correction:=gravity') as n:
        assert n.proc.wait_for(r'attitude_node up: integrator magnus6 \(\w+ rates\), correction gravity, ', 5.0), \
            n.proc.err
        c = n.c
        assert c.set_params(latitude_deg=45.0)[0].successful          # earth_rate is false
        for dt in (0.3, 0.4, 0.5):                                      # unrelated sets
            assert c.set_params(max_dt=dt)[0].successful
        assert c.set_params(latitude_deg=50.0)[0].successful          # a change: warned again
        assert n.proc.wait_for('latitude_deg 50 has no effect: earth_rate is false', 10.0), n.proc.err
        # the log is in order: every earlier line is in by now
        assert n.proc.err.count('latitude_deg 45 has no effect') == 1, n.proc.err
        assert n.proc.err.count('has no effect') == 2, n.proc.err


def test_integers_keep_the_declared_double_type(ros):
    with Running(ros) as n:
        c = n.c
        assert c.set_params(max_rate=35)[0].successful                 # sent as an integer
        assert c.set_params(gyro_bias=[0, 0, 0])[0].successful         # an integer array
        v = c.get_param('max_rate')
        assert isinstance(v, float) and v == 35.0, (type(v), v)
        b = list(c.get_param('gyro_bias'))
        assert b == [0.0, 0.0, 0.0] and all(isinstance(x, float) for x in b), b
        # and a double can be set after it (the type did not become integer)
        assert c.set_params(max_rate=35.5)[0].successful
        assert c.get_param('max_rate') == 35.5
        # an integer parameter still refuses a double, with its reason
        r = c.set_params(output_decimation=2.5)[0]
        assert not r.successful and 'output_decimation' in r.reason, r.reason


def test_use_sim_time_switched_at_runtime_keeps_the_attitude(ros):
    with Running(ros) as n:
        c = n.c
        samples = stream(80)
        assert c.send_stream(samples[:40])
        assert c.set_params(use_sim_time=True)[0].successful            # no /clock: the clock reads 0
        assert n.proc.wait_for('clock source switched to /clock', 10.0), n.proc.err
        assert c.send_stream(samples[40:60])
        assert c.set_params(use_sim_time=False)[0].successful
        assert n.proc.wait_for('clock source switched to system time', 10.0), n.proc.err
        assert c.send_stream(samples[60:])
        # the oracle: the core integrator over all 80 samples, as if nothing had been switched
        ref, _ = offline(samples, integrator='magnus6', rate_model='instantaneous')
        got = np.array([quat(p.pose.orientation) for p in c.pose])
        assert len(got) == 80
        assert np.abs(got - np.array([r[0] for r in ref])).max() < 1e-12
        assert 'clock jumped back' not in n.proc.err
