"""Learning for the Python API — the code path of ``ispace-viz learn``.

:func:`learn_config` turns a scene's ``[learn]`` table and the caller's settings into one
:class:`~ispace_viz.learn.results.LearnConfig` (the command builds its options into the same call);
:func:`learn` traces the teacher, fits the models, replays them and returns a :class:`LearnRun`
whose :attr:`LearnRun.metrics` is ``learn --json``. The learner is imported only when called.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ispace_viz.api.scenes import SceneFile, SceneLike, as_scene_file
from ispace_viz.jsonout import dumps
from ispace_viz.scene import SceneError

if TYPE_CHECKING:
    from ispace_viz.core.world import Scene
    from ispace_viz.learn.results import LearnConfig, LearnResult


def learn_config(raw: Mapping[str, Any], source: str, settings: Mapping[str, Any],
                 name: Callable[[str], str] = str) -> LearnConfig:
    """The learning settings: LearnConfig's defaults, then the scene's ``[learn]`` table, then ``settings``.

    Args:
        raw: the scene's raw TOML tables (its optional ``learn`` table gives defaults).
        source: the scene file (named in the error of a bad ``[learn]`` value).
        settings: LearnConfig fields to set (``teacher``, ``starts``, ``Z``, ``J``, ``r_max`` m,
            ``noise`` m, ``ridge``, ``seed``, ``fov_deg``, ``replay_fd_step`` m, ``safety``,
            ``models`` as a sequence or a comma-separated string, …).
        name: how a setting is named in an error (the command passes its option spelling).

    Raises:
        SceneError: one line for an unknown setting or the first bad value.
    """
    from dataclasses import fields, replace

    from ispace_viz.learn.models import parse_models
    from ispace_viz.learn.results import LearnConfig, config_from_scene

    cfg = LearnConfig(**config_from_scene(raw.get("learn", {}), source))
    given = dict(settings)
    known = {f.name for f in fields(LearnConfig)}
    for key in given:
        if key not in known:
            raise SceneError(name(key), "", f"unknown learning setting (allowed: {', '.join(sorted(known))})")
    if "models" in given:
        models = given["models"]
        text = models if isinstance(models, str) else ",".join(map(str, models))
        try:
            given["models"] = parse_models(text)
        except ValueError as e:
            raise SceneError(name("models"), "", str(e)) from None
    cfg = replace(cfg, **given)
    for key, msg in cfg.problems():
        raise SceneError(name(key), "", msg)
    return cfg


@dataclass(frozen=True)
class LearnRun:
    """What one learning run produced.

    Attributes:
        scene: the scene learned on.
        result: the learner's :class:`~ispace_viz.learn.results.LearnResult` (the teacher's run,
            ``replays`` and fitted ``models`` per kind, the traced samples, ``timings`` s).
        metrics: the ``ispace-viz learn --json`` object (per model: angle errors °, replay
            deviation from the teacher's path m, goal reached, zone entered, …).
    """

    scene: SceneFile
    result: LearnResult

    @property
    def metrics(self) -> dict[str, Any]:
        return self.result.metrics

    def __getitem__(self, key: str) -> Any:
        """A metrics entry: ``run["vfb"]["mean_deviation"]``."""
        return self.result.metrics[key]

    def to_json(self) -> str:
        """The metrics as strict JSON (what ``learn --json`` prints)."""
        return dumps(self.result.metrics)

    def save(self, folder: str) -> None:
        """Save the runs and fitted models to a folder (``learn --out``; loadable for replay)."""
        from ispace_viz.learn.storage import save_result

        save_result(self.result, folder)

    def plot(self, ax: Any = None) -> Any:
        """Draw the teacher's path and each model's replay over the room (Fig 9 style); returns the Axes.

        ``ax`` as in :meth:`ispace_viz.api.runs.RunResult.plot`.
        """
        from ispace_viz.api.plots import plot_learn

        return plot_learn(self, ax)

    def __repr__(self) -> str:
        kinds = self.result.config.models
        dev = ", ".join(f"{k} {self.metrics[k]['mean_deviation']:.3f} m" for k in kinds)
        return f"LearnRun({self.scene.name}: mean deviation from the teacher {dev})"


def learn(scene: SceneLike, progress: Callable[[float, str], None] | None = None, **settings: Any) -> LearnRun:
    """Trace the teacher on a scene, fit the guiding models (PBG and VFB by default), replay them.

    Args:
        scene: a scene (:func:`ispace_viz.load_scene`) or a file path.
        progress: called as progress(fraction 0..1, message) while it runs.
        **settings: LearnConfig fields, as ``learn``'s options (``teacher="keep-right"``,
            ``starts=8``, ``Z=16``, ``J=5``, ``models="pbg,pbg-shared,vfb"``, ``noise=0.01``, …);
            unset ones come from the scene's ``[learn]`` table, then the defaults.

    Returns:
        A :class:`LearnRun`; ``run.metrics`` holds the numbers of ``ispace-viz learn SCENE --json``
        (its ``timings`` aside).

    Raises:
        SceneError: a bad setting, or a scene the teacher cannot learn on (one line).
    """
    sf = as_scene_file(scene)
    cfg = learn_config(sf.raw, sf.source, settings)
    return LearnRun(sf, learn_on(sf.scene, cfg, progress))


def learn_on(scene: Scene, cfg: LearnConfig, progress: Callable[[float, str], None] | None = None) -> LearnResult:
    """:func:`~ispace_viz.learn.pipeline.learn_scene` with its refusals as one :class:`SceneError` line."""
    from ispace_viz.learn.pipeline import learn_scene

    try:
        return learn_scene(scene, cfg, progress=progress)
    except ValueError as e:
        raise SceneError(scene.source, "", str(e)) from None
