"""The small study text the study tests run (2×4×4 starts, a few seconds of simulated time)."""

from __future__ import annotations


def tiny_study(name: str, count: int, seed: int, duration_s: float) -> str:
    """A study file's text: ``count`` random 8 × 6 m rooms with 1–3 zones, a 4×4×1 sweep,
    δ = 0 and 0.3 m."""
    return f"""
name = "{name}"
[family]
count = {count}
seed = {seed}
room = [8.0, 6.0]
zones = [1, 3]
[sweep]
grid = 4
headings = 1
[set]
"sim.duration" = {duration_s}
[vary]
"field.boundary_layer" = [0.0, 0.3]
"""
