"""The live sandbox: one :class:`~ispace_viz.core.run.sim.Simulation` driven in real time, shown in viser.

:class:`SandboxApp` owns the simulation, a loop thread that steps it at fixed dt in real time ×
the time scale, and the view, GUI and gizmos that map its state onto handles. Every parameter
change goes through :meth:`SandboxApp.update_scene`: a new frozen Scene, a new field, and the
robot continues from where it is. ``scene_listeners`` are called with the new Scene, outside
the lock, after any change (the replay panel's contract: :class:`~ispace_viz.app.replay.controller.LiveSandbox`).

The lock (an RLock: viser runs GUI callbacks in a thread pool) guards ``sim``, ``play``,
``clock``, ``loaded``, ``time_scale``, ``show_scan``, ``_version`` and ``_owes_push``: read or
write them only while holding it; viser handles are written outside it (a push copies what it
shows under the lock, then sends).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import viser

from ispace_viz.app.draw import meshes
from ispace_viz.app.draw.camera import frame_camera
from ispace_viz.app.draw.target import Target
from ispace_viz.app.live.field_cache import SHARED, FieldCache
from ispace_viz.app.live.gizmos import Gizmos
from ispace_viz.app.live.play_state import Phase, PlayState
from ispace_viz.app.live.status import LiveCopy, format_status, take_snapshot, zones_containing
from ispace_viz.app.live.view import LiveView
from ispace_viz.app.panels.panels import Panels
from ispace_viz.app.support.errors import ErrorOnce
from ispace_viz.app.support.jobs import Loop, RealTimeClock
from ispace_viz.app.walkers.live import LiveWalkers, status_lines
from ispace_viz.app.walkers.panel import WalkersPanel
from ispace_viz.core.geometry.gaps import overlap_message
from ispace_viz.core.run.sim import Simulation
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene, SceneError, load_scene, loads_scene, scene_to_toml

log = logging.getLogger(__name__)

#: Robot pose updates per second at most; trail, status and plots every FULL_EVERY-th push.
POSE_HZ = 30.0
FULL_EVERY = 3
#: Longest wall-clock gap the loop catches up on in one tick, s (after a stall it drops the rest).
MAX_CATCH_UP_S = 0.1
#: With Loop on, a finished run starts over this long after it ended, s (time to see how it ended).
LOOP_DELAY_S = 1.5


class SandboxApp:
    """The sandbox on a running viser server.

    Args:
        target: where the app adds its GUI and ``/live`` scene nodes: a viser server (shared by
            every tab) or a :class:`~ispace_viz.app.draw.target.Target` (one client's own sandbox).
        loaded: the scene to start with.
        scenes_dir: folder whose ``*.toml`` files fill the scene dropdown.
        test_mode: start paused, Loop off, no shadows (for tests, screenshots and software WebGL).
        start_on_connect: the robot starts (from its start pose) when the first browser connects,
            so the first look shows it driving; default: not ``test_mode``. (A per-client target's
            session is built when its browser connects: it starts at once.)
        loop: restart a finished run :data:`LOOP_DELAY_S` after it ended; default: not ``test_mode``.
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
        # Guards sim, play, clock, loaded, _version and _owes_push (see the module docstring).
        self.lock = threading.RLock()
        self.scene_listeners: list[Callable[[Scene], None]] = []
        self.loaded = loaded
        self._time_scale = 1.0
        self.show_scan = False
        self.start_on_connect = (not test_mode) if start_on_connect is None else bool(start_on_connect)
        # Waiting for the first browser: paused until then (a run started at server start would
        # have ended before anyone looked).
        self.play = PlayState(Phase.PAUSED)
        self.loop = (not test_mode) if loop is None else bool(loop)
        self._errors = ErrorOnce(log, "simulation loop failed")
        self.clock = RealTimeClock(MAX_CATCH_UP_S)
        self._version = 0
        self._owes_push = False  # the loop owes the browser one full push (the run ended or failed)
        self.loop_thread = Loop("ispace-viz-loop", self._loop_tick)  # the real-time loop
        self.walkers = LiveWalkers(self.target, lambda: self.update_scene(lambda s: s, source="walkers"),
                                   lambda: self.scene)
        self.sim = Simulation(loaded.scene, cache.field(loaded.scene), self.walkers.make)

        scene_api = self.target.scene
        scene_api.set_up_direction("+z")
        scene_api.configure_default_lights(cast_shadow=not test_mode)
        frame_camera(self.target, loaded.scene)
        self.view = LiveView(self.target, cache)
        self.gizmos = Gizmos(self.target, lambda change: self.update_scene(change, source="drag"))
        self.panels = Panels(self, layer_visible=dict(self.view.visible))
        self.walkers_panel = WalkersPanel(self, self.walkers, self.panels.obstacles_folder)
        self.view.build(loaded.scene, self.sim.live_field, self._version)
        self.walkers.build(loaded.scene, self.view.nodes)
        self.gizmos.build(loaded.scene)
        self.panels.show_scene_message(loaded, "loaded")
        self.push(full=True)
        if self.target.shared:
            self.server.on_client_connect(self._on_connect)
        else:  # this session exists because its browser has just connected
            self._on_connect(self.target.client)

    def _on_connect(self, client: viser.ClientHandle) -> None:
        """The first browser starts the robot from its start pose (later ones just watch)."""
        with self.lock:
            first, self.start_on_connect = self.start_on_connect, False
        if first:
            self.reset()
            self.resume()

    # ---- contract API ---------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        """The current scene (frozen; change it with :meth:`update_scene`)."""
        with self.lock:
            return self.sim.scene

    @property
    def playing(self) -> bool:
        with self.lock:
            return self.play.playing

    @property
    def time_scale(self) -> float:
        """Simulated seconds per wall-clock second (> 0)."""
        return self._time_scale

    @time_scale.setter
    def time_scale(self, value: float) -> None:
        value = float(value)
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"time scale must be a positive number (got {value!r})")
        with self.lock:
            self._time_scale = value

    def start(self) -> None:
        """Start the real-time loop thread (idempotent)."""
        if self.loop_thread.running:
            return
        self._last_tick = self._next_push = time.perf_counter()
        self._pushes = 0
        self.loop_thread.start()

    def stop(self) -> None:
        """Stop the loop, the observation phase and the layer worker (the server keeps running;
        stop it afterwards)."""
        self.loop_thread.stop(timeout=5.0)
        self.walkers.stop()
        self.view.stop()

    def pause(self) -> None:
        with self.lock:
            self.start_on_connect = False  # a pause (--paused, the replay view) is not undone by a browser
            self.play.pause()
        self.panels.show_playing(False)
        self.push(full=True)

    def resume(self) -> None:
        """Play; a finished run (goal, timeout, left the room) or a failed one starts over first.

        While the goal is inside a zone the loop stays paused (Status says why) and resumes by
        itself once the goal or the zone is moved.
        """
        with self.lock:
            if self.sim.done or self.play.needs_restart:
                self.sim.reset()
            blocked = self._blocked()
            self.play.play(blocked)
            playing = self.play.playing
        self.panels.show_playing(playing)
        if blocked:
            self.push(full=True)

    def set_live_visible(self, visible: bool) -> None:
        """Show/hide every live 3D node (room, zones, field layers, robot, trail, gizmos)."""
        self.view.set_visible(visible)
        self.gizmos.set_visible(visible and self.panels.gizmos_wanted())

    # ---- what the panels call (besides the contract API) ----------------------------------
    def set_gizmos_visible(self, visible: bool) -> None:
        self.gizmos.set_visible(visible)

    def set_layer_visible(self, key: str, visible: bool) -> None:
        """Show/hide one layer of the view ("arrows", "trail", "scan", …); a shown field layer is
        recomputed for the current scene."""
        if key == "scan":
            with self.lock:
                self.show_scan = bool(visible)
        self.view.set_layer_visible(key, visible)
        if visible and key in ("arrows", "streamlines", "equidistant", "saddles"):
            self.refresh_layers()

    def set_loop(self, on: bool) -> None:
        """Loop: a run that ends in the live loop starts over :data:`LOOP_DELAY_S` later."""
        with self.lock:
            self.loop = bool(on)

    def set_arrow_style(self, density: int | None = None, color_mode: str | None = None) -> None:
        """Arrows per side and/or their colouring; the field layers are recomputed."""
        if density is not None:
            self.view.arrow_density = int(density)
        if color_mode is not None:
            self.view.color_mode = str(color_mode)
        self.refresh_layers()

    def reload(self) -> None:
        """Read the current scene's file again (an upload: re-validate the text it came with)."""
        with self.lock:
            loaded = self.loaded
        if Path(loaded.scene.source).is_file():
            self.load_path(loaded.scene.source)
        else:
            self.load(loaded)

    def reset_to_file(self) -> None:
        """Undo every slider and drag: load the scene as it was loaded."""
        with self.lock:
            loaded = self.loaded
        self.load(loaded)

    # ---- simulation control ----------------------------------------------------------------
    def reset(self) -> None:
        """Start over from the start pose; clears an error. Resumes if the loop paused itself."""
        with self.lock:
            self.sim.reset()
            self.play.restart(self._blocked())
            playing = self.play.playing
        self.panels.show_playing(playing)
        self.push(full=True)

    def step_once(self) -> None:
        """One fixed step of dt (the Step button)."""
        with self.lock:
            if self.walkers.pending(self.sim):  # no step without the learned habits the scene asks for
                return
            if self.sim.done:
                self.sim.reset()
                self.play.rewound()
            try:
                self.sim.step(1)
            except Exception as e:  # shown in the status, never raised into viser's thread pool
                self._fail(e)
            else:
                if self.sim.done and not self.play.needs_restart:
                    self.play.finish()
        self.push(full=True)

    def _blocked(self) -> bool:
        """The run cannot go on by itself: the goal is inside a zone, or a ``habit`` run waits for
        the observation phase (:meth:`LiveWalkers.pending`)."""
        return bool(zones_containing(self.sim.scene.goal, self.sim.field)) or self.walkers.pending(self.sim)

    def _fail(self, e: BaseException) -> None:
        self._errors.report(e)  # one traceback per distinct error, not one per tick
        with self.lock:
            self.play.fail(f"{type(e).__name__}: {e}")
            self._owes_push = True

    # ---- scene changes ---------------------------------------------------------------------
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
        with self.lock:
            try:
                new = change(self.sim.scene)
                field = self.cache.field(new)
                if field.overlapping:  # the loader refuses these too (no-entry needs disjoint zones)
                    raise ValueError(overlap_message(*field.overlapping[0]))
            except (ValueError, ArithmeticError) as e:
                rejected = f"⚠ change rejected ({source}): {e}"
            except Exception as e:  # a bug, not bad input: logged once, and the current scene keeps running
                self._errors.report(e)
                rejected = f"⚠ change rejected ({source}): {type(e).__name__}: {e}"
            else:
                rejected = ""
                restarted = restart or self.sim.t == 0.0
                self.sim.set_scene(new, field, restart=restarted)
                field = self.sim.live_field  # among walkers: the field rebuilt from their zones
                self._version += 1
                version = self._version
                self.play.scene_changed(self._blocked(), restarted)
                playing = self.play.playing
        if rejected:
            self.panels.set_scene_message(rejected)
            return False
        self.view.update_field(new, field, version)
        self.view.request_slow(new, field, version)
        if source != "drag":  # a drag moves its own gizmo; anything else may move (or add) one
            self.gizmos.sync(new)
        else:  # a turned zone or start pose: its angle / heading slider follows
            self.panels.sync_values(new)
        self.panels.show_playing(playing)
        self.push(full=True)
        self._notify(new)
        return True

    def refresh_layers(self, slow: bool = True) -> None:
        """Recompute the field layers of the current scene (after a density or visibility change;
        among walkers, as they move: the arrows, and with ``slow`` the gradient lines and σ_eq)."""
        with self.lock:
            self._version += 1
            version, scene, field = self._version, self.sim.scene, self.sim.live_field
        self.view.update_field(scene, field, version)
        if slow:
            self.view.request_slow(scene, field, version)

    def load(self, loaded: LoadedScene) -> None:
        """Replace the scene (a file, an upload): the robot starts over, the view is rebuilt."""
        with self.lock:
            field = self.cache.field(loaded.scene)
            self.sim.set_scene(loaded.scene, field, restart=True)
            field = self.sim.live_field
            self.loaded = loaded
            self._version += 1
            version = self._version
            self.play.loaded(self._blocked())
        frame_camera(self.target, loaded.scene)
        self.view.build(loaded.scene, field, version)
        self.walkers.build(loaded.scene, self.view.nodes)
        self.gizmos.build(loaded.scene)
        self.panels.sync_from_scene(loaded.scene)
        self.panels.show_scene_message(loaded, "loaded")
        self.push(full=True)
        self._notify(loaded.scene)

    def load_path(self, path: str | Path) -> bool:
        """Load a scene file; a SceneError is shown in the GUI and the current scene keeps running."""
        try:
            loaded = load_scene(path)
        except SceneError as e:
            self.panels.set_scene_message(f"⚠ {e} — keeping '{self.scene.name}'")
            return False
        self.load(loaded)
        return True

    def load_text(self, text: str, source: str) -> bool:
        """Load a scene from TOML text (an upload), with the same error handling as :meth:`load_path`."""
        try:
            # "upload:room.toml" → "room" (the name defaults to the file's stem, as for files)
            stem = Path(source.split(":", 1)[-1]).stem
            loaded = loads_scene(text, source, default_name=stem or "upload")
        except SceneError as e:
            self.panels.set_scene_message(f"⚠ {e} — keeping '{self.scene.name}'")
            return False
        self.load(loaded)
        return True

    def scene_toml(self) -> tuple[str, str]:
        """(name, TOML text) of the current scene, every slider and drag applied (Download button)."""
        sc = self.scene
        return sc.name, scene_to_toml(sc)

    def _notify(self, scene: Scene) -> None:
        for fn in list(self.scene_listeners):
            try:
                fn(scene)
            except Exception:
                log.exception("scene listener %r failed", fn)

    # ---- the real-time loop ----------------------------------------------------------------
    def _loop_tick(self) -> float:
        """One pass of the real-time loop (its thread only); the seconds until the next one."""
        playing = False
        now = time.perf_counter()
        elapsed, self._last_tick = now - self._last_tick, now
        try:
            with self.lock:
                self._tick(elapsed)
                playing = self.play.playing
                owes, self._owes_push = self._owes_push, False
            # paused and unchanged: nothing to send (GUI changes push by themselves)
            if now >= self._next_push and (playing or owes):
                self._pushes += 1
                self.push(full=self._pushes % FULL_EVERY == 0 or owes)
                self._next_push = now + 1.0 / POSE_HZ
            elif owes:
                with self.lock:
                    self._owes_push = True  # not yet: the next push is full
            due = self.walkers.layers_due(now) if playing else None  # among walkers the field moves
            if due is not None:
                self.refresh_layers(slow=due)
        except Exception as e:  # the loop never dies: it pauses in the error state and keeps serving
            try:
                self._fail(e)
                self.push(full=True)
            except Exception as e2:
                self._errors.report(e2)
        return 0.004 if playing else 0.02

    def _tick(self, elapsed: float) -> None:
        """Advance the run by the steps the clock owes (call under the lock); with Loop on, a run
        that ended here starts over :data:`LOOP_DELAY_S` later."""
        if not self.play.playing:
            self.clock.idle()
            if self.loop and self.play.loop_due(time.perf_counter(), LOOP_DELAY_S):
                self.sim.reset()
                self.play.play(self._blocked())
                self._owes_push = True
            return
        if not self.sim.done:
            dt, scale = self.sim.scene.sim.dt, self._time_scale
            n = self.clock.owed(elapsed, dt, scale)
            if n:
                t0 = time.perf_counter()
                taken = self.sim.step(n)
                self.clock.stepped(n, taken, dt, scale, time.perf_counter() - t0)
            self.clock.ticked(elapsed, scale)
        if self.sim.done:  # a finished run is an ordinary pause: Play (or Loop) starts it over
            self.play.finish(time.perf_counter())
            self._owes_push = True

    def push(self, full: bool = False) -> None:
        """Send the robot pose (and with ``full`` the trail, status, plots, scan) in one batch.

        Under the lock it copies only the pose and the last controls, and (``full``) takes the
        record's O(1) snapshot (``Simulation.live_record``); the record's copy, the status, the scan
        and every viser write are computed from those outside it.
        """
        with self.lock:
            sim = self.sim
            live = LiveCopy.of(sim)
            last = sim.last
            theta = float(last.theta[0]) if last is not None else 0.0
            inside = bool(last is not None and last.sample.d1[0] < 0)
            if full:
                record = sim.live_record()  # O(1): views of the written rows; copied below, outside
                playing, error, speed_ratio = self.play.playing, self.play.error, self.clock.speed_ratio
            show_scan = self.show_scan
            walkers = self.walkers.copy(sim)
        x, y, phi, scene = live.x, live.y, live.phi, live.scene
        if full:
            traj = record.trajectory()
            snap = take_snapshot(live, traj, playing, error, speed_ratio)
            inside = bool(np.isfinite(snap.clearance) and snap.clearance < 0)
        scan = meshes.scan_segments(x, y, phi, scene) if full and show_scan else None
        with self.view.nodes, self.target.atomic():  # nodes first: a scene load may be rebuilding them
            self.view.update_robot(x, y, phi, theta, inside)
            self.walkers.draw(walkers)
            if full:
                self.view.update_trail(traj.x, traj.y)
                self.view.update_scan(scan)
                self.panels.set_status("  \n".join([format_status(snap), *status_lines(walkers)]))
                self.panels.show_field_info(snap.q, snap.q_auto, snap.delta_used, snap.clamped)
                self.panels.plots.update(traj, float(np.hypot(*scene.room)))
                self.panels.show_playing(snap.playing)
