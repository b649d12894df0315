"""Walls against the open plane: every shipped scene without walkers swept with and without its walls.

Usage: python scripts/wall_sweeps.py [--grid 10] [--headings 4] [--set TABLE.KEY=VALUE ...] [--json]

Each scene is swept twice from the same starts (`ispace-viz sweep --grid N --headings K`, the
starts chosen with the walls' margin): with its walls (the field of the margin lines, the goal's
sink) and with ``room.walls = false`` (the open plane). Printed as a Markdown table: reached,
entered a zone, left the room; the median and slowest time to goal with walls and on the open
plane and their change; the detour (path length / straight line to the goal circle, median and
worst) with walls; and, from docs/data/walls_before.json (the same sweeps measured at 6c555df, whose
walls' field was the goal's sink plus its mirror image across each line), the median and slowest
time to goal before.
The goal of issue 19: 0 entered, 0 left, ≥ 98% reached, median within 3% and slowest within 5%.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ispace_viz.commands.sweep import summarize_sweep
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted(ROOT.joinpath("scenes").glob("*.toml"))
BEFORE = ROOT / "docs" / "data" / "walls_before.json"


def pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.1f}%"


def change(a: float | None, b: float | None) -> str:
    return "–" if a is None or b is None else f"{100 * (a / b - 1):+.1f}%"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grid", type=int, default=10)
    ap.add_argument("--headings", type=int, default=4)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--json", action="store_true", help="one JSON object per scene instead of the table")
    a = ap.parse_args()
    before = json.loads(BEFORE.read_text())["scenes"] if BEFORE.is_file() else {}
    if not a.json:
        print("| scene | starts | reached | entered | left room | median t walls / open | Δ | before (image walls) | "
              "slowest t walls / open | Δ | before | detour median / worst |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for path in SCENES:
        sc = load_scene(path, a.overrides).scene
        if sc.walkers:
            continue
        open_sc = load_scene(path, [*a.overrides, "room.walls=false"]).scene
        field = sc.build_field()
        grid = start_grid(sc, a.grid, a.headings, field)
        s = summarize_sweep(sc, grid, rollout(sc, grid.starts, field))
        o = summarize_sweep(open_sc, grid, rollout(open_sc, grid.starts))
        if a.json:
            print(json.dumps({"scene": path.stem, "walls": s, "open": o}), flush=True)
            continue
        e = s["end_shares"]
        tm, om = s["time_to_goal_median"], o["time_to_goal_median"]
        tx, ox = s["time_to_goal_max"], o["time_to_goal_max"]
        det = "–" if s["detour_median"] is None else f"{s['detour_median']:.3f} / {s['detour_max']:.3f}"
        b = before.get(path.stem) if not a.overrides else None
        bm = "–" if b is None else f"{b['time_to_goal_median']:.2f} s ({change(b['time_to_goal_median'], om)})"
        bx = "–" if b is None else f"{b['time_to_goal_max']:.2f} s ({change(b['time_to_goal_max'], ox)})"
        print(f"| {path.stem} | {s['starts']} | {pct(s['reached_share'])} | {pct(s['entered_share'])} | "
              f"{pct(e['left_room'])} | {tm:.2f} / {om:.2f} s | {change(tm, om)} | {bm} | {tx:.2f} / {ox:.2f} s | "
              f"{change(tx, ox)} | {bx} | {det} |", flush=True)



if __name__ == "__main__":
    main()
