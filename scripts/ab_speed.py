"""Side-by-side speed of two checkouts: single-robot Simulation.step and 10,000-robot batch rollouts.

usage: python scripts/ab_speed.py OLD_DIR NEW_DIR [--rounds 15] [--batch-rounds 3] [--clock wall|cpu]

Two long-lived worker processes, one per checkout (PYTHONPATH=DIR), take turns: each round asks
old then new (or new then old, alternating) for one short measurement, so both see the same load
at nearly the same moment. Under a shared, noisy machine the *best* of many short runs is the
robust statistic; the median is printed too. ``--clock cpu`` times with the process's CPU time
(time.process_time), which other processes' load barely affects. Rows (as in benchmarks/rows_core.py):

- ``step_3zone``: Simulation.step(1) on the 3-zone scene (row "one controller + kinematics step")
- ``step_cluttered``: Simulation.step(1) on cluttered_room (6 zones)
- ``batch``: core.batch.rollout of 10,000 cluttered_room starts for 5 s simulated, robot-steps/s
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
from benchmarks.scenes import shipped, three_zone_scene
from ispace_viz.core.run.batch import rollout, start_grid
from ispace_viz.core.run.sim import Simulation

sims = {"step_3zone": Simulation(three_zone_scene()), "step_cluttered": Simulation(shipped("cluttered_room"))}
scene = shipped("cluttered_room")
scene = replace(scene, sim=replace(scene.sim, duration=5.0))
field = scene.build_field()
starts = start_grid(scene, 40, 8, field).starts[:10_000]
clock = time.process_time if sys.argv[1] == "cpu" else time.perf_counter
for line in sys.stdin:
    kind = line.strip()
    if kind == "batch":
        t0 = clock()
        res = rollout(scene, starts, field)
        rate = res.robot_steps / (clock() - t0)
    else:
        sim, n = sims[kind], 3000
        t0 = clock()
        for _ in range(n):
            if sim.step(1) == 0:
                sim.reset()
        rate = n / (clock() - t0)
    print(json.dumps(rate), flush=True)
"""


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rounds", type=int, default=15)
    p.add_argument("--batch-rounds", type=int, default=3)
    p.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    a = p.parse_args()
    workers = {}
    for name, path in (("old", a.old), ("new", a.new)):
        env = {**os.environ, "PYTHONPATH": path}
        workers[name] = subprocess.Popen([sys.executable, "-c", WORKER, a.clock], env=env, cwd=path, text=True,
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    rates: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
    plan = [(k, r) for k in ("step_3zone", "step_cluttered") for r in range(a.rounds)]
    plan += [("batch", r) for r in range(a.batch_rounds)]
    try:
        for kind, r in plan:
            order = ("old", "new") if r % 2 == 0 else ("new", "old")
            for name in order:
                w = workers[name]
                w.stdin.write(kind + "\n")
                w.stdin.flush()
                rates[name].setdefault(kind, []).append(json.loads(w.stdout.readline()))
            print(f"{kind} round {r}: old {rates['old'][kind][-1]:,.0f}  new {rates['new'][kind][-1]:,.0f}",
                  flush=True)
    finally:
        for w in workers.values():
            w.stdin.close()
            w.wait(timeout=60)
    print(f"load average at the end {os.getloadavg()}")
    for kind in rates["old"]:
        o, n = rates["old"][kind], rates["new"][kind]
        print(f"{kind:15s} best old {max(o):12,.0f} new {max(n):12,.0f} (new/old {max(n) / max(o):.3f});  "
              f"median old {statistics.median(o):12,.0f} new {statistics.median(n):12,.0f} "
              f"(new/old {statistics.median(n) / statistics.median(o):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
