"""The "Map" folder: outcomes of the live scene from a grid of starts, painted on the floor.

**Map outcomes** sweeps the live scene (:func:`ispace_viz.app.lab.outcome_map.map_outcomes`, the
batch engine) in a worker thread with a progress bar and **Cancel**, while the live robot keeps
driving. The result is one coloured quad per free cell just above the floor (time to goal as a
colour scale; timeout, entered and left-the-room in their own colours) and the status line
"N starts: X% reached, Y% entered, Z% left the room". Clicking a cell moves the robot's start
pose there (the robot starts over). Any scene change other than the start pose marks the map
stale (dimmed, and the status says so) until it is mapped again; loading another scene removes it
(:meth:`MapPanel.forget`). The Export folder downloads it.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

import numpy as np
import viser

from ispace_viz.app.draw import legend
from ispace_viz.app.lab.outcome_map import (
    OUTCOME_COLORS,
    TIME_STOPS,
    MapCancelled,
    OutcomeMap,
    map_outcomes,
    same_map_scene,
)
from ispace_viz.app.stage import LiveRoom
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.jobs import Job
from ispace_viz.core.world import Scene

log = logging.getLogger(__name__)

#: Height of the map quads above the floor, m (over the floor grid, under the arrows and trail).
MAP_Z = 0.006
#: Grid cells per side and headings per cell.
GRID = Control("grid", "Grid (cells per side)", 4, 40, 1, default=12, integer=True,
               hint="n×n start cells over the room (none in a zone or at the goal)")
HEADINGS = Control("headings", "Headings per cell", 1, 8, 1, default=4, integer=True,
                   hint="start headings 0, 360/K, … degrees from every cell")
PROGRESS_HZ = 10.0


def map_image(m: OutcomeMap, stale: bool = False, px_per_cell: int | None = None) -> np.ndarray:
    """(n·p, n·p, 4) RGBA picture of the map: p pixels per cell, a transparent seam between cells,
    transparent where a cell has no starts; a stale map is drawn at a third of its opacity."""
    p = px_per_cell or max(4, min(32, 256 // m.n))
    rgb = np.repeat(np.repeat(m.colors().transpose(1, 0, 2), p, 0), p, 1)  # [j, i] → row = y, column = x
    alpha = np.repeat(np.repeat((m.cell.T > 0).astype(np.uint8) * (85 if stale else 255), p, 0), p, 1)
    seam = (np.arange(m.n * p) % p) == 0
    alpha[seam, :] = 0
    alpha[:, seam] = 0
    return np.dstack([rgb, alpha]).astype(np.uint8)


def map_legend_rows(m: OutcomeMap) -> tuple[legend.Row, ...]:
    """The map's colour bar (time to goal, s, over the range of this map) and its other colours."""
    rng = m.time_range()
    stops = tuple(tuple(int(c) for c in s) for s in TIME_STOPS)
    if rng is not None:
        lo, hi = rng
        bar = legend.Row("bar", "time to goal (s), mean of a cell's headings", stops,
                         (f"{lo:.1f}", f"{(lo + hi) / 2:.1f}", f"{hi:.1f}"))
    else:
        bar = legend.Row("swatch", "no start reached the goal", stops[:1])
    names = {"timeout": "timeout (still driving at the duration)", "entered": "entered a security zone",
             "left_room": "left the room"}
    return (bar, *(legend.Row("swatch", names[k], (OUTCOME_COLORS[k],)) for k in ("timeout", "entered", "left_room")))


