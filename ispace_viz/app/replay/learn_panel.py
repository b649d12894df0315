"""The "Learn & replay" GUI folder: learner parameters, Learn / Cancel, progress.

Parameters are declared once (:data:`LEARN_PARAMS`: Controls — name, label with unit, range) and the GUI is
generated from them; defaults come from ``LearnConfig()`` and the scene file's ``[learn]`` table.
Learn runs ``learn_scene`` on a snapshot of the live scene in a worker thread: the live loop and
the GUI stay responsive, the progress bar follows the learner's progress callback, and Cancel
sets the ``threading.Event`` the learner polls.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from typing import Any

import viser

from ispace_viz.app.support.controls import Control
from ispace_viz.app.support.jobs import Job
from ispace_viz.core.world import Scene
from ispace_viz.learn.pipeline import Cancelled, LearnConfig, LearnResult, learn_scene
from ispace_viz.learn.teachers import TEACHERS

log = logging.getLogger(__name__)


#: The learner's settings as GUI controls (``key`` = the ``LearnConfig`` field).
LEARN_PARAMS: tuple[Control, ...] = (
    Control("starts", "Start poses", 1, 24, 1, integer=True,
            hint="teacher runs: the scene's start plus N−1 seeded others"),
    Control("Z", "Z scan lines", 4, 64, 1, integer=True, hint="range-scan lines per traced pose"),
    Control("J", "J fuzzy sets", 2, 12, 1, integer=True,
            hint="triangular memberships on [0, R_max] (Ruspini partition)"),
    Control("r_max", "R_max (m)", 0.5, 10.0, 0.1, hint="range-scan clip distance, m"),
    Control("noise", "Tracking noise (m)", 0.0, 0.2, 0.005, hint="Gaussian noise on the traced positions, m"),
)
RIDGE = Control("ridge", "Ridge λ", 0.0, 1e6, 1e-4, hint="ridge regularisation of the least-squares fits")
SEED = Control("seed", "Seed", 0, 2**31 - 1, 1, integer=True, hint="start poses and tracking noise")


def learn_table(scene_raw: dict | None) -> dict[str, Any]:
    """The ``LearnConfig`` fields a scene file's ``[learn]`` table sets (unknown keys dropped)."""
    table = scene_raw.get("learn", {}) if isinstance(scene_raw, dict) else {}
    names = {f.name for f in dataclasses.fields(LearnConfig)}
    return {k: v for k, v in table.items() if k in names} if isinstance(table, dict) else {}


def learn_defaults(scene_raw: dict | None) -> LearnConfig:
    """``LearnConfig()`` overridden by a scene file's ``[learn]`` table (an invalid table is ignored)."""
    try:
        cfg = dataclasses.replace(LearnConfig(), **learn_table(scene_raw))
        cfg.validate()
        return cfg
    except (TypeError, ValueError):
        return LearnConfig()


def show_started(progress: Any, status: Any, line: str) -> None:
    """A job's progress bar at 0 and its first status line (viser progress bar, markdown)."""
    progress.value = 0.0
    progress.visible = True
    status.content = line


def show_progress(progress: Any, status: Any, fraction: float, message: str) -> None:
    """A job's progress: the bar at ``fraction`` (0–1) and the message with its percentage."""
    progress.value = float(min(max(fraction, 0.0), 1.0) * 100.0)
    status.content = f"{message} ({fraction * 100:.0f} %)"


