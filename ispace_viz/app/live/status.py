"""The sandbox's status line: a snapshot of the running simulation, formatted as Markdown.

:class:`LiveCopy` is what the app copies out of the simulation under its lock (cheap: scalars and
references to frozen objects); :func:`take_snapshot` then works on that copy and the trajectory,
outside the lock. :func:`format_status` is pure, so it is tested without a server.
Non-finite numbers print as "–", never "nan".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ispace_viz.core.control.law import integration_substeps, overshoot_epsilon
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.field.walls import WALL_NAMES
from ispace_viz.core.field.zones import q_bound_notes
from ispace_viz.core.geometry.ellipse import inside
from ispace_viz.core.rules import zone_clearance
from ispace_viz.core.run.sim import Simulation, Trajectory, reaching
from ispace_viz.core.world import Scene


@dataclass(frozen=True)
class Snapshot:
    """What the GUI shows about the live run, copied out of the simulation."""

    t: float
    x: float
    y: float
    phi: float
    theta: float
    v: float
    sigma: float
    beta: float
    k1: int
    k2: int
    lam: float
    clearance: float
    end_reason: str
    playing: bool
    error: str
    reaching_time: float | None
    reaching_bound: float
    q: tuple[float, ...]
    q_auto: bool
    delta_used: float
    delta_requested: float
    clamped: bool
    min_gap: float
    overlapping: tuple[tuple[int, int], ...]
    goal_inside: tuple[int, ...]
    start_inside: tuple[int, ...]
    speed_ratio: float
    epsilon_needed: float = 0.0  # θ₀|v|dt/L of the saturated law (0 for the paper's law)
    epsilon: float = 0.0
    q_requested: float | None = None  # the manual q (None: equivalent-point placement)
    substeps: int = 1  # integration steps per step of dt (core.control.integration_substeps)
    dt: float = 0.0
    n_zones: int = -1  # K: boundaries k ≥ K are the walls' margin lines (−1: unknown, all zones)
    wall_margin: float | None = None  # m, None when the field knows no walls (the open plane)
    wall_overlaps: tuple[tuple[int, int], ...] = ()  # (zone, wall) reaching past a margin line
    n_walkers: int = 0  # the last n_walkers of the K zones are walkers' (moving) zones
    reaching_switched: bool = False  # before |σ| ≤ 1°: k₁ changed or λ > 0 (σ's reference moved)


def zones_containing(point: tuple[float, float], field: NavigationField) -> tuple[int, ...]:
    """Indices of the security ellipses that contain a floor point."""
    if not field.ellipses:
        return ()
    hit = inside(np.array([point], float), field.arrays)[0]
    return tuple(int(k) for k in np.nonzero(hit)[0])


@dataclass(frozen=True)
class LiveCopy:
    """The simulation's current state, copied under the app's lock (scene and fields are frozen).

    ``field`` is the one the robot steers by (among walkers: rebuilt from their zones), ``static``
    the scene's own (where the goal and start are checked: a walker passing over the goal is not a
    configuration error)."""

    scene: Scene
    field: NavigationField
    t: float
    x: float
    y: float
    phi: float
    end_reason: str
    static: NavigationField | None = None

    @staticmethod
    def of(sim: Simulation) -> LiveCopy:
        return LiveCopy(sim.scene, sim.live_field, float(sim.t), float(sim.x[0]), float(sim.y[0]),
                        float(sim.phi[0]), sim.end_reason, sim.field)


_CONSTANTS: dict[tuple[int, int], tuple[Scene, NavigationField, tuple]] = {}


def _scene_constants(sc: Scene, static: NavigationField) -> tuple:
    """(goal_inside, start_inside, ε needed, substeps) of a scene and its static field: the same for
    every status update of a run, so computed once per (scene, field) pair (identity; the entry
    holds both, so an id is not reused while cached)."""
    key = (id(sc), id(static))
    hit = _CONSTANTS.get(key)
    if hit is not None and hit[0] is sc and hit[1] is static:
        return hit[2]
    c = sc.controller
    out = (zones_containing(sc.goal, static), zones_containing(sc.robot.start, static),
           overshoot_epsilon(c, sc.robot.speed, sc.robot.wheelbase, sc.sim.dt),
           integration_substeps(c, sc.robot.speed, sc.robot.wheelbase, sc.sim.dt))
    if len(_CONSTANTS) >= 64:  # scenes a server has moved on from
        _CONSTANTS.clear()
    _CONSTANTS[key] = (sc, static, out)
    return out


def take_snapshot(sim: Simulation | LiveCopy, traj: Trajectory, playing: bool, error: str,
                  speed_ratio: float) -> Snapshot:
    """The status values of a run: from a :class:`LiveCopy` (or a Simulation nobody else steps)."""
    live = sim if isinstance(sim, LiveCopy) else LiveCopy.of(sim)
    sc: Scene = live.scene
    f = live.field
    static = live.static if live.static is not None else f
    t_r, bound = reaching(traj, sc) if len(traj) else (None, float("nan"))
    upto = int(np.searchsorted(traj.t, t_r, side="right")) if t_r is not None else len(traj)
    k1s, lams = traj.zone1[:upto], traj.lam[:upto]
    switched = bool(len(k1s) and (np.any(k1s != k1s[0]) or np.any(np.nan_to_num(lams) > 0.005)))

    def last(a: np.ndarray) -> float:
        return float(a[-1]) if len(a) else float("nan")

    goal_inside, start_inside, epsilon_needed, substeps = _scene_constants(sc, static)

    return Snapshot(
        t=live.t, x=live.x, y=live.y, phi=live.phi, theta=last(traj.theta),
        # the last row holds the controls the law *would* apply; a robot at its goal has stopped
        v=0.0 if live.end_reason == "goal" else last(traj.v), sigma=last(traj.sigma), beta=last(traj.beta),
        k1=int(last(traj.zone1)) if len(traj) else -1,
        k2=int(last(traj.zone2)) if len(traj) else -1, lam=last(traj.lam), clearance=last(traj.clearance),
        end_reason=live.end_reason, playing=playing, error=error, reaching_time=t_r, reaching_bound=float(bound),
        q=f.q, q_auto=sc.field.q is None, q_requested=sc.field.q, delta_used=f.boundary_layer,
        delta_requested=f.boundary_layer_requested,
        clamped=f.clamped, min_gap=f.min_gap, overlapping=f.overlapping,
        goal_inside=goal_inside, start_inside=start_inside, speed_ratio=float(speed_ratio),
        epsilon_needed=epsilon_needed, epsilon=sc.controller.epsilon, substeps=substeps, dt=sc.sim.dt,
        n_zones=len(f.ellipses), wall_margin=None if f.walls is None else f.walls.margin,
        wall_overlaps=f.wall_overlaps, n_walkers=len(f.ellipses) - len(static.ellipses),
        reaching_switched=switched,
    )


def boundary_label(k: int, n_zones: int, n_walkers: int = 0) -> str:
    """``zone k``, ``walker j`` (the last n_walkers zones) or ``left wall`` … (boundaries K + i are
    the walls' margin lines, docs/maths.md §Walls)."""
    if n_zones < 0 or k < n_zones - n_walkers:
        return f"zone {k}"
    if k < n_zones:
        return f"walker {k - (n_zones - n_walkers)}"
    return f"{WALL_NAMES[(k - n_zones) % len(WALL_NAMES)]} wall"


def _num(v: float | None, fmt: str, unit: str = "") -> str:
    if v is None or not math.isfinite(v):
        return "–"
    return f"{v:{fmt}}{unit}"


def warnings_of(s: Snapshot) -> list[str]:
    """The configuration warnings (goal/robot inside a zone, overlapping zones)."""
    out = []
    if s.goal_inside:
        out.append(f"goal is inside zone {', '.join(map(str, s.goal_inside))}: the field has no valid goal there "
                   "(move the goal or the zone); the loop is paused")
    clearance = zone_clearance(s.clearance)
    if clearance is not None and clearance < 0:
        where = (f"inside {boundary_label(s.k1, s.n_zones, s.n_walkers)}'s ellipse" if s.n_walkers and
                 0 <= s.k1 < s.n_zones and s.k1 >= s.n_zones - s.n_walkers
                 else f"inside zone {s.k1}" if s.n_zones < 0 or s.k1 < s.n_zones
                 else f"past the {boundary_label(s.k1, s.n_zones, s.n_walkers)}'s margin line")
        out.append(f"robot is {where} (clearance {s.clearance:.2f} m): outside the model, "
                   "it is pushed out along the outward normal")
    if s.start_inside:
        out.append(f"start pose is inside zone {', '.join(map(str, s.start_inside))}")
    for i, j in s.overlapping:
        out.append(f"zones {i} and {j} overlap: no-entry is not guaranteed between them")
    for k, w in s.wall_overlaps:
        out.append(f"zone {k} reaches past the {WALL_NAMES[w]} wall's margin line: no-entry is not guaranteed there")
    return out


def state_line(s: Snapshot) -> str:
    if s.error:
        return f"**error** {s.error} — press Reset to restart"
    if s.end_reason == "goal":
        return f"**reached the goal** at t = {s.t:.2f} s"
    if s.end_reason == "left_room":
        return f"**left the room** at t = {s.t:.2f} s — press Reset"
    if s.end_reason == "timeout":
        return f"**timeout** at t = {s.t:.2f} s — press Reset"
    if not s.playing:
        return "**paused**"
    slow = f" (running at {s.speed_ratio:.2f}× the requested rate)" if s.speed_ratio < 0.95 else ""
    return "**running**" + slow


#: Where the Status's symbols are explained (a section of the repository's docs/app.md).
GLOSSARY = "σ, β, θ, λ, k₁, k₂, q, δ: see the Glossary in docs/app.md"
BOUND_REF = "eq 20–22, docs/maths.md §Sliding-mode tracking"


def reaching_line(s: Snapshot) -> str:
    """The reaching phase in words: the measured time for |σ| to fall to 1°, its bound, and
    whether the bound applies (it is a promise while σ's reference — one zone's field, outside the
    boundary layer — stays the same and the barrier is idle; docs/maths.md)."""
    bound = _num(s.reaching_bound, ".3f", " s")
    if s.reaching_time is None:
        return (f"reaching |σ| ≤ 1°: not yet · bound {bound} while the robot follows one zone's field "
                f"outside its boundary layer ({BOUND_REF})")
    if s.reaching_time == 0.0:
        return "reaching: none — |σ| ≤ 1° from the start (already on the sliding surface, so 0 s)"
    t = f"{s.reaching_time:.3f} s"
    if math.isfinite(s.reaching_bound) and s.reaching_time <= s.reaching_bound + 1e-9:
        if s.reaching_switched:
            return (f"reaching |σ| ≤ 1° took {t}, within {bound} — a bound not promised here (the closest "
                    f"boundary changed or was blended, λ > 0, on the way; {BOUND_REF})")
        return f"reaching |σ| ≤ 1° took {t}, within its bound {bound} ({BOUND_REF})"
    why = ("the closest boundary changed or was blended (λ > 0) before |σ| fell to 1°" if s.reaching_switched
           else "the barrier or the θ clip steered before |σ| fell to 1° (docs/maths.md §From every start, "
                "'The reaching bound with the barrier')")
    return f"reaching |σ| ≤ 1° took {t}; the bound {bound} does **not apply** to this run: {why}"


def format_status(s: Snapshot) -> str:
    """Markdown of the status folder: state, t, σ, β, zones, clearance, reaching time vs bound."""
    direction = "forward" if s.beta > 0 else ("backward" if s.beta < 0 else "–")
    zones = "none"
    if s.k1 >= 0:
        zones = f"k₁ = {boundary_label(s.k1, s.n_zones, s.n_walkers)}"
        if s.k2 >= 0 and s.lam > 0.005:
            zones += f" blended with k₂ = {boundary_label(s.k2, s.n_zones, s.n_walkers)} (λ = {s.lam:.2f})"
        elif s.k2 >= 0:
            zones += f" (next: {boundary_label(s.k2, s.n_zones, s.n_walkers)})"
    clearance = "no zones" if zone_clearance(s.clearance) is None else f"{s.clearance:.3f} m"
    lines = [
        state_line(s),
        f"t **{s.t:.2f} s** · σ **{_num(math.degrees(s.sigma) if math.isfinite(s.sigma) else None, '+.2f', '°')}**"
        f" · β {int(s.beta) if math.isfinite(s.beta) else '–'} ({direction})"
        f" · θ {_num(math.degrees(s.theta), '+.1f', '°')}"
        f" · |v| {_num(abs(s.v), '.2f', ' m/s')}",
        f"active zone: {zones} · clearance **{clearance}**",
        reaching_line(s),
    ]
    if s.substeps > 1:
        why = (f"θ₀|v|dt/L = {s.epsilon_needed:.3g} rad > ε/2" if s.epsilon_needed > s.epsilon / 2
               else "|v|·dt over 1 cm or γ·dt over ½")
        lines.append(f"integration: each dt = {s.dt:g} s is taken in **{s.substeps} steps** of "
                     f"{s.dt / s.substeps:.3g} s ({why}; docs/maths.md, 'Discrete time')")
    if s.wall_margin is not None:
        lines.append(f"walls: margin lines {s.wall_margin:.2f} m inside the walls are boundaries of the field")
    if s.clamped:
        between = "zones and wall lines" if s.wall_margin is not None else "zones"
        lines.append(f"δ clamped: {s.delta_requested:.2f} m requested, **{s.delta_used:.3f} m** used "
                     f"(95% of the {s.min_gap:.3f} m gap between {between})")
    if s.q and s.q_auto:
        lines.append("q (auto): " + ", ".join(f"{boundary_label(k, s.n_zones, s.n_walkers)} = {q:.3f}"
                                              for k, q in enumerate(s.q)))
    elif s.q:
        for verb, ks, why in q_bound_notes(s.q, s.q_requested):
            lines.append(f"q {s.q_requested:.3f} {verb} for "
                         + ", ".join(f"{boundary_label(k, s.n_zones, s.n_walkers)} ({s.q[k]:.3f})" for k in ks)
                         + f" — {why} (docs/maths.md §One zone's field)")
    for w in warnings_of(s):
        lines.append(f"⚠ {w}")
    lines.append(f"*{GLOSSARY}*")
    return "  \n".join(lines)
