# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""How the compiled kernels are put together (issue 27): the filter kernel's parameter block goes
by name and is held to the Python side at import, and no C file calls another but the filter,
which steps the integrator."""
import ast
import os
import pathlib
import re
import subprocess
import sys
import types

import pytest

from frames_kin.core import _native
from frames_kin.core.attitude.aiding import AttitudeFilter

REPO = pathlib.Path(__file__).resolve().parents[1]
CORE = REPO / 'frames_kin' / 'core'
ENV = dict(os.environ, PYTHONPATH=f'{REPO}:{os.environ.get("PYTHONPATH", "")}')


@pytest.fixture
def built():
    if _native.kernels is None:
        msg = 'frames_kin.core._kernels is not built (or FRAMES_KIN_PURE_PYTHON=1)'
        if os.environ.get('CI') == 'true':
            pytest.fail(msg)
        pytest.skip(msg)
    return _native.kernels


def run(code, **env):
    return subprocess.run([sys.executable, '-c', code], env=dict(ENV, **env), capture_output=True, text=True,
                          timeout=60)


def test_the_filter_params_are_the_python_names_in_the_c_order(built):
    names = built.FILTER_PARAM_NAMES
    assert isinstance(names, tuple) and all(type(n) is str for n in names)
    assert sorted(names) == sorted(AttitudeFilter._KERNEL_PARAMS)
    assert AttitudeFilter._KERNEL_PARAM_ORDER == names
    assert len(AttitudeFilter()._kernel_params()) == len(names)


@pytest.mark.parametrize('change', ['drop', 'add', 'rename', 'twice'])
def test_python_names_that_differ_are_refused(built, change):
    names = list(AttitudeFilter._KERNEL_PARAMS)
    if change == 'drop':
        names.pop(3)
    elif change == 'add':
        names.append('extra')
    elif change == 'rename':
        names[5] = names[5] + '_x'
    else:
        names[7] = names[8]
    with pytest.raises(ImportError, match=r'FILTER_PARAM_NAMES only in C .*: rebuild the kernels'):
        _native.c_order('FILTER_PARAM_NAMES', names)


@pytest.mark.parametrize('c_names', [None, ('a',), ('a', 'b', 'c'), ('a', 'a', 'b')])
def test_a_module_whose_names_differ_is_refused(monkeypatch, c_names):
    fake = types.SimpleNamespace(__file__='old/_kernels.so')
    if c_names is not None:
        fake.FILTER_PARAM_NAMES = c_names
    monkeypatch.setattr(_native, 'kernels', fake)
    with pytest.raises(ImportError, match='old/_kernels.so does not match'):
        _native.c_order('FILTER_PARAM_NAMES', ('a', 'b'))
    fake.FILTER_PARAM_NAMES = ('b', 'a')
    assert _native.c_order('FILTER_PARAM_NAMES', ('a', 'b')) == ('b', 'a')     # the C order wins


def test_the_check_runs_at_import(built):
    # the module's names as a build from other sources would have them: aiding does not import
    patch = 'import frames_kin.core._kernels as k; k.FILTER_PARAM_NAMES = {}; import frames_kin.core.attitude.aiding'
    r = run(patch.format('k.FILTER_PARAM_NAMES[:-1]'))
    last = AttitudeFilter._KERNEL_PARAM_ORDER[-1]
    assert r.returncode != 0 and 'ImportError' in r.stderr and f'only in Python [{last!r}]' in r.stderr, r.stderr
    # another order is followed, number for number
    r = run(patch.format('k.FILTER_PARAM_NAMES[::-1]') + '; print(repr(frames_kin.core.attitude.aiding.AttitudeFilter()'
            '._kernel_params()))')
    assert r.returncode == 0, r.stderr
    assert ast.literal_eval(r.stdout) == AttitudeFilter()._kernel_params()[::-1]
    # without the kernels there is nothing to hold the names to
    r = run('import frames_kin.core.attitude.aiding as a; print(a.kernels, len(a.AttitudeFilter._KERNEL_PARAM_ORDER))',
            FRAMES_KIN_PURE_PYTHON='1')
    assert r.returncode == 0 and r.stdout.split() == ['None', str(len(AttitudeFilter._KERNEL_PARAMS))], r.stderr


def test_no_kernel_file_calls_another():
    # one kernel a file; only the filter reaches into another (the integrator, through its
    # header), and the module table includes every kernel's header
    local = {p.name: set(re.findall(r'^#include "([\w.]+)"', p.read_text(), re.M))
             for p in sorted(CORE.glob('*.[ch]'))}
    assert local == {
        '_kernels.c': {'_filter.h', '_frames.h', '_integrator.h', '_rotations.h'},
        '_rotations.c': {'_rotations.h', 'fk_quat.h'}, '_integrator.c': {'_integrator.h', 'fk_args.h', 'fk_quat.h'},
        '_frames.c': {'_frames.h', 'fk_args.h', 'fk_quat.h'},
        '_filter.c': {'_filter.h', '_integrator.h', 'fk_args.h', 'fk_quat.h'},
        **{h: set() for h in ('_rotations.h', '_integrator.h', '_frames.h', '_filter.h', 'fk_args.h', 'fk_quat.h')},
    }
    # and setup.py compiles every C file of the core (a missing one would only fail at import,
    # where the package falls back to Python without a word)
    sources = set(re.findall(r"'frames_kin/core/(\w+\.c)'", (REPO / 'setup.py').read_text()))
    assert sources == {p.name for p in CORE.glob('*.c')}
