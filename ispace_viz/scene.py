"""Scene files: TOML (read with tomllib) → validated :class:`~ispace_viz.core.world.Scene`.

Every problem is one :class:`SceneError` line naming the file and the key, e.g.
``scenes/x.toml: obstacle[1].axes: must be two positive numbers``; the loader raises the first and
keeps them all in its ``problems`` (``ispace-viz check`` lists them). Overrides (``--set
TABLE.KEY=VALUE``) are applied to the raw tables before validation, so they are checked the
same way.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ispace_viz.core.control.law import LAWS, ControllerParams
from ispace_viz.core.field.navigation import build_field
from ispace_viz.core.field.walls import WALL_NAMES, ellipse_line_gaps, room_walls
from ispace_viz.core.field.zones import q_bound_notes
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, inside
from ispace_viz.core.geometry.gaps import overlap_message
from ispace_viz.core.world import FieldConfig, RobotConfig, Scene, SimConfig, WallConfig
from ispace_viz.scene_checker import MIN_LENGTH_M, Checker, SceneError
from ispace_viz.scene_checker import is_num as _is_num
from ispace_viz.scene_walkers import check_walkers, parse_space, parse_walkers

#: Allowed keys of each table (a contract: other tools write these files).
SCHEMA: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "room", "robot", "goal", "obstacle", "field", "controller", "sim", "learn", "walker",
         "space"),
    "room": ("size", "walls", "wall_margin"),
    "robot": ("start", "heading_deg", "wheelbase", "speed", "slowdown_radius", "min_speed", "radius"),
    "goal": ("position", "tolerance"),
    "obstacle": ("center", "axes", "angle_deg", "body_axes"),
    "field": ("q", "boundary_layer"),
    "controller": ("law", "amplitude_deg", "epsilon", "guard", "barrier_rate"),
    "sim": ("dt", "duration"),
    # LearnConfig fields a scene may set: the one list (learn.results.SCENE_KEYS, the learn CLI's options)
    "learn": ("teacher", "starts", "Z", "J", "r_max", "noise", "ridge", "seed"),
    "walker": ("start", "goal", "waypoints", "speed", "habit", "axes", "radius", "reactive", "trajectory", "agent",
               "habit_trace"),
    "space": ("predict", "horizon", "observe_seconds", "navigation"),
}
#: Limits on the time grid: dt ≥ MIN_DT_S and at most MAX_STEPS steps per run.
MIN_DT_S = 1e-5
MAX_STEPS = 10_000_000

REQUIRED = {"": ("room", "robot", "goal"), "room": ("size",), "robot": ("start",), "goal": ("position",),
            "obstacle": ("center", "axes")}  # a walker needs start + goal (or waypoints), or a trajectory


@dataclass(frozen=True)
class LoadedScene:
    scene: Scene
    warnings: tuple[str, ...]
    raw: dict


def distinct_digits(a: float, b: float, least: int = 3) -> tuple[str, str]:
    """a and b printed with the fewest significant digits (≥ least, ≤ 12) at which they differ."""
    for n in range(least, 13):
        sa, sb = f"{a:.{n}g}", f"{b:.{n}g}"
        if sa != sb:
            return sa, sb
    return sa, sb


def name_and_description(fail: Callable[[str, str], SceneError], data: dict, default_name: str) -> tuple[str, str]:
    """A scene's or study's top-level ``name`` (non-empty; ``default_name`` if absent) and
    ``description`` (a string; empty if absent); ``fail(key, message)`` makes the error."""
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise fail("name", "must be a non-empty string")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise fail("description", "must be a string")
    return name, desc


def parse_scene(data: dict, source: str, default_name: str = "scene",
                base_dir: str | Path | None = None) -> LoadedScene:
    """Validate raw TOML tables and build the scene.

    ``base_dir``: where a walker's relative ``trajectory`` path starts (default: the folder of
    ``source``).

    Raises:
        SceneError: the first problem; its ``problems`` holds every problem of the file (the
            checks that do not depend on a bad key all run).
    """
    if base_dir is None:
        base_dir = Path(source).parent
    ck = Checker(source, SCHEMA, REQUIRED)
    if not isinstance(data, dict):
        raise ck.fail("", "not a TOML document")
    ck.keys(data, "", "")
    try:
        name, desc = name_and_description(ck.fail, data, default_name)
    except SceneError as e:
        ck.report(e.key, e.message)
        name, desc = default_name, ""

    room_t = ck.table(data, "room")
    W, D = ck.pair(room_t, "size", "room", positive=True)
    walls = WallConfig(enabled=ck.boolean(room_t, "walls", "room", WallConfig.enabled),
                       margin=ck.number(room_t, "wall_margin", "room", WallConfig.margin, nonneg=True))
    if ck.ok("room") and walls.enabled and 2 * walls.margin >= min(W, D):
        ck.report("room.wall_margin", f"{walls.margin:g} m leaves no floor in a {W:g} × {D:g} m room")

    rt = ck.table(data, "robot")
    start = ck.pair(rt, "start", "robot")
    robot = RobotConfig(
        start=start,
        heading=math.radians(ck.number(rt, "heading_deg", "robot", 0.0)),
        wheelbase=ck.number(rt, "wheelbase", "robot", 0.5, positive=True, at_least=MIN_LENGTH_M),
        speed=ck.number(rt, "speed", "robot", 0.5, positive=True),
        slowdown_radius=ck.number(rt, "slowdown_radius", "robot", 0.5, nonneg=True),
        min_speed=ck.number(rt, "min_speed", "robot", 0.05, positive=True),
        radius=ck.number(rt, "radius", "robot", 0.3, positive=True),
    )

    gt = ck.table(data, "goal")
    goal = ck.pair(gt, "position", "goal")
    tol = ck.number(gt, "tolerance", "goal", 0.15, positive=True)

    obstacles = []
    for i, o in enumerate(ck.tables(data, "obstacle")):
        p = f"obstacle[{i}]"
        ck.keys(o, "obstacle", p)
        center = ck.pair(o, "center", p)
        axes = ck.pair(o, "axes", p, positive=True)
        ang = ck.number(o, "angle_deg", p, 0.0)
        body = ck.pair(o, "body_axes", p, positive=True) if "body_axes" in o else None
        if body is not None and ck.ok(f"{p}.axes", f"{p}.body_axes") and (body[0] > axes[0] or body[1] > axes[1]):
            ck.report(f"{p}.body_axes", "must fit inside the security ellipse (each ≤ axes)")
        obstacles.append(SecurityEllipse.make(center, axes, math.radians(ang), body))

    ft = ck.table(data, "field")
    qv = ft.get("q", "auto")
    q = None
    if _is_num(qv) and 0 < qv < 1:
        q = float(qv)
    elif qv != "auto" and ck.ok("field.q"):
        ck.report("field.q", f'must be "auto" or a number in (0, 1) (got {qv!r})')
    fcfg = FieldConfig(q=q, boundary_layer=ck.number(ft, "boundary_layer", "field", 0.3, nonneg=True))

    ct = ck.table(data, "controller")
    law = ct.get("law", "saturated")
    if law not in LAWS:
        if ck.ok("controller.law"):
            hint = difflib.get_close_matches(str(law), LAWS, n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else ""
            ck.report("controller.law", f"must be one of {', '.join(LAWS)}{extra}")
        law = LAWS[0]
    amp = ck.number(ct, "amplitude_deg", "controller", 90.0, positive=True)
    if amp > 90:
        ck.report("controller.amplitude_deg", f"must be in (0, 90] (got {amp})")
    ctrl = ControllerParams(law=law, amplitude=math.radians(amp),
                            epsilon=ck.number(ct, "epsilon", "controller", 0.05, positive=True),
                            guard=ck.boolean(ct, "guard", "controller", ControllerParams.guard),
                            barrier_rate=ck.number(ct, "barrier_rate", "controller", ControllerParams.barrier_rate,
                                                   positive=True))

    st = ck.table(data, "sim")
    sim = SimConfig(dt=ck.number(st, "dt", "sim", 0.01, positive=True, at_least=MIN_DT_S),
                    duration=ck.number(st, "duration", "sim", 60.0, positive=True))
    if ck.ok("sim.dt", "sim.duration") and sim.dt > sim.duration:
        ck.report("sim.dt", f"must not exceed sim.duration ({sim.dt:g} s > {sim.duration:g} s)")
    if ck.ok("sim.dt", "sim.duration") and sim.duration / sim.dt > MAX_STEPS:
        ck.report("sim.duration", f"{sim.duration:g} s at dt {sim.dt:g} s is over {MAX_STEPS:,} steps")
    if ck.ok("robot.min_speed", "robot.speed") and robot.min_speed > robot.speed:
        ck.report("robot.min_speed", f"must not exceed robot.speed ({robot.min_speed:g} > {robot.speed:g} m/s)")
    ck.table(data, "learn")  # checked for unknown keys; the learner validates its values
    walkers = parse_walkers(ck, data, MIN_LENGTH_M, base_dir)
    space = parse_space(ck, data)

    warnings = _check_placement(ck, robot, goal, tol, obstacles, walls, (W, D))
    check_walkers(ck, walkers, obstacles, robot, (W, D))
    ck.raise_problems()
    fld = build_field(obstacles, goal, q, fcfg.boundary_layer, room=(W, D) if walls.enabled else None,
                      wall_margin=walls.margin)
    for i, j in fld.overlapping:
        raise ck.fail(f"obstacle[{j}]", overlap_message(i, j, "obstacle"))
    for verb, ks, why in q_bound_notes(fld.q, q):
        which = ", ".join(f"obstacle[{k}] ({fld.q[k]:.3f})" for k in ks)
        warnings.append(f"{source}: field.q: {q:g} {verb} for {which} ({why}: docs/maths.md §One zone's field)")
    if fld.clamped:
        what = "zones and wall lines" if walls.enabled else "zones"
        asked, got = distinct_digits(fcfg.boundary_layer, fld.boundary_layer)
        warnings.append(f"{source}: field.boundary_layer: {asked} m clamped to "
                        f"{got} m (95% of the smallest gap between {what})")
    check_walkers(ck, walkers, obstacles, robot, (W, D))


    scene = Scene(name=name, room=(W, D), robot=robot, goal=goal, goal_tolerance=tol, obstacles=tuple(obstacles),
                  field=fcfg, controller=ctrl, sim=sim, description=desc, source=source, walls=walls,
                  walkers=walkers, space=space)
    return LoadedScene(scene, tuple(warnings), data)


def _check_placement(ck: Checker, robot: RobotConfig, goal: tuple[float, float], tol: float,
                     obstacles: list[SecurityEllipse], walls: WallConfig, room: tuple[float, float]) -> list[str]:
    """The start, the goal and the zones inside the room, clear of the walls' margin lines and of
    each other; a check that reads a bad key is skipped. Returns the warnings."""
    W, D = room
    start, source = robot.start, ck.source
    points = (("robot.start", start), ("goal.position", goal))
    warnings: list[str] = []
    for key, pt in points:
        if ck.ok("room.size", key) and not (0 <= pt[0] <= W and 0 <= pt[1] <= D):
            ck.report(key, f"{list(pt)} is outside the room [0, {W:g}] × [0, {D:g}]")
    if ck.ok("robot.start", "goal") and math.hypot(start[0] - goal[0], start[1] - goal[1]) <= tol:
        ck.report("goal.tolerance", f"{tol:g} m: the start is already within it of the goal")
    lines = room_walls((W, D), walls.margin, goal) if walls.enabled and ck.ok("room", "goal.position") else None
    if lines is not None:
        for key, pt in points:
            d = lines.distances(np.array([pt]))[0]
            if ck.ok(key) and d.min() < 0:
                w = int(d.argmin())
                ck.report(key, f"{list(pt)} is closer than room.wall_margin ({walls.margin:g} m) to the "
                               f"{WALL_NAMES[w]} wall")
    for i, e in enumerate(obstacles):
        if not ck.ok(f"obstacle[{i}]", "room.size"):
            continue
        ring = e.outline(256)
        in_room = (ring[:, 0] >= 0) & (ring[:, 0] <= W) & (ring[:, 1] >= 0) & (ring[:, 1] <= D)
        if not in_room.any() and not (0 <= e.center[0] <= W and 0 <= e.center[1] <= D):
            ck.report(f"obstacle[{i}].center", f"{list(e.center)}: the security ellipse lies outside the room")
        elif lines is not None:
            gaps = ellipse_line_gaps((e,), lines)[0]
            if gaps.min() <= 0:
                w = int(gaps.argmin())
                ck.report(f"obstacle[{i}].center", f"{list(e.center)}: the security ellipse reaches "
                                                   f"{-gaps[w]:.3g} m past the {WALL_NAMES[w]} wall's margin line "
                                                   f"(room.wall_margin = {walls.margin:g} m); move it, or set "
                                                   "room.walls = false")
        elif not walls.enabled and not in_room.all():
            warnings.append(f"{source}: obstacle[{i}]: the security ellipse crosses a room wall; "
                            "with room.walls = false the field knows no walls, so gradient lines may leave the room")
    good = [i for i in range(len(obstacles)) if ck.ok(f"obstacle[{i}]")]
    if good:
        ells = EllipseArrays.of([obstacles[i] for i in good])
        for key, pt in points:
            hit = np.nonzero(inside(np.array([pt]), ells)[0])[0]
            if ck.ok(key) and hit.size:
                ck.report(key, f"{list(pt)} is inside the security ellipse of obstacle[{good[int(hit[0])]}]")
    return warnings


def parse_override(spec: str) -> tuple[list[str | int], Any]:
    """``TABLE.KEY=VALUE`` → (path, value); VALUE is parsed as TOML, else taken as a string."""
    if "=" not in spec:
        raise SceneError("--set", spec, "expected TABLE.KEY=VALUE")
    key, _, value = spec.partition("=")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    path: list[str | int] = [int(p) if p.isdigit() else p for p in key.strip().split(".") if p != ""]
    if not path:
        raise SceneError("--set", spec, "empty key")
    return path, parsed


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Return a copy of the raw tables with each ``--set`` applied (creating tables as needed)."""
    values = []
    for spec in overrides:
        _, value = parse_override(spec)
        values.append((spec.partition("=")[0], value))
    return apply_values(data, values)


