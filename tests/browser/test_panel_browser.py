"""The GUI panel and the view as a newcomer meets them, in a real headless Chromium at 1280 × 800:
the panel fits (content ≤ 2× its visible height in every tab), results appear next to the button
that made them (Map's "N starts" line, Compare's A:/B: lines, the Timeline after Learn) without
scrolling, another scene leaves nothing of the old map, and the 3D view carries metre ticks and a
legend that show in its picture."""

from __future__ import annotations

import io
import re
import time

import numpy as np
import pytest

from tests.app.conftest import make_app
from tests.browser.conftest import open_tab, wait_for_canvas
from tests.conftest import poll_until, scene_path

pytestmark = pytest.mark.browser

#: The panel's scrolling area (viser's control panel: a Mantine ScrollArea).
PANEL_JS = "() => { const v = document.querySelector('.mantine-ScrollArea-viewport'); " \
           "return [v.scrollHeight, v.clientHeight, v.scrollTop]; }"


def wait_for(pred, timeout=30.0):
    return poll_until(pred, timeout, 0.05)


def _open(browser_context, app):
    page = browser_context.new_page()
    page.set_viewport_size({"width": 1280, "height": 800})
    page.goto(f"http://127.0.0.1:{app.server.get_port()}")
    assert wait_for(lambda: len(app.server.get_clients()) >= 1), "the page never connected"
    wait_for_canvas(page)
    close = page.locator(".mantine-Notification-closeButton")
    if close.count():
        close.first.click()
    return page


def _close(page, app):
    page.close()
    app.stop()
    app.server.stop()


def _panel(page) -> tuple[float, float, float]:
    return tuple(page.evaluate(PANEL_JS))


def _in_view_unscrolled(page, locator) -> bool:
    """The element lies inside the panel's visible part, and the panel has not been scrolled."""
    box = locator.bounding_box()
    area = page.locator(".mantine-ScrollArea-viewport").first.bounding_box()
    _, _, top = _panel(page)
    return (box is not None and top == 0 and box["y"] >= area["y"] - 1
            and box["y"] + box["height"] <= area["y"] + area["height"] + 1)


def _node_names(app) -> list[str]:
    return list(app.server.scene._handle_from_node_name)


def test_every_tab_fits_in_two_screens_of_panel(browser_context):
    app = make_app()
    page = _open(browser_context, app)
    try:
        time.sleep(1.0)
        for tab in ("Live", "Learn & replay", "Lab", "Walkers"):
            open_tab(page, tab)
            time.sleep(0.5)
            content, visible, _ = _panel(page)  # a short tab's panel is only as tall as its content
            assert content <= visible + 1 or visible > 600, f"{tab}: a {visible} px panel scrolls"
            assert content <= 2 * visible, f"{tab}: {content} px of content in a {visible} px panel"
    finally:
        _close(page, app)


def test_results_appear_next_to_their_buttons(browser_context):
    """Map outcomes → "N starts" in view; Compare → A:/B: in view; Learn → the Timeline in view."""
    app = make_app()
    page = _open(browser_context, app)
    try:
        open_tab(page, "Lab")
        panel = app.lab.map
        panel.grid.value, panel.headings.value = 6, 1
        page.get_by_role("button", name="Map outcomes").click()
        line = page.get_by_text(re.compile(r"^\d+ starts: \d+% reached, \d+% entered")).first
        line.wait_for(timeout=120000)
        assert _in_view_unscrolled(page, line), "the Map's result line is off-screen"

        page.get_by_text("Map", exact=True).first.click()  # fold the Map, open the Compare
        page.get_by_text("Compare", exact=True).first.click()
        page.locator(f"[id='{app.lab.compare.compare_button._impl.uuid}']").first.click()
        line_b = page.get_by_text(re.compile(r"^B: δ = 0 m — ")).first
        line_b.wait_for(timeout=30000)
        assert _in_view_unscrolled(page, page.get_by_text(re.compile(r"^A: δ = 0\.3 m — ")).first)
        assert _in_view_unscrolled(page, line_b), "Compare's B: line is off-screen"
        page.locator(f"[id='{app.lab.compare.back_button._impl.uuid}']").first.click()
        page.get_by_text(re.compile(r"^B: δ = 0 m — .*stopped at")).first.wait_for(timeout=20000)

        app.replay.learn.sliders["starts"].value = 2  # a small learning run: the test is about the panel
        open_tab(page, "Learn & replay")
        page.get_by_role("button", name="Learn", exact=True).click()
        assert wait_for(lambda: app.replay.learn.job.running or app.replay.runs is not None, 10)
        assert app.replay.learn.job.wait(120) and app.replay.learn.job.last_error is None
        timeline = page.get_by_text("Timeline", exact=True).first
        timeline.wait_for(timeout=20000)
        assert _in_view_unscrolled(page, timeline), "the Timeline opened off-screen after Learn"
    finally:
        _close(page, app)


