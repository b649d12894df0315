"""Sweep every shipped scene (`ispace-viz sweep --grid N --headings K`) and print a Markdown table.

Usage: python scripts/wall_sweeps.py [--grid 12] [--headings 4] [--set TABLE.KEY=VALUE ...]
       [--baseline /work/baseline] (adds the recorded before-numbers of sweep_<scene>.json)

The columns are the `sweep --json` shares: reached the goal, entered a zone (a security ellipse
or a wall's margin line), left the room, timed out; and the smallest clearance over all starts.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ispace_viz.commands.sweep import summarize_sweep
from ispace_viz.core.batch import rollout, start_grid
from ispace_viz.scene import load_scene

SCENES = sorted(Path(__file__).resolve().parents[1].joinpath("scenes").glob("*.toml"))


def pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.1f}%"


def row(name: str, s: dict) -> str:
    e = s["end_shares"]
    mc = s["min_clearance"]
    return (f"| {name} | {s['starts']} | {pct(s['reached_share'])} | {pct(s['entered_share'])} | "
            f"{pct(e['left_room'])} | {pct(e['timeout'])} | {'–' if mc is None else f'{mc:.3f} m'} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grid", type=int, default=12)
    ap.add_argument("--headings", type=int, default=4)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--baseline", default=None)
    a = ap.parse_args()
    print("| scene | starts | reached | entered | left room | timeout | min clearance |")
    print("|---|---|---|---|---|---|---|")
    pooled = [0, 0, 0, 0]
    for path in SCENES:
        sc = load_scene(path, a.overrides).scene
        field = sc.build_field()
        if a.baseline:
            base = json.loads(Path(a.baseline, f"sweep_{path.stem}.json").read_text())
            print(row(f"{path.stem} (before)", base))
            # the same numbers on the starts that stay valid with the walls' margin
            with np.load(Path(a.baseline, f"sweep_{path.stem}.npz")) as z:
                keep = field.evaluate(z["starts"][:, :2]).d1 > 0
                n = int(keep.sum())
                sub = {"starts": n, "reached_share": float(z["reached"][keep].mean()),
                       "entered_share": float(z["entered_zone"][keep].mean()),
                       "end_shares": {"left_room": float((z["end_code"][keep] == 3).mean()),
                                      "timeout": float((z["end_code"][keep] == 2).mean())},
                       "min_clearance": float(z["min_clearance"][keep].min())}
            print(row(f"{path.stem} (before, same starts)", sub))
        grid = start_grid(sc, a.grid, a.headings, field)
        res = rollout(sc, grid.starts, field)
        s = summarize_sweep(sc, grid, res)
        print(row(path.stem, s), flush=True)
        pooled[0] += len(res)
        pooled[1] += int(res.reached.sum())
        pooled[2] += int(res.entered_zone.sum())
        pooled[3] += int((res.end_code == 3).sum())
    n = max(pooled[0], 1)
    print(f"\npooled: {pooled[0]} starts, reached {100 * pooled[1] / n:.2f}%, entered {100 * pooled[2] / n:.2f}%, "
          f"left the room {100 * pooled[3] / n:.2f}%")


if __name__ == "__main__":
    main()
