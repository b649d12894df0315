"""Serving sessions: a viser server with one sandbox session on it, or one per browser.

``ispace-viz serve``, the tests, the benchmarks and the screenshot scripts all build them here:
:func:`build_app` (one :class:`~ispace_viz.app.session.Session` every tab shares) or
:func:`build_classroom` (one per browser).

(:mod:`ispace_viz.app.support.paths` finds the scenes folder without importing viser.)
"""

from __future__ import annotations

from pathlib import Path

import viser

from ispace_viz.app.serve.classroom import DEFAULT_MAX_CLIENTS, Classroom
from ispace_viz.app.session import Session
from ispace_viz.app.support.paths import DEFAULT_SCENE, find_scenes_dir
from ispace_viz.scene import load_scene


def build_app(scene_path: str | Path | None = None, host: str = "127.0.0.1", port: int = 0,
              test_mode: bool = False, scenes_dir: Path | None = None, replay: bool = True,
              start_on_connect: bool | None = None, loop: bool | None = None) -> Session:
    """A ViserServer with a :class:`~ispace_viz.app.session.Session` on it (loop not started).

    With ``replay`` the session has the "Learn & replay" feature (``session.replay``); the lab
    folders (Map, Compare, Export) always (``session.lab``). ``start_on_connect`` and ``loop``: see
    :class:`~ispace_viz.app.live.sandbox.LiveSandbox` (both default to ``not test_mode``).

    Raises:
        SceneError: the scene file is invalid (before any server is started).
    """
    scenes = Path(scenes_dir) if scenes_dir is not None else find_scenes_dir()
    loaded = load_scene(scene_path if scene_path is not None else scenes / DEFAULT_SCENE)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        return Session(server, loaded, scenes, test_mode=test_mode, start_on_connect=start_on_connect, loop=loop,
                       replay=replay)
    except BaseException:
        server.stop()
        raise


def build_classroom(scene_path: str | Path | None = None, host: str = "127.0.0.1", port: int = 0,
                    test_mode: bool = False, scenes_dir: Path | None = None,
                    max_clients: int = DEFAULT_MAX_CLIENTS, **kwargs) -> Classroom:
    """A ViserServer on which every browser that connects gets its own sandbox
    (:class:`~ispace_viz.app.serve.classroom.Classroom`; ``kwargs`` go to it). ``.server`` is the server.

    Raises:
        SceneError: the scene file is invalid (before any server is started).
    """
    scenes = Path(scenes_dir) if scenes_dir is not None else find_scenes_dir()
    loaded = load_scene(scene_path if scene_path is not None else scenes / DEFAULT_SCENE)
    if max_clients < 1:
        raise ValueError(f"max_clients must be at least 1 (got {max_clients})")
    server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        return Classroom(server, loaded, scenes, max_clients=max_clients, test_mode=test_mode, **kwargs)
    except BaseException:
        server.stop()
        raise
