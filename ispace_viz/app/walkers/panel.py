"""The sandbox's Walkers folder (issue 10, paper Fig 4): habits, prediction, the observation phase.

Controls: the Intelligent Space's ``predict`` mode (none | default | habit) and horizon T; a
walker picker with that walker's habit and speed; the *Observe walkers* button, which runs the
observation phase in the background (:meth:`~ispace_viz.app.walkers.live.LiveWalkers.observe`) and
then lists, per walker, the habit the space guessed next to the true one. Every value from the
browser passes the input gate (:mod:`ispace_viz.app.support.gate`: a typed number outside a
slider's range is clamped, with a note) and every change goes through the sandbox's
``update_scene``. The folder is hidden for a scene without walkers and follows the scene (the
sandbox calls :meth:`WalkersPanel.sync` after every change).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import viser

from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute
from ispace_viz.app.walkers.live import LiveWalkers
from ispace_viz.core.world import HABITS, PREDICT_MODES, Scene
from ispace_viz.learn.habits import Observation

#: The Walkers tab on a scene without walkers.
NO_WALKERS = ("This scene has no walkers. Load one with `[[walker]]` tables (e.g. *fig4_two_walkers*) to set "
              "their habits and the space's prediction here.")


def with_walker(scene: Scene, i: int, **kw: Any) -> Scene:
    """The scene with walker i's table changed (``habit``, ``speed``, …)."""
    if not 0 <= i < len(scene.walkers):
        raise ValueError(f"walker {i} does not exist (the scene has {len(scene.walkers)})")
    ws = list(scene.walkers)
    ws[i] = replace(ws[i], **kw)
    return replace(scene, walkers=tuple(ws))


def with_space(scene: Scene, **kw: Any) -> Scene:
    return replace(scene, space=replace(scene.space, **kw))


#: The prediction horizon (the scene's) and the selected walker's speed.
HORIZON = Control("horizon", "Horizon T (s)", 0.0, 10.0, 0.5, hint="how far ahead a walker's path is predicted, s",
                  get=lambda s: s.space.horizon, put=lambda s, v: with_space(s, horizon=float(v)))
SPEED = Control("walker_speed", "Speed (m/s)", 0.1, 2.0, 0.05, default=0.6,
                get=lambda w: w.speed, put=lambda s, i, v: with_walker(s, i, speed=float(v)))


def learned_text(scene: Scene, observations: list[Observation | None], observing: bool, message: str) -> str:
    """Markdown: per walker its true habit and the space's guess (with the direction scores)."""
    lines = []
    for i, (w, o) in enumerate(zip(scene.walkers, observations, strict=True)):
        if o is None:
            lines.append(f"walker {i}: habit **{w.habit}** · not observed yet")
            continue
        mark = "✓" if o.guess == w.habit else "✗"
        scores = ", ".join(f"{k} {v:.1f}°" for k, v in sorted(o.scores.items(), key=lambda kv: kv[1]))
        lines.append(f"walker {i}: habit **{w.habit}** · the space's guess **{o.guess}** {mark} "
                     f"({o.samples} traced samples; mean angle to each style: {scores})")
    head = "observing the walkers… (the loop keeps running)" if observing else message
    return "  \n".join(([head] if head else []) + lines)


