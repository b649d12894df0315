"""Learning a scene end to end: teacher runs → tracing → model fits → replays → metrics.

:func:`learn_scene` is what ``ispace-viz learn`` and the replay GUI call; the
:class:`~ispace_viz.learn.results.LearnResult` it returns holds the runs from the scene's start
(the teacher's and one replay per selected model — ``LearnConfig.models``, PBG and VFB by
default, PBG-shared on request), the fitted models, the metrics (the ``--json`` object)
and the wall time of each phase; :mod:`ispace_viz.learn.storage` saves it to a folder and loads
it back. The settings and result types live in :mod:`ispace_viz.learn.results` (re-exported here).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ispace_viz.core.run.engine import Cancelled, run_episodes
from ispace_viz.core.run.sim import Trajectory, summarize
from ispace_viz.core.world import Scene
from ispace_viz.learn.metrics import fit_metrics, heldout_metrics, path_deviation, replay_metrics
from ispace_viz.learn.models import DEFAULT_MODELS, LABELS, make_model
from ispace_viz.learn.replay import replay
from ispace_viz.learn.results import (
    SCENE_KEYS,
    LearnConfig,
    LearnResult,
    config_dict,
    config_from_dict,
    config_from_scene,
)
from ispace_viz.learn.storage import ReplayLoadError
from ispace_viz.learn.teachers import TEACHERS, teacher_controller
from ispace_viz.learn.tracing import split_starts, start_poses, subset, trace

__all__ = ["LearnConfig", "LearnResult", "Cancelled", "ReplayLoadError", "learn_scene", "learn_styles",
           "compare_styles", "config_dict", "config_from_dict", "config_from_scene", "SCENE_KEYS"]

Array = np.ndarray
Progress = Callable[[float, str], None]


def learn_scene(scene: Scene, cfg: LearnConfig = LearnConfig(), progress: Progress | None = None,
                cancel: threading.Event | None = None) -> LearnResult:
    """Teach, trace, fit the selected models (PBG and VFB by default), replay each from the scene's
    start and measure.

    Args:
        scene: the scene (its start is start 0 of the teacher runs and of the replays).
        cfg: the settings.
        progress: called as progress(fraction 0..1, message) during the run.
        cancel: when set, the run stops with :class:`~ispace_viz.core.run.engine.Cancelled` (checked every 50 steps).

    Raises:
        ValueError: an invalid config ("key: message").
        Cancelled: the cancel event was set.
    """
    cfg.validate()
    report = progress or (lambda f, m: None)
    timings: dict[str, float] = {}
    field = scene.build_field()

    def phase(name: str, lo: float, hi: float):
        return lambda frac: report(lo + (hi - lo) * min(max(frac, 0.0), 1.0), name)

    def check() -> None:
        if cancel is not None and cancel.is_set():
            raise Cancelled("learning cancelled")

    t0 = time.perf_counter()
    starts = start_poses(scene, cfg.starts, cfg.seed, cfg.start_spread)
    report(0.0, f"teacher '{cfg.teacher}': {len(starts)} runs")
    runs = run_episodes(scene, teacher_controller(scene, cfg.teacher, cfg.fd_step, field), starts, cancel,
                        phase(f"teacher '{cfg.teacher}': {len(starts)} runs", 0.0, 0.4))
    timings["teacher_s"] = time.perf_counter() - t0
    check()

    t0 = time.perf_counter()
    report(0.4, "tracing and scanning")
    samples = trace(runs, scene, cfg.Z, cfg.r_max, cfg.fov_rad, cfg.trace_interval, cfg.noise, cfg.seed)
    train_idx, test_idx = split_starts(len(starts), cfg.holdout)
    train, test = subset(samples, train_idx), subset(samples, test_idx)
    timings["trace_s"] = time.perf_counter() - t0
    if len(train) < 3:
        raise ValueError("starts: the teacher runs gave fewer than 3 traced samples; nothing to learn")
    check()

    t0 = time.perf_counter()
    report(0.45, f"fitting {' and '.join(LABELS[k] for k in cfg.models)} on {len(train)} samples")
    models = {k: make_model(k, cfg.Z, cfg.J, cfg.r_max, cfg.fov_rad).fit(train, cfg.ridge) for k in cfg.models}
    timings["fit_s"] = time.perf_counter() - t0
    check()

    # Replays from the scene's start and, in the same vectorized rollout, the held-out starts.
    replays: dict[str, list[Trajectory]] = {}
    replay_starts = np.concatenate([starts[:1], starts[test_idx]])
    lo, width = 0.5, 0.44 / len(cfg.models)
    for k in cfg.models:
        t0 = time.perf_counter()
        replays[k] = replay(models[k], scene, replay_starts, fd_step_m=cfg.replay_fd_step, safety=cfg.safety,
                            cancel=cancel, progress=phase(f"replaying {LABELS[k]}", lo, lo + width))
        timings[f"replay_{k.replace('-', '_')}_s"] = time.perf_counter() - t0
        lo += width

    t0 = time.perf_counter()
    report(0.95, "metrics")
    teacher = runs[0]
    tsum = summarize(teacher, scene, field)
    tsum.update(style=cfg.teacher, starts=len(starts), train_starts=len(train_idx), test_starts=len(test_idx),
                runs_reached_goal=sum(r.end_reason == "goal" for r in runs),
                runs_entered_zone=sum(bool(np.any(r.clearance < 0)) for r in runs),
                traced_samples=len(samples))
    out = {"scene": scene.name, "teacher": tsum}
    for k in cfg.models:
        m = fit_metrics(models[k], train, test)
        m.update(replay_metrics(replays[k][0], teacher))
        m.update(heldout_metrics(replays[k][1:], [runs[i] for i in test_idx]))
        m["replay_seconds"] = timings[f"replay_{k.replace('-', '_')}_s"]
        m["safety_layer"] = cfg.safety
        out[k] = m
    timings["metrics_s"] = time.perf_counter() - t0
    timings["total_s"] = float(sum(timings.values()))
    out["timings"] = dict(timings)
    out["config"] = config_dict(cfg)
    report(1.0, "done")
    return LearnResult(scene=scene, config=cfg, teacher=teacher, replays={k: v[0] for k, v in replays.items()},
                       metrics=out, timings=timings, models=models, starts=starts, train_runs=train_idx,
                       test_runs=test_idx, teacher_runs=runs, samples=samples,
                       heldout_replays={k: v[1:] for k, v in replays.items()})


def learn_styles(scene: Scene, cfg: LearnConfig = LearnConfig(), teachers: tuple[str, ...] = TEACHERS,
                 progress: Progress | None = None, cancel: threading.Event | None = None
                 ) -> tuple[dict[str, LearnResult], dict]:
    """Learn each teacher in turn with the same settings and compare them (:func:`compare_styles`)."""
    results: dict[str, LearnResult] = {}
    for i, name in enumerate(teachers):
        def sub(frac: float, msg: str, i: int = i, name: str = name) -> None:
            if progress is not None:
                progress((i + frac) / len(teachers), f"[{name}] {msg}")

        results[name] = learn_scene(scene, replace(cfg, teacher=name), sub, cancel)
    return results, compare_styles(results)


def compare_styles(results: dict[str, LearnResult]) -> dict:
    """One description, several strategies (paper Fig 3): how close each replay is to each teacher.

    Returns:
        ``{"scene", "teachers": {name: metrics}, "cross_deviation": {model kind: {learned from:
        {teacher: mean distance of that replay to that teacher's path, m}}}}``.
    """
    names = list(results)
    kinds = next(iter(results.values())).config.models if results else DEFAULT_MODELS
    cross = {kind: {a: {b: path_deviation(results[a].replays[kind], results[b].teacher)[0] for b in names}
                    for a in names} for kind in kinds}
    scene = next(iter(results.values())).scene.name if results else ""
    return {"scene": scene, "teachers": {n: r.metrics for n, r in results.items()}, "cross_deviation": cross}
