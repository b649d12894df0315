"""Fig 8: the hard switch between the two closest zones chatters; a boundary layer smooths it.

``scenes/two_ellipses_passage.toml`` run twice with the core (:func:`ispace_viz.core.run.sim.run`):
δ = 0 (Fig 8a, ρ of the closest zone only) and the scene's δ (Fig 8b, the blend of docs/maths.md
§Several zones). Switches are counted from the recorded runs: changes of the closest zone k₁
(crossings of the equidistant line σ_eq = d₁ − d₂ = 0) and the sign switches of the sliding surface
(``summarize``'s ``switch_count``).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ispace_viz.core.geometry import EllipseArrays, signed_distances
from ispace_viz.core.run.sim import run, summarize
from ispace_viz.figures.base import FigureSpec, Measured, Progress, checks, load
from ispace_viz.figures.draw import COLORS, draw_path, draw_scene

SCENE = "two_ellipses_passage"
#: "Chatters": at least this many times the smoothed run's closest-zone switches.
CHATTER_FACTOR = 10


def zone_switches(zone1: np.ndarray) -> int:
    """Changes of the closest zone along a recorded run (equidistant-line crossings)."""
    return int(np.count_nonzero(np.diff(np.asarray(zone1)) != 0))


def compute(scenes_dir: Path, progress: Progress | None = None) -> Measured:
    loaded = load(scenes_dir, SCENE)
    base = loaded.scene
    numbers: dict = {"scene": SCENE, "chatter_factor": CHATTER_FACTOR}
    data: dict = {"scene": base}
    for i, (key, delta) in enumerate((("hard", 0.0), ("smoothed", base.field.boundary_layer))):
        if progress is not None:
            progress(i / 2, f"δ = {delta:g} m")
        scene = replace(base, field=replace(base.field, boundary_layer=delta))
        field = scene.build_field()
        traj = run(scene, field)
        s = summarize(traj, scene, field)
        numbers[key] = {"delta_m": float(field.boundary_layer), "zone_switches": zone_switches(traj.zone1),
                        "sigma_switches": s["switch_count"], "heading_tv": s["heading_tv"],
                        "reached_goal": s["reached_goal"], "end_reason": s["end_reason"],
                        "time_to_goal": s["time_to_goal"], "path_length": s["path_length"],
                        "entered_zone": s["entered_zone"], "duration": s["duration"]}
        data[key] = traj
    # The equidistant line and the layer, for the drawing: d₀ − d₁ on a grid.
    W, D = base.room
    gx, gy = np.meshgrid(np.linspace(0, W, 321), np.linspace(0, D, 257))
    d, _ = signed_distances(np.column_stack([gx.ravel(), gy.ravel()]), EllipseArrays.of(base.obstacles))
    data["grid"] = (gx, gy, (d[:, 0] - d[:, 1]).reshape(gx.shape))
    h, sm = numbers["hard"], numbers["smoothed"]
    measured = (f"δ = 0: {h['zone_switches']} switches of the closest zone and {h['sigma_switches']} of σ, heading "
                f"variation {h['heading_tv']:.1f} rad, end: {h['end_reason']} after {h['duration']:.1f} s; "
                f"δ = {sm['delta_m']:.2f} m: {sm['zone_switches']} zone switch(es), {sm['sigma_switches']} of σ, "
                f"heading variation {sm['heading_tv']:.2f} rad, end: {sm['end_reason']}"
                + (f" in {sm['time_to_goal']:.1f} s." if sm["reached_goal"] else "."))
    return Measured(numbers, measured, data)


def judge(n: dict) -> tuple[bool, str]:
    h, s = n["hard"], n["smoothed"]
    return checks(
        (h["zone_switches"] >= n["chatter_factor"] * max(s["zone_switches"], 1),
         f"δ = 0 does not chatter ({h['zone_switches']} zone switches vs {s['zone_switches']} smoothed)"),
        (bool(s["reached_goal"]) and not s["entered_zone"], "the smoothed run does not reach the goal safely"),
        (s["heading_tv"] < h["heading_tv"] / 3, "the smoothed run's heading is not markedly calmer"))


def draw(fig, m: Measured) -> None:
    d, n = m.data, m.numbers
    gx, gy, sig = d["grid"]
    axes = fig.subplots(2, 2, gridspec_kw={"left": 0.06, "right": 0.98, "bottom": 0.18, "top": 0.92,
                                           "hspace": 0.35, "wspace": 0.15, "height_ratios": [1.4, 1]})
    obs = d["scene"].obstacles
    xs = [o.center[0] for o in obs]
    ys = [o.center[1] for o in obs]
    zoom = (min(xs) - 3.2, max(xs) + 4.5, min(ys) - 1.8, max(ys) + 1.8)
    for ax, key, tag in ((axes[0, 0], "hard", "(a) δ = 0: hard switch"),
                         (axes[0, 1], "smoothed", f"(b) δ = {n['smoothed']['delta_m']:.2f} m: boundary layer")):
        draw_scene(ax, d["scene"], zoom=zoom)
        ax.contour(gx, gy, sig, levels=[0.0], colors="#525252", linewidths=1.0, linestyles=":")
        delta = n[key]["delta_m"]
        if delta > 0:
            ax.contourf(gx, gy, np.abs(sig), levels=[0.0, delta], colors=["#bfdbfe"], alpha=0.6)
        tr = d[key]
        color = COLORS["delta0"] if key == "hard" else COLORS["delta"]
        draw_path(ax, tr.x, tr.y, key, f"path ({n[key]['zone_switches']} zone switches)", lw=1.4, color=color)
        ax.set_title(f"{tag} — {n[key]['end_reason']}")
        ax.legend(loc="upper left", fontsize=9)
        if key == "hard":  # a close look at where the hard switch holds the robot
            ins = ax.inset_axes([0.5, 0.03, 0.47, 0.4])
            cx, cy = tr.x[-1], tr.y[-1]
            ins.contour(gx, gy, sig, levels=[0.0], colors="#525252", linewidths=1.0, linestyles=":")
            ins.plot(tr.x, tr.y, color=color, lw=0.8, marker=".", ms=2)
            ins.set_xlim(cx - 0.06, cx + 0.06)
            ins.set_ylim(cy - 0.04, cy + 0.04)
            ins.set_title("zoom ±6 cm: on the line", fontsize=8)
            ins.tick_params(labelsize=7)
    ax = axes[1, 0]
    for key, label in (("hard", "δ = 0"), ("smoothed", f"δ = {n['smoothed']['delta_m']:.2f} m")):
        tr = d[key]
        color = COLORS["delta0"] if key == "hard" else COLORS["delta"]
        ax.step(tr.t, tr.zone1 + (0.06 if key == "smoothed" else 0.0), where="post", color=color, lw=1.0,
                label=f"{label}: {n[key]['zone_switches']} switches")
    field = d["scene"].build_field()  # with walls on, k₁ can be a wall line (index K + i)
    ks = sorted({int(k) for key in ("hard", "smoothed") for k in d[key].zone1 if k >= 0})
    ax.set_yticks(ks, [field.boundary_name(k) for k in ks])
    ax.set_ylabel("k₁")
    ax.set_xlabel("t (s)")
    ax.set_title("(c) which boundary's field drives the robot (k₁)")
    ax.legend(fontsize=9)
    ax = axes[1, 1]
    for key, label in (("hard", "δ = 0"), ("smoothed", f"δ = {n['smoothed']['delta_m']:.2f} m")):
        tr = d[key]
        color = COLORS["delta0"] if key == "hard" else COLORS["delta"]
        ax.plot(tr.t, np.degrees(np.unwrap(tr.phi)), color=color, lw=1.0,
                label=f"{label}: heading variation {n[key]['heading_tv']:.1f} rad")
    ax.set_ylabel("heading φ (°)")
    ax.set_xlabel("t (s)")
    ax.set_title("(d) heading")
    ax.legend(fontsize=9)
    for ax in axes[1]:
        ax.grid(True, color="#e5e5e5")


FIGURE = FigureSpec(
    name="fig8_boundary_layer",
    title="Fig 8 — switching between the two closest zones: hard (δ = 0) vs a boundary layer",
    claim="(a) switching the field of the closest zone at the equidistant line makes the robot chatter on that "
          "line; (b) a boundary layer around the line, where the two zones' fields are blended, gives a smooth "
          "passage.",
    compute=compute, judge=judge, draw=draw)
