"""Writing GUI values from the scene without their callbacks acting: one mixin for the panels."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any


class MutedCallbacks:
    """``with self.muted():`` writes handle values whose ``_muted_cb``-wrapped callbacks then do
    nothing (on this thread only; other threads' GUI events still act). Set
    ``self._muted = threading.local()`` in ``__init__``."""

    _muted: threading.local

    @contextmanager
    def muted(self) -> Iterator[None]:
        """Write GUI values from the scene without their callbacks acting (this thread only)."""
        prev = getattr(self._muted, "on", False)
        self._muted.on = True
        try:
            yield
        finally:
            self._muted.on = prev

    def _muted_cb(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        def cb(event: Any) -> None:
            if not getattr(self._muted, "on", False):
                fn(event)
        return cb
