"""Hard-start sweeps on random rooms and the shipped scenes (issue 16): no entry, no exit, reached.

Usage: python scripts/no_entry_study.py [--seeds 20] [--grid 8] [--headings 4] [--shipped]
       [--set TABLE.KEY=VALUE ...] (e.g. --set controller.guard=false, --set room.walls=false)

Starts: an N×N grid of the free floor × K headings, plus starts facing the walls, on every zone's
saddle axis and grazing every zone (tests/core/hard_starts.py). Prints one line per room and the
pooled shares; failing starts are listed with their end reason.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ispace_viz.core.run.batch import rollout  # noqa: E402
from ispace_viz.core.world import WallConfig  # noqa: E402
from ispace_viz.scene import load_scene  # noqa: E402
from tests.core.hard_starts import hard_starts, random_scene  # noqa: E402


def apply(scene, sets):
    for s in sets:
        key, _, val = s.partition("=")
        v = val.lower() == "true" if val.lower() in ("true", "false") else float(val)
        if key == "controller.guard":
            scene = replace(scene, controller=replace(scene.controller, guard=v))
        elif key == "room.walls":
            scene = replace(scene, walls=replace(scene.walls, enabled=v))
        elif key == "room.wall_margin":
            scene = replace(scene, walls=replace(scene.walls, margin=v))
        elif key == "controller.amplitude_deg":
            scene = replace(scene, controller=replace(scene.controller, amplitude=float(np.radians(v))))
        elif key == "controller.law":
            scene = replace(scene, controller=replace(scene.controller, law=val))
        elif key.partition(".")[0] in ("robot", "sim", "controller", "field"):
            table, _, name = key.partition(".")
            scene = replace(scene, **{table: replace(getattr(scene, table), **{name: v})})
        else:
            raise SystemExit(f"unsupported --set {s}")
    return scene


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--grid", type=int, default=8)
    ap.add_argument("--headings", type=int, default=4)
    ap.add_argument("--shipped", action="store_true", help="the shipped scenes instead of random rooms")
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--show", type=int, default=3, help="failing starts listed per room")
    a = ap.parse_args()
    if a.shipped:
        scenes = [load_scene(p).scene for p in sorted((ROOT / "scenes").glob("*.toml"))]
    else:
        scenes = [random_scene(s) for s in range(a.seeds)]
    tot = np.zeros(4, int)
    worst = 1.0
    for sc0 in scenes:
        sc = apply(sc0, a.sets)
        # the starts are chosen with the walls' margin, also when the field ignores the walls
        starts = hard_starts(sc0, sc0.build_field(), a.grid, a.headings)
        field = sc.build_field()
        res = rollout(sc, starts, field)
        W, D = sc.room
        left = res.end_code == 3
        n = len(res)
        tot += [n, res.reached.sum(), res.entered_zone.sum(), left.sum()]
        share = res.reached.mean()
        worst = min(worst, share)
        print(f"{sc.name:24s} K={len(sc.obstacles)} starts {n:4d}  reached {100 * share:6.2f}%  "
              f"entered {res.entered_zone.sum():3d}  left {left.sum():3d}  "
              f"min clearance {res.min_clearance.min():+.4f}",
              flush=True)
        bad = np.flatnonzero(~res.reached | res.entered_zone)
        for i in bad[: a.show]:
            x, y, h = res.starts[i]
            print(f"    start ({x:.3f}, {y:.3f}, {np.degrees(h):.0f}°) -> {res.end_reason[i]}, "
                  f"clearance {res.min_clearance[i]:+.4f}, final ({res.final[i, 0]:.2f}, {res.final[i, 1]:.2f})")
    print(f"pooled: {tot[0]} starts, reached {100 * tot[1] / tot[0]:.2f}%, entered {tot[2]}, left the room {tot[3]}, "
          f"worst room {100 * worst:.2f}%")


if __name__ == "__main__":
    _ = WallConfig
    main()
