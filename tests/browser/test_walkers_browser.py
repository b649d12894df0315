"""The walker scene (paper Fig 4) in a real headless Chromium: the Walkers folder shows the habits and
the space's learned guess, and the walkers are drawn and move while the sandbox plays."""

from __future__ import annotations

import io
import time

import numpy as np
import pytest

from tests.app.conftest import make_app
from tests.browser.conftest import open_tab, wait_for_canvas
from tests.conftest import poll_until

pytestmark = pytest.mark.browser


def wait_for(pred, timeout=30.0):
    return poll_until(pred, timeout, 0.05)


def _orange(page) -> np.ndarray:
    """Pixels (row, col) of the keep-left walker's colour (body, ellipse) in the 3D canvas."""
    from PIL import Image

    png = page.locator("canvas").first.screenshot()
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return np.argwhere((r > 160) & (g > 40) & (g < 140) & (b < 90) & (r - g > 60))


def test_walkers_in_chromium(browser_context):
    app = make_app("fig4_two_walkers")
    page = browser_context.new_page()
    try:
        page.goto(f"http://127.0.0.1:{app.server.get_port()}")
        assert wait_for(lambda: len(app.server.get_clients()) == 1), "the page never connected"
        wait_for_canvas(page)
        open_tab(page, "Walkers")
        assert page.get_by_text("Walkers", exact=True).nth(1).is_visible()  # the tab, then its folder
        assert page.get_by_text("Observe walkers", exact=True).count() >= 1
        habit = page.locator(f"[id='{app.live.walkers_panel.habit._impl.uuid}']")
        assert habit.input_value() == "keep-left"
        # predict = habit: the space observed the walker by itself; its guess is shown in the folder
        page.get_by_text("the space's guess", exact=False).first.wait_for(timeout=60000)
        assert "keep-left" in page.get_by_text("the space's guess", exact=False).first.inner_text()
        open_tab(page, "Live")  # the Status folder

        page.get_by_text("paused", exact=True).first.wait_for(timeout=10000)
        time.sleep(1.0)
        before = _orange(page)
        assert before.shape[0] > 30, "the walker is not drawn"
        x0 = np.array(app.live.walkers.nodes._nodes[0].frame.position[:2])
        app.live.panels.simulation.time_scale.value = 10.0
        app.start()
        app.live.resume()
        assert wait_for(lambda: app.live.state.sim.t > 8.0, 60)
        app.live.pause()
        x1 = np.array(app.live.walkers.nodes._nodes[0].frame.position[:2])
        assert np.hypot(*(x1 - x0)) > 2.0
        page.get_by_text("paused", exact=True).first.wait_for(timeout=10000)
        time.sleep(1.5)
        after = _orange(page)
        assert after.shape[0] > 30
        # the walker walks from x = 11 towards x = 1: its pixels moved on the screen
        shift = np.abs(after.mean(axis=0) - before.mean(axis=0)).max()
        assert shift > 20, f"the walker's pixels moved only {shift:.1f} px"
    finally:
        page.close()
        app.stop()
        app.server.stop()
