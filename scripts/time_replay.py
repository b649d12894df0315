"""Print Learn-in-the-GUI timings and the Timeline step cost for each given scene (JSON lines).

Usage: ``python scripts/time_replay.py [SCENE.toml ...]`` (default: the default scene). Each scene
opens a real sandbox (loop running, time scale 1), presses Learn through the GUI handle with the
panel's default settings, waits, then times 200 Timeline steps across the replay.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ispace_viz.app.serve.factory import build_app  # noqa: E402
from ispace_viz.jsonout import dumps  # noqa: E402


def measure(scene_path: str) -> dict:
    app = build_app(scene_path, port=0, test_mode=True)
    ctrl = app.replay
    try:
        app.start()
        app.live.resume()
        t_live, t0 = app.live.state.sim.t, time.perf_counter()
        ctrl.learn.learn_button.value = True
        ctrl.learn.job.wait(600)
        wall = time.perf_counter() - t0
        live_advanced = app.live.state.sim.t - t_live
        if ctrl.runs is None:
            return {"scene": scene_path, "error": ctrl.learn.status.content}
        ts = np.linspace(0.0, ctrl.runs.duration_s, 200)
        t1 = time.perf_counter()
        for t in ts:
            ctrl.timeline.value = float(t)
        step_ms = (time.perf_counter() - t1) / len(ts) * 1e3
        cfg = ctrl.result.config
        return {"scene": ctrl.runs.scene.name, "starts": cfg.starts, "Z": cfg.Z, "J": cfg.J,
                "learn_wall_s": wall, "learner_timings_s": ctrl.learn.last_timings,
                "live_sim_s_during_learn": live_advanced, "timeline_step_ms": step_ms,
                "replay_s": ctrl.runs.duration_s}
    finally:
        ctrl.stop()
        app.stop()
        app.server.stop()


if __name__ == "__main__":
    for p in sys.argv[1:] or [str(ROOT / "scenes" / "two_ellipses_passage.toml")]:
        print(dumps(measure(p)), flush=True)
