"""Intelligent Space behaviour learning (paper §3; docs/learn.md).

The space traces a teacher robot, computes range scans from its map at the traced poses, fits
the PBG (eq 1–2) and VFB (eq 3–6) neuro-fuzzy guiding models by ridge least squares and replays
them in closed loop with the same tricycle and steering law. Pure numpy; no viser.
"""

# The public entry points, imported when first used (PEP 562): the live sandbox imports
# ``learn.scan`` for its scan lines and must not load the learner with it (start-up, issue 23).
_LAZY = {"Cancelled": "pipeline", "LearnConfig": "pipeline", "LearnResult": "pipeline", "ReplayLoadError": "pipeline",
         "learn_scene": "pipeline", "range_scan": "scan", "scan_angles": "scan"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"ispace_viz.learn.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'ispace_viz.learn' has no attribute {name!r}")


__all__ = ["Cancelled", "LearnConfig", "LearnResult", "ReplayLoadError", "learn_scene", "range_scan",
           "scan_angles"]
