"""Fields and field layers shared by every session of one server (pure: no viser).

Twenty students who open the same scene with the same settings would otherwise build the same
:class:`~ispace_viz.core.field.navigation.NavigationField` and compute the same arrows, gradient lines and
equidistant line twenty times (the gradient lines take 20–400 ms each). :class:`FieldCache`
keeps the newest results, keyed by the part of the frozen :class:`~ispace_viz.core.world.Scene`
the field depends on (:func:`field_key`) plus the layer's own settings.

Why sharing is safe: a ``Scene`` and a ``NavigationField`` are frozen dataclasses of tuples,
floats and numpy arrays; every array the cache hands out is made read-only first
(:func:`freeze`), so no session can change what another one draws or steps on. Entries are
computed once even when several sessions ask at the same moment (the first computes, the others
wait for its result), the cache is bounded (least recently used entries go first) and every
operation takes one lock for a few dict operations only (never while computing).
"""

from __future__ import annotations

import dataclasses
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

import numpy as np

from ispace_viz.app.draw import layers
from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.world import Scene

T = TypeVar("T")

#: Scene fields that cannot change the navigation field or its layers (the robot, its
#: controller and the integration settings; names and prose). Everything else is in the key.
NOT_FIELD = frozenset({"name", "description", "source", "robot", "controller", "sim"})


def field_key(scene: Scene) -> tuple:
    """The hashable part of a scene the field depends on (every field but :data:`NOT_FIELD`).

    Keyed on "everything but the known-irrelevant": a field input added to ``Scene`` later is
    in the key without anyone remembering to add it.
    """
    return tuple((f.name, getattr(scene, f.name)) for f in dataclasses.fields(scene) if f.name not in NOT_FIELD)


def freeze(obj: Any, _depth: int = 0) -> Any:
    """Make every numpy array reachable from obj (tuples, lists, dicts, dataclasses) read-only."""
    if isinstance(obj, np.ndarray):
        obj.setflags(write=False)
    elif _depth < 4 and isinstance(obj, (tuple, list)):
        for v in obj:
            freeze(v, _depth + 1)
    elif _depth < 4 and isinstance(obj, dict):
        for v in obj.values():
            freeze(v, _depth + 1)
    elif _depth < 4 and dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            freeze(getattr(obj, f.name), _depth + 1)
    return obj


class _Pending:
    """A value being computed by one thread while others wait for it."""

    def __init__(self) -> None:
        self.done = threading.Event()
        self.value: Any = None
        self.error: BaseException | None = None


class FieldCache:
    """Bounded, thread-safe memo of fields and field layers, shared by the sessions of a server.

    Args:
        max_entries: entries kept per kind (field, arrows, gradient lines, equidistant line).
    """

    def __init__(self, max_entries: int = 32) -> None:
        self.max_entries = int(max_entries)
        self._lock = threading.Lock()
        self._entries: dict[str, OrderedDict[Hashable, Any]] = {}
        self.hits = 0
        self.misses = 0

    def _get(self, kind: str, key: Hashable, compute: Callable[[], T]) -> T:
        with self._lock:
            table = self._entries.setdefault(kind, OrderedDict())
            found = table.get(key)
            if found is None:  # ours to compute
                found = table[key] = _Pending()
                computing = True
                self.misses += 1
            else:
                table.move_to_end(key)
                computing = False
                if not isinstance(found, _Pending):
                    self.hits += 1
                    return found
        if not computing:  # another session is computing this very entry: wait for it
            found.done.wait()
            if found.error is not None:
                raise found.error
            with self._lock:
                self.hits += 1
            return found.value
        pending = found
        try:
            value = freeze(compute())
        except BaseException as e:  # the waiters get the same error; nothing is cached
            pending.error = e
            with self._lock:
                if table.get(key) is pending:
                    del table[key]
            pending.done.set()
            raise
        pending.value = value
        with self._lock:
            table[key] = value
            table.move_to_end(key)
            excess = len(table) - self.max_entries
            if excess > 0:  # the least recently used finished entries go (one being computed stays)
                for k in [k for k, v in table.items() if not isinstance(v, _Pending)][:excess]:
                    del table[k]
        pending.done.set()
        return value

    def field(self, scene: Scene) -> NavigationField:
        """``scene.build_field()``, shared by every scene with the same :func:`field_key`."""
        return self._get("field", field_key(scene), scene.build_field)

    def arrows(self, scene: Scene, field: NavigationField, n: int, color_mode: str) -> tuple[np.ndarray, np.ndarray]:
        """``layers.compute_arrow_segments`` of the scene's field (read-only arrays)."""
        return self._get("arrows", (field_key(scene), int(n), str(color_mode)),
                         lambda: layers.compute_arrow_segments(field, scene.room, int(n), str(color_mode)))

    def streamlines(self, scene: Scene, field: NavigationField) -> tuple[np.ndarray, np.ndarray]:
        """``layers.compute_streamline_segments`` (segments, reached per seed)."""
        return self._get("streamlines", field_key(scene),
                         lambda: layers.compute_streamline_segments(field, scene.room))

    def equidistant(self, scene: Scene, field: NavigationField) -> tuple[np.ndarray, np.ndarray]:
        """``layers.equidistant_line_segments`` (line, band edges)."""
        return self._get("equidistant", field_key(scene),
                         lambda: layers.equidistant_line_segments(field, scene.room))

    def stats(self) -> dict[str, int]:
        with self._lock:
            return {"hits": self.hits, "misses": self.misses,
                    **{f"{k}_entries": len(v) for k, v in self._entries.items()}}


#: The cache of this process: every session of every server shares it (the scenes are frozen).
SHARED = FieldCache()
