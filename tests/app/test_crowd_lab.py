"""Walker scenes on the lab bench and in the sandbox: the Map runs every start among its own walkers, each
Compare room runs (and draws) its own walkers, and a ``navigation = "crowd"`` scene plays with crowd navigation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ispace_viz.app.lab.outcome_map import map_outcomes
from ispace_viz.learn.crowd_nav import CrowdController
from ispace_viz.learn.space import WalkerController
from tests.app.conftest import make_app
from tests.conftest import poll_until
from tests.learn.test_walker_batch import corridor_scene


def test_walkers_in_the_map_change_the_outcomes(tmp_path):
    scene = corridor_scene(tmp_path, "crowd")
    with_walkers = map_outcomes(scene, 4, 1)
    without = map_outcomes(replace(scene, walkers=()), 4, 1)
    assert len(with_walkers.result) == len(without.result)
    # the walker costs the robot time (it waits or goes round), and the map says so cell by cell
    reached = with_walkers.result.reached & without.result.reached
    assert (with_walkers.result.time[reached] >= without.result.time[reached] - 1e-9).all()
    assert (with_walkers.result.time[reached] > without.result.time[reached] + 0.5).any()
    assert "touched a walker" in with_walkers.status_line() and "touched" not in without.status_line()
    assert np.isfinite(with_walkers.result.min_walker_distance).all()


@pytest.fixture
def streams():
    a = make_app("crowd_streams")
    yield a
    a.stop()
    a.server.stop()


def test_a_crowd_scene_plays_with_crowd_navigation(streams):
    sim = streams.live.state.sim
    with streams.live.state.lock:
        assert type(sim.controller) is CrowdController
        sim.step(30)
        # its walkers walk with the robot (advanced to the start of the robot's latest step)
        assert sim.controller.crowd.t == pytest.approx(sim.t - sim.scene.sim.dt)
        assert np.hypot(sim.x[0] - 1.0, sim.y[0] - 1.8) > 0.5


def test_each_compare_room_runs_and_draws_its_own_walkers(streams):
    panel = streams.lab.compare
    streams.start()
    assert panel.compare()
    assert poll_until(lambda: panel.sims["A"].t > 1.0, 30)
    with panel._lock:
        a, b = panel.sims["A"].controller, panel.sims["B"].controller
        assert isinstance(a, WalkerController) and isinstance(b, WalkerController) and a.crowd is not b.crowd
        dt = panel.sims["A"].scene.sim.dt
        assert a.crowd.t == pytest.approx(panel.sims["A"].t - dt) and b.crowd.t == pytest.approx(panel.sims["B"].t - dt)
        assert len(panel._walkers["A"]) == len(panel._walkers["B"]) == 6
    assert poll_until(lambda: not np.allclose(panel._walkers["A"]._nodes[0].frame.position[:2],
                                              panel.sims["A"].scene.walkers[0].start), 10)
    panel.back()
