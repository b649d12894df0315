"""Fig 6: along a long wall the paper's PBG fluctuates, VFB outputs wall-parallel vectors.

``scenes/long_wall.toml`` learned with ``learn_scene`` and all three models (``pbg-shared``, the
paper's PBG with one potential for every line; ``pbg`` with per-line weights; ``vfb``), the
sliding-mode teacher and the scene's ``[learn]`` defaults. The *learned direction* of each model
is evaluated at the teacher's traced positions alongside the wall (the middle 80% of its length);
its heading variation there is :func:`ispace_viz.core.run.sim.heading_total_variation` of those
directions. Per-line PBG is shown next to them: it is what made Fig 6 fail to appear before.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ispace_viz.core.control.robot import wrap
from ispace_viz.core.geometry import SecurityEllipse
from ispace_viz.core.run.sim import Trajectory, heading_total_variation
from ispace_viz.figures.base import FigureSpec, Measured, Progress, checks, learn_config, load
from ispace_viz.figures.draw import COLORS, draw_path, draw_scene, fmt, label_panel
from ispace_viz.learn.models import KINDS, LABELS

SCENE = "long_wall"
#: Part of the wall's length (centred) whose neighbourhood counts as "along the wall".
ALONG_FRACTION = 0.8
#: "Fluctuates more": PBG-shared's heading variation must exceed VFB's by this factor.
MORE = 1.25


def along_wall(traj: Trajectory, wall: SecurityEllipse, fraction: float = ALONG_FRACTION) -> np.ndarray:
    """Boolean mask of the trajectory rows beside the middle ``fraction`` of the wall's length."""
    u = (traj.x - wall.center[0]) * np.cos(wall.angle) + (traj.y - wall.center[1]) * np.sin(wall.angle)
    return np.abs(u) < fraction * wall.a


def along_wall_numbers(result, wall: SecurityEllipse) -> tuple[dict, dict]:
    """Per model: heading variation of its learned direction along the wall (rad), its largest
    angle to the teacher's direction (°) and to the wall's axis (°); plus the arrays to draw."""
    t = result.teacher
    mask = along_wall(t, wall)
    pts = np.column_stack([t.x[mask], t.y[mask]])
    teacher_dir = t.phi_rho[mask]
    numbers = {"points": int(mask.sum()), "teacher_heading_variation_rad": heading_total_variation(teacher_dir)}
    arrays = {"points": pts, "teacher_dir": teacher_dir}
    for kind, model in result.models.items():
        ang = model.direction(pts, result.scene)
        arrays[kind] = ang
        axis_off = np.abs(wrap(ang - wall.angle))
        numbers[kind] = {"heading_variation_rad": heading_total_variation(ang),
                         "max_error_to_teacher_deg": float(np.degrees(np.abs(wrap(ang - teacher_dir)).max())),
                         "max_off_wall_axis_deg": float(np.degrees(np.minimum(axis_off, np.pi - axis_off).max())),
                         "n_params": model.n_params,
                         "replay_entered_zone": result.metrics[kind]["entered_zone"],
                         "replay_mean_deviation": result.metrics[kind]["mean_deviation"]}
    return numbers, arrays


def compute(scenes_dir: Path, progress: Progress | None = None) -> Measured:
    from ispace_viz.learn.pipeline import learn_scene

    loaded = load(scenes_dir, SCENE)
    cfg = learn_config(loaded, models=KINDS)
    r = learn_scene(loaded.scene, cfg, progress=progress)
    wall = max(loaded.scene.obstacles, key=lambda o: o.a)
    numbers, arrays = along_wall_numbers(r, wall)
    numbers.update(scene=SCENE, config={"teacher": cfg.teacher, "starts": cfg.starts, "Z": cfg.Z, "J": cfg.J,
                                        "seed": cfg.seed}, more_factor=MORE)
    tv = {k: numbers[k]["heading_variation_rad"] for k in KINDS}
    err = {k: numbers[k]["max_error_to_teacher_deg"] for k in KINDS}
    measured = (f"heading variation of the learned direction along the wall ({numbers['points']} traced positions; "
                f"teacher {numbers['teacher_heading_variation_rad']:.2f} rad): PBG-shared {tv['pbg-shared']:.2f} rad, "
                f"VFB {tv['vfb']:.2f}, per-line PBG {tv['pbg']:.2f}; largest angle to the teacher's direction "
                f"PBG-shared {err['pbg-shared']:.1f}°, VFB {err['vfb']:.1f}°, per-line PBG {err['pbg']:.1f}°. "
                f"Per-line weights (1+Z·J = {numbers['pbg']['n_params']} parameters) let PBG fit the wall-parallel "
                f"direction too — the paper's PBG has J+1 = {numbers['pbg-shared']['n_params']}.")
    return Measured(numbers, measured, {"scene": loaded.scene, "teacher": r.teacher, "wall": wall, **arrays})


