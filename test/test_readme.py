# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The README's commands, run as written in fresh shells after the set-up. Every fenced block
says whether it runs here (``<!-- readme-test: run -->``) or why not
(``<!-- readme-test: skip (reason) -->``); a block without a marker fails this test."""
import os
import re
import subprocess

import pytest

from support.env import domain_id, REPO, require_data, require_ros

# the blocks write under out/ in the repository as a user's shell would: one worker runs them all
pytestmark = pytest.mark.xdist_group('readme')

FENCE = re.compile(r'(?:<!-- readme-test: (run|skip \(([^)]*)\)) -->\n)?```(bash|python)\n(.*?)```', re.S)
#: The README's first block: the two commands a newcomer needs. The second is this suite.
FIRST = ['bash scripts/demo.sh', 'bash scripts/test.sh']


def blocks():
    text = (REPO / 'README.md').read_text()
    return [(m.group(1), m.group(2), m.group(3), m.group(4), text[:m.start()].count('\n') + 1)
            for m in FENCE.finditer(text)]


def fresh_env():
    """A new shell's environment: no venv, no install space, no PYTHONPATH; DDS on loopback."""
    env = {k: os.environ[k] for k in ('HOME', 'LANG', 'TERM', 'CI') if k in os.environ}
    env['PATH'] = '/usr/local/bin:/usr/bin:/bin'
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(domain_id(100, 100))       # apart from the session's and the other worker's
    return env


def run_bash(script, timeout=600):
    return subprocess.run(['bash', '-e', '-o', 'pipefail', '-c', script], cwd=REPO, env=fresh_env(),
                          capture_output=True, text=True, timeout=timeout)


def test_every_block_is_marked_and_the_first_is_the_newcomers_two_commands():
    found = blocks()
    assert len(found) >= 5
    first = found[0]
    lines = [ln.split('#')[0].strip() for ln in first[3].strip().splitlines()]
    assert first[0] is None and lines == FIRST, first
    for marker, reason, lang, body, line in found[1:]:
        assert marker is not None, f'README line {line}: a {lang} block without a readme-test marker'
        if marker.startswith('skip'):
            assert reason and len(reason) > 10, f'README line {line}: skip needs a reason'


def test_ci_runs_the_readme_test_command():
    ci = (REPO / '.ci' / 'run').read_text()
    assert FIRST[1] in ci


def test_first_block_demo_runs_as_written():
    require_ros()
    r = run_bash(FIRST[0], timeout=900)
    assert r.returncode == 0 and 'demo: OK' in r.stdout, r.stdout[-3000:] + r.stderr[-3000:]


@pytest.mark.parametrize('line', [b[4] for b in blocks()[1:] if b[0] == 'run'])
def test_block_runs_as_written(line):
    require_ros()
    marker, reason, lang, body, _ = next(b for b in blocks() if b[4] == line)
    if lang == 'bash':
        r = run_bash(body)
    else:
        r = run_bash(". scripts/env.sh\npython - <<'__README__'\n" + body + '__README__\n')
    assert r.returncode == 0, f'README line {line}:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}'
    assert 'Traceback' not in r.stderr, r.stderr[-3000:]


def readme_suite():
    """The example suite file of the README's "Regression suites" section."""
    text = (REPO / 'README.md').read_text()
    return re.search(r'```yaml\n(.*?)```', text[text.index('## Regression suites'):], re.S).group(1)


def test_the_example_suite_passes_as_written(tmp_path, capsys):
    # its files laid out as it names them: the installed params, bags/<scenario> simulated,
    # data/<name> the shared recording of that name; references recorded, then the run
    import shutil

    import yaml

    from frames_kin.tools.regress import main as regress
    from frames_kin.tools.simulate import main as simulate
    data = require_data()
    text = readme_suite()
    suite = yaml.safe_load(text)
    shutil.copy(REPO / 'config' / 'params.yaml', tmp_path / suite['defaults']['params'])
    for c in suite['cases']:
        folder, name = c['bag'].split('/')
        (tmp_path / folder).mkdir(exist_ok=True)
        if folder == 'bags':
            assert simulate([name, '-o', str(tmp_path / c['bag'])]) == 0
        else:
            (tmp_path / c['bag']).symlink_to(next(data.glob(f'{name}_*')))
    (tmp_path / 'suite.yaml').write_text(text)
    assert regress([str(tmp_path / 'suite.yaml'), '--record-references', str(tmp_path / suite['references']),
                    '--quiet']) == 0, capsys.readouterr().out
    capsys.readouterr()
    assert regress([str(tmp_path / 'suite.yaml'), '--quiet']) == 0, capsys.readouterr().out
