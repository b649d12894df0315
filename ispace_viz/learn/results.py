"""The learner's settings and result types: :class:`LearnConfig`, :class:`LearnResult`.

Kept apart from :mod:`ispace_viz.learn.pipeline` (which produces them) so that
:mod:`ispace_viz.learn.storage` (which saves and loads them) and the pipeline both import them
one way. A scene's ``[learn]`` table is validated here (:func:`config_from_scene`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

from ispace_viz.core.run.sim import Trajectory
from ispace_viz.core.world import Scene
from ispace_viz.learn.models import DEFAULT_MODELS, GuidingModel, models_problem
from ispace_viz.learn.teachers import TEACHERS
from ispace_viz.learn.tracing import TraceSamples
from ispace_viz.scene import SCHEMA, SceneError

Array = np.ndarray


@dataclass(frozen=True)
class LearnConfig:
    """Settings of one learning run.

    Attributes:
        teacher: "sliding" (the harmonic-field sliding-mode controller) or a guiding style
            (``ispace_viz.learn.teachers.STYLES``).
        models: the model kinds to fit and replay (``ispace_viz.learn.models.KINDS``: "pbg" with
            per-line weights, "pbg-shared" with one potential for every line, "vfb").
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
    models: tuple[str, ...] = DEFAULT_MODELS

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
        problem = models_problem(self.models)
        if problem:
            out.append(("models", problem))
        return out

    def validate(self) -> None:
        """Raise ValueError("key: message") for the first invalid value."""
        p = self.problems()
        if p:
            raise ValueError(f"{p[0][0]}: {p[0][1]}")

    @property
    def fov_rad(self) -> float:
        return float(np.deg2rad(self.fov_deg))


#: LearnConfig fields a scene's [learn] table may set (listed once, in the scene schema).
SCENE_KEYS: tuple[str, ...] = SCHEMA["learn"]


@dataclass
class LearnResult:
    """Everything one :func:`learn_scene` produced (see the module docstring for the folder).

    ``replays`` and ``models`` are keyed by model kind, in ``config.models`` order; ``pbg`` /
    ``vfb`` (and ``pbg_model`` / ``vfb_model``) are those of the default selection, None when not
    selected. ``teacher_runs`` (all starts, in ``starts`` order), ``samples`` and
    ``heldout_replays`` (per model, one per ``test_runs`` entry) are kept in memory only; a loaded
    result has them None.
    """

    scene: Scene
    config: LearnConfig
    teacher: Trajectory
    replays: dict[str, Trajectory]
    metrics: dict
    timings: dict
    models: dict[str, GuidingModel]
    starts: Array
    train_runs: Array
    test_runs: Array
    teacher_runs: list[Trajectory] | None = None
    samples: TraceSamples | None = None
    heldout_replays: dict[str, list[Trajectory]] | None = None

    def model(self, kind: str) -> GuidingModel:
        return self.models[kind]

    @property
    def pbg(self) -> Trajectory | None:
        return self.replays.get("pbg")

    @property
    def vfb(self) -> Trajectory | None:
        return self.replays.get("vfb")

    @property
    def pbg_model(self) -> GuidingModel | None:
        return self.models.get("pbg")

    @property
    def vfb_model(self) -> GuidingModel | None:
        return self.models.get("vfb")


def config_dict(cfg: LearnConfig) -> dict:
    d = asdict(cfg)
    d["models"] = list(cfg.models)
    return d


def config_from_dict(d: dict) -> LearnConfig:
    """LearnConfig from a dict of its fields (unknown keys raise ValueError)."""
    names = {f.name for f in fields(LearnConfig)}
    extra = set(d) - names
    if extra:
        raise ValueError(f"unknown config keys {sorted(extra)}")
    if "models" in d and isinstance(d["models"], list):
        d = {**d, "models": tuple(d["models"])}
    cfg = LearnConfig(**d)
    cfg.validate()
    return cfg


def config_from_scene(table: dict, source: str) -> dict:
    """Validated LearnConfig defaults from a scene's raw ``[learn]`` table.

    Raises:
        SceneError: ``<source>: learn.<key>: <message>`` for a bad value.
    """
    if not isinstance(table, dict):
        raise SceneError(source, "learn", "must be a table")
    for key in table:
        if key not in SCENE_KEYS:
            raise SceneError(source, f"learn.{key}", f"unknown key (allowed: {', '.join(SCENE_KEYS)})")
    for problem in learn_value_problems(table, source):
        raise problem
    return {k: table[k] for k in SCENE_KEYS if k in table}


def learn_value_problems(table: dict, source: str) -> list[SceneError]:
    """Every bad value of the known keys of a scene's raw ``[learn]`` table (``ispace-viz check``
    lists them all; the scene's own check reports unknown keys)."""
    known = {k: table[k] for k in SCENE_KEYS if k in table}
    return [SceneError(source, f"learn.{key}", msg) for key, msg in LearnConfig(**known).problems()]
