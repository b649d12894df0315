"""The live run's state, without viser: the one object the live sandbox's lock guards.

:class:`LiveState` holds the :class:`~ispace_viz.core.run.sim.Simulation`, its
:class:`~ispace_viz.app.live.play_state.PlayState` and
:class:`~ispace_viz.app.support.jobs.RealTimeClock`, the scene as loaded, the time scale and the
Loop switch, and does every change of them as one method that takes the lock: the play
transitions and the error state, the real-time loop's advance (and the restart of a finished
run), a scene change or a new scene. Each method returns what the viser side then shows, so the
handles are written outside the lock (:class:`~ispace_viz.app.live.sandbox.LiveSandbox`).

The lock is an RLock (viser runs GUI callbacks in a thread pool, and a callback may call back
in): read or write ``sim``, ``play``, ``clock``, ``loaded``, ``show_scan``, ``loop``,
``version``, ``owes_push`` and ``start_on_connect`` only while holding it.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from ispace_viz.app.live.field_cache import FieldCache
from ispace_viz.app.live.play_state import Phase, PlayState
from ispace_viz.app.live.status import zones_containing
from ispace_viz.app.support.errors import ErrorOnce
from ispace_viz.app.support.jobs import RealTimeClock
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.geometry.gaps import overlap_message
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.run.sim import ControllerMaker, Simulation
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene

log = logging.getLogger(__name__)

#: Longest wall-clock gap the loop catches up on in one tick, s (after a stall it drops the rest).
MAX_CATCH_UP_S = 0.1
#: With Loop on, a finished run starts over this long after it ended, s (time to see how it ended).
LOOP_DELAY_S = 1.5


@dataclass(frozen=True)
class Changed:
    """A scene change that was applied: the new scene, the field the robot steers by now (among
    walkers the field rebuilt from their zones), its layer version and whether the run plays."""

    scene: Scene
    field: NavigationField
    version: int
    playing: bool


class LiveState:
    """The live run (see the module docstring).

    Args:
        loaded: the scene to start with.
        cache: where fields are shared with the other sessions of the process.
        controllers: the simulation's controller maker (the walkers' one: sliding mode without them).
        pending: whether a run must wait for something else first (a ``habit`` run for the
            observation phase, :meth:`~ispace_viz.app.walkers.live.LiveWalkers.pending`).
        start_on_connect: the first browser starts the robot.
        loop: restart a finished run :data:`LOOP_DELAY_S` after it ended.
    """

    def __init__(self, loaded: LoadedScene, cache: FieldCache, controllers: ControllerMaker,
                 pending: Callable[[Simulation], bool], start_on_connect: bool, loop: bool) -> None:
        self.lock = threading.RLock()
        self.cache = cache
        self.loaded = loaded
        self._time_scale = 1.0
        self.show_scan = False
        self.start_on_connect = start_on_connect
        # Waiting for the first browser: paused until then (a run started at server start would
        # have ended before anyone looked).
        self.play = PlayState(Phase.PAUSED)
        self.loop = loop
        self.errors = ErrorOnce(log, "simulation loop failed")
        self.clock = RealTimeClock(MAX_CATCH_UP_S)
        self.version = 0
        self.owes_push = False  # the loop owes the browser one full push (the run ended or failed)
        self._pending = pending
        self.sim = Simulation(loaded.scene, cache.field(loaded.scene), controllers)

    # ---- reading -----------------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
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

    def record(self) -> tuple[str, Trajectory]:
        """(scene name, the run since the last reset) — what Export's Download run sends."""
        with self.lock:
            return self.sim.scene.name, self.sim.trajectory()

    def blocked(self) -> bool:
        """The run cannot go on by itself (call under the lock): the goal is inside a zone, or the
        run waits for something else (``pending``)."""
        return bool(zones_containing(self.sim.scene.goal, self.sim.field)) or self._pending(self.sim)

    # ---- play transitions --------------------------------------------------------------------
    def first_connect(self) -> bool:
        """A browser connected: True the first time when the robot should start (once)."""
        with self.lock:
            first, self.start_on_connect = self.start_on_connect, False
        return first

    def pause(self) -> None:
        with self.lock:
            self.start_on_connect = False  # a pause (--paused, the replay view) is not undone by a browser
            self.play.pause()

    def resume(self) -> tuple[bool, bool]:
        """Play, starting a finished or failed run over first: (playing, blocked)."""
        with self.lock:
            if self.sim.done or self.play.needs_restart:
                self.sim.reset()
            blocked = self.blocked()
            self.play.play(blocked)
            return self.play.playing, blocked

    def reset(self) -> bool:
        """Back to the start pose, an error cleared; whether the run plays (a self-pause resumes)."""
        with self.lock:
            self.sim.reset()
            self.play.restart(self.blocked())
            return self.play.playing

    def step_once(self) -> None:
        """One fixed step of dt; a finished run starts over first, a failing step is the error state."""
        with self.lock:
            if self._pending(self.sim):  # no step without the learned habits the scene asks for
                return
            if self.sim.done:
                self.sim.reset()
                self.play.rewound()
            try:
                self.sim.step(1)
            except Exception as e:  # shown in the status, never raised into viser's thread pool
                self.fail(e)
            else:
                if self.sim.done and not self.play.needs_restart:
                    self.play.finish()

    def fail(self, e: BaseException) -> None:
        """A step (or a push) raised: the error state, one traceback per distinct error."""
        self.errors.report(e)  # one traceback per distinct error, not one per tick
        with self.lock:
            self.play.fail(f"{type(e).__name__}: {e}")
            self.owes_push = True

    # ---- the real-time loop ------------------------------------------------------------------
    def advance(self, elapsed_s: float) -> tuple[bool, bool]:
        """One tick of the real-time loop: the steps the clock owes after ``elapsed_s`` of wall time;
        with Loop on, a run that ended starts over :data:`LOOP_DELAY_S` later. Returns (playing,
        a full push is owed) and clears what was owed."""
        with self.lock:
            self._tick(elapsed_s)
            owes, self.owes_push = self.owes_push, False
            return self.play.playing, owes

    def owe_push(self) -> None:
        """The full push owed was not sent yet: the next one is full."""
        with self.lock:
            self.owes_push = True

    def _tick(self, elapsed: float) -> None:
        if not self.play.playing:
            self.clock.idle()
            if self.loop and self.play.loop_due(time.perf_counter(), LOOP_DELAY_S):
                self.sim.reset()
                self.play.play(self.blocked())
                self.owes_push = True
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
            self.owes_push = True

    # ---- scene changes -----------------------------------------------------------------------
    def change(self, change: Callable[[Scene], Scene], restart: bool, source: str) -> Changed | str:
        """Apply ``change`` (old scene → new scene): a new field, the robot continues (or restarts at
        its start pose). Returns what changed, or the one-line reason it was refused (the current
        scene keeps running)."""
        with self.lock:
            try:
                new = change(self.sim.scene)
                field = self.cache.field(new)
                if field.overlapping:  # the loader refuses these too (no-entry needs disjoint zones)
                    raise ValueError(overlap_message(*field.overlapping[0]))
            except (ValueError, ArithmeticError) as e:
                return f"⚠ change rejected ({source}): {e}"
            except Exception as e:  # a bug, not bad input: logged once, and the current scene keeps running
                self.errors.report(e)
                return f"⚠ change rejected ({source}): {type(e).__name__}: {e}"
            restarted = restart or self.sim.t == 0.0
            self.sim.set_scene(new, field, restart=restarted)
            self.version += 1
            self.play.scene_changed(self.blocked(), restarted)
            return Changed(new, self.sim.live_field, self.version, self.play.playing)

    def next_layers(self) -> tuple[Scene, NavigationField, int]:
        """(scene, live field, a new layer version): the field layers to recompute now."""
        with self.lock:
            self.version += 1
            return self.sim.scene, self.sim.live_field, self.version

    def load(self, loaded: LoadedScene) -> tuple[NavigationField, int]:
        """Replace the scene (the robot starts over): (the field steered by, its layer version)."""
        with self.lock:
            field = self.cache.field(loaded.scene)
            self.sim.set_scene(loaded.scene, field, restart=True)
            self.loaded = loaded
            self.version += 1
            self.play.loaded(self.blocked())
            return self.sim.live_field, self.version
