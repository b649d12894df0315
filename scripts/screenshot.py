"""Make docs/screenshot.png: the sandbox on the default scene, as headless Chromium shows it.

Usage: ``python scripts/screenshot.py [--out docs/screenshot.png] [--seconds 9]``. Runs the robot
for a few simulated seconds (so the trail shows), pauses it, opens the page in Debian's Chromium
through Playwright and saves the window.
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
    ap.add_argument("--out", default=str(ROOT / "docs" / "screenshot.png"))
    ap.add_argument("--seconds", type=float, default=9.0, help="simulated seconds before the picture")
    ap.add_argument("--scene", default=None)
    args = ap.parse_args()

    from playwright.sync_api import sync_playwright

    from ispace_viz.commands.serve import build_app

    app = build_app(args.scene, test_mode=True)
    try:
        with app.lock:
            app.sim.step(int(round(args.seconds / app.scene.sim.dt)))
        app.push(full=True)
        app.view.wait_idle(30)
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
            close = page.locator(".mantine-Notification-closeButton")
            if close.count():
                close.first.click()
            time.sleep(6.0)  # software WebGL: let the scene and the plots settle
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=args.out)
            ctx.close()
        print(f"saved {args.out}")
    finally:
        app.stop()
        app.server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
