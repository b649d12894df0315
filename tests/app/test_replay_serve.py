"""``ispace-viz serve --replay DIR`` as a user runs it."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from ispace_viz.learn.storage import save_result
from tests.app.replay_fixtures import learned
from tests.conftest import ROOT, run_cli

#: The slow tier (tests/conftest.py): `ispace-viz serve --replay` in a subprocess.
pytestmark = pytest.mark.slow


def test_serve_replay_with_a_corrupt_folder_is_one_line_and_exit_2(tmp_path):
    d = tmp_path / "replay"
    save_result(learned(), d)
    (d / "summary.json").write_text("{not json", encoding="utf-8")
    r = run_cli("serve", "--replay", str(d), "--port", "0", timeout=60)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {d}/summary.json: "), r.stderr
    assert "ispace-viz sandbox" not in r.stdout  # no server was started
    shutil.rmtree(d)
    r = run_cli("serve", "--replay", str(d), "--port", "0", timeout=60)
    assert r.returncode == 2 and r.stderr.strip() == f"error: {d}: not a folder"


def test_serve_replay_opens_the_replay_on_its_own_scene_and_stops_on_ctrl_c(tmp_path):
    d = tmp_path / "fig8"
    save_result(learned(), d)
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "serve", "--replay", str(d), "--port", "0"],
                            cwd=str(ROOT), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        end = time.time() + 60
        while time.time() < end and not any(line.startswith("ispace-viz sandbox:") for line in lines):
            lines.append(proc.stdout.readline())
        out = "".join(lines)
        assert f"replay: {d} (scene 'two_ellipses_passage')" in out
        assert "ispace-viz sandbox: http://127.0.0.1:" in out and "'two_ellipses_passage'" in out
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "stopped" in rest and "Traceback" not in err
