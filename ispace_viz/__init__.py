"""ispace_viz: sliding-mode navigation in an Intelligent Space (Szabó, Korondi, Drăgan, Hashimoto).

Layers: :mod:`ispace_viz.core` (pure numeric maths: fields, controller, robot, runs),
:mod:`ispace_viz.learn` (range scans, PBG/VFB learning), :mod:`ispace_viz.app` (the viser sandbox),
:mod:`ispace_viz.cli` (the ``ispace-viz`` command); :mod:`ispace_viz.api` (the same runs, sweeps and
learning for notebooks) is also reachable from here::

    import ispace_viz as iv
    run = iv.run(iv.load_scene("scenes/two_ellipses_passage.toml"))
    run.plot()

Importing the package imports nothing else: each API name (:data:`API`) is imported from
:mod:`ispace_viz.api` when first used. ``iv.learn`` is the :mod:`ispace_viz.learn` subpackage, and
calling it is :func:`ispace_viz.api.learn` (``iv.learn(scene, starts=8)``): the import system binds a
subpackage to its parent's attribute of the same name, so the subpackage is made callable rather
than shadowed.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

__version__ = "0.1.0"

#: The names ``ispace_viz`` offers from :mod:`ispace_viz.api`, imported on first use.
API = ("load_scene", "run", "sweep", "SceneFile", "RunResult", "SweepResult", "LearnRun")


class _LearnPackage(types.ModuleType):
    """The type of :mod:`ispace_viz.learn` once imported: a package that is also the API's ``learn``."""

    def __call__(self, scene: Any, progress: Any = None, **settings: Any) -> Any:
        """:func:`ispace_viz.api.learn`: trace, fit and replay on a scene (see its docstring)."""
        from ispace_viz.api.learning import learn

        return learn(scene, progress, **settings)


class _Package(types.ModuleType):
    """The type of this package: its ``learn`` attribute is the callable :mod:`ispace_viz.learn`."""

    @property
    def learn(self) -> types.ModuleType:
        return sys.modules.get(f"{__name__}.learn") or importlib.import_module(f"{__name__}.learn")

    @learn.setter
    def learn(self, module: types.ModuleType) -> None:  # the import system binding the subpackage
        if not (isinstance(module, types.ModuleType) and module.__name__ == f"{__name__}.learn"):
            raise AttributeError(f"{__name__}.learn is the learn subpackage and cannot be replaced")
        module.__class__ = _LearnPackage


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str) -> Any:
    if name in API:
        return getattr(importlib.import_module(f"{__name__}.api"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *API, "learn"})
