"""The "Compare" folder: the live scene (A) and a copy with one parameter changed (B), side by side.

**Compare** takes the room from the live sandbox (the stage pauses its loop and hides it, as for
the replay view), lays out two rooms along x (the room builders and camera framing of
:mod:`ispace_viz.app.draw`), each with its own field's arrows and switching line, and drives one
robot in each, in lockstep from the same start pose,
in real time × the sandbox's time scale. Each room has a
status line in the folder: ``A: …`` / ``B: …`` with outcome, time, switch count and minimum
clearance. When both runs have ended they start over after :data:`RESTART_AFTER_S` (as the
sandbox's Loop does). **Back to single room** removes the two rooms and shows the live one
exactly as it was (its run was only paused).
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

import numpy as np
import viser

from ispace_viz.app.draw import layers, meshes
from ispace_viz.app.draw.camera import fit_cameras
from ispace_viz.app.draw.colors import BAND_COLOR, EQ_LINE_COLOR
from ispace_viz.app.draw.rooms import add_robot, add_room, polyline_segments, room_gap
from ispace_viz.app.draw.walker_nodes import WalkerNodes
from ispace_viz.app.lab.compare import COMPARE_PARAMS, PARAMS_BY_LABEL, default_b, run_line, scenes_ab, show
from ispace_viz.app.stage import LiveRoom, Show, Stage
from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.jobs import RealTimeClock
from ispace_viz.app.support.loops import Loop
from ispace_viz.core.run.sim import ControllerMaker, Simulation, sliding_maker
from ispace_viz.core.world import Scene

log = logging.getLogger(__name__)

TAGS = ("A", "B")
COLORS = {"A": (37, 99, 235), "B": (234, 88, 12)}
POSE_HZ = 30.0
LINES_HZ = 5.0
RESTART_AFTER_S = 2.0
MAX_CATCH_UP_S = 0.1
TRAIL_POINTS = 600
#: Field arrows per side in each room (fewer than the live view's 30: two rooms share the screen).
ARROWS_PER_SIDE = 24


class ComparePanel:
    """The Compare folder, the two rooms (under ``/compare``) and the lockstep thread.

    Args:
        app: the live sandbox (A's scene, the time scale, Loop).
        stage: the room it shows in (it registers as the compare show).
        gate: the live panels' input gate (None: values are only clamped).
    """

    def __init__(self, app: LiveRoom, stage: Stage, gate: GuiGate | None = None,
                 controllers: ControllerMaker = sliding_maker) -> None:
        self.app = app
        self.controllers = controllers  # each room's controller: among walkers, its own walkers run
        self._walkers: dict[str, WalkerNodes] = {}
        self.stage = stage
        self.target = app.target
        self.gate = gate
        self.showing = False
        self.sims: dict[str, Simulation] = {}
        self.param: Control = COMPARE_PARAMS[0]
        self.error = ""
        self._nodes: dict[str, Any] = {}
        self._root: viser.FrameHandle | None = None
        self._lock = threading.RLock()
        self._loop = Loop("ispace-viz-compare", self._tick)  # the lockstep, in real time
        self._clock = RealTimeClock(MAX_CATCH_UP_S)
        self._last = self._next_pose = self._next_lines = 0.0  # the lockstep's times (its thread only)
        self._ended_at: float | None = None
        gui = self.target.gui
        scene = app.scene
        with gui.add_folder("Compare", expand_by_default=False):
            self.pick = gui.add_dropdown("Parameter", tuple(PARAMS_BY_LABEL), initial_value=self.param.label,
                                         hint="the one parameter B changes; A keeps the live scene's value")
            b = default_b(self.param, scene)
            self.b_value = gui.add_slider("B value", self.param.lo, self.param.hi, self.param.step, float(b),
                                          hint="the parameter's value in room B")
            self.b_law = gui.add_dropdown("B law", COMPARE_PARAMS[2].choices, visible=False)
            self.compare_button = gui.add_button("Compare", icon=viser.Icon.ARROWS_LEFT_RIGHT,
                                                 hint="two rooms side by side, driving in lockstep from the same start")
            self.restart_button = gui.add_button("Restart both", icon=viser.Icon.REFRESH, visible=False)
            self.back_button = gui.add_button("Back to single room", icon=viser.Icon.ARROW_BACK, visible=False)
            self.line_a = gui.add_markdown("")
            self.line_b = gui.add_markdown("")
        self.pick.on_update(lambda _: self._on_pick())
        self.compare_button.on_click(lambda _: self.compare())
        self.restart_button.on_click(lambda _: self.restart())
        self.back_button.on_click(lambda _: self.back())
        stage.register(Show.COMPARE, self)

    # ---- GUI -------------------------------------------------------------------------------
    def _on_pick(self) -> None:
        label = self.pick.value
        if self.gate is not None:
            label = self.gate.choice(self.pick, "Parameter", lambda: self.param.label)
        if label not in PARAMS_BY_LABEL:
            return
        self.param = p = PARAMS_BY_LABEL[label]
        b = default_b(p, self.app.scene)
        self.b_law.visible = bool(p.choices)
        self.b_value.visible = not p.choices
        if p.choices:
            self.b_law.value = str(b)
        else:
            self.b_value.min, self.b_value.max, self.b_value.step = p.lo, p.hi, p.step
            self.b_value.value = float(b)

    def b(self) -> float | str | None:
        """B's value through the input gate (None when refused)."""
        p = self.param
        if p.choices:
            v = self.b_law.value
            if self.gate is not None:
                return self.gate.choice(self.b_law, "B law", lambda: p.choices[0])
            return v if v in p.choices else None
        if self.gate is not None:
            return self.gate.number(self.b_value, "B value", p.lo, p.hi, lambda: default_b(p, self.app.scene))
        v = float(self.b_value.value)
        return min(max(v, p.lo), p.hi) if np.isfinite(v) else None

    # ---- show / back -----------------------------------------------------------------------
    def compare(self) -> bool:
        """Build the two rooms from the live scene and B's value and start driving them."""
        b = self.b()
        if b is None:
            return False
        live = self.app.scene
        try:
            scene_a, scene_b = scenes_ab(live, self.param, b)
            sims = {"A": Simulation(scene_a, controllers=self.controllers),
                    "B": Simulation(scene_b, controllers=self.controllers)}
        except (ValueError, ArithmeticError) as e:
            self.line_a.content = f"⚠ cannot compare: {e}"
            return False
        self._halt()
        self.stage.show(Show.COMPARE)  # the live room is taken (or the replay leaves it)
        with self._lock:
            self.sims = sims
            self.error = ""
            self._build()
            self.showing = True
            self._show_buttons(True)
            self._lines()
        self._clock = RealTimeClock(MAX_CATCH_UP_S)
        self._last = self._next_pose = self._next_lines = time.perf_counter()
        self._ended_at = None
        self._loop.start()
        return True

    def restart(self) -> None:
        with self._lock:
            for sim in self.sims.values():
                sim.reset()
            self.error = ""
        self._push(full=True)

    def back(self) -> None:
        """One click back to the single live room, exactly as it was."""
        self._halt()
        self.stage.back(Show.COMPARE)

    def leave(self) -> None:
        """The stage takes the room back (for the live room or the replay): drop the two rooms."""
        self._halt()
        with self._lock:
            if self._root is not None:
                self._root.remove()
                self._root = None
            self._nodes = {}
            self._walkers = {}
            self.showing = False
            self._show_buttons(False)
            if self.sims:  # the lines stay as the last compare's result, no longer "running"
                self._lines(stopped=True)

    def forget(self, scene: Scene) -> None:
        """Another scene was loaded (the stage has already taken the room back): the A:/B: lines
        and B's value were the old scene's — cleared, and B's default for the new one."""
        self._halt()
        with self._lock:
            self.sims = {}
            self.error = ""
            self.line_a.content = self.line_b.content = ""
        self._on_pick()

    def reframe(self) -> None:
        with self._lock:
            if self._nodes:
                self._fit()

    def _show_buttons(self, showing: bool) -> None:
        self.back_button.visible = self.restart_button.visible = showing
        self.compare_button.label = "Compare again" if showing else "Compare"

    def _halt(self) -> None:
        self._loop.stop(timeout=5.0)

    def stop(self) -> None:
        self._halt()

    # ---- scene nodes -----------------------------------------------------------------------
    def offset(self, i: int) -> np.ndarray:
        sc = self.sims["A"].scene
        return np.array([i * (sc.room[0] + room_gap(sc)), 0.0, 0.0])

    def _build(self) -> None:
        sc = self.target.scene
        with self.target.atomic():
            if self._root is not None:
                self._root.remove()
            self._walkers = {}
            self._root = sc.add_frame("/compare", show_axes=False)
            for i, tag in enumerate(TAGS):
                sim = self.sims[tag]
                s = sim.scene
                base = f"/compare/room{i}"
                sc.add_frame(base, show_axes=False, position=self.offset(i))
                add_room(self.target, f"{base}/room", s)
                W, D = s.room
                sc.add_label(f"{base}/label", f"{tag}: {show(self.param, self.param.get(s))}",
                             position=(W / 2, D + 0.25, 0.05), anchor="bottom-center", font_screen_scale=1.4)
                # each room's own field: where B's arrows differ from A's is why B drives otherwise
                arrows, colors = layers.compute_arrow_segments(sim.field, s.room, ARROWS_PER_SIDE)
                sc.add_line_segments(f"{base}/arrows", arrows, colors, thickness=1.3, thickness_units="screen")
                line, band = layers.equidistant_line_segments(sim.field, s.room)
                if line.shape[0]:
                    sc.add_line_segments(f"{base}/equidistant", line, EQ_LINE_COLOR, thickness=2.5,
                                         thickness_units="screen")
                if band.shape[0]:
                    sc.add_line_segments(f"{base}/band", band, BAND_COLOR, thickness=1.2, thickness_units="screen")
                robot, body, front = add_robot(self.target, f"{base}/robot", COLORS[tag], s.robot.wheelbase)
                trail = sc.add_line_segments(f"{base}/trail", polyline_segments(np.array([s.robot.start]), 0.04),
                                             COLORS[tag], thickness=3.0, thickness_units="screen")
                self._nodes[tag] = (robot, front, trail)
                if s.walkers:
                    self._walkers[tag] = WalkerNodes(self.target, f"{base}/walkers")
                    self._walkers[tag].build(s.walkers)
        self._fit()
        self._push(full=True)

    def _fit(self) -> None:
        """Frame both rooms."""
        W, D = self.sims["A"].scene.room
        fit_cameras(self.target, np.zeros(3), self.offset(1) + np.array([W, D, 0.0]))

    def _push(self, full: bool) -> None:
        """Poses (and with ``full`` trails and run lines) of both rooms. Under the lock only O(1)
        record snapshots are taken; the copies are made outside it. The node writes hold the lock
        too (rooms are rebuilt under it: a removed handle is never written)."""
        records = {}
        walkers: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        with self._lock:
            if not self._nodes:
                return
            poses = {}
            for tag, sim in self.sims.items():
                steer = sim.last_steering
                theta = steer[0] if steer is not None else 0.0
                poses[tag] = (float(sim.x[0]), float(sim.y[0]), float(sim.phi[0]), theta)
                crowd = getattr(sim.controller, "crowd", None)
                if crowd is not None and tag in self._walkers:
                    walkers[tag] = (crowd.pos.copy(), crowd.phi.copy())
                if full:
                    records[tag] = sim.live_record()
        trails = {}
        for tag, record in records.items():
            traj = record.trajectory()
            stride = max(1, int(np.ceil(len(traj) / TRAIL_POINTS)))
            xy = np.stack([traj.x[::stride], traj.y[::stride]], -1)
            trails[tag] = (np.vstack([xy, [[traj.x[-1], traj.y[-1]]]]), traj)
        with self._lock, self.target.atomic():
            for tag, (x, y, phi, theta) in poses.items():
                if tag not in self._nodes:
                    continue
                robot, front, trail = self._nodes[tag]
                robot.position = (x, y, 0.0)
                robot.wxyz = meshes.yaw_wxyz(phi)
                front.wxyz = meshes.yaw_wxyz(theta if np.isfinite(theta) else 0.0)
                if tag in trails:
                    trail.points = polyline_segments(trails[tag][0], 0.04)
                if tag in walkers:
                    self._walkers[tag].update(*walkers[tag])
        if full:
            self._lines({tag: t for tag, (_, t) in trails.items()})

    def _lines(self, trajs: dict | None = None, stopped: bool = False) -> None:
        trajs = trajs or {}
        with self._lock:
            if not self.sims:
                return
            texts = [run_line(tag, self.param, self.sims[tag].scene, self.sims[tag], trajs.get(tag), stopped)
                     for tag in TAGS]
        if self.error:
            texts[1] += f"  \n⚠ stopped: {self.error}"
        self.line_a.content, self.line_b.content = texts

    # ---- lockstep loop ---------------------------------------------------------------------
    def _tick(self) -> float | None:
        """One step of the lockstep loop (its thread only); the seconds until the next one."""
        now = time.perf_counter()
        elapsed, self._last = now - self._last, now
        try:
            with self._lock:
                sims = list(self.sims.values())
                dt = sims[0].scene.sim.dt
                if not self.error:
                    scale = float(self.app.time_scale)
                    n = self._clock.owed(elapsed, dt, scale)
                    if n:
                        t0 = time.perf_counter()
                        for sim in sims:  # lockstep: the same number of steps for both
                            sim.step(n)
                        self._clock.stepped(n, n, dt, scale, time.perf_counter() - t0)
                done = all(sim.done for sim in sims)
            if done and not self.error:
                self._ended_at = now if self._ended_at is None else self._ended_at
                if now - self._ended_at >= RESTART_AFTER_S and self.app.loop:
                    self.restart()
                    self._ended_at = None
            else:
                self._ended_at = None
            if now >= self._next_pose:
                full = now >= self._next_lines
                self._push(full=full)
                self._next_pose = now + 1.0 / POSE_HZ
                if full:
                    self._next_lines = now + 1.0 / LINES_HZ
        except Exception as e:  # shown in the folder; the thread waits for Restart / Compare again
            if not self.error:
                log.exception("compare loop failed")
            self.error = f"{type(e).__name__}: {e}"
            try:
                self._lines()
            except Exception:
                pass
        return 0.005
