"""The walker and Intelligent-Space tables of a scene file: ``[[walker]]`` and ``[space]``.

Called by :func:`ispace_viz.scene.parse_scene` with its checker (anything with ``fail``, ``keys``,
``number``, ``pair`` and ``table``), so every problem is the same one-line ``SceneError`` naming
the file and the key, e.g. ``walker[0].habit: must be one of … (did you mean 'keep-left'?)``.
"""

from __future__ import annotations

import difflib
import math
from typing import Any, Protocol

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, inside
from ispace_viz.core.world import HABITS, PREDICT_MODES, RobotConfig, SpaceConfig, WalkerConfig


class Checker(Protocol):
    def fail(self, key: str, msg: str) -> Exception: ...
    def keys(self, table: dict, kind: str, path: str) -> None: ...
    def table(self, data: dict, key: str) -> dict: ...
    def number(self, t: dict, key: str, path: str, default: float, **kw: Any) -> float: ...
    def pair(self, t: dict, key: str, path: str, **kw: Any) -> tuple[float, float]: ...


def _choice(ck: Checker, value: Any, allowed: tuple[str, ...], key: str) -> str:
    """A value from a fixed list, or one line naming the key with a did-you-mean."""
    if value not in allowed:
        hint = difflib.get_close_matches(str(value), allowed, n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else ""
        raise ck.fail(key, f"must be one of {', '.join(allowed)} (got {value!r}){extra}")
    return str(value)


def parse_walkers(ck: Checker, data: dict, min_length: float = 1e-3) -> tuple[WalkerConfig, ...]:
    """The ``[[walker]]`` tables (values only; placement is checked by :func:`check_walkers`)."""
    raw = ck.tables(data, "walker")
    out = []
    for i, w in enumerate(raw):
        p = f"walker[{i}]"
        ck.keys(w, "walker", p)
        axes = ck.pair(w, "axes", p, positive=True, default=[0.6, 0.4])
        radius = ck.number(w, "radius", p, 0.25, positive=True, at_least=min_length)
        if radius > min(axes):
            raise ck.fail(f"{p}.radius", f"{radius:g} m: the body must fit inside the security ellipse "
                          f"(≤ {min(axes):g} m, the smaller of axes)")
        out.append(WalkerConfig(start=ck.pair(w, "start", p), goal=ck.pair(w, "goal", p),
                                speed=ck.number(w, "speed", p, 0.6, positive=True),
                                habit=_choice(ck, w.get("habit", "keep-left"), HABITS, f"{p}.habit"),
                                axes=axes, radius=radius))
    return tuple(out)


def parse_space(ck: Checker, data: dict) -> SpaceConfig:
    t = ck.table(data, "space")
    return SpaceConfig(predict=_choice(ck, t.get("predict", "none"), PREDICT_MODES, "space.predict"),
                       horizon=ck.number(t, "horizon", "space", 3.0, nonneg=True))


def check_walkers(ck: Checker, walkers: tuple[WalkerConfig, ...], obstacles: list[SecurityEllipse],
                   robot: RobotConfig, room: tuple[float, float]) -> None:
    """Each walker's start and goal inside the room and outside every zone; bodies apart at the start."""
    W, D = room
    ells = EllipseArrays.of(obstacles) if obstacles else None
    for i, w in enumerate(walkers):
        for key, pt in (("start", w.start), ("goal", w.goal)):
            where = f"walker[{i}].{key}"
            if not (0 <= pt[0] <= W and 0 <= pt[1] <= D):
                raise ck.fail(where, f"{list(pt)} is outside the room [0, {W:g}] × [0, {D:g}]")
            if ells is not None:
                hit = np.nonzero(inside(np.array([pt]), ells)[0])[0]
                if hit.size:
                    raise ck.fail(where, f"{list(pt)} is inside the security ellipse of obstacle[{int(hit[0])}]")
        if math.hypot(w.start[0] - w.goal[0], w.start[1] - w.goal[1]) <= w.radius:
            raise ck.fail(f"walker[{i}].goal", f"{list(w.goal)} is within the walker's body of its start")
        gap = math.hypot(w.start[0] - robot.start[0], w.start[1] - robot.start[1]) - w.radius - robot.radius
        if gap <= 0:
            raise ck.fail(f"walker[{i}].start", f"{list(w.start)}: the walker's body overlaps the robot's at the start")
        for j in range(i):
            o = walkers[j]
            if math.hypot(w.start[0] - o.start[0], w.start[1] - o.start[1]) <= w.radius + o.radius:
                raise ck.fail(f"walker[{i}].start", f"{list(w.start)}: the body overlaps walker[{j}]'s at the start")
