"""A seeded family of random rooms: scene ``i`` depends only on the seed and ``i``.

Each scene draws from its own generator, ``SeedSequence(seed, spawn_key=(i,))`` (the i-th child
that ``SeedSequence(seed).spawn`` would give), so scene 17 is the same whether it is made alone,
in a list of 200 or on another machine. Only valid scenes come out: every security ellipse lies
inside the room at least ``gap`` m from each wall's margin line (the scene default
``[room] wall_margin`` inside the wall, where the field's wall boundary lies, so the boundary layer
is not clamped for walls) and from every other ellipse, and the start and
the goal are at least ``gap`` m outside every ellipse (and not within the goal tolerance of each
other). The result is the raw TOML tables of a scene file, so that ``[set]`` and ``[vary]`` apply
to it with the same machinery as ``ispace-viz run --set`` and the scene loader validates it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, ellipse_gap, signed_distances
from ispace_viz.core.world import WallConfig

#: Draws per zone (and per start/goal point) before the whole scene is drawn again.
DRAWS_PER_ITEM = 200
#: Fresh attempts at a whole scene before the family is declared infeasible.
SCENE_ATTEMPTS = 50
#: Start and goal stay this far from the walls, m.
WALL_MARGIN_M = 0.5
#: The goal tolerance the family's scenes use (the scene loader's default), m.
GOAL_TOLERANCE_M = 0.15


class FamilyInfeasible(ValueError):
    """The family's room is too small for its zones (no valid scene found)."""


@dataclass(frozen=True)
class FamilySpec:
    """What the ``[family]`` table of a study file describes.

    Attributes:
        count: number of scenes.
        seed: the family's seed (an integer ≥ 0).
        room: (width, depth) of every room, m.
        zones: (min, max) security zones per scene, inclusive.
        axes: (min, max) range of each semi-axis of a security ellipse, m.
        gap: smallest distance between two ellipses, an ellipse and a wall's margin line (the
            default ``[room] wall_margin`` inside the wall), and start/goal and an ellipse, m.
    """

    count: int
    seed: int
    room: tuple[float, float]
    zones: tuple[int, int]
    axes: tuple[float, float] = (0.3, 1.5)
    gap: float = 0.4


def scene_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of scene ``index``: independent of every other scene and of the split."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def _half_extent(a: float, b: float, angle: float) -> tuple[float, float]:
    """Half-width and half-height of the bounding box of an ellipse rotated by angle."""
    c, s = math.cos(angle), math.sin(angle)
    return math.sqrt((a * c) ** 2 + (b * s) ** 2), math.sqrt((a * s) ** 2 + (b * c) ** 2)


def _draw_zone(rng: np.random.Generator, spec: FamilySpec, placed: list[SecurityEllipse]) -> SecurityEllipse | None:
    W, D = spec.room
    edge = WallConfig.margin + spec.gap  # from the wall: its margin line, then the gap
    for _ in range(DRAWS_PER_ITEM):
        a, b = sorted((float(v) for v in rng.uniform(spec.axes[0], spec.axes[1], 2)), reverse=True)
        angle = float(rng.uniform(0.0, math.pi))
        hx, hy = _half_extent(a, b, angle)
        if 2 * (hx + edge) > W or 2 * (hy + edge) > D:
            continue
        cx = float(rng.uniform(edge + hx, W - edge - hx))
        cy = float(rng.uniform(edge + hy, D - edge - hy))
        e = SecurityEllipse.make((cx, cy), (a, b), angle)
        if all(ellipse_gap(e, o) >= spec.gap and ellipse_gap(o, e) >= spec.gap for o in placed):
            return e
    return None


def _draw_free_point(rng: np.random.Generator, spec: FamilySpec, zones: list[SecurityEllipse],
                     away_from: tuple[float, float] | None = None) -> tuple[float, float] | None:
    W, D = spec.room
    m = min(WALL_MARGIN_M, W / 4, D / 4)
    ells = EllipseArrays.of(zones) if zones else None
    for _ in range(DRAWS_PER_ITEM):
        p = (float(rng.uniform(m, W - m)), float(rng.uniform(m, D - m)))
        if away_from is not None and math.hypot(p[0] - away_from[0], p[1] - away_from[1]) <= 2 * GOAL_TOLERANCE_M:
            continue
        if ells is None or float(signed_distances(np.array([p]), ells)[0].min()) >= spec.gap:
            return p
    return None


def family_scene(spec: FamilySpec, index: int, name: str = "family") -> dict:
    """The raw TOML tables of scene ``index`` of the family (valid by construction).

    Raises:
        FamilyInfeasible: no valid scene was found in :data:`SCENE_ATTEMPTS` attempts.
    """
    rng = scene_rng(spec.seed, index)
    k = int(rng.integers(spec.zones[0], spec.zones[1] + 1))
    for _ in range(SCENE_ATTEMPTS):
        zones: list[SecurityEllipse] = []
        for _ in range(k):
            e = _draw_zone(rng, spec, zones)
            if e is None:
                break
            zones.append(e)
        if len(zones) < k:
            continue
        goal = _draw_free_point(rng, spec, zones)
        start = _draw_free_point(rng, spec, zones, away_from=goal) if goal is not None else None
        if goal is None or start is None:
            continue
        return {
            "name": f"{name}-{index:04d}",
            "room": {"size": [float(spec.room[0]), float(spec.room[1])]},
            "robot": {"start": list(start)},
            "goal": {"position": list(goal), "tolerance": GOAL_TOLERANCE_M},
            "obstacle": [{"center": [e.center[0], e.center[1]], "axes": [e.a, e.b],
                          "angle_deg": math.degrees(e.angle)} for e in zones],
        }
    raise FamilyInfeasible(
        f"found no valid scene with {k} zones of semi-axes {spec.axes[0]:g}–{spec.axes[1]:g} m and gaps "
        f"≥ {spec.gap:g} m in a {spec.room[0]:g} × {spec.room[1]:g} m room (scene {index}); "
        "use a larger room, fewer or smaller zones or a smaller gap")
