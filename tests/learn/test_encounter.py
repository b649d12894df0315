"""The paper's Fig 4 on scenes/fig4_two_walkers.toml over 40 seeded trials (issue 10's claims).

The claims that held when measured are asserted plainly. The claim that did not hold — that the
default traffic rule collides in a clear share of trials — is a strict xfail: it fails loudly the
day it starts to hold (README, "Walkers": the robot and the walker end up on the same side, but
the rebuilt field keeps them apart by centimetres instead of letting the bodies touch).
"""

from __future__ import annotations

import pytest

from ispace_viz.learn.encounter import EncounterConfig, run_encounter
from ispace_viz.scene import load_scene
from tests.conftest import scene_path

#: The slow tier (tests/conftest.py): one 40-trial encounter study (~2 min) shared by its tests.
pytestmark = pytest.mark.slow

TRIALS = 40


@pytest.fixture(scope="module")
def encounter():
    scene = load_scene(scene_path("fig4_two_walkers")).scene
    return run_encounter(scene, EncounterConfig(trials=TRIALS, seed=0))


def test_learned_habit_avoids_collisions_and_reaches(encounter):
    out, runs, _, _ = encounter
    assert out["trials"] == TRIALS and len(runs["habit"]) == TRIALS
    h, d = out["habit"], out["default"]
    assert h["collision_rate"] <= 0.05
    assert h["collision_rate"] <= d["collision_rate"] / 4 or h["collisions"] == d["collisions"] == 0
    assert h["robot_reached_share"] >= 0.95
    assert out["habit_accuracy"] >= 0.9


def test_the_default_rule_puts_both_on_the_same_side(encounter):
    """The paper's problem, in distance: the traffic-rule prediction brings the robot closer to the
    keep-left walker than the learned habit does, in most trials."""
    out, runs, _, _ = encounter
    closer = sum(dr.min_distance < hr.min_distance for dr, hr in zip(runs["default"], runs["habit"], strict=True))
    assert closer >= 0.75 * TRIALS
    assert out["default"]["min_distance_median"] < out["habit"]["min_distance_median"]


@pytest.mark.xfail(strict=True, reason="measured: the default rule gives near misses, not body overlaps (README)")
def test_default_rule_collides_in_a_clear_share(encounter):
    assert encounter[0]["default"]["collision_rate"] >= 0.25
