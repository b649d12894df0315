"""The checks of a scene file's tables, collecting every problem rather than stopping at the first.

A problem is one :class:`SceneError` line naming the file and the key. The :class:`Checker`
records it and goes on with the key's default, so ``ispace-viz check`` can list every problem of
a file; the key is then *bad*, and a later check that reads it (``ok(key)``) is skipped, so one
mistake stays one line (a bad ``robot.speed`` is not also a ``robot.min_speed`` problem).
"""

from __future__ import annotations

import difflib
import math
from typing import Any

#: Smallest length the numerics are meant for (axes, sizes, wheelbase), m.
MIN_LENGTH_M = 1e-3


class SceneError(ValueError):
    """A scene problem, printed as one line: ``<file>: <key>: <message>``.

    Attributes:
        problems: every problem found in the same file, this one first (a loader raises the first
            one; ``ispace-viz check`` prints them all). Just ``(self,)`` for a single problem.
    """

    def __init__(self, source: str, key: str, message: str) -> None:
        self.source, self.key, self.message = source, key, message
        self.problems: tuple[SceneError, ...] = (self,)
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")


def is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def suggest(key: str, allowed: tuple[str, ...]) -> list[str]:
    """Closest allowed key: by edit similarity, else one key a prefix of the other."""
    hint = difflib.get_close_matches(key, allowed, n=1)
    if not hint:
        low = key.lower()
        hint = [a for a in allowed if low.startswith(a.lower()) or a.lower().startswith(low)][:1]
    return hint


def _related(a: str, b: str) -> bool:
    """a and b are the same key, or one is a table or element holding the other (``obstacle[1]``
    holds ``obstacle[1].axes``)."""
    def within(x: str, y: str) -> bool:
        return x.startswith(y + ".") or x.startswith(y + "[")

    return a == b or within(a, b) or within(b, a)


class Checker:
    """Validates one file's tables against a schema, collecting :attr:`problems`.

    Args:
        source: the file name that starts every line.
        schema: each table's allowed keys ("" for the top level).
        required: each table's required keys.
    """

    def __init__(self, source: str, schema: dict[str, tuple[str, ...]],
                 required: dict[str, tuple[str, ...]]) -> None:
        self.source, self.schema, self.required = source, schema, required
        self.problems: list[SceneError] = []
        self._bad: set[str] = set()

    def fail(self, key: str, msg: str) -> SceneError:
        """The error for a problem that stops the check (raise it)."""
        return SceneError(self.source, key, msg)

    def report(self, key: str, msg: str, *, bad: bool = True) -> None:
        """Record a problem; with ``bad``, checks that read ``key`` are skipped from now on."""
        self.problems.append(self.fail(key, msg))
        if bad:
            self._bad.add(key)

    def ok(self, *keys: str) -> bool:
        """No problem so far in any of ``keys``, in a table holding one, or in a key inside one."""
        return not any(_related(k, b) for k in keys for b in self._bad)

    def raise_problems(self) -> None:
        """Raise the first problem (its ``problems`` all of them), if there is any."""
        if self.problems:
            first = self.problems[0]
            first.problems = tuple(self.problems)
            raise first

    def tables(self, data: dict, kind: str) -> list[dict]:
        """The ``[[kind]]`` array of tables (empty if absent); anything else is one problem naming ``kind``."""
        raw = data.get(kind, [])
        if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
            self.report(kind, f"must be an array of tables ([[{kind}]])")
            return []
        return raw

    def keys(self, table: dict, kind: str, path: str) -> None:
        """Unknown keys (each a problem, with a did-you-mean) and missing required keys."""
        allowed = self.schema[kind]
        hinted = set()
        for k in table:
            if k not in allowed:
                hint = suggest(k, allowed)
                hinted.update(hint)
                extra = f" (did you mean '{hint[0]}'?)" if hint else f" (allowed: {', '.join(allowed)})"
                self.report(f"{path}.{k}" if path else k, f"unknown key{extra}", bad=False)
        if not self.ok(path):
            return
        for k in self.required.get(kind, ()):
            if k not in table:
                where = f"{path}.{k}" if path else k
                if k in hinted:  # the misspelt key already said it: one line for one typo
                    self._bad.add(where)
                else:
                    self.report(where, "missing required key")

    def table(self, data: dict, key: str) -> dict:
        """The table ``[key]`` (empty if absent), its keys checked."""
        if not self.ok(key):
            return {}
        v = data.get(key, {})
        if not isinstance(v, dict):
            self.report(key, "must be a table")
            return {}
        self.keys(v, key, key)
        return v

    def number(self, t: dict, key: str, path: str, default: float, *, positive: bool = False,
               nonneg: bool = False, at_least: float = -math.inf) -> float:
        where = f"{path}.{key}"
        v = t.get(key, default)
        if not self.ok(where):
            return float(default)
        if not is_num(v):
            problem = "must be a number"
        elif positive and v <= 0:
            problem = f"must be positive (got {v})"
        elif v < at_least:
            problem = f"must be at least {at_least:g} (got {v:g})"
        elif nonneg and v < 0:
            problem = f"must be ≥ 0 (got {v})"
        else:
            return float(v)
        self.report(where, problem)
        return float(default)

    def boolean(self, t: dict, key: str, path: str, default: bool) -> bool:
        where = f"{path}.{key}"
        v = t.get(key, default)
        if not self.ok(where):
            return default
        if not isinstance(v, bool):
            self.report(where, f"must be true or false (got {v!r})")
            return default
        return v

    def pair(self, t: dict, key: str, path: str, *, positive: bool = False, default: Any = None) -> tuple[float, float]:
        where = f"{path}.{key}"
        fallback = (1.0, 1.0) if positive else (0.0, 0.0)
        v = t.get(key, default)
        if not self.ok(where):
            return fallback
        ok = isinstance(v, list) and len(v) == 2 and all(is_num(x) for x in v)
        if ok and positive:
            ok = all(x > 0 for x in v)
        if not ok:
            self.report(where, f"must be {'two positive numbers' if positive else 'two numbers [x, y]'}")
            return fallback
        if positive and min(v) < MIN_LENGTH_M:
            self.report(where, f"must be at least {MIN_LENGTH_M:g} m each (got {v})")
            return fallback
        return float(v[0]), float(v[1])
