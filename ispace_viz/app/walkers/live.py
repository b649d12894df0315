"""The live sandbox among walkers (issue 10, paper Fig 4): controllers, learned habits, what a push draws.

:class:`LiveWalkers` is the sandbox's one helper for walker scenes:

- :meth:`LiveWalkers.make` is the :data:`~ispace_viz.core.run.sim.ControllerMaker` of the live
  :class:`~ispace_viz.core.run.sim.Simulation`: the sliding-mode law for a scene without walkers, else
  the :class:`~ispace_viz.learn.space.WalkerController` (the engine controller that moves the walkers
  and rebuilds the robot's field from their zones every step), or for ``[space] navigation = "crowd"``
  the :class:`~ispace_viz.learn.crowd_nav.CrowdController` — a new one at a reset, one that
  carries on from the walkers' current state after a parameter change. One engine: the same
  controller as ``ispace-viz run``.
- The observation phase (:func:`~ispace_viz.learn.habits.observe_walker`) runs in a background
  thread (:meth:`LiveWalkers.observe`, the *Observe walkers* button; started by itself when the
  scene asks for ``predict = "habit"`` and nothing has been learned for its walkers yet), with
  the seed ``ispace-viz run`` uses, so the live run is the headless one. What was learned is kept
  per walker in a process-wide :class:`HabitMemo` (a classroom's sessions share it), keyed by
  everything the observation depends on: a walker whose habit or speed changed is observed anew.
  Until its models exist a ``habit`` run holds (:meth:`LiveWalkers.pending`).
- :meth:`LiveWalkers.copy` (under the sandbox's lock) and :meth:`LiveWalkers.draw` (holding the
  view's node lock, inside the push's batch) show the walkers with
  :class:`~ispace_viz.app.draw.walker_nodes.WalkerNodes`; :func:`status_lines` is their part of Status.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ispace_viz.app.draw.target import Target
from ispace_viz.app.draw.walker_nodes import WalkerNodes
from ispace_viz.app.support.jobs import Job
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.run.engine import Controller
from ispace_viz.core.run.sim import Simulation, SlidingController
from ispace_viz.core.world import Scene
from ispace_viz.learn.crowd_nav import walker_controller_for
from ispace_viz.learn.habits import Observation, ObserveConfig, observe_walker
from ispace_viz.learn.space import WalkerController

log = logging.getLogger(__name__)

#: The field's arrows among moving walkers are recomputed this often, 1/s (~1 ms each, measured).
ARROWS_HZ = 5.0
#: Gradient lines and σ_eq of the moving field this often, 1/s (the gradient lines take ~0.4 s).
SLOW_HZ = 0.5
#: The observation phase's seed: ``ispace-viz run``'s (``learn.space.run_scene_walkers``).
OBSERVE_SEED = 0


def memo_key(scene: Scene, i: int, seed: int = OBSERVE_SEED, cfg: ObserveConfig | None = None) -> tuple:
    """What walker i's observation depends on: the static map the walkers steer by (room, zones,
    walls, the steering law), the walker's table, its index (the seed stream) and the settings."""
    return (scene.room, scene.obstacles, scene.walls, scene.controller, i, scene.walkers[i], seed,
            cfg or ObserveConfig())


class HabitMemo:
    """Learned observations per walker, shared by every session of the process (thread-safe, bounded)."""

    def __init__(self, max_entries: int = 256) -> None:
        self._lock = threading.Lock()
        self._entries: dict[tuple, Observation] = {}
        self.max_entries = int(max_entries)

    def get(self, scene: Scene, i: int) -> Observation | None:
        with self._lock:
            return self._entries.get(memo_key(scene, i))

    def put(self, scene: Scene, i: int, obs: Observation) -> None:
        with self._lock:
            if len(self._entries) >= self.max_entries:
                self._entries.pop(next(iter(self._entries)))
            self._entries[memo_key(scene, i)] = obs

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()


#: The process's memo.
MEMO = HabitMemo()


