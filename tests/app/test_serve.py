"""``ispace-viz serve`` as a user runs it: prints the URL, names a busy port, stops on Ctrl-C."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT, run_cli

#: The slow tier (tests/conftest.py): `ispace-viz serve` in a subprocess.
pytestmark = pytest.mark.slow


def test_serve_help_and_bad_scene():
    r = run_cli("serve", "--help", timeout=60)
    assert r.returncode == 0 and "--port" in r.stdout and "--host" in r.stdout
    r = run_cli("serve", "scenes/nope.toml", "--port", "0", timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1] == "error: scenes/nope.toml: no such file"


def test_serve_reports_busy_port_and_stops_on_ctrl_c():
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    port = busy.getsockname()[1]
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "--port", str(port)], cwd=str(ROOT), env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        end = time.time() + 30
        while time.time() < end and "ispace-viz sandbox:" not in line:
            line = proc.stdout.readline()
        assert "ispace-viz sandbox: http://127.0.0.1:" in line and "two_ellipses_passage" in line
        used = int(line.split("http://127.0.0.1:")[1].split()[0])
        assert used != port
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        busy.close()
    assert proc.returncode == 0, err
    assert f"port {port} is taken; serving on port {used} instead" in err
    assert "stopped" in out
    assert "Traceback" not in err
