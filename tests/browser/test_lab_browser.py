"""The lab bench in a real headless Chromium: outcome map, A/B compare, export downloads, and
hostile values typed into the number boxes while the robot drives."""

from __future__ import annotations

import io
import logging
import re
import time

import numpy as np
import pytest

from ispace_viz.core.run.sim import run
from tests.app.conftest import make_app
from tests.browser.conftest import open_tab, wait_for_canvas
from tests.browser.test_sandbox_browser import _projector
from tests.conftest import poll_until

pytestmark = pytest.mark.browser


def wait_for(pred, timeout=30.0):
    return poll_until(pred, timeout, 0.05)


def _open(browser_context, app):
    page = browser_context.new_page()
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


def _expand(page, folder: str) -> None:
    """Show a Lab folder: the Map is open in the Lab tab, Compare and Export start folded."""
    open_tab(page, "Lab")
    if folder != "Map":
        page.get_by_text(folder, exact=True).first.click()


def _button(page, handle):
    b = page.locator(f"[id='{handle._impl.uuid}']")
    if not b.count():
        b = page.get_by_role("button", name=handle.label)
    return b.first


def _number_box(page, handle):
    """The number input beside a slider (viser: a Mantine NumberInput next to the slider root)."""
    return page.locator(f"[id='{handle._impl.uuid}']").locator("xpath=..").locator("input.mantine-NumberInput-input")


def _moving(app, timeout=15.0) -> bool:
    """The robot's clock advances (with Loop on, a run that reached its goal starts over)."""
    with app.live.state.lock:
        t0, n0 = app.live.state.sim.t, len(app.live.state.sim.trajectory())
    return wait_for(lambda: app.live.state.sim.t > t0 + 0.02 or (app.live.playing and len(app.live.state.sim.trajectory()) != n0), timeout)


def _t_on_page(page) -> float:
    """The simulated time the page's Status folder shows ("t 3.42 s · σ …")."""
    text = page.get_by_text(re.compile(r"t \d+\.\d+ s · σ")).first.inner_text()
    return float(re.search(r"t (\d+\.\d+) s · σ", text).group(1))


#: (handle, the value typed, the value the server must use)
HOSTILE = [
    (lambda a: a.live.panels.sliders["a"], "0", None),
    (lambda a: a.live.panels.sliders["b"], "0", 0.1),
    (lambda a: a.live.panels.simulation.time_scale, "0", 0.1),
    (lambda a: a.live.panels.sliders["dt"], "0", 0.001),
    (lambda a: a.live.panels.field.density, "0", 10),
    (lambda a: a.live.panels.sliders["wheelbase"], "0", 0.1),
    (lambda a: a.live.panels.sliders["wheelbase"], "-5", 0.1),
    (lambda a: a.live.panels.sliders["speed"], "1e9", 2.0),
    (lambda a: a.live.panels.sliders["a"], "99999", 8.0),
]


def _type_hostile_values(page, app, caplog, capfd) -> None:
    from ispace_viz.app.live.play_state import Phase

    capfd.readouterr()
    for folder in ("Obstacles", "Robot & controller"):  # folded at first: their boxes are typed into
        page.get_by_text(folder, exact=True).first.click()
    with caplog.at_level(logging.WARNING):
        for find, typed, used in HOSTILE:
            h = find(app)
            box = _number_box(page, h)
            box.scroll_into_view_if_needed()
            box.fill(typed)
            box.press("Enter")
            if used is not None:
                assert wait_for(lambda h=h, used=used: float(h.value) == pytest.approx(used), 15), \
                    f"{h.label} = {typed}: server holds {h.value}"
                assert wait_for(lambda box=box, used=used: _box_value(box) == pytest.approx(used), 15), \
                    f"{h.label}: the box shows {box.input_value()!r}, not the used {used}"
            else:  # a < b: the zone turns, a shows the old b and b is the used 0.1
                assert wait_for(lambda: min(z.b for z in app.live.scene.obstacles) == pytest.approx(0.1), 15)
            assert _moving(app), f"{h.label} = {typed} stopped the robot"
            assert app.live.playing or app.live.state.play.phase is Phase.FINISHED  # (Loop restarts a finished run)
    sc = app.live.scene
    assert sc.sim.dt >= 0.001 and sc.robot.wheelbase >= 0.1 and min(z.b for z in sc.obstacles) >= 0.1
    status = app.live.panels.status.content.lower()
    assert "error" not in status and "nan" not in status
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING], [r.getMessage() for r in caplog.records]
    err = capfd.readouterr().err
    assert "Traceback" not in err, err[-2000:]


