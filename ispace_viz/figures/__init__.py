"""The paper, figure by figure: ``ispace-viz figures`` (issue 11).

Each figure is one module here with a ``FIGURE`` (:class:`~ispace_viz.figures.base.FigureSpec`):
the paper's claim, a ``compute()`` that measures it through the product's own engine (core runs,
the learn pipeline, the range scan), a ``judge(numbers)`` that decides from those numbers alone
whether the claim held, and a ``draw``. :func:`ispace_viz.figures.base.render` writes NAME.png,
NAME.svg and NAME.json. A new figure (Fig 4, the walkers' encounter) is one more module and one
more name in :data:`FIGURE_MODULES`.

Importing this package is cheap: matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

import importlib

#: Figure name → module (under ispace_viz.figures), in the paper's order.
FIGURE_MODULES: dict[str, str] = {
    "fig3_styles": "fig3_styles",
    "fig5_scan": "fig5_scan",
    "fig6_long_wall": "fig6_long_wall",
    "fig8_boundary_layer": "fig8_boundary_layer",
    "fig9_replays": "fig9_replays",
}

NAMES: tuple[str, ...] = tuple(FIGURE_MODULES)


def figure_spec(name: str):
    """The :class:`~ispace_viz.figures.base.FigureSpec` of a figure name (KeyError if unknown)."""
    mod = importlib.import_module(f"ispace_viz.figures.{FIGURE_MODULES[name]}")
    return mod.FIGURE
