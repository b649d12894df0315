"""The Scene folder: the scene file dropdown, Reload, Upload (refused early when too large),
Download, and the one-line scene message (what loaded, what was refused and why)."""

from __future__ import annotations

from pathlib import Path

import viser

from ispace_viz.app.panels.contract import SandboxControls
from ispace_viz.app.support import gate
from ispace_viz.app.support.gate import GuiGate
from ispace_viz.app.support.muting import Mute
from ispace_viz.app.support.upload_watch import watch_uploads
from ispace_viz.core.world import Scene
from ispace_viz.scene import LoadedScene


def scene_files(scenes_dir: Path) -> dict[str, Path]:
    """Name → path of the ``*.toml`` files of the scenes folder, sorted by name."""
    return {p.stem: p for p in sorted(Path(scenes_dir).glob("*.toml"))}


class SceneFolder:
    """The Scene folder of one sandbox."""

    def __init__(self, gui: viser.GuiApi, app: SandboxControls, gate: GuiGate, mute: Mute) -> None:
        self.app = app
        self.gate = gate
        scene = app.scene
        with gui.add_folder("Scene"):
            files = scene_files(app.scenes_dir)
            names = tuple(files) or ("(no scene files)",)
            current = Path(scene.source).stem if Path(scene.source).stem in files else names[0]
            self.dropdown = gui.add_dropdown("Scene file", names, initial_value=current,
                                             hint=f"scenes in {app.scenes_dir}")
            self.reload_button = gui.add_button("Reload scene", hint="read the current scene file again")
            self.upload = gui.add_upload_button("Upload .toml", icon=viser.Icon.UPLOAD, mime_type=".toml")
            self.download = gui.add_button("Download scene .toml", icon=viser.Icon.DOWNLOAD,
                                           hint="the current scene with every slider and drag applied")
            self.message = gui.add_markdown("")
        self.dropdown.on_update(mute.guard(lambda _: self._select_scene()))
        self.reload_button.on_click(lambda _: self.app.reload())
        self.upload.on_upload(lambda _: self._uploaded())
        self.download.on_click(self._download)
        watch_uploads(app.target, self.upload, self.set_message)  # a too-large upload is refused as it starts

    def _select_scene(self) -> None:
        if self.gate.choice(self.dropdown, "Scene file", lambda: None) is None:
            return
        path = scene_files(self.app.scenes_dir).get(str(self.dropdown.value))
        if path is not None:
            self.app.load_path(path)

    def _uploaded(self) -> None:
        f = self.upload.value
        size = gate.upload_size(f.name, len(f.content))
        if size.refused:
            self.set_message(f"⚠ {size.note} — keeping '{self.app.scene.name}'")
            return
        try:
            text = f.content.decode("utf-8")
        except UnicodeDecodeError:
            self.set_message(f"⚠ {f.name}: not UTF-8 text — keeping '{self.app.scene.name}'")
            return
        self.app.load_text(text, f"upload:{f.name}")

    def _download(self, event: viser.GuiEvent) -> None:
        name, text = self.app.scene_toml()
        self.app.target.send_file_download(f"{name}.toml", text.encode("utf-8"), event.client)

    def sync(self, scene: Scene) -> None:
        """Select a newly loaded scene's file in the dropdown (call muted)."""
        files = scene_files(self.app.scenes_dir)
        stem = Path(scene.source).stem
        if stem in files and Path(scene.source).resolve() == files[stem].resolve():
            self.dropdown.value = stem

    def set_message(self, markdown: str) -> None:
        self.message.content = markdown

    def show_loaded(self, loaded: LoadedScene, verb: str) -> None:
        sc = loaded.scene
        where = Path(sc.source).name if Path(sc.source).is_file() else sc.source
        lines = [f"{verb} **{sc.name}** ({where}): room {sc.room[0]:g} × {sc.room[1]:g} m, "
                 f"{len(sc.obstacles)} zone(s)"]
        if sc.description:
            lines.append(f"*{sc.description}*")
        lines += [f"⚠ {w}" for w in loaded.warnings]
        self.set_message("  \n".join(lines))
