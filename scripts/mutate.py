# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Mutation check: apply each one-line mutant of a list (scripts/mutants.yaml) to a scratch copy
of the tree, run the tests named for it, and report caught or missed.

A mutant is caught when at least one of its tests that is not a twin test fails. Twin tests
(``TWIN_TESTS``: the C code held equal to its Python twin, the node held equal to the replay)
miss the same bug put in both twins; a mutant that only they catch counts as missed. A mutant
whose original text is not found (the code moved on) is ``stale``: an error, never caught.

The working tree is never touched: the scratch copy (``git ls-files`` of the tree, its built
kernels beside) lives in a temporary directory under .stamps/ removed at exit, also on Ctrl-C. A mutant of a
``.c``/``.h`` file rebuilds the kernels there (``setup.py build_ext --inplace``); the clean
build is copied back after it. Usage (scripts/mutate.sh sets up the environment)::

    python scripts/mutate.py [--list scripts/mutants.yaml] [--only ID ...] [--timeout 300] [-v]

Exit status: 0 when at least ``--min-score`` (95 %) are caught and none is stale, else 1.
"""
import argparse
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: tests that hold two implementations equal: a bug put in both twins passes them
TWIN_TESTS = ('test/test_filter_kernel.py', 'test/test_kernels.py', 'test/test_node_equals_replay.py',
              'test/test_kernel_layout.py')
#: what a scratch copy needs beyond the tracked files: the built extensions
BUILT = ('frames_kin/core/_kernels*.so', 'frames_kin/ros/_srvconv*.so')


def is_twin(nodeid):
    """Whether a test node id is a twin test (see ``TWIN_TESTS``)."""
    return nodeid.split('::')[0] in TWIN_TESTS


def load(path):
    """The mutant list: each entry has id, kind, why, edits (file, old, new) and tests."""
    entries = yaml.safe_load(pathlib.Path(path).read_text())
    seen = set()
    for m in entries:
        for key in ('id', 'why', 'edits', 'tests'):
            if not m.get(key):
                raise SystemExit(f'mutant {m.get("id", "?")}: {key} missing')
        if m['id'] in seen:
            raise SystemExit(f'mutant {m["id"]}: id used twice')
        seen.add(m['id'])
        for t in m['tests']:
            if not (ROOT / t.split('::')[0]).is_file():
                raise SystemExit(f'mutant {m["id"]}: no test file {t.split("::")[0]}')
        for e in m['edits']:
            if set(e) != {'file', 'old', 'new'} or e['old'] == e['new']:
                raise SystemExit(f'mutant {m["id"]}: an edit needs file, old and new (different)')
    return entries


def copy_tree(dst):
    """The working tree's tracked and untracked (not ignored) files, and the built kernels."""
    files = subprocess.run(['git', 'ls-files', '-co', '--exclude-standard', '-z'], cwd=ROOT, check=True,
                           capture_output=True).stdout.decode().split('\0')
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file() and not src.is_symlink():
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / f)
    for pattern in BUILT:
        for so in ROOT.glob(pattern):
            shutil.copy2(so, dst / so.relative_to(ROOT))


def apply(tree, edits):
    """Apply the edits in place; return the original texts, or raise LookupError (stale)."""
    originals = {}
    for e in edits:
        p = tree / e['file']
        text = originals.get(e['file'], None)
        current = p.read_text() if p.is_file() else None
        if current is None:
            raise LookupError(f'{e["file"]}: no such file')
        n = current.count(e['old'])
        if n != 1:
            raise LookupError(f'{e["file"]}: {e["old"]!r} found {n} times (need exactly once)')
        if text is None:
            originals[e['file']] = current
        p.write_text(current.replace(e['old'], e['new']))
    return originals


def restore(tree, originals):
    for f, text in originals.items():
        (tree / f).write_text(text)


def rebuild(tree, env, log):
    """The kernels rebuilt from the scratch tree's C sources; False when the build fails."""
    r = subprocess.run([sys.executable, 'setup.py', '-q', 'build_ext', '--inplace', '--force',
                        '--build-temp', str(tree / '.mutate-build')], cwd=tree, env=env,
                       capture_output=True, text=True, timeout=600)
    log.write(r.stdout + r.stderr)
    return r.returncode == 0 and 'error:' not in r.stderr


def run_tests(tree, tests, env, timeout, run_timeout, log):
    """(failed node ids, rc, seconds): the listed tests under pytest in the scratch tree (its own
    process group, ended as a whole when the run overruns)."""
    t0 = time.monotonic()
    cmd = [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider', '-rfE', f'--timeout={timeout}',
           *tests]
    p = subprocess.Popen(cmd, cwd=tree, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, start_new_session=True)
    try:
        out, _ = p.communicate(timeout=run_timeout)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        log.write(out)
        return None, -9, time.monotonic() - t0
    except BaseException:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        raise
    log.write(out)
    failed = set(re.findall(r'^(?:FAILED|ERROR) (\S+)', out, re.M))
    if rc == 2 and not failed:                # collection failed: the mutant breaks an import
        failed = {'<collection error>'}
    elif rc not in (0, 1, 2):                 # internal or usage error, no tests: not a catch
        return None, rc, time.monotonic() - t0
    return failed, rc, time.monotonic() - t0


