"""The live sandbox: one :class:`~ispace_viz.core.sim.Simulation` driven in real time, shown in viser.

:class:`SandboxApp` owns the simulation under an ``RLock`` (viser runs GUI callbacks in a thread
pool), a loop thread that steps it at fixed dt in real time × the time scale, and the view, GUI
and gizmos that map its state onto handles. Every parameter change goes through
:meth:`SandboxApp.update_scene`: a new frozen Scene (``dataclasses.replace``), a new field, and the
robot continues from where it is.

Public API (used by the replay panel): ``server``, ``lock``, ``sim``, ``scene``, ``start()``,
``stop()``, ``pause()``, ``resume()``, ``playing``, ``set_live_visible(bool)`` and
``scene_listeners`` (each called with the new Scene, outside the lock, after any change).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import viser

from ispace_viz.app import meshes
from ispace_viz.app.gizmos import Gizmos
from ispace_viz.app.panels import Panels
from ispace_viz.app.status import format_status, take_snapshot, zones_containing
from ispace_viz.app.view import LiveView
from ispace_viz.core.sim import Simulation
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene, SceneError, load_scene, loads_scene, scene_to_toml

log = logging.getLogger(__name__)

#: Robot pose updates per second at most; trail, status and plots every FULL_EVERY-th push.
POSE_HZ = 30.0
FULL_EVERY = 3
#: Longest wall-clock gap the loop catches up on in one tick, s (after a stall it drops the rest).
MAX_CATCH_UP_S = 0.1


class SandboxApp:
    """The sandbox on a running viser server.

    Args:
        server: the viser server (the app adds its GUI and ``/live`` scene nodes to it).
        loaded: the scene to start with.
        scenes_dir: folder whose ``*.toml`` files fill the scene dropdown.
        test_mode: start paused, no shadows (for tests, screenshots and software WebGL).
    """

    def __init__(self, server: viser.ViserServer, loaded: LoadedScene, scenes_dir: Path,
                 test_mode: bool = False) -> None:
        self.server = server
        self.scenes_dir = Path(scenes_dir)
        self.test_mode = test_mode
        self.lock = threading.RLock()
        self.scene_listeners: list[Callable[[Scene], None]] = []
        self.loaded = loaded
        self.time_scale = 1.0
        self.show_scan = False
        self._playing = not test_mode
        self._auto_paused = False
        self._error = ""
        self._version = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._rate = (0.0, 0.0)  # sim seconds advanced, wall seconds spent (last window)
        self._speed_ratio = 1.0
        self._dirty = False  # the loop owes the browser one full push (it paused itself)
        self.sim = Simulation(loaded.scene)

        server.scene.set_up_direction("+z")
        server.scene.configure_default_lights(cast_shadow=not test_mode)
        self._frame_camera(loaded.scene)
        self.view = LiveView(server)
        self.gizmos = Gizmos(self)
        self.panels = Panels(self)
        self.view.build(loaded.scene, self.sim.field, self._version)
        self.gizmos.build(loaded.scene)
        self.panels.show_scene_message(loaded, "loaded")
        self.push(full=True)

    # ---- contract API ---------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        """The current scene (frozen; change it with :meth:`update_scene`)."""
        with self.lock:
            return self.sim.scene

    @property
    def playing(self) -> bool:
        return self._playing

    def start(self) -> None:
        """Start the real-time loop thread (idempotent)."""
        if self._thread is not None and self._thread.is_alive():
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="ispace-viz-loop", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the loop and the layer worker (the server keeps running; stop it afterwards)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self.view.stop()

    def pause(self) -> None:
        with self.lock:
            self._playing = False
            self._auto_paused = False
        self.panels.show_playing(False)
        self.push(full=True)

    def resume(self) -> None:
        """Play; a finished run (goal, timeout, left the room) or a failed one starts over first.

        While the goal is inside a zone the loop stays paused (Status says why) and resumes by
        itself once the goal or the zone is moved.
        """
        with self.lock:
            if self.sim.done or self._error:
                self._reset_locked()
            blocked = self._goal_blocked()
            self._playing, self._auto_paused = not blocked, blocked
        self.panels.show_playing(self._playing)
        if blocked:
            self.push(full=True)

    def set_live_visible(self, visible: bool) -> None:
        """Show/hide every live 3D node (room, zones, field layers, robot, trail, gizmos)."""
        self.view.set_visible(visible)
        self.gizmos.set_visible(visible and self.panels.gizmos_wanted())

    # ---- simulation control ----------------------------------------------------------------
    def reset(self) -> None:
        """Start over from the start pose; clears an error. Resumes if the loop paused itself."""
        with self.lock:
            self._reset_locked()
            if self._auto_paused and not self._goal_blocked():
                self._playing = True
                self._auto_paused = False
        self.panels.show_playing(self._playing)
        self.push(full=True)

    def _reset_locked(self) -> None:
        self.sim.reset()
        self._error = ""

    def step_once(self) -> None:
        """One fixed step of dt (the Step button)."""
        with self.lock:
            if self.sim.done:
                self._reset_locked()
            try:
                self.sim.step(1)
            except Exception as e:  # shown in the status, never raised into viser's thread pool
                self._fail(e)
        self.push(full=True)

    def _goal_blocked(self) -> bool:
        return bool(zones_containing(self.sim.scene.goal, self.sim.field))

    def _fail(self, e: BaseException) -> None:
        log.exception("simulation loop failed")
        with self.lock:
            self._error = f"{type(e).__name__}: {e}"
            self._playing = False
            self._auto_paused = True
            self._dirty = True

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
                field = new.build_field()
            except (ValueError, ArithmeticError) as e:
                self.panels.set_scene_message(f"⚠ change rejected ({source}): {e}")
                return False
            at_start = self.sim.t == 0.0
            self.sim.set_scene(new, field, restart=restart or at_start)
            self._version += 1
            version = self._version
            if self._goal_blocked() and self._playing:
                self._playing, self._auto_paused = False, True
            elif self._auto_paused and not self._goal_blocked() and not self._error and not self.sim.done:
                self._playing, self._auto_paused = True, False
        self.view.update_field(new, field, version)
        self.view.request_slow(new, field, version)
        if source != "drag":  # a drag moves its own gizmo; anything else may move (or add) one
            self.gizmos.sync(new)
        else:  # a turned zone or start pose: its angle / heading slider follows
            self.panels.sync_values(new)
        self.panels.show_playing(self._playing)
        self.push(full=True)
        self._notify(new)
        return True

    def refresh_layers(self) -> None:
        """Recompute the field layers of the current scene (after a density or visibility change)."""
        with self.lock:
            self._version += 1
            version, scene, field = self._version, self.sim.scene, self.sim.field
        self.view.update_field(scene, field, version)
        self.view.request_slow(scene, field, version)

    def load(self, loaded: LoadedScene) -> None:
        """Replace the scene (a file, an upload): the robot starts over, the view is rebuilt."""
        with self.lock:
            field = loaded.scene.build_field()
            self.sim.set_scene(loaded.scene, field, restart=True)
            self._error = ""
            self.loaded = loaded
            self._version += 1
            version = self._version
            if self._goal_blocked():
                # resume by itself once the goal is freed, if it was playing
                self._playing, self._auto_paused = False, self._playing
            else:
                self._auto_paused = False  # a pause of the old scene never resumes the new one
        self._frame_camera(loaded.scene)
        self.view.build(loaded.scene, field, version)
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

    def _frame_camera(self, scene: Scene) -> None:
        """Look at the room from the front, above, at an angle (also for clients already open)."""
        W, D = scene.room
        look = np.array([W / 2 + 0.15 * W, D / 2 + 0.05 * D, 0.0])  # the GUI panel covers the right side
        pos = look + np.array([0.0, -0.9 * D - 0.1 * W, 0.65 * max(W, D) + 1.0])
        cam = self.server.initial_camera
        cam.position = tuple(pos)
        cam.look_at = tuple(look)
        cam.up = (0.0, 0.0, 1.0)
        for client in self.server.get_clients().values():
            client.camera.position = tuple(pos)
            client.camera.look_at = tuple(look)

    # ---- the real-time loop ----------------------------------------------------------------
    def _run(self) -> None:
        last = time.perf_counter()
        acc = 0.0
        pushes = 0
        next_push = last
        window_sim, window_wall = 0.0, 0.0
        while not self._stop.is_set():
            now = time.perf_counter()
            elapsed, last = now - last, now
            try:
                with self.lock:
                    if self._playing and not self.sim.done:
                        dt = self.sim.scene.sim.dt
                        acc += min(elapsed, MAX_CATCH_UP_S) * self.time_scale
                        n = int(acc / dt)
                        if n:
                            t0 = time.perf_counter()
                            taken = self.sim.step(n)
                            acc -= n * dt
                            window_sim += taken * dt
                            # never fall behind by more than one catch-up window (a slow machine
                            # runs slower than real time instead of freezing)
                            acc = min(acc, MAX_CATCH_UP_S * self.time_scale)
                            if time.perf_counter() - t0 > 0.5 * MAX_CATCH_UP_S:
                                acc = 0.0
                        window_wall += elapsed
                        if window_wall >= 1.0:
                            self._speed_ratio = window_sim / (window_wall * self.time_scale)
                            window_sim, window_wall = 0.0, 0.0
                        if self.sim.done:
                            # a finished run is an ordinary pause: only Play starts it over
                            self._playing, self._auto_paused = False, False
                            self._dirty = True
                    else:
                        acc, window_sim, window_wall = 0.0, 0.0, 0.0
                        self._speed_ratio = 1.0
                # paused and unchanged: nothing to send (GUI changes push by themselves)
                if now >= next_push and (self._playing or self._dirty):
                    pushes += 1
                    full, self._dirty = pushes % FULL_EVERY == 0 or self._dirty, False
                    self.push(full=full)
                    next_push = now + 1.0 / POSE_HZ
            except Exception as e:
                self._fail(e)
                try:
                    self.push(full=True)
                except Exception:
                    log.exception("could not show the loop error")
            self._stop.wait(0.004 if self._playing else 0.02)

    def push(self, full: bool = False) -> None:
        """Send the robot pose (and with ``full`` the trail, status, plots, scan) in one batch."""
        with self.lock:
            sim = self.sim
            x, y, phi = float(sim.x[0]), float(sim.y[0]), float(sim.phi[0])
            last = sim.last
            theta = float(last.theta[0]) if last is not None else 0.0
            inside = bool(last is not None and last.sample.d1[0] < 0)
            scene = sim.scene
            if full:
                traj = sim.trajectory()
                snap = take_snapshot(sim, traj, self._playing, self._error, self._speed_ratio)
                inside = bool(np.isfinite(snap.clearance) and snap.clearance < 0)
            scan = (meshes.scan_segments(x, y, phi, scene)
                    if full and self.show_scan else None)
        with self.server.atomic():
            self.view.update_robot(x, y, phi, theta, inside)
            if full:
                self.view.update_trail(traj.x, traj.y)
                self.view.update_scan(scan)
                self.panels.set_status(format_status(snap))
                self.panels.show_field_info(snap.q, snap.q_auto, snap.delta_used, snap.clamped)
                self.panels.plots.update(traj, float(np.hypot(*scene.room)))
                self.panels.show_playing(snap.playing)
