"""The Map row: **Map outcomes** on the default scene (12 × 12 cells × 4 headings) in the GUI.

The GUI's own path, wall clock, as a user waits for it: a real ``ispace-viz serve`` subprocess
(default scene), one raw websocket client (:mod:`tests.support.ws_client`) that presses
**Map outcomes** in the Map folder and times the press until the folder's status line shows the
finished map ("N starts: X% reached, …"). The first press is reported on its own (it may load the
compiled kernels); the later presses are interleaved with the headless baseline, the same sweep
(:func:`ispace_viz.app.lab.outcome_map.map_outcomes`) in this process: ratio = headless / GUI.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time

from benchmarks.classroom_clients import settle
from benchmarks.harness import Row, Stat, not_available
from benchmarks.rows_app import _free_port, _url_line, stop_process
from benchmarks.scenes import ROOT

#: Issue 23: Map outcomes 12×12×4 on the default scene within a second, in the GUI and headless.
LIMIT_S = 1.0
NAME = "Map outcomes 12×12×4, default scene, in the GUI"


def _status_uuid(client) -> str:
    with client.lock:
        folders = {u for u, c in client.gui.items()
                   if c["type"] == "GuiFolderMessage" and c["props"].get("label") == "Map"}
        for u, c in client.gui.items():
            if c["type"] == "GuiMarkdownMessage" and c.get("container_uuid") in folders \
                    and "Map outcomes" in c["props"].get("_markdown", ""):
                return u
    raise KeyError("no status line in the Map folder")


def _press_map(client, status: str, timeout_s: float) -> float | None:
    """Press Map outcomes; the wall seconds until the status shows a finished map (None: it did not)."""
    button = client.uuid("Map outcomes", "GuiButtonMessage")
    n0 = client.gui_updates[status]

    def finished(c) -> bool:
        text = c.gui[status]["props"].get("_markdown", "")
        return (c.gui_updates[status] > n0 and "starts:" in text and not text.startswith("Mapping")
                and not c.gui[button]["props"].get("disabled", False))

    t0 = time.perf_counter()
    client.click("Map outcomes")
    if not client.wait_for(finished, timeout=timeout_s):
        return None
    return time.perf_counter() - t0


def row_map_gui(quick: bool) -> Row:
    """Map outcomes 12×12×4 in the GUI (press → finished map shown) vs the same sweep headless."""
    row = Row(NAME, "serve → Map outcomes pressed → map shown (wall)", "headless map_outcomes, same sweep (wall)",
              f"≤ {LIMIT_S:g} s in the GUI")
    try:
        from ispace_viz.app.lab.outcome_map import map_outcomes
        from ispace_viz.app.support.paths import DEFAULT_SCENE
        from ispace_viz.scene import load_scene
        from tests.support.ws_client import RawClient
    except ModuleNotFoundError as e:
        return not_available(row, f"{e.name} is not importable")
    scene = load_scene(ROOT / "scenes" / DEFAULT_SCENE).scene
    repeats, cells = (1, 4) if quick else (4, 12)  # quick: a 4×4×4 map (the rows cannot rot)
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "serve", "--port", str(port), "--paused"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT))
    client = None
    try:
        if _url_line(proc, timeout_s=90.0) is None:
            return not_available(row, f"serve did not print its URL: {proc.stderr.read().strip()[:200]}")
        waited = settle(proc.pid)  # as a user who presses Map a moment after the page opened
        client = RawClient(port)
        if not client.wait_for(lambda c: _has_status(c), timeout=60.0):
            return not_available(row, "the Map folder did not arrive within 60 s")
        status = _status_uuid(client)
        if cells != 12:
            client.set_value("Grid (cells per side)", cells)
            time.sleep(1.0)  # the value reaches the server (the map's status line below says which grid ran)
        first = _press_map(client, status, timeout_s=300.0)
        if first is None:
            return not_available(row, "the first map did not finish within 300 s")
        gui, headless = [], []
        starts = None
        for r in range(repeats):  # A B, B A, …
            for which in (("gui", "headless") if r % 2 == 0 else ("headless", "gui")):
                if which == "gui":
                    t = _press_map(client, status, timeout_s=300.0)
                    if t is None:
                        return not_available(row, "a map did not finish within 300 s")
                    gui.append(t)
                else:
                    t0 = time.perf_counter()
                    m = map_outcomes(scene, cells, 4)
                    headless.append(time.perf_counter() - t0)
                    starts = len(m.result.outcome) if hasattr(m.result, "outcome") else None
        text = client.gui[status]["props"].get("_markdown", "")
        if f"{cells}×{cells} cells × 4 heading" not in text:
            return not_available(row, f"the map ran another grid than {cells}×{cells}×4: {text[:120]}")
    finally:
        if client is not None:
            client.close()
        stop_process(proc)
    row.ours_stat, row.baseline_stat = Stat.of(gui), Stat.of(headless)
    row.ours_stat.clock = row.baseline_stat.clock = "wall"
    row.met = bool(row.ours_stat.median <= LIMIT_S) if not quick else None
    if quick:
        row.goal = "- (quick: a 4×4×4 map)"
    line = text.split("  \n")[0].strip("*")
    row.detail = (f"first press {first:.2f} s (pressed {waited:.1f} s after the URL, the kernels warmed in the "
                  f"background); GUI {statistics.median(gui):.2f} s vs headless "
                  f"{statistics.median(headless):.2f} s; the map: {line}"
                  + (f" ({starts} starts)" if starts else "") + "; 2 cores shared by server, client and headless runs")
    row.extra = {"first_press_s": first, "gui_s": gui, "headless_s": headless}
    return row


def _has_status(client) -> bool:
    try:
        _status_uuid(client)
        client.uuid("Map outcomes", "GuiButtonMessage")
    except KeyError:
        return False
    return True


row_map_gui.row_name = NAME
row_map_gui.row_goal = f"≤ {LIMIT_S:g} s"
ROWS = [row_map_gui]
