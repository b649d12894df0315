"""Saving a :class:`~ispace_viz.learn.results.LearnResult` to a folder and loading it back.

The folder (a contract with the replay GUI): ``scene.toml`` (``scene_to_toml``), ``teacher.npz``
and one ``<model>.npz`` per selected model (core Trajectories; ``pbg.npz``, ``vfb.npz`` with the
default models, ``pbg-shared.npz`` when selected), ``models.npz`` (fitted parameters and sizes,
keys prefixed ``pbg_``, ``pbg_shared_``, ``vfb_``; start poses and the train/test split) and
``summary.json`` (metrics, config — whose ``models`` lists the selection — and timings). Every
problem on load is one :class:`ReplayLoadError` line naming the folder and the file.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from ispace_viz.core.run.sim import Trajectory
from ispace_viz.jsonout import dumps
from ispace_viz.learn.models import MODEL_CLASSES, array_prefix
from ispace_viz.learn.results import LearnResult, config_dict, config_from_dict
from ispace_viz.scene import SceneError, loads_scene, scene_to_toml

#: The files every folder has (plus one ``<model>.npz`` per selected model, :func:`files`).
COMMON_FILES = ("scene.toml", "teacher.npz", "models.npz", "summary.json")
FORMAT_VERSION = 1


class ReplayLoadError(ValueError):
    """A saved learning folder cannot be loaded: ``<folder>/<file>: <message>``."""


def files(models) -> tuple[str, ...]:
    """Every file of a folder learned with these model kinds."""
    return (*COMMON_FILES[:2], *(f"{k}.npz" for k in models), *COMMON_FILES[2:])


def save_result(result: LearnResult, directory: str | Path) -> None:
    """Write the files of the folder (created if missing)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    (d / "scene.toml").write_text(scene_to_toml(result.scene), encoding="utf-8")
    result.teacher.save(str(d / "teacher.npz"))
    arrays = {}
    for kind in result.config.models:
        result.replays[kind].save(str(d / f"{kind}.npz"))
        arrays.update(result.models[kind].to_arrays(array_prefix(kind)))
    arrays.update({"starts": np.asarray(result.starts, dtype=float),
                   "train_runs": np.asarray(result.train_runs, dtype=int),
                   "test_runs": np.asarray(result.test_runs, dtype=int)})
    np.savez(d / "models.npz", **arrays)
    summary = {"format": FORMAT_VERSION, "metrics": result.metrics, "config": config_dict(result.config),
               "timings": result.timings}
    (d / "summary.json").write_text(dumps(summary, indent=1) + "\n", encoding="utf-8")


def _fail(d: Path, name: str, msg: str) -> ReplayLoadError:
    return ReplayLoadError(f"{d}/{name}: {msg}")


def load_trajectory(d: Path, name: str) -> Trajectory:
    """A trajectory file of a folder, checked (present, readable, columns of equal length, finite)."""
    try:
        tr = Trajectory.load(str(d / name))
    except FileNotFoundError:
        raise _fail(d, name, "missing") from None
    except KeyError as e:
        raise _fail(d, name, f"not a trajectory record (no {e.args[0]!r} array)") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise _fail(d, name, f"corrupt ({e.__class__.__name__}: {e})") from None
    n = len(tr)
    for k, v in tr.as_dict().items():
        if v.shape != (n,):
            raise _fail(d, name, f"array {k!r} has shape {v.shape}, expected ({n},)")
        if not np.all(np.isfinite(v)):
            raise _fail(d, name, f"array {k!r} is not finite")
    if n < 1:
        raise _fail(d, name, "empty trajectory")
    return tr


def load_result(directory: str | Path) -> LearnResult:
    """Load a folder written by :func:`save_result`; raises :class:`ReplayLoadError` naming the
    folder and the file."""
    d = Path(directory)
    if not d.is_dir():
        raise ReplayLoadError(f"{d}: not a folder")
    for name in COMMON_FILES:
        if not (d / name).is_file():
            raise _fail(d, name, "missing")
    try:
        scene = loads_scene((d / "scene.toml").read_text(encoding="utf-8"), str(d / "scene.toml")).scene
    except (SceneError, UnicodeDecodeError) as e:
        raise _fail(d, "scene.toml", f"invalid scene ({e})") from None
    try:
        summary = json.loads((d / "summary.json").read_text(encoding="utf-8"))
        metrics, config_raw = summary["metrics"], summary["config"]
        timings = summary.get("timings", {})
        if not isinstance(metrics, dict) or not isinstance(config_raw, dict):
            raise TypeError("metrics and config must be objects")
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError) as e:
        raise _fail(d, "summary.json", f"corrupt ({e.__class__.__name__}: {e})") from None
    try:
        cfg = config_from_dict(config_raw)
    except (TypeError, ValueError) as e:
        raise _fail(d, "summary.json", f"invalid config ({e})") from None
    if metrics.get("scene") != scene.name:
        raise _fail(d, "summary.json", f"metrics are for scene {metrics.get('scene')!r}, scene.toml is {scene.name!r}")
    try:
        with np.load(d / "models.npz", allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise _fail(d, "models.npz", f"corrupt ({e.__class__.__name__}: {e})") from None
    try:
        models = {k: MODEL_CLASSES[k].from_arrays(arrays, array_prefix(k)) for k in cfg.models}
        starts = np.asarray(arrays["starts"], dtype=float)
        train_runs, test_runs = np.asarray(arrays["train_runs"], int), np.asarray(arrays["test_runs"], int)
    except KeyError as e:
        raise _fail(d, "models.npz", f"missing array {e.args[0]!r}") from None
    except ValueError as e:
        raise _fail(d, "models.npz", str(e)) from None
    for m in models.values():
        if (m.Z, m.J) != (cfg.Z, cfg.J) or not np.isclose(m.r_max, cfg.r_max):
            raise _fail(d, "models.npz", f"{m.kind} sizes Z={m.Z}, J={m.J}, r_max={m.r_max:g} do not match "
                        f"summary.json (Z={cfg.Z}, J={cfg.J}, r_max={cfg.r_max:g})")
    if starts.ndim != 2 or starts.shape[1] != 3 or len(starts) != cfg.starts:
        raise _fail(d, "models.npz", f"starts has shape {starts.shape}, expected ({cfg.starts}, 3)")
    trajs = {name: load_trajectory(d, f"{name}.npz") for name in ("teacher", *cfg.models)}
    r = scene.robot
    for name, tr in trajs.items():
        if not (np.isclose(tr.x[0], r.start[0]) and np.isclose(tr.y[0], r.start[1])):
            raise _fail(d, f"{name}.npz", f"starts at ({tr.x[0]:.3g}, {tr.y[0]:.3g}), not at the scene's start "
                        f"({r.start[0]:.3g}, {r.start[1]:.3g})")
    return LearnResult(scene=scene, config=cfg, teacher=trajs["teacher"],
                       replays={k: trajs[k] for k in cfg.models}, metrics=metrics, timings=timings, models=models,
                       starts=starts, train_runs=train_runs, test_runs=test_runs)
