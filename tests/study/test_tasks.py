"""A task is one batch sweep of its scene's start grid, reduced to the counts of its row."""

from __future__ import annotations

import numpy as np
import pytest

from ispace_viz.core.run.batch import END_REASONS, rollout, start_grid
from ispace_viz.study.spec import loads_study
from ispace_viz.study.tasks import run_task, study_tasks
from tests.conftest import ROOT


@pytest.mark.slow
def test_run_task_counts_the_batch_sweep_of_its_scene():
    study = loads_study('[scenes]\nfiles = ["scenes/two_ellipses_passage.toml"]\n[sweep]\ngrid = 4\nheadings = 2\n'
                        '[set]\n"sim.duration" = 10.0\n[vary]\n"field.boundary_layer" = [0.0, 0.3]\n', "s.toml", base=ROOT)
    results = []
    for task in study_tasks(study).tasks:
        r = run_task(task)
        results.append(r)
        grid = start_grid(task.scene, 4, 2)
        ref = rollout(task.scene, grid.starts)
        assert r.starts == len(grid.starts) == len(ref) > 0
        assert r.reached == int(ref.reached.sum()) and r.entered == int(ref.entered_zone.sum())
        assert r.reached + r.left_room + r.timeout == r.starts  # every robot ends exactly one way
        assert r.left_room == int((ref.end_code == END_REASONS.index("left_room")).sum()) and r.timeout == int((ref.end_code == END_REASONS.index("timeout")).sum())
        assert np.array_equal(r.goal_times, ref.time[ref.reached])
        assert r.min_clearance == ref.min_clearance.min() and r.robot_steps == ref.robot_steps
