"""Rows on walkers (issue 10): the cost of one step of the robot among 1, 5 and 20 walkers.

A step is what :class:`ispace_viz.learn.space.WalkerController` does per engine step: every walker
moves by its habit (seeing the others and the robot), the space presents them by the traffic-rule
prediction (``predict = "default"``, horizon 3 s, refreshed at the 10 Hz tracking rate), the
robot's field is rebuilt from the static and moving zones, and the sliding-mode law runs on it.
The limit is the scene's dt (real time at 1×); the baseline the same scene's static step
(no walkers) is in ``detail``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from benchmarks.harness import Row, Stat, measure
from benchmarks.scenes import shipped
from ispace_viz.core.world import HABITS, WalkerConfig
from ispace_viz.learn.space import WalkerController

WALKER_COUNTS = (1, 5, 20)


def _scene(n: int):
    base = shipped("fig4_two_walkers")
    rng = np.random.default_rng(n)
    W, D = base.room
    ws = []
    for i in range(n):  # walkers spread along the corridor, alternating directions
        x = 2.5 + (W - 5.0) * (i + 0.5) / n
        y = float(rng.uniform(0.6, D - 0.6))
        goal = (0.8, y) if i % 2 == 0 else (W - 0.8, y)
        ws.append(WalkerConfig((x, y), goal, 0.6, HABITS[i % len(HABITS)], radius=0.2, axes=(0.45, 0.3)))
    return replace(base, walkers=tuple(ws), space=replace(base.space, predict="default"))


def _row(n: int):
    def row_walkers(quick: bool) -> Row:
        scene = _scene(n)
        dt = scene.sim.dt
        row = Row(f"robot step among {n} walker{'s' if n > 1 else ''}", "WalkerController (predict default)",
                  f"limit dt = {dt * 1e3:g} ms", f"≤ dt ({dt * 1e3:g} ms)")
        ctrl = WalkerController(scene)
        r = scene.robot
        state = {"t": 0.0, "x": np.array([r.start[0]]), "y": np.array([r.start[1]]), "phi": np.array([r.heading]),
                 "beta": np.zeros(1)}

        def step() -> None:
            state["t"] += dt
            ctrl(state["t"], state["x"], state["y"], state["phi"], state["beta"])

        steps = 4 if quick else 50
        row.ours_stat = measure(lambda: [step() for _ in range(steps)], repeats=2 if quick else 7, warmup=0)
        row.ours_stat = Stat(row.ours_stat.median / steps, row.ours_stat.lo / steps, row.ours_stat.hi / steps,
                             row.ours_stat.n, None, row.ours_stat.clock)
        row.baseline_stat = Stat(dt, dt, dt, 1)
        row.met = bool(row.ours_stat.median <= dt)
        static = WalkerController(replace(scene, walkers=()))
        base = measure(lambda: static(0.0, state["x"], state["y"], state["phi"], state["beta"]),
                       repeats=3 if quick else 7, number=20)
        row.detail = (f"per step incl. the 10 Hz prediction; the robot alone on the static field "
                      f"{base.median * 1e3:.2f} ms; ratio = dt / ours")
        row.extra = {"walkers": n, "static_step_s": base.median}
        return row

    row_walkers.row_name = f"robot step among {n} walkers"
    row_walkers.row_goal = "≤ dt"
    return row_walkers


ROWS = [_row(n) for n in WALKER_COUNTS]
