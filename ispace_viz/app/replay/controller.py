"""Side-by-side replays in the sandbox: the "Learn & replay" panel and the replay GUI.

:class:`ReplayController` is the session's replay feature (built by the session, one of the
stage's guests):

* the Learn panel (:mod:`ispace_viz.app.replay.learn_panel`) learns the live scene in a worker thread;
* the result opens the three-room view (:mod:`ispace_viz.app.replay.view`): the stage hides the
  live room and pauses its loop, and "Back to live sandbox" gives it back exactly as it was;
* the "Replay" folder: the Timeline slider (s), Play / Pause / speed, overlay mode, the metrics
  table, a uPlot of each model's distance to the teacher path, save / load of replay folders;
* an encounter replay (:mod:`ispace_viz.app.replay.encounter_panel`: "Replay encounter" on a walker
  scene, or a loaded encounter folder) plays predict none / default / habit in the same view,
  each lane with its walkers (:class:`~ispace_viz.app.replay.encounter_data.EncounterRuns`);
* :meth:`ReplayController.on_scene_changed` (a scene listener) compares the live scene with the
  one the runs were learned on and marks the replay stale (GUI banner, a label in every room, a
  Re-learn button) when they differ.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import viser

from ispace_viz.app.replay.data import (
    RUNS,
    ReplayRuns,
    changed_parts,
    config_note,
    metrics_markdown,
    scene_fingerprint,
)
from ispace_viz.app.replay.encounter_data import EncounterRuns
from ispace_viz.app.replay.encounter_panel import EncounterPanel
from ispace_viz.app.replay.folders import load_replay
from ispace_viz.app.replay.learn_panel import LearnPanel, learn_defaults, learn_table
from ispace_viz.app.replay.view import COLOR_NAMES, COLORS, ReplayView
from ispace_viz.app.stage import LiveRoom, Show, Stage
from ispace_viz.app.support import gate
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.loops import Loop
from ispace_viz.app.support.paths import replay_dir
from ispace_viz.core.world import Scene
from ispace_viz.learn.encounter_replay import EncounterReplay
from ispace_viz.learn.encounter_storage import save_encounter
from ispace_viz.learn.storage import ReplayLoadError, save_result

#: Playback frame rate of the timeline (Hz).
PLAYBACK_HZ = 30.0
#: Playback speed, × real time.
SPEED = Control("speed", "Speed (×)", 0.1, 4.0, 0.1, default=1.0, hint="playback speed, × real time")


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


class ReplayController:
    """Owns the replay view and its GUI; shows on the session's stage.

    Args:
        app: the live sandbox (the scene learned, the ``[learn]`` table of the scene file).
        stage: the room it shows in (it registers as the replay show).
        order: where its first folder goes in the GUI.
    """

    def __init__(self, app: LiveRoom, stage: Stage, order: float | None = None) -> None:
        self.app = app
        self.stage = stage
        self.target = app.target
        self.view = ReplayView(self.target)
        self.result: Any = None
        self.runs: ReplayRuns | EncounterRuns | None = None
        self.fingerprint: dict | None = None
        self.stale_parts: list[str] = []
        self.showing = False
        self._lock = threading.RLock()
        self._player = Loop("ispace-replay", self._playback_tick)
        self._last_frame = 0.0
        loaded = app.loaded
        self._loaded = loaded
        self.learn = LearnPanel(self.target.gui, self._live_scene, self._on_learned, learn_defaults(loaded.raw),
                                order=order)
        self._build_gui()
        self.encounter = EncounterPanel(self.target.gui, self._live_scene,
                                        lambda rep, wall: self.install(rep, f"recorded in the GUI in {wall:.2f} s"))
        self._build_io()
        self.encounter.scene_changed(app.scene)
        stage.register(Show.REPLAY, self)

    # -- GUI ---------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.target.gui
        # Right below "Learn & replay": after a click on Learn its controls appear where the user is.
        self.folder = gui.add_folder("Replay", visible=False)
        with self.folder:
            self.stale_md = gui.add_markdown("", visible=False)
            self.relearn_button = gui.add_button("Re-learn", visible=False, color="orange",
                                                 hint="learn again on the live scene")
            self.back_button = gui.add_button("Back to live sandbox", icon=viser.Icon.ARROW_BACK)
            self.show_button = gui.add_button("Show replay", visible=False)
            self.timeline = gui.add_slider("Timeline", 0.0, 1.0, 0.01, 0.0, hint="time of all three runs, s")
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.pause_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
            self.speed = SPEED.slider(gui)
            self.overlay = gui.add_checkbox("Overlay (one room)", False,
                                            hint="all three paths in the teacher's room, in their own colours")
            self.readout = gui.add_markdown("")
            self.legend = gui.add_markdown(" · ".join(f"**{COLOR_NAMES[k]}** {lab}" for k, lab in RUNS))
            self.metrics_md = gui.add_markdown("")
            self.plot = gui.add_uplot(
                (np.zeros(2), np.zeros(2), np.zeros(2)),
                ({"label": "t (s)"}, {"label": "PBG (m)", "stroke": _hex(COLORS["pbg"]), "width": 2},
                 {"label": "VFB (m)", "stroke": _hex(COLORS["vfb"]), "width": 2}),
                title="Distance to the teacher path (m)", aspect=1.6,
                scales={"x": {"time": False, "auto": True}})  # seconds, not dates
        self.timeline.on_update(lambda _: self._on_timeline())
        self.play_button.on_click(lambda _: self.play())
        self.pause_button.on_click(lambda _: self.pause())
        self.overlay.on_update(lambda _: self._on_overlay())
        self.back_button.on_click(lambda _: self.back_to_live())
        self.show_button.on_click(lambda _: self.show_replay())
        self.relearn_button.on_click(lambda _: self.learn.start())

    def _build_io(self) -> None:
        """Always shown, last in the tab: a saved replay can be loaded before anything is learned."""
        gui = self.target.gui
        with gui.add_folder("Save / load a replay", expand_by_default=False):
            self.path_text = gui.add_text("Replay folder", "replays/latest", hint="a folder path on the server")
            self.save_button = gui.add_button("Save replay", icon=viser.Icon.DEVICE_FLOPPY)
            self.load_button = gui.add_button("Load replay", icon=viser.Icon.FOLDER_OPEN)
            self.io_md = gui.add_markdown("")
        self.save_button.on_click(lambda _: self.save(self.path_text.value))
        self.load_button.on_click(lambda _: self.load(self.path_text.value))

    def _live_scene(self) -> Scene:
        return self.app.scene

    # -- installing a replay -----------------------------------------------------------------
    def _on_learned(self, result: Any, wall_s: float) -> None:
        self.install(result, f"learned in the GUI in {wall_s:.2f} s")

    def install(self, result: Any, source: str) -> None:
        """Show a learn result or a recorded encounter (made here or loaded) in the replay view and
        switch to it."""
        encounter = isinstance(result, EncounterReplay)
        runs = EncounterRuns.of(result, source) if encounter else ReplayRuns.of(result, source)
        title, t, curves = runs.curves()
        first = runs.run(runs.lanes[0][0])
        dt = float(np.median(np.diff(first.t))) if len(first) > 1 else 0.01
        with self._lock:
            self.pause()
            self.result, self.runs = result, runs
            self.fingerprint = scene_fingerprint(runs.scene)
            self.view.show(runs)
            self.timeline.max = runs.duration_s
            self.timeline.step = dt
            self.timeline.value = 0.0
            table = (runs.metrics_markdown() if encounter else
                     metrics_markdown(runs.metrics, config_note(getattr(result, "config", None), runs.metrics)))
            self.metrics_md.content = f"**{runs.scene.name}** — {source}\n\n" + table
            self.legend.content = " · ".join(f"**{COLOR_NAMES[k]}** {lab}" for k, lab in runs.lanes)
            series = ({"label": "t (s)"}, *({"label": f"{label} (m)", "stroke": _hex(COLORS[k]), "width": 2}
                                            for k, label in runs.lanes if k in curves))
            with self.target.atomic():
                self.plot.title = title
                self.plot.series = series
                self.plot.data = (t, *(curves[k] for k, _ in runs.lanes if k in curves))
            self.folder.visible = True
            self._on_timeline()
        self.on_scene_changed(self._live_scene())
        self.show_replay()

    # -- live ↔ replay ------------------------------------------------------------------------
    def show_replay(self) -> None:
        """Take the room (the stage hides the live scene, pausing its loop) and show the rooms."""
        if self.runs is None:
            return
        self.stage.show(Show.REPLAY)
        with self._lock:
            self.view.set_visible(True)
            self.view.fit_cameras()
            self.showing = True
            self._show_player(True)

    def back_to_live(self) -> None:
        """One click back: the live nodes reappear and the loop resumes if it was playing."""
        self.pause()
        self.stage.back(Show.REPLAY)

    def leave(self) -> None:
        """The stage takes the room back (for the live room or the compare): hide the rooms."""
        self.pause()
        with self._lock:
            self.view.set_visible(False)
            self.showing = False
            self._show_player(False)

    def reframe(self) -> None:
        self.view.fit_cameras()

    def _show_player(self, showing: bool) -> None:
        """Playback controls only while the replay shows; "Show replay" while the live one does."""
        for h in (self.back_button, self.timeline, self.play_button, self.pause_button, self.speed, self.overlay,
                  self.readout, self.legend):
            h.visible = showing
        self.show_button.visible = not showing

    # -- timeline ------------------------------------------------------------------------------
    def _on_timeline(self) -> None:
        if self.runs is None:
            return
        v = gate.number("Timeline", self.timeline.value, 0.0, self.runs.duration_s).value
        t = float(v if v is not None else self.view.t_s)
        self.view.set_time(t)
        parts = []
        for key, label in self.runs.lanes:
            traj = self.runs.run(key)
            state = "running" if t < traj.t[-1] else f"ended at {traj.t[-1]:.2f} s ({traj.end_reason})"
            note = self.runs.lane_note(key, t)  # at the last recorded row at or before t
            parts.append(f"{label}: {state}" + (f", {note}" if note else ""))
        self.readout.content = f"t = {t:.2f} s of {self.runs.duration_s:.2f} s\n\n" + "  \n".join(parts)

    def set_time(self, t_s: float) -> None:
        """Move the Timeline (and so the three robots) to t_s."""
        self.timeline.value = float(t_s)

    def play(self) -> None:
        """Advance the Timeline in real time × Speed until its end (or Pause)."""
        if self.runs is None or self._player.running:
            return
        if self.timeline.value >= self.runs.duration_s:
            self.timeline.value = 0.0
        self.play_button.disabled, self.pause_button.disabled = True, False
        self._last_frame = time.perf_counter()
        self._player.start(first_wait_s=1.0 / PLAYBACK_HZ)

    def pause(self) -> None:
        self._player.stop(timeout=1.0)
        self.play_button.disabled, self.pause_button.disabled = False, True

    @property
    def playing(self) -> bool:
        return self._player.running

    def _playback_tick(self) -> float | None:
        """One frame of playback (the player's thread); None at the end of the Timeline."""
        if self.runs is None:
            return None
        now = time.perf_counter()
        speed = SPEED.verdict(self.speed.value).value or 1.0
        t = min(float(self.view.t_s) + (now - self._last_frame) * speed, self.runs.duration_s)
        self._last_frame = now
        self.timeline.value = t
        if t >= self.runs.duration_s:
            self.play_button.disabled, self.pause_button.disabled = False, True
            return None
        return 1.0 / PLAYBACK_HZ

    def _on_overlay(self) -> None:
        self.view.set_overlay(bool(self.overlay.value))
        if self.showing:
            self.view.fit_cameras()

    # -- staleness -------------------------------------------------------------------------------
    def on_scene_changed(self, scene: Scene) -> None:
        """Scene listener: compare the live scene with the replay's; flag or clear staleness.

        A newly loaded scene file with a ``[learn]`` table also sets the panel's learner settings.
        """
        self.encounter.scene_changed(scene)
        loaded = self.app.loaded
        if loaded is not self._loaded:
            self._loaded = loaded
            if learn_table(loaded.raw):
                self.learn.show_config(learn_defaults(loaded.raw))
        with self._lock:
            if self.fingerprint is None:
                return
            self.stale_parts = changed_parts(self.fingerprint, scene_fingerprint(scene),
                                             parts=self.runs.fingerprint_parts)
            recorded = self.runs.scene.name
            if self.stale_parts and recorded != scene.name:
                # another scene: its zones drawn into these rooms would mean nothing
                self.stale_md.content = (f"**⚠ Replay of another scene:** these runs were recorded on *{recorded}*; "
                                         f"the live scene is *{scene.name}*. "
                                         + ("Replay encounter to record this one." if self._is_encounter
                                            else "Learn to learn this one."))
                self.view.set_stale(f"RECORDED ON {recorded} — the live scene is {scene.name}")
            elif self.stale_parts:
                what = ", ".join(self.stale_parts)
                self.stale_md.content = (f"**⚠ Stale replay:** the live scene's {what} changed since these runs "
                                         "were recorded. The rooms show the scene they were recorded in (the "
                                         "live scene's zones and goal in magenta); "
                                         + ("Replay encounter again for the live scene." if self._is_encounter
                                            else "Re-learn to learn the live scene."))
                self.view.set_stale(f"STALE — live scene's {what} changed", scene)
            else:
                self.view.set_stale(None)
            self.stale_md.visible = bool(self.stale_parts)
            self.relearn_button.visible = bool(self.stale_parts) and not self._is_encounter

    @property
    def _is_encounter(self) -> bool:
        return isinstance(self.result, EncounterReplay)

    @property
    def stale(self) -> bool:
        return bool(self.stale_parts)

    # -- save / load ------------------------------------------------------------------------------
    def save(self, directory: str) -> bool:
        """Save the current replay to a folder (the learner's format); message in the GUI."""
        if self.result is None:
            self.io_md.content = "Nothing to save yet: Learn or load a replay first."
            return False
        d = replay_dir(directory)
        try:
            (save_encounter if self._is_encounter else save_result)(self.result, d)
        except (OSError, ValueError) as e:
            self.io_md.content = f"**Could not save** to `{d}`: {e}"
            return False
        self.io_md.content = f"Saved to `{d.resolve()}`."
        return True

    def load(self, directory: str) -> bool:
        """Load a replay folder; a bad folder leaves everything as it was and says why."""
        try:
            result = load_replay(directory)
        except ReplayLoadError as e:
            self.io_md.content = f"**Could not load:** {e}. The current replay is unchanged."
            return False
        self.install(result, f"loaded from `{replay_dir(directory)}`")
        self.io_md.content = f"Loaded `{directory}`." + (" It was learned on a different scene (see the warning)."
                                                         if self.stale else "")
        return True

    def stop(self) -> None:
        """Stop playback and any running Learn (before the server stops)."""
        self.pause()
        self.learn.job.cancel()
        self.encounter.job.cancel()
        self.learn.job.wait(timeout=5.0)
        self.encounter.job.wait(timeout=5.0)
