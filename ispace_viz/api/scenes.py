"""Scenes for the Python API: a loaded scene file that can be changed the way ``--set`` changes it.

:class:`SceneFile` is the loader's :class:`~ispace_viz.scene.LoadedScene` (the validated
:class:`~ispace_viz.core.world.Scene`, its warnings and raw TOML tables) plus what it needs to be
validated again after a change: :meth:`SceneFile.with_` sets values in the raw tables with
:func:`ispace_viz.scene.apply_values` — the ``--set`` machinery — and re-runs the loader's checks,
so a change in a notebook and the same ``--set`` on the command line give the same scene.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ispace_viz import scene as scene_files
from ispace_viz.scene import LoadedScene, SceneError

#: What the API's functions take as a scene: a loaded scene (or :class:`SceneFile`) or a file path.
SceneLike = LoadedScene | str | os.PathLike


@dataclass(frozen=True)
class SceneFile(LoadedScene):
    """A validated scene and the TOML tables it came from (``scene``, ``warnings``, ``raw``).

    Attributes:
        scene: the frozen :class:`~ispace_viz.core.world.Scene` the engine runs.
        warnings: the loader's warnings (also issued as Python :class:`UserWarning`).
        raw: the TOML tables, changes applied (``with_`` starts from these).
        base_dir: where a walker's relative ``trajectory`` file is found (the file's folder).
    """

    base_dir: str = "."

    @property
    def name(self) -> str:
        """The scene's name (its ``name`` key, else the file's stem)."""
        return self.scene.name

    @property
    def source(self) -> str:
        """The file the scene was read from (used in every error line)."""
        return self.scene.source

    def with_(self, *changes: Mapping[str, Any] | str) -> SceneFile:
        """A copy with scene values changed, validated like the file (the API's ``--set``).

        Args:
            *changes: each either a mapping ``{"TABLE.KEY": value}`` with Python values
                (``{"field.boundary_layer": 0.0, "obstacle.0.axes": [1.5, 0.4]}``) or a string
                exactly as ``--set`` takes it (``"controller.law='paper'"``, VALUE parsed as TOML).
                Applied in order; dotted keys create missing tables as ``--set`` does.

        Returns:
            A new :class:`SceneFile`; this one is unchanged.

        Raises:
            SceneError: a bad key or value, one line naming ``--set`` or the file and the key.
        """
        values: list[tuple[str, Any]] = []
        for change in changes:
            if isinstance(change, str):
                _, value = scene_files.parse_override(change)
                values.append((change.partition("=")[0], value))
            elif isinstance(change, Mapping):
                values.extend((str(k), v) for k, v in change.items())
            else:
                raise SceneError("--set", repr(change), "expected a mapping {'TABLE.KEY': value} or 'TABLE.KEY=VALUE'")
        data = scene_files.apply_values(self.raw, values)
        loaded = scene_files.parse_scene(data, self.source, self.name, self.base_dir)
        return _from_loaded(loaded, self.base_dir, warn=True)

    def to_toml(self) -> str:
        """The scene as a TOML file's text (:func:`ispace_viz.scene.scene_to_toml`)."""
        return scene_files.scene_to_toml(self.scene)


def _from_loaded(loaded: LoadedScene, base_dir: str | os.PathLike, warn: bool) -> SceneFile:
    if warn:
        for w in loaded.warnings:
            warnings.warn(w, UserWarning, stacklevel=3)
    return SceneFile(loaded.scene, loaded.warnings, loaded.raw, str(base_dir))


def load_scene(path: str | os.PathLike, *changes: Mapping[str, Any] | str) -> SceneFile:
    """Read and validate a scene file (TOML), optionally with changes (see :meth:`SceneFile.with_`).

    ``load_scene(path, "field.boundary_layer=0")`` is ``ispace-viz … --set field.boundary_layer=0``.

    Raises:
        SceneError: the file's first problem as one line ``file: key: message`` (all of them in its
            ``problems``).
    """
    loaded = scene_files.load_scene(path)
    out = _from_loaded(loaded, Path(path).parent, warn=not changes)
    return out.with_(*changes) if changes else out


def as_scene_file(scene: SceneLike) -> SceneFile:
    """A path or a :class:`~ispace_viz.scene.LoadedScene` as a :class:`SceneFile` (no warnings re-issued)."""
    if isinstance(scene, SceneFile):
        return scene
    if isinstance(scene, LoadedScene):
        return _from_loaded(scene, Path(scene.scene.source).parent, warn=False)
    if isinstance(scene, (str, os.PathLike)):
        return load_scene(scene)
    raise TypeError(f"expected a scene (ispace_viz.load_scene(...)) or a scene file path, got {type(scene).__name__}")