class WalkersPanel:
    """The Walkers folder of one sandbox (see the module docstring).

    Args:
        app: the sandbox.
        walkers: its live walkers (observation phase, learned habits).
    """

    def __init__(self, app: SandboxControls, walkers: LiveWalkers) -> None:
        self.app = app
        self.walkers = walkers
        self.mute = Mute()
        self.gate = GuiGate(self.mute, self._note)
        gui = app.target.gui
        sc = app.scene
        self.none_note = gui.add_markdown(NO_WALKERS, visible=not sc.walkers)
        self.folder = gui.add_folder("Walkers", visible=bool(sc.walkers))
        with self.folder:
            self.predict = gui.add_dropdown(
                "Predict", PREDICT_MODES, initial_value=sc.space.predict,
                hint="how the space shows a walker to the robot: none = its current ellipse; default = its path "
                     "predicted by the traffic rule (keeps right); habit = by the model learned from its motion")
            self.horizon = HORIZON.slider(gui, HORIZON.get(sc))
            self.pick = gui.add_dropdown("Walker", _names(sc), hint="the walker the habit and speed edit")
            first = sc.walkers[0] if sc.walkers else None
            self.habit = gui.add_dropdown("Habit", HABITS, initial_value=first.habit if first else HABITS[0],
                                          hint="the walker's avoidance habit (paper Fig 3 styles)")
            self.speed = SPEED.slider(gui, SPEED.get(first) if first else None)
            self.observe = gui.add_button("Observe walkers", icon=viser.Icon.EYE,
                                          hint="the observation phase: trace each walker, fit its habit model (VFB), "
                                               "guess its habit; predict = habit then uses these models")
            self.learned = gui.add_markdown("")
            self.message = gui.add_markdown("")
        self.predict.on_update(self.mute.guard(self._set_predict))
        self.horizon.on_update(self.mute.guard(self._set_horizon))
        self.pick.on_update(self.mute.guard(lambda _: self.sync(self.app.scene)))
        self.habit.on_update(self.mute.guard(self._set_habit))
        self.speed.on_update(self.mute.guard(self._set_speed))
        self.observe.on_click(lambda _: self._observe())
        self.gate.remember(self.pick)
        self.sync(sc)

    # ---- helpers ------------------------------------------------------------------------------
    def _note(self, line: str) -> None:
        self.message.content = line

    def selected(self) -> int | None:
        v = str(self.pick.value)
        return int(v.split()[1]) if v.startswith("walker ") else None

    # ---- callbacks ----------------------------------------------------------------------------
    def _set_predict(self, _: Any) -> None:
        mode = self.gate.choice(self.predict, "Predict", lambda: self.app.scene.space.predict)
        if mode is not None:
            self.app.update_scene(lambda s: with_space(s, predict=str(mode)))

    def _set_horizon(self, _: Any) -> None:
        v = HORIZON.admit(self.gate, self.horizon, lambda: HORIZON.clip(HORIZON.get(self.app.scene)))
        if v is not None:
            self.app.update_scene(lambda s: HORIZON.put(s, v))

    def _set_habit(self, _: Any) -> None:
        i = self.selected()
        habit = self.gate.choice(self.habit, "Habit", lambda: self._current("habit", HABITS[0]))
        if i is not None and habit is not None:
            self.app.update_scene(lambda s: with_walker(s, i, habit=str(habit)))

    def _set_speed(self, _: Any) -> None:
        i = self.selected()
        v = SPEED.admit(self.gate, self.speed, lambda: SPEED.clip(self._current("speed", SPEED.default)))
        if i is not None and v is not None:
            self.app.update_scene(lambda s: SPEED.put(s, i, v))

    def _current(self, key: str, default: Any) -> Any:
        i, sc = self.selected(), self.app.scene
        return getattr(sc.walkers[i], key) if i is not None and i < len(sc.walkers) else default

    def _observe(self) -> None:
        sc = self.app.scene
        if not sc.walkers:
            self._note("no walkers to observe in this scene")
            return
        started = self.walkers.observe(sc)
        self._note("" if started else "⚠ the observation phase is already running — its result will show here")
        self.sync(sc)

    # ---- from the scene -----------------------------------------------------------------------
    def sync(self, scene: Scene) -> None:
        """Show the scene's walkers and what the space learned (the sandbox calls it after every change)."""
        with self.mute():
            self.folder.visible = bool(scene.walkers)
            self.none_note.visible = not scene.walkers
            names = _names(scene)
            if tuple(self.pick.options) != names:
                self.pick.options = names
                self.pick.value = names[0]
            if self.predict.value != scene.space.predict:
                self.predict.value = scene.space.predict
            h = HORIZON.clip(HORIZON.get(scene))
            if float(self.horizon.value) != h:
                self.horizon.value = h
            i = self.selected()
            if i is not None and i < len(scene.walkers):
                w = scene.walkers[i]
                if self.habit.value != w.habit:
                    self.habit.value = w.habit
                s = SPEED.clip(SPEED.get(w))
                if float(self.speed.value) != s:
                    self.speed.value = s
            self.habit.disabled = self.speed.disabled = self.observe.disabled = not scene.walkers
        text = learned_text(scene, self.walkers.observations(scene), self.walkers.observing, self.walkers.message)
        if self.learned.content != text:
            self.learned.content = text


def _names(scene: Scene) -> tuple[str, ...]:
    return tuple(f"walker {i}" for i in range(len(scene.walkers))) or ("(no walkers)",)
