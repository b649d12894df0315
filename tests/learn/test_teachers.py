"""The guiding styles of paper Fig 3 as teachers, and one description (VFB) learning each."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ispace_viz.commands.learn import format_styles
from ispace_viz.core.geometry.ellipse import SecurityEllipse
from ispace_viz.core.run.engine import run_episodes
from ispace_viz.learn.metrics import path_deviation
from ispace_viz.learn.pipeline import compare_styles
from ispace_viz.learn.teachers import STYLES, TEACHERS, GuidingStyle, passing_sides, teacher_controller
from ispace_viz.learn.tracing import start_poses
from ispace_viz.scene import load_scene
from tests.conftest import scene_path
from tests.learn.conftest import learned

#: The slow tier (tests/conftest.py): learning every guiding style (~20 s) and the traffic styles on five scenes.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def styles():
    return {t: learned("paper_fig9", t) for t in TEACHERS}


def test_every_style_teaches_safely(styles):
    for name, r in styles.items():
        t = r.metrics["teacher"]
        assert t["runs_reached_goal"] == r.config.starts, name
        assert t["runs_entered_zone"] == 0, name


def test_styles_are_different_strategies(styles):
    """Far keeps the most clearance, close the least; every pair of styles takes different paths."""
    clr = {n: r.metrics["teacher"]["min_clearance"] for n, r in styles.items()}
    assert clr["far"] > clr["sliding"] > clr["close"]
    assert clr["close"] == pytest.approx(GuidingStyle("close", styles["close"].scene).params.close_distance_m, abs=0.03)
    for a in TEACHERS:
        for b in TEACHERS:
            if a < b:
                assert path_deviation(styles[a].teacher, styles[b].teacher)[0] > 0.2, (a, b)


def test_each_style_is_learned(styles):
    """Its VFB replay stays closer to its own teacher than to any other style's teacher, and closer
    than PBG's — for all five styles with walls on (with the walls' image field the sliding teacher
    was the exception: its VFB copy 0.43 m from it; issue 19)."""
    cmp = compare_styles(styles)
    for name, r in styles.items():
        row = cmp["cross_deviation"]["vfb"][name]
        own = row[name]
        assert own == path_deviation(r.vfb, r.teacher)[0]
        assert r.metrics["vfb"]["reached_goal"], name
        assert own < cmp["cross_deviation"]["pbg"][name][name], name
        others = {o: v for o, v in row.items() if o != name}
        assert own < min(others.values()), (name, own, others)
    table = format_styles(cmp, "scenes/paper_fig9.toml")
    for name in TEACHERS:
        assert f"{cmp['cross_deviation']['vfb'][name][name]:.3f}*" in table


def test_fig9_replays_follow_the_walled_sliding_teacher(styles):
    """Fig 9 with walls on: VFB's replay ≤ 0.05 m and PBG's ≤ 0.15 m from the teacher, VFB closer
    (measured 0.0105 / 0.049 m; with the image field 0.43 / 1.19 m)."""
    m = styles["sliding"].metrics
    assert m["vfb"]["mean_deviation"] <= 0.05 and m["pbg"]["mean_deviation"] <= 0.15
    assert m["vfb"]["mean_deviation"] < m["pbg"]["mean_deviation"]


def test_style_fields_are_unit_and_finite():
    scene = load_scene(scene_path("paper_fig9")).scene
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 10, 500), rng.uniform(0, 8, 500)])
    for name in STYLES:
        v = GuidingStyle(name, scene).vectors(pts)
        assert np.allclose(np.hypot(v[:, 0], v[:, 1]), 1.0)
    with pytest.raises(ValueError):
        GuidingStyle("sliding", scene)


def _traced_sides(scene_name: str, style: str, starts: int = 6) -> tuple[int, int, list]:
    scene = load_scene(scene_path(scene_name)).scene
    runs = run_episodes(scene, teacher_controller(scene, style), start_poses(scene, starts, 0, 1.5))
    right = left = 0
    for r in runs:
        R, L = passing_sides(np.column_stack([r.x, r.y]), scene)
        right, left = right + R, left + L
    return right, left, runs


@pytest.mark.parametrize("scene_name", ["paper_fig9", "corridor", "cluttered_room", "two_ellipses_passage",
                                        "symmetric_pair"])
def test_traffic_styles_keep_their_side(scene_name):
    """§3.1: keep-right has the nearby zone on its right in ≥ 80% of the steps within 0.8 m of a
    zone (keep-left: on its left), measured from the traced paths of 6 starts; all reach the goal."""
    for style, kept in (("keep-right", 0), ("keep-left", 1)):
        right, left, runs = _traced_sides(scene_name, style)
        assert right + left > 200, (style, right, left)  # the paths do pass near the zones
        assert (right, left)[kept] >= 0.8 * (right + left), (scene_name, style, right, left)
        assert all(r.end_reason == "goal" and r.clearance.min() > 0 for r in runs), style


def test_traffic_styles_stay_close_on_the_kept_side():
    """In the corridor (a zone on either side) keep-right rides nearer the right-hand zone, keep-left
    nearer the left-hand one: close to the kept side, far from the other."""
    scene = load_scene(scene_path("corridor")).scene
    lower, upper = sorted(scene.obstacles, key=lambda o: o.center[1])  # moving +x, the lower one is on the right
    mid = {}
    for style in ("keep-right", "keep-left"):
        r = run_episodes(scene, teacher_controller(scene, style), start_poses(scene, 1, 0, 1.5))[0]
        inside = (r.x > lower.center[0] - 0.6 * lower.a) & (r.x < lower.center[0] + 0.6 * lower.a)
        mid[style] = float(np.mean(r.y[inside]))
    centre = 0.5 * (lower.center[1] + upper.center[1])
    assert mid["keep-right"] < centre - 0.2 < centre + 0.2 < mid["keep-left"], mid


def _mirrored(scene):
    """The scene reflected across its horizontal mid-line y → D − y."""
    D = scene.room[1]
    obs = tuple(SecurityEllipse.make((o.center[0], D - o.center[1]), (o.a, o.b), -o.angle, (o.body_a, o.body_b))
                for o in scene.obstacles)
    r = scene.robot
    robot = dataclasses.replace(r, start=(r.start[0], D - r.start[1]), heading=-r.heading)
    return dataclasses.replace(scene, obstacles=obs, robot=robot, goal=(scene.goal[0], D - scene.goal[1]))


def test_keep_left_is_the_mirror_of_keep_right():
    """keep-left in the mirrored room drives the mirror image of keep-right's path."""
    scene = load_scene(scene_path("paper_fig9")).scene
    mir = _mirrored(scene)
    one = lambda s: np.array([[s.robot.start[0], s.robot.start[1], s.robot.heading]])  # noqa: E731
    a = run_episodes(scene, teacher_controller(scene, "keep-right"), one(scene))[0]
    b = run_episodes(mir, teacher_controller(mir, "keep-left"), one(mir))[0]
    n = min(len(a), len(b))
    assert abs(len(a) - len(b)) <= 1
    assert np.max(np.abs(a.x[:n] - b.x[:n])) < 1e-6
    assert np.max(np.abs(a.y[:n] - (scene.room[1] - b.y[:n]))) < 1e-6


