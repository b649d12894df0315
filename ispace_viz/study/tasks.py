"""The study's work: one task per (scene, parameter set), each a vectorized batch sweep.

:func:`study_tasks` builds and validates every scene of every parameter set up front (so a bad
value stops the study before anything runs, as one line naming the study file and the key);
:func:`run_task` is what a worker runs: the start grid of the scene and one
:func:`~ispace_viz.core.run.batch.rollout` of all its starts, reduced to the counts a row needs.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ispace_viz.core.run.batch import END_REASONS, rollout, start_grid
from ispace_viz.core.world import Scene
from ispace_viz.scene import SceneError, apply_values, load_scene, parse_scene
from ispace_viz.study.family import FamilyInfeasible, FamilySpec, family_scene
from ispace_viz.study.spec import Study, _StudyChecker, check_family_value

#: The batch result's end codes this module counts (indices into ``END_REASONS``).
TIMEOUT, LEFT_ROOM = END_REASONS.index("timeout"), END_REASONS.index("left_room")


@dataclass(frozen=True)
class Task:
    """One sweep: scene ``scene_index`` of parameter set ``param_index``."""

    param_index: int
    scene_index: int
    scene: Scene
    grid: int
    headings: int


@dataclass(frozen=True)
class TaskResult:
    """What one sweep contributes to its row (counts, not per-robot records).

    Attributes:
        param_index, scene_index: which task.
        starts: robots started (free cells × headings).
        reached, entered, left_room, timeout: robots that reached the goal / entered a zone /
            left the room / ran out of time.
        goal_times: (reached,) time to goal of each robot that reached it, s.
        goal_detours: (reached,) detour of each robot that reached it (path length / straight line).
        min_clearance: the smallest clearance of any robot, m (+inf without zones or starts).
        robot_steps: robot-steps simulated.
        seconds: wall-clock time of the sweep, s.
    """

    param_index: int
    scene_index: int
    starts: int
    reached: int
    entered: int
    left_room: int
    timeout: int
    goal_times: np.ndarray
    goal_detours: np.ndarray
    min_clearance: float
    robot_steps: int
    seconds: float


@dataclass(frozen=True)
class StudyTasks:
    """Every task of a study, with what the report needs to know about them.

    Attributes:
        tasks: in (parameter set, scene) order.
        params: the parameter sets (``[vary]`` values), one per row.
        scenes: distinct scenes before the scene values were varied (family variants × count, or
            the number of files).
        warnings: distinct scene-loader warnings with the number of tasks each occurred in.
    """

    tasks: list[Task]
    params: list[dict[str, Any]]
    scenes: int
    warnings: list[tuple[str, int]]


def run_task(task: Task) -> TaskResult:
    """Sweep the task's scene over its start grid (on whichever process runs it)."""
    scene = task.scene
    field = scene.build_field()
    grid = start_grid(scene, task.grid, task.headings, field)
    res = rollout(scene, grid.starts, field)
    n = len(res)
    return TaskResult(
        param_index=task.param_index, scene_index=task.scene_index, starts=n,
        reached=int(np.count_nonzero(res.reached)), entered=int(np.count_nonzero(res.entered_zone)),
        left_room=int(np.count_nonzero(res.end_code == LEFT_ROOM)),
        timeout=int(np.count_nonzero(res.end_code == TIMEOUT)),
        goal_times=np.asarray(res.time[res.reached], dtype=float),
        goal_detours=np.asarray(res.detour(scene)[res.reached], dtype=float),
        min_clearance=float(res.min_clearance.min()) if n else float("inf"),
        robot_steps=int(res.robot_steps), seconds=float(res.seconds),
    )


def _norm(key: str) -> str:
    """``obstacle[0].axes`` (the loader's spelling) → ``obstacle.0.axes`` (the --set spelling)."""
    return re.sub(r"\[(\d+)\]", r".\1", key)


def _remap(err: SceneError, study: Study, label: str, values: list[tuple[str, Any]]) -> SceneError:
    """A scene problem caused by a [set]/[vary] value, reported against the study file."""
    ekey = _norm(err.key)
    where = label.removeprefix(study.source + " ").strip("[]")
    # [vary] is applied after [set], so a varied value is the one in force
    for table, (key, _) in [("vary", kv) for kv in values] + [("set", kv) for kv in study.fixed]:
        if ekey == key or ekey.startswith(key + ".") or key.startswith(ekey + ".") or (
                err.source == "--set" and err.key == key):
            return SceneError(study.source, f"{table}.{key}", f"{err.message} (in {where})")
    return SceneError(err.source, err.key, err.message if err.source == label else f"{err.message} (in {where})")


def _base_scenes(study: Study, family_values: dict[str, Any]) -> list[tuple[str, dict]]:
    """(label, raw tables) of each scene of the study for one set of family values."""
    if study.family is None:
        out = []
        for f in study.files:
            loaded = load_scene(f)  # a bad file is its own one-line error
            out.append((f, loaded.raw))
        return out
    ck = _StudyChecker(study.source)
    fam = dict(study.family)
    for k, v in family_values.items():
        fam[k] = check_family_value(ck, k, v, f"vary.family.{k}")
    spec = FamilySpec(count=fam["count"], seed=fam["seed"], room=fam["room"], zones=fam["zones"],
                      axes=fam.get("axes", FamilySpec.axes), gap=fam.get("gap", FamilySpec.gap))
    scenes = []
    for i in range(spec.count):
        try:
            scenes.append((f"{study.source} [family scene {i}]", family_scene(spec, i, study.name)))
        except FamilyInfeasible as e:
            key = f"vary.family.{next(iter(family_values))}" if family_values else "family"
            raise SceneError(study.source, key, str(e)) from None
    return scenes


def study_tasks(study: Study) -> StudyTasks:
    """Build and validate the scene of every (parameter set, scene) pair of the study."""
    params = study.parameter_sets()
    tasks: list[Task] = []
    warnings: dict[str, int] = {}
    cache: dict[tuple, list[tuple[str, dict]]] = {}
    for pi, ps in enumerate(params):
        fam_values = {k.removeprefix("family."): v for k, v in ps.items() if k.startswith("family.")}
        scene_values = [(k, v) for k, v in ps.items() if not k.startswith("family.")]
        ckey = tuple(sorted((k, repr(v)) for k, v in fam_values.items()))
        if ckey not in cache:
            cache[ckey] = _base_scenes(study, fam_values)
        for si, (label, raw) in enumerate(cache[ckey]):
            values = list(study.fixed) + scene_values
            try:
                loaded = parse_scene(apply_values(raw, values), label, default_name=Path(label).stem)
            except SceneError as e:
                raise _remap(e, study, label, scene_values) from None
            for w in loaded.warnings:
                text = w.removeprefix(f"{label}: ")
                warnings[text] = warnings.get(text, 0) + 1
            tasks.append(Task(pi, si, loaded.scene, study.grid, study.headings))
    n_scenes = sum(len(v) for v in cache.values())
    return StudyTasks(tasks, params, n_scenes, sorted(warnings.items()))
