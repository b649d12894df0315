"""Real-browser fixture: Debian's Chromium driven by Playwright (see TESTING.md).

Without /usr/bin/chromium (or Playwright) the browser tests skip — unless the environment
variable ``ISPACE_VIZ_REQUIRE_BROWSER=1`` is set (CI sets it): then they fail.
"""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--enable-unsafe-swiftshader"]


def _unavailable(reason: str) -> None:
    if os.environ.get("ISPACE_VIZ_REQUIRE_BROWSER") == "1":
        pytest.fail(f"browser test required (ISPACE_VIZ_REQUIRE_BROWSER=1) but {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def browser_context():
    """A persistent Chromium context (1024×640 viewport) for the whole browser session."""
    if not (os.path.exists(CHROMIUM) or shutil.which("chromium")):
        _unavailable(f"{CHROMIUM} is missing (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install playwright)")
    tmp = tempfile.mkdtemp(prefix="ispace-viz-chromium-")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            tmp, executable_path=CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium"),
            headless=True, args=CHROMIUM_ARGS, viewport={"width": 1024, "height": 640})
        try:
            yield ctx
        finally:
            ctx.close()
    shutil.rmtree(tmp, ignore_errors=True)


#: The 3D view's canvas has a size; uPlot canvases in a collapsed folder are 0×0 and may come first
#: in the DOM, so waiting for the first "canvas" to be visible can time out under load.
SIZED_CANVAS_JS = "() => [...document.querySelectorAll('canvas')].some(c => c.width > 0 && c.height > 0)"


def wait_for_canvas(page, timeout_ms: float = 60000) -> None:
    """Block until the page shows a canvas with a size (the 3D view)."""
    page.wait_for_function(SIZED_CANVAS_JS, timeout=timeout_ms)


def open_tab(page, label: str) -> None:
    """Click one of the GUI panel's tabs (Live, Learn & replay, Lab, Walkers) and wait for it."""
    tab = page.get_by_role("tab", name=label, exact=True)
    tab.click()
    page.wait_for_function("(l) => [...document.querySelectorAll('[role=tab]')].some("
                           "t => t.innerText.trim() === l && t.getAttribute('aria-selected') === 'true')", arg=label)


def open_folder(page, tab: str, folder: str) -> None:
    """Open a folder that starts collapsed (click its title) in its tab."""
    open_tab(page, tab)
    page.get_by_text(folder, exact=True).first.click()
