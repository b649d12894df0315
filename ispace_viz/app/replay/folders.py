"""Replay folders (no viser here).

A replay folder is the ``learn.storage.save_result`` format of the learner (``scene.toml``,
``teacher.npz``, ``pbg.npz``, ``vfb.npz``, ``models.npz``, ``summary.json``). ``learn.storage.load_result``
checks each file (present, readable, finite, consistent with the scene and the config, runs
starting at the scene's start); :func:`load_replay` adds what the shared Timeline relies on —
every run's times strictly increase. An encounter folder (``kind = "encounter"`` in its summary)
loads with ``learn.encounter_storage.load_encounter``. Every problem is one :class:`ReplayLoadError` line naming
the folder and the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ispace_viz.app.replay.data import RUNS
from ispace_viz.app.support.paths import replay_dir
from ispace_viz.learn.encounter_replay import EncounterReplay
from ispace_viz.learn.encounter_storage import KIND, folder_kind, load_encounter
from ispace_viz.learn.results import LearnResult
from ispace_viz.learn.storage import ReplayLoadError, load_result


def load_replay(directory: str | Path) -> LearnResult | EncounterReplay:
    """Load a replay folder — a learn result, or an encounter (``summary.json`` ``kind =
    "encounter"``, :mod:`ispace_viz.learn.encounter_storage`); raises :class:`ReplayLoadError`
    (one line) on any problem."""
    if not str(directory).strip():
        raise ReplayLoadError("replay folder: no folder given")
    d = replay_dir(directory)
    if folder_kind(d) == KIND:
        return load_encounter(d)
    result = load_result(d)
    check_timeline(result, d)
    return result


def check_timeline(result: Any, where: Path | str) -> None:
    """Each run's times must strictly increase (the Timeline interpolates between rows)."""
    for key, _ in RUNS:
        run = getattr(result, key)
        if run is None:  # learned with --models that leave PBG or VFB out
            models = ", ".join(getattr(getattr(result, "config", None), "models", ()))
            raise ReplayLoadError(f"{where}/{key}.npz: missing (the replay view shows PBG and VFB; this folder "
                                  f"was learned with --models {models})")
        t = np.asarray(run.t)
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ReplayLoadError(f"{where}/{key}.npz: times do not increase")
