"""The walker and Intelligent-Space tables of a scene file: ``[[walker]]`` and ``[space]``.

Called by :func:`ispace_viz.scene.parse_scene` with its :class:`~ispace_viz.scene_checker.Checker`,
so every problem is the same one-line ``SceneError`` naming the file and the key, e.g.
``walker[0].habit: must be one of … (did you mean 'keep-left'?)``, and every problem is recorded
(a check that reads a bad key is skipped).
"""

from __future__ import annotations

import csv
import difflib
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, inside
from ispace_viz.core.walkers import Track
from ispace_viz.core.world import HABITS, NAVIGATION_MODES, PREDICT_MODES, RobotConfig, SpaceConfig, WalkerConfig
from ispace_viz.scene_checker import Checker


def _choice(ck: Checker, value: Any, allowed: tuple[str, ...], key: str) -> str:
    """A value from a fixed list, or one problem naming the key with a did-you-mean (then the first)."""
    if value not in allowed:
        hint = difflib.get_close_matches(str(value), allowed, n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else ""
        ck.report(key, f"must be one of {', '.join(allowed)} (got {value!r}){extra}")
        return allowed[0]
    return str(value)


#: Keys a walker from a trajectory takes from its file instead (they would contradict it).
FILE_OWNED = ("start", "goal", "waypoints", "speed", "habit", "reactive")


def read_track(path: str | Path, agent: str | None = None, shown: str | None = None) -> Track:
    """A trajectory file: CSV with a header naming ``t``, ``x``, ``y`` (s, m; other columns ignored),
    one row per sample, t strictly increasing; with an ``id`` column, the rows of ``agent`` only.

    Raises:
        ValueError: one line naming the file (as ``shown``, default the path) and what is wrong.
    """
    name = shown or str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{name}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{name}: cannot read ({e.__class__.__name__})") from None
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise ValueError(f"{name}: empty file (expected a header t,x,y and one row per sample)")
    head = [c.strip().lower() for c in rows[0]]
    for col in ("t", "x", "y"):
        if col not in head:
            raise ValueError(f"{name}: missing column '{col}' (the header must name t, x, y; got {','.join(head)})")
    it, ix, iy = head.index("t"), head.index("x"), head.index("y")
    iid = head.index("id") if "id" in head else None
    if iid is None and agent is not None:
        raise ValueError(f"{name}: has no id column, but agent = {agent!r} was given")
    data = []
    agents: list[str] = []
    for k, r in enumerate(rows[1:], start=2):
        if len(r) < len(head):
            raise ValueError(f"{name}: line {k}: {len(r)} values, the header has {len(head)}")
        if iid is not None:
            a = r[iid].strip()
            if a not in agents:
                agents.append(a)
            if a != agent:
                continue
        vals = []
        for col, i in (("t", it), ("x", ix), ("y", iy)):
            try:
                v = float(r[i])
            except ValueError:
                raise ValueError(f"{name}: line {k}: {col} = {r[i].strip()!r} is not a number") from None
            if not math.isfinite(v):
                raise ValueError(f"{name}: line {k}: {col} = {r[i].strip()} is not a finite number")
            vals.append(v)
        data.append((k, *vals))
    if iid is not None and agent is None:
        raise ValueError(f"{name}: has an id column: give the walker's agent (one of {', '.join(agents[:8])}"
                         f"{', …' if len(agents) > 8 else ''})")
    if not data:
        what = f"no rows of agent {agent!r} (ids: {', '.join(agents[:8])})" if iid is not None else "no samples"
        raise ValueError(f"{name}: {what}")
    for (_, t0, _, _), (k, t1, _, _) in zip(data, data[1:], strict=False):
        if not t1 > t0:
            raise ValueError(f"{name}: line {k}: t = {t1:g} s does not increase (after {t0:g} s)")
    arr = np.array([d[1:] for d in data])
    return Track.of(arr[:, 0], arr[:, 1:], str(path), agent)


def _track(ck: Checker, w: dict, key: str, p: str, base: Path) -> Track | None:
    """The walker's ``key`` file as a Track, or None after reporting the problem (one line: the file
    and what is wrong)."""
    value = w[key]
    if not isinstance(value, str) or not value.strip():
        ck.report(f"{p}.{key}", "must be a file name (CSV with columns t, x, y)")
        return None
    agent = w.get("agent")
    if agent is not None and (isinstance(agent, bool) or not isinstance(agent, (str, int))):
        ck.report(f"{p}.agent", "must be an id (a string or an integer) of the file's id column")
        return None
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = base / path
    try:
        return read_track(path, None if agent is None else str(agent), shown=value)
    except ValueError as e:
        ck.report(f"{p}.{key}", str(e))
        return None


def _waypoints(ck: Checker, w: dict, p: str) -> tuple[tuple[float, float], ...] | None:
    v = w["waypoints"]
    ok = isinstance(v, list) and len(v) >= 1 and all(
        isinstance(q, list) and len(q) == 2 and all(_num(c) for c in q) for q in v)
    if not ok:
        ck.report(f"{p}.waypoints", "must be a list of points [[x, y], …] (at least one)")
        return None
    return tuple((float(q[0]), float(q[1])) for q in v)


def _num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def parse_walkers(ck: Checker, data: dict, min_length: float = 1e-3,
                  base_dir: str | Path = ".") -> tuple[WalkerConfig, ...]:
    """The ``[[walker]]`` tables (values only; placement is checked by :func:`check_walkers`).

    A walker is generated (``start`` and ``goal`` or ``waypoints``; it walks by its ``habit``,
    ``reactive = false``: blind to the robot) or comes from a file (``trajectory``, relative to
    ``base_dir``, the scene file's folder). ``habit_trace`` is a separate file the space may learn
    the walker's habit from. A walker whose file is bad is kept as a placeholder (its
    ``trajectory`` key is bad: :func:`check_walkers` skips it), so every index stays the file's.
    """
    base = Path(base_dir)
    out = []
    for i, w in enumerate(ck.tables(data, "walker")):
        p = f"walker[{i}]"
        ck.keys(w, "walker", p)
        axes = ck.pair(w, "axes", p, positive=True, default=[0.6, 0.4])
        radius = ck.number(w, "radius", p, 0.25, positive=True, at_least=min_length)
        if ck.ok(f"{p}.axes", f"{p}.radius") and radius > min(axes):
            ck.report(f"{p}.radius", f"{radius:g} m: the body must fit inside the security ellipse "
                      f"(≤ {min(axes):g} m, the smaller of axes)")
        habit_track = _track(ck, w, "habit_trace", p, base) if "habit_trace" in w else None
        if "trajectory" in w:
            for k in FILE_OWNED:
                if k in w:
                    ck.report(f"{p}.{k}", "a walker from a trajectory takes its path from the file "
                              "(remove the key, or the trajectory)")
            track = _track(ck, w, "trajectory", p, base)
            if track is None:
                out.append(WalkerConfig(start=(0.0, 0.0), goal=(1.0, 0.0), axes=axes, radius=radius))
                continue
            ts, xy = track.arrays
            length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(ts) > 1 else 0.0
            speed = length / (ts[-1] - ts[0]) if len(ts) > 1 and length > 0 else 0.6
            out.append(WalkerConfig(start=track.start, goal=track.end, speed=float(speed), axes=axes, radius=radius,
                                    reactive=False, track=track, habit_track=habit_track))
            continue
        if "agent" in w and "habit_trace" not in w:
            ck.report(f"{p}.agent", "only with trajectory or habit_trace (it picks the rows of a file's id column)")
        start = (0.0, 0.0)
        if "start" not in w:
            ck.report(f"{p}.start", "missing required key (or give a trajectory)")
        else:
            start = ck.pair(w, "start", p)
        route: tuple[tuple[float, float], ...] = ((1.0, 0.0),)
        if ("goal" in w) == ("waypoints" in w):
            ck.report(f"{p}.goal", "give exactly one of goal and waypoints" if "goal" in w
                      else "missing required key (or give waypoints)")
        elif "waypoints" in w:
            route = _waypoints(ck, w, p) or route
        else:
            route = (ck.pair(w, "goal", p),)
        reactive = ck.boolean(w, "reactive", p, True)
        out.append(WalkerConfig(start=start, goal=route[-1], via=route[:-1],
                                speed=ck.number(w, "speed", p, 0.6, positive=True),
                                habit=_choice(ck, w.get("habit", "keep-left"), HABITS, f"{p}.habit"),
                                axes=axes, radius=radius, reactive=reactive, habit_track=habit_track))
    return tuple(out)


def parse_space(ck: Checker, data: dict) -> SpaceConfig:
    t = ck.table(data, "space")
    return SpaceConfig(predict=_choice(ck, t.get("predict", "none"), PREDICT_MODES, "space.predict"),
                       horizon=ck.number(t, "horizon", "space", 3.0, nonneg=True),
                       observe_seconds=ck.number(t, "observe_seconds", "space", SpaceConfig.observe_seconds,
                                                 positive=True),
                       navigation=_choice(ck, t.get("navigation", "field"), NAVIGATION_MODES, "space.navigation"))


def check_walkers(ck: Checker, walkers: tuple[WalkerConfig, ...], obstacles: list[SecurityEllipse],
                   robot: RobotConfig, room: tuple[float, float]) -> None:
    """Each walker's start, waypoints and goal inside the room and outside every zone (a file
    walker's every sample inside the room); bodies apart at the start."""
    W, D = room
    good = [j for j in range(len(obstacles)) if ck.ok(f"obstacle[{j}]")]
    ells = EllipseArrays.of([obstacles[j] for j in good]) if good else None
    for i, w in enumerate(walkers):
        p = f"walker[{i}]"
        if not ck.ok(f"{p}.trajectory", f"{p}.habit_trace"):
            continue  # a bad file: a placeholder, nothing to check
        for key, tr in (("trajectory", w.track), ("habit_trace", w.habit_track)):
            if tr is None or not ck.ok("room.size"):
                continue
            _, xy = tr.arrays
            outside = ~((xy[:, 0] >= 0) & (xy[:, 0] <= W) & (xy[:, 1] >= 0) & (xy[:, 1] <= D))
            if outside.any():
                k = int(np.argmax(outside))
                ck.report(f"{p}.{key}", f"{Path(tr.source).name}: sample {k + 1} (t = {tr.t[k]:g} s) at "
                          f"({xy[k, 0]:g}, {xy[k, 1]:g}) is outside the room [0, {W:g}] × [0, {D:g}]")
        if w.scripted:
            gap = math.hypot(w.start[0] - robot.start[0], w.start[1] - robot.start[1]) - w.radius - robot.radius
            if ck.ok(f"{p}.trajectory", f"{p}.radius", "robot.start", "robot.radius") and gap <= 0:
                ck.report(f"{p}.trajectory", f"its first point {list(w.start)}: the walker's body overlaps the "
                          "robot's at the start")
            continue
        points = [("start", w.start)]
        points += [(f"waypoints[{j}]", q) for j, q in enumerate(w.via)]
        points += [(f"waypoints[{len(w.via)}]" if w.via else "goal", w.goal)]
        for key, pt in points:
            where = f"{p}.{key}"
            if not ck.ok(where, "room.size", f"{p}.waypoints", f"{p}.goal" if key != "start" else where):
                continue
            if not (0 <= pt[0] <= W and 0 <= pt[1] <= D):
                ck.report(where, f"{list(pt)} is outside the room [0, {W:g}] × [0, {D:g}]")
            elif ells is not None:
                hit = np.nonzero(inside(np.array([pt]), ells)[0])[0]
                if hit.size:
                    ck.report(where, f"{list(pt)} is inside the security ellipse of obstacle[{good[int(hit[0])]}]")
        body = (f"{p}.start", f"{p}.radius")
        first = w.via[0] if w.via else w.goal
        route_ok = ck.ok(f"{p}.goal", f"{p}.waypoints")
        if ck.ok(*body) and route_ok and math.hypot(w.start[0] - first[0], w.start[1] - first[1]) <= w.radius:
            ck.report(f"{p}.waypoints[0]" if w.via else f"{p}.goal",
                      f"{list(first)} is within the walker's body of its start")
        gap = math.hypot(w.start[0] - robot.start[0], w.start[1] - robot.start[1]) - w.radius - robot.radius
        if ck.ok(*body, "robot.start", "robot.radius") and gap <= 0:
            ck.report(f"{p}.start", f"{list(w.start)}: the walker's body overlaps the robot's at the start")
        for j in range(i):
            o = walkers[j]
            if o.scripted or not ck.ok(f"walker[{j}].trajectory"):
                continue
            apart = math.hypot(w.start[0] - o.start[0], w.start[1] - o.start[1]) > w.radius + o.radius
            if ck.ok(*body, f"walker[{j}].start", f"walker[{j}].radius") and not apart:
                ck.report(f"{p}.start", f"{list(w.start)}: the body overlaps walker[{j}]'s at the start")
