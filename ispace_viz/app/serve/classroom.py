"""Classroom mode (``ispace-viz serve --sessions per-client``): one sandbox per browser.

:class:`Classroom` listens to viser's client connect / disconnect events. Each browser that
connects (viser counts it after its first camera message) gets its own
:class:`~ispace_viz.app.session.Session` — own simulation, live loop (ticked on the one thread
all sessions share, :data:`~ispace_viz.app.support.loops.LIVE_TICKER`), GUI, 3D view,
Learn & replay panel and lab folders (Map, Compare, Export) — built on that client's
``client.gui`` / ``client.scene`` (a :class:`~ispace_viz.app.draw.target.Target` with the client),
so nothing one student does reaches another. When the browser leaves, its session's threads
are stopped and joined and every reference to it is dropped (its handles go with its connection).

A browser over ``max_clients`` gets one line in its GUI panel saying the sandbox is full and
nothing else; the others are unaffected.

Shared between the sessions, because it is free and safe: the loaded scene (frozen
dataclasses; each session changes its own copy with ``dataclasses.replace``), the field cache
(:mod:`ispace_viz.app.live.field_cache`: read-only arrays), viser's callback thread pool and event
loop, and the process's numpy/BLAS threads.
"""

from __future__ import annotations

import logging
import threading
import warnings
from collections.abc import Callable
from pathlib import Path

import viser

from ispace_viz.app.draw.camera import frame_camera
from ispace_viz.app.draw.target import Target
from ispace_viz.app.live.field_cache import SHARED, FieldCache
from ispace_viz.app.session import Session
from ispace_viz.app.support.memory import release_freed_memory
from ispace_viz.app.support.paths import DEFAULT_MAX_CLIENTS
from ispace_viz.scene import LoadedScene

log = logging.getLogger(__name__)


def full_message(limit: int) -> str:
    """The one line a browser over the limit sees."""
    return (f"**The sandbox is full:** {limit} browsers already have their own sandbox on this server "
            "(`--max-clients`). Reload this page when one of them has closed.")


class Classroom:
    """One sandbox per connected browser on one viser server.

    Args:
        server: the running viser server (not used for drawing: every session draws on its client).
        loaded: the scene every new session starts with.
        scenes_dir: folder of the scene dropdown.
        max_clients: sessions at most; the next browser is told the sandbox is full.
        test_mode: sessions start paused, no shadows.
        paused: sessions start paused (``serve --paused``).
        replay: each session has the Learn & replay feature.
        on_session: called with each new session before its loop starts (e.g. open a replay).
        notify: called with one line when a session starts or ends, or a browser is turned away.
        cache: the field cache the sessions share.
    """

    def __init__(self, server: viser.ViserServer, loaded: LoadedScene, scenes_dir: Path,
                 max_clients: int = DEFAULT_MAX_CLIENTS, test_mode: bool = False, paused: bool = False,
                 replay: bool = True, on_session: Callable[[Session], None] | None = None,
                 notify: Callable[[str], None] | None = None, cache: FieldCache = SHARED) -> None:
        if max_clients < 1:
            raise ValueError(f"max_clients must be at least 1 (got {max_clients})")
        self.server = server
        self.loaded = loaded
        self.scenes_dir = Path(scenes_dir)
        self.max_clients = int(max_clients)
        self.test_mode = test_mode
        self.paused = paused
        self.replay = replay
        self.on_session = on_session
        self.notify = notify or (lambda line: None)
        self.cache = cache
        # Guards _sessions, _building, _gone, _turned_away, _closed and the counters.
        self._lock = threading.RLock()  # wait_for's condition may read .count under it
        self._changed = threading.Condition(self._lock)
        self._sessions: dict[int, Session] = {}
        self._building: set[int] = set()  # a session is being built for these clients
        self._gone: set[int] = set()  # left before their connect callback ran
        self._turned_away: set[int] = set()
        self._closed = False
        self.started = 0
        self.ended = 0
        self.refused = 0
        # The last pose push of a session may race its browser's disconnect; viser then warns
        # once per closed connection. That write is expected here (the session stops right after).
        warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection")
        # The camera a page opens with (each session frames its own room again once it is built).
        frame_camera(Target(server), loaded.scene)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)

    # ---- what tests, benchmarks and serve read -------------------------------------------------
    @property
    def sessions(self) -> dict[int, Session]:
        """client id → that browser's sandbox (a copy)."""
        with self._lock:
            return dict(self._sessions)

    def session(self, client_id: int) -> Session | None:
        with self._lock:
            return self._sessions.get(client_id)

    def wait_for(self, condition: Callable[[Classroom], bool], timeout: float = 10.0) -> bool:
        """Block until ``condition(self)`` holds (re-checked whenever a session starts or ends)."""
        with self._changed:
            return self._changed.wait_for(lambda: condition(self), timeout)

    @property
    def count(self) -> int:
        with self._lock:
            return len(self._sessions)

    def stop(self) -> None:
        """Stop every session (before the server stops); browsers connecting later get none."""
        with self._lock:
            self._closed = True
            sessions, self._sessions = list(self._sessions.values()), {}
        for app in sessions:
            app.stop()

    # ---- viser callbacks (run in viser's thread pool) ------------------------------------------
    def _connect(self, client: viser.ClientHandle) -> None:
        cid = client.client_id
        with self._lock:
            if cid in self._gone or self._closed:
                self._gone.discard(cid)
                return
            full = len(self._sessions) + len(self._building) >= self.max_clients
            if full:
                self._turned_away.add(cid)
                self.refused += 1
            else:
                self._building.add(cid)
        if full:
            client.gui.add_markdown(full_message(self.max_clients))
            self.notify(f"browser {cid} turned away: the sandbox is full ({self.max_clients} sessions)")
            return
        app = None
        try:
            # Saved replays are files on the server: each browser starts with its own folder.
            app = Session(Target(self.server, client), self.loaded, self.scenes_dir, test_mode=self.test_mode,
                          cache=self.cache, replay=self.replay, replay_folder=f"replays/session-{cid}")
            if self.paused:
                app.live.pause()
            if self.on_session is not None:
                self.on_session(app)
        except Exception:
            log.exception("could not build the sandbox of browser %s", cid)
            if app is not None:
                app.stop()
            app = None
        if app is not None:
            app.start()  # before it is published: a disconnect from now on finds it started
        with self._changed:
            self._building.discard(cid)
            keep = app is not None and cid not in self._gone and not self._closed
            self._gone.discard(cid)
            if keep:
                self._sessions[cid] = app
                self.started += 1
                n = len(self._sessions)
            self._changed.notify_all()
        if not keep:
            if app is not None:  # the browser left while its sandbox was being built
                app.stop()
                del app
                release_freed_memory()
            return
        self.notify(f"session {cid} started ({n} of {self.max_clients})")

    def _disconnect(self, client: viser.ClientHandle) -> None:
        cid = client.client_id
        with self._changed:
            app = self._sessions.pop(cid, None)
            if app is None:
                if cid in self._turned_away:
                    self._turned_away.discard(cid)
                else:  # its connect callback has not finished (or not started): it drops the session
                    self._gone.add(cid)
                self._changed.notify_all()
                return
        app.stop()
        del app  # nothing of the session outlives this call (the tests check with weak references)
        release_freed_memory()  # glibc would keep its freed memory in the pool threads' arenas
        with self._changed:
            self.ended += 1
            n = len(self._sessions)
            self._changed.notify_all()
        self.notify(f"session {cid} ended ({n} of {self.max_clients})")
