"""Fig 3: the basic guiding styles — far, close, keep-right, keep-left — in one room.

Each style (:mod:`ispace_viz.learn.teachers`) drives the tricycle with the core's steering law
from the scene's start and the learner's seeded starts (:func:`ispace_viz.learn.tracing.start_poses`)
on ``scenes/paper_fig9.toml``. From the traced paths: each style's mean and minimum clearance,
and for the traffic styles on which side the nearby zone was passed
(:func:`ispace_viz.learn.teachers.passing_sides`, steps within 0.8 m of a zone).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ispace_viz.core.run.engine import run_episodes
from ispace_viz.figures.base import FigureSpec, Measured, Progress, checks, learn_config, load
from ispace_viz.figures.draw import COLORS, draw_path, draw_scene
from ispace_viz.learn.teachers import STYLES, passing_sides, teacher_controller
from ispace_viz.learn.tracing import start_poses

SCENE = "paper_fig9"
STYLE_ORDER = STYLES
#: Starts per style (the scene's start + seeded others, as the learner draws them).
STARTS = 6
#: A traffic style "keeps its side" in at least this share of the near-zone steps.
KEPT_SHARE = 0.8


def compute(scenes_dir: Path, progress: Progress | None = None) -> Measured:
    loaded = load(scenes_dir, SCENE)
    scene = loaded.scene
    cfg = learn_config(loaded)
    starts = start_poses(scene, STARTS, cfg.seed, cfg.start_spread)
    numbers: dict = {"scene": SCENE, "starts": STARTS, "kept_share_required": KEPT_SHARE}
    data: dict = {"scene": scene}
    for i, style in enumerate(STYLE_ORDER):
        if progress is not None:
            progress(i / len(STYLE_ORDER), f"teacher {style}")
        runs = run_episodes(scene, teacher_controller(scene, style, cfg.fd_step), starts)
        right = left = 0
        for r in runs:
            R, L = passing_sides(np.column_stack([r.x, r.y]), scene)
            right, left = right + R, left + L
        clear = np.concatenate([r.clearance for r in runs])
        numbers[style] = {"reached_goal": sum(r.end_reason == "goal" for r in runs),
                          "entered_zone": sum(bool(np.any(r.clearance < 0)) for r in runs),
                          "mean_clearance_m": float(clear.mean()), "min_clearance_m": float(clear.min()),
                          "near_steps_right": right, "near_steps_left": left,
                          "share_right": right / (right + left) if right + left else None}
        data[style] = runs
    f, c, kr, kl = (numbers[s] for s in STYLE_ORDER)
    measured = (f"{STARTS} starts per style: mean / min clearance far {f['mean_clearance_m']:.2f} / "
                f"{f['min_clearance_m']:.2f} m, close {c['mean_clearance_m']:.2f} / {c['min_clearance_m']:.2f} m "
                f"(the least of all four); nearby zone on the right in "
                f"{100 * (kr['share_right'] or 0):.0f}% of keep-right's near-zone steps and on the left in "
                f"{100 * (1 - (kl['share_right'] or 0)):.0f}% of keep-left's; "
                f"{sum(numbers[s]['reached_goal'] for s in STYLE_ORDER)}/{len(STYLE_ORDER) * STARTS} runs reached "
                f"the goal, "
                f"{sum(numbers[s]['entered_zone'] for s in STYLE_ORDER)} entered a zone.")
    return Measured(numbers, measured, data)


def judge(n: dict) -> tuple[bool, str]:
    kr, kl = n["keep-right"], n["keep-left"]
    req = n["kept_share_required"]
    return checks(
        (n["far"]["mean_clearance_m"] > n["close"]["mean_clearance_m"]
         and n["far"]["min_clearance_m"] > n["close"]["min_clearance_m"], "far does not stay farther than close"),
        (n["close"]["mean_clearance_m"] < min(n[s]["mean_clearance_m"] for s in ("far", "keep-right", "keep-left")),
         "close does not keep the least clearance"),
        (kr["share_right"] is not None and kr["share_right"] >= req, "keep-right does not keep zones on its right"),
        (kl["share_right"] is not None and 1 - kl["share_right"] >= req, "keep-left does not keep zones on its left"),
        (all(n[s]["reached_goal"] == n["starts"] and n[s]["entered_zone"] == 0 for s in STYLE_ORDER),
         "a style's run missed the goal or entered a zone"))


def draw(fig, m: Measured) -> None:
    d, n = m.data, m.numbers
    cols = (len(STYLE_ORDER) + 1) // 2
    axes = fig.subplots(2, cols, gridspec_kw={"left": 0.05, "right": 0.98, "bottom": 0.16, "top": 0.93,
                                              "hspace": 0.25, "wspace": 0.08})
    for ax in axes.ravel()[len(STYLE_ORDER):]:
        ax.set_visible(False)
    for ax, style in zip(axes.ravel(), STYLE_ORDER, strict=False):
        draw_scene(ax, d["scene"])
        for i, r in enumerate(d[style]):
            draw_path(ax, r.x, r.y, style, "" if i else style, lw=2.2 if i == 0 else 1.0, alpha=1.0 if i == 0 else 0.6)
            ax.plot(r.x[0], r.y[0], "o", color=COLORS[style], ms=3)
        s = n[style]
        extra = ""
        if s["share_right"] is not None and style.startswith("keep"):
            share = s["share_right"] if style == "keep-right" else 1 - s["share_right"]
            extra = f", zone on its {style[5:]} in {100 * share:.0f}% of near-zone steps"
        ax.set_title(f"{style}: clearance mean {s['mean_clearance_m']:.2f} m, min {s['min_clearance_m']:.2f} m{extra}",
                     fontsize=11)
        ax.label_outer()


FIGURE = FigureSpec(
    name="fig3_styles",
    title="Fig 3 — basic guiding styles in one room: far, close, keep-right, keep-left",
    claim="people (and robots) move with different habits: as far as possible from obstacles, as close as possible, "
          "and the traffic rules — keep right (close to the obstacles on the right, far from those on the left) "
          "and its mirror, keep left.",
    compute=compute, judge=judge, draw=draw)
