"""``serve --host``: loopback is quiet; anything else warns that the sandbox is reachable from the network."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from ispace_viz.commands.serve import serve_urls
from tests.conftest import ROOT


def test_loopback_is_quiet_and_other_hosts_warn():
    assert serve_urls("127.0.0.1", 8080) == (["http://127.0.0.1:8080"], None)
    assert serve_urls("localhost", 8080) == (["http://127.0.0.1:8080"], None)
    assert serve_urls("::1", 8080) == (["http://[::1]:8080"], None)
    urls, warning = serve_urls("0.0.0.0", 8081)
    assert urls[0] == "http://127.0.0.1:8081" and all(u.endswith(":8081") for u in urls)
    assert "reachable from the network on every interface" in warning and "port 8081" in warning
    urls, warning = serve_urls("192.168.1.7", 8080)
    assert urls == ["http://192.168.1.7:8080"] and "reachable from the network at 192.168.1.7" in warning


@pytest.mark.slow
def test_serve_on_every_interface_prints_the_warning():
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "--host", "0.0.0.0", "--port", "0", "--paused"],
                            cwd=str(ROOT), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        end = time.time() + 60
        while time.time() < end and "ispace-viz sandbox:" not in line:
            line = proc.stdout.readline()
        assert "ispace-viz sandbox: http://127.0.0.1:" in line
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "warning: the sandbox is reachable from the network on every interface (--host 0.0.0.0)" in err
    assert "Traceback" not in err