def apply_values(data: dict, values: list[tuple[str, Any]]) -> dict:
    """Return a copy of the raw tables with each (``TABLE.KEY``, value) set, as ``--set`` does.

    The key is a dotted path (``field.boundary_layer``, ``obstacle.0.axes``); the value is already
    parsed (a TOML value). Problems are :class:`SceneError` lines with source ``--set``.
    """
    import copy

    out = copy.deepcopy(data)
    for key, value in values:
        path: list[str | int] = [int(p) if p.isdigit() else p for p in key.strip().split(".") if p != ""]
        if not path:
            raise SceneError("--set", key, "empty key")
        node: Any = out
        for i, part in enumerate(path[:-1]):
            nxt = path[i + 1]
            if isinstance(part, int):
                if not isinstance(node, list) or part >= len(node):
                    raise SceneError("--set", key, f"no element {part} here")
                node = node[part]
            else:
                if not isinstance(node, dict):
                    raise SceneError("--set", key, f"'{part}' is not an index (use a number ≥ 0, e.g. obstacle.0.axes)")
                if part not in node:
                    node[part] = [] if isinstance(nxt, int) else {}
                node = node[part]
        last = path[-1]
        if isinstance(last, int) or not isinstance(node, dict):
            raise SceneError("--set", key, "must name a key of a table")
        node[last] = value
    return out


