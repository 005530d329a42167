# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The lint checks ROS users expect of an ament_python package (ament_flake8, ament_pep257),
and a copyright/licence header check (ament_copyright has no wheel: done here)."""
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
PATHS = ['frames_kin', 'test', 'launch', 'benchmarks', 'setup.py']


def run(module, *args):
    return subprocess.run([sys.executable, '-m', module, *args], cwd=REPO, capture_output=True,
                          text=True, timeout=300)


def tree_files(*patterns):
    """The files a commit of the working tree would hold: tracked and not deleted, or new and
    not ignored (a file moved with plain mv counts at its new place)."""
    out = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard', *patterns], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout.split()
    return sorted({f for f in out if (REPO / f).is_file()})


def test_flake8():
    r = run('ament_flake8.main', '--config', 'test/flake8.ini', *[p for p in PATHS if (REPO / p).exists()])
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]


def test_pep257():
    r = run('ament_pep257.main', *[p for p in PATHS if (REPO / p).exists()],
            '--add-ignore', 'D205', 'D209', 'D213', 'D400', 'D401', 'D402', 'D403', 'D406', 'D407', 'D413', 'D415')
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]


def test_license_declared_and_shipped():
    xml = (REPO / 'package.xml').read_text()
    assert '<license>Apache-2.0</license>' in xml
    assert (REPO / 'LICENSE').read_text().startswith('Apache License')


def test_copyright_headers():
    # ament_copyright has no wheel here: the same rule, every Python source names its copyright
    # holder and licence in its first lines
    files = tree_files('*.py')
    assert files
    missing = [f for f in files if 'Copyright' not in ''.join((REPO / f).read_text().splitlines(True)[:3])
               or 'SPDX-License-Identifier: Apache-2.0' not in ''.join((REPO / f).read_text().splitlines(True)[:4])]
    assert not missing, missing


def test_every_docs_path_named_exists():
    # "See docs/node.md" named a page that did not exist: every docs/... path named in the
    # code, the scripts, the README or the docs themselves must be a file of the repository
    import re
    files = tree_files()
    files += [str(p.relative_to(REPO)) for p in (REPO / 'docs').glob('*.md')]
    named = {}
    for f in set(files):
        if not f.endswith(('.py', '.md', '.sh', '.yaml', '.c', '.txt', '.cfg', '.xml')) and '/run' not in f:
            continue
        text = (REPO / f).read_text(errors='replace')
        for m in re.finditer(r'(?<![\w/.])docs/[A-Za-z0-9_./-]*[A-Za-z0-9_]', text):
            named.setdefault(m.group(0), f)
    assert named, 'no docs/ paths found at all'
    missing = {p: f for p, f in named.items() if not (REPO / p).exists()}
    assert not missing, missing
