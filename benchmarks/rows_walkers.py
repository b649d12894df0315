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

from benchmarks.harness import Row, Stat, measure, measure_interleaved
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
        static = WalkerController(replace(scene, walkers=()))
        st = measure_interleaved({"ours": lambda: [step() for _ in range(steps)],
                                  "static": lambda: static(0.0, state["x"], state["y"], state["phi"], state["beta"])},
                                 repeats=2 if quick else 7, number={"ours": 1, "static": 20}, warmup=0)
        ours, base = st["ours"], st["static"]
        row.ours_stat = Stat(ours.median / steps, ours.lo / steps, ours.hi / steps, ours.n, None, ours.clock)
        row.baseline_stat = Stat(dt, dt, dt, 1)
        row.met = bool(row.ours_stat.median <= dt)
        row.detail = (f"per step incl. the 10 Hz prediction; the robot alone on the static field "
                      f"{base.median * 1e3:.2f} ms; ratio = dt / ours")
        row.extra = {"walkers": n, "static_step_s": base.median}
        return row

    row_walkers.row_name = f"robot step among {n} walkers"
    row_walkers.row_goal = "≤ dt"
    return row_walkers


ROWS = [_row(n) for n in WALKER_COUNTS]


def _file_walkers(scene, seconds: float = 12.0):
    """The scene's walkers recorded once without the robot (reactive = false) and replayed as file walkers."""
    from ispace_viz.core.walkers import Track
    from ispace_viz.learn.walkers import Crowd

    crowd = Crowd(replace(scene, walkers=()), tuple(replace(w, reactive=False) for w in scene.walkers))
    dt = scene.sim.dt
    pos = [crowd.pos.copy()]
    for _ in range(int(round(seconds / dt))):
        crowd.step(dt)
        pos.append(crowd.pos.copy())
    p = np.array(pos)
    ts = np.arange(len(p)) * dt
    return tuple(replace(w, track=Track.of(ts, p[:, i]), reactive=False, start=tuple(p[0, i]), goal=tuple(p[-1, i]))
                 for i, w in enumerate(scene.walkers))


def row_crowd_cost(quick: bool) -> Row:
    """CPU per simulated second of the robot among 20 walkers: crowd navigation (``[space] navigation =
    "crowd"``, 10 Hz, the whole engine episode: walkers, predictions, the way map, the choice, the law,
    the record) against IR-SIM's social-force robot among the same replayed walkers (its whole
    ``env.step`` with setting the walkers), the two interleaved run by run so both see the same load."""
    import time

    from benchmarks import crowd, irsim_peer
    from ispace_viz.learn.crowd_nav import CrowdController
    from ispace_viz.learn.space import run_worlds

    base = _scene(20)
    scene = replace(base, sim=replace(base.sim, dt=crowd.CONTROL_DT_S, duration=4.0 if quick else 10.0),
                    controller=replace(base.controller, epsilon=crowd.CONTROL_EPSILON),
                    space=replace(base.space, navigation="crowd"))
    scene = replace(scene, walkers=_file_walkers(scene))
    row = Row("robot among 20 walkers, CPU per simulated s", "CrowdController (predict default, 10 Hz)",
              "IR-SIM sfm robot, same replayed walkers", "≤ 2× IR-SIM's social force")
    r = scene.robot
    start = np.array([[r.start[0], r.start[1], r.heading]])

    def ours() -> float:
        c0 = time.process_time()
        run = run_worlds(scene, CrowdController(scene), start)[0]
        return (time.process_time() - c0) / max(float(run.walkers["t"][-1]), 1e-9)

    def irsim() -> float:
        c0 = time.process_time()
        out = crowd.run_irsim(scene, "sfm")
        return (time.process_time() - c0) / max(out.end_time, 1e-9)

    reason = irsim_peer.available()
    ours_s, peer_s = [], []
    ours()  # warm-up (imports, the first way map)
    for _ in range(1 if quick else 7):  # interleaved: one of ours, one of IR-SIM's, and again
        ours_s.append(ours())
        if reason is None:
            peer_s.append(irsim())
    row.ours_stat = Stat.of(ours_s)
    row.ours_stat.clock = "cpu"
    if peer_s:
        row.baseline_stat = Stat.of(peer_s)
        ratios = [a / b for a, b in zip(ours_s, peer_s, strict=True)]
        row.met = bool(row.ours_stat.median <= 2 * row.baseline_stat.median)
        row.extra = {"ratio_median": float(np.median(ratios)), "ratio_lo": min(ratios), "ratio_hi": max(ratios),
                     "ours_s": ours_s, "irsim_s": peer_s}
    field = WalkerController(scene)
    clock = {"t": 0.0}

    def field_second() -> None:  # one simulated second of the field navigation (zones rebuilt every step)
        for _ in range(10):
            clock["t"] += 0.1
            field(clock["t"], np.array([1.0]), np.array([1.8]), np.zeros(1), np.zeros(1))

    old = measure(field_second, repeats=1 if quick else 3, warmup=0)
    ratio = (f"ours / IR-SIM per run {row.extra['ratio_median']:.2f}× ({row.extra['ratio_lo']:.2f}–"
             f"{row.extra['ratio_hi']:.2f}×), interleaved; " if peer_s else "")
    row.detail = (f"{ratio}field navigation (the walkers' zones rebuilt into the field every step) at the same "
                  f"10 Hz: {old.median * 1e3:.0f} ms per simulated s; IR-SIM's time includes setting its obstacles")
    if reason is not None:
        row.detail += f"; IR-SIM not available ({reason})"
    return row


row_crowd_cost.row_name = "robot among 20 walkers, CPU per simulated s"
row_crowd_cost.row_goal = "≤ 2× IR-SIM's social force"
ROWS.append(row_crowd_cost)
