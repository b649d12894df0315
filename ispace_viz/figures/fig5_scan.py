"""Fig 5: the Z scanned lines of a pose and the distances x_z they return.

The pose is a point of the sliding-mode run on ``scenes/paper_fig9.toml`` (the one closest to a
zone), scanned with :func:`ispace_viz.learn.scan.range_scan` as the learners do (Z and R_max from
the scene's ``[learn]`` table, lines in the goal-aligned frame). The figure also checks the scan
against the geometry: every returned point x_z e_z must lie on an obstacle body's boundary or on
a room wall, and a line that returns R_max must be free of bodies up to R_max.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ispace_viz.core.geometry import EllipseArrays, signed_distances
from ispace_viz.core.run.sim import run
from ispace_viz.figures.base import FigureSpec, Measured, Progress, checks, learn_config, load
from ispace_viz.figures.draw import draw_scene
from ispace_viz.learn.models import goal_bearing
from ispace_viz.learn.scan import range_scan, scan_angles

SCENE = "paper_fig9"
#: A returned point counts as on a boundary within this distance, m.
ON_BOUNDARY_M = 1e-6
#: Samples along each line that returned R_max, checked to be outside every body.
FREE_SAMPLES = 400


def _boundary_residual(points: np.ndarray, scene) -> np.ndarray:
    """Distance of each point to the nearest body boundary or room wall, m."""
    W, D = scene.room
    walls = np.min(np.abs(np.column_stack([points[:, 0], W - points[:, 0], points[:, 1], D - points[:, 1]])), axis=1)
    if not scene.obstacles:
        return walls
    d, _ = signed_distances(points, EllipseArrays.of(scene.obstacles, body=True))
    return np.minimum(walls, np.abs(d).min(axis=1))


def compute(scenes_dir: Path, progress: Progress | None = None) -> Measured:
    loaded = load(scenes_dir, SCENE)
    scene = loaded.scene
    cfg = learn_config(loaded)
    traj = run(scene)
    i = int(np.argmin(traj.clearance))
    p = np.array([traj.x[i], traj.y[i]])
    frame = float(goal_bearing(p[None], scene.goal)[0])
    pose = np.array([[p[0], p[1], frame]])
    x = range_scan(pose, scene, cfg.Z, cfg.r_max, cfg.fov_rad)[0]
    ang = frame + scan_angles(cfg.Z, cfg.fov_rad)
    e = np.column_stack([np.cos(ang), np.sin(ang)])
    hits = x < cfg.r_max
    ends = p + x[:, None] * e
    residual = _boundary_residual(ends[hits], scene) if hits.any() else np.zeros(0)
    s = np.linspace(0.0, cfg.r_max, FREE_SAMPLES)
    free_ok = True
    if (~hits).any() and scene.obstacles:
        samples = (p + s[:, None, None] * e[~hits][None]).reshape(-1, 2)
        d, _ = signed_distances(samples, EllipseArrays.of(scene.obstacles, body=True))
        free_ok = bool(np.all(d.min(axis=1) > -1e-9))
    numbers = {"scene": SCENE, "pose": [float(p[0]), float(p[1]), frame], "t_s": float(traj.t[i]), "Z": cfg.Z,
               "r_max_m": cfg.r_max, "frame": "goal-aligned (line 0 points at the goal)",
               "distances_m": [float(v) for v in x], "lines_hitting": int(hits.sum()),
               "lines_at_r_max": int((~hits).sum()),
               "max_hit_residual_m": float(residual.max()) if residual.size else None,
               "on_boundary_m": ON_BOUNDARY_M, "free_lines_clear": free_ok}
    measured = (f"{cfg.Z} lines from ({p[0]:.2f}, {p[1]:.2f}) m on the sliding-mode run (t = {traj.t[i]:.1f} s, its "
                f"closest approach to a zone), R_max = {cfg.r_max:g} m: {int(hits.sum())} lines return a distance "
                f"(shortest {x.min():.2f} m), {int((~hits).sum())} return R_max; every returned point lies on a body "
                f"or wall to {numbers['max_hit_residual_m'] or 0:.1e} m, and the R_max lines are "
                f"{'free' if free_ok else 'NOT free'} of bodies.")
    return Measured(numbers, measured, {"scene": scene, "p": p, "ends": ends, "x": x, "hits": hits, "traj": traj,
                                        "angles_deg": np.degrees(scan_angles(cfg.Z, cfg.fov_rad))})


def judge(n: dict) -> tuple[bool, str]:
    res = n["max_hit_residual_m"]
    return checks((n["lines_hitting"] > 0, "no line returned an obstacle"),
                  (res is not None and res < n["on_boundary_m"], "a returned point is off every boundary"),
                  (bool(n["free_lines_clear"]), "a line that returned R_max crosses a body"))


def draw(fig, m: Measured) -> None:
    d, n = m.data, m.numbers
    ax, ax2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.3, 1], "left": 0.05, "right": 0.98,
                                              "bottom": 0.18, "top": 0.92, "wspace": 0.15})
    draw_scene(ax, d["scene"])
    t = d["traj"]
    ax.plot(t.x, t.y, color="#2563eb", lw=1.5, alpha=0.4, label="sliding-mode run")
    p, ends, hits = d["p"], d["ends"], d["hits"]
    for k, (q, hit) in enumerate(zip(ends, hits, strict=True)):
        ax.plot([p[0], q[0]], [p[1], q[1]], color="#dc2626" if hit else "#a3a3a3", lw=1.2 if hit else 0.8,
                ls="-" if hit else "--", zorder=5)
        ax.annotate(str(k), q, fontsize=7, color="#404040", zorder=6, xytext=(2, 2), textcoords="offset points")
    ax.plot(ends[hits, 0], ends[hits, 1], "o", color="#dc2626", ms=4, zorder=6, label="x_z: first body or wall")
    ax.plot(*p, "o", color="black", ms=6, zorder=7, label="scanning pose")
    ax.legend(loc="upper left", fontsize=9)
    ax.set_title(f"(a) Z = {n['Z']} lines (line 0 towards the goal), grey: nothing within R_max = {n['r_max_m']:g} m")
    x = np.asarray(n["distances_m"])
    ax2.bar(range(len(x)), x, color=["#dc2626" if h else "#a3a3a3" for h in hits])
    ax2.axhline(n["r_max_m"], color="#525252", ls=":", lw=1)
    ax2.set_xticks(range(len(x)))
    ax2.set_xticklabels([f"{k}\n{a:.0f}°" for k, a in enumerate(d["angles_deg"])], fontsize=7)
    ax2.set_xlabel("line z and its angle ψ_z from the goal direction")
    ax2.set_ylabel("x_z (m)")
    ax2.set_title("(b) the distances the lines return (the learners' input)")
    ax2.grid(True, axis="y", color="#e5e5e5")


FIGURE = FigureSpec(
    name="fig5_scan",
    title="Fig 5 — the range scan: Z lines from the robot and the distance each returns",
    claim="the Intelligent Space describes the robot's surroundings by Z scanned lines from its position; line z "
          "returns x_z, the distance to the nearest obstacle along it (clipped to a maximum range).",
    compute=compute, judge=judge, draw=draw)
