"""Fig 9: the sliding-mode teacher, and its PBG and VFB replays, from the same start.

Learned with ``learn_scene`` on ``scenes/paper_fig9.toml`` exactly as ``ispace-viz learn`` does
(the scene's ``[learn]`` defaults); each replay's distance to the teacher's path over time comes
from :func:`ispace_viz.learn.metrics.point_to_path`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ispace_viz.figures.base import FigureSpec, Measured, Progress, checks, learn_config, load
from ispace_viz.figures.draw import COLORS, draw_path, draw_scene, fmt, label_panel

SCENE = "paper_fig9"
KEYS = ("mean_deviation", "max_deviation", "test_angle_error_deg", "reached_goal", "entered_zone",
        "heldout_mean_deviation", "heldout_entered_zone", "min_clearance", "heading_tv")


def compute(scenes_dir: Path, progress: Progress | None = None) -> Measured:
    from ispace_viz.learn.metrics import point_to_path
    from ispace_viz.learn.pipeline import learn_scene

    loaded = load(scenes_dir, SCENE)
    cfg = learn_config(loaded, models=("pbg", "vfb"))
    r = learn_scene(loaded.scene, cfg, progress=progress)
    t = r.teacher
    teacher_xy = np.column_stack([t.x, t.y])
    numbers = {"scene": SCENE, "config": {"teacher": cfg.teacher, "starts": cfg.starts, "Z": cfg.Z, "J": cfg.J,
                                          "seed": cfg.seed},
               "teacher": {"reached_goal": r.metrics["teacher"]["reached_goal"],
                           "time_to_goal": r.metrics["teacher"]["time_to_goal"],
                           "min_clearance": r.metrics["teacher"]["min_clearance"]}}
    data = {"scene": loaded.scene, "teacher": t}
    for k in ("pbg", "vfb"):
        numbers[k] = {key: r.metrics[k][key] for key in KEYS}
        run = r.replays[k]
        data[k] = run
        data[f"{k}_dev"] = (run.t, point_to_path(np.column_stack([run.x, run.y]), teacher_xy))
    p, v = numbers["pbg"], numbers["vfb"]
    measured = (f"on {SCENE} ({cfg.starts} teacher runs, Z={cfg.Z}, J={cfg.J}) the replays' mean / max distance "
                f"to the teacher's path: VFB {fmt(v['mean_deviation'], '.3f')} / {fmt(v['max_deviation'], '.3f')} m, "
                f"PBG {fmt(p['mean_deviation'], '.3f')} / {fmt(p['max_deviation'], '.3f')} m; held-out angle error "
                f"VFB {fmt(v['test_angle_error_deg'])}° vs PBG {fmt(p['test_angle_error_deg'])}°; VFB "
                f"{'reached' if v['reached_goal'] else 'did not reach'} the goal and "
                f"{'ENTERED' if v['entered_zone'] else 'entered no'} zone.")
    return Measured(numbers, measured, data)


def judge(n: dict) -> tuple[bool, str]:
    p, v = n["pbg"], n["vfb"]
    return checks((v["mean_deviation"] < p["mean_deviation"], "VFB's replay is not closer to the teacher than PBG's"),
                  (v["test_angle_error_deg"] < p["test_angle_error_deg"], "VFB's held-out angle error is not lower"),
                  (bool(v["reached_goal"]) and not v["entered_zone"],
                   "VFB's replay failed (goal missed or zone entered)"))


def draw(fig, m: Measured) -> None:
    d = m.data
    ax, ax2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.35, 1], "left": 0.05, "right": 0.98,
                                              "bottom": 0.2, "top": 0.92, "wspace": 0.15})
    draw_scene(ax, d["scene"])
    draw_path(ax, d["teacher"].x, d["teacher"].y, "teacher", "sliding mode (teacher)", lw=4.0, alpha=0.55)
    for k, label in (("pbg", "PBG replay"), ("vfb", "VFB replay")):
        draw_path(ax, d[k].x, d[k].y, k, label, lw=1.8)
    ax.legend(loc="upper left", fontsize=10)
    ax.set_title("(a) paths from the scene's start")
    for k, label in (("pbg", "PBG"), ("vfb", "VFB")):
        t, dev = d[f"{k}_dev"]
        nk = m.numbers[k]
        ax2.plot(t, dev, color=COLORS[k], lw=1.8,
                 label=f"{label}: mean {nk['mean_deviation']:.3f} m, max {nk['max_deviation']:.3f} m")
    label_panel(ax2, "t (s)", "distance to the teacher's path (m)", "(b) deviation of each replay from the teacher",
                legend_size=10)


FIGURE = FigureSpec(
    name="fig9_replays",
    title="Fig 9 — the sliding-mode strategy and its PBG and VFB replays",
    claim="learned from the traced sliding-mode runs, the vector field based guiding (VFB) reproduces the "
          "strategy more closely than potential based guiding (PBG): its replay follows the teacher's path "
          "more closely (and reaches the goal without entering a zone).",
    compute=compute, judge=judge, draw=draw)
