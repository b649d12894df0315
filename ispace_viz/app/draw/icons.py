"""The GUI's button icons read from viser's icon archive once, not once per icon.

viser 1.1 reads each icon with ``svg_from_icon``, which opens its 4,285-entry zip archive every
time (its lru_cache keeps the text, not the archive): ~40 ms per distinct icon here, ~0.8 s for
the sandbox's 19 icons — most of the time a new session took to build (measured, issue 23).
:func:`read_icons_once` puts a reader in its place that keeps the archive open and returns the
same text (tests/app/test_icons.py compares them icon by icon).
"""

from __future__ import annotations

import functools
import threading
import zipfile

_lock = threading.Lock()  # ZipFile reads are not safe across threads (sessions are built in viser's pool)


@functools.cache
def _archive() -> zipfile.ZipFile:
    from viser import _icons

    return zipfile.ZipFile(_icons.ICONS_DIR / "tabler-icons.zip")


@functools.cache
def svg_from_icon(icon_name: str) -> str:
    """The ``<svg>`` text of one tabler icon (what viser's own ``svg_from_icon`` returns)."""
    with _lock:
        return _archive().read(f"{icon_name}.svg").decode("utf-8")


def read_icons_once() -> None:
    """Make viser's GUI modules use :func:`svg_from_icon` (idempotent; a viser without that
    function is left alone)."""
    from viser import _gui_api, _gui_handles

    for module in (_gui_api, _gui_handles):
        if getattr(module, "svg_from_icon", None) is not None:
            module.svg_from_icon = svg_from_icon
