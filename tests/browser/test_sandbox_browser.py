"""The sandbox in a real headless Chromium: GUI present, a DOM slider drives the server, canvas drawn."""

from __future__ import annotations

import io
import time

import numpy as np
import pytest

from tests.app.conftest import make_app
from tests.browser.conftest import wait_for_canvas
from tests.conftest import poll_until

pytestmark = pytest.mark.browser


def wait_for(pred, timeout=20.0):
    return poll_until(pred, timeout, 0.05)


def _projector(app, page):
    """World point → page pixel for the page's camera (viser: OpenCV convention, +z forward)."""
    import viser.transforms as tf

    client = next(iter(app.server.get_clients().values()))
    cam = client.camera

    def ready():
        try:
            return cam.image_height > 0
        except AssertionError:  # no camera message from the browser yet
            return False

    assert wait_for(ready), "the browser never reported its camera"
    box = page.locator("canvas").first.bounding_box()
    R = tf.SO3(cam.wxyz).as_matrix()
    f = (cam.image_height / 2) / np.tan(cam.fov / 2)

    def project(p):
        pc = R.T @ (np.asarray(p, float) - cam.position)
        return (box["x"] + cam.image_width / 2 + f * pc[0] / pc[2], box["y"] + cam.image_height / 2 + f * pc[1] / pc[2])

    return project


def test_sandbox_in_chromium(browser_context):
    from PIL import Image

    app = make_app()
    page = browser_context.new_page()
    try:
        page.goto(f"http://127.0.0.1:{app.server.get_port()}")
        assert wait_for(lambda: len(app.server.get_clients()) == 1), "the page never connected"
        wait_for_canvas(page)
        for folder in ("Scene", "Field", "Obstacles", "Simulation", "Robot & controller", "Status"):
            assert page.get_by_text(folder, exact=True).first.is_visible(), folder
        for label in ("δ boundary layer (m)", "a semi-axis (m)", "Time scale (×)"):
            assert page.get_by_text(label, exact=True).count() >= 1, label
        page.get_by_text("paused", exact=True).first.wait_for(timeout=10000)

        handle = app.live.panels.sliders["boundary_layer"]
        before_value = float(app.live.state.sim.scene.field.boundary_layer)
        before_arrows = app.live.view.arrows.points.copy()
        root = page.locator(f"[id='{handle._impl.uuid}']")
        root.scroll_into_view_if_needed()
        box = root.bounding_box()
        assert box is not None
        root.click(position={"x": 0.1 * box["width"], "y": box["height"] / 2})
        assert wait_for(lambda: abs(float(handle.value) - before_value) > 0.05), "slider value never arrived"
        assert wait_for(lambda: float(app.live.state.sim.scene.field.boundary_layer) == pytest.approx(float(handle.value)))
        assert app.live.state.sim.scene.field.boundary_layer < before_value
        assert wait_for(lambda: np.abs(app.live.view.arrows.points - before_arrows).max() > 1e-3), "arrows unchanged"
        thumb = page.locator(f"[id='{handle._impl.uuid}'] [role='slider']")
        assert float(thumb.get_attribute("aria-valuenow")) == pytest.approx(float(handle.value))

        # a bad scene uploaded through the file input: its SceneError line shows, the scene stays
        name = app.live.scene.name
        page.locator("input[type='file']").first.set_input_files(
            files=[{"name": "bad.toml", "mimeType": "text/plain", "buffer": b"[room]\nsize = [4, -1]\n"}])
        page.get_by_text("upload:bad.toml: robot: missing required key", exact=False).first.wait_for(timeout=15000)
        assert app.live.scene.name == name

        # drag the goal gizmo's x arrow with the mouse: the goal, q and the arrows follow
        goal0, q0 = app.live.scene.goal, app.live.state.sim.field.q
        arrows0 = app.live.view.arrows.points.copy()
        project = _projector(app, page)
        g = np.array([*goal0, 0.05])
        grab, one_m = project(g + [0.35, 0.0, 0.0]), project(g + [1.35, 0.0, 0.0])
        page.mouse.move(*grab)
        page.mouse.down()
        for k in range(1, 11):
            page.mouse.move(grab[0] - 0.15 * k * (one_m[0] - grab[0]), grab[1] - 0.15 * k * (one_m[1] - grab[1]))
            time.sleep(0.05)
        page.mouse.up()
        assert wait_for(lambda: app.live.scene.goal[0] < goal0[0] - 0.5), f"goal not dragged: {app.live.scene.goal}"
        assert app.live.scene.goal[1] == pytest.approx(goal0[1], abs=0.05)
        assert app.live.state.sim.field.q != pytest.approx(q0)
        assert wait_for(lambda: np.abs(app.live.view.arrows.points - arrows0).max() > 1e-3)

        app.live.view.wait_idle(20)
        time.sleep(1.0)
        png = page.locator("canvas").first.screenshot()
        img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
        assert img.shape[0] > 200 and img.shape[1] > 200
        colours = np.unique(img.reshape(-1, 3) // 16, axis=0).shape[0]
        assert img.std() > 10 and colours > 20, "the 3D canvas looks blank"
        # the green goal marker and the red equidistant line are drawn somewhere
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        assert np.count_nonzero((g > 140) & (r < 110) & (b < 120)) > 20
        assert np.count_nonzero((r > 180) & (g < 90) & (b < 90)) > 20
    finally:
        page.close()
        app.stop()
        app.server.stop()
