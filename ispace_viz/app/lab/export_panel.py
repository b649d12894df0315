"""The "Export" folder: the live run as ``.csv``, the outcome map as ``.npz``, a picture of the view.

* **Download run (.csv)** — the live record since the last reset, the columns of
  ``ispace-viz run --out run.csv`` (:meth:`ispace_viz.core.run.sim.Trajectory.save`).
* **Download map (.npz)** — :meth:`ispace_viz.app.lab.outcome_map.OutcomeMap.save_npz` of the last map.
* **Save picture (.png)** — the clicking browser renders its own current view
  (``ClientHandle.get_render``) and gets it back as a PNG download.
"""

from __future__ import annotations

import io
import logging
import os
import tempfile
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from ispace_viz.app.draw.target import Target
from ispace_viz.core.run.sim import Trajectory

log = logging.getLogger(__name__)

#: Longest side of the saved picture, px (the browser renders at most its own viewport).
PICTURE_MAX_PX = 1920
RENDER_TIMEOUT_S = 30.0


def trajectory_csv(traj: Trajectory) -> bytes:
    """The bytes ``Trajectory.save("….csv")`` writes (the ``run --out`` columns, one row per step)."""
    fd, path = tempfile.mkstemp(suffix=".csv")
    os.close(fd)
    try:
        traj.save(path)
        with open(path, "rb") as f:
            return f.read()
    finally:
        os.unlink(path)


def png_bytes(image: np.ndarray) -> bytes:
    """(H, W, 3|4) uint8 image → RGB PNG bytes (a transparent background becomes white, as on screen)."""
    from PIL import Image

    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 4:
        a = img[..., 3:4].astype(float) / 255.0
        img = np.round(img[..., :3] * a + 255.0 * (1.0 - a)).astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(img)).save(buf, format="PNG")
    return buf.getvalue()


def picture_size(width: int, height: int) -> tuple[int, int]:
    """(width, height) of the picture: the viewport, scaled down to at most PICTURE_MAX_PX."""
    s = min(1.0, PICTURE_MAX_PX / max(width, height, 1))
    return max(1, int(width * s)), max(1, int(height * s))


class ExportPanel:
    """The Export folder.

    Args:
        target: where the folder goes (the server, or one client in per-client mode).
        live_run: returns (scene name, the live Trajectory) — called when Download run is clicked.
        outcome_map: returns the last OutcomeMap or None.
    """

    def __init__(self, target: Target, live_run: Callable[[], tuple[str, Trajectory]],
                 outcome_map: Callable[[], Any]) -> None:
        self.target = target
        self.live_run = live_run
        self.outcome_map = outcome_map
        gui = target.gui
        with gui.add_folder("Export", expand_by_default=False):
            self.run_button = gui.add_button("Download run (.csv)", icon=viser.Icon.FILE_SPREADSHEET,
                                             hint="the live run since the last reset: the columns of run --out")
            self.map_button = gui.add_button("Download map (.npz)", icon=viser.Icon.MAP,
                                             hint="the outcome map (Map folder): per-start outcomes, per-cell codes")
            self.picture_button = gui.add_button("Save picture (.png)", icon=viser.Icon.CAMERA,
                                                 hint="your browser renders the current view; it comes back as a PNG")
            self.message = gui.add_markdown("")
        self.run_button.on_click(self._run_csv)
        self.map_button.on_click(self._map_npz)
        self.picture_button.on_click(self._picture)

    def _send(self, event: viser.GuiEvent, filename: str, content: bytes) -> None:
        self.target.send_file_download(filename, content, event.client, save_immediately=True)
        self.message.content = f"sent {filename} ({len(content) / 1024:.1f} kB)"

    def _run_csv(self, event: viser.GuiEvent) -> None:
        name, traj = self.live_run()
        self._send(event, f"{name}_run.csv", trajectory_csv(traj))

    def _map_npz(self, event: viser.GuiEvent) -> None:
        m = self.outcome_map()
        if m is None:
            self.message.content = "No map yet: **Map outcomes** in the Map folder first."
            return
        self._send(event, f"{m.scene.name}_map.npz", m.save_npz())

    def _picture(self, event: viser.GuiEvent) -> None:
        client = event.client
        if client is None:
            self.message.content = "A picture needs a browser (it renders the view)."
            return
        try:
            cam = client.camera
            w, h = picture_size(int(cam.image_width), int(cam.image_height))
            self.message.content = "rendering…"
            image = client.get_render(h, w, transport_format="png", timeout=RENDER_TIMEOUT_S)
        except Exception as e:  # a closed tab or a browser that never answers: one line, nothing else
            log.info("picture failed: %s", e)
            self.message.content = f"⚠ picture failed: {type(e).__name__}: {e}"
            return
        self._send(event, "ispace_viz_view.png", png_bytes(image))