def _box_value(box) -> float:
    try:
        return float(box.input_value())
    except ValueError:
        return float("nan")


def test_first_look_views_and_hostile_values_while_playing(browser_context, caplog, capfd):
    """The robot drives when the page opens (not before); Top view / Reset view; then every hostile
    value typed into its number box leaves it driving, the box showing the value used, no traceback."""
    from ispace_viz.app.draw.camera import front_view
    from ispace_viz.app.serve.factory import build_app
    from tests.conftest import ROOT, scene_path

    app = build_app(scene_path("two_ellipses_passage"), port=0, test_mode=True, scenes_dir=ROOT / "scenes",
                    start_on_connect=True, loop=True)
    app.start()
    time.sleep(2.0)
    assert app.live.state.sim.t == 0.0 and not app.live.playing, "the robot started before anyone looked"
    page = _open(browser_context, app)
    try:
        page.get_by_text("running", exact=True).first.wait_for(timeout=20000)
        t0 = _t_on_page(page)
        assert wait_for(lambda: _t_on_page(page) > t0 + 0.3, 20), "the page's clock does not advance"
        x0 = app.live.state.sim.x[0]
        assert wait_for(lambda: abs(app.live.state.sim.x[0] - x0) > 0.05, 10), "the robot does not move"
        assert app.live.panels.simulation.loop.value is True

        # Top view: the page's camera looks straight down; Reset view: back to the default view
        page.get_by_text("View", exact=True).first.click()  # the View folder starts folded
        cam = next(iter(app.server.get_clients().values())).camera
        _button(page, app.live.panels.view.top_view).click()
        W, D = app.live.scene.room
        assert wait_for(lambda: cam.position[2] > max(W, D) * 0.5
                        and np.hypot(*(np.asarray(cam.position)[:2] - np.asarray(cam.look_at)[:2])) < 0.1, 15)
        _button(page, app.live.panels.view.reset_view).click()
        pos, look = front_view(app.live.scene.room)
        assert wait_for(lambda: np.allclose(cam.position, pos, atol=1e-3) and np.allclose(cam.look_at, look, atol=1e-3),
                        15)
        _type_hostile_values(page, app, caplog, capfd)
    finally:
        _close(page, app)


