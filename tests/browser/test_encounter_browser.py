"""The encounter replay in a real headless Chromium: "Replay encounter" clicked in the DOM, three
rooms (predict none / default / habit) each with its walker on the canvas, and the Timeline
clicked in the DOM moves every lane's walker on the server and on screen."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.app.replay.encounter_data import interpolate_rows
from ispace_viz.app.replay.encounter_panel import BUTTON_LABEL
from tests.app.conftest import make_app
from tests.browser.conftest import open_tab, wait_for_canvas
from tests.browser.test_replay_browser import canvas_shot, floor_segments, wait_for

pytestmark = pytest.mark.browser

LANES = ["none", "default", "habit"]
#: The 12 m × 3.6 m corridor, three times side by side, is a thin band on screen (~50 px): a floor
#: column needs fewer floor rows than the replay test's 40 (the GUI is hidden in the screenshots).
FLOOR_ROWS = 15


def walker_orange(img: np.ndarray) -> np.ndarray:
    """Pixels of the keep-left walker's colour (walker_nodes.HABIT_COLORS, (220, 90, 40)) as lit:
    red well above green, green above blue (the zones' red has green ≈ blue, the goal's gold has
    green close to red)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > g + 70) & (g > b + 25)


def lane_colour(img: np.ndarray, key: str) -> np.ndarray:
    """The default (violet) and habit (teal) robots' pixels (replay_view.COLORS)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return {"default": (b > g + 80) & (r > g + 25), "habit": (g > r + 60) & (b > r + 60)}[key]


def test_encounter_replay_shows_three_lanes_with_walkers_and_the_timeline_moves_them(browser_context, tmp_path):
    app = make_app("fig4_two_walkers")
    ctrl = app.replay
    page = browser_context.new_page()
    try:
        page.goto(f"http://127.0.0.1:{app.server.get_port()}")
        assert wait_for(lambda: len(app.server.get_clients()) == 1), "the page never connected"
        wait_for_canvas(page)
        open_tab(page, "Learn & replay")
        button = page.get_by_role("button", name=BUTTON_LABEL)
        button.scroll_into_view_if_needed()
        button.click()
        assert wait_for(lambda: ctrl.encounter.job.running or ctrl.runs is not None, 10), "the click never arrived"
        assert ctrl.encounter.job.wait(timeout=120) and ctrl.encounter.job.last_error is None, ctrl.encounter.job.last_error
        assert wait_for(lambda: ctrl.showing, 10) and [k for k, _ in ctrl.runs.lanes] == LANES
        page.get_by_text("Timeline", exact=True).first.wait_for(timeout=10000)

        img = canvas_shot(page, tmp_path / "encounter_t0.png")
        segs = floor_segments(img, min_rows=FLOOR_ROWS)
        assert len(segs) == 3, f"expected three rooms side by side, floor bands at {segs}"
        start = {}
        for (a, z), key in zip(segs, LANES, strict=True):
            cols = np.flatnonzero(walker_orange(img)[:, a:z].any(0))
            assert cols.size > 3, f"no walker in the {key} room"
            start[key] = float(np.median(cols)) / (z - a)
            assert start[key] > 0.7, f"the {key} walker is not at its start (right end of the corridor)"
            if key != "none":
                robot = np.flatnonzero(lane_colour(img, key)[:, a:z].any(0))
                assert robot.size > 3 and np.median(robot) / (z - a) < 0.3, f"no {key} robot at its start"

        handle = ctrl.timeline
        root = page.locator(f"[id='{handle._impl.uuid}']")
        root.scroll_into_view_if_needed()
        box = root.bounding_box()
        assert box is not None
        root.click(position={"x": 0.5 * box["width"], "y": box["height"] / 2})
        assert wait_for(lambda: float(handle.value) > 0.3 * ctrl.runs.duration_s), "slider value never arrived"
        t = float(handle.value)
        assert wait_for(lambda: abs(ctrl.view.t_s - t) < 1e-9)

        def walkers_at_t() -> bool:  # on the server: each lane's walker at its recorded position at t
            for key in LANES:
                lane = ctrl.result.lanes[key]
                node = ctrl.view.walkers[key]._nodes[0]
                if not np.allclose(node.frame.position[:2], interpolate_rows(lane.t, lane.pos, t)[0], atol=1e-6):
                    return False
            return True

        # the view's time and its walkers are set one after the other by the timeline's callback
        assert wait_for(walkers_at_t), "a walker is not at its recorded position at the timeline's t"
        img = canvas_shot(page, tmp_path / "encounter_t.png")
        segs = floor_segments(img, min_rows=FLOOR_ROWS)
        assert len(segs) == 3
        for (a, z), key in zip(segs, LANES, strict=True):  # on screen: each walker went left
            cols = np.flatnonzero(walker_orange(img)[:, a:z].any(0))
            assert cols.size and float(np.median(cols)) / (z - a) < start[key] - 0.2, f"{key} walker did not move"
    finally:
        page.close()
        ctrl.stop()
        app.stop()
        app.server.stop()
