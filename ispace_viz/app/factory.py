"""The sandbox app factory: a viser server with the live sandbox and the replay panel on it.

``ispace-viz serve``, the tests, the benchmarks and the screenshot scripts all build the app here.

(:mod:`ispace_viz.app.scenes_dir` finds the scenes folder without importing viser.)
"""

from __future__ import annotations

from pathlib import Path

import viser

from ispace_viz.app.lab import attach_lab
from ispace_viz.app.replay import attach_replay
from ispace_viz.app.sandbox import SandboxApp
from ispace_viz.app.scenes_dir import DEFAULT_SCENE, find_scenes_dir
from ispace_viz.scene import load_scene


def build_app(scene_path: str | Path | None = None, host: str = "127.0.0.1", port: int = 0,
              test_mode: bool = False, scenes_dir: Path | None = None, replay: bool = True,
              start_on_connect: bool | None = None, loop: bool | None = None) -> SandboxApp:
    """A ViserServer with a :class:`~ispace_viz.app.sandbox.SandboxApp` on it (loop not started).

    With ``replay`` the "Learn & replay" panel is attached as ``app.replay``
    (:class:`~ispace_viz.app.replay.ReplayController`); the lab folders (Map, Compare, Export)
    always, as ``app.lab`` (:class:`~ispace_viz.app.lab.Lab`). ``start_on_connect`` and ``loop``:
    see :class:`~ispace_viz.app.sandbox.SandboxApp` (both default to ``not test_mode``).

    Raises:
        SceneError: the scene file is invalid (before any server is started).
    """
    scenes = Path(scenes_dir) if scenes_dir is not None else find_scenes_dir()
    loaded = load_scene(scene_path if scene_path is not None else scenes / DEFAULT_SCENE)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        app = SandboxApp(server, loaded, scenes, test_mode=test_mode, start_on_connect=start_on_connect, loop=loop)
        if replay:
            app.replay = attach_replay(app)
        app.lab = attach_lab(app)
        return app
    except BaseException:
        server.stop()
        raise
