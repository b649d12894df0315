"""Scene files in and out of the live sandbox (pure: no viser): an upload's text read as a scene,
the one line a refused file gets, and the current scene written back as TOML (Download)."""

from __future__ import annotations

from pathlib import Path

from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene, SceneError, loads_scene, scene_to_toml


def read_upload(text: str, source: str) -> LoadedScene:
    """A scene from uploaded TOML text (``source`` "upload:room.toml": the name defaults to the
    file's stem "room", as for files). Raises SceneError."""
    stem = Path(source.split(":", 1)[-1]).stem
    return loads_scene(text, source, default_name=stem or "upload")


def refusal(e: SceneError, keeping: str) -> str:
    """The Scene folder's line for a file that did not load (the current scene keeps running)."""
    return f"⚠ {e} — keeping '{keeping}'"


def scene_file(scene: Scene) -> tuple[str, str]:
    """(name, TOML text) of a scene, every slider and drag applied (the Download button)."""
    return scene.name, scene_to_toml(scene)