@dataclass(frozen=True)
class WalkerCopy:
    """The walkers' state copied under the sandbox's lock (arrays are copies; zones are frozen)."""

    pos: np.ndarray
    heading: np.ndarray
    predicted: tuple[SecurityEllipse, ...] | None
    habits: tuple[str, ...]
    guesses: tuple[str | None, ...]
    mode: str
    min_gap: float | None
    nearest: int
    collision: bool
    pending: bool


class LiveWalkers:
    """The sandbox's walkers (see the module docstring).

    Args:
        target: where the walker nodes go.
        on_learned: called (in the observation thread) after the observation phase learned
            something; the sandbox re-applies its scene so that ``habit`` picks the models up.
        current: the sandbox's current scene.
        memo: where learned habits are kept.
    """

    def __init__(self, target: Target, on_learned: Callable[[], None], current: Callable[[], Scene] | None = None,
                 memo: HabitMemo = MEMO) -> None:
        self.nodes = WalkerNodes(target)
        self.memo = memo
        self.on_learned = on_learned
        self.current = current  # the sandbox's scene now (the observation thread checks it for changes)
        self._next_layers = (0.0, 0.0)  # when the moving field's arrows / slow layers are due (loop thread)
        self._lock = threading.Lock()  # guards _busy, _gaps
        self.job = Job("ispace-viz-observe")  # the observation phase
        self._busy = False  # observing (cleared before on_learned, which runs in the thread)
        self._gaps: tuple[int, int, float, int] = (0, 0, math.inf, -1)  # (record id, rows seen, min, argmin)
        self.message = ""  # the observation phase's last word (shown by the Walkers panel)

    # ---- controllers ------------------------------------------------------------------------
    def make(self, scene: Scene, field: NavigationField, previous: Controller | None) -> Controller:
        """The live run's :data:`~ispace_viz.core.run.sim.ControllerMaker` (see the module docstring).

        While ``habit`` waits for its models the controller presents the walkers' current ellipses
        (mode ``none``) and the run holds (:meth:`pending`); the observation is started.
        """
        if not scene.walkers:
            return SlidingController(scene, field)
        mode = scene.space.predict
        models = self.models(scene) if mode == "habit" else None
        if mode == "habit" and models is None:
            mode = "none"
            self.observe(scene)
        make = walker_controller_for(scene)  # the scene's [space] navigation: field or crowd
        if type(previous) is make:
            return previous.continued(scene, mode, None, models)
        return make(scene, mode, None, models)

    def observations(self, scene: Scene) -> list[Observation | None]:
        return [self.memo.get(scene, i) for i in range(len(scene.walkers))]

    def models(self, scene: Scene) -> list | None:
        """One learned habit model per walker of the scene, or None while any is missing."""
        obs = self.observations(scene)
        return None if any(o is None for o in obs) else [o.model for o in obs]

    @staticmethod
    def pending(sim: Simulation) -> bool:
        """The scene asks for ``habit`` but the run's controller does not have the models yet."""
        sc = sim.scene
        return bool(sc.walkers) and sc.space.predict == "habit" and getattr(sim.controller, "mode", "") != "habit"

    # ---- the observation phase --------------------------------------------------------------
    @property
    def observing(self) -> bool:
        with self._lock:
            return self._busy

    def observe(self, scene: Scene) -> bool:
        """Start the observation phase of the scene's walkers in the background; False if it is
        already running (it then also covers walkers changed meanwhile) or there are no walkers."""
        if not scene.walkers:
            return False

        def prepare() -> tuple[Scene]:
            with self._lock:
                self._busy = True
            self.message = f"observing {len(scene.walkers)} walker(s)…"
            return (scene,)

        return self.job.start(self._observe, prepare)

    def _observe(self, scene: Scene) -> None:
        try:
            while not self.job.cancelled:
                missing = [i for i in range(len(scene.walkers)) if self.memo.get(scene, i) is None]
                for i in missing:
                    if self.job.cancelled:
                        return
                    self.memo.put(scene, i, observe_walker(scene, i, seed=OBSERVE_SEED))
                # the scene may have changed while we watched (a habit dropdown): observe that one too
                now = self.current() if self.current is not None else scene
                if not now.walkers or self.models(now) is not None or now is scene:
                    break
                scene = now
            self.message = "observed: the space's guesses are below"
        except Exception as e:  # never into the loop: the panel shows it and the run keeps its mode
            log.exception("observation phase failed")
            self.message = f"⚠ observation failed: {type(e).__name__}: {e}"
        with self._lock:
            self._busy = False
        if not self.job.cancelled:
            try:
                self.on_learned()
            except Exception:
                log.exception("applying the learned habits failed")

    def stop(self) -> None:
        """Stop the observation thread (it ends after the walker it is on)."""
        self.job.stop(10.0)

    # ---- drawing ----------------------------------------------------------------------------
    def build(self, scene: Scene, nodes_lock: threading.RLock) -> None:
        """(Re)create the walker nodes under the view's node lock."""
        with nodes_lock:
            self.nodes.build(scene.walkers)
        with self._lock:
            self._gaps = (0, 0, math.inf, -1)

    def layers_due(self, now: float) -> bool | None:
        """While playing among walkers: None, or the moving field's layers are due — True with the
        slow ones (:data:`ARROWS_HZ`, :data:`SLOW_HZ`; called by the loop thread only)."""
        arrows, slow = self._next_layers
        if not self.nodes.walkers or now < arrows:
            return None
        due = now >= slow
        self._next_layers = (now + 1.0 / ARROWS_HZ, now + 1.0 / SLOW_HZ if due else slow)
        return due

    def copy(self, sim: Simulation) -> WalkerCopy | None:
        """The walkers' state now (call under the sandbox's lock); None without walkers."""
        ctrl = sim.controller
        if not isinstance(ctrl, WalkerController):
            return None
        c, rec, sc = ctrl.crowd, ctrl.record, sim.scene
        predicted = tuple(rec.zones) if ctrl.mode != "none" and ctrl.horizon > 0 and rec.zones else None
        with self._lock:
            rid, seen, best, arg = self._gaps
            if rid != id(rec) or seen > len(rec.gap):
                rid, seen, best, arg = id(rec), 0, math.inf, -1
            if len(rec.gap) > seen:
                g = np.array(rec.gap[seen:], dtype=float).reshape(-1, c.n)
                k = int(np.argmin(g.min(axis=0))) if g.size else -1
                if g.size and float(g[:, k].min()) < best:
                    best, arg = float(g[:, k].min()), k
                seen = len(rec.gap)
            self._gaps = (rid, seen, best, arg)
        obs = self.observations(sc)
        return WalkerCopy(c.pos.copy(), c.phi.copy(), predicted, tuple(w.habit for w in sc.walkers),
                          tuple(o.guess if o is not None else None for o in obs), sc.space.predict,
                          best if math.isfinite(best) else None, arg, math.isfinite(best) and best < 0,
                          self.pending(sim))

    def draw(self, wc: WalkerCopy | None) -> None:
        """Move the walker nodes (call holding the view's node lock, inside the push's batch)."""
        if wc is None or len(self.nodes) == 0:
            return
        self.nodes.update(wc.pos, wc.heading, wc.predicted, wc.habits, wc.guesses)


def status_lines(wc: WalkerCopy | None) -> list[str]:
    """The walkers' lines of the Status folder: closest approach so far and the collision flag."""
    if wc is None:
        return []
    lines = []
    if wc.pending:
        lines.append("⏳ predict = habit: waiting for the observation phase to learn the walkers' habits "
                     "(the run starts when it is done)")
    if wc.min_gap is None:
        gap = "–"
    else:
        gap = f"**{wc.min_gap:.2f} m** (walker {wc.nearest})"
    flag = "**⚠ COLLISION** (robot and walker bodies overlapped)" if wc.collision else "no collision"
    lines.append(f"walkers ({len(wc.habits)}, predict {wc.mode}): min body distance so far {gap} · {flag}")
    return lines


__all__ = ["ARROWS_HZ", "HabitMemo", "LiveWalkers", "MEMO", "OBSERVE_SEED", "SLOW_HZ", "WalkerCopy", "memo_key",
           "status_lines"]
