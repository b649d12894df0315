"""Writing GUI values from the scene without their callbacks acting: one switch per GUI.

viser runs a handle's ``on_update`` callbacks synchronously when the server writes its
``.value``; a panel that writes the scene's values into its controls must not have those writes
act as user input.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any


class Mute:
    """``with mute():`` writes handle values whose :meth:`guard`-wrapped callbacks then do nothing
    (on this thread only; other threads' GUI events still act)."""

    def __init__(self) -> None:
        self._local = threading.local()

    @contextmanager
    def __call__(self) -> Iterator[None]:
        prev = getattr(self._local, "on", False)
        self._local.on = True
        try:
            yield
        finally:
            self._local.on = prev

    def guard(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        """``fn`` as a callback that does nothing while this thread is muted."""
        def cb(event: Any) -> None:
            if not getattr(self._local, "on", False):
                fn(event)
        return cb
