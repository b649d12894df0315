"""Corners: the field of ispace_viz (each wall a boundary whose field is the goal's sink) vs the exact four-sink field.

Usage: python scripts/wall_corners.py

A 10 × 8 m room without zones, goals near the bottom-left corner at several distances from the
two margin lines. Gradient lines (RK4, 1 cm) from a 30 × 30 seed grid over the 3 × 3 m corner
square, for (a) the field of ispace_viz (each wall one zone, boundary-layer blend δ = 0.3 m) and
(b) W = Σ log(z − s) over g and its three images (exact for the quarter plane). Printed per goal:
lines reaching the goal, the smallest distance of any line to a margin line (< 0: crossed), the
mean path length over the straight distance, and the largest angle between the two fields'
directions over the seeds.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ispace_viz.core.field.navigation import build_field  # noqa: E402
from ispace_viz.core.field.walls import corner_field  # noqa: E402

ROOM, MARGIN, DELTA = (10.0, 8.0), 0.25, 0.3


def unit(v):
    n = np.hypot(v[:, 0], v[:, 1])
    return v / np.where(n > 0, n, 1.0)[:, None]


def trace(direction, seeds, goal, step=0.01, n=1500):
    p = seeds.copy()
    alive = np.ones(len(p), bool)
    length = np.zeros(len(p))
    dmin = np.full(len(p), np.inf)
    for _ in range(n):
        x = p[alive]
        k1 = direction(x)
        k2 = direction(x + 0.5 * step * k1)
        k3 = direction(x + 0.5 * step * k2)
        k4 = direction(x + step * k3)
        x = x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        p[alive] = x
        length[alive] += step
        dmin[alive] = np.minimum(dmin[alive], np.minimum(x[:, 0], x[:, 1]) - MARGIN)
        done = np.hypot(*(x - goal).T) < 0.03
        idx = np.flatnonzero(alive)
        alive[idx[done]] = False
        if not alive.any():
            break
    return ~alive, length, dmin


def main() -> None:
    corner = complex(MARGIN, MARGIN)
    xs = np.linspace(MARGIN + 0.05, 3.0, 30)
    seeds = np.stack(np.meshgrid(xs, xs), -1).reshape(-1, 2)
    print("| goal (m from both lines) | field | reached | min distance to a line | path / straight | max angle (°) |")
    print("|---|---|---|---|---|---|")
    for off in (0.1, 0.3, 0.6, 1.2):
        goal = np.array([MARGIN + off, MARGIN + off])
        s = seeds[np.hypot(*(seeds - goal).T) > 0.1]
        field = build_field((), tuple(goal), None, DELTA, room=ROOM, wall_margin=MARGIN)

        def blend(x, field=field):
            return unit(field.evaluate(x).rho)

        def exact(x, goal=goal):
            F, _ = corner_field(x[:, 0] + 1j * x[:, 1], complex(*goal), corner)
            return unit(np.stack([F.real, -F.imag], -1))

        ang = np.degrees(np.arccos(np.clip(np.sum(blend(s) * exact(s), 1), -1, 1))).max()
        straight = np.hypot(*(s - goal).T)
        for name, fn in (("the walls' field (goal's sink)", blend), ("four-sink corner", exact)):
            reached, length, dmin = trace(fn, s, goal)
            print(f"| {off:.1f} | {name} | {reached.mean():.3f} | {dmin.min():+.4f} m | "
                  f"{np.mean(length[reached] / straight[reached]):.3f} | {ang:.1f} |", flush=True)


if __name__ == "__main__":
    main()
