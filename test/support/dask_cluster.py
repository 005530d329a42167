# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""A Dask cluster on loopback for the regression-suite test and benchmark."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time


class Cluster:
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1 (no dashboards)."""

    def __init__(self, tmp):
        self.file = tmp / 'scheduler.json'
        dask = str(pathlib.Path(sys.executable).with_name('dask'))
        common = ['--no-dashboard']
        env = dict(os.environ)
        self.sched = subprocess.Popen([dask, 'scheduler', '--host', '127.0.0.1', '--port', '0', '--scheduler-file',
                                       str(self.file), *common], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                      env=env)
        t_end = time.monotonic() + 60
        while not self.file.exists() and time.monotonic() < t_end:
            time.sleep(0.1)
        assert self.file.exists(), 'the dask scheduler did not start'
        self.address = json.loads(self.file.read_text())['address']
        assert self.address.startswith('tcp://127.0.0.1:')
        self.workers = [subprocess.Popen([dask, 'worker', '--scheduler-file', str(self.file), '--host', '127.0.0.1',
                                          '--nworkers', '1', '--nthreads', '1', *common],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
                        for _ in range(2)]
        from distributed import Client
        with Client(self.address, timeout=60) as c:
            c.wait_for_workers(2, timeout=60)

    def kill_a_busy_worker(self, timeout=60.0):
        """SIGKILL the first worker seen running a case; its address."""
        from distributed import Client
        with Client(self.address, timeout=30) as c:
            pids = c.run(os.getpid)
            t_end = time.monotonic() + timeout
            while time.monotonic() < t_end:
                busy = [a for a, tasks in c.processing().items() if tasks and a in pids]
                if busy:
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    return busy[0]
                time.sleep(0.01)
        raise AssertionError('no worker was seen running a case')

    def close(self):
        """End the workers and the scheduler (SIGTERM, then SIGKILL after 20 s)."""
        for p in self.workers + [self.sched]:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.workers + [self.sched]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
