# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""One regression case, run where a worker is: ``run_guarded(case)`` runs ``frames-kin-replay``
with the case's options in a case process of the calling thread (kept for the next case; a
new one after a hang, which is stopped at ``timeout_s``, or a crash). The local pool and the Dask workers call the
same function, so a case's result depends only on its inputs.

A result is a dict: ``name``, ``status`` (``passed``, ``failed`` outside the tolerance,
``error`` for bad input, a crash or a timeout), ``message`` and ``figures`` (``max_deg``,
``rms_deg``, ``samples``, ``at`` {s: deg}, ``attitudes``, ``counts``), plus ``time_s``.
"""
import contextlib
import io
import multiprocessing
import os
import threading
import time
import traceback

__all__ = ['run_case', 'run_guarded']

_CTX = None


def _context():
    global _CTX
    if _CTX is None:
        _CTX = multiprocessing.get_context('forkserver')
        # everything a case imports, once in the forkserver: each case process (a new one per
        # pool thread and run) starts warm instead of importing 0.18 s of it on its first case
        _CTX.set_forkserver_preload(['frames_kin.tools.regress.case', 'frames_kin.tools.replay',
                                     'frames_kin.tools.pipeline', 'frames_kin.tools.compare',
                                     'frames_kin.tools.fastmcap', 'frames_kin.core.yamlio', 'numpy',
                                     'rosbags.highlevel', 'rosbags.typesys.stores.ros2_jazzy',
                                     'ament_index_python.packages'])
        _start_forkserver()
    return _CTX


def _start_forkserver():
    # Dask's nanny starts its workers with MALLOC_TRIM_THRESHOLD_=65536 so that they hand memory
    # back; a case allocates and frees its bag buffers throughout, and with that setting it
    # faults them in again each time (a case took 0.24 s instead of 0.175 s). The case
    # processes, children of the forkserver, get glibc's default; the caller's environment is
    # left as it was.
    from multiprocessing import forkserver
    saved = os.environ.pop('MALLOC_TRIM_THRESHOLD_', None)
    try:
        forkserver.ensure_running()
    finally:
        if saved is not None:
            os.environ['MALLOC_TRIM_THRESHOLD_'] = saved


def run_case(case):
    """The case in this process: the result dict (never raises)."""
    from ..errors import ToolError
    from ..replay import parse, replay
    out = io.StringIO()
    res = {'name': case['name'], 'status': 'error', 'message': '', 'figures': {}}
    try:
        args = parse(case['argv'])
    except ToolError as exc:
        res['message'] = str(exc)
        return res
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            r = replay(args)
    except ToolError as exc:
        res['message'] = str(exc)
        return res
    except Exception as exc:                                   # a crash is this case's error only
        res['message'] = f'{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=8)}'
        return res
    s = r.summary or {}
    res['figures'] = {'max_deg': s.get('max_deg'), 'rms_deg': s.get('rms_deg'), 'samples': s.get('samples'),
                      'at': {f'{a:g}': e for a, (_, e) in s.get('at', {}).items()},
                      'attitudes': r.attitudes, 'counts': r.counts}
    if s.get('compared'):
        res['figures']['compared'] = s['compared']     # inclination only under correction gravity
    what = ' (inclination)' if s.get('compared') == 'inclination' else ''
    tol = None if args.tolerance_deg is None else f'{args.tolerance_deg:g}'
    if r.rc == 0:
        res['status'] = 'passed'
        res['message'] = (f'max {s["max_deg"]:.6g} deg{what} within {tol} deg' if tol and s else 'done')
    else:
        res['status'] = 'failed'
        res['message'] = f'max {s.get("max_deg", float("nan")):.6g} deg{what} outside the tolerance {tol} deg ' \
                         f'(RMS {s.get("rms_deg", float("nan")):.6g} deg, {s.get("samples")} samples against ' \
                         f'{r.label})'
    return res


def _serve(conn):
    # a case process: runs cases until its pipe closes (one per pool thread or Dask thread)
    try:
        while True:
            try:
                case = conn.recv()
            except EOFError:
                return
            conn.send(run_case(case))
    finally:
        conn.close()


class _Worker:
    """A persistent case process; replaced when a case hangs or kills it."""

    def __init__(self):
        ctx = _context()
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve, args=(child,), daemon=True)
        self.proc.start()
        child.close()

    def run(self, case):
        """The case's result, or None after a timeout or a death (the process is then gone)."""
        try:
            self.conn.send(case)
            if self.conn.poll(case['timeout_s']):
                return self.conn.recv()
            self.stop()
            return 'timeout'
        except (EOFError, OSError, BrokenPipeError):
            self.stop()
            return None

    def stop(self):
        """End the process (killed: it may be stuck in a case)."""
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(5.0)
        self.conn.close()


_LOCAL = threading.local()


def run_guarded(case):
    """``run_case`` in this thread's case process, stopped after ``case['timeout_s']``; adds
    ``time_s``. A hang or a crash costs that case only: the next one gets a new process."""
    t0 = time.monotonic()
    w = getattr(_LOCAL, 'worker', None)
    if w is None or not w.proc.is_alive():
        w = _LOCAL.worker = _Worker()
    res = w.run(case)
    if res is None or res == 'timeout':
        code = w.proc.exitcode
        _LOCAL.worker = None
        msg = (f'timed out after {case["timeout_s"]:g} s (stopped)' if res == 'timeout' else
               f'the case process died (exit code {code})')
        res = {'name': case['name'], 'status': 'error', 'figures': {}, 'message': msg}
    res['time_s'] = time.monotonic() - t0
    return res
