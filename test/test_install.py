# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The package without ROS: `pip install .` into a bare Python 3.11 venv (no rclpy anywhere on
the path), then simulate -> replay -> compare with the default options, as the README says.

Found in use: the replay then failed on its own defaults (``site-packages/config/params.yaml:
No such file``): the installed share folder is now found through the install prefix."""
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

from support.env import REPO


def _base_python():
    for exe in (getattr(sys, '_base_executable', None), shutil.which('python3.11'), shutil.which('python3')):
        if exe and os.path.exists(exe):
            return exe
    pytest.fail('no base Python interpreter found to make a bare venv')


def _bare_env():
    env = {k: os.environ[k] for k in ('HOME', 'LANG', 'PIP_INDEX_URL', 'PIP_EXTRA_INDEX_URL', 'PIP_CONFIG_FILE')
           if k in os.environ}
    env['PATH'] = '/usr/local/bin:/usr/bin:/bin'
    return env


def test_pip_install_in_a_bare_venv_runs_the_bag_tools(tmp_path):
    src = tmp_path / 'src'
    files = subprocess.run(['git', 'ls-files'], cwd=REPO, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / f, src / f)
    venv = tmp_path / 'venv'
    env = _bare_env()
    subprocess.run([_base_python(), '-m', 'venv', str(venv)], check=True, env=env, timeout=120)
    py = venv / 'bin' / 'python'
    # the runtime pins of requirements.txt as constraints (numpy, PyYAML, rosbags)
    pins = [ln.strip() for ln in (REPO / 'requirements.txt').read_text().splitlines()
            if re.match(r'^(numpy|PyYAML|rosbags)==', ln.strip())]
    cons = tmp_path / 'constraints.txt'
    cons.write_text('\n'.join(pins) + '\n')
    r = subprocess.run([str(py), '-m', 'pip', 'install', '--disable-pip-version-check', '-q',
                        '-c', str(cons), str(src)], env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    r = subprocess.run([str(py), '-c', 'import rclpy'], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and 'rclpy' in r.stderr            # truly no ROS here
    share = subprocess.run([str(py), '-c', 'from frames_kin.paths import share_file; print(share_file("config", '
                            '"params.yaml"))'], env=env, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert share.returncode == 0 and pathlib.Path(share.stdout.strip()).is_relative_to(venv), share
    bindir = venv / 'bin'
    work = tmp_path / 'work'
    work.mkdir()
    steps = [[bindir / 'frames-kin-simulate', 'coning', '-o', 'sim', '--duration', '3'],
             [bindir / 'frames-kin-replay', 'sim', '--output', 'out'],
             [bindir / 'frames-kin-replay', 'sim', '--compare', 'out', '--tolerance-deg', '1e-12'],
             [bindir / 'frames-kin-replay', 'sim', '--truth-topic', '/ground_truth/pose', '--init-from-truth',
              '--tolerance-deg', '1e-3']]
    for cmd in steps:
        r = subprocess.run([str(c) for c in cmd], env=env, capture_output=True, text=True, timeout=300, cwd=work)
        assert r.returncode == 0, (cmd, r.stdout[-2000:], r.stderr[-2000:])
        assert 'Traceback' not in r.stderr
    assert 'within tolerance' in r.stdout
