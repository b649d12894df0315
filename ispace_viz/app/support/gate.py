"""The one gate for values entering from the browser: range, type and finiteness, checked once.

viser hands the server whatever a client sends for a control (a number typed into a slider's
box is not held to the slider's range, and a hostile client may send any JSON value), so every
GUI callback that takes ``handle.value`` passes it through here first:

* a number outside the control's range is **clamped** to the range (the control is written
  back, so it shows the value used) with a one-line note;
* anything that is not a finite number (NaN, ±inf, text, a bool, None) is **refused** with a
  one-line note, and the control is put back to the value in use;
* a choice not among a dropdown's options, and a non-bool checkbox value, are refused.

:func:`number`, :func:`choice` and :func:`flag` are pure (tested without a server);
:func:`admit` applies a verdict to a GUI handle.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Verdict:
    """What the gate made of one value.

    Attributes:
        value: the value to use (a float, int, str or bool), or None when refused.
        note: "" when used as sent; otherwise one line saying what was clamped or refused.
    """

    value: Any
    note: str = ""

    @property
    def refused(self) -> bool:
        return self.value is None


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def number(label: str, raw: Any, lo: float, hi: float, integer: bool = False) -> Verdict:
    """A number for a control with range [lo, hi] (an int control rounds to the nearest int).

    Numeric text ("0.5") is accepted as its number; bools, None, NaN and ±inf are refused.
    """
    if isinstance(raw, bool) or raw is None:
        return Verdict(None, f"{label}: {raw!r} is not a number — ignored")
    try:
        v = float(raw.strip()) if isinstance(raw, str) else float(raw)
    except (TypeError, ValueError, OverflowError):
        return Verdict(None, f"{label}: {str(raw)[:40]!r} is not a number — ignored")
    if not math.isfinite(v):
        return Verdict(None, f"{label}: {raw!r} is not a finite number — ignored")
    used = min(max(v, lo), hi)
    if integer:
        used = int(round(used))
    if used != v:
        if v < lo or v > hi:
            return Verdict(used, f"{label}: {_fmt(v)} is outside {_fmt(lo)}–{_fmt(hi)}; used {_fmt(used)}")
        return Verdict(used, "")  # an int control rounded a fractional value: not worth a note
    return Verdict(used)


def choice(label: str, raw: Any, options: Sequence[str]) -> Verdict:
    """One of a dropdown's options (anything else is refused)."""
    if isinstance(raw, str) and raw in options:
        return Verdict(raw)
    return Verdict(None, f"{label}: {str(raw)[:40]!r} is not one of the choices — ignored")


def flag(label: str, raw: Any) -> Verdict:
    """A checkbox value: a real bool only."""
    if isinstance(raw, bool):
        return Verdict(raw)
    return Verdict(None, f"{label}: {str(raw)[:40]!r} is not on/off — ignored")


#: Largest scene file an upload may carry, bytes (shipped scenes are 1–3 kB).
MAX_UPLOAD_BYTES = 1024 * 1024


def _size(n: int) -> str:
    return f"{n / 2**20:.1f} MB" if n >= 10 * 2**20 else f"{int(-(-n // 1024))} kB"


def upload_size(name: str, size_bytes: Any, limit: int = MAX_UPLOAD_BYTES) -> Verdict:
    """An upload's declared or received size: refused (one line) above ``limit``."""
    if isinstance(size_bytes, bool) or not isinstance(size_bytes, int) or size_bytes < 0:
        return Verdict(None, f"{str(name)[:60]}: the upload has no valid size — ignored")
    if size_bytes > limit:
        return Verdict(None, f"{str(name)[:60]} is {_size(size_bytes)}; a scene file may be at most "
                             f"{_size(limit)} — not loaded")
    return Verdict(size_bytes)


def admit(handle: Any, verdict: Verdict, current: Callable[[], Any],
          muted: Callable[[], AbstractContextManager[None]],
          report: Callable[[str], None]) -> Any:
    """Apply a verdict to a GUI handle; the value to use, or None when refused.

    Args:
        handle: the viser GUI handle the value came from (``.value`` is written back when the
            used value differs from what it holds).
        verdict: from :func:`number`, :func:`choice` or :func:`flag` on ``handle.value``.
        current: the value in use (written back to the control when the verdict refuses).
        muted: context manager under which writing ``handle.value`` triggers no callback
            (viser runs ``on_update`` synchronously on a server-side write).
        report: shows a one-line note to the user.
    """
    value = current() if verdict.refused else verdict.value
    if value is not None and not _same(handle.value, value):
        with muted():
            handle.value = value
    if verdict.note:
        report(f"⚠ {verdict.note}")
    return None if verdict.refused else verdict.value


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return type(a) is type(b) and a == b
    try:
        return float(a) == float(b)
    except (TypeError, ValueError):
        return False


class GuiGate:
    """The gate bound to one GUI: its mute switch and where its one-line notes go.

    Each method reads ``handle.value``, writes back the value used (muted) and returns it, or
    returns None when the value was refused (the control then shows ``current()`` again, or
    without ``current`` the last value it admitted for that control — see :meth:`remember`).
    """

    def __init__(self, muted: Callable[[], AbstractContextManager[None]], report: Callable[[str], None]) -> None:
        self.muted = muted
        self.report = report
        self._good: dict[int, Any] = {}  # id(handle) → the last value admitted (or its initial value)

    def remember(self, *handles: Any) -> None:
        """Take the controls' present values as the ones to restore after a refusal (call at creation)."""
        for h in handles:
            self._good[id(h)] = h.value

    def _admit(self, handle: Any, verdict: Verdict, current: Callable[[], Any] | None) -> Any:
        fallback = current if current is not None else (lambda: self._good.get(id(handle)))
        value = admit(handle, verdict, fallback, self.muted, self.report)
        if value is not None:
            self._good[id(handle)] = value
        return value

    def number(self, handle: Any, label: str, lo: float, hi: float, current: Callable[[], Any] | None = None,
               integer: bool = False) -> Any:
        return self._admit(handle, number(label, handle.value, lo, hi, integer), current)

    def choice(self, handle: Any, label: str, current: Callable[[], Any] | None = None) -> Any:
        return self._admit(handle, choice(label, handle.value, tuple(handle.options)), current)

    def flag(self, handle: Any, label: str, current: Callable[[], Any] | None = None) -> Any:
        return self._admit(handle, flag(label, handle.value), current)
