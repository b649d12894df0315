"""A real Dask cluster for tests: ``dask scheduler`` and ``dask worker`` processes on 127.0.0.1.

Random free ports, workers without a nanny (so killing one really loses it), every process
stopped afterwards (SIGTERM, then SIGKILL after a timeout) and reaped.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from tests.conftest import ROOT, poll_until

STOP_TIMEOUT_S = 15.0


@dataclass
class ExternalCluster:
    address: str
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen]

    @property
    def processes(self) -> list[subprocess.Popen]:
        return [self.scheduler, *self.workers]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


def stop(procs: list[subprocess.Popen]) -> None:
    """Stop each process in turn (SIGINT, as Ctrl-C; SIGKILL after a timeout); all are reaped."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=STOP_TIMEOUT_S)


@contextmanager
def external_cluster(n_workers: int = 2) -> Iterator[ExternalCluster]:
    """Start a scheduler and n single-threaded workers of this checkout; stop them on exit."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen] = []
    with tempfile.TemporaryFile("w+") as log:
        def spawn(*args: str) -> subprocess.Popen:
            p = subprocess.Popen([sys.executable, "-m", "dask", *args], env=env, cwd=str(ROOT),
                                 stdin=subprocess.DEVNULL, stdout=log, stderr=log)
            procs.append(p)
            return p

        try:
            sched = spawn("scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard")
            if not poll_until(lambda: _listening(port) or sched.poll() is not None, 60) or sched.poll() is not None:
                raise RuntimeError("dask scheduler did not start")
            workers = [spawn("worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny",
                             "--no-dashboard", "--name", f"test-worker-{i}", "--death-timeout", "60")
                       for i in range(n_workers)]
            from distributed import Client

            with Client(address, timeout=30) as c:
                c.wait_for_workers(n_workers, timeout=60)
            yield ExternalCluster(address, sched, workers)
        except BaseException:
            log.seek(0)
            sys.stderr.write(log.read()[-4000:])
            raise
        finally:
            stop(procs[::-1])
