"""Intelligent Space behaviour learning (paper §3; docs/learn.md).

The space traces a teacher robot, computes range scans from its map at the traced poses, fits
the PBG (eq 1–2) and VFB (eq 3–6) neuro-fuzzy guiding models by ridge least squares and replays
them in closed loop with the same tricycle and steering law. Pure numpy; no viser.
"""

from ispace_viz.learn.pipeline import (  # noqa: E402  (the public entry points)
    Cancelled,
    LearnConfig,
    LearnResult,
    ReplayLoadError,
    learn_scene,
)
from ispace_viz.learn.scan import range_scan, scan_angles  # noqa: E402

__all__ = ["Cancelled", "LearnConfig", "LearnResult", "ReplayLoadError", "learn_scene", "range_scan",
           "scan_angles"]
