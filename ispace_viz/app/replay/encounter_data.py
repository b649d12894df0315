"""Numbers behind the encounter replay: lanes none / default / habit on one timeline (no viser).

:class:`EncounterRuns` is to an :class:`~ispace_viz.learn.encounter_replay.EncounterReplay` what
:class:`~ispace_viz.app.replay.data.ReplayRuns` is to a learn result: the lanes the replay view
lays side by side (``lanes``, ``run(key)``, ``duration_s``), and per lane the walkers at any time t
(:meth:`EncounterRuns.walkers_at`: positions linear between recorded rows, headings along the
shorter arc, the field's zone of the last recorded row at or before t), the per-lane note under
the Timeline, the metrics table and the uPlot curves (body distance to the nearest walker).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ispace_viz.app.replay.data import FINGERPRINT_PARTS, row_at
from ispace_viz.core.control.robot import wrap
from ispace_viz.core.geometry.ellipse import EllipseArrays, SecurityEllipse, signed_distances
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.world import Scene
from ispace_viz.learn.encounter_replay import MODE_LABELS, EncounterLane, EncounterReplay

Array = np.ndarray

#: A walker replay also depends on the walkers and on how the space presents them.
ENCOUNTER_PARTS: tuple[str, ...] = (*FINGERPRINT_PARTS, "walkers", "space")


def interpolate_rows(t: Array, values: Array, q: float) -> Array:
    """values (T, …) at time q: linear between rows, exactly a row at a recorded time, held
    before the first and after the last row."""
    t = np.asarray(t, dtype=float)
    if t.size == 1 or q <= t[0]:
        return values[0].copy()
    if q >= t[-1]:
        return values[-1].copy()
    i = int(np.clip(np.searchsorted(t, q, side="right") - 1, 0, t.size - 2))
    f = (q - t[i]) / (t[i + 1] - t[i])
    return values[i].copy() if f <= 0 else values[i] + f * (values[i + 1] - values[i])


def zones_of(rows: Array) -> list[SecurityEllipse]:
    """Zone rows (W, 5: centre x, y, a, b, angle) as ellipses (the replay's outlines)."""
    return [SecurityEllipse((float(r[0]), float(r[1])), float(r[2]), float(r[3]), float(r[4]), float(r[3]),
                            float(r[3])) for r in np.asarray(rows, dtype=float).reshape(-1, 5)]


def _cell(v, spec: str = ".2f") -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "—"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    return f"{v:{spec}}"


@dataclass(frozen=True)
class EncounterRuns:
    """What the replay view shows of an encounter: its scene and one lane per predict mode."""

    scene: Scene
    replay: EncounterReplay
    source: str = ""
    fingerprint_parts: tuple[str, ...] = ENCOUNTER_PARTS

    @staticmethod
    def of(replay: EncounterReplay, source: str = "") -> EncounterRuns:
        return EncounterRuns(replay.scene, replay, source)

    @property
    def lanes(self) -> tuple[tuple[str, str], ...]:
        return tuple((m, MODE_LABELS[m]) for m in self.replay.lanes)

    @property
    def metrics(self) -> dict:
        return self.replay.metrics

    def lane(self, key: str) -> EncounterLane:
        return self.replay.lanes[key]

    def run(self, key: str) -> Trajectory:
        return self.lane(key).trajectory

    @property
    def duration_s(self) -> float:
        return float(max(self.run(k).t[-1] for k, _ in self.lanes))

    def walkers_at(self, key: str, t_s: float) -> tuple[Array, Array, list[SecurityEllipse] | None]:
        """Lane key's walkers at t_s: positions (W, 2), headings (W,), and the zones its robot's
        field was given (None for ``none``: the walker's own ellipse, drawn with it)."""
        lane = self.lane(key)
        pos = interpolate_rows(lane.t, lane.pos, t_s)
        i = row_at(lane.trajectory, t_s)
        h0 = lane.heading[i]
        if i + 1 < len(lane.t) and t_s > lane.t[i]:
            f = min((t_s - lane.t[i]) / (lane.t[i + 1] - lane.t[i]), 1.0)
            h0 = wrap(h0 + f * wrap(lane.heading[i + 1] - h0))
        zones = None if key == "none" else zones_of(lane.zone[i])
        return pos, np.asarray(h0, dtype=float), zones

    def walker_guesses(self, key: str) -> list[str] | None:
        """The space's habit guess per walker, shown on the walkers of the lane that used them."""
        return self.replay.info.get("habit_guesses") if key == "habit" else None

    @functools.cached_property
    def _static_clearance(self) -> dict[str, Array]:
        """Per lane and row, the robot's signed distance to the nearest static security ellipse
        (+inf without obstacles). The record's own clearance column is not used: for walker runs
        the engine measures it against the scene's zones, not the walkers' moving ones."""
        out = {}
        for key, _ in self.lanes:
            tr = self.run(key)
            if self.scene.obstacles:
                d, _ = signed_distances(np.stack([tr.x, tr.y], -1), EllipseArrays.of(self.scene.obstacles))
                out[key] = d.min(axis=1)
            else:
                out[key] = np.full(len(tr), np.inf)
        return out

    def overlapping(self, key: str, row: int) -> bool:
        """At this row the robot is inside a static security ellipse or its body overlaps a
        walker's (drawn red, as a zone entry is in the live view)."""
        g = self.lane(key).gap
        return bool(self._static_clearance[key][row] < 0 or (g.size and g[row].min() < 0))

    def lane_note(self, key: str, t_s: float) -> str:
        g = self.lane(key).gap
        if not g.size:
            return ""
        d = float(g[row_at(self.run(key), t_s)].min())
        return f"nearest walker {d:.2f} m" + (" — **bodies overlap**" if d < 0 else "")

    def curves(self, n_samples: int = 400) -> tuple[str, Array, dict[str, Array]]:
        """(title, t (n,), {lane: body distance to the nearest walker (n,)}), held after a lane ends."""
        t = np.linspace(0.0, self.duration_s, max(int(n_samples), 2))
        out = {}
        for key, _ in self.lanes:
            lane = self.lane(key)
            nearest = lane.gap.min(axis=1) if lane.gap.size else np.zeros(len(lane.t))
            out[key] = np.interp(t, lane.t, nearest)
        return "Body distance robot – nearest walker (m)", t, out

    def metrics_markdown(self) -> str:
        """One column per lane: collision, min body distance, goal, time to goal, walkers, habit."""
        cols = [(k, self.lane(k).summary) for k, _ in self.lanes]
        rows = [("Collision", lambda s: _cell(s.get("collision"))),
                ("Min body distance (m)", lambda s: _cell(s.get("min_distance"))),
                ("Robot reached goal", lambda s: _cell(s.get("reached_goal"))),
                ("Time to goal (s)", lambda s: _cell(s.get("time_to_goal"), ".1f")),
                ("Walkers reached goal", lambda s: f"{sum(w.get('reached_goal', False) for w in s.get('walkers', []))}"
                                                   f" / {len(s.get('walkers', []))}")]
        lines = ["| | " + " | ".join(label for _, label in self.lanes) + " |", "|---|" + "---:|" * len(cols)]
        lines += [f"| {name} | " + " | ".join(fmt(s) for _, s in cols) + " |" for name, fmt in rows]
        info = self.replay.info
        habits, guesses = info.get("habits") or [], info.get("habit_guesses")
        which = ("the scene's own starts" if info.get("trial") is None else
                 f"trial {info['trial']} of {info.get('trials')} (seed {info.get('seed')})")
        base = info.get("base_scene", self.scene.name)
        note = f"Encounter of *{base}*, {which}, horizon {info.get('horizon', 0):g} s."
        if habits:
            pairs = [f"walker {i}: {h}" + (f" (space's guess: {guesses[i]})" if guesses else "")
                     for i, h in enumerate(habits)]
            note += " " + "; ".join(pairs) + "."
        return "\n".join(lines) + "\n\n" + note
