"""Where does the blended field vanish? Stagnation points of ρ, and of the guarded direction ρ_des.

Usage: python scripts/field_equilibria.py [--seeds 20] [--step 0.02]

For every shipped scene and random rooms (tests/core/hard_starts.py): on a grid of the free floor
(step m), the local minima of r = |ρ|·|p − g| below 0.2 are refined by Newton's method on ρ = 0
(J is exact). Each zero found is classified: a zone's saddle (on its boundary) or anything else —
a spurious equilibrium of the blend (a wall's field, the goal's sink, has no zero). Also printed:
min over the grid of |ρ_des|·|p − g| for the guarded direction (docs/maths.md), which has no zero
if the escape works.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ispace_viz.core.control.guard import escape_frame, saddle_escape  # noqa: E402
from ispace_viz.core.control.law import ControllerParams  # noqa: E402
from ispace_viz.scene import load_scene  # noqa: E402
from tests.core.hard_starts import random_scene, stagnation_points  # noqa: E402


def min_desired(field, room, step: float) -> float:
    """min over the free grid of |ρ_des|·|p − g| (the guarded direction, docs/maths.md)."""
    W, D = room
    xs = np.arange(step / 2, W, step)
    ys = np.arange(step / 2, D, step)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel()], -1)
    s = field.evaluate(pts)
    keep = s.d1 >= 0
    g = np.array(field.goal)
    nb, tb, tau, ref = escape_frame(s, field.saddle_points)
    rho, _, _ = saddle_escape(s.rho, s.jac, pts, field.goal, nb, tb, tau, ref, ControllerParams.escape_ratio)
    val = np.hypot(*rho.T) * np.hypot(*(pts - g).T)
    keep &= np.hypot(*(pts - g).T) > 3 * step
    return float(val[keep].min())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--step", type=float, default=0.02)
    a = ap.parse_args()
    scenes = [load_scene(p).scene for p in sorted((ROOT / "scenes").glob("*.toml"))]
    scenes += [random_scene(s) for s in range(a.seeds)]
    spurious = 0
    for sc in scenes:
        f = sc.build_field()
        pts, kinds = stagnation_points(f, sc.room, a.step)
        spurious += sum(k.startswith("SPURIOUS") for k in kinds)
        print(f"{sc.name:24s} zeros of ρ: {len(kinds)} ({', '.join(kinds)}); "
              f"min |ρ_des|·|p−g| = {min_desired(f, sc.room, a.step):.3f}", flush=True)
    print(f"spurious equilibria: {spurious}")


if __name__ == "__main__":
    main()
