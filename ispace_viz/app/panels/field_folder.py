"""The Field folder: q mode and q, the boundary layer δ, the q and δ in use, which field layers
show, and the arrows' density and colouring."""

from __future__ import annotations

import viser

from ispace_viz.app.draw.layers import COLOR_MODES
from ispace_viz.app.panels import params as P
from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.panels.widgets import layer_checkbox, scene_sliders
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute
from ispace_viz.core.world import Scene

#: The field layers this folder shows or hides: key → checkbox label.
LAYER_LABELS = {"arrows": "Show arrows", "streamlines": "Show gradient lines",
                "equidistant": "Show equidistant line σ_eq = 0 and band", "saddles": "Show saddle points"}


class FieldFolder:
    """The Field folder of one sandbox (its q and δ sliders in :attr:`sliders`, its layer
    checkboxes in :attr:`show`)."""

    def __init__(self, gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute,
                 layer_visible: dict[str, bool]) -> None:
        self.app = app
        self.gate = gate
        scene = app.scene
        with gui.add_folder("Field"):
            self.q_mode = gui.add_dropdown("q mode", ("auto", "manual"),
                                           initial_value="auto" if scene.field.q is None else "manual",
                                           hint="auto: equivalent point placement per zone (no gradient line enters)")
            self.sliders = scene_sliders(gui, app, gate, mute, P.FIELD_PARAMS)
            self.info = gui.add_markdown("")
            self.show = {key: layer_checkbox(gui, app, gate, mute, key, label, layer_visible[key])
                         for key, label in LAYER_LABELS.items()}
            self.density = P.ARROW_DENSITY.slider(gui)
            self.color_mode = gui.add_dropdown("Arrow colour", COLOR_MODES, initial_value="magnitude",
                                               hint="magnitude: log10 |ρ| (1/m); zone: closest zone, blended by λ")
        self.q_mode.on_update(mute.guard(lambda _: self._set_q_mode()))
        self.sliders["q"].visible = scene.field.q is not None  # auto: the q used is in the info line
        self.density.on_update(mute.guard(lambda _: self._set_density()))
        self.color_mode.on_update(mute.guard(lambda _: self._set_color_mode()))

    def _set_q_mode(self) -> None:
        if self.gate.choice(self.q_mode, "q mode",
                            lambda: "auto" if self.app.scene.field.q is None else "manual") is None:
            return
        manual = self.q_mode.value == "manual"
        self.sliders["q"].visible = manual
        q = float(self.sliders["q"].value) if manual else None
        self.app.update_scene(lambda s: P.with_field_config(s, q=q))

    def _set_density(self) -> None:
        n = P.ARROW_DENSITY.admit(self.gate, self.density)
        if n is not None:
            self.app.set_arrow_style(density=int(n))

    def _set_color_mode(self) -> None:
        mode = self.gate.choice(self.color_mode, "Arrow colour")
        if mode is not None:
            self.app.set_arrow_style(color_mode=str(mode))

    def sync(self, scene: Scene) -> None:
        """q mode from a newly loaded scene (call muted)."""
        self.q_mode.value = "auto" if scene.field.q is None else "manual"
        self.sliders["q"].visible = scene.field.q is not None

    def show_info(self, q: tuple[float, ...], auto: bool, delta_used: float, clamped: bool) -> None:
        """The q each zone uses (auto: equivalent point placement) and the δ actually used."""
        qs = ", ".join(f"zone {k}: {v:.3f}" for k, v in enumerate(q)) or "no zones"
        mode = "auto (equivalent point)" if auto else "manual"
        delta = (f"⚠ **δ clamped: {delta_used:.3f} m used** (95% of the smallest gap)" if clamped
                 else f"δ used: {delta_used:.3f} m")
        text = f"q {mode}: {qs}  \n{delta}"
        if self.info.content != text:
            self.info.content = text
