"""The icon reader that keeps viser's archive open returns viser's own text for every icon."""

from __future__ import annotations

from viser import _icons

from ispace_viz.app.draw import icons


def test_every_icon_the_sandbox_uses_reads_as_viser_reads_it():
    import re
    from pathlib import Path

    root = Path(icons.__file__).resolve().parents[1]
    names = set()
    for path in root.rglob("*.py"):
        names |= set(re.findall(r"viser\.Icon\.([A-Z0-9_]+)", path.read_text(encoding="utf-8")))
    assert len(names) >= 5  # the sandbox's buttons have icons; the scan found them
    import viser

    for name in sorted(names):
        icon = getattr(viser.Icon, name)
        assert icons.svg_from_icon(icon) == _icons.svg_from_icon.__wrapped__(icon)


def test_viser_builds_buttons_with_the_reader(tmp_path):
    import viser
    from viser import _gui_api

    icons.read_icons_once()
    assert _gui_api.svg_from_icon is icons.svg_from_icon
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        button = server.gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
        assert button._icon_html == _icons.svg_from_icon.__wrapped__(viser.Icon.PLAYER_PLAY)
        assert button._icon_html.lstrip().startswith("<svg")
    finally:
        server.stop()
