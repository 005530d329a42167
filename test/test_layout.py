# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The tests are laid out like the source: helpers in test/support (a package), test files that
import helpers and never each other, and benchmarks that import the same helpers without
touching sys.path (benchmarks/support is test/support under the name ``support``)."""
import ast
import os
import pathlib
import subprocess
import sys

from support.env import REPO, SUPPORT

TEST = REPO / 'test'
BENCH = REPO / 'benchmarks'
#: Python files of test/ outside support/ that are neither conftest.py nor test_*.py, each
#: with its reason. None today.
NOT_TESTS = {}


def _py(folder):
    return sorted(p for p in folder.rglob('*.py') if '__pycache__' not in p.parts)


def _imports(path):
    """(line, module) of every import in a file, ``from . import x`` as its dotted names."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            yield node.lineno, node.module or ''
        elif (isinstance(node, ast.Call) and getattr(node.func, 'attr', getattr(node.func, 'id', None))
              in ('__import__', 'import_module') and node.args and isinstance(node.args[0], ast.Constant)):
            yield node.lineno, str(node.args[0].value)


def _rel(p):
    return str(p.relative_to(REPO))


def test_every_module_of_test_is_a_test_file_a_helper_or_conftest():
    assert (SUPPORT / '__init__.py').is_file() and SUPPORT == TEST / 'support'
    odd = [_rel(p) for p in _py(TEST) if SUPPORT not in p.parents and p != TEST / 'conftest.py'
           and not (p.parent == TEST and p.name.startswith('test_')) and _rel(p) not in NOT_TESTS]
    assert not odd, f'helpers belong in test/support, tests in test/test_*.py: {odd}'
    assert not [p for p in _py(SUPPORT) if p.name.startswith('test_')], 'pytest would collect these'


def test_no_test_or_benchmark_imports_a_test_file():
    found = [f'{_rel(p)}:{line} imports {mod}' for p in _py(TEST) + _py(BENCH) for line, mod in _imports(p)
             if mod.split('.')[-1].startswith('test_') or (mod.split('.')[0] == 'conftest' and BENCH in p.parents)]
    assert not found, 'what tests share goes in test/support (fixtures in conftest.py): ' + '; '.join(found)


def test_no_test_or_benchmark_changes_sys_path():
    found = []
    for p in _py(TEST) + _py(BENCH):
        for node in ast.walk(ast.parse(p.read_text(), str(p))):
            if (isinstance(node, ast.Attribute) and node.attr == 'path' and getattr(node.value, 'id', '') == 'sys'
                    or isinstance(node, ast.ImportFrom) and node.module == 'sys'
                    and 'path' in [a.name for a in node.names]
                    or isinstance(node, ast.Attribute) and node.attr == 'addsitedir'):
                found.append(f'{_rel(p)}:{node.lineno}')
    assert not found, 'import helpers from support (test/support; benchmarks/support points there): ' + str(found)


def test_test_support_runs_nothing_on_import():
    # benchmarks/support takes test/support as its path and does not run its __init__.py:
    # anything in it beyond a docstring would be missing there
    body = ast.parse((SUPPORT / '__init__.py').read_text()).body
    assert len(body) == 1 and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)


def test_every_benchmark_imports_with_only_its_own_folder_on_the_path():
    # as `python benchmarks/x.py` runs it: benchmarks/ first on sys.path, test/ nowhere on it
    keep = [e for e in os.environ.get('PYTHONPATH', '').split(os.pathsep)
            if e and pathlib.Path(e).resolve() != TEST]
    mods = [p.stem for p in sorted(BENCH.glob('*.py'))]
    code = ('import sys\nimport support\n'
            f'assert support.__path__ == [{str(SUPPORT)!r}], support.__path__\n'
            f'assert {str(TEST)!r} not in sys.path, sys.path\n'
            + ''.join(f'import {m}\n' for m in mods)
            + 'import support.env\nprint(support.env.__file__)\n')
    r = subprocess.run([sys.executable, '-c', code], cwd=BENCH, capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=os.pathsep.join(keep)))
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip() == str(SUPPORT / 'env.py')


def test_every_exception_of_the_package_is_a_frames_kin_error():
    # one base for callers to catch (tf2's tf2::TransformException, rosbags' own base)
    import importlib
    import inspect
    import pkgutil
    import frames_kin
    from frames_kin.core.errors import FramesKinError
    found = []
    for m in pkgutil.walk_packages(frames_kin.__path__, 'frames_kin.'):
        if m.name.endswith('__main__'):
            continue                              # runs its command when imported
        mod = importlib.import_module(m.name)
        for name, obj in vars(mod).items():
            if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__ == mod.__name__:
                found.append(obj)
                assert issubclass(obj, FramesKinError), f'{mod.__name__}.{name}'
    assert len(found) >= 20
