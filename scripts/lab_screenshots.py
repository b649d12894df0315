"""Make docs/map.png and docs/compare.png: the outcome map and the A/B compare, as Chromium shows them.

Usage: ``python scripts/lab_screenshots.py [--grid 16] [--headings 4] [--seconds 12]``.
The map: Map outcomes on the default scene, seen from above (Top view). The compare:
δ = 0.3 m (A, the scene's value) against δ = 0 (B, paper Fig 8a), both driven ``--seconds``
simulated seconds in lockstep, then stopped for the picture (software WebGL is slow while
animating).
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
    ap.add_argument("--out-dir", default=str(ROOT / "docs"))
    ap.add_argument("--grid", type=int, default=16)
    ap.add_argument("--headings", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=12.0, help="simulated seconds of the compare runs")
    args = ap.parse_args()

    from ispace_viz.app.draw.camera import top_view
    from ispace_viz.app.serve.factory import build_app

    app = build_app(None, test_mode=True)
    try:
        lab = app.lab
        lab.map.grid.value = args.grid
        lab.map.headings.value = args.headings
        lab.map.start()
        lab.map.job.wait(600)
        print(lab.map.map.status_line())
        app.live.view.wait_idle(30)
        with connected_page(app.server) as page:
            page.get_by_role("tab", name="Lab").click()  # the Map folder is open in it: its status line shows

            def top() -> None:
                cam = next(iter(app.server.get_clients().values())).camera
                pos, look = top_view(app.live.scene.room, cam.fov, cam.aspect)
                cam.position, cam.look_at = tuple(pos), tuple(look)
                page.get_by_text("click a cell to start", exact=False).first.scroll_into_view_if_needed()

            settle_and_save(page, str(Path(args.out_dir) / "map.png"), 6.0, before=top)
            page.get_by_text("Map", exact=True).first.click()  # fold the Map, open the Compare
            page.get_by_text("Compare", exact=True).first.click()
            lab.compare.compare()
            lab.compare.stop()  # stop the lockstep thread; drive both runs to the same time here
            with lab.compare._lock:
                for sim in lab.compare.sims.values():
                    sim.step(int(round(args.seconds / sim.scene.sim.dt)))
            lab.compare._push(full=True)
            print(lab.compare.line_a.content, "|", lab.compare.line_b.content)
            settle_and_save(page, str(Path(args.out_dir) / "compare.png"), 6.0,
                            before=lambda: page.get_by_text("B: δ", exact=False).first.scroll_into_view_if_needed())
        print(f"saved {args.out_dir}/map.png and {args.out_dir}/compare.png")
    finally:
        app.stop()
        app.server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
