# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The cases of a suite on an existing Dask distributed cluster (``--scheduler``).

Each case is one task running ``case.run_guarded`` on a worker, the function the local pool
runs, so the results are the same bit for bit. Bags are read by path where the workers run:
a filesystem the workers share. A worker that dies mid-case makes the scheduler run the case
again on another worker (Dask's ``allowed-failures``); the suite completes while one worker
is left.
"""
import uuid

__all__ = ['run_on_cluster']


def _task(case):
    # Dask starts its workers as daemonic processes, and multiprocessing refuses children to
    # those; the case's process is a forkserver child that the task waits on and reaps itself
    import multiprocessing

    from .case import run_guarded
    proc = multiprocessing.current_process()
    was = proc._config.get('daemon')
    proc._config['daemon'] = False
    try:
        return run_guarded(case)
    finally:
        proc._config['daemon'] = was


def run_on_cluster(cases, address, progress=None, timeout=30.0):
    """Results in ``cases`` order; ToolError when the scheduler cannot be reached."""
    from ..errors import ToolError
    try:
        from distributed import as_completed, Client
    except ImportError:
        raise ToolError('--scheduler needs dask.distributed: pip install "distributed"') from None
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ToolError(f'--scheduler {address}: {type(exc).__name__}: {exc}') from None
    try:
        run = uuid.uuid4().hex[:8]
        futs = [client.submit(_task, c, key=f'frames-kin-case-{run}-{k}-{c["name"]}', pure=False)
                for k, c in enumerate(cases)]
        index = {f.key: k for k, f in enumerate(futs)}
        out = [None] * len(cases)
        # with_results: each result comes with its future (fetched in the background), not by
        # a round trip per case after it is done
        done = as_completed(futs, with_results=True, raise_errors=False, loop=client.loop)
        for f, res in done:
            k = index[f.key]
            if f.status != 'finished':
                # failed on every worker that tried it (Dask then gives (type, exception,
                # traceback)) or cancelled (the exception itself)
                exc = res[1] if isinstance(res, tuple) else res
                res = {'name': cases[k]['name'], 'status': 'error', 'figures': {},
                       'message': f'on the cluster: {type(exc).__name__}: {exc}'}
            out[k] = res
            if progress is not None:
                progress(res)
        return out
    finally:
        client.close()
