"""Learn & replay in a real headless Chromium: Learn clicked in the DOM, three rooms on the canvas,
the Timeline slider dragged in the DOM moves the robots on the server."""

from __future__ import annotations

import io
import os
import time
from pathlib import Path

import numpy as np
import pytest

from ispace_viz.app.replay.data import RUNS
from tests.app.conftest import make_app
from tests.browser.conftest import open_tab, wait_for_canvas
from tests.conftest import poll_until

pytestmark = pytest.mark.browser


def wait_for(pred, timeout=30.0):
    return poll_until(pred, timeout, 0.05)


def floor_segments(img: np.ndarray, min_rows: int = 40, min_width_frac: float = 0.05) -> list[tuple[int, int]]:
    """Column ranges where the rooms' light-grey floor fills at least ``min_rows`` pixels.

    The page background is white and the floor a light grey, so each room is one wide band of
    "floor" columns; the GUI panel's text never fills 40 rows of one column.
    """
    lo, hi = img.min(-1), img.max(-1)
    floor = (lo >= 215) & (hi <= 248) & (hi - lo <= 10)
    on = np.concatenate([[0], (floor.sum(0) >= min_rows).astype(int), [0]])
    edges = np.flatnonzero(np.diff(on))
    segs = list(zip(edges[::2], edges[1::2], strict=True))
    return [(int(a), int(b)) for a, b in segs if b - a >= min_width_frac * img.shape[1]]


#: Hide the DOM GUI (panel, notices) so a screenshot holds the 3D canvas only.
CANVAS_ONLY_CSS = "body * { visibility: hidden !important; } canvas { visibility: visible !important; }"


def canvas_shot(page, path: Path) -> np.ndarray:
    """Screenshot of the 3D canvas without the GUI on top (saved to path), as an RGB int array."""
    from PIL import Image

    time.sleep(1.5)  # an idle scene renders at tens of fps in SwiftShader: let the updates land
    tag = page.add_style_tag(content=CANVAS_ONLY_CSS)
    try:
        png = page.screenshot()
    finally:
        tag.evaluate("t => t.remove()")
    path.write_bytes(png)
    if os.environ.get("ISPACE_VIZ_SAVE_SHOT"):
        Path(os.environ["ISPACE_VIZ_SAVE_SHOT"]).with_suffix(f".{path.stem}.png").write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def run_colour(img: np.ndarray, key: str) -> np.ndarray:
    """Pixels of a run's colour as lit on the canvas, by dominant channel: blue teacher, orange PBG
    (not the red zone outlines: orange has green well above blue), green VFB (see replay_view.COLORS;
    the goal is gold and the paths' light tints fall below these margins)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return {"teacher": (b > r + 60) & (b > g + 40),
            "pbg": (r > g + 60) & (g > b + 25),
            "vfb": (g > r + 50) & (g > b + 30)}[key]


def test_learn_then_three_rooms_and_the_timeline_moves_the_robots(browser_context, tmp_path):
    app = make_app()
    ctrl = app.replay
    ctrl.learn.sliders["starts"].value = 3  # a small learning run: the test is about the GUI
    page = browser_context.new_page()
    try:
        page.goto(f"http://127.0.0.1:{app.server.get_port()}")
        assert wait_for(lambda: len(app.server.get_clients()) == 1), "the page never connected"
        wait_for_canvas(page)
        open_tab(page, "Learn & replay")
        learn = page.get_by_role("button", name="Learn", exact=True)
        learn.scroll_into_view_if_needed()
        learn.click()
        assert wait_for(lambda: ctrl.learn.job.running or ctrl.runs is not None, 10), "the click never reached Learn"
        assert ctrl.learn.job.wait(timeout=60) and ctrl.learn.job.last_error is None, ctrl.learn.job.last_error
        assert wait_for(lambda: ctrl.showing, 10)
        page.get_by_text("Timeline", exact=True).first.wait_for(timeout=10000)

        img = canvas_shot(page, tmp_path / "replay_t0.png")
        segs = floor_segments(img)
        assert len(segs) == 3, f"expected three rooms side by side, floor bands at {segs}"
        widths = [b - a for a, b in segs]
        assert max(widths) < 1.6 * min(widths)  # three copies of the same room
        # each room holds its own robot: blue / orange / green pixels near the room's left (start)
        start_x = {}
        for (a, z), (key, _) in zip(segs, RUNS, strict=True):
            cols = np.flatnonzero(run_colour(img, key)[:, a:z].any(0))
            assert cols.size > 3, f"no {key} robot in its room"
            start_x[key] = float(np.median(cols)) / (z - a)

        handle = ctrl.timeline
        before = {k: ctrl.view.poses[k] for k, _ in RUNS}
        root = page.locator(f"[id='{handle._impl.uuid}']")
        root.scroll_into_view_if_needed()
        box = root.bounding_box()
        assert box is not None
        root.click(position={"x": 0.6 * box["width"], "y": box["height"] / 2})
        assert wait_for(lambda: float(handle.value) > 0.3 * ctrl.runs.duration_s), "slider value never arrived"
        t = float(handle.value)
        assert wait_for(lambda: all(ctrl.view.poses[k] != before[k] for k, _ in RUNS))
        assert all(np.hypot(ctrl.view.poses[k][0] - before[k][0], ctrl.view.poses[k][1] - before[k][1]) > 0.5
                   for k, _ in RUNS), "the robots did not travel along their runs"
        thumb = page.locator(f"[id='{handle._impl.uuid}'] [role='slider']")
        assert float(thumb.get_attribute("aria-valuenow")) == pytest.approx(t, abs=0.011)
        assert abs(ctrl.view.t_s - t) < 1e-9
        # and on the canvas: each run's colour (robot + trail) now reaches well right of its start
        img = canvas_shot(page, tmp_path / "replay_t.png")
        assert len(floor_segments(img)) == 3
        for (a, z), (key, _) in zip(floor_segments(img), RUNS, strict=True):
            cols = np.flatnonzero(run_colour(img, key)[:, a:z].any(0))
            assert cols.size and cols.max() / (z - a) > start_x[key] + 0.25, f"{key} robot did not move on screen"
    finally:
        page.close()
        ctrl.stop()
        app.stop()
        app.server.stop()
