"""Side-by-side wall clock of two checkouts on the compiled step's work: batch, Map outcomes, a study.

usage: python scripts/ab_kernel.py OLD_DIR NEW_DIR [--rounds 5] [--kinds batch,map_sweep,map_gui,study]

Two long-lived worker processes, one per checkout (PYTHONPATH=DIR), take turns on each measurement,
alternating the order (A B, B A, …) so both see the same load; each reports wall-clock seconds
(and its own CPU seconds). Every kind runs once in each worker before the timed rounds (imports,
numba's cache, the first call), and the worker measures its one-off start separately. Kinds:

- ``batch``: core.batch.rollout of 10,000 cluttered_room starts for 5 s simulated (benchmarks' batch row)
- ``map_sweep``: start_grid + rollout of the default scene's 12×12 cells × 4 headings (``ispace-viz sweep``)
- ``map_gui``: ``app.lab.outcome_map.map_outcomes`` (what the GUI's Map outcomes button runs), same grid
- ``study``: ``studies/zone_counts.toml`` in process (``ispace-viz study --scheduler local``)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

WORKER = r"""
import json, sys, time
from dataclasses import replace
from benchmarks.scenes import shipped
try:
    from ispace_viz.core.run.batch import rollout, start_grid
except ImportError:  # checkouts before the core's subpackages (6c555df)
    from ispace_viz.core.batch import rollout, start_grid
from ispace_viz.scene import load_scene

def batch_job():
    scene = shipped("cluttered_room")
    scene = replace(scene, sim=replace(scene.sim, duration=5.0))
    field = scene.build_field()
    starts = start_grid(scene, 40, 8, field).starts[:10_000]
    return lambda: rollout(scene, starts, field).robot_steps

def map_sweep_job():
    scene = load_scene("scenes/two_ellipses_passage.toml").scene
    def go():
        field = scene.build_field()
        return rollout(scene, start_grid(scene, 12, 4, field).starts, field).robot_steps
    return go

def map_gui_job():
    try:
        from ispace_viz.app.lab.outcome_map import map_outcomes
    except ImportError:
        from ispace_viz.app.outcome_map import map_outcomes
    scene = load_scene("scenes/two_ellipses_passage.toml").scene
    return lambda: map_outcomes(scene, 12, 4).result.robot_steps

def study_job():
    from ispace_viz.study import load_study, run_study
    study = load_study("studies/zone_counts.toml")
    def go():
        run_study(study, "local")
        return 0  # (the study's robot-steps are not counted)
    return go

JOBS = {"batch": batch_job, "map_sweep": map_sweep_job, "map_gui": map_gui_job, "study": study_job}
jobs = {}
for line in sys.stdin:
    kind = line.strip()
    first = kind not in jobs
    if first:
        jobs[kind] = JOBS[kind]()
    t0, c0 = time.perf_counter(), time.process_time()
    work = jobs[kind]()
    print(json.dumps({"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0, "work": work,
                      "first": first}), flush=True)
"""


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--kinds", default="batch,map_sweep,map_gui")
    a = p.parse_args()
    kinds = [k for k in a.kinds.split(",") if k]
    workers = {}
    for name, path in (("old", a.old), ("new", a.new)):
        env = {**os.environ, "PYTHONPATH": path}
        workers[name] = subprocess.Popen([sys.executable, "-c", WORKER], env=env, cwd=path, text=True,
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    res: dict[str, dict[str, list[dict]]] = {"old": {}, "new": {}}
    print(f"load average at the start {os.getloadavg()}", flush=True)
    try:
        for kind in kinds:
            for r in range(a.rounds + 1):  # round 0: each worker's first call (imports, caches), reported apart
                order = ("old", "new") if r % 2 == 0 else ("new", "old")
                for name in order:
                    w = workers[name]
                    w.stdin.write(kind + "\n")
                    w.stdin.flush()
                    res[name].setdefault(kind, []).append(json.loads(w.stdout.readline()))
                o, n = res["old"][kind][-1], res["new"][kind][-1]
                print(f"{kind} round {r}{' (first call)' if r == 0 else ''}: old {o['wall']:.3f} s "
                      f"(cpu {o['cpu']:.3f})  new {n['wall']:.3f} s (cpu {n['cpu']:.3f})  "
                      f"load {os.getloadavg()[0]:.2f}", flush=True)
    finally:
        for w in workers.values():
            w.stdin.close()
            w.wait(timeout=600)
    print(f"load average at the end {os.getloadavg()}")
    for kind in kinds:
        o = [m["wall"] for m in res["old"][kind][1:]]
        n = [m["wall"] for m in res["new"][kind][1:]]
        oc = [m["cpu"] for m in res["old"][kind][1:]]
        nc = [m["cpu"] for m in res["new"][kind][1:]]
        print(f"{kind:10s} wall median old {statistics.median(o):.3f} s [{min(o):.3f}–{max(o):.3f}]  "
              f"new {statistics.median(n):.3f} s [{min(n):.3f}–{max(n):.3f}]  "
              f"old/new {statistics.median(o) / statistics.median(n):.1f}×;  "
              f"cpu median old {statistics.median(oc):.3f} new {statistics.median(nc):.3f};  "
              f"work {res['new'][kind][-1]['work']:,} robot-steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
