"""One encounter recorded for the replay view: the same situation under predict = none / default / habit.

:func:`record_encounter` takes a walker scene — its own starts, or trial k of ``ispace-viz
encounter``'s randomised variants (:func:`~ispace_viz.learn.encounter.make_trials`, same seed, same
observations) — and runs it once per predict mode on the one engine
(:func:`~ispace_viz.learn.space.run_worlds` with a :class:`~ispace_viz.learn.space.WalkerController`),
keeping the robot's trajectory and, for every recorded row, each walker's position, heading, the
zone the robot's field was given for it (its current ellipse, or the ellipse covering its
predicted path) and its body-to-body distance to the robot. Every lane's walker rows are at the
robot's row times (the final row advances the walkers once more, to the robot's final time).

The folder format is :mod:`ispace_viz.learn.encounter_storage`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ispace_viz.core.run.engine import Cancelled
from ispace_viz.core.run.record import Trajectory
from ispace_viz.core.world import PREDICT_MODES, Scene
from ispace_viz.learn.encounter import EncounterConfig, make_trials
from ispace_viz.learn.habits import observe_walker
from ispace_viz.learn.space import WalkerController, run_worlds

Array = np.ndarray
Progress = Callable[[float, str], None]

#: Lane labels of the replay view, per predict mode.
MODE_LABELS: dict[str, str] = {"none": "predict = none", "default": "default rule (keeps right)",
                               "habit": "learned habit"}


@dataclass
class EncounterLane:
    """One predict mode's run of the encounter.

    Attributes:
        mode: the predict mode.
        trajectory: the robot's record (rows at t).
        t: (T,) row times, s (equal to ``trajectory.t``).
        pos: (T, W, 2) walker positions, m.
        heading: (T, W) walking directions, rad.
        zone: (T, W, 5) the zone the robot's field was given per walker: centre x, y, a, b, angle.
        gap: (T, W) body-to-body distance walker–robot, m (< 0: the bodies overlap).
        summary: collision, min_distance, reached_goal, time_to_goal, walkers (per walker).
    """

    mode: str
    trajectory: Trajectory
    t: Array
    pos: Array
    heading: Array
    zone: Array
    gap: Array
    summary: dict


@dataclass
class EncounterReplay:
    """A recorded encounter: the scene it ran in and one lane per mode (in display order).

    ``info``: trial (None: the scene's own starts), seed, trials, horizon, base scene name, the
    walkers' true habits and the space's guesses.
    """

    scene: Scene
    lanes: dict[str, EncounterLane]
    info: dict = field(default_factory=dict)

    @property
    def metrics(self) -> dict:
        return {"scene": self.scene.name, **{m: lane.summary for m, lane in self.lanes.items()}}


def lane_summary(run, trajectory: Trajectory, gap: Array) -> dict:
    """A lane's outcome: the run's own numbers (``WalkerRun``) and the recorded gap's minimum."""
    return {"collision": bool(run.collision), "min_distance": float(run.min_distance),
            "reached_goal": bool(run.reached_goal), "time_to_goal": run.time_to_goal,
            "end_reason": trajectory.end_reason, "duration": float(trajectory.t[-1]),
            "min_distance_recorded": float(gap.min()) if gap.size else None,
            "walkers": [{"reached_goal": bool(r), "min_distance": float(d)}
                        for r, d in zip(run.walker_reached, run.walker_min_distance, strict=True)]}


def trial_scene(scene: Scene, cfg: EncounterConfig, trial: int) -> tuple[Scene, list[int]]:
    """Trial k of the encounter as a scene of its own (its walkers and robot start), and the
    walkers' indices among all trials' walkers (the observation seeds use them)."""
    if not isinstance(trial, int) or not 0 <= trial < cfg.trials:
        raise ValueError(f"trial: must be an integer in 0 … {cfg.trials - 1} (got {trial!r})")
    trials = make_trials(scene, cfg)
    idx = [int(i) for i in np.flatnonzero(trials.world == trial)]
    x, y, h = (float(v) for v in trials.starts[trial])
    ws = tuple(trials.walkers[i] for i in idx)
    return replace(scene, walkers=ws, robot=replace(scene.robot, start=(x, y), heading=h),
                   name=f"{scene.name}_trial{trial}"), idx


def record_encounter(scene: Scene, trial: int | None = None, cfg: EncounterConfig | None = None,
                     modes: tuple[str, ...] = PREDICT_MODES, progress: Progress | None = None,
                     cancel: threading.Event | None = None) -> EncounterReplay:
    """Run the encounter once per mode and keep everything the replay view shows.

    Args:
        scene: a scene with walkers.
        trial: None for the scene's own starts (the runs of ``ispace-viz run``), else trial k of
            ``ispace-viz encounter --trials cfg.trials --seed cfg.seed`` (the same variant, the
            same observation of its walkers).
        cfg: the encounter's settings (seed, trials, horizon, observation; default ``EncounterConfig()``).
        modes: predict modes, in lane order.
        cancel: a set event raises :class:`~ispace_viz.core.run.engine.Cancelled` (between phases and
            inside the engine).
    """
    cfg = EncounterConfig() if cfg is None else cfg
    cfg.validate()
    if not scene.walkers:
        raise ValueError("the scene has no [[walker]]: nothing to encounter")
    bad = [m for m in modes if m not in PREDICT_MODES]
    if bad or not modes:
        raise ValueError(f"modes: each must be one of {', '.join(PREDICT_MODES)} (got {modes!r})")
    report = progress or (lambda f, m: None)
    if trial is None:
        run_scene, idx = scene, list(range(len(scene.walkers)))
    else:
        run_scene, idx = trial_scene(scene, cfg, trial)
    models, guesses = None, None
    if "habit" in modes:
        obs = []
        for j, (i, w) in enumerate(zip(idx, run_scene.walkers, strict=True)):
            _check(cancel)
            report(0.3 * j / len(idx), f"observing walker {j + 1}/{len(idx)}")
            obs.append(observe_walker(scene, i, cfg.observe, cfg.seed, walker=w))
        models, guesses = [o.model for o in obs], [o.guess for o in obs]
    r = run_scene.robot
    starts = np.array([[r.start[0], r.start[1], r.heading]])
    lanes: dict[str, EncounterLane] = {}
    for j, mode in enumerate(modes):
        _check(cancel)
        report(0.3 + 0.7 * j / len(modes), f"running predict = {mode}")
        ctrl = WalkerController(run_scene, mode, cfg.horizon, models if mode == "habit" else None, keep_zones=True)
        run = run_worlds(run_scene, ctrl, starts, "trajectory", cancel)[0]
        traj = run.trajectory
        ctrl.advance_to(float(traj.t[-1]), traj.x[-1:], traj.y[-1:])
        w = ctrl.record.arrays()
        lanes[mode] = EncounterLane(mode, traj, w["t"], w["pos"], w["heading"], w["zone"], w["gap"],
                                    lane_summary(run, traj, w["gap"]))
    report(1.0, "done")
    info = {"trial": trial, "seed": cfg.seed, "trials": cfg.trials if trial is not None else None,
            "horizon": float(scene.space.horizon if cfg.horizon is None else cfg.horizon),
            "base_scene": scene.name, "habits": [w.habit for w in run_scene.walkers], "habit_guesses": guesses}
    return EncounterReplay(run_scene, lanes, info)


def _check(cancel: threading.Event | None) -> None:
    if cancel is not None and cancel.is_set():
        raise Cancelled("cancelled")
