"""Side-by-side speed of two checkouts: single-robot Simulation.step and 10,000-robot batch rollouts.

usage: python scripts/ab_speed.py OLD_DIR NEW_DIR [--rounds 5]

Each round runs one measuring process per checkout (PYTHONPATH=DIR), alternating old and new so
both see the same load; prints every round and the median/min per checkout and the new/old ratio.
The measured rows are those of benchmarks/rows_core.py: Simulation.step(1) on the 3-zone scene
(row "one controller + kinematics step") and on cluttered_room, and core.batch.rollout of 10,000
cluttered_room starts for 5 s simulated (row "batch rollouts"), each the best of 3 in its process.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

PROBE = r"""
import json, time
from dataclasses import replace
from benchmarks.scenes import shipped, three_zone_scene
from ispace_viz.core.batch import rollout, start_grid
from ispace_viz.core.sim import Simulation

def steps_per_s(scene, n=20000):
    best = 0.0
    for _ in range(3):
        sim = Simulation(scene)
        t0 = time.perf_counter(); done = 0
        while done < n:
            if sim.step(1) == 0:
                sim.reset()
            done += 1
        best = max(best, n / (time.perf_counter() - t0))
    return best

out = {"step_3zone": steps_per_s(three_zone_scene()), "step_cluttered": steps_per_s(shipped("cluttered_room"))}
scene = shipped("cluttered_room")
scene = replace(scene, sim=replace(scene.sim, duration=5.0))
field = scene.build_field()
starts = start_grid(scene, 40, 8, field).starts[:10_000]
best = 0.0
for _ in range(3):
    t0 = time.perf_counter()
    res = rollout(scene, starts, field)
    best = max(best, res.robot_steps / (time.perf_counter() - t0))
out["batch_robot_steps"] = best
print(json.dumps(out))
"""


def measure(path: str, bench_dir: str) -> dict:
    env = {**os.environ, "PYTHONPATH": f"{path}:{bench_dir}"}
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True, cwd=path)
    return json.loads(out.stdout)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args()
    rows: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
    for r in range(a.rounds):
        for name, path in (("old", a.old), ("new", a.new)) if r % 2 == 0 else (("new", a.new), ("old", a.old)):
            m = measure(path, a.new)
            for k, v in m.items():
                rows[name].setdefault(k, []).append(v)
            print(f"round {r} {name}: " + ", ".join(f"{k} {v:,.0f}" for k, v in m.items()), flush=True)
    print(f"load average {os.getloadavg()}")
    for k in rows["old"]:
        o, n = statistics.median(rows["old"][k]), statistics.median(rows["new"][k])
        print(f"{k:20s} old median {o:12,.0f}  new median {n:12,.0f}  new/old {n / o:.3f}  "
              f"(max old {max(rows['old'][k]):,.0f}, new {max(rows['new'][k]):,.0f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