def test_map_outcomes_then_export(browser_context):
    """Map outcomes paints the floor, a click on a cell moves the start; the three Export buttons
    deliver real downloads (run .csv, map .npz, picture .png)."""
    app = make_app()
    page = _open(browser_context, app)
    try:
        panel = app.lab.map
        _expand(page, "Map")
        panel.grid.value = 8
        panel.headings.value = 2
        _button(page, panel.run_button).click()
        page.get_by_text(re.compile(r"\d+ starts: \d+% reached, \d+% entered, \d+% left the room")).first.wait_for(
            timeout=120000)
        m = panel.map
        assert m is not None and m.n == 8
        assert panel._cells is not None and panel._cells.visible

        # the painted floor, seen from above: hiding the map changes a large part of the canvas
        from PIL import Image

        from ispace_viz.app.draw.camera import top_view

        cam = next(iter(app.server.get_clients().values())).camera
        pos, look = top_view(app.live.scene.room, cam.fov, cam.aspect)
        cam.position, cam.look_at = tuple(pos), tuple(look)

        def canvas():
            time.sleep(2.5)
            png = page.locator("canvas").first.screenshot()
            return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

        shown = canvas()
        panel.show.value = False
        hidden = canvas()
        panel.show.value = True
        changed = np.abs(shown - hidden).max(-1) > 40
        assert changed.mean() > 0.1, f"the map changes only {changed.mean():.1%} of the canvas"
        W = app.live.scene.room[0]

        # click one free cell (away from the gizmos): the start pose moves to its centre
        project = _projector(app, page)
        free = np.argwhere(m.free)
        gizmo_pts = [app.live.scene.goal, app.live.scene.robot.start, *[z.center for z in app.live.scene.obstacles]]
        far = max(free, key=lambda ij: min(np.hypot(m.xs[ij[0]] - p[0], m.ys[ij[1]] - p[1]) for p in gizmo_pts)
                  - 0.3 * abs(m.xs[ij[0]] - W / 2))
        i, j = int(far[0]), int(far[1])
        page.mouse.click(*project([m.xs[i], m.ys[j], 0.006]))
        assert wait_for(lambda: app.live.scene.robot.start == pytest.approx((m.xs[i], m.ys[j])), 15), \
            f"start not moved to cell {i, j}: {app.live.scene.robot.start}"

        with app.live.state.lock:
            app.live.state.sim.step(300)
        app.live.push(full=True)
        ex = app.lab.export
        _expand(page, "Export")
        with page.expect_download(timeout=30000) as dl:
            _button(page, ex.run_button).click()
        text = open(dl.value.path()).read()
        header, *rows = text.splitlines()
        assert dl.value.suggested_filename == "two_ellipses_passage_run.csv"
        assert header.startswith("t,x,y,phi,theta,v,sigma") and len(rows) == len(app.live.state.sim.trajectory())

        with page.expect_download(timeout=30000) as dl:
            _button(page, ex.map_button).click()
        with np.load(dl.value.path()) as z:
            assert z["starts"].shape[1] == 3 and z["cell"].shape == (8, 8)

        with page.expect_download(timeout=90000) as dl:
            _button(page, ex.picture_button).click()

        img = np.asarray(Image.open(dl.value.path()).convert("RGB")).astype(int)
        assert img.shape[0] > 200 and img.shape[1] > 200
        assert img.std() > 10 and np.unique(img.reshape(-1, 3) // 16, axis=0).shape[0] > 20, "blank picture"
    finally:
        _close(page, app)


def _switches(text: str) -> int:
    return int(re.search(r"· (\d+) switches", text).group(1))


def test_compare_delta_0_vs_03_shows_fig8a_vs_8b(browser_context):
    app = make_app()
    page = _open(browser_context, app)
    try:
        panel = app.lab.compare
        assert app.live.scene.field.boundary_layer == pytest.approx(0.3)
        _expand(page, "Compare")
        assert panel.param.key == "boundary_layer" and float(panel.b_value.value) == 0.0
        app.live.panels.simulation.time_scale.value = 10.0
        _button(page, panel.compare_button).click()
        line_a = page.get_by_text(re.compile(r"^A: δ = 0\.3 m — ")).first
        line_b = page.get_by_text(re.compile(r"^B: δ = 0 m — ")).first
        line_a.wait_for(timeout=20000)
        line_b.wait_for(timeout=20000)
        assert not app.live.view.root.visible and panel.showing
        t_goal = run(panel.sims["A"].scene).t[-1]  # A's headless run gives the time its line must show
        page.get_by_text(re.compile(rf"^A: δ = 0\.3 m — reached the goal at {t_goal:.2f} s")).first.wait_for(
            timeout=60000)
        time.sleep(0.5)
        a, b = line_a.inner_text(), line_b.inner_text()
        # Fig 8b vs 8a: the boundary layer gets through; the hard switch is still held on the line (with
        # the steering guard it turns in place there: 18 switches by A's 15.5 s, 84 by the timeout,
        # against A's 8 — the unit test checks the full counts against headless runs)
        assert "reached the goal" not in b and _switches(b) > _switches(a), (a, b)
        assert "min clearance" in a and "min clearance" in b
        _button(page, panel.back_button).click()
        assert wait_for(lambda: not panel.showing and app.live.view.root.visible, 15)
    finally:
        _close(page, app)