class MapPanel:
    """The Map folder, its worker and the painted cells (under ``/live/map``).

    Args:
        app: the live sandbox (the scene mapped; a clicked cell becomes its start pose).
        gate: the live panels' input gate (None: values are only clamped).
    """

    def __init__(self, app: LiveRoom, gate: GuiGate | None = None) -> None:
        self.app = app
        self.target = app.target
        self.gate = gate
        self.map: OutcomeMap | None = None
        self.stale = False
        self.error = ""
        self._generation = 0  # +1 for every other scene: a sweep of an older one is dropped
        self.job = Job("ispace-viz-map", progress_interval_s=1.0 / PROGRESS_HZ)
        self._cells: viser.ImageHandle | None = None
        self._root: viser.FrameHandle | None = None  # /live/map: everything the map draws is under it
        self.legend_node: viser.ImageHandle | None = None  # the colour bar on the floor, in every picture
        self._lock = threading.RLock()
        gui = self.target.gui
        with gui.add_folder("Map"):
            self.grid = GRID.slider(gui)
            self.headings = HEADINGS.slider(gui)
            self.run_button = gui.add_button("Map outcomes", icon=viser.Icon.MAP,
                                             hint="run the live scene from every start (batch engine, background)")
            self.cancel_button = gui.add_button("Cancel", icon=viser.Icon.X, visible=False, color="red")
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.status = gui.add_markdown(self._no_map(app.scene))
            self.legend = gui.add_markdown("", visible=False)
            self.show = gui.add_checkbox("Show map", True, visible=False)
        self.run_button.on_click(lambda _: self.start())
        self.cancel_button.on_click(lambda _: self.job.cancel())
        self.show.on_update(lambda _: self._on_show())

    # ---- running ---------------------------------------------------------------------------
    def _count(self, handle: Any, control: Control) -> int:
        if self.gate is None:
            return int(control.clip(int(handle.value)))
        v = control.admit(self.gate, handle, lambda: int(control.default))
        return int(v if v is not None else control.default)

    def start(self) -> bool:
        """Start a sweep of the live scene in the background (False if one is running)."""
        return self.job.start(self._work, self._prepare)

    @staticmethod
    def _no_map(scene: Scene) -> str:
        return f"No map of *{scene.name}* yet: **Map outcomes** sweeps the live scene."

    def _prepare(self) -> tuple[Scene, int, int, int]:
        n = self._count(self.grid, GRID)
        k = self._count(self.headings, HEADINGS)
        scene = self.app.scene
        self.error = ""
        self.run_button.disabled = True
        self.cancel_button.visible = True
        self.progress.value = 0.0
        self.progress.visible = True
        self.status.content = f"Mapping {n}×{n} cells × {k} heading(s) of *{scene.name}*…"
        return scene, n, k, self._generation

    def _work(self, scene: Scene, n: int, k: int, generation: int) -> None:
        def progress(fraction: float, running: int) -> None:
            if self.job.cancelled:
                raise MapCancelled
            if self.job.progress_due(fraction):
                self.progress.value = float(np.clip(100.0 * fraction, 0.0, 100.0))

        t0 = time.perf_counter()
        try:
            result = map_outcomes(scene, n, k, progress)
        except MapCancelled:
            if generation != self._generation:  # another scene came: forget() has said so
                self._done()
                return
            self.status.content = ("Cancelled." + (" The map shown is the previous one." if self.map is not None
                                                   else ""))
            self._done()
            return
        except Exception as e:  # a failed sweep is one line in the folder; the sandbox keeps running
            log.exception("outcome map failed")
            self.error = f"{type(e).__name__}: {e}"
            self.status.content = f"⚠ Map failed: {self.error}"
            self._done()
            return
        wall = time.perf_counter() - t0
        with self._lock:
            if generation != self._generation:  # mapped the scene before the one loaded since
                self._done()
                return
            self.map = result
            self.stale = not same_map_scene(result.scene, self.app.scene)
            self._paint()
            self._describe(wall)
        self._done()

    def _done(self) -> None:
        self.progress.visible = False
        self.cancel_button.visible = False
        self.run_button.disabled = False

    # ---- drawing ---------------------------------------------------------------------------
    def _paint(self) -> None:
        m = self.map
        assert m is not None
        if self._cells is not None:
            self._cells.remove()
            self._cells = None
        W, D = m.scene.room
        if self._root is None:
            self._root = self.target.scene.add_frame("/live/map", show_axes=False)
        # An unlit image lying on the floor shows the cell colours as they are (a lit mesh facing the
        # key light washes them out). Pixel row r is y, column c is x (viser's image plane).
        self._cells = self.target.scene.add_image(
            "/live/map/cells", map_image(m, self.stale), W, D, format="png", position=(W / 2, D / 2, MAP_Z),
            cast_shadow=False, receive_shadow=False, visible=self._wanted())
        self._cells.on_click(self._on_click)
        rows = map_legend_rows(m)
        stale = " — STALE: the scene changed" if self.stale else ""
        image = legend.legend_image(rows, f"Outcome map of {m.scene.name}: a cell shows its worst heading{stale}")
        x0, y_top, width = legend.legend_rects(m.scene.room)["map"]
        depth = width * image.shape[0] / image.shape[1]
        self.legend_node = self.target.scene.add_image(
            "/live/map/legend", image, width, depth, format="png", position=(x0 + width / 2, y_top - depth / 2, 0.004),
            cast_shadow=False, receive_shadow=False, visible=self._wanted())
        self.show.visible = True

    def _wanted(self) -> bool:
        return bool(self.show.value) if isinstance(self.show.value, bool) else True

    def _describe(self, wall_s: float | None = None) -> None:
        m = self.map
        if m is None:
            return
        n, k = m.n, m.headings.size
        took = f" in {wall_s:.1f} s" if wall_s is not None else ""
        lines = [f"**{m.status_line()}**", f"{n}×{n} cells × {k} heading(s) of '{m.scene.name}'{took}; "
                 "click a cell to start the robot there."]
        if self.stale:
            lines.insert(0, "⚠ **Stale:** the scene changed since this map — **Map outcomes** again.")
        self.status.content = "  \n".join(lines)
        rng = m.time_range()
        scale = (f"time to goal {rng[0]:.1f} s (yellow) → {rng[1]:.1f} s (dark blue)" if rng is not None
                 else "no cell reached the goal")
        self.legend.content = (f"{scale} · grey: timeout · red: entered a zone · magenta: left the room  \n"
                               "(a cell shows the worst of its headings)")
        self.legend.visible = True

    def _on_show(self) -> None:
        if self._cells is not None:
            self._cells.visible = self.legend_node.visible = self._wanted()

    # ---- clicks and staleness --------------------------------------------------------------
    def _on_click(self, event: Any) -> None:
        o = np.asarray(event.ray_origin, float)
        d = np.asarray(event.ray_direction, float)
        if not (np.isfinite(o).all() and np.isfinite(d).all()) or abs(d[2]) < 1e-9:
            return
        s = (MAP_Z - o[2]) / d[2]
        if s <= 0:
            return
        p = o + s * d
        self.start_at(float(p[0]), float(p[1]))

    def start_at(self, x: float, y: float) -> bool:
        """Move the robot's start to the centre of the mapped cell under floor point (x, y)."""
        m = self.map
        if m is None:
            return False
        ij = m.cell_at(x, y)
        if ij is None or not m.free[ij]:
            return False
        cx, cy = float(m.xs[ij[0]]), float(m.ys[ij[1]])
        return self.app.update_scene(lambda s: s.with_start(cx, cy, s.robot.heading), restart=True)

    def on_scene_changed(self, scene: Scene) -> None:
        """Scene listener: a change other than the start pose makes the map stale (and back)."""
        with self._lock:
            if self.map is None:
                return
            stale = not same_map_scene(self.map.scene, scene)
            if stale != self.stale:
                self.stale = stale
                if self._cells is not None:
                    self._paint()
                self._describe()

    def forget(self, scene: Scene) -> None:
        """Another scene was loaded: remove the old scene's map (cells, legend), cancel a sweep
        still running on it, and say that the new scene has no map yet."""
        with self._lock:
            self._generation += 1
            self.job.cancel()
            if self._root is not None:
                self._root.remove()  # the cells and the colour bar with it
            self._root = self._cells = self.legend_node = None
            self.map = None
            self.stale = False
            self.error = ""
            self.legend.visible = False
            self.show.visible = False
            self.status.content = self._no_map(scene)

    def stop(self) -> None:
        self.job.stop(10.0)
