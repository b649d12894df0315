"""The Intelligent Space with walkers: the robot's field rebuilt from the walkers' current zones.

:class:`WalkerController` is an engine controller (:mod:`ispace_viz.core.run.engine`: moving zones
belong in a controller, which is given t every step). At each step it first advances the walkers to
t (:class:`~ispace_viz.learn.walkers.Crowd`, reacting to the robot where it is), then presents each
walker to the robot's field by the scene's ``[space] predict`` mode (README §Walkers with habits):

- ``none`` — the walker's current personal-space ellipse;
- ``default`` — one ellipse covering its path predicted under the traffic rule (keeps right);
- ``habit`` — one ellipse covering its path predicted by the model learned from its traced motion.

Predictions are made at the space's tracking rate (every
:data:`~ispace_viz.learn.prediction.PREDICT_DT_S`), with the robot extrapolated at its tracked
velocity; between two predictions the predicted zone moves with the walker. The field is rebuilt
from the static zones and these zones every step, analytically, and the robot runs the core's
sliding-mode law on it (:func:`ispace_viz.core.run.sim.control_step`). The controller also keeps the
walkers' record and the body-to-body distances (collisions are body-disc overlaps).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ispace_viz.core.field.navigation import NavigationField, concat_samples
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.run.engine import Controls, Episode
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.run.sim import control_step
from ispace_viz.core.world import PREDICT_MODES, Scene
from ispace_viz.learn.crowd_metrics import CrowdMetrics, crowd_metrics
from ispace_viz.learn.prediction import (
    PREDICT_DT_S,
    HabitBank,
    HabitModel,
    predict_paths,
    predicted_zones,
    traffic_rule_predictor,
)
from ispace_viz.learn.walkers import Crowd, Others

Array = np.ndarray


@dataclass
class WalkerRecord:
    """What happened to the walkers during a run (one row per engine step).

    Attributes:
        t: times, s.
        pos: (W, 2) walker positions per row, m (walkers of every world).
        heading: (W,) walking directions per row, rad.
        robot: (K, 2) robot positions per row (one robot per world), m.
        gap: (W,) body-to-body distance of each walker to its world's robot per row, m (< 0: overlap).
        zones: the zones presented to the robots at the latest step (all worlds).
        paths: (W, P, 2) the latest predicted paths (None for ``none``).
        zone_rows: (W, 5) per row, each walker's zone as its robot's field saw it (centre x, y, a,
            b, angle; m, rad) — kept only when the controller is built with ``keep_zones``.
    """

    t: list = field(default_factory=list)
    pos: list = field(default_factory=list)
    heading: list = field(default_factory=list)
    robot: list = field(default_factory=list)
    gap: list = field(default_factory=list)
    zones: tuple[SecurityEllipse, ...] = ()
    paths: Array | None = None
    zone_rows: list = field(default_factory=list)

    def arrays(self) -> dict[str, Array]:
        n = len(self.t)
        out = {"t": np.array(self.t), "pos": np.array(self.pos).reshape(n, -1, 2),
               "heading": np.array(self.heading).reshape(n, -1), "robot": np.array(self.robot).reshape(n, -1, 2),
               "gap": np.array(self.gap).reshape(n, -1)}
        if self.zone_rows:
            out["zone"] = np.array(self.zone_rows).reshape(n, -1, 5)
        return out


def zone_row(zones: list[SecurityEllipse]) -> Array:
    """Zones as rows (K, 5): centre x, y, a, b, angle (m, rad)."""
    return np.array([[z.center[0], z.center[1], z.a, z.b, z.angle] for z in zones], dtype=float).reshape(-1, 5)


class WalkerController:
    """Engine controller of K robots, robot k among the walkers of world k (see the module docstring).

    Args:
        scene: the scene (room, static zones, robot, goal, ``[space]``); its walkers are world 0's
            unless ``walkers`` is given.
        mode: one of :data:`~ispace_viz.core.world.PREDICT_MODES` (default: the scene's).
        horizon: prediction horizon T, s (default: the scene's).
        models: one learned :class:`HabitModel` per walker (needed for ``habit``).
        walkers, world: all worlds' walkers and each one's world index (default: the scene's, world 0).
        worlds: K, the number of robots.
        keep_zones: also record every walker's zone at every step (``WalkerRecord.zone_rows``; the
            encounter replay draws them).
    """

    def __init__(self, scene: Scene, mode: str | None = None, horizon: float | None = None,
                 models: list[HabitModel] | None = None, walkers: tuple | None = None, world: Array | None = None,
                 worlds: int = 1, keep_zones: bool = False) -> None:
        self.scene = scene
        self.keep_zones = bool(keep_zones)
        self.mode = scene.space.predict if mode is None else mode
        if self.mode not in PREDICT_MODES:
            raise ValueError(f"predict mode must be one of {', '.join(PREDICT_MODES)} (got {self.mode!r})")
        self.horizon = scene.space.horizon if horizon is None else float(horizon)
        self.static_scene = replace(scene, walkers=())
        self.crowd = Crowd(self.static_scene, scene.walkers if walkers is None else walkers, world)
        if self.mode == "habit" and (models is None or len(models) != self.crowd.n):
            raise ValueError("predict = 'habit' needs one learned habit model per walker (run the observation phase)")
        self.predictor = (HabitBank(list(models)) if self.mode == "habit" else
                          traffic_rule_predictor(self.static_scene) if self.mode == "default" else None)
        self.K = int(worlds)
        self.episode: Episode | None = None
        self.record = WalkerRecord()
        self._pred_t = -np.inf
        self._pred_origin = self.crowd.pos.copy()
        self._pred_speed = self.crowd.speed.copy()  # the walkers' speeds the latest prediction used, m/s
        self._pred_zones: list[SecurityEllipse] = []
        r = scene.robot
        self._robot = np.tile(np.array(r.start, dtype=float), (self.K, 1))
        self._robot_vel = np.zeros((self.K, 2))
        self._robot_t = 0.0
        self.fields = [self._build(k, self.zones()) for k in range(self.K)]

    @property
    def field(self) -> NavigationField:
        """World 0's current field (the one robot of a plain run)."""
        return self.fields[0]

    def continued(self, scene: Scene, mode: str | None = None, horizon: float | None = None,
                  models: list[HabitModel] | None = None) -> WalkerController:
        """A controller for a changed scene (a walker's habit or speed, the predict mode, the robot,
        the static zones) that carries on from this one: the walkers where they are now, the
        robot's tracking and the record so far; the zones are predicted afresh at once (unless the
        walkers, the mode and the horizon are unchanged: then on the same tracking clock). A changed
        number of walkers or robots starts them over (a new controller)."""
        new = type(self)(scene, mode, horizon, models, worlds=self.K, keep_zones=self.keep_zones)
        if new.crowd.n != self.crowd.n:
            return new
        a, b = self.crowd, new.crowd
        b.x, b.y, b.phi, b.v, b.arrived, b.t = a.x.copy(), a.y.copy(), a.phi.copy(), a.v.copy(), a.arrived.copy(), a.t
        if [len(r) for r in a.routes] == [len(r) for r in b.routes]:  # same legs: carry on along the route
            b.leg = a.leg.copy()
            b.goal = np.array([r[k] for r, k in zip(b.routes, b.leg, strict=True)], dtype=float).reshape(b.n, 2)
        b._place_scripted(b.t)
        new.record = self.record
        new._robot, new._robot_vel, new._robot_t = self._robot.copy(), self._robot_vel.copy(), self._robot_t
        new.episode = self.episode
        if (new.mode, new.horizon, b.configs) == (self.mode, self.horizon, a.configs):  # same predictions
            new._pred_t, new._pred_origin, new._pred_zones = self._pred_t, self._pred_origin, self._pred_zones
            new._pred_speed = self._pred_speed
        else:
            new._pred_t = -np.inf
        zones = new.zones()
        new.fields = [new._build(k, zones) for k in range(new.K)]
        return new

    def __call__(self, t: float | Array, x: Array, y: Array, phi: Array, beta: Array) -> Controls:
        ids = np.arange(self.K) if self.episode is None or np.ndim(t) else self.episode.running_ids
        if np.ndim(t) == 0:  # a step (the engine's final-state rows pass an array of times: no advance)
            self._advance(float(t), ids, x, y)
        # one step of dt each (the walkers move once a step: no integration substeps here)
        h = self.scene.sim.dt
        parts = [control_step(self.scene, self.fields[k], x[i:i + 1], y[i:i + 1], phi[i:i + 1], beta[i:i + 1], h)
                 for i, k in enumerate(ids)]
        if len(parts) == 1:
            return parts[0]
        cat = {f: np.concatenate([getattr(p, f) for p in parts]) for f in ("theta", "v", "sigma", "beta", "phi_rho",
                                                                          "S", "lam")}
        # the field each robot steered by (its world's walkers and the walls): the record's clearance
        # is then the same whether a robot runs alone or among other worlds
        samples = [p.sample for p in parts]
        sample = concat_samples(samples) if all(s is not None for s in samples) else None
        return Controls(**cat, sample=sample)

    def _advance(self, t: float, ids: Array, x: Array, y: Array) -> None:
        new = self._robot.copy()
        new[ids, 0], new[ids, 1] = x, y
        if t > self._robot_t:
            self._robot_vel = (new - self._robot) / (t - self._robot_t)
        self._robot, self._robot_t = new, t
        rr = np.full(self.K, self.scene.robot.radius)
        robots = Others(self._robot, rr, np.arange(self.K))
        while self.crowd.t < t - 1e-9:
            self.crowd.step(self.scene.sim.dt, robots)
        c = self.crowd
        pos = c.pos  # a new array (the walkers' x and y stacked)
        gap = np.hypot(*(pos - self._robot[c.world]).T) - c.radius - rr[c.world]
        r = self.record
        r.t.append(t)
        r.pos.append(pos)
        r.heading.append(c.phi.copy())
        r.robot.append(self._robot.copy())
        r.gap.append(gap)
        zones = self.zones()
        if self.keep_zones:
            r.zone_rows.append(zone_row(zones))
        for k in ids:
            self.fields[k] = self._build(k, zones)

    def advance_to(self, t: float, x: Array, y: Array) -> None:
        """Advance the walkers to t with the K robots at (x, y) (K,) and record that row (the
        engine's final-state row does not advance them; a replay that shows the final row does)."""
        self._advance(float(t), np.arange(self.K), np.asarray(x, dtype=float), np.asarray(y, dtype=float))

    def finish_walkers(self, until_s: float) -> None:
        """Walk the walkers on after the robots' runs ended (each robot standing where it ended) until
        every walker arrived or the crowd's clock reaches until_s: a walker's own outcome
        (``walker_reached``) is whether it gets to its goal, not whether it did before the robot.
        Nothing is recorded (the record's rows are the robots' run)."""
        rr = np.full(self.K, self.scene.robot.radius)
        robots = Others(self._robot.copy(), rr, np.arange(self.K))
        dt = self.scene.sim.dt
        while not self.crowd.arrived.all() and self.crowd.t < until_s - 1e-9:
            self.crowd.step(dt, robots)

    def zones(self) -> list[SecurityEllipse]:
        """Every walker as the robots' fields see it now (crowd order)."""
        c = self.crowd
        if self.predictor is None or self.horizon <= 0 or c.n == 0:
            return c.zones()
        if c.t - self._pred_t >= PREDICT_DT_S - 1e-9:
            paths = predict_paths(self.predictor, c.pos, c.goal, c.speed, c.radius, c.world, c.arrived, self._robot,
                                  self._robot_vel, np.full(self.K, self.scene.robot.radius), np.arange(self.K),
                                  self.horizon)
            self._pred_zones = predicted_zones(paths, c.axes, c.radius, c.phi)
            self._pred_origin = c.pos.copy()
            self._pred_t = c.t
            self.record.paths = paths
        shift = c.pos - self._pred_origin
        return [SecurityEllipse((z.center[0] + shift[i, 0], z.center[1] + shift[i, 1]), z.a, z.b, z.angle, z.body_a,
                                z.body_b) for i, z in enumerate(self._pred_zones)]

    def _build(self, k: int, zones: list[SecurityEllipse]) -> NavigationField:
        mine = tuple(z for z, w in zip(zones, self.crowd.world, strict=True) if w == k)
        if k == 0:
            self.record.zones = mine
        return self.scene.build_field(mine)  # the room's walls bound the field among walkers too


@dataclass
class WalkerRun:
    """One run of a robot among walkers: its trajectory (None unless recorded), the walkers' record
    and the outcome."""

    trajectory: Trajectory | None
    walkers: dict[str, Array]
    mode: str
    reached_goal: bool
    time_to_goal: float | None
    collision: bool
    min_distance: float
    walker_min_distance: Array
    walker_reached: Array
    metrics: CrowdMetrics | None = None

    def summary(self) -> dict:
        """The keys ``run --json`` adds on a walker scene: ``predict``, ``collision``, ``min_distance``,
        ``walkers`` and the crowd-navigation metrics (``crowd``: success, discomfort, …)."""
        out = {"predict": self.mode, "collision": bool(self.collision), "min_distance": float(self.min_distance),
               "walkers": [{"reached_goal": bool(r), "min_distance": float(d)}
                           for r, d in zip(self.walker_reached, self.walker_min_distance, strict=True)]}
        if self.metrics is not None:
            out["crowd"] = self.metrics.as_json()
            out["success"] = self.metrics.success
            out["discomfort"] = self.metrics.discomfort
        return out


def run_worlds(scene: Scene, ctrl: WalkerController, starts: Array, record: str = "outcome",
               cancel: threading.Event | None = None,
               progress: Callable[[float, int], None] | None = None) -> list[WalkerRun]:
    """Run K robots from starts (K, 3), robot k among world k's walkers, on the engine (one episode;
    a set ``cancel`` raises :class:`~ispace_viz.core.run.engine.Cancelled`; ``progress(fraction,
    robots running)`` as :class:`~ispace_viz.core.run.engine.Episode` calls it)."""
    ep = Episode(scene, ctrl, starts, record, cancel=cancel, progress=progress)
    ctrl.episode = ep
    cpu0 = time.process_time()
    ep.run()
    cpu = time.process_time() - cpu0
    ctrl.finish_walkers(max(scene.sim.duration, float(np.max(ep.end_time, initial=0.0))))
    trajs = ep.trajectories() if record == "trajectory" else [None] * ctrl.K
    w = ctrl.record.arrays()
    gaps = w["gap"]
    sim_total = float(np.sum(ep.end_time)) or 1.0
    out = []
    for k in range(ctrl.K):
        mine = np.flatnonzero(ctrl.crowd.world == k)
        # rows while robot k ran (after its end the walkers of other worlds may still move)
        rows = w["t"] <= ep.end_time[k] + 1e-9 if w["t"].size else np.zeros(0, bool)
        g = gaps[rows][:, mine] if gaps.size else np.full((1, mine.size), np.inf)
        mins = g.min(axis=0) if g.size else np.full(mine.size, np.inf)
        reached = ep.end_reason(k) == "goal"
        sub = {"t": w["t"][rows], "pos": w["pos"][rows][:, mine], "heading": w["heading"][rows][:, mine],
               "robot": w["robot"][rows, k], "gap": g}
        metrics = crowd_metrics(g if mine.size else np.zeros((0, 0)), reached, ep.end_reason(k) == "left_room",
                                float(ep.end_time[k]), float(ep.path_length[k]),
                                cpu * float(ep.end_time[k]) / sim_total)
        out.append(WalkerRun(trajs[k], sub, ctrl.mode, reached, float(ep.end_time[k]) if reached else None,
                             bool(np.any(g < 0)), float(mins.min()) if mins.size else float("inf"), mins,
                             ctrl.crowd.arrived[mine].copy(), metrics))
    return out


def run_with_walkers(scene: Scene, mode: str | None = None, horizon: float | None = None,
                     models: list[HabitModel] | None = None, record: str = "trajectory",
                     make: type[WalkerController] | None = None) -> WalkerRun:
    """Run the scene's robot among its walkers on the engine (one robot); ``make`` is the controller
    class (default :class:`WalkerController`; ``learn.crowd_nav.walker_controller_for`` picks by
    ``[space] navigation``)."""
    ctrl = (make or WalkerController)(scene, mode, horizon, models)
    r = scene.robot
    return run_worlds(scene, ctrl, np.array([[r.start[0], r.start[1], r.heading]]), record)[0]


def run_scene_walkers(scene: Scene, seed: int = 0, make: type[WalkerController] | None = None
                      ) -> tuple[Trajectory, dict]:
    """``ispace-viz run`` on a walker scene: observe the walkers if ``predict = "habit"``, run, and
    return the robot's trajectory and the keys the summary adds (``walkers``, ``collision``, …)."""
    models = None
    guesses = None
    if scene.space.predict == "habit":
        from ispace_viz.learn.habits import observe

        obs = observe(scene, seed=seed)
        models, guesses = [o.model for o in obs], [o.guess for o in obs]
    r = run_with_walkers(scene, models=models, make=make)
    extra = r.summary()
    extra["navigation"] = scene.space.navigation
    extra["horizon"] = float(scene.space.horizon)
    if guesses is not None:
        for w, g in zip(extra["walkers"], guesses, strict=True):
            w["habit_guess"] = g
    return r.trajectory, extra
