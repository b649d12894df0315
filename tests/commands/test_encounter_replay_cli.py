"""``ispace-viz encounter SCENE --replay-out DIR [--trial K]``: the folder the replay view loads."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ispace_viz.app.replay.folders import load_replay
from ispace_viz.learn.encounter import EncounterConfig, make_trials
from ispace_viz.learn.encounter_replay import EncounterReplay
from ispace_viz.scene import load_scene
from tests.conftest import run_cli, scene_path

#: The slow tier (tests/conftest.py): `ispace-viz encounter --replay-out` / `serve --replay` in a subprocess.
pytestmark = pytest.mark.slow

SCENE = str(scene_path("fig4_two_walkers"))


def test_replay_out_of_a_trial_writes_a_loadable_folder(tmp_path):
    out = tmp_path / "enc"
    r = run_cli("encounter", SCENE, "--replay-out", f"  {out}  ", "--trial", "1", "--trials", "5", "--seed", "3",
                "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["trial"] == 1 and summary["seed"] == 3 and summary["replay_out"] == str(out)
    assert set(summary["lanes"]) == {"scene", "none", "default", "habit"}
    rep = load_replay(out)
    assert isinstance(rep, EncounterReplay) and list(rep.lanes) == ["none", "default", "habit"]
    # the recorded situation is trial 1 of `encounter --trials 5 --seed 3`
    trials = make_trials(load_scene(SCENE).scene, EncounterConfig(trials=5, seed=3))
    assert np.allclose(rep.scene.robot.start, trials.starts[1, :2])
    assert np.allclose(rep.lanes["habit"].pos[0, 0], trials.walkers[1].start)
    for mode, lane in rep.lanes.items():
        assert summary["lanes"][mode]["collision"] == lane.summary["collision"]


def test_replay_out_bad_input_is_one_line_exit_2(tmp_path):
    r = run_cli("encounter", SCENE, "--replay-out", str(tmp_path / "x"), "--trial", "5", "--trials", "5")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--trial" in r.stderr
    r = run_cli("encounter", SCENE, "--trial", "0")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--replay-out" in r.stderr
    f = tmp_path / "file"
    f.write_text("keep me")
    r = run_cli("encounter", SCENE, "--replay-out", str(f))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "not a folder" in r.stderr
    assert f.read_text() == "keep me"
    r = run_cli("encounter", SCENE, "--replay-out", "   ")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--replay-out" in r.stderr
    assert not (tmp_path / "x").exists()


def test_serve_replay_opens_an_encounter_folder_and_refuses_a_damaged_one(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from ispace_viz.learn.encounter_replay import record_encounter
    from ispace_viz.learn.encounter_storage import save_encounter
    from tests.conftest import ROOT

    d = tmp_path / "enc"
    save_encounter(record_encounter(load_scene(SCENE).scene, modes=("none", "default")), d)
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "serve", "--replay", str(d), "--port", "0"],
                            cwd=str(ROOT), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        while len(lines) < 40 and not any(line.startswith("ispace-viz sandbox:") for line in lines):
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
        assert f"replay: {d} (scene 'fig4_two_walkers')" in "".join(lines), "".join(lines)
        time.sleep(0.5)  # as test_replay_serve: the server's Ctrl-C handler is in place after its line
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0 and "Traceback" not in err, err
    (d / "walkers.npz").write_bytes(b"PK\x03\x04 broken")
    r = run_cli("serve", "--replay", str(d), "--port", "0", timeout=60)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith(f"error: {d}/walkers.npz: corrupt"), r.stderr
