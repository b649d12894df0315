"""What another scene invalidates (Session.on_new_scene), on a real session without a browser:
the map's nodes and any sweep of the old scene, the compare and its A:/B: lines, a guest's show,
the Obstacles folder's a/b/γ, the replay's marks — and what a reload of the same scene keeps."""

from __future__ import annotations

import numpy as np

from ispace_viz.app.stage import Show
from tests.conftest import scene_path


def _node_names(app) -> list[str]:
    return list(app.server.scene._handle_from_node_name)


def _map(app, n: int = 4, k: int = 1) -> None:
    panel = app.lab.map
    panel.grid.value, panel.headings.value = n, k
    assert panel.start()
    assert panel.job.wait(120)
    assert panel.map is not None and panel.map.scene.name == app.live.scene.name


def test_another_scene_removes_the_old_map_and_names_the_new_scene(app):
    _map(app)
    assert any(n.startswith("/live/map") for n in _node_names(app))
    assert app.lab.map.show.visible and app.lab.map.legend.visible
    assert app.live.load_path(scene_path("fig4_two_walkers"))
    panel = app.lab.map
    assert panel.map is None and not [n for n in _node_names(app) if n.startswith("/live/map")]
    assert "fig4_two_walkers" in panel.status.content and "two_ellipses_passage" not in panel.status.content
    assert not panel.show.visible and not panel.legend.visible
    assert app.lab.export.outcome_map() is None  # Download map has nothing of the old scene to give


def test_a_sweep_still_running_on_the_old_scene_is_dropped(app):
    panel = app.lab.map
    panel.grid.value, panel.headings.value = 40, 8  # long enough to be running at the load
    assert panel.start()
    assert app.live.load_path(scene_path("corridor"))
    assert panel.job.wait(120)
    assert panel.map is None and not [n for n in _node_names(app) if n.startswith("/live/map")]
    assert "corridor" in panel.status.content and "Cancelled" not in panel.status.content


def test_a_reload_of_the_same_scene_keeps_the_map(app):
    _map(app)
    app.live.reload()
    assert app.lab.map.map is not None and not app.lab.map.stale


def test_another_scene_ends_the_compare_and_clears_its_lines(app):
    cmp = app.lab.compare
    assert cmp.compare()
    assert app.stage.showing is Show.COMPARE and any(n.startswith("/compare") for n in _node_names(app))
    assert cmp.line_a.content.startswith("A:")
    assert app.live.load_path(scene_path("corridor"))
    assert app.stage.showing is Show.LIVE and app.live.view.root.visible
    assert not [n for n in _node_names(app) if n.startswith("/compare")]
    assert cmp.line_a.content == "" and cmp.line_b.content == "" and not cmp.back_button.visible
    assert float(cmp.b_value.value) == 0.0  # corridor's δ > 0: B's default is δ = 0 again


def test_back_to_single_room_says_the_runs_stopped(app):
    cmp = app.lab.compare
    assert cmp.compare()
    cmp.back()
    for line in (cmp.line_a.content, cmp.line_b.content):
        assert "stopped at" in line or "reached the goal" in line or "timeout" in line
        assert "running" not in line


def test_obstacles_folder_hides_a_b_gamma_without_zones_and_shows_the_new_zones(app):
    obs = app.live.panels.obstacles
    assert app.live.load_path(scene_path("fig4_two_walkers"))
    assert not app.live.scene.obstacles
    assert not obs.zone_pick.visible and not obs.remove_zone.visible
    assert not any(h.visible for h in obs.sliders.values())
    assert app.live.load_path(scene_path("two_ellipses_passage"))
    zone = app.live.scene.obstacles[0]
    assert obs.zone_pick.visible and all(h.visible for h in obs.sliders.values())
    assert np.isclose(float(obs.sliders["a"].value), zone.a)
    assert float(obs.sliders["angle_deg"].value) == round(np.degrees(zone.angle), 9)


def test_walker_controls_show_only_on_a_walker_scene(app):
    walkers, encounter = app.live.walkers_panel, app.replay.encounter
    assert not walkers.folder.visible and walkers.none_note.visible and not encounter.folder.visible
    assert app.live.load_path(scene_path("fig4_two_walkers"))
    assert walkers.folder.visible and not walkers.none_note.visible and encounter.folder.visible


def test_every_chart_counts_seconds_not_dates(app):
    """uPlot reads x as a date unless told otherwise: the live plots and the replay's distance plot
    count seconds."""
    charts = [*app.live.panels.plots.handles.values(), app.replay.plot]
    assert charts and all(c.scales["x"]["time"] is False for c in charts)
    assert all(c.series[0]["label"] == "t (s)" for c in charts)
