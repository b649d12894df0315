"""``ispace-viz sweep``: batch rollouts from every free cell of an N×N grid × K headings.

Each start runs the same sliding-mode law as ``ispace-viz run`` (all robots at once, vectorized:
:func:`ispace_viz.core.run.batch.rollout`); on a walker scene each start among its own walkers
(:func:`ispace_viz.learn.walker_batch.walker_rollout`), with the touched / success shares. The
summary gives the share of starts that reach the goal and that enter a security zone, the smallest
clearance and the throughput. ``--out map.npz`` saves the per-start outcomes with the grid metadata
(keys listed in :data:`MAP_KEYS`, and :data:`WALKER_MAP_KEYS` on a walker scene) for the GUI.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ispace_viz.commands.progress import ProgressReporter
from ispace_viz.core.run.batch import END_REASONS, BatchResult, StartGrid, rollout, start_grid
from ispace_viz.core.world import Scene
from ispace_viz.jsonout import dumps
from ispace_viz.scene import SceneError, load_scene, scene_to_toml

HELP = "roll out many start poses at once (N×N grid of the free floor × K headings) and summarise"

#: What ``--out`` writes. M = number of starts, N = grid size, K = headings.
MAP_KEYS = {
    "starts": "(M, 3) start poses [x m, y m, heading rad]",
    "index": "(M, 3) int grid index (i, j, k): x = xs[i], y = ys[j], heading = headings[k]",
    "reached": "(M,) bool, goal reached",
    "end_code": "(M,) int8, index into end_reasons",
    "end_reasons": "names of the end codes: running, goal, timeout, left_room",
    "time": "(M,) s, time at the end of the run (time to goal where reached)",
    "steps": "(M,) int, steps taken",
    "min_clearance": "(M,) m, smallest signed distance to a zone (< 0: entered; inf: no zones)",
    "entered_zone": "(M,) bool",
    "final": "(M, 3) final poses",
    "xs": "(N,) m, x of the grid's cell centres",
    "ys": "(N,) m, y of the grid's cell centres",
    "headings": "(K,) rad",
    "free": "(N, N) bool [i, j]: the cell centre is a start (outside every zone, not at the goal)",
    "reached_map": "(N, N) share of the K headings that reach the goal (NaN where not free)",
    "entered_map": "(N, N) share of the K headings that enter a zone (NaN where not free)",
    "room": "(2,) m, room width and depth",
    "goal": "(2,) m",
    "dt": "s, time step",
    "scene_name": "str",
    "scene_toml": "str, the scene as run (ispace_viz.scene.scene_to_toml)",
}
#: What ``--out`` adds on a walker scene.
WALKER_MAP_KEYS = {
    "collided": "(M,) bool, the robot's body touched a walker's",
    "min_walker_distance": "(M,) m, smallest robot-walker body distance (inf: no walker)",
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--grid", type=int, default=20, metavar="N", help="N×N grid of start cells (default 20)")
    p.add_argument("--headings", type=int, default=8, metavar="K", help="start headings per cell (default 8)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override a scene value, VALUE parsed as TOML (repeatable)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--out", metavar="MAP.npz", help="save per-start outcomes and grid metadata (.npz)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def summarize_sweep(scene: Scene, grid: StartGrid, res: BatchResult) -> dict:
    """The ``sweep --json`` object (strict-JSON-safe values)."""
    m = len(res)
    share = (lambda mask: float(np.count_nonzero(mask)) / m) if m else (lambda mask: None)
    times = res.time[res.reached]
    det = res.detour(scene)[res.reached]
    det = det[np.isfinite(det)]
    finite_c = res.min_clearance[np.isfinite(res.min_clearance)]
    codes = {name: share(res.end_code == i) for i, name in enumerate(END_REASONS) if name != "running"}
    return {
        "scene": scene.name,
        "grid": int(grid.xs.size),
        "headings": int(grid.headings.size),
        "free_cells": int(np.count_nonzero(grid.free)),
        "starts": int(m),
        "reached_share": share(res.reached),
        "entered_share": share(res.entered_zone),
        "end_shares": codes,
        "min_clearance": float(finite_c.min()) if finite_c.size else None,
        "median_min_clearance": float(np.median(finite_c)) if finite_c.size else None,
        "time_to_goal_median": float(np.median(times)) if times.size else None,
        "time_to_goal_max": float(times.max()) if times.size else None,
        # path quality of the starts that reached the goal: path length / straight-line distance
        "detour_median": float(np.median(det)) if det.size else None,
        "detour_max": float(det.max()) if det.size else None,
        "robot_steps": int(res.robot_steps),
        "seconds": float(res.seconds),
        "robot_steps_per_second": res.robot_steps / res.seconds if res.seconds > 0 else None,
        **(walker_summary(res, share) if scene.walkers else {}),
    }


def walker_summary(res: BatchResult, share) -> dict:
    """The keys a walker scene adds: the share of starts whose robot touched a walker, the smallest
    body-to-body distance (each start among its own walkers), the share that succeeded (reached the
    goal without touching one)."""
    d = res.min_walker_distance[np.isfinite(res.min_walker_distance)]
    return {"collided_share": share(res.collided), "success_share": share(res.reached & ~res.collided),
            "min_walker_distance": float(d.min()) if d.size else None}


def save_map(path: str, scene: Scene, grid: StartGrid, res: BatchResult) -> None:
    """Write the ``--out`` file (keys documented in :data:`MAP_KEYS`)."""
    n = grid.xs.size
    reached_map = np.full((n, n), np.nan)
    entered_map = np.full((n, n), np.nan)
    if len(res):
        i, j = grid.index[:, 0], grid.index[:, 1]
        cnt = np.zeros((n, n))
        np.add.at(cnt, (i, j), 1.0)
        r = np.zeros((n, n))
        e = np.zeros((n, n))
        np.add.at(r, (i, j), res.reached.astype(float))
        np.add.at(e, (i, j), res.entered_zone.astype(float))
        reached_map[grid.free] = (r / np.maximum(cnt, 1))[grid.free]
        entered_map[grid.free] = (e / np.maximum(cnt, 1))[grid.free]
    np.savez_compressed(
        path, starts=res.starts, index=grid.index, reached=res.reached, end_code=res.end_code,
        end_reasons=np.array(END_REASONS), time=res.time, steps=res.steps, min_clearance=res.min_clearance,
        entered_zone=res.entered_zone, final=res.final, xs=grid.xs, ys=grid.ys, headings=grid.headings,
        free=grid.free, reached_map=reached_map, entered_map=entered_map, room=np.array(scene.room, float),
        goal=np.array(scene.goal, float), dt=np.array(scene.sim.dt), scene_name=np.array(scene.name),
        scene_toml=np.array(scene_to_toml(scene)),
        **({"collided": res.collided, "min_walker_distance": res.min_walker_distance} if scene.walkers else {}),
    )


def main(args: argparse.Namespace) -> int:
    if args.grid < 1 or args.grid > 2000:
        raise SceneError("--grid", str(args.grid), "must be an integer in 1..2000")
    if args.headings < 1 or args.headings > 360:
        raise SceneError("--headings", str(args.headings), "must be an integer in 1..360")
    if args.out and not str(args.out).endswith(".npz"):
        raise SceneError("--out", str(args.out), "must end in .npz")
    loaded = load_scene(args.scene, args.overrides)
    for w in loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    scene = loaded.scene
    field = scene.build_field()
    grid = start_grid(scene, args.grid, args.headings, field)
    total = len(grid.starts)
    with ProgressReporter("sweep", enabled=not args.quiet, every=0.1) as bar:
        def progress(frac: float, running: int) -> None:
            bar(frac, f"{running}/{total} running")

        if scene.walkers:  # every start among its own walkers, under the scene's [space] navigation
            from ispace_viz.learn.walker_batch import walker_rollout

            res = walker_rollout(scene, grid.starts, progress=progress)
        else:
            res = rollout(scene, grid.starts, field, progress=progress)
    summary = summarize_sweep(scene, grid, res)
    if args.out:
        save_map(args.out, scene, grid, res)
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
    if "collided_share" in s:
        print(f"walkers        touched {pct(s['collided_share'])}, success {pct(s['success_share'])} "
              f"(reached without touching one), min body distance {num(s['min_walker_distance'], 'm')}")
    dm, dx = s["detour_median"], s["detour_max"]
    print(f"detour         median {'-' if dm is None else f'{dm:.3f}'}, worst {'-' if dx is None else f'{dx:.3f}'}"
          "  (path length / straight line to the goal circle, starts that reached it)")
    rate = s["robot_steps_per_second"]
    print(f"speed          {s['robot_steps']} robot-steps in {s['seconds']:.2f} s"
          + (f"  ({rate / 1e6:.2f} M robot-steps/s)" if rate else ""))
    if args.out:
        print(f"saved          {args.out}")
    return 0
