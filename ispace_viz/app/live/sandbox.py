"""The live sandbox: one :class:`~ispace_viz.core.run.sim.Simulation` driven in real time, shown in viser.

:class:`LiveSandbox` wires the pieces and is what the GUI folders and the session's features
call. It owns the run's state (:class:`~ispace_viz.app.live.state.LiveState`: everything its
lock guards, no viser), a loop thread that advances it at fixed dt in real time × the time
scale, and the view, panels, gizmos and walkers that map it onto handles
(:class:`~ispace_viz.app.live.push.Pusher` sends a push). Every parameter change goes through
:meth:`LiveSandbox.update_scene`: a new frozen Scene, a new field, and the robot continues from
where it is. ``scene_listeners`` are called with the new Scene, outside the lock, after any
change; ``new_scene_listeners`` before them when a load brings *another* scene (another name or
file; a reload or a reset to the file is the same scene). Viser handles are written outside the
state's lock (a push copies what it shows under the lock, then sends).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

import viser

from ispace_viz.app.draw.camera import frame_camera
from ispace_viz.app.draw.target import Target
from ispace_viz.app.live.field_cache import SHARED, FieldCache
from ispace_viz.app.live.gizmos import Gizmos
from ispace_viz.app.live.push import Pusher
from ispace_viz.app.live.scene_files import read_upload, refusal, scene_file
from ispace_viz.app.live.state import Changed, LiveState
from ispace_viz.app.live.view import LiveView
from ispace_viz.app.panels.panels import Panels
from ispace_viz.app.panels.tabs import Tabs
from ispace_viz.app.support.loops import SharedLoop
from ispace_viz.app.walkers.live import LiveWalkers
from ispace_viz.app.walkers.panel import WalkersPanel
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene, SceneError, load_scene

log = logging.getLogger(__name__)

#: Robot pose updates per second at most; the trail (and scan) every TRAIL_EVERY-th push, the
#: status and plots every FULL_EVERY-th (10 and 5 a second: a full push costs ~5 pose pushes, and
#: the status text and plots read as well at 5 a second; issue 23).
POSE_HZ = 30.0
TRAIL_EVERY = 3
FULL_EVERY = 6
#: The loop's shortest wait while playing and its wait while paused, s (paused, it only watches
#: for Loop's restart and for a push it owes).
MIN_TICK_S = 0.002
PAUSED_TICK_S = 0.05
#: The field layers a shown layer needs recomputed.
FIELD_LAYERS = ("arrows", "streamlines", "equidistant", "saddles")


def is_new_scene(old: Scene, new: Scene) -> bool:
    """True when a load brings another scene (name or file differ), not the same one again."""
    return (old.name, old.source) != (new.name, new.source)


class LiveSandbox:
    """The sandbox on a running viser server.

    Args:
        target: where the sandbox adds its GUI and ``/live`` scene nodes: a viser server (shared
            by every tab) or a :class:`~ispace_viz.app.draw.target.Target` (one client's own).
        loaded: the scene to start with.
        scenes_dir: folder whose ``*.toml`` files fill the scene dropdown.
        test_mode: start paused, Loop off, no shadows (for tests, screenshots and software WebGL).
        start_on_connect: the robot starts (from its start pose) when the first browser connects,
            so the first look shows it driving; default: not ``test_mode``. (A per-client target's
            session is built when its browser connects: it starts at once.)
        loop: restart a finished run :data:`~ispace_viz.app.live.state.LOOP_DELAY_S` after it
            ended; default: not ``test_mode``.
        cache: fields and field layers shared with the other sessions of the process.
    """

    def __init__(self, target: Target | viser.ViserServer, loaded: LoadedScene, scenes_dir: Path,
                 test_mode: bool = False, start_on_connect: bool | None = None,
                 loop: bool | None = None, cache: FieldCache = SHARED) -> None:
        self.target = target if isinstance(target, Target) else Target(target)
        self.server = self.target.server  # the server itself (port, stop); draw through self.target
        self.cache = cache
        self.scenes_dir = Path(scenes_dir)
        self.test_mode = test_mode
        self.scene_listeners: list[Callable[[Scene], None]] = []
        self.new_scene_listeners: list[Callable[[Scene], None]] = []
        self.walkers = LiveWalkers(self.target, lambda: self.update_scene(lambda s: s, source="walkers"),
                                   lambda: self.scene)
        self.state = LiveState(loaded, cache, self.walkers.make, self.walkers.pending,
                               start_on_connect=(not test_mode) if start_on_connect is None else bool(start_on_connect),
                               loop=(not test_mode) if loop is None else bool(loop))
        self.thread = SharedLoop("ispace-viz-loop", self._loop_tick)  # the real-time loop (one thread for all sessions)

        scene_api = self.target.scene
        scene_api.set_up_direction("+z")
        scene_api.configure_default_lights(cast_shadow=not test_mode)
        frame_camera(self.target, loaded.scene)
        self.view = LiveView(self.target, cache)
        self.gizmos = Gizmos(self.target, lambda change: self.update_scene(change, source="drag"))
        self.tabs = Tabs(self.target.gui)  # the session's features build their folders in the other tabs
        with self.tabs.live:
            self.panels = Panels(self, layer_visible=dict(self.view.visible))
        with self.tabs.walkers:
            self.walkers_panel = WalkersPanel(self, self.walkers)
        self.scene_listeners.append(self.walkers_panel.sync)
        self.pusher = Pusher(self.state, self.target, self.view, self.walkers, self.panels)
        field, version = self.state.sim.live_field, self.state.version
        self.view.build(loaded.scene, field, version)
        self.walkers.build(loaded.scene, self.view.nodes)
        self.gizmos.build(loaded.scene)
        self.panels.show_scene_message(loaded, "loaded")
        self.push(full=True)
        if self.target.shared:
            self.server.on_client_connect(self._on_connect)
        else:  # this session exists because its browser has just connected
            self._on_connect(self.target.client)

    def _on_connect(self, client: viser.ClientHandle | None) -> None:
        """The first browser starts the robot from its start pose (later ones just watch)."""
        if self.state.first_connect():
            self.reset()
            self.resume()

    # ---- what the panels and the features read ----------------------------------------------
    @property
    def scene(self) -> Scene:
        """The current scene (frozen; change it with :meth:`update_scene`)."""
        return self.state.scene

    @property
    def loaded(self) -> LoadedScene:
        """The scene as it was loaded (file or upload; its ``raw`` tables, its warnings)."""
        with self.state.lock:
            return self.state.loaded

    @property
    def playing(self) -> bool:
        return self.state.playing

    @property
    def time_scale(self) -> float:
        """Simulated seconds per wall-clock second (> 0)."""
        return self.state.time_scale

    @time_scale.setter
    def time_scale(self, value: float) -> None:
        self.state.time_scale = value

    @property
    def loop(self) -> bool:
        """Loop: a run that ends in the live loop starts over a moment later."""
        with self.state.lock:
            return self.state.loop

    # ---- the loop thread ----------------------------------------------------------------------
    def start(self) -> None:
        """Start the real-time loop thread (idempotent)."""
        if self.thread.running:
            return
        self._last_tick = self._next_push = time.perf_counter()
        self._pushes = 0
        self.thread.start()

    def stop(self) -> None:
        """Stop the loop, the observation phase and the layer worker (the server keeps running;
        stop it afterwards)."""
        self.thread.stop(timeout=5.0)
        self.walkers.stop()
        self.view.stop()

    def _locks_free(self) -> bool:
        """Neither the state's lock nor the view's nodes are held by another thread now (a scene
        load, a slider's new field): the shared loop thread does not wait for one session's work."""
        for lock in (self.state.lock, self.view.nodes):
            if not lock.acquire(blocking=False):
                return False
            lock.release()
        return True

    def _loop_tick(self) -> float:
        """One pass of the real-time loop (the loops' thread); the seconds until the next one.

        Every session's tick runs on one thread (:class:`~ispace_viz.app.support.loops.SharedLoop`):
        while this session's locks are busy the tick comes back in MIN_TICK_S instead of waiting
        (its clock counts the wall time since the last tick that ran, up to its catch-up window)."""
        if not self._locks_free():
            return MIN_TICK_S
        playing = False
        now = time.perf_counter()
        elapsed, self._last_tick = now - self._last_tick, now
        try:
            playing, owes = self.state.advance(elapsed)
            # paused and unchanged: nothing to send (GUI changes push by themselves)
            if now >= self._next_push and (playing or owes):
                self._pushes += 1
                self.push(full=self._pushes % FULL_EVERY == 0 or owes, trail=self._pushes % TRAIL_EVERY == 0)
                self._next_push = now + 1.0 / POSE_HZ
            elif owes:
                self.state.owe_push()  # not yet: the next push is full
            due = self.walkers.layers_due(now) if playing else None  # among walkers the field moves
            if due is not None:
                self.refresh_layers(slow=due)
        except Exception as e:  # the loop never dies: it pauses in the error state and keeps serving
            try:
                self.state.fail(e)
                self.push(full=True)
            except Exception as e2:
                self.state.errors.report(e2)
        if not playing:
            return PAUSED_TICK_S
        # Wake when the next pose push is due, not sooner: the clock owes whole steps for the wall
        # time that passed, so the run is the same, and a session costs ≤ POSE_HZ wake-ups a second
        # (at 250 a second the wake-ups alone were ~1.5% of a core per session; issue 23).
        return min(max(self._next_push - time.perf_counter(), MIN_TICK_S), 1.0 / POSE_HZ)

    def push(self, full: bool = False, trail: bool = False) -> None:
        """Send the robot pose (with ``trail`` the trail and scan, with ``full`` also the status and
        plots) in one batch."""
        self.pusher.push(full, trail)

    # ---- play ---------------------------------------------------------------------------------
    def pause(self) -> None:
        self.state.pause()
        self.panels.show_playing(False)
        self.push(full=True)

    def resume(self) -> None:
        """Play; a finished run (goal, timeout, left the room) or a failed one starts over first.

        While the goal is inside a zone the loop stays paused (Status says why) and resumes by
        itself once the goal or the zone is moved.
        """
        playing, blocked = self.state.resume()
        self.panels.show_playing(playing)
        if blocked:
            self.push(full=True)

    def reset(self) -> None:
        """Start over from the start pose; clears an error. Resumes if the loop paused itself."""
        self.panels.show_playing(self.state.reset())
        self.push(full=True)

    def step_once(self) -> None:
        """One fixed step of dt (the Step button)."""
        self.state.step_once()
        self.push(full=True)

    # ---- what the panels set ------------------------------------------------------------------
    def set_live_visible(self, visible: bool) -> None:
        """Show/hide every live 3D node (room, zones, field layers, robot, trail, gizmos)."""
        self.view.set_visible(visible)
        self.gizmos.set_visible(visible and self.panels.gizmos_wanted())

    def set_gizmos_visible(self, visible: bool) -> None:
        self.gizmos.set_visible(visible)

    def set_layer_visible(self, key: str, visible: bool) -> None:
        """Show/hide one layer of the view ("arrows", "trail", "scan", …); a shown field layer is
        recomputed for the current scene."""
        if key == "scan":
            with self.state.lock:
                self.state.show_scan = bool(visible)
        self.view.set_layer_visible(key, visible)
        if key in FIELD_LAYERS:  # shown: recomputed for this scene; either way the legend follows
            self.refresh_layers()

    def set_loop(self, on: bool) -> None:
        """Loop: a run that ends in the live loop starts over a moment later."""
        with self.state.lock:
            self.state.loop = bool(on)

    def set_arrow_style(self, density: int | None = None, color_mode: str | None = None) -> None:
        """Arrows per side and/or their colouring; the field layers are recomputed."""
        if density is not None:
            self.view.arrow_density = int(density)
        if color_mode is not None:
            self.view.color_mode = str(color_mode)
        self.refresh_layers()

    # ---- scene changes ------------------------------------------------------------------------
    def update_scene(self, change: Callable[[Scene], Scene], restart: bool = False, source: str = "gui") -> bool:
        """Apply a parameter change: new scene → new field → sim continues (or restarts).

        Args:
            change: pure function old scene → new scene.
            restart: put the robot back at the start pose.
            source: what caused it: "drag" (the dragged gizmo moves itself; the angle/heading
                sliders follow) or anything else (the gizmos follow the new scene).

        Returns:
            True if applied; False if the change was invalid (the message is shown in the GUI and
            the current scene keeps running).
        """
        done = self.state.change(change, restart, source)
        if not isinstance(done, Changed):
            self.panels.set_scene_message(done)
            return False
        new = done.scene
        self.view.update_field(new, done.field, done.version)
        self.view.request_slow(new, done.field, done.version)
        if source != "drag":  # a drag moves its own gizmo; anything else may move (or add) one
            self.gizmos.sync(new)
        else:  # a turned zone or start pose: its angle / heading slider follows
            self.panels.sync_values(new)
        self.panels.show_playing(done.playing)
        self.push(full=True)
        self._notify(new)
        return True

    def refresh_layers(self, slow: bool = True) -> None:
        """Recompute the field layers of the current scene (after a density or visibility change;
        among walkers, as they move: the arrows, and with ``slow`` the gradient lines and σ_eq)."""
        scene, field, version = self.state.next_layers()
        self.view.update_field(scene, field, version)
        if slow:
            self.view.request_slow(scene, field, version)

    def load(self, loaded: LoadedScene) -> None:
        """Replace the scene (a file, an upload): the robot starts over, the view is rebuilt."""
        old = self.scene
        field, version = self.state.load(loaded)
        frame_camera(self.target, loaded.scene)
        self.view.build(loaded.scene, field, version)
        self.walkers.build(loaded.scene, self.view.nodes)
        self.gizmos.build(loaded.scene)
        self.panels.sync_from_scene(loaded.scene)
        self.panels.show_scene_message(loaded, "loaded")
        self.push(full=True)
        if is_new_scene(old, loaded.scene):
            self._notify(loaded.scene, self.new_scene_listeners)
        self._notify(loaded.scene)

    def _notify(self, scene: Scene, listeners: list[Callable[[Scene], None]] | None = None) -> None:
        for fn in list(self.scene_listeners if listeners is None else listeners):
            try:
                fn(scene)
            except Exception:
                log.exception("scene listener %r failed", fn)

    # ---- scene files --------------------------------------------------------------------------
    def load_path(self, path: str | Path) -> bool:
        """Load a scene file; a SceneError is shown in the GUI and the current scene keeps running."""
        return self._load_from(lambda: load_scene(path))

    def load_text(self, text: str, source: str) -> bool:
        """Load a scene from TOML text (an upload), with the same error handling as :meth:`load_path`."""
        return self._load_from(lambda: read_upload(text, source))

    def _load_from(self, read: Callable[[], LoadedScene]) -> bool:
        try:
            loaded = read()
        except SceneError as e:
            self.panels.set_scene_message(refusal(e, self.scene.name))
            return False
        self.load(loaded)
        return True

    def reload(self) -> None:
        """Read the current scene's file again (an upload: re-validate the text it came with)."""
        loaded = self.loaded
        if Path(loaded.scene.source).is_file():
            self.load_path(loaded.scene.source)
        else:
            self.load(loaded)

    def reset_to_file(self) -> None:
        """Undo every slider and drag: load the scene as it was loaded."""
        self.load(self.loaded)

    def scene_toml(self) -> tuple[str, str]:
        """(name, TOML text) of the current scene, every slider and drag applied (Download button)."""
        return scene_file(self.scene)
