"""Shared fixtures (the repository's scene files) and the test tiers.

Test tiers (issue 20): ``python -m pytest -m "not slow"`` is the fast tier — the core, learn and
app-logic tests — in a small fraction of the full suite's time; ``python -m pytest`` (CI, README)
runs everything. A test is ``slow`` when it

1. lives in a folder where every test is slow (:data:`SLOW_FOLDERS`: real Chromium; the one
   ``ispace-viz figures`` run the figure tests share; the benchmark rows) — applied here, or
2. reaches outside the test process: a browser, websocket clients on a server (``RawClient``),
   ``ispace-viz …`` in a subprocess (``run_cli``, ``Popen``), Dask scheduler/worker processes, or
3. takes more than about 1 s in the full run on the 2-core machine (long sweeps, studies, learning,
   a sandbox played until its robot arrives).

Rules 2 and 3 are written on the tests: ``pytestmark = pytest.mark.slow`` on a module where every
test is slow (its reason in a comment beside it), ``@pytest.mark.slow`` on a single test. A module
fixture's one-off cost (one short learning run shared by a dozen tests) counts once, not against
each test that uses it; a module whose shared fixture alone takes ~10 s or more is slow as a whole.
An in-process ``ViserServer(port=0)`` that nothing connects to (the ``app`` fixture, driven through
its GUI handles) starts in ~0.1 s and is judged by rule 3 like any other test. Check a change with
``python -m pytest -m "not slow" --durations=20``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))
TESTS = Path(__file__).resolve().parent

#: How far (m, rad) the numpy batch's path may drift from the scalar twin's over a whole run: the two
#: round complex arithmetic differently (~1e-15 a step), and the sliding-mode loop carries that along
#: the path (measured: 1e-13 at step 185 growing to 5e-9 after 1,700 steps on two_ellipses_passage).
#: A formula that differs shows up at 1e-4 or more within a few steps.
PATH_ATOL = 1e-7

#: Folders (under tests/) whose every test is slow (rule 1 above).
SLOW_FOLDERS = frozenset({"browser", "figures", "benchmarks"})


def pytest_collection_modifyitems(config, items):
    """Mark every test under a :data:`SLOW_FOLDERS` folder ``slow``."""
    for item in items:
        path = Path(item.path).resolve()
        if path.is_relative_to(TESTS) and path.relative_to(TESTS).parts[0] in SLOW_FOLDERS:
            item.add_marker(pytest.mark.slow)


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