def judge(n: dict) -> tuple[bool, str]:
    s, v = n["pbg-shared"], n["vfb"]
    return checks(
        (s["heading_variation_rad"] > n["more_factor"] * v["heading_variation_rad"],
         f"PBG-shared's direction does not vary more than {n['more_factor']}× VFB's along the wall "
         f"({fmt(s['heading_variation_rad'])} vs {fmt(v['heading_variation_rad'])} rad)"),
        (s["max_error_to_teacher_deg"] > v["max_error_to_teacher_deg"],
         "PBG-shared does not stray further from the wall-parallel teacher direction than VFB"))


def draw(fig, m: Measured) -> None:
    d = m.data
    wall = d["wall"]
    gs = fig.add_gridspec(2, 1, left=0.06, right=0.98, bottom=0.18, top=0.93, hspace=0.3, height_ratios=[1, 1])
    ax = fig.add_subplot(gs[0])
    pts = d["points"]
    x0, x1 = wall.center[0] - 1.1 * wall.a, wall.center[0] + 1.1 * wall.a
    y0, y1 = pts[:, 1].min() - 0.6, wall.center[1] + wall.b + 0.3
    draw_scene(ax, d["scene"], zoom=(x0, x1, y0, y1), start=False, goal=False)
    t = d["teacher"]
    draw_path(ax, t.x, t.y, "teacher", "teacher (sliding mode)", lw=3.0, alpha=0.5)
    every = max(1, len(pts) // 28)
    for i, kind in enumerate(("pbg-shared", "pbg", "vfb")):
        ang = d[kind][::every]
        p = pts[::every]
        ax.quiver(p[:, 0], p[:, 1] - 0.12 * (i + 1), np.cos(ang), np.sin(ang), color=COLORS[kind], angles="xy",
                  scale_units="xy", scale=3.2, width=0.0025, label=f"{LABELS[kind]} direction", zorder=5)
    ax.legend(loc="upper left", fontsize=9, ncol=4)
    ax.set_title("(a) learned directions at the teacher's positions beside the wall (arrows offset downwards "
                 "per model for legibility)")
    ax2 = fig.add_subplot(gs[1])
    ax2.plot(pts[:, 0], np.degrees(d["teacher_dir"]), color=COLORS["teacher"], lw=3.0, alpha=0.5, label="teacher")
    for kind in ("pbg-shared", "pbg", "vfb"):
        n = m.numbers[kind]
        ax2.plot(pts[:, 0], np.degrees(d[kind]), color=COLORS[kind], lw=1.6,
                 label=f"{LABELS[kind]} ({n['n_params']} params): variation {n['heading_variation_rad']:.2f} rad, "
                       f"max error {n['max_error_to_teacher_deg']:.1f}°")
    label_panel(ax2, "x along the wall (m)", "direction (°)", "(b) the learned direction along the wall")


FIGURE = FigureSpec(
    name="fig6_long_wall",
    title="Fig 6 — along a long wall: PBG (one potential for every line) fluctuates, VFB runs parallel",
    claim="along a long wall the potential based guiding's direction fluctuates — every scan line uses the same "
          "repulsive potential, and the lines hitting the wall change membership one after another — while the "
          "vector field based guiding can output wall-parallel vectors.",
    compute=compute, judge=judge, draw=draw)
