"""Paths on the server, without importing viser (``ispace-viz serve``'s parser uses them, and every
command's parser is built for ``--help``): where the shipped scenes are, which one the sandbox
opens by default, the classroom's default size, and a folder path as a user typed it."""

from __future__ import annotations

import os
from pathlib import Path

#: Default ``serve --max-clients`` (per-client sessions): a class of 24 (BENCHMARKS.md has the load).
DEFAULT_MAX_CLIENTS = 24
#: The scene the sandbox opens without a scene argument (in the scenes folder).
DEFAULT_SCENE = "two_ellipses_passage.toml"


def find_scenes_dir() -> Path:
    """The shipped ``scenes/`` folder: $ISPACE_VIZ_SCENES, the repository of this package, or ./scenes."""
    candidates = []
    if os.environ.get("ISPACE_VIZ_SCENES"):
        candidates.append(Path(os.environ["ISPACE_VIZ_SCENES"]))
    candidates += [Path(__file__).resolve().parents[3] / "scenes", Path.cwd() / "scenes"]
    for c in candidates:
        if (c / DEFAULT_SCENE).is_file() or (c.is_dir() and any(c.glob("*.toml"))):
            return c
    return candidates[0]


def replay_dir(directory: str | Path) -> Path:
    """The folder a user typed (surrounding spaces dropped, ``~`` expanded): a replay folder."""
    return Path(str(directory).strip()).expanduser()
