"""The paper's Fig 4 encounter, measured: N randomised trials × the three ``[space] predict`` modes.

Each trial varies the scene: every walker's start and goal are offset (uniform in ±``offset`` m per
axis), its speed scaled by U(1 − s, 1 + s), its habit kept (``habit = "scene"``) or drawn from
:data:`~ispace_viz.core.world.HABITS` (``"random"``); the robot's start moves by ±``robot_offset``
m across its line (its goal is the scene's: the engine's end rules are the scene's). The space
first observes every walker (:func:`~ispace_viz.learn.habits.observe_walker`, seeded per trial),
which gives the habit models and the guesses; then every trial runs with ``none``, ``default``
and ``habit`` — all trials of a mode in one engine episode (robot k among world k's walkers).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, replace

import numpy as np

from ispace_viz.core.world import HABITS, PREDICT_MODES, Scene
from ispace_viz.learn.crowd_metrics import aggregate
from ispace_viz.learn.crowd_nav import walker_controller_for
from ispace_viz.learn.habits import ObserveConfig, observe_file_walker, observe_walker
from ispace_viz.learn.space import WalkerRun, run_worlds

Array = np.ndarray
Progress = Callable[[float, str], None]

HABIT_CHOICES = ("scene", "random")


@dataclass(frozen=True)
class EncounterConfig:
    """Settings of ``ispace-viz encounter`` (lengths m, speeds as shares)."""

    trials: int = 40
    seed: int = 0
    habit: str = "scene"
    offset: float = 0.3
    robot_offset: float = 0.2
    speed_spread: float = 0.15
    horizon: float | None = None
    observe: ObserveConfig = ObserveConfig()

    def validate(self) -> None:
        """Raise ValueError("key: message") for the first invalid value."""
        if not isinstance(self.trials, int) or self.trials < 1:
            raise ValueError(f"trials: must be an integer ≥ 1 (got {self.trials!r})")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed: must be a non-negative integer (got {self.seed!r})")
        if self.habit not in HABIT_CHOICES:
            raise ValueError(f"habit: must be one of {', '.join(HABIT_CHOICES)} (got {self.habit!r})")
        for key in ("offset", "robot_offset", "speed_spread"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ValueError(f"{key}: must be a non-negative number (got {v!r})")
        if self.speed_spread >= 1:
            raise ValueError(f"speed_spread: must be below 1 (got {self.speed_spread!r})")
        if self.horizon is not None and not (np.isfinite(self.horizon) and self.horizon >= 0):
            raise ValueError(f"horizon: must be a non-negative number (got {self.horizon!r})")


@dataclass
class Trials:
    """The randomised trials: all worlds' walkers (trial k = world k), the robots' starts, true habits."""

    walkers: tuple
    world: Array
    starts: Array
    habits: list[str]


def make_trials(scene: Scene, cfg: EncounterConfig) -> Trials:
    """Seeded variants of the scene's encounter (see the module docstring)."""
    rng = np.random.default_rng([cfg.seed, 10])
    W, D = scene.room
    lo, hi = np.array([0.35, 0.35]), np.array([W - 0.35, D - 0.35])
    walkers, world, habits = [], [], []
    r = scene.robot
    starts = np.zeros((cfg.trials, 3))
    for k in range(cfg.trials):
        lateral = np.array([-np.sin(r.heading), np.cos(r.heading)]) * rng.uniform(-cfg.robot_offset, cfg.robot_offset)
        starts[k] = [*(np.clip(np.array(r.start) + lateral, lo, hi)), r.heading]
        for w in scene.walkers:
            if w.scripted:  # a walker from a file walks its file in every trial
                walkers.append(w)
                world.append(k)
                habits.append(w.habit)
                continue
            habit = w.habit if cfg.habit == "scene" else str(rng.choice(HABITS))
            s = np.clip(np.array(w.start) + rng.uniform(-cfg.offset, cfg.offset, 2), lo, hi)
            g = np.clip(np.array(w.goal) + rng.uniform(-cfg.offset, cfg.offset, 2), lo, hi)
            speed = w.speed * rng.uniform(1 - cfg.speed_spread, 1 + cfg.speed_spread)
            walkers.append(replace(w, start=(float(s[0]), float(s[1])), goal=(float(g[0]), float(g[1])),
                                   speed=float(speed), habit=habit))
            world.append(k)
            habits.append(habit)
    return Trials(tuple(walkers), np.array(world, int), starts, habits)


