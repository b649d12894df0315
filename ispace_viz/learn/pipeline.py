"""Learning a scene end to end: teacher runs → tracing → PBG/VFB fits → replays → metrics.

:func:`learn_scene` is what ``ispace-viz learn`` and the replay GUI call; :class:`LearnResult`
holds the three runs from the scene's start (teacher, PBG replay, VFB replay), the fitted models,
the metrics (the ``--json`` object) and the wall time of each phase, and saves to / loads from a
folder (``scene.toml``, ``teacher.npz``, ``pbg.npz``, ``vfb.npz``, ``models.npz``,
``summary.json``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from ispace_viz.core.engine import Cancelled, run_episodes
from ispace_viz.core.sim import Trajectory, summarize
from ispace_viz.core.world import Scene
from ispace_viz.learn.metrics import fit_metrics, heldout_metrics, replay_metrics
from ispace_viz.learn.models import PBG, VFB, GuidingModel, make_model
from ispace_viz.learn.replay import replay
from ispace_viz.learn.storage import ReplayLoadError, load_result, save_result
from ispace_viz.learn.teachers import TEACHERS, teacher_controller
from ispace_viz.learn.tracing import TraceSamples, split_starts, start_poses, subset, trace

__all__ = ["LearnConfig", "LearnResult", "Cancelled", "ReplayLoadError", "learn_scene", "SCENE_KEYS"]

Array = np.ndarray
Progress = Callable[[float, str], None]


@dataclass(frozen=True)
class LearnConfig:
    """Settings of one learning run.

    Attributes:
        teacher: "sliding" (the harmonic-field sliding-mode controller) or a guiding style
            ("far", "close", "keep-right").
        starts: teacher runs: the scene's start plus starts−1 seeded others.
        Z: scanned lines (goal-aligned frame).
        J: fuzzy sets per line (Ruspini partition of [0, r_max]).
        r_max: R_max, m.
        noise: tracking noise σ, m (Gaussian, per axis).
        ridge: λ of the ridge least squares (per-sample normal matrix).
        seed: seeds the start poses and the tracking noise.
        fov_deg: scanned sector around the goal direction, degrees (360 = full circle).
        trace_interval: the space's tracking period, s.
        holdout: fraction of the extra starts held out for testing (≥ 1 when starts ≥ 2).
        start_spread: radius around the scene's start where the other starts are drawn, m.
        fd_step: central-difference step for S of a teacher style's (smooth) field, m.
        replay_fd_step: the same for the replays, m; 0 (default) sets S = 0: a learned field
            jumps where a scan line slips past an obstacle's edge, and a difference across the
            jump feeds a spurious S into the equivalent control (measured: stalls).
        safety: the optional safety layer for the replays (off: replays are unassisted).
    """

    teacher: str = "sliding"
    starts: int = 8
    Z: int = 16
    J: int = 5
    r_max: float = 3.0
    noise: float = 0.0
    ridge: float = 1e-3
    seed: int = 0
    fov_deg: float = 360.0
    trace_interval: float = 0.1
    holdout: float = 0.25
    start_spread: float = 1.5
    fd_step: float = 0.02
    replay_fd_step: float = 0.0
    safety: bool = False

    def problems(self) -> list[tuple[str, str]]:
        """(key, message) for every invalid value (empty when valid)."""
        out = []
        if self.teacher not in TEACHERS:
            out.append(("teacher", f"must be one of {', '.join(TEACHERS)} (got {self.teacher!r})"))
        for key, lo in (("starts", 1), ("Z", 3), ("J", 2)):
            v = getattr(self, key)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < lo:
                out.append((key, f"must be an integer ≥ {lo} (got {v!r})"))
        for key, strict in (("r_max", True), ("noise", False), ("ridge", True), ("trace_interval", True),
                            ("start_spread", False), ("fd_step", False), ("replay_fd_step", False)):
            v = getattr(self, key)
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
            if not ok or (v <= 0 if strict else v < 0):
                out.append((key, f"must be a {'positive' if strict else 'non-negative'} number (got {v!r})"))
        if not (isinstance(self.fov_deg, (int, float)) and 0 < self.fov_deg <= 360):
            out.append(("fov_deg", f"must be in (0, 360] (got {self.fov_deg!r})"))
        if not (isinstance(self.holdout, (int, float)) and 0 <= self.holdout < 1):
            out.append(("holdout", f"must be in [0, 1) (got {self.holdout!r})"))
        if not isinstance(self.seed, (int, np.integer)) or isinstance(self.seed, bool) or self.seed < 0:
            out.append(("seed", f"must be a non-negative integer (got {self.seed!r})"))
        return out

    def validate(self) -> None:
        """Raise ValueError("key: message") for the first invalid value."""
        p = self.problems()
        if p:
            raise ValueError(f"{p[0][0]}: {p[0][1]}")

    @property
    def fov_rad(self) -> float:
        return float(np.deg2rad(self.fov_deg))


#: LearnConfig fields a scene's [learn] table may set (ispace_viz.scene.SCHEMA["learn"]).
SCENE_KEYS = ("teacher", "starts", "Z", "J", "r_max", "noise", "ridge", "seed")


@dataclass
class LearnResult:
    """Everything one :func:`learn_scene` produced (see the module docstring for the folder).

    ``teacher_runs`` (all starts, in ``starts`` order), ``samples`` and ``heldout_replays`` (per
    model, one per ``test_runs`` entry) are kept in memory only; a loaded result has them None.
    """

    scene: Scene
    config: LearnConfig
    teacher: Trajectory
    pbg: Trajectory
    vfb: Trajectory
    metrics: dict
    timings: dict
    pbg_model: PBG
    vfb_model: VFB
    starts: Array
    train_runs: Array
    test_runs: Array
    teacher_runs: list[Trajectory] | None = None
    samples: TraceSamples | None = None
    heldout_replays: dict[str, list[Trajectory]] | None = None

    def model(self, kind: str) -> GuidingModel:
        return {"pbg": self.pbg_model, "vfb": self.vfb_model}[kind]

    def save(self, directory: str | Path) -> None:
        """Write the folder (see :mod:`ispace_viz.learn.storage`)."""
        save_result(self, directory)

    @staticmethod
    def load(directory: str | Path) -> LearnResult:
        """Read a saved folder; raises :class:`ReplayLoadError` naming the folder and file."""
        return load_result(directory)


def config_dict(cfg: LearnConfig) -> dict:
    return asdict(cfg)


def config_from_dict(d: dict) -> LearnConfig:
    """LearnConfig from a dict of its fields (unknown keys raise ValueError)."""
    names = {f.name for f in fields(LearnConfig)}
    extra = set(d) - names
    if extra:
        raise ValueError(f"unknown config keys {sorted(extra)}")
    cfg = LearnConfig(**d)
    cfg.validate()
    return cfg


def learn_scene(scene: Scene, cfg: LearnConfig = LearnConfig(), progress: Progress | None = None,
                cancel: threading.Event | None = None) -> LearnResult:
    """Teach, trace, fit PBG and VFB, replay both from the scene's start and measure.

    Args:
        scene: the scene (its start is start 0 of the teacher runs and of the replays).
        cfg: the settings.
        progress: called as progress(fraction 0..1, message) during the run.
        cancel: when set, the run stops with :class:`~ispace_viz.core.engine.Cancelled` (checked every 50 steps).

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
    report(0.45, f"fitting PBG and VFB on {len(train)} samples")
    models = {k: make_model(k, cfg.Z, cfg.J, cfg.r_max, cfg.fov_rad).fit(train, cfg.ridge) for k in ("pbg", "vfb")}
    timings["fit_s"] = time.perf_counter() - t0
    check()

    # Replays from the scene's start and, in the same vectorized rollout, the held-out starts.
    replays: dict[str, list[Trajectory]] = {}
    replay_starts = np.concatenate([starts[:1], starts[test_idx]])
    lo = 0.5
    for k in ("pbg", "vfb"):
        t0 = time.perf_counter()
        replays[k] = replay(models[k], scene, replay_starts, fd_step_m=cfg.replay_fd_step, safety=cfg.safety,
                            cancel=cancel, progress=phase(f"replaying {k.upper()}", lo, lo + 0.22))
        timings[f"replay_{k}_s"] = time.perf_counter() - t0
        lo += 0.22

    t0 = time.perf_counter()
    report(0.95, "metrics")
    teacher = runs[0]
    tsum = summarize(teacher, scene, field)
    tsum.update(style=cfg.teacher, starts=len(starts), train_starts=len(train_idx), test_starts=len(test_idx),
                runs_reached_goal=sum(r.end_reason == "goal" for r in runs),
                runs_entered_zone=sum(bool(np.any(r.clearance < 0)) for r in runs),
                traced_samples=len(samples))
    out = {"scene": scene.name, "teacher": tsum}
    for k in ("pbg", "vfb"):
        m = fit_metrics(models[k], train, test)
        m.update(replay_metrics(replays[k][0], teacher))
        m.update(heldout_metrics(replays[k][1:], [runs[i] for i in test_idx]))
        m["replay_seconds"] = timings[f"replay_{k}_s"]
        m["safety_layer"] = cfg.safety
        out[k] = m
    timings["metrics_s"] = time.perf_counter() - t0
    timings["total_s"] = float(sum(timings.values()))
    out["timings"] = dict(timings)
    out["config"] = config_dict(cfg)
    report(1.0, "done")
    return LearnResult(scene=scene, config=cfg, teacher=teacher, pbg=replays["pbg"][0], vfb=replays["vfb"][0],
                       metrics=out, timings=timings, pbg_model=models["pbg"], vfb_model=models["vfb"],
                       starts=starts, train_runs=train_idx, test_runs=test_idx, teacher_runs=runs, samples=samples,
                       heldout_replays={k: v[1:] for k, v in replays.items()})


