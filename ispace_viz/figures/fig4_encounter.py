"""Fig 4: the robot and a keep-left walker head-on — the traffic rule vs the learned habit.

``scenes/fig4_two_walkers.toml`` through :func:`ispace_viz.learn.encounter.run_encounter` (the same
trials as ``ispace-viz encounter``, fewer of them to keep the figure quick: :data:`TRIALS`) and
the scene's own start run with ``predict = "default"`` and ``"habit"`` for the paths. The paper fears
that under the default rule the encounter "might end in a collision"; in the product the field's
zone around the walker's *current* position prevents most of it. What the product shows, and what
``holds`` is judged on, is measured from the trials: the default rule passes **closer** (a smaller
median body-to-body distance) and **later** (a longer median time to goal) than the learned habit,
and with the habit the robot does not collide and reaches its goal, the habit recognised. The
default rule's collisions are reported in the caption, not required.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ispace_viz.figures.base import FigureSpec, Measured, Progress, checks, load
from ispace_viz.figures.draw import draw_scene, fmt
from ispace_viz.learn.encounter import EncounterConfig, run_encounter
from ispace_viz.learn.habits import observe
from ispace_viz.learn.space import run_with_walkers

SCENE = "fig4_two_walkers"
TRIALS = 12
#: The habit's limits.
HABIT_MAX_RATE = 0.05
REACHED_MIN = 0.95
ACCURACY_MIN = 0.9
MODES = ("none", "default", "habit")


def compute(scenes_dir: Path, progress: Progress | None = None) -> Measured:
    scene = load(scenes_dir, SCENE).scene
    trials = None if progress is None else lambda f, m: progress(0.85 * f, m)
    out, _, _, _ = run_encounter(scene, EncounterConfig(trials=TRIALS, seed=0), trials)
    if progress is not None:
        progress(0.85, "the scene's own start: default and habit")
    models = [o.model for o in observe(scene, seed=0)]
    runs = {m: run_with_walkers(replace(scene, space=replace(scene.space, predict=m)), m, models=models)
            for m in ("default", "habit")}
    numbers = {"scene": SCENE, "trials": TRIALS, "horizon_s": out["horizon"],
               **{m: out[m] for m in MODES}, "habit_accuracy": out["habit_accuracy"],
               "habit_max_rate": HABIT_MAX_RATE, "reached_min": REACHED_MIN,
               "accuracy_min": ACCURACY_MIN,
               "scene_start": {m: {"min_distance_m": r.min_distance, "collision": r.collision,
                                   "time_to_goal_s": r.time_to_goal} for m, r in runs.items()}}
    d, h = out["default"], out["habit"]
    closer = _less(d["min_distance_median"], h["min_distance_median"])
    later = _less(h["time_to_goal_median"], d["time_to_goal_median"])
    shows = (f"The default rule passes {'closer' if closer else 'NOT closer'} and {'later' if later else 'NOT later'} "
             f"than the habit; the field's zone around the walker's current position kept the default rule to "
             f"{d['collisions']} collision(s) in {TRIALS}. ")
    measured = shows + (f"{TRIALS} seeded trials: collisions none {out['none']['collisions']}, "
                        f"default {d['collisions']}, "
                f"habit {h['collisions']}; body distance median default {fmt(d['min_distance_median'])} m "
                f"(min {fmt(d['min_distance_min'])}) vs habit {fmt(h['min_distance_median'])} m "
                f"(min {fmt(h['min_distance_min'])}); robot reached {100 * h['robot_reached_share']:.0f}% with the "
                f"habit, time to goal default {fmt(d['time_to_goal_median'], '.1f')} s vs habit "
                f"{fmt(h['time_to_goal_median'], '.1f')} s; learned habit = keep-left in "
                f"{100 * out['habit_accuracy']:.0f}%.")
    return Measured(numbers, measured, {"scene": scene, "runs": runs})


def _less(a: float | None, b: float | None) -> bool:
    """a < b, False when either was not measured (no trial reached the goal)."""
    return a is not None and b is not None and a < b


def judge(n: dict) -> tuple[bool, str]:
    d, h = n["default"], n["habit"]
    return checks((_less(d["min_distance_median"], h["min_distance_median"]),
                   f"the default rule does not pass closer: median body distance {fmt(d['min_distance_median'])} m "
                   f"vs the habit's {fmt(h['min_distance_median'])} m"),
                  (_less(h["time_to_goal_median"], d["time_to_goal_median"]),
                   f"the default rule does not pass later: median time to goal {fmt(d['time_to_goal_median'], '.1f')}"
                   f" s vs the habit's {fmt(h['time_to_goal_median'], '.1f')} s"),
                  (h["collision_rate"] <= n["habit_max_rate"], "the learned habit still collides"),
                  (h["robot_reached_share"] >= n["reached_min"], "the robot misses its goal with the habit"),
                  (n["habit_accuracy"] >= n["accuracy_min"], "the learned habit is misrecognised"))


def draw(fig, m: Measured) -> None:
    from matplotlib.patches import Circle

    d, n = m.data, m.numbers
    axes = fig.subplots(3, 1, gridspec_kw={"height_ratios": [1, 1, 0.9], "left": 0.06, "right": 0.98,
                                           "bottom": 0.2, "top": 0.92, "hspace": 0.5})
    for ax, mode in zip(axes[:2], ("default", "habit"), strict=True):
        r = d["runs"][mode]
        draw_scene(ax, d["scene"])
        t = r.trajectory
        ax.plot(t.x, t.y, color="#2563eb", lw=2, label="robot")
        w = r.walkers["pos"][:, 0]
        ax.plot(w[:, 0], w[:, 1], color="#4f46e5", lw=2, ls="--", label="keep-left walker")
        k = int(np.argmin(r.walkers["gap"][:, 0]))
        rb = r.walkers["robot"][k]
        for c, rad, col in ((rb, d["scene"].robot.radius, "#2563eb"), (w[k], d["scene"].walkers[0].radius, "#4f46e5")):
            ax.add_patch(Circle(c, rad, color=col, alpha=0.35))
        label = "traffic rule (everyone keeps right)" if mode == "default" else "learned habit"
        ax.set_title(f"({'a' if mode == 'default' else 'b'}) predict = {mode}: {label} — closest "
                     f"{r.min_distance:.2f} m body to body at t = {r.walkers['t'][k]:.1f} s (discs)")
        ax.legend(loc="upper right", fontsize=9)
    ax = axes[2]
    x = np.arange(len(MODES))
    med = [n[mm]["min_distance_median"] or 0.0 for mm in MODES]
    lo = [n[mm]["min_distance_min"] or 0.0 for mm in MODES]
    ax.bar(x - 0.2, med, 0.4, color="#2563eb", label="median min body distance (m)")
    ax.bar(x + 0.2, lo, 0.4, color="#93c5fd", label="smallest (m)")
    for i, mm in enumerate(MODES):
        ax.annotate(f"{n[mm]['collisions']} / {n['trials']} collisions", (i, max(med[i], lo[i]) + 0.02),
                    ha="center", fontsize=9)
    ax.set_xticks(x)
    ax.set_xticklabels(MODES)
    ax.set_ylabel("m")
    ax.set_title(f"(c) {n['trials']} randomised trials per mode")
    ax.legend(loc="upper left", fontsize=9)
    ax.grid(True, axis="y", color="#e5e5e5")


FIGURE = FigureSpec(
    name="fig4_encounter",
    title="Fig 4 — a keep-left walker and the robot head-on: the traffic rule vs the learned habit",
    claim="a person who keeps left meets one who keeps right: both sidestep to the same side and it might end in a "
          "collision; if the Intelligent Space learns the person's behaviour it can send the robot a proper command.",
    compute=compute, judge=judge, draw=draw)
