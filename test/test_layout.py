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


#: what frames_kin/core/ holds beside its subpackages: the modules every domain uses, the
#: simulation, and the C kernels' sources (the extension stays frames_kin.core._kernels)
CORE_SUBPACKAGES = {'attitude', 'config', 'frames', 'geometry', 'processing'}
CORE_MODULES = {'__init__.py', '_native.py', 'errors.py', 'motions.py', 'yamlio.py'}
CORE_C = {'_kernels.c', '_rotations.c', '_rotations.h', '_integrator.c', '_integrator.h', '_filter.c', '_filter.h',
          '_frames.c', '_frames.h', 'fk_quat.h', 'fk_args.h'}
#: private names a module may import from another module of the package (dunders are not private)
SHARED_PRIVATE = {'_native', '_kernels', '_srvconv', '__version__'}
#: rclpy's, not ours: the QoS-override declaration Node.create_subscription itself calls; rclpy has no
#: public one for a subscription made outside the node's create_subscription (the pump's, pump.py)
RCLPY_PRIVATE = {'_declare_qos_parameters'}


def test_core_holds_only_its_subpackages_the_c_files_and_the_kept_modules():
    core = REPO / 'frames_kin' / 'core'
    found = {p.name for p in core.iterdir() if p.name != '__pycache__' and not p.name.endswith('.so')}
    assert found == CORE_SUBPACKAGES | CORE_MODULES | CORE_C, (
        f'unexpected: {sorted(found - CORE_SUBPACKAGES - CORE_MODULES - CORE_C)}, '
        f'missing: {sorted(CORE_SUBPACKAGES | CORE_MODULES | CORE_C - found)}')
    for sub in CORE_SUBPACKAGES:
        init = core / sub / '__init__.py'
        assert init.is_file() and ast.get_docstring(ast.parse(init.read_text())), f'{sub}/__init__.py: a docstring'


def test_the_former_flat_names_of_core_still_import():
    # the README's `from frames_kin.core import euler, frame_tree, integrator, quaternion`
    import frames_kin.core as core
    for name, sub in core.MOVED.items():
        assert getattr(core, name).__name__ == f'frames_kin.core.{sub}.{name}'
        assert (REPO / 'frames_kin' / 'core' / sub / f'{name}.py').is_file()


def test_no_module_imports_a_private_name_from_another_module():
    found = []
    for p in _py(REPO / 'frames_kin'):
        for node in ast.walk(ast.parse(p.read_text(), str(p))):
            if isinstance(node, ast.ImportFrom):
                names = [a.name for a in node.names]
                if node.module:
                    names += node.module.split('.')
            elif isinstance(node, ast.Import):
                names = [part for a in node.names for part in a.name.split('.')]
            else:
                continue
            found += [f'{_rel(p)}:{node.lineno} imports {n}' for n in names
                      if n.startswith('_') and not n.endswith('__') and n not in SHARED_PRIVATE | RCLPY_PRIVATE]
    assert not found, 'give a helper used by another module a public name there: ' + '; '.join(found)
