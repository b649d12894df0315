"""What the room shows: the live sandbox, a replay or a compare — one state, one transition table.

viser gives a session one 3D view. The live sandbox owns it; a feature that shows something else
there (the replay's rooms, the compare's two rooms) is a *guest* that registers with the
:class:`Stage` and asks it for the room. Taking the room from the live sandbox (pause its loop,
hide its nodes, save the camera) and giving it back exactly as it was are written once, here:
:data:`TRANSITIONS`. One guest may replace another — the one showing leaves (its own nodes go)
and the live room stays taken — so the way back always restores the live room as it was before
the first guest came.

:class:`LiveRoom` is the live sandbox as the stage and the guests see it (the one protocol the
features use; :class:`~ispace_viz.app.live.sandbox.LiveSandbox` provides it).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from enum import StrEnum
from typing import Protocol

from ispace_viz.app.draw.target import Target
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene


class Show(StrEnum):
    """What the room shows."""

    LIVE = "live"
    REPLAY = "replay"
    COMPARE = "compare"


class Move(StrEnum):
    """What the stage does on a transition."""

    TAKE = "take"  # pause the live loop, hide the live room, save the camera
    SWAP = "swap"  # the guest showing leaves; the live room stays taken
    RESTORE = "restore"  # the guest showing leaves; the live room comes back as it was


#: (showing, asked for) → the move. A pair not here is no transition (asking for what shows).
TRANSITIONS: dict[tuple[Show, Show], Move] = {
    (Show.LIVE, Show.REPLAY): Move.TAKE,
    (Show.LIVE, Show.COMPARE): Move.TAKE,
    (Show.REPLAY, Show.COMPARE): Move.SWAP,
    (Show.COMPARE, Show.REPLAY): Move.SWAP,
    (Show.REPLAY, Show.LIVE): Move.RESTORE,
    (Show.COMPARE, Show.LIVE): Move.RESTORE,
}


class LiveRoom(Protocol):
    """The live sandbox as the stage and the features (replay, lab) see it."""

    target: Target
    time_scale: float

    @property
    def scene(self) -> Scene: ...
    @property
    def loaded(self) -> LoadedScene: ...
    @property
    def playing(self) -> bool: ...
    @property
    def loop(self) -> bool: ...
    def pause(self) -> None: ...
    def resume(self) -> None: ...
    def set_live_visible(self, visible: bool) -> None: ...
    def update_scene(self, change: Callable[[Scene], Scene], restart: bool = False, source: str = "gui") -> bool: ...


class Guest(Protocol):
    """A feature that shows something in the room instead of the live sandbox."""

    def leave(self) -> None:
        """Remove what it shows (another guest takes the room, or the live room comes back)."""

    def reframe(self) -> None:
        """The live room changed size under it (a scene load framed the camera): frame yours again."""


class Stage:
    """Who has the room of one session (thread-safe: GUI callbacks and workers ask at once).

    Args:
        live: the live sandbox, which has the room when no guest does.
    """

    def __init__(self, live: LiveRoom) -> None:
        self.live = live
        self.target = live.target
        self.showing = Show.LIVE
        self._guests: dict[Show, Guest] = {}
        self._live_was_playing = False
        self._saved_camera: tuple | None = None
        self._live_room = live.scene.room
        self._lock = threading.RLock()  # a guest's leave() is called under it: guests never hold theirs here

    def register(self, show: Show, guest: Guest) -> None:
        """Add the guest that shows ``show``; a second one for the same show is refused."""
        if show is Show.LIVE or show in self._guests:
            raise ValueError(f"the stage already has a {show.value!r} show")
        self._guests[show] = guest

    def show(self, show: Show) -> None:
        """Give the room to the guest of ``show`` (nothing happens if it has it)."""
        with self._lock:
            if show is not self.showing:
                self._move(show)

    def back(self, show: Show) -> bool:
        """The guest of ``show`` gives the room back to the live sandbox; False if it did not have it."""
        with self._lock:
            if show is not self.showing or show is Show.LIVE:
                return False
            self._move(Show.LIVE)
            return True

    def _move(self, to: Show) -> None:
        move = TRANSITIONS[(self.showing, to)]
        if move is Move.TAKE:
            self._live_was_playing = bool(self.live.playing)
            self.live.pause()
            self.live.set_live_visible(False)
            self._saved_camera = self.target.camera_pose()
        else:
            self._guests[self.showing].leave()
        if move is Move.RESTORE:
            self.live.set_live_visible(True)
            if self._saved_camera is not None:
                pos, look = self._saved_camera
                self.target.set_camera(pos, look)
            if self._live_was_playing:
                self.live.resume()
        self.showing = to

    def on_new_scene(self, scene: Scene) -> None:
        """Another scene was loaded: the guest showing (a compare or replay of the old one) leaves
        and the live room shows, framed as the load framed it (the old camera is not restored)."""
        with self._lock:
            self._live_room = scene.room
            if self.showing is not Show.LIVE:
                self._saved_camera = None
                self._move(Show.LIVE)

    def on_live_scene(self, scene: Scene) -> None:
        """Scene listener: while a guest shows, the live room stays hidden (a scene load rebuilds
        its nodes); a new room size (the load framed it) is the camera to come back to, and the
        guest frames its own again."""
        with self._lock:
            if self.showing is not Show.LIVE:
                self.live.set_live_visible(False)
                if scene.room != self._live_room:
                    self._saved_camera = self.target.camera_pose()
                    self._guests[self.showing].reframe()
            self._live_room = scene.room
