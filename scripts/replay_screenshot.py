"""Make docs/replay.png: Learn & replay on the default scene, as headless Chromium shows it.

Usage: ``python scripts/replay_screenshot.py [--out docs/replay.png] [--at 0.55] [--overlay]``.
Learns the scene through the panel (default settings), puts the Timeline at a fraction of the
replay, opens the page in Debian's Chromium through Playwright and saves the window.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--enable-unsafe-swiftshader"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "replay.png"))
    ap.add_argument("--scene", default=None)
    ap.add_argument("--at", type=float, default=0.55, help="Timeline position, fraction of the replay")
    ap.add_argument("--overlay", action="store_true", help="overlay mode (one room)")
    args = ap.parse_args()

    from playwright.sync_api import sync_playwright

    from ispace_viz.commands.serve import build_app

    app = build_app(args.scene, test_mode=True)
    ctrl = app.replay
    try:
        ctrl.learn.start()
        ctrl.learn.wait(600)
        if ctrl.runs is None:
            print(f"learning failed: {ctrl.learn.status.content}", file=sys.stderr)
            return 1
        print(ctrl.learn.status.content)
        ctrl.overlay.value = args.overlay
        ctrl.set_time(args.at * ctrl.runs.duration_s)
        url = f"http://127.0.0.1:{app.server.get_port()}"
        with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(tmp, executable_path="/usr/bin/chromium", headless=True,
                                                       args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 800})
            page = ctx.new_page()
            page.goto(url)
            page.wait_for_selector("canvas", timeout=30000)
            deadline = time.time() + 60
            while time.time() < deadline and not app.server.get_clients():
                time.sleep(0.2)
            ctrl.view.fit_cameras()
            close = page.locator(".mantine-Notification-closeButton")
            if close.count():
                close.first.click()
            page.get_by_text("Timeline", exact=True).first.scroll_into_view_if_needed()
            time.sleep(5.0)  # software WebGL: let the scene and the plot settle
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=args.out)
            ctx.close()
        print(f"saved {args.out}")
    finally:
        ctrl.stop()
        app.stop()
        app.server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
