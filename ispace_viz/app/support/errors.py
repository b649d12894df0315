"""Log each distinct error of a loop once, not once per tick.

A loop that keeps meeting the same fault (every tick, every frame) would otherwise write the
same traceback thousands of times a minute. :class:`ErrorOnce` logs the traceback of an error
the first time its kind is seen — kind = exception type, message and the line that raised it —
and only counts the repeats; :meth:`ErrorOnce.summary` says how often each was seen.
"""

from __future__ import annotations

import logging
import threading
import traceback

#: Distinct errors remembered (older kinds are forgotten first, then logged again if they recur).
MAX_KINDS = 64


def error_kind(e: BaseException) -> tuple[str, str, str]:
    """(type name, message, 'file:line' of the innermost frame) of an exception."""
    tb = traceback.extract_tb(e.__traceback__) if e.__traceback__ is not None else []
    where = f"{tb[-1].filename}:{tb[-1].lineno}" if tb else "?"
    return type(e).__name__, str(e)[:300], where


def one_line(e: BaseException) -> str:
    """``"ZeroDivisionError: float division by zero"`` (the message shown in the GUI)."""
    return f"{type(e).__name__}: {e}"


class ErrorOnce:
    """Per-kind deduplicating error log (thread-safe)."""

    def __init__(self, logger: logging.Logger, what: str) -> None:
        self.logger = logger
        self.what = what
        self.counts: dict[tuple[str, str, str], int] = {}
        self._lock = threading.Lock()

    def report(self, e: BaseException) -> bool:
        """Count the error; log its traceback if this kind is new. True if it was logged now."""
        kind = error_kind(e)
        with self._lock:
            seen = kind in self.counts
            self.counts[kind] = self.counts.pop(kind, 0) + 1
            while len(self.counts) > MAX_KINDS:
                self.counts.pop(next(iter(self.counts)))
        if not seen:
            self.logger.error("%s: %s (further occurrences are counted, not logged)", self.what, one_line(e),
                              exc_info=(type(e), e, e.__traceback__))
        return not seen

    def summary(self) -> str:
        with self._lock:
            return "; ".join(f"{t}: {m} at {w} ×{n}" for (t, m, w), n in self.counts.items())