def read_source(path: str | Path) -> str:
    """The text of a scene or study file; a missing or unreadable file is one SceneError line."""
    source = str(path)
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(source, "", "no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError(source, "", f"cannot read ({e.__class__.__name__}: {e})") from None


def load_scene(path: str | Path, overrides: list[str] | None = None) -> LoadedScene:
    """Read, override and validate a scene file."""
    return loads_scene(read_source(path), str(path), overrides, default_name=Path(path).stem)


def loads_scene(text: str, source: str, overrides: list[str] | None = None, default_name: str = "scene",
                base_dir: str | Path | None = None) -> LoadedScene:
    """Validate a scene given as TOML text (an upload, a string in a test)."""
    data = parse_toml(text, source)
    if overrides:
        data = apply_overrides(data, overrides)
    return parse_scene(data, source, default_name, base_dir)


def parse_toml(text: str, source: str) -> dict:
    """The raw tables of a scene or study file's text; invalid TOML is one SceneError line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(source, "", f"not valid TOML ({e})") from None


def scene_to_toml(scene: Scene) -> str:
    """Write a scene back as TOML in the documented schema (round-trips through the loader)."""

    def num(v: float) -> str:
        return repr(float(v))

    def pair(p: tuple[float, float]) -> str:
        return f"[{num(p[0])}, {num(p[1])}]"

    r = scene.robot
    lines = [f"name = {_toml_str(scene.name)}"]
    if scene.description:
        lines.append(f"description = {_toml_str(scene.description)}")
    lines += ["", "[room]", f"size = {pair(scene.room)}", f"walls = {'true' if scene.walls.enabled else 'false'}",
              f"wall_margin = {num(scene.walls.margin)}", "", "[robot]", f"start = {pair(r.start)}",
              f"heading_deg = {num(math.degrees(r.heading))}", f"wheelbase = {num(r.wheelbase)}",
              f"speed = {num(r.speed)}", f"slowdown_radius = {num(r.slowdown_radius)}",
              f"min_speed = {num(r.min_speed)}", f"radius = {num(r.radius)}", "", "[goal]",
              f"position = {pair(scene.goal)}",
              f"tolerance = {num(scene.goal_tolerance)}"]
    for e in scene.obstacles:
        lines += ["", "[[obstacle]]", f"center = {pair(e.center)}", f"axes = {pair((e.a, e.b))}",
                  f"angle_deg = {num(math.degrees(e.angle))}", f"body_axes = {pair((e.body_a, e.body_b))}"]
    q = '"auto"' if scene.field.q is None else num(scene.field.q)
    c = scene.controller
    lines += ["", "[field]", f"q = {q}", f"boundary_layer = {num(scene.field.boundary_layer)}", "",
              "[controller]", f'law = "{c.law}"', f"amplitude_deg = {num(math.degrees(c.amplitude))}",
              f"epsilon = {num(c.epsilon)}", f"guard = {'true' if c.guard else 'false'}",
              f"barrier_rate = {num(c.barrier_rate)}", "", "[sim]", f"dt = {num(scene.sim.dt)}",
              f"duration = {num(scene.sim.duration)}", ""]
    for w in scene.walkers:
        lines += ["[[walker]]"]
        if w.track is not None:  # written as the file it came from (absolute: the TOML may move)
            lines += [f"trajectory = {_toml_str(str(Path(w.track.source).resolve()))}"]
            if w.track.agent is not None:
                lines += [f"agent = {_toml_str(w.track.agent)}"]
        else:
            route = (f"goal = {pair(w.goal)}" if not w.via else
                     "waypoints = [" + ", ".join(pair(q) for q in w.route) + "]")
            lines += [f"start = {pair(w.start)}", route, f"speed = {num(w.speed)}", f'habit = "{w.habit}"',
                      f"reactive = {'true' if w.reactive else 'false'}"]
        if w.habit_track is not None:  # one agent key picks the rows of both files
            lines += [f"habit_trace = {_toml_str(str(Path(w.habit_track.source).resolve()))}"]
            if w.habit_track.agent is not None and w.track is None:
                lines += [f"agent = {_toml_str(w.habit_track.agent)}"]
        lines += [f"axes = {pair(w.axes)}", f"radius = {num(w.radius)}", ""]
    if scene.walkers:
        lines += ["[space]", f'predict = "{scene.space.predict}"', f"horizon = {num(scene.space.horizon)}",
                  f"observe_seconds = {num(scene.space.observe_seconds)}",
                  f'navigation = "{scene.space.navigation}"', ""]
    return "\n".join(lines)


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