def mode_summary(runs: list[WalkerRun]) -> dict:
    """The per-mode object of the JSON (shares in [0, 1], distances m, times s)."""
    ttg = [r.time_to_goal for r in runs if r.time_to_goal is not None]
    mins = [r.min_distance for r in runs if np.isfinite(r.min_distance)]
    return {
        "collision_rate": float(np.mean([r.collision for r in runs])),
        "collisions": int(sum(r.collision for r in runs)),
        "robot_reached_share": float(np.mean([r.reached_goal for r in runs])),
        "min_distance_median": float(np.median(mins)) if mins else None,
        "min_distance_min": float(np.min(mins)) if mins else None,
        "time_to_goal_median": float(np.median(ttg)) if ttg else None,
        "walkers_reached_share": float(np.mean(np.concatenate([r.walker_reached for r in runs]))) if runs else None,
        # the crowd-navigation metrics (docs/maths.md "Crowds"): success, discomfort, path length, CPU
        "crowd": aggregate([r.metrics for r in runs if r.metrics is not None]),
    }


def run_encounter(scene: Scene, cfg: EncounterConfig = EncounterConfig(), progress: Progress | None = None,
                  modes: tuple[str, ...] = PREDICT_MODES) -> tuple[dict, dict[str, list[WalkerRun]], Trials, list]:
    """Observe, then run every trial with every mode. Returns (JSON object, runs per mode, trials,
    observations).

    ``progress(fraction, message)`` is told the stage before the message's ": " ("observing the
    walkers", then "predict = MODE" per mode) and the item after it.
    """
    cfg.validate()
    if not scene.walkers:
        raise ValueError("the scene has no [[walker]]: nothing to encounter")
    report = progress or (lambda f, m: None)
    trials = make_trials(scene, cfg)
    n = len(trials.walkers)
    observations = []
    per_scene = len(scene.walkers)
    traced: dict[int, object] = {}  # a file walker's habit, learned once from its trace (the same in every trial)
    for i, w in enumerate(trials.walkers):
        report(0.3 * i / n, f"observing the walkers: {i + 1}/{n}")
        j = i % per_scene
        if w.scripted or w.habit_track is not None:
            if j not in traced:
                traced[j] = observe_file_walker(scene, j, cfg.observe)
            observations.append(traced[j])
        else:
            observations.append(observe_walker(scene, i, cfg.observe, cfg.seed, walker=w))
    models = [o.model for o in observations]
    guesses = [o.guess for o in observations]
    out: dict = {"scene": scene.name, "trials": cfg.trials}
    runs: dict[str, list[WalkerRun]] = {}
    for j, mode in enumerate(modes):
        lo, width = 0.3 + 0.7 * j / len(modes), 0.7 / len(modes)

        def step(frac: float, running: int, lo: float = lo, width: float = width, mode: str = mode) -> None:
            report(lo + width * frac, f"predict = {mode}: {cfg.trials} trials, {running} robots running")

        step(0.0, cfg.trials)
        ctrl = walker_controller_for(scene)(scene, mode, cfg.horizon, models if mode == "habit" else None,
                                            trials.walkers, trials.world, cfg.trials)
        runs[mode] = run_worlds(scene, ctrl, trials.starts, progress=step)
        out[mode] = mode_summary(runs[mode])
    # a file walker has no habit to guess against (it walks its file): the accuracy is the generated walkers'
    gen = [k for k, w in enumerate(trials.walkers) if not w.scripted]
    guesses = [guesses[k] for k in gen]
    trials_habits = [trials.habits[k] for k in gen]
    out["habit_accuracy"] = (float(np.mean([g == h for g, h in zip(guesses, trials_habits, strict=True)]))
                             if gen else None)
    out["habit_guesses"] = {h: {g: sum(1 for gg, hh in zip(guesses, trials_habits, strict=True) if hh == h and gg == g)
                                for g in HABITS} for h in sorted(set(trials_habits))}
    out["horizon"] = float(scene.space.horizon if cfg.horizon is None else cfg.horizon)
    out["config"] = {k: v for k, v in asdict(cfg).items() if k != "observe"}
    out["observe"] = asdict(cfg.observe)
    report(1.0, "done")
    return out, runs, trials, observations
