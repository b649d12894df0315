"""Hand the C library's freed memory back to the system after a session ends (glibc's ``malloc_trim``).

glibc keeps memory that was freed in its per-thread arenas for reuse, and a server whose sessions
are built and dropped on a pool of threads (viser's callbacks, the shared live ticker) spreads them
over many arenas: measured in tests/app/test_classroom.py's connect-and-leave test, the server's
RSS grew ~0.5 MB per session that had come and gone, 120 sessions on end, while the memory Python
and numpy hold (tracemalloc) did not grow at all. ``malloc_trim(0)`` returns the free pages of
every arena (the RSS then stays on a plateau, docs/app.md "Classroom"). Elsewhere (no glibc) it is a
no-op.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools


@functools.cache
def _malloc_trim():
    try:
        fn = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):  # not glibc (macOS, musl): nothing to call
        return None
    fn.argtypes = [ctypes.c_size_t]
    fn.restype = ctypes.c_int
    return fn


def release_freed_memory() -> bool:
    """``malloc_trim(0)`` where the C library has it (the GIL is released during the call); True if
    memory went back to the system."""
    fn = _malloc_trim()
    return bool(fn(0)) if fn is not None else False
