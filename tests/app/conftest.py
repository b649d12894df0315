"""Fixtures for the sandbox tests: a real session (build_app) on a real ViserServer (port 0), paused."""

from __future__ import annotations

import pytest

from ispace_viz.app.serve.factory import build_app
from tests.conftest import ROOT, scene_path


def make_app(name: str = "two_ellipses_passage"):
    return build_app(scene_path(name), port=0, test_mode=True, scenes_dir=ROOT / "scenes")


@pytest.fixture
def app():
    a = make_app()
    yield a
    a.stop()
    a.server.stop()
