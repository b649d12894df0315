"""Shared fixtures: the repository's scene files."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


def scene_path(name: str) -> Path:
    return ROOT / "scenes" / f"{name}.toml"
