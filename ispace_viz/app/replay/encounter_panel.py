"""The "Encounter replay" controls: record the live walker scene under predict none / default / habit.

One button, "Replay encounter (none / default / habit)", in its own folder of the Learn & replay
tab: it takes
the live scene as it is at the click and, in a worker thread (the live loop keeps running),
observes its walkers and runs the encounter once per predict mode
(:func:`~ispace_viz.learn.encounter_replay.record_encounter`), then hands the result to the replay
view, which opens with the three lanes. Trial −1 is the scene's own starts; trial k ≥ 0 is the
k-th randomised variant of ``ispace-viz encounter --seed S`` (the same situation, the same
observation). Cancel stops it; nothing changes. On a scene without walkers the folder is hidden
(nothing in it could act on that scene).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import viser

from ispace_viz.app.replay.learn_panel import show_progress, show_started
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.jobs import Job
from ispace_viz.core.run.engine import Cancelled
from ispace_viz.core.world import Scene
from ispace_viz.learn.encounter import EncounterConfig
from ispace_viz.learn.encounter_replay import EncounterReplay, record_encounter

log = logging.getLogger(__name__)

#: Trials of the encounter a GUI trial number indexes (``ispace-viz encounter``'s default).
GUI_TRIALS = 40
BUTTON_LABEL = "Replay encounter (none / default / habit)"
NO_WALKERS = "The live scene has no walkers: load a scene with `[[walker]]` tables (e.g. fig4_two_walkers)."
TRIAL = Control("trial", "Trial", -1, GUI_TRIALS - 1, 1, default=-1, integer=True,
                hint=f"−1: the scene's own starts; k: trial k of `ispace-viz encounter --trials {GUI_TRIALS} --seed S`")
ENCOUNTER_SEED = Control("seed", "Encounter seed", 0, 2**31 - 1, 1, integer=True,
                         hint="seed of the trials and observations")


class EncounterPanel:
    """The encounter controls inside ``folder`` (see the module docstring).

    Args:
        gui: the GUI API (the server's or one client's); the folder goes into its current container.
        get_scene: a snapshot of the live scene (called at the click).
        on_result: called in the worker thread with the recorded encounter and the wall time, s.
    """

    def __init__(self, gui: viser.GuiApi, get_scene: Callable[[], Scene],
                 on_result: Callable[[EncounterReplay, float], None]) -> None:
        self._get_scene = get_scene
        self._on_result = on_result
        self.job = Job("ispace-encounter")
        self._has_walkers = False
        with gui.add_folder("Encounter replay", expand_by_default=True, visible=False) as self.folder:
            self.trial = TRIAL.number_box(gui, max=GUI_TRIALS - 1)
            self.seed = ENCOUNTER_SEED.number_box(gui)
            self.button = gui.add_button(BUTTON_LABEL, icon=viser.Icon.WALK,
                                         hint="observe the walkers, run the encounter with each predict mode, replay")
            self.cancel_button = gui.add_button("Cancel encounter", disabled=True, color="red")
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.status = gui.add_markdown("")
        self.button.on_click(lambda _: self.start())
        self.cancel_button.on_click(lambda _: self.job.cancel())

    def scene_changed(self, scene: Scene) -> None:
        """Show the folder on a walker scene, hide it otherwise (a running recording keeps it shown
        until it ends)."""
        self._has_walkers = bool(scene.walkers)
        self.folder.visible = self._has_walkers or self.job.running
        if not self.job.running:
            self.button.disabled = not self._has_walkers
            if not self._has_walkers:
                self.status.content = NO_WALKERS
            elif self.status.content == NO_WALKERS or not self.status.content:
                self.status.content = (f"{len(scene.walkers)} walker(s): replay the encounter with predict = none, "
                                       "default and habit side by side.")

    def start(self) -> bool:
        """Record the live scene's encounter in a worker (False: already running, or no walkers)."""
        return self.job.start(self._work, self._prepare)

    def _prepare(self) -> tuple[Scene, int | None, EncounterConfig] | None:
        scene = self._get_scene()
        if not scene.walkers:
            self.status.content = NO_WALKERS
            self.job.last_error = NO_WALKERS
            return None
        trial = TRIAL.verdict(self.trial.value).value
        seed = ENCOUNTER_SEED.verdict(self.seed.value).value
        trial = -1 if trial is None else int(trial)
        cfg = EncounterConfig(trials=GUI_TRIALS, seed=0 if seed is None else int(seed))
        self.button.disabled = True
        self.cancel_button.disabled = False
        which = "its own starts" if trial < 0 else f"trial {trial}"
        show_started(self.progress, self.status, f"Recording the encounter of *{scene.name}* ({which}) …")
        return scene, None if trial < 0 else trial, cfg

    def _progress(self, fraction: float, message: str) -> None:
        if self.job.progress_due(fraction):
            show_progress(self.progress, self.status, fraction, message)

    def _work(self, scene: Scene, trial: int | None, cfg: EncounterConfig) -> None:
        t0 = time.perf_counter()
        try:
            rep = record_encounter(scene, trial, cfg, progress=self._progress, cancel=self.job.cancel_event)
            wall = time.perf_counter() - t0
            self.job.last_seconds = wall
            self.status.content = f"Encounter recorded in {wall:.2f} s: " + ", ".join(
                f"{m} {'collided' if lane.summary['collision'] else 'no collision'}" for m, lane in rep.lanes.items())
            self._on_result(rep, wall)
        except Cancelled:
            self.status.content = f"Encounter cancelled after {time.perf_counter() - t0:.1f} s; nothing changed."
        except Exception as e:  # shown, logged, and the panel stays usable
            log.exception("encounter replay failed")
            self.job.last_error = f"{e.__class__.__name__}: {e}"
            self.status.content = f"**Encounter failed:** {self.job.last_error}"
        finally:
            self.progress.visible = False
            self.folder.visible = self._has_walkers
            self.button.disabled = not self._has_walkers
            self.cancel_button.disabled = True