def scratch_env(tree, extra):
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(tree), str(tree / 'test')] + [
        p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p and p not in (str(ROOT), str(ROOT / 'test'))])
    env['PYTHONDONTWRITEBYTECODE'] = '1'
    env.update({k: str(v) for k, v in (extra or {}).items()})
    return env


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--list', default=str(ROOT / 'scripts' / 'mutants.yaml'))
    ap.add_argument('--only', nargs='*', help='run only these mutant ids')
    ap.add_argument('--timeout', type=int, default=300, help='per test (s)')
    ap.add_argument('--run-timeout', type=int, default=1200, help="per mutant's whole pytest run (s)")
    ap.add_argument('--min-score', type=float, default=95.0)
    ap.add_argument('--no-baseline', action='store_true', help='skip the run of every listed test on the clean tree')
    ap.add_argument('--keep', action='store_true', help='keep the scratch tree (its path is printed)')
    ap.add_argument('-v', '--verbose', action='store_true', help="print each mutant's pytest output")
    a = ap.parse_args(argv)
    mutants = load(a.list)
    if a.only:
        unknown = set(a.only) - {m['id'] for m in mutants}
        if unknown:
            raise SystemExit(f'no such mutant: {", ".join(sorted(unknown))}')
        mutants = [m for m in mutants if m['id'] in a.only]
    # in the repository's git-ignored .stamps/: a scratch tree in /tmp vanished mid-run on the shared machine
    (ROOT / '.stamps').mkdir(exist_ok=True)
    tree = pathlib.Path(tempfile.mkdtemp(prefix='mutate-', dir=ROOT / '.stamps'))

    def cleanup(*_):
        if not a.keep:
            shutil.rmtree(tree, ignore_errors=True)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(130))
    try:
        return _run(a, mutants, tree)
    except KeyboardInterrupt:
        print('\ninterrupted', file=sys.stderr)
        return 130
    finally:
        cleanup()
        if a.keep:
            print(f'scratch tree kept: {tree}')


def _run(a, mutants, tree):
    copy_tree(tree)
    clean_so = {so: so.read_bytes() for pattern in BUILT for so in tree.glob(pattern)}
    log = open(tree / 'mutate.log', 'w') if not a.verbose else sys.stdout
    if a.verbose:
        log = sys.stdout
    print(f'[mutate] {len(mutants)} mutants, scratch tree {tree}', flush=True)
    if not a.no_baseline:
        by_env = {}
        for m in mutants:
            key = tuple(sorted((m.get('env') or {}).items()))
            by_env.setdefault(key, set()).update(m['tests'])
        for key, tests in by_env.items():
            failed, rc, secs = run_tests(tree, sorted(tests), scratch_env(tree, dict(key)), a.timeout,
                                         a.run_timeout, log)
            if failed is None:
                failed = {f'<the run took longer than {a.run_timeout} s>'}
            print(f'[mutate] baseline {dict(key) or ""}: {len(tests)} test ids, {secs:.0f} s, '
                  f'{"pass" if not failed else "FAILED: " + ", ".join(sorted(failed))}', flush=True)
            if failed:
                print('[mutate] the clean tree fails listed tests: fix them first', file=sys.stderr)
                return 1
    results = []
    for m in mutants:
        t0 = time.monotonic()
        if not (tree / 'pytest.ini').is_file():
            print(f'[mutate] the scratch tree {tree} vanished: stopping', file=sys.stderr)
            return 1
        try:
            originals = apply(tree, m['edits'])
        except LookupError as exc:
            results.append((m, 'stale', str(exc)))
            print(f'STALE   {m["id"]}: {exc}', flush=True)
            continue
        c_edit = any(f.endswith(('.c', '.h')) for f in originals)
        env = scratch_env(tree, m.get('env'))
        try:
            if c_edit and not rebuild(tree, env, log):
                verdict, detail = 'caught', 'the mutant does not compile'
            else:
                failed, rc, _ = run_tests(tree, m['tests'], env, a.timeout, a.run_timeout, log)
                failed = failed if failed is not None else {None}
                own = sorted(f for f in failed if f is not None and not is_twin(f))
                twin = sorted(f for f in failed if f is not None and is_twin(f))
                if None in failed:      # not known: an error, never counted as caught
                    verdict, detail = 'error', (f'the run took longer than {a.run_timeout} s' if rc == -9 else
                                                f'pytest exit {rc} (usage or internal error)')
                elif own:
                    verdict, detail = 'caught', ', '.join(own)
                elif twin:
                    verdict, detail = 'twin-only', ', '.join(twin)
                else:
                    verdict, detail = 'missed', ''
        finally:
            restore(tree, originals)
            if c_edit:
                for so, data in clean_so.items():
                    so.write_bytes(data)
        results.append((m, verdict, detail))
        print(f'{verdict.upper():8s}{m["id"]} ({time.monotonic() - t0:.0f} s){": " + detail if detail else ""}',
              flush=True)
    return report(results, a.min_score)


def report(results, min_score):
    n = len(results)
    caught = sum(v == 'caught' for _, v, _ in results)
    stale = [m['id'] for m, v, _ in results if v in ('stale', 'error')]
    missed = [m['id'] for m, v, _ in results if v == 'missed']
    twin = [m['id'] for m, v, _ in results if v == 'twin-only']
    score = 100.0 * caught / n if n else 0.0
    print(f'\n[mutate] caught {caught} of {n} ({score:.1f} %); missed {len(missed)} {missed}; '
          f'caught only by twin tests (counted missed) {len(twin)} {twin}; stale or in error {len(stale)} {stale}')
    ok = score >= min_score and not stale
    print(f'[mutate] {"PASS" if ok else "FAIL"} (need {min_score:g} % caught, none stale or in error)')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
