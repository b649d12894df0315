"""Make docs/replay.png: Learn & replay on the default scene, as headless Chromium shows it.

Usage: ``python scripts/replay_screenshot.py [--out docs/replay.png] [--at 0.55] [--overlay]``.
Learns the scene through the panel (default settings), puts the Timeline at a fraction of the
replay, opens the page in Debian's Chromium through Playwright and saves the window.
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
    ap.add_argument("--out", default=str(ROOT / "docs" / "replay.png"))
    ap.add_argument("--scene", default=None)
    ap.add_argument("--at", type=float, default=0.55, help="Timeline position, fraction of the replay")
    ap.add_argument("--overlay", action="store_true", help="overlay mode (one room)")
    args = ap.parse_args()

    from ispace_viz.app.serve.factory import build_app

    app = build_app(args.scene, test_mode=True)
    ctrl = app.replay
    try:
        ctrl.learn.start()
        ctrl.learn.job.wait(600)
        if ctrl.runs is None:
            print(f"learning failed: {ctrl.learn.status.content}", file=sys.stderr)
            return 1
        print(ctrl.learn.status.content)
        ctrl.overlay.value = args.overlay
        ctrl.set_time(args.at * ctrl.runs.duration_s)
        with connected_page(app.server) as page:
            ctrl.view.fit_cameras()

            def show_timeline() -> None:
                page.get_by_role("tab", name="Learn & replay").click()
                page.get_by_text("Timeline", exact=True).first.scroll_into_view_if_needed()

            settle_and_save(page, args.out, 5.0, before=show_timeline)  # let the scene and the plot settle
        print(f"saved {args.out}")
    finally:
        ctrl.stop()
        app.stop()
        app.server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
