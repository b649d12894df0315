"""Make docs/screenshot.png: the sandbox on the default scene, as headless Chromium shows it.

Usage: ``python scripts/screenshot.py [--out docs/screenshot.png] [--seconds 9]``. Runs the robot
for a few simulated seconds (so the trail shows), pauses it, opens the page in Debian's Chromium
through Playwright and saves the window.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _browser import connected_page, settle_and_save  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "screenshot.png"))
    ap.add_argument("--seconds", type=float, default=9.0, help="simulated seconds before the picture")
    ap.add_argument("--scene", default=None)
    args = ap.parse_args()

    from ispace_viz.app.serve.factory import build_app

    app = build_app(args.scene, test_mode=True)
    try:
        with app.live.state.lock:
            app.live.state.sim.step(int(round(args.seconds / app.live.scene.sim.dt)))
        app.live.push(full=True)
        app.live.view.wait_idle(30)
        with connected_page(app.server) as page:
            settle_and_save(page, args.out, 6.0)  # software WebGL: let the scene and the plots settle
        print(f"saved {args.out}")
    finally:
        app.stop()
        app.server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