def test_another_scene_leaves_no_node_of_the_old_map(browser_context):
    app = make_app()
    page = _open(browser_context, app)
    try:
        open_tab(page, "Lab")
        panel = app.lab.map
        panel.grid.value, panel.headings.value = 4, 1
        page.get_by_role("button", name="Map outcomes").click()
        page.get_by_text(re.compile(r"^\d+ starts: ")).first.wait_for(timeout=120000)
        assert "/live/map/cells" in _node_names(app) and "/live/map/legend" in _node_names(app)
        assert app.live.load_path(scene_path("fig4_two_walkers"))
        page.get_by_text(re.compile(r"No map of fig4_two_walkers yet")).first.wait_for(timeout=20000)
        assert not [n for n in _node_names(app) if n.startswith("/live/map")]
        assert page.get_by_text(re.compile(r"\d+ starts: ")).count() == 0  # the old result line is gone
        assert page.get_by_text("Show map", exact=True).count() == 0 or not \
            page.get_by_text("Show map", exact=True).first.is_visible()
    finally:
        _close(page, app)


def test_the_view_carries_metre_ticks_and_a_legend_in_its_picture(browser_context):
    from PIL import Image

    from ispace_viz.app.draw.camera import top_view

    app = make_app()
    page = _open(browser_context, app)
    try:
        assert app.live.view.wait_idle(30)
        names = _node_names(app)
        W, D = app.live.scene.room
        labels = [n for n in names if n.startswith("/live/scale/label")]
        assert len(labels) == int(W) + 1 + int(D) + 1  # 0 … 10 m along x, 0 … 8 m along y
        assert "/live/scale/ticks" in names and "/live/legend" in names
        texts = [r.text for r in app.live.view.legend_rows]
        assert any("|ρ| (1/m" in t for t in texts) and any("σ_eq = 0" in t for t in texts)
        assert any("δ = 0.30 m" in t for t in texts) and any("wall margin" in t for t in texts)

        cam = next(iter(app.server.get_clients().values())).camera
        pos, look = top_view(app.live.scene.room, cam.fov, cam.aspect)
        cam.position, cam.look_at = tuple(pos), tuple(look)

        def canvas() -> np.ndarray:
            time.sleep(2.5)
            png = page.locator("canvas").first.screenshot()
            return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

        shown = canvas()
        legend = app.server.scene._handle_from_node_name["/live/legend"]
        legend.visible = False
        ticks = [app.server.scene._handle_from_node_name[n] for n in labels]
        for t in ticks:
            t.visible = False
        hidden = canvas()
        legend.visible = True
        for t in ticks:
            t.visible = True
        # the text, samples and colour bars are what differ (the card is nearly the floor's colour)
        changed = np.abs(shown - hidden).max(-1) > 40
        assert changed.sum() > 3000, f"legend and ticks change only {changed.sum()} pixels of the picture"
        low = changed[int(0.55 * changed.shape[0]):].sum()  # the legend lies in front of the room: low
        assert low > 0.5 * changed.sum(), "the legend is not drawn in front of the room"
    finally:
        _close(page, app)
