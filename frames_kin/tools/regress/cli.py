# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-regress: run a suite of frames-kin-replay cases, in parallel or on a Dask cluster.

Each case runs in its own process (crash, hang and bad input stay in their case) and reports
passed, failed (outside the tolerance, with the figures) or error. Exit codes: 0 all passed,
1 any case failed or erred, 2 the suite file or an option cannot be used. Output files
(--junit, --json, --report) appear whole or not at all. The suite format: tools/regress/suite.py and
the README.
"""
import argparse
import concurrent.futures
import os
import pathlib
import shutil
import sys
import tempfile
import time

from . import reports
from .case import run_guarded
from .suite import load_suite, SuiteError
from ..errors import ToolError
from ... import __version__

EPILOG = """examples:
  frames-kin-regress suite.yaml --junit results.xml --json results.json --report report/
  frames-kin-regress suite.yaml --record-references refs/
  frames-kin-regress suite.yaml --scheduler tcp://127.0.0.1:8786
"""


def _cpus():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def parser():
    """The command line."""
    ap = argparse.ArgumentParser(prog='frames-kin-regress', description=__doc__.split('\n\n')[0], epilog=EPILOG,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('suite', help='suite YAML (cases of frames-kin-replay options; paths relative to it)')
    ap.add_argument('--junit', metavar='FILE.xml', help='JUnit XML report (one testcase per case)')
    ap.add_argument('--json', metavar='FILE', help='JSON results (statuses, messages, figures)')
    ap.add_argument('--report', metavar='DIR', help='a PNG per comparing case and index.html (replaced whole)')
    ap.add_argument('--record-references', metavar='DIR', help="(re)write each case's output bag as DIR/<name> "
                    '(truth cases too: docs/regress.md) and say which changed and by how much, instead of comparing')
    ap.add_argument('--workers', type=int, default=_cpus(), help='local case processes at once (default: the '
                    'CPUs this process may use, %(default)s)')
    ap.add_argument('--scheduler', metavar='tcp://HOST:PORT', help='run the cases on this Dask cluster')
    ap.add_argument('--quiet', action='store_true', help='no progress bar')
    ap.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    return ap


def main(argv=None):
    """Entry point; returns the exit code."""
    args = parser().parse_args(argv)
    try:
        return regress(args)
    except (SuiteError, ToolError) as exc:
        print(f'frames-kin-regress: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('frames-kin-regress: interrupted; no report written', file=sys.stderr)
        return 2


class Bar:
    """A progress bar across cases on a TTY; silent otherwise."""

    def __init__(self, total, quiet):
        """``total`` cases."""
        self.total, self.done, self.on = total, 0, not quiet and sys.stderr.isatty()

    def __call__(self, res):
        """One case finished."""
        self.done += 1
        if self.on:
            f = self.done / self.total
            sys.stderr.write(f'\rcases [{"#" * int(30 * f):30s}] {self.done}/{self.total} {res["name"][:30]:30s}')
            if self.done == self.total:
                sys.stderr.write('\n')
            sys.stderr.flush()


def _check_outputs(args):
    for opt in ('junit', 'json'):
        p = getattr(args, opt)
        if p and not pathlib.Path(p).resolve().parent.is_dir():
            raise ToolError(f'--{opt} {p}: the folder does not exist')
    for opt in ('report', 'record_references'):
        p = getattr(args, opt)
        if p and not pathlib.Path(p).resolve().parent.is_dir():
            raise ToolError(f'--{opt.replace("_", "-")} {p}: its parent folder does not exist')
    if args.workers < 1:
        raise ToolError('--workers must be >= 1')


def _strip(argv, drop_with_value, drop_flags=()):
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a in drop_with_value:
            skip = True
        elif a not in drop_flags:
            out.append(a)
    return out


def run_cases(cases, args):
    """Results in suite order, locally or on the cluster."""
    bar = Bar(len(cases), args.quiet)
    if args.scheduler:
        from .dask_runner import run_on_cluster
        return run_on_cluster(cases, args.scheduler, bar)
    out = [None] * len(cases)
    with concurrent.futures.ThreadPoolExecutor(max_workers=min(args.workers, len(cases))) as ex:
        futs = {ex.submit(run_guarded, c): k for k, c in enumerate(cases)}
        for f in concurrent.futures.as_completed(futs):
            out[futs[f]] = f.result()
            bar(out[futs[f]])
    return out


def regress(args):
    """Do the work of ``main``."""
    _check_outputs(args)
    suite = pathlib.Path(args.suite)
    cases = load_suite(suite)
    name = suite.stem
    work = None
    plots = {}
    dicts = [c.as_dict() for c in cases]
    if args.record_references:
        parent = pathlib.Path(args.record_references).resolve().parent
        work = pathlib.Path(tempfile.mkdtemp(prefix='.refs-', dir=parent))
        for d in dicts:
            # the case's own output as it runs: the truth options that shape it (the start from
            # the truth) stay, the comparison goes (docs/regress.md, "References")
            d['argv'] = _strip(d['argv'], ('--compare', '--tolerance-deg', '--at', '--plot', '--output'),
                               ('--estimate-time-offset',))
            d['argv'] += ['--output', str(work / d['name'])]
    elif args.report:
        work = pathlib.Path(tempfile.mkdtemp(prefix='.report-', dir=pathlib.Path(args.report).resolve().parent))
        for d in dicts:
            if '--compare' in d['argv'] or '--truth-topic' in d['argv']:
                d['argv'] = _strip(d['argv'], ('--plot',)) + ['--plot', str(work / f'{d["name"]}.png')]
                plots[d['name']] = f'{d["name"]}.png'
    t0 = time.monotonic()
    try:
        results = run_cases(dicts, args)
        if args.record_references:
            return _finish_references(args, results, work)
        for r in results:
            if r['name'] in plots and not (work / plots[r['name']]).exists():
                del plots[r['name']]
        if args.junit:
            reports.atomic_write(args.junit, reports.junit_xml(name, results))
        if args.json:
            reports.atomic_write(args.json, reports.results_json(name, results))
        if args.report:
            reports.write_index(work, name, results, plots)
            _replace_dir(work, pathlib.Path(args.report))
            work = None
    finally:
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
    n_pass = sum(r['status'] == 'passed' for r in results)
    for r in results:
        print(f'{r["status"].upper():7s} {r["name"]}: {r["message"].splitlines()[0] if r["message"] else ""}')
    print(f'frames-kin-regress: {len(results)} cases, {n_pass} passed, '
          f'{sum(r["status"] == "failed" for r in results)} failed, {sum(r["status"] == "error" for r in results)} '
          f'errors in {time.monotonic() - t0:.1f} s')
    return 0 if n_pass == len(results) else 1


def _replace_dir(new, target):
    old = None
    if target.exists():
        old = target.with_name(f'.{target.name}.old-{os.getpid()}')
        target.rename(old)
    new.rename(target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _finish_references(args, results, work):
    """Move the new reference bags into place; say which changed and by how much."""
    from .. import bagio, compare
    dest = pathlib.Path(args.record_references)
    dest.mkdir(exist_ok=True)
    rc = 0
    for r in results:
        if r['status'] == 'error':
            print(f'ERROR   {r["name"]}: {r["message"].splitlines()[0]} (reference not written)')
            rc = 1
            continue
        new, old = work / r['name'], dest / r['name']
        if old.exists():
            with bagio.open_reader(new) as a, bagio.open_reader(old) as b:
                ta, qa, _ = bagio.read_orientations(a, '/attitude/pose')
                tb, qb, _ = bagio.read_orientations(b, '/attitude/pose')
            ia, ib = compare.match(ta, tb)
            same = len(ia) == len(ta) == len(tb)
            diff = float(compare.errors_deg(qa[ia], qb[ib]).max()) if len(ia) else float('inf')
            what = ('unchanged' if same and diff == 0.0 else
                    f'changed: max {diff:.6g} deg' + ('' if same else f', {len(ta)} vs {len(tb)} samples'))
            shutil.rmtree(old)
        else:
            what = 'new'
        new.rename(old)
        print(f'RECORDED {r["name"]}: {what}')
    shutil.rmtree(work, ignore_errors=True)
    print(f'frames-kin-regress: references in {dest}')
    return rc


if __name__ == '__main__':
    sys.exit(main())
