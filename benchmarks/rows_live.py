"""Rows on what a user waits for: ``ispace-viz`` start-up and the live loop's headroom.

(The walkers rows — one step with 1 / 5 / 20 walkers — belong here once issue 10 has landed;
there is no walkers code yet, so there is no row: see docs/bench.md.)
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

from benchmarks.harness import Row, Stat, not_available
from benchmarks.rows_app import _free_port, _missing
from benchmarks.scenes import ROOT

#: Start-up limit, s: the wait for a local tool's page (a notebook, a viser example) that does not
#: make a user switch away; the floor (Python + viser's own start) is measured in the same run.
STARTUP_LIMIT_S = 3.0


def _seconds_to_url(cmd: list[str], timeout_s: float = 120.0) -> float | None:
    """Wall seconds from spawning cmd to its first stdout line with the sandbox URL (None: never)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env,
                            cwd=str(ROOT))
    try:
        deadline = t0 + timeout_s
        for line in proc.stdout:
            if "http://" in line and "sandbox" in line:
                return time.perf_counter() - t0
            if time.perf_counter() > deadline:
                break
        return None
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


_FLOOR = (
    "import sys, viser\n"
    "s = viser.ViserServer(host='127.0.0.1', port=int(sys.argv[1]), verbose=False)\n"
    "print(f'floor sandbox: http://127.0.0.1:{s.get_port()}', flush=True)\n"
    "s.stop()\n"
)


def row_startup(quick: bool) -> Row:
    """``ispace-viz serve SCENE`` from process start to the printed URL (wall clock, a subprocess)."""
    row = Row("ispace-viz start-up to the URL line", "ispace-viz serve scenes/cluttered_room.toml",
              f"limit {STARTUP_LIMIT_S:g} s", f"≤ {STARTUP_LIMIT_S:g} s")
    reason = _missing("ispace_viz.commands.serve", "issue 3, branch app")
    if reason:
        return not_available(row, reason)
    ours, floor = [], []
    for _ in range(2 if quick else 5):  # interleaved: the floor and ours see the same load
        t = _seconds_to_url([sys.executable, "-c", _FLOOR, str(_free_port())])
        if t is not None:
            floor.append(t)
        t = _seconds_to_url([sys.executable, "-m", "ispace_viz", "serve", str(ROOT / "scenes" / "cluttered_room.toml"),
                             "--port", str(_free_port())])
        if t is None:
            return not_available(row, "serve did not print its URL within 120 s")
        ours.append(t)
    row.ours_stat = Stat.of(ours)
    row.ours_stat.clock = "wall"
    row.baseline_stat = Stat(STARTUP_LIMIT_S, STARTUP_LIMIT_S, STARTUP_LIMIT_S, 1)
    row.met = bool(row.ours_stat.median <= STARTUP_LIMIT_S)
    fl = Stat.of(floor) if floor else None
    row.detail = ("wall clock, process start → URL line; floor (python + import viser + ViserServer) "
                  + (f"{fl.median:.2f} s" if fl else "not measured") + "; ratio = limit / ours")
    row.extra = {"floor_s": fl.median if fl else None}
    return row


ROWS = [row_startup]
for _fn, _name, _goal in [(row_startup, "ispace-viz start-up to the URL line", f"≤ {STARTUP_LIMIT_S:g} s")]:
    _fn.row_name, _fn.row_goal = _name, _goal
