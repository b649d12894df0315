"""``ispace-viz sweep``: batch rollouts from every free cell of an N×N grid × K headings.

Each start runs the same sliding-mode law as ``ispace-viz run`` (all robots at once, vectorized:
:func:`ispace_viz.core.run.batch.rollout`). The summary gives the share of starts that reach the
goal and that enter a security zone, the smallest clearance and the throughput. ``--out map.npz``
saves the per-start outcomes with the grid metadata (keys listed in :data:`MAP_KEYS`) for the GUI.
The work is :func:`ispace_viz.api.sweep` (``iv.sweep`` in a notebook); this module parses and prints.
"""

from __future__ import annotations

import argparse
import sys

from ispace_viz.api.sweeps import MAP_KEYS, check_counts, save_map, summarize_sweep, sweep
from ispace_viz.commands.progress import ProgressReporter
from ispace_viz.jsonout import dumps
from ispace_viz.scene import SceneError, load_scene

HELP = "roll out many start poses at once (N×N grid of the free floor × K headings) and summarise"
#: The map file's keys and writer live with the API's sweep; they stay importable from here.
__all__ = ["HELP", "MAP_KEYS", "add_arguments", "main", "save_map", "summarize_sweep"]

def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--grid", type=int, default=20, metavar="N", help="N×N grid of start cells (default 20)")
    p.add_argument("--headings", type=int, default=8, metavar="K", help="start headings per cell (default 8)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override a scene value, VALUE parsed as TOML (repeatable)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--out", metavar="MAP.npz", help="save per-start outcomes and grid metadata (.npz)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def main(args: argparse.Namespace) -> int:
    check_counts(args.grid, args.headings, prefix="--")
    if args.out and not str(args.out).endswith(".npz"):
        raise SceneError("--out", str(args.out), "must end in .npz")
    loaded = load_scene(args.scene, args.overrides)
    for w in loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    scene = loaded.scene
    with ProgressReporter("sweep", enabled=not args.quiet, every=0.1) as bar:
        result = sweep(loaded, args.grid, args.headings, progress=bar)  # the API's sweep, as iv.sweep
    summary = dict(result.summary)
    if args.out:
        result.save(args.out)
        summary["out"] = str(args.out)
    if args.json:
        print(dumps(summary))
        return 0
    s = summary

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.1f}%"

    def num(v: float | None, unit: str) -> str:
        return "-" if v is None else f"{v:.3f} {unit}"

    ends = ", ".join(f"{k} {pct(v)}" for k, v in s["end_shares"].items())
    print(f"scene          {s['scene']}  ({scene.source})")
    print(f"starts         {s['starts']} = {s['free_cells']} free cells of {s['grid']}×{s['grid']} "
          f"× {s['headings']} headings")
    print(f"goal reached   {pct(s['reached_share'])}   ({ends})")
    print(f"zone entered   {pct(s['entered_share'])}   min clearance {num(s['min_clearance'], 'm')}, "
          f"median {num(s['median_min_clearance'], 'm')}")
    print(f"time to goal   median {num(s['time_to_goal_median'], 's')}, max {num(s['time_to_goal_max'], 's')}")
    dm, dx = s["detour_median"], s["detour_max"]
    print(f"detour         median {'-' if dm is None else f'{dm:.3f}'}, worst {'-' if dx is None else f'{dx:.3f}'}"
          "  (path length / straight line to the goal circle, starts that reached it)")
    rate = s["robot_steps_per_second"]
    print(f"speed          {s['robot_steps']} robot-steps in {s['seconds']:.2f} s"
          + (f"  ({rate / 1e6:.2f} M robot-steps/s)" if rate else ""))
    if args.out:
        print(f"saved          {args.out}")
    return 0
