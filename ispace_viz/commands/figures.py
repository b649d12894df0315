"""``ispace-viz figures``: regenerate the paper's figures from the product (issue 11).

Each figure is computed through the product's own engine, judged from its numbers and drawn with
matplotlib (Agg, imported only here, when the command runs): NAME.png, NAME.svg and NAME.json
(claim, measurement, ``holds``, numbers) in ``--out``. A claim that does not hold is still drawn,
with ``holds: false`` and the reason in its caption; the exit status is 0 either way. Progress
goes to stderr: a rich bar on a terminal (through each figure's long stages), otherwise one line
per figure as it starts.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ispace_viz.commands.progress import ProgressReporter
from ispace_viz.commands.tables import wrap
from ispace_viz.figures import NAMES, figure_spec
from ispace_viz.jsonout import dumps
from ispace_viz.scene import SceneError

HELP = "regenerate the paper's figures (PNG + SVG + JSON with the claim, the numbers and whether it held)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="figures", metavar="DIR", help="output folder (default ./figures)")
    p.add_argument("--only", nargs="+", action="extend", default=None, metavar="NAME",
                   help=f"only these figures (of {', '.join(NAMES)})")
    p.add_argument("--scenes", default=None, metavar="DIR",
                   help="the scenes folder (default: the shipped scenes/)")
    p.add_argument("--json", action="store_true",
                   help='print {"figures": [{"name", "png", "claim", "holds", "numbers", …}]} on stdout')
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def selected(only: list[str] | None) -> list[str]:
    """The figure names to draw, in the paper's order; SceneError for an unknown name."""
    if not only:
        return list(NAMES)
    for name in only:
        if name not in NAMES:
            raise SceneError("--only", "", f"unknown figure {name!r} (expected some of {', '.join(NAMES)})")
    return [n for n in NAMES if n in only]


def _figure(message: str) -> str:
    """The figure a progress message is about ("[2/6] fig4_encounter" of "[2/6] fig4_encounter: …")."""
    return message.partition(":")[0]


def main(args: argparse.Namespace) -> int:
    from ispace_viz.app.support.paths import find_scenes_dir
    from ispace_viz.figures.base import render

    names = selected(args.only)
    scenes = Path(args.scenes) if args.scenes else find_scenes_dir()
    if not scenes.is_dir():
        raise SceneError("--scenes", str(scenes), "not a folder")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SceneError("--out", str(out), f"cannot create the folder ({e.strerror or e})") from None
    results = []
    t0 = time.perf_counter()
    # a rich bar on a terminal (through the long stages of Fig 4, the learning of Fig 6 and 9);
    # otherwise one line per figure, as it starts
    with ProgressReporter("figures", enabled=not args.quiet, phase=_figure,
                          plain=lambda _f, m, _s: f"{_figure(m)} …") as bar:
        for i, name in enumerate(names):
            head = f"[{i + 1}/{len(names)}] {name}"

            def step(frac: float, msg: str, i: int = i, head: str = head) -> None:
                bar((i + frac) / len(names), f"{head}: {msg}")

            bar(i / len(names), head)
            results.append(render(figure_spec(name), out, scenes, step))
        if bar.live:
            bar(1.0, f"{len(names)} figures")
    if args.json:
        print(dumps({"figures": [r.summary() for r in results]}))
        return 0
    width = max(len(r.name) for r in results)
    for r in results:
        verdict = "holds" if r.holds else "DOES NOT HOLD"
        print(f"{r.name:{width}}  {verdict:13}  {r.png}  ({r.seconds:.1f} s)")
        if not r.holds:
            print(wrap(f"{'':{width}}  reason: {r.reason}", width + 10))
    print(f"{len(results)} figures in {time.perf_counter() - t0:.1f} s → {out}/ (NAME.png, NAME.svg, NAME.json)")
    return 0
