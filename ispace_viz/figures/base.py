"""What a paper figure is here, and how it becomes NAME.png, NAME.svg and NAME.json.

A :class:`FigureSpec` keeps the three parts apart so each can be checked on its own:
``compute()`` measures (through the product's engine) and returns a :class:`Measured` — the
numbers (JSON), the arrays to draw and a one-line account of what was measured; ``judge(numbers)``
decides from the numbers alone whether the paper's claim held (and why not); ``draw(fig, m)``
paints a matplotlib Figure. :func:`render` runs them and writes the files; the caption on the
picture and in the JSON states the claim, the measurement and the verdict.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ispace_viz.jsonout import dumps

#: ``progress(fraction 0..1, message)``: what a figure's ``compute`` may report while it measures.
Progress = Callable[[float, str], None]

#: Picture size: inches at DPI (1500 × 1000 px in the PNG).
SIZE_IN = (15.0, 10.0)
DPI = 100


@dataclass
class Measured:
    """What ``compute()`` measured.

    Attributes:
        numbers: everything the verdict and the caption use (JSON-able; goes to NAME.json).
        measured: one or two sentences of what was measured, for the caption.
        data: arrays for the drawing only (not saved).
    """

    numbers: dict[str, Any]
    measured: str
    data: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class FigureSpec:
    """One paper figure.

    Attributes:
        name: file stem and ``--only`` name (e.g. "fig6_long_wall").
        title: the heading on the picture.
        claim: the paper's claim, in its words where possible.
        compute: measures it from the shipped scenes (its arguments: the scenes folder and a
            :data:`Progress` or None, told of the long stages); returns :class:`Measured`.
        judge: numbers → (holds, reason); the reason says which condition failed ("" when it held).
        draw: paints ``Measured`` into a matplotlib Figure (caption excluded).
    """

    name: str
    title: str
    claim: str
    compute: Callable[[Path, Progress | None], Measured]
    judge: Callable[[dict], tuple[bool, str]]
    draw: Callable[[Any, Measured], None]


@dataclass
class FigureResult:
    """A rendered figure: its files, claim, verdict and numbers."""

    name: str
    title: str
    claim: str
    measured: str
    holds: bool
    reason: str
    numbers: dict
    png: str
    svg: str
    json: str
    seconds: float = 0.0

    @property
    def caption(self) -> str:
        return caption(self.claim, self.measured, self.holds, self.reason)

    def summary(self) -> dict:
        """The entry of ``ispace-viz figures --json``."""
        return {"name": self.name, "png": self.png, "svg": self.svg, "json": self.json, "claim": self.claim,
                "measured": self.measured, "holds": self.holds, "reason": self.reason, "caption": self.caption,
                "numbers": self.numbers}


def caption(claim: str, measured: str, holds: bool, reason: str) -> str:
    verdict = "Holds." if holds else f"Does NOT hold: {reason}"
    return f"Paper: {claim}\nMeasured: {measured}\n{verdict}"


def checks(*conditions: tuple[bool, str]) -> tuple[bool, str]:
    """(all held, "; ".join of the descriptions of those that did not) for judge functions."""
    failed = [text for ok, text in conditions if not ok]
    return not failed, "; ".join(failed)


def load(scenes_dir: Path, name: str):
    """The shipped scene ``name`` (a LoadedScene: ``.scene`` and the file's ``.raw`` tables)."""
    from ispace_viz.scene import load_scene

    return load_scene(Path(scenes_dir) / f"{name}.toml")


def learn_config(loaded, **changes):
    """The learner's settings as ``ispace-viz learn`` takes them: LearnConfig, then the scene's
    ``[learn]`` table, then ``changes``."""
    from dataclasses import replace

    from ispace_viz.learn.pipeline import LearnConfig, config_from_scene

    cfg = LearnConfig(**config_from_scene(loaded.raw.get("learn", {}), loaded.scene.source))
    return replace(cfg, **changes)


def render(spec: FigureSpec, out_dir: str | Path, scenes_dir: str | Path,
           progress: Progress | None = None) -> FigureResult:
    """Compute, judge, draw and write ``NAME.png``, ``NAME.svg`` and ``NAME.json`` into out_dir
    (``progress``: the measuring to 90%, then "drawing")."""
    import time

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    m = spec.compute(Path(scenes_dir), None if progress is None else lambda f, msg: progress(0.9 * f, msg))
    if progress is not None:
        progress(0.9, "drawing")
    holds, reason = spec.judge(m.numbers)
    fig = Figure(figsize=SIZE_IN, dpi=DPI)
    FigureCanvasAgg(fig)  # the Agg canvas: no GUI backend, no pyplot state
    spec.draw(fig, m)
    text = caption(spec.claim, m.measured, holds, reason)
    wrapped = "\n".join(textwrap.fill(line, 190) for line in text.split("\n"))
    fig.suptitle(spec.title, fontsize=15, fontweight="bold", y=0.985)
    fig.text(0.012, 0.012, wrapped, fontsize=9.5, va="bottom", ha="left", family="DejaVu Sans",
             color="#14532d" if holds else "#7f1d1d",
             bbox={"boxstyle": "round,pad=0.5", "fc": "#f0fdf4" if holds else "#fef2f2", "ec": "#d4d4d4"})
    png, svg, js = (out / f"{spec.name}.{ext}" for ext in ("png", "svg", "json"))
    fig.savefig(png, dpi=DPI)
    fig.savefig(svg)
    res = FigureResult(spec.name, spec.title, spec.claim, m.measured, bool(holds), reason, m.numbers, str(png),
                       str(svg), str(js), time.perf_counter() - t0)
    record = {k: v for k, v in res.summary().items()}
    record["title"] = spec.title
    js.write_text(dumps(record, indent=1) + "\n", encoding="utf-8")
    return res
