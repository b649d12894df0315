"""Shared plumbing of the screenshot scripts: Debian's Chromium through Playwright (TESTING.md)."""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--enable-unsafe-swiftshader"]


@contextmanager
def connected_page(server, width: int = 1280, height: int = 800) -> Iterator[object]:
    """A headless Chromium page open on a viser server, once the server sees the client."""
    from playwright.sync_api import sync_playwright

    url = f"http://127.0.0.1:{server.get_port()}"
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(tmp, executable_path=CHROMIUM, headless=True,
                                                   args=CHROMIUM_ARGS, viewport={"width": width, "height": height})
        try:
            page = ctx.new_page()
            page.goto(url)
            # the 3D view's canvas has a size (0×0 uPlot canvases in collapsed folders may come first)
            page.wait_for_function("() => [...document.querySelectorAll('canvas')].some(c => c.width > 0)",
                                   timeout=60000)
            deadline = time.time() + 60
            while time.time() < deadline and not server.get_clients():
                time.sleep(0.2)
            yield page
        finally:
            ctx.close()


def settle_and_save(page, out: str, seconds: float, before: Callable[[], None] | None = None) -> None:
    """Close viser's notice, wait for software WebGL to settle, write the PNG."""
    close = page.locator(".mantine-Notification-closeButton")
    if close.count():
        close.first.click()
    if before is not None:
        before()
    time.sleep(seconds)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=out)