def config_from_scene(table: dict, source: str) -> dict:
    """Validated LearnConfig defaults from a scene's raw ``[learn]`` table.

    Raises:
        SceneError: ``<source>: learn.<key>: <message>`` for a bad value.
    """
    from ispace_viz.scene import SceneError

    if not isinstance(table, dict):
        raise SceneError(source, "learn", "must be a table")
    out = {k: table[k] for k in SCENE_KEYS if k in table}
    for key in table:
        if key not in SCENE_KEYS:
            raise SceneError(source, f"learn.{key}", f"unknown key (allowed: {', '.join(SCENE_KEYS)})")
    for key, msg in LearnConfig(**out).problems():
        raise SceneError(source, f"learn.{key}", msg)
    return out


def learn_styles(scene: Scene, cfg: LearnConfig = LearnConfig(), teachers: tuple[str, ...] = TEACHERS,
                 progress: Progress | None = None, cancel: threading.Event | None = None
                 ) -> tuple[dict[str, LearnResult], dict]:
    """Learn each teacher in turn with the same settings and compare them (:func:`compare_styles`)."""
    from dataclasses import replace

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
        ``{"scene", "teachers": {name: metrics}, "cross_deviation": {"vfb"|"pbg": {learned from:
        {teacher: mean distance of that replay to that teacher's path, m}}}}``.
    """
    from ispace_viz.learn.metrics import path_deviation

    names = list(results)
    cross = {kind: {a: {b: path_deviation(getattr(results[a], kind), results[b].teacher)[0] for b in names}
                    for a in names} for kind in ("vfb", "pbg")}
    scene = next(iter(results.values())).scene.name if results else ""
    return {"scene": scene, "teachers": {n: r.metrics for n, r in results.items()}, "cross_deviation": cross}
