"""One type for every tunable value of the app: a :class:`Control`, declared once.

A GUI control (slider, number box, dropdown) is generated from its Control, and every value the
browser sends for it passes the input gate (:mod:`ispace_viz.app.support.gate`) with the
Control's range. The scene's parameters (:mod:`ispace_viz.app.panels.params`), the learner's and
the encounter's settings, the outcome map's grid, the walkers' horizon and speed and the time
scale are all Controls (pyroki's ``WeightTuner``: a table of named defaults becomes the GUI).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ispace_viz.app.support.gate import GuiGate, Verdict, number


@dataclass(frozen=True)
class Control:
    """One tunable value.

    Attributes:
        key: identifier (stable: tests, the compare and the learner's settings use it).
        label: GUI label, with the unit in brackets.
        lo, hi, step: range and step, in the displayed unit.
        default: the value before anything sets it (for values that are not read from a scene).
        hint: tooltip (what the value is, in the paper's words).
        integer: a count: the gate rounds it to a whole number.
        choices: a choice among these words (a dropdown) instead of a number.
        get, put: where the value lives in a scene — ``get(scene)`` and ``put(scene, value) -> Scene``;
            for a control of one zone or walker ``get(zone)`` and ``put(scene, index, value)``.
            None for values outside the scene (time scale, learner settings, map grid).
    """

    key: str
    label: str
    lo: float = 0.0
    hi: float = 1.0
    step: float = 0.01
    default: float = 0.0
    hint: str = ""
    integer: bool = False
    choices: tuple[str, ...] = ()
    get: Callable[..., Any] | None = None
    put: Callable[..., Any] | None = None

    def clip(self, v: float) -> float:
        """``v`` held to the range, to 12 significant digits: a degree converted from radians
        (11.500000000000004) shows as 11.5, not as "11.5000000" cut off in a narrow number box."""
        return float(f"{min(max(float(v), self.lo), self.hi):.12g}")

    def verdict(self, raw: Any) -> Verdict:
        """The gate's verdict on a value sent for this control (pure: nothing is written back)."""
        return number(self.label, raw, self.lo, self.hi, self.integer)

    def admit(self, gate: GuiGate, handle: Any, current: Callable[[], Any] | None = None) -> Any:
        """The value ``handle`` holds, through the gate (clamped, or None when refused; the handle
        then shows ``current()`` again)."""
        return gate.number(handle, self.label, self.lo, self.hi, current, self.integer)

    def slider(self, gui: Any, value: float | None = None, **kw: Any) -> Any:
        """A viser slider for this control at ``value`` (default: :attr:`default`), held to the range."""
        v = self.clip(self.default if value is None else value)
        return gui.add_slider(self.label, self.lo, self.hi, self.step, int(v) if self.integer else v,
                              hint=self.hint or None, **kw)

    def number_box(self, gui: Any, value: float | None = None, **kw: Any) -> Any:
        """A viser number box for this control (the gate holds a typed value to the range)."""
        v = self.default if value is None else value
        return gui.add_number(self.label, int(v) if self.integer else float(v), min=self.lo, step=self.step,
                              hint=self.hint or None, **kw)
