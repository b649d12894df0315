"""Learning runs shared by the learn tests (each scene/teacher is learned once per session)."""

from __future__ import annotations

import pytest

from ispace_viz.learn.pipeline import LearnConfig, learn_scene
from ispace_viz.scene import load_scene
from tests.conftest import scene_path

_CACHE: dict = {}
#: progress(fraction, message) calls seen by each cached run.
PROGRESS: dict = {}


def learned(scene_name: str, teacher: str = "sliding", **kw):
    """learn_scene on a shipped scene with the default config (plus kw), cached."""
    key = (scene_name, teacher, tuple(sorted(kw.items())))
    if key not in _CACHE:
        scene = load_scene(scene_path(scene_name)).scene
        seen = PROGRESS.setdefault((scene_name, teacher), [])
        _CACHE[key] = learn_scene(scene, LearnConfig(teacher=teacher, **kw), progress=lambda f, m: seen.append((f, m)))
    return _CACHE[key]


@pytest.fixture(scope="session")
def fig9():
    return learned("paper_fig9")
