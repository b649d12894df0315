"""Export: the run .csv has the `run --out` columns and values; the picture PNG is the rendered image."""

from __future__ import annotations

import io

import numpy as np
import pytest

from ispace_viz.app.lab.export_panel import picture_size, png_bytes, trajectory_csv
from ispace_viz.core.run.sim import Trajectory, run
from ispace_viz.scene import load_scene
from tests.conftest import scene_path


def test_run_csv_is_what_run_out_writes(tmp_path):
    sc = load_scene(scene_path("two_ellipses_passage")).scene
    traj = run(sc)
    data = trajectory_csv(traj)
    header, *rows = data.decode().splitlines()
    assert header.split(",") == list(Trajectory.ARRAYS) and len(rows) == len(traj)
    traj.save(str(tmp_path / "ref.csv"))
    assert data == (tmp_path / "ref.csv").read_bytes()
    table = np.loadtxt(io.BytesIO(data), delimiter=",", skiprows=1)
    assert table[-1, 0] == pytest.approx(traj.t[-1]) and table[:, 1] == pytest.approx(traj.x, rel=1e-9)


def test_png_composites_transparency_on_white():
    from PIL import Image

    rgba = np.zeros((4, 6, 4), np.uint8)
    rgba[0, 0] = (255, 0, 0, 255)
    img = np.asarray(Image.open(io.BytesIO(png_bytes(rgba))))
    assert img.shape == (4, 6, 3) and tuple(img[0, 0]) == (255, 0, 0) and tuple(img[1, 1]) == (255, 255, 255)
    assert picture_size(3840, 2160) == (1920, 1080) and picture_size(1024, 640) == (1024, 640)


def test_export_folder_on_the_live_sandbox(app):
    with app.live.state.lock:
        app.live.state.sim.step(200)
    panel = app.lab.export
    class Ev:
        client = None
    panel._run_csv(Ev())
    assert panel.message.content.startswith("sent two_ellipses_passage_run.csv")
    panel._map_npz(Ev())
    assert "No map yet" in panel.message.content
    panel._picture(Ev())
    assert "needs a browser" in panel.message.content
