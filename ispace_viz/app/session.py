"""One sandbox session: the live sandbox and the features that share its room, built in one place.

A :class:`Session` is what ``ispace-viz serve`` runs (one for every tab, or one per browser in
a classroom): the live sandbox (:class:`~ispace_viz.app.live.sandbox.LiveSandbox`), the stage
that decides what its room shows (:class:`~ispace_viz.app.stage.Stage`), the Learn & replay
feature (:class:`~ispace_viz.app.replay.controller.ReplayController`) and the lab bench
(:class:`~ispace_viz.app.lab.bench.Lab`). Each is a typed field, built here and wired here —
which scene listeners run, what each feature is handed — and nothing is attached later.
"""

from __future__ import annotations

from pathlib import Path

import viser

from ispace_viz.app.draw.icons import read_icons_once
from ispace_viz.app.draw.target import Target
from ispace_viz.app.lab.bench import Lab
from ispace_viz.app.live.field_cache import SHARED, FieldCache
from ispace_viz.app.live.sandbox import LiveSandbox
from ispace_viz.app.replay.controller import ReplayController
from ispace_viz.app.stage import Stage
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene


class Session:
    """One sandbox on a viser target (the whole server, or one browser).

    Args:
        target: where the session draws: a viser server (shared by every tab) or a
            :class:`~ispace_viz.app.draw.target.Target` with one client.
        loaded: the scene to start with.
        scenes_dir: folder whose ``*.toml`` files fill the scene dropdown.
        test_mode, start_on_connect, loop, cache: see :class:`~ispace_viz.app.live.sandbox.LiveSandbox`.
        replay: with the Learn & replay feature.
        replay_folder: the folder the replay panel saves to and loads from at first.

    Attributes:
        live: the live sandbox.
        stage: what the room shows (live, replay or compare).
        replay: the Learn & replay feature, or None (``replay=False``).
        lab: the lab bench (Map, Compare, Export).
    """

    live: LiveSandbox
    stage: Stage
    replay: ReplayController | None
    lab: Lab

    def __init__(self, target: Target | viser.ViserServer, loaded: LoadedScene, scenes_dir: Path,
                 test_mode: bool = False, start_on_connect: bool | None = None, loop: bool | None = None,
                 cache: FieldCache = SHARED, replay: bool = True, replay_folder: str | None = None) -> None:
        read_icons_once()  # one archive read for every button's icon (viser opens it per icon)
        self.live = LiveSandbox(target, loaded, scenes_dir, test_mode=test_mode, start_on_connect=start_on_connect,
                                loop=loop, cache=cache)
        self.stage = Stage(self.live)
        tabs = self.live.tabs
        with tabs.learn:
            self.replay = ReplayController(self.live, self.stage) if replay else None
        if self.replay is not None and replay_folder is not None:
            self.replay.path_text.value = replay_folder
        with tabs.lab:
            self.lab = Lab(self.live, self.stage, self.live.panels.gate, self.live.state.record, self.live.walkers.make)
        self.live.new_scene_listeners.append(self.on_new_scene)
        # After every scene change, in this order: the stage keeps a guest's room, the replay
        # checks staleness, the map marks itself stale.
        self.live.scene_listeners.append(self.stage.on_live_scene)
        if self.replay is not None:
            self.live.scene_listeners.append(self.replay.on_scene_changed)
        self.live.scene_listeners.append(self.lab.map.on_scene_changed)

    def on_new_scene(self, scene: Scene) -> None:
        """What another scene invalidates, all of it here (the live sandbox has already rebuilt its
        own room, folders and gizmos from the new scene; the Obstacles folder lists its zones):

        * the stage: a compare or replay showing leaves, the live room shows the new scene;
        * the Map: its cells, colour bar and any sweep running are of the old scene — removed,
          cancelled; the status names the new scene (Export's Download map then has nothing to give
          rather than the old scene's file);
        * the Compare: the A:/B: lines and B's value belong to the old scene — cleared, B's default
          for the new one;
        * the replay keeps its runs (they can still be shown and saved) but is marked as recorded
          on another scene, without drawing the new scene's zones into the old rooms.
        """
        self.stage.on_new_scene(scene)
        self.lab.map.forget(scene)
        self.lab.compare.forget(scene)
        if self.replay is not None:
            self.replay.on_scene_changed(scene)

    @property
    def target(self) -> Target:
        return self.live.target

    @property
    def server(self) -> viser.ViserServer:
        """The viser server (its port; stop it after :meth:`stop`)."""
        return self.live.server

    def start(self) -> None:
        """Start the live loop (idempotent)."""
        self.live.start()

    def stop(self) -> None:
        """End the session's threads — map and compare workers, replay playback and Learn, the live
        loop, the observation phase, the layer worker — all joined (the server keeps running)."""
        self.lab.stop()
        if self.replay is not None:
            self.replay.stop()
        self.live.stop()
