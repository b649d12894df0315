"""Where one sandbox session draws: the whole viser server (shared) or one browser (per-client).

Every module of the app that adds GUI elements or scene nodes takes a :class:`Target` and uses
only ``target.gui``, ``target.scene`` and ``target.atomic()`` (plus :meth:`Target.set_camera`,
:meth:`Target.send_file_download`), never the server's own APIs. ``ispace-viz serve`` (shared
mode) passes ``Target(server)``: every tab sees the one sandbox. ``--sessions per-client`` passes
``Target(server, client)`` for each browser: viser then keeps that session's handles local to
that one websocket connection (``client.gui`` / ``client.scene``), so nothing one student does
reaches another.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any

import viser


@dataclass(frozen=True, eq=False)
class Target:
    """One session's viser scope.

    Args:
        server: the running viser server.
        client: the one browser this session belongs to; None = every client of the server.
    """

    server: viser.ViserServer
    client: viser.ClientHandle | None = None

    @property
    def gui(self) -> viser.GuiApi:
        return self.server.gui if self.client is None else self.client.gui

    @property
    def scene(self) -> viser.SceneApi:
        return self.server.scene if self.client is None else self.client.scene

    def atomic(self) -> AbstractContextManager[None]:
        """Messages sent inside are applied by the browser(s) together (one batch)."""
        return self.server.atomic() if self.client is None else self.client.atomic()

    @property
    def shared(self) -> bool:
        return self.client is None

    def clients(self) -> list[viser.ClientHandle]:
        """The browsers this target draws for (now)."""
        if self.client is not None:
            return [self.client]
        return list(self.server.get_clients().values())

    def cameras(self) -> list[Any]:
        """Camera handles to move: the server's initial camera (for tabs opened later) and every
        open tab's camera (shared), or just this client's camera (per-client)."""
        if self.client is not None:
            return [self.client.camera]
        return [self.server.initial_camera] + [c.camera for c in self.server.get_clients().values()]

    def camera_pose(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(position, look_at) of the camera new views start from (to restore it later)."""
        cam = self.server.initial_camera if self.client is None else self.client.camera
        return tuple(float(v) for v in cam.position), tuple(float(v) for v in cam.look_at)

    def set_camera(self, position: Sequence[float], look_at: Sequence[float],
                   up: Sequence[float] = (0.0, 0.0, 1.0)) -> None:
        """Point the camera(s) of this target (see :meth:`cameras`)."""
        pos, look, upv = tuple(map(float, position)), tuple(map(float, look_at)), tuple(map(float, up))
        for cam in self.cameras():
            cam.position = pos
            cam.look_at = look
            if isinstance(cam, viser.CameraHandle):
                cam.up_direction = upv
            else:
                cam.up = upv

    def send_file_download(self, filename: str, content: bytes, event_client: viser.ClientHandle | None = None,
                           save_immediately: bool = False) -> None:
        """A download for the browser that asked (``event.client``), else for this target's browser(s)."""
        who = self.client or event_client
        (who if who is not None else self.server).send_file_download(filename, content,
                                                                     save_immediately=save_immediately)
