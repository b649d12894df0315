"""Encounter replay folders: an :class:`~ispace_viz.learn.encounter_replay.EncounterReplay` on disk.

A replay folder of ``kind = "encounter"`` (format :data:`ENCOUNTER_FORMAT`; the learner's folders of
:mod:`ispace_viz.learn.storage` have no ``kind`` and load as before) holds

- ``scene.toml`` — the scene the lanes ran in (a trial's walkers and robot start included);
- ``<mode>.npz`` — the robot's trajectory per predict mode (a core ``Trajectory``);
- ``walkers.npz`` — per mode ``<mode>_pos`` (T, W, 2), ``<mode>_heading`` (T, W), ``<mode>_zone``
  (T, W, 5: the zone the robot's field was given, centre x, y, a, b, angle) and ``<mode>_gap``
  (T, W), one row per trajectory row;
- ``summary.json`` — ``{"format", "kind": "encounter", "modes", "metrics", "info"}``.

Every problem on load is one :class:`~ispace_viz.learn.storage.ReplayLoadError` line naming the
folder and the file; nothing is changed by a failed load.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from ispace_viz.core.world import PREDICT_MODES
from ispace_viz.jsonout import dumps
from ispace_viz.learn.encounter_replay import EncounterLane, EncounterReplay
from ispace_viz.learn.storage import ReplayLoadError, load_trajectory
from ispace_viz.scene import SceneError, loads_scene, scene_to_toml

#: The version of the encounter folder (``summary.json``'s ``format``); a newer one is refused.
ENCOUNTER_FORMAT = 2
KIND = "encounter"
#: Per-mode arrays of walkers.npz and their shape after the row count T and walker count W.
WALKER_ARRAYS: dict[str, tuple[int, ...]] = {"pos": (2,), "heading": (), "zone": (5,), "gap": ()}


def folder_kind(directory: str | Path) -> str:
    """``"encounter"`` for an encounter folder, ``"learn"`` otherwise (also for an unreadable
    summary: the learner's loader then names the problem)."""
    try:
        summary = json.loads((Path(directory) / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return "learn"
    return KIND if isinstance(summary, dict) and summary.get("kind") == KIND else "learn"


def save_encounter(rep: EncounterReplay, directory: str | Path) -> None:
    """Write the folder (created if missing)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    (d / "scene.toml").write_text(scene_to_toml(rep.scene), encoding="utf-8")
    arrays = {}
    for mode, lane in rep.lanes.items():
        lane.trajectory.save(str(d / f"{mode}.npz"))
        for name in WALKER_ARRAYS:
            arrays[f"{mode}_{name}"] = np.asarray(getattr(lane, name), dtype=float)
    np.savez(d / "walkers.npz", **arrays)
    summary = {"format": ENCOUNTER_FORMAT, "kind": KIND, "modes": list(rep.lanes), "metrics": rep.metrics,
               "info": rep.info}
    (d / "summary.json").write_text(dumps(summary, indent=1) + "\n", encoding="utf-8")


def _fail(d: Path, name: str, msg: str) -> ReplayLoadError:
    return ReplayLoadError(f"{d}/{name}: {msg}")


def _summary(d: Path) -> tuple[list[str], dict, dict]:
    try:
        s = json.loads((d / "summary.json").read_text(encoding="utf-8"))
        fmt, modes, metrics, info = s["format"], s["modes"], s["metrics"], s.get("info", {})
    except FileNotFoundError:
        raise _fail(d, "summary.json", "missing") from None
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise _fail(d, "summary.json", f"corrupt ({e.__class__.__name__}: {e})") from None
    if not isinstance(fmt, int) or fmt > ENCOUNTER_FORMAT:
        raise _fail(d, "summary.json", f"format {fmt!r}: written by a newer ispace_viz (this one reads up to "
                    f"{ENCOUNTER_FORMAT})")
    if (not isinstance(modes, list) or not modes or len(set(modes)) != len(modes)
            or any(m not in PREDICT_MODES for m in modes)):
        raise _fail(d, "summary.json", f"modes must be distinct names of {', '.join(PREDICT_MODES)} (got {modes!r})")
    if not isinstance(metrics, dict) or not isinstance(info, dict):
        raise _fail(d, "summary.json", "metrics and info must be objects")
    return modes, metrics, info


def load_encounter(directory: str | Path) -> EncounterReplay:
    """Load a folder written by :func:`save_encounter`; raises ReplayLoadError (one line)."""
    d = Path(directory)
    if not d.is_dir():
        raise ReplayLoadError(f"{d}: not a folder")
    modes, metrics, info = _summary(d)
    try:
        scene = loads_scene((d / "scene.toml").read_text(encoding="utf-8"), str(d / "scene.toml")).scene
    except FileNotFoundError:
        raise _fail(d, "scene.toml", "missing") from None
    except (SceneError, UnicodeDecodeError, OSError) as e:
        raise _fail(d, "scene.toml", f"invalid scene ({e})") from None
    if metrics.get("scene") != scene.name:
        raise _fail(d, "summary.json", f"metrics are for scene {metrics.get('scene')!r}, scene.toml is {scene.name!r}")
    if not scene.walkers:
        raise _fail(d, "scene.toml", "no [[walker]]: not the scene of an encounter")
    W = len(scene.walkers)
    trajs = {m: load_trajectory(d, f"{m}.npz") for m in modes}
    r = scene.robot
    for m, tr in trajs.items():
        if not (np.isclose(tr.x[0], r.start[0]) and np.isclose(tr.y[0], r.start[1])):
            raise _fail(d, f"{m}.npz", f"starts at ({tr.x[0]:.3g}, {tr.y[0]:.3g}), not at the scene's start "
                        f"({r.start[0]:.3g}, {r.start[1]:.3g})")
        if len(tr) > 1 and not np.all(np.diff(tr.t) > 0):
            raise _fail(d, f"{m}.npz", "times do not increase")
    arrays = _walker_arrays(d)
    starts = np.array([w.start for w in scene.walkers], dtype=float)
    lanes = {}
    for m in modes:
        T = len(trajs[m])
        got = {}
        for name, tail in WALKER_ARRAYS.items():
            key = f"{m}_{name}"
            if key not in arrays:
                raise _fail(d, "walkers.npz", f"missing array {key!r}")
            a = arrays[key]
            if a.shape != (T, W, *tail):
                raise _fail(d, "walkers.npz", f"array {key!r} has shape {a.shape}, expected {(T, W, *tail)} "
                            f"({T} rows of {m}.npz, {W} walkers in scene.toml)")
            if not np.all(np.isfinite(a)):
                raise _fail(d, "walkers.npz", f"array {key!r} is not finite")
            got[name] = a
        if not np.allclose(got["pos"][0], starts):
            raise _fail(d, "walkers.npz", f"{m}_pos does not start at the walkers' starts of scene.toml")
        summary = metrics.get(m) if isinstance(metrics.get(m), dict) else {}
        lanes[m] = EncounterLane(m, trajs[m], np.asarray(trajs[m].t), got["pos"], got["heading"], got["zone"],
                                 got["gap"], summary)
    return EncounterReplay(scene, lanes, info)


def _walker_arrays(d: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(d / "walkers.npz", allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files}
    except FileNotFoundError:
        raise _fail(d, "walkers.npz", "missing") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise _fail(d, "walkers.npz", f"corrupt ({e.__class__.__name__}: {e})") from None
