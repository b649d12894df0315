"""Sweep and learn

Map where the default scene's robot gets to from a grid of starts, then learn the paper's Fig 9 run with PBG and VFB.

Features:

* ``iv.sweep(scene, grid=N, headings=K)``: the numbers of ``ispace-viz sweep --json``
* ``iv.learn(scene, starts=…)``: trace the teacher, fit PBG and VFB, replay them (``learn --json``)
* ``SweepResult.plot`` (time to goal per cell) and ``LearnRun.plot`` (teacher and replays) in one figure

Usage: ``python examples/02_sweep_and_learn.py [--out DIR]`` (default: a new temporary folder).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import ispace_viz as iv

SCENES = Path(__file__).resolve().parents[1] / "scenes"
GRID, HEADINGS, STARTS = 10, 2, 4


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="folder for the figure (default: a temporary one)")
    out = ap.parse_args().out or Path(tempfile.mkdtemp(prefix="ispace_viz_example_"))
    out.mkdir(parents=True, exist_ok=True)

    swept = iv.sweep(SCENES / "two_ellipses_passage.toml", grid=GRID, headings=HEADINGS)
    s = swept.summary
    print(f"sweep: {s['starts']} starts, {100 * s['reached_share']:.1f}% reached the goal, "
          f"{100 * s['entered_share']:.1f}% entered a zone, median time to goal {s['time_to_goal_median']:.2f} s")

    fit = iv.learn(SCENES / "paper_fig9.toml", starts=STARTS)
    for kind in fit.result.config.models:
        m = fit[kind]
        print(f"{kind}: test angle error {m['test_angle_error_deg']:.2f}°, mean deviation from the teacher "
              f"{m['mean_deviation']:.3f} m, goal {'reached' if m['reached_goal'] else 'missed'}")

    fig = Figure(figsize=(13, 5))
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    swept.plot(left)
    fit.plot(right)
    path = out / "02_sweep_and_learn.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
