"""The walker and Intelligent-Space tables of a scene file: ``[[walker]]`` and ``[space]``.

Called by :func:`ispace_viz.scene.parse_scene` with its :class:`~ispace_viz.scene_checker.Checker`,
so every problem is the same one-line ``SceneError`` naming the file and the key, e.g.
``walker[0].habit: must be one of … (did you mean 'keep-left'?)``, and every problem is recorded
(a check that reads a bad key is skipped).
"""

from __future__ import annotations

import difflib
import math
from typing import Any

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, inside
from ispace_viz.core.world import HABITS, PREDICT_MODES, RobotConfig, SpaceConfig, WalkerConfig
from ispace_viz.scene_checker import Checker


def _choice(ck: Checker, value: Any, allowed: tuple[str, ...], key: str) -> str:
    """A value from a fixed list, or one problem naming the key with a did-you-mean (then the first)."""
    if value not in allowed:
        hint = difflib.get_close_matches(str(value), allowed, n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else ""
        ck.report(key, f"must be one of {', '.join(allowed)} (got {value!r}){extra}")
        return allowed[0]
    return str(value)


def parse_walkers(ck: Checker, data: dict, min_length: float = 1e-3) -> tuple[WalkerConfig, ...]:
    """The ``[[walker]]`` tables (values only; placement is checked by :func:`check_walkers`)."""
    out = []
    for i, w in enumerate(ck.tables(data, "walker")):
        p = f"walker[{i}]"
        ck.keys(w, "walker", p)
        axes = ck.pair(w, "axes", p, positive=True, default=[0.6, 0.4])
        radius = ck.number(w, "radius", p, 0.25, positive=True, at_least=min_length)
        if ck.ok(f"{p}.axes", f"{p}.radius") and radius > min(axes):
            ck.report(f"{p}.radius", f"{radius:g} m: the body must fit inside the security ellipse "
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
    good = [j for j in range(len(obstacles)) if ck.ok(f"obstacle[{j}]")]
    ells = EllipseArrays.of([obstacles[j] for j in good]) if good else None
    for i, w in enumerate(walkers):
        p = f"walker[{i}]"
        for key, pt in (("start", w.start), ("goal", w.goal)):
            where = f"{p}.{key}"
            if not ck.ok(where, "room.size"):
                continue
            if not (0 <= pt[0] <= W and 0 <= pt[1] <= D):
                ck.report(where, f"{list(pt)} is outside the room [0, {W:g}] × [0, {D:g}]")
            elif ells is not None:
                hit = np.nonzero(inside(np.array([pt]), ells)[0])[0]
                if hit.size:
                    ck.report(where, f"{list(pt)} is inside the security ellipse of obstacle[{good[int(hit[0])]}]")
        body = (f"{p}.start", f"{p}.radius")
        if ck.ok(*body, f"{p}.goal") and math.hypot(w.start[0] - w.goal[0], w.start[1] - w.goal[1]) <= w.radius:
            ck.report(f"{p}.goal", f"{list(w.goal)} is within the walker's body of its start")
        gap = math.hypot(w.start[0] - robot.start[0], w.start[1] - robot.start[1]) - w.radius - robot.radius
        if ck.ok(*body, "robot.start", "robot.radius") and gap <= 0:
            ck.report(f"{p}.start", f"{list(w.start)}: the walker's body overlaps the robot's at the start")
        for j in range(i):
            o = walkers[j]
            apart = math.hypot(w.start[0] - o.start[0], w.start[1] - o.start[1]) > w.radius + o.radius
            if ck.ok(*body, f"walker[{j}].start", f"walker[{j}].radius") and not apart:
                ck.report(f"{p}.start", f"{list(w.start)}: the body overlaps walker[{j}]'s at the start")