def test_traffic_styles_treat_the_room_walls_by_side():
    """Along a room wall, with nothing else in the room: keep-right rides closer to a wall on its
    right than keep-left does (for keep-left it is on the far side), and the mirror for a wall on
    its left."""
    from ispace_viz.scene import loads_scene

    base = ('name = "wall_run"\n[room]\nsize = [12.0, 6.0]\n[robot]\nstart = [0.8, {y}]\nheading_deg = 0.0\n'
            '[goal]\nposition = [11.2, {y}]\n')
    gap = {}
    for wall, y in (("right", 0.6), ("left", 5.4)):  # heading +x: the bottom wall is on the right
        scene = loads_scene(base.format(y=y), f"wall_{wall}.toml").scene
        for style in ("keep-right", "keep-left"):
            r = run_episodes(scene, teacher_controller(scene, style), np.array([[0.8, y, 0.0]]))[0]
            assert r.end_reason == "goal", (wall, style)
            mid = (r.x > 3) & (r.x < 9)
            gap[wall, style] = float(np.mean(r.y[mid] if wall == "right" else 6.0 - r.y[mid]))
    assert gap["right", "keep-right"] < gap["right", "keep-left"] - 0.2, gap
    assert gap["left", "keep-left"] < gap["left", "keep-right"] - 0.2, gap
