"""Server-side timing of the slider → 50×50 arrows path on a real sandbox (for docs/app.live.md).

Moved here from ``ispace_viz/app/perf.py``: it measures the app, the app does not use it.
``python scripts/time_slider_arrows.py`` prints the numbers.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from ispace_viz.app.draw import layers
from ispace_viz.app.serve.factory import build_app


def measure_slider_to_arrows(scene_path: str | Path | None = None, n: int = 50, repeats: int = 40) -> dict:
    """Median/p90 milliseconds of a δ slider change on a real (headless) sandbox, n×n arrows.

    Returns:
        {"scene", "n", "arrows_ms": build_field + compute_arrow_segments (the pure function),
         "arrows_sent_ms": the same plus writing the arrow handle inside ``server.atomic()``,
         "slider_callback_ms": ``slider.value = v`` until its callback returned (new scene,
         field, sim, arrows sent, zones, status and plots pushed; slow layers are queued)}.
    """
    app = build_app(scene_path, port=0, test_mode=True)
    try:
        app.live.view.arrow_density = n
        app.live.refresh_layers()
        app.live.view.wait_idle(30)
        slider = app.live.panels.sliders["boundary_layer"]
        values = np.linspace(0.1, 0.5, repeats)
        pure, sent, callback = [], [], []
        for v in values:
            sc = app.live.scene
            new = dataclasses.replace(sc, field=dataclasses.replace(sc.field, boundary_layer=float(v) + 0.001))
            t0 = time.perf_counter()
            field = new.build_field()
            pts, cols = layers.compute_arrow_segments(field, new.room, n, app.live.view.color_mode)
            t1 = time.perf_counter()
            with app.server.atomic():
                app.live.view.arrows.points = pts
                app.live.view.arrows.colors = cols
            t2 = time.perf_counter()
            slider.value = float(v)
            t3 = time.perf_counter()
            pure.append(t1 - t0)
            sent.append(t2 - t0)
            callback.append(t3 - t2)
            app.live.view.wait_idle(30)  # do not let the queued slow layers overlap the next sample

        def stats(xs: list[float]) -> dict:
            a = np.array(xs[2:]) * 1e3  # the first calls warm caches
            return {"median": float(np.median(a)), "p90": float(np.percentile(a, 90))}

        return {"scene": app.live.scene.name, "n": n, "arrows_ms": stats(pure), "arrows_sent_ms": stats(sent),
                "slider_callback_ms": stats(callback)}
    finally:
        app.stop()
        app.server.stop()