class LearnPanel:
    """GUI folder driving ``learn_scene`` in a worker thread.

    Args:
        gui: the GUI API to add the folder to (the server's, or one client's).
        get_scene: returns a snapshot of the live scene (called when Learn is pressed).
        on_result: called (in the worker thread) with the result and the wall time in seconds.
        defaults: initial parameter values.
    """

    def __init__(self, gui: viser.GuiApi, get_scene: Callable[[], Scene],
                 on_result: Callable[[LearnResult, float], None], defaults: LearnConfig | None = None,
                 order: float | None = None) -> None:
        self._get_scene = get_scene
        self._on_result = on_result
        #: The worker (at most ~20 progress updates a second: the browser needs no more).
        self.job = Job("ispace-learn", progress_interval_s=0.05)
        #: The learner's per-phase timings of the last finished Learn.
        self.last_timings: dict = {}
        cfg = defaults or LearnConfig()
        self.folder = gui.add_folder("Learn & replay", order=order)
        with self.folder:
            self.teacher = gui.add_dropdown("Teacher", TEACHERS, initial_value=cfg.teacher if cfg.teacher in TEACHERS
                                            else TEACHERS[0], hint="the guiding style the Intelligent Space traces")
            self.learn_button = gui.add_button("Learn", icon=viser.Icon.BRAIN,
                                               hint="trace the teacher, fit PBG and VFB, replay both")
            self.cancel_button = gui.add_button("Cancel", disabled=True, color="red")
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.status = gui.add_markdown("Learn the live scene's behaviour, then scrub the replays.")
            # collapsed: the Timeline that opens after Learn is then right under the button
            with gui.add_folder("Learner settings", expand_by_default=False):
                self.sliders: dict[str, viser.GuiSliderHandle] = {}
                for p in LEARN_PARAMS:
                    self.sliders[p.key] = p.slider(gui, getattr(cfg, p.key))
                self.ridge = RIDGE.number_box(gui, cfg.ridge)
                self.seed = SEED.number_box(gui, cfg.seed)
        self.learn_button.on_click(lambda _: self.start())
        self.cancel_button.on_click(lambda _: self.job.cancel())

    def show_config(self, cfg: LearnConfig) -> None:
        """Put a configuration's values into the panel's controls."""
        self.teacher.value = cfg.teacher if cfg.teacher in TEACHERS else TEACHERS[0]
        for p in LEARN_PARAMS:
            v = p.clip(getattr(cfg, p.key))
            self.sliders[p.key].value = int(v) if p.integer else v
        self.ridge.value = float(cfg.ridge)
        self.seed.value = int(cfg.seed)

    def config(self) -> LearnConfig:
        """The learner configuration the GUI shows."""
        base = LearnConfig()
        vals: dict[str, Any] = {}
        for p in LEARN_PARAMS:  # through the input gate: a typed value is not held to the slider's range
            v = p.verdict(self.sliders[p.key].value)
            vals[p.key] = v.value if not v.refused else getattr(base, p.key)
        ridge = RIDGE.verdict(self.ridge.value).value
        seed = SEED.verdict(self.seed.value).value
        teacher = str(self.teacher.value) if self.teacher.value in TEACHERS else base.teacher
        return dataclasses.replace(base, teacher=teacher, ridge=float(base.ridge if ridge is None else ridge),
                                   seed=int(base.seed if seed is None else seed), **vals)

    def start(self) -> bool:
        """Start learning the live scene (False when a Learn is already running or the settings
        are refused)."""
        return self.job.start(self._work, self._prepare)

    def _prepare(self) -> tuple[Scene, LearnConfig] | None:
        try:
            cfg = self.config()
            cfg.validate()
        except (TypeError, ValueError) as e:
            self.job.last_error = str(e)
            self.status.content = f"**⚠ Not learning:** {e}"
            return None
        scene = self._get_scene()
        self.learn_button.disabled = True
        self.cancel_button.disabled = False
        show_started(self.progress, self.status, f"Learning *{scene.name}* with the {cfg.teacher} teacher …")
        return scene, cfg

    def _progress(self, fraction: float, message: str) -> None:
        if self.job.progress_due(fraction):
            show_progress(self.progress, self.status, fraction, message)

    def _work(self, scene: Scene, cfg: LearnConfig) -> None:
        t0 = time.perf_counter()
        try:
            result = learn_scene(scene, cfg, progress=self._progress, cancel=self.job.cancel_event)
            wall = time.perf_counter() - t0
            self.job.last_seconds, self.last_timings = wall, dict(getattr(result, "timings", {}) or {})
            phases = ", ".join(f"{k.removesuffix('_s').replace('_', ' ')} {v:.2f} s"
                               for k, v in self.last_timings.items()
                               if isinstance(v, (int, float)) and not k.startswith("total"))
            self.status.content = f"Learned in {wall:.2f} s" + (f" ({phases})" if phases else "") + "."
            self._on_result(result, wall)
        except Cancelled:
            self.status.content = f"Learn cancelled after {time.perf_counter() - t0:.1f} s; nothing changed."
        except Exception as e:  # shown, logged, and the panel stays usable
            log.exception("learn failed")
            self.job.last_error = f"{e.__class__.__name__}: {e}"
            self.status.content = f"**Learn failed:** {self.job.last_error}"
        finally:
            self.progress.visible = False
            self.learn_button.disabled = False
            self.cancel_button.disabled = True
