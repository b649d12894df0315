"""Run and plot

Run the default scene headless, change one parameter the way ``--set`` does, and draw both runs.

Features:

* ``iv.load_scene`` and ``scene.with_({"TABLE.KEY": value})`` (validated like the file)
* ``iv.run`` and its ``summary``: the numbers of ``ispace-viz run SCENE --json``
* ``RunResult.plot`` onto your own matplotlib Axes, saved as a PNG without a display

Usage: ``python examples/01_run_and_plot.py [--out DIR]`` (default: a new temporary folder).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import ispace_viz as iv

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def describe(label: str, run: iv.RunResult) -> str:
    """One line: how the run ended, its switch count and its closest approach to a zone."""
    s = run.summary
    if s["reached_goal"]:
        end = f"reached the goal at {s['time_to_goal']:.2f} s"
    else:
        end = f"{s['end_reason']} at {s['duration']:.2f} s"
    return f"{label}: {end}, {s['switch_count']} switches, min clearance {s['min_clearance']:.3f} m"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="folder for the figure (default: a temporary one)")
    out = ap.parse_args().out or Path(tempfile.mkdtemp(prefix="ispace_viz_example_"))
    out.mkdir(parents=True, exist_ok=True)

    scene = iv.load_scene(SCENES / "two_ellipses_passage.toml")
    smooth = iv.run(scene)  # the paper's Fig 8b: a boundary layer δ around the equidistant line
    hard = iv.run(scene.with_({"field.boundary_layer": 0.0}))  # Fig 8a: the hard switch
    print(describe(f"δ = {scene.scene.field.boundary_layer:g} m", smooth))
    print(describe("δ = 0 m", hard))

    fig = Figure(figsize=(12, 5))
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    smooth.plot(left)
    hard.plot(right)
    path = out / "01_run_and_plot.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
