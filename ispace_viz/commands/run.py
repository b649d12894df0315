"""``ispace-viz run``: one headless sliding-mode run, summarised (or ``--json``)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ispace_viz.api.runs import run
from ispace_viz.jsonout import dumps
from ispace_viz.scene import SceneError, load_scene

HELP = "run a scene headless and print a summary"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override a scene value, VALUE parsed as TOML (repeatable), e.g. field.boundary_layer=0")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--out", metavar="FILE", help="save the per-step record (.npz or .csv)")


def _check_out(out: str) -> None:
    """Fail before the run, not after it, when the record cannot be written."""
    if not str(out).endswith((".npz", ".csv")):
        raise SceneError("--out", str(out), "must end in .npz or .csv")
    parent = Path(out).expanduser().resolve().parent
    if not parent.is_dir():
        raise SceneError("--out", str(out), f"cannot write: no directory {parent}")
    if not os.access(parent, os.W_OK):
        raise SceneError("--out", str(out), f"cannot write: {parent} is not writable")


def main(args: argparse.Namespace) -> int:
    if args.out:
        _check_out(args.out)
    loaded = load_scene(args.scene, args.overrides)
    for w in loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    scene = loaded.scene
    result = run(loaded)  # the API's run: the same code path as a notebook's iv.run(scene)
    summary = result.summary
    if args.out:
        try:
            result.save(args.out)
        except OSError as e:
            raise SceneError("--out", str(args.out), f"cannot write ({e.strerror or e})") from None
    if args.json:
        print(dumps(summary))
        return 0
    s = summary
    ttg = f"{s['time_to_goal']:.2f} s" if s["reached_goal"] else f"no ({s['end_reason']})"
    rt = f"{s['reaching_time']:.3f} s" if s["reaching_time"] is not None else "never"
    print(f"scene          {s['scene']}  ({scene.source})")
    print(f"goal reached   {ttg}")
    print(f"zone entered   {'YES' if s['entered_zone'] else 'no'}   min clearance {s['min_clearance']:.3f} m")
    det = "" if s["detour"] is None else f", detour {s['detour']:.3f} × the straight line"
    print(f"path           {s['path_length']:.2f} m in {s['steps']} steps  (dt {scene.sim.dt:g} s){det}")
    print(f"switching      {s['switch_count']} sign changes of sat/sign(σ), heading TV {s['heading_tv']:.2f} rad")
    if s["reaching_time"] == 0.0:
        print("reaching       |σ| ≤ 1° from the start (the robot set off along the field; no reaching phase)")
    else:
        print(f"reaching       {rt}  (bound {s['reaching_time_bound']:.3f} s, docs/maths.md §Sliding-mode tracking)")
    print(f"q              {', '.join(f'{q:.4f}' for q in s['q']) or '-'}   δ used {s['boundary_layer_used']:.3g} m")
    if "walkers" in s:  # the robot ran among walkers (learn.space.run_scene_walkers' keys)
        w = ", ".join(f"{'reached' if x['reached_goal'] else 'not reached'} / {x['min_distance']:.2f} m"
                      for x in s["walkers"])
        print(f"walkers        predict {s['predict']}: {'COLLISION' if s['collision'] else 'no collision'}, "
              f"min body distance {s['min_distance']:.2f} m; each: {w}")
    print(f"speed          {s['steps_per_second']:.0f} steps/s")
    if args.out:
        print(f"saved          {args.out}")
    return 0
