"""Live A/B compare (pure): which parameters can be compared, the two scenes, their status lines.

A is the live scene, B the same scene with one parameter changed. The numeric parameters are
the sandbox's own slider declarations (:mod:`ispace_viz.app.panels.params`: one
:class:`~ispace_viz.app.support.controls.Control` per parameter), plus the steering law as a choice.
"""

from __future__ import annotations

import math

from ispace_viz.app.panels import params as P
from ispace_viz.app.support.controls import Control
from ispace_viz.core.run.metrics import switch_count
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.run.sim import Simulation
from ispace_viz.core.world import Scene

LAWS = ("saturated", "paper")


#: Each comparable parameter's symbol and unit in the status lines and room labels.
SYMBOLS: dict[str, tuple[str, str]] = {"boundary_layer": ("δ", "m"), "q": ("q", ""), "law": ("law", ""),
                                       "epsilon": ("ε", "rad"), "amplitude_deg": ("θ₀", "°"),
                                       "speed": ("|v|", "m/s"), "wheelbase": ("L", "m")}


def show(param: Control, v: float | str) -> str:
    """``"δ = 0.3 m"``, ``"law paper"``, ``"q auto"``: a parameter's value in a status line."""
    symbol, unit = SYMBOLS[param.key]
    if isinstance(v, str):
        return f"{symbol} {v}"
    if not math.isfinite(v):
        return f"{symbol} auto"
    return f"{symbol} = {v:.4g}{(' ' + unit) if unit else ''}"


_BY_KEY = {p.key: p for p in (*P.FIELD_PARAMS, *P.ROBOT_PARAMS)}

#: The parameters of the Compare folder, in its dropdown's order (B's value: a number in the
#: parameter's range, or one of its choices).
COMPARE_PARAMS: tuple[Control, ...] = (
    _BY_KEY["boundary_layer"],
    Control("q", "q (every zone)", 0.01, 0.99, 0.01, get=lambda s: s.field.q if s.field.q is not None else math.nan,
            put=lambda s, v: P.with_field_config(s, q=float(v))),
    Control("law", "Law", choices=LAWS, get=lambda s: s.controller.law,
            put=lambda s, v: P.with_controller(s, law=str(v))),
    _BY_KEY["epsilon"],
    _BY_KEY["amplitude_deg"],
    _BY_KEY["speed"],
    _BY_KEY["wheelbase"],
)
PARAMS_BY_LABEL = {p.label: p for p in COMPARE_PARAMS}


def default_b(param: Control, scene: Scene) -> float | str:
    """A sensible first value for B: the other law; δ = 0 ↔ 0.3 (paper Fig 8a/8b); else ×1.5 in range."""
    a = param.get(scene)
    if param.choices:
        return next(c for c in param.choices if c != a)
    if param.key == "boundary_layer":
        return 0.0 if float(a) > 0 else 0.3
    if param.key == "q" and not math.isfinite(float(a)):
        return 0.5
    v = float(a) * 1.5
    return float(min(max(v if v <= param.hi else float(a) / 1.5, param.lo), param.hi))


def scenes_ab(scene: Scene, param: Control, b_value: float | str) -> tuple[Scene, Scene]:
    """(A, B): the live scene and the one with the parameter set to B's value (q also turns manual)."""
    return scene, param.put(scene, b_value)


OUTCOME_TEXT = {"goal": "reached the goal", "timeout": "timeout", "left_room": "left the room"}


def run_line(tag: str, param: Control, scene: Scene, sim: Simulation, traj: Trajectory | None = None,
             stopped: bool = False) -> str:
    """``"A: δ = 0.3 m — reached the goal at 15.68 s · 4 switches · min clearance 0.493 m"``;
    ``stopped``: the compare was left before this run ended ("stopped at 11.75 s")."""
    traj = traj if traj is not None else sim.trajectory()
    state = OUTCOME_TEXT.get(sim.end_reason, "stopped" if stopped else "running")
    when = f" at {sim.t:.2f} s" if sim.done or stopped else f", t = {sim.t:.2f} s"
    switches = switch_count(traj.sigma, scene.controller)
    c = float(traj.clearance.min()) if len(traj) else math.inf
    clear = "no zones" if not math.isfinite(c) or c >= 1e8 else f"{c:.3f} m"
    entered = " (entered a zone)" if math.isfinite(c) and c < 0 else ""
    return (f"{tag}: {show(param, param.get(scene))} — {state}{when} · {switches} switches · "
            f"min clearance {clear}{entered}")
