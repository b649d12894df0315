"""Fig 4's verdict is the product's measured claim: the default rule passes closer and later than the habit."""

from __future__ import annotations

import copy

from ispace_viz.figures.fig4_encounter import judge


def numbers(default_dist=0.29, habit_dist=0.60, default_t=24.1, habit_t=20.8) -> dict:
    mode = {"collision_rate": 0.0, "collisions": 0, "robot_reached_share": 1.0, "min_distance_min": 0.2}
    return {"default": {**mode, "min_distance_median": default_dist, "time_to_goal_median": default_t},
            "habit": {**mode, "min_distance_median": habit_dist, "time_to_goal_median": habit_t},
            "habit_max_rate": 0.05, "reached_min": 0.95, "habit_accuracy": 1.0, "accuracy_min": 0.9}


def test_closer_and_later_holds_without_a_default_collision():
    assert judge(numbers()) == (True, "")


def test_not_closer_or_not_later_does_not_hold_and_says_which():
    held, why = judge(numbers(default_dist=0.7))
    assert not held and "closer" in why
    held, why = judge(numbers(default_t=19.0))
    assert not held and "later" in why
    held, why = judge(numbers(default_t=None))  # no default trial reached the goal: nothing to compare
    assert not held and "later" in why


def test_the_habit_must_still_avoid_and_arrive():
    n = copy.deepcopy(numbers())
    n["habit"]["collision_rate"] = 0.2
    assert not judge(n)[0]
