"""Shared fixtures: the repository's scene files."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))

#: How far (m, rad) the numpy batch's path may drift from the scalar twin's over a whole run: the two
#: round complex arithmetic differently (~1e-15 a step), and the sliding-mode loop carries that along
#: the path (measured: 1e-13 at step 185 growing to 5e-9 after 1,700 steps on two_ellipses_passage).
#: A formula that differs shows up at 1e-4 or more within a few steps.
PATH_ATOL = 1e-7


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


def scene_path(name: str) -> Path:
    return ROOT / "scenes" / f"{name}.toml"


def run_cli(*args: str, timeout: float = 300.0, cwd: Path | None = None, env: dict[str, str] | None = None):
    """Run ``python -m ispace_viz ARGS`` against this checkout (not whatever is pip-installed);
    ``env`` adds variables (``TTY_COMPATIBLE=1``: rich takes stderr for a terminal)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, **(env or {})}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "ispace_viz", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=str(cwd or ROOT), env=env)


def poll_until(pred, timeout: float, interval: float = 0.05) -> bool:
    """True as soon as pred() is true, False if it is still false after timeout seconds."""
    import time

    end = time.time() + timeout
    while time.time() < end:
        if pred():
            return True
        time.sleep(interval)
    return False
