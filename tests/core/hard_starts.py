"""Random rooms and hard start poses for the no-entry / no-stall sweeps (issue 16, SPEC §8–9).

Rooms have zones near walls and in corners and goals near corners; the starts add, to a grid of
the free floor, starts facing the walls, starts on each zone's saddle axis looking at the goal
through the zone, and grazing starts next to every zone boundary. Used by
tests/core/test_no_entry.py (small sizes) and scripts/no_entry_study.py (full size).
"""

from __future__ import annotations

import numpy as np

from ispace_viz.core.field.navigation import NavigationField
from ispace_viz.core.field.walls import ellipse_line_gaps, room_walls
from ispace_viz.core.geometry.ellipse import SecurityEllipse, ellipse_gap
from ispace_viz.core.run.batch import start_grid
from ispace_viz.core.world import FieldConfig, RobotConfig, Scene, SimConfig, WallConfig

MARGIN = WallConfig.margin


def random_scene(seed: int) -> Scene:
    """A valid room: 1–4 zones, some 0.08–0.4 m from a wall line or in a corner, goal often in a corner."""
    rng = np.random.default_rng(seed)
    W, D = float(rng.uniform(7, 12)), float(rng.uniform(5, 9))
    lo = MARGIN + 0.25
    if rng.random() < 0.5:
        cx, cy = rng.integers(0, 2, 2)
        gx = lo + rng.uniform(0, 0.6) if cx == 0 else W - lo - rng.uniform(0, 0.6)
        gy = lo + rng.uniform(0, 0.6) if cy == 0 else D - lo - rng.uniform(0, 0.6)
    else:
        gx, gy = rng.uniform(1, W - 1), rng.uniform(1, D - 1)
    goal = (float(gx), float(gy))
    walls = room_walls((W, D), MARGIN, goal)
    zones: list[SecurityEllipse] = []
    want = int(rng.integers(1, 5))
    for _ in range(200):
        if len(zones) == want:
            break
        a = rng.uniform(0.4, 1.5)
        b = rng.uniform(0.3, a)
        e = SecurityEllipse.make((0.0, 0.0), (a, b), rng.uniform(-np.pi, np.pi))
        kind = rng.choice(["wall", "corner", "free"])
        gaps0 = ellipse_line_gaps((e,), walls)[0] + walls.offset  # support offsets at the origin
        sup = -gaps0  # support of the ellipse along −n for each wall
        if kind == "free":
            c = (rng.uniform(1, W - 1), rng.uniform(1, D - 1))
        else:
            c = [rng.uniform(1, W - 1), rng.uniform(1, D - 1)]
            picks = [int(rng.integers(0, 4))]
            if kind == "corner":
                picks = [int(rng.integers(0, 2)), int(rng.integers(2, 4))]
            for w in picks:
                gap = rng.uniform(0.08, 0.4)
                target = walls.offset[w] + sup[w] + gap  # n·c = offset + support + gap
                axis = 0 if w < 2 else 1
                c[axis] = target * walls.normal[w][axis]
            c = tuple(c)
        e = SecurityEllipse.make((float(c[0]), float(c[1])), (a, b), e.angle)
        if ellipse_line_gaps((e,), walls)[0].min() < 0.05:
            continue
        if np.hypot(goal[0] - c[0], goal[1] - c[1]) < a + 0.4:
            continue
        if any(min(ellipse_gap(e, o), ellipse_gap(o, e)) < 0.15 for o in zones):
            continue
        zones.append(e)
    scene = Scene(f"random_{seed}", (W, D), RobotConfig(start=(1.0, 1.0)), goal, 0.15, tuple(zones),
                  FieldConfig(None, 0.3), sim=SimConfig(0.01, 80.0), walls=WallConfig(True, MARGIN))
    return scene


def saddle_axis_starts(field: NavigationField, offsets=(0.05, 0.3, 0.8, 1.6)) -> np.ndarray:
    """Starts on each zone's stable manifold (behind it, heading at the saddle and the goal).

    In the ζ-plane the stable manifold is the ray from the saddle ζ* = −q ζ_g/(1 − q) away from
    the goal image; its points ζ*(1 + s) are mapped back to the floor.
    """
    zp = field.zones
    out = []
    for k in range(len(field.ellipses)):
        zs = -zp.q[k] * zp.zeta_goal[k] / (1 - zp.q[k])
        for s in offsets:
            zeta = zs * (1 + s)
            w = zeta + zp.c[k] ** 2 / (4 * zeta)
            p = zp.center[k] + w / zp.rot[k]
            sx, sy = field.saddles()[k]
            out.append((p.real, p.imag, np.arctan2(sy - p.imag, sx - p.real)))
    return np.array(out).reshape(-1, 3)


def wall_facing_starts(scene: Scene, per_wall: int = 3, depths=(0.03, 0.2)) -> np.ndarray:
    """Starts just inside each margin line, heading straight at the wall and 45° at it."""
    W, D = scene.room
    m = scene.walls.margin
    out = []
    for frac in (np.arange(per_wall) + 0.5) / per_wall:
        for d in depths:
            x, y = m + 0.3 + frac * (W - 2 * m - 0.6), m + 0.3 + frac * (D - 2 * m - 0.6)
            for px, py, head in ((m + d, y, np.pi), (W - m - d, y, 0.0), (x, m + d, -np.pi / 2),
                                 (x, D - m - d, np.pi / 2)):
                for turn in (0.0, np.pi / 4):
                    out.append((px, py, head + turn))
    return np.array(out)


def grazing_starts(field: NavigationField, per_zone: int = 6, clearance: float = 0.03) -> np.ndarray:
    """Starts ``clearance`` outside each zone boundary, heading along it or 20° into it."""
    out = []
    for e in field.ellipses:
        ring = e.outline(per_zone)
        c = np.array(e.center)
        for p in ring:
            n = p - c
            n = n / np.linalg.norm(n)
            q = p + clearance * n
            t = np.arctan2(n[0], -n[1])
            for head in (t, t + np.pi, t - np.deg2rad(20), t + np.pi + np.deg2rad(20)):
                out.append((q[0], q[1], head))
    return np.array(out).reshape(-1, 3)


def hard_starts(scene: Scene, field: NavigationField, grid: int, headings: int, small: bool = False) -> np.ndarray:
    """Grid starts (none for grid = 0) plus the hard ones, keeping only valid starts (outside zones
    and margins). ``small``: fewer hard starts (CI)."""
    parts = [start_grid(scene, grid, headings, field).starts if grid else np.zeros((0, 3)),
             saddle_axis_starts(field, (0.05, 0.8) if small else (0.05, 0.3, 0.8, 1.6)),
             wall_facing_starts(scene, 1 if small else 3, (0.03,) if small else (0.03, 0.2)),
             grazing_starts(field, 4 if small else 6)]
    starts = np.concatenate([p for p in parts if p.size], axis=0)
    W, D = scene.room
    ok = (starts[:, 0] > 0) & (starts[:, 0] < W) & (starts[:, 1] > 0) & (starts[:, 1] < D)
    starts = starts[ok]
    ok = field.evaluate(starts[:, :2]).d1 > 0
    ok &= np.hypot(starts[:, 0] - scene.goal[0], starts[:, 1] - scene.goal[1]) > scene.goal_tolerance
    return starts[ok]


def stagnation_points(field, room, step: float):
    """Zeros of ρ on the free floor: (points (M, 2), kind list) with kind zone k saddle / spurious.

    A wall's field is the goal's sink (no zero), so the only expected zeros are the zones' saddles.
    """
    W, D = room
    xs = np.arange(step / 2, W, step)
    ys = np.arange(step / 2, D, step)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel()], -1)
    s = field.evaluate(pts)
    g = np.array(field.goal)
    r = np.hypot(*s.rho.T) * np.hypot(*(pts - g).T)
    free = (s.d1 > -step) & (np.hypot(*(pts - g).T) > 3 * step)
    R = np.where(free, r, np.inf).reshape(X.shape)
    pad = np.pad(R, 1, constant_values=np.inf)
    nb = np.min([pad[1 + dx: 1 + dx + R.shape[0], 1 + dy: 1 + dy + R.shape[1]]
                 for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)], axis=0)
    cand = pts[((R <= nb) & (R < 0.2)).ravel()]
    found = []
    for p in cand:
        q = p.copy()
        for _ in range(40):
            sm = field.evaluate(q[None])
            rho, J = sm.rho[0], sm.jac[0]
            if np.hypot(*rho) < 1e-12:
                break
            try:
                dq = np.linalg.solve(J, -rho)
            except np.linalg.LinAlgError:
                break
            n = np.hypot(*dq)
            q = q + (dq if n < step else dq * step / n)
            if field.evaluate(q[None]).d1[0] < 0:
                break
        sm = field.evaluate(q[None])
        if np.hypot(*sm.rho[0]) * np.hypot(*(q - g)) < 1e-8 and sm.d1[0] > -1e-6:
            if not any(np.hypot(*(q - f)) < 1e-5 for f in found):
                found.append(q)
    K = len(field.ellipses)
    sad = field.saddle_points
    known = [("zone", k, sad[k]) for k in range(K)]
    for _, _, q in known:  # the analytic ones: are they zeros of the blended field too?
        q = np.asarray(q, float)
        sm = field.evaluate(q[None])
        q = q + 1e-9 * sm.normal1[0]  # a hair outside: round-off may put a boundary point inside
        sm = field.evaluate(q[None])
        if np.hypot(*sm.rho[0]) * np.hypot(*(q - g)) < 1e-6 and not any(np.hypot(*(q - f)) < 1e-5 for f in found):
            found.append(np.asarray(q, float))
    kinds = []
    for q in found:
        sm = field.evaluate(q[None])
        k = int(sm.k1[0])
        if abs(sm.d1[0]) < 1e-6 and k < K and np.hypot(*(q - sad[k])) < 1e-4:
            kinds.append(f"zone {k} saddle")
        else:
            kinds.append(f"SPURIOUS (d1 = {sm.d1[0]:.4f}, λ = {sm.lam[0]:.2f})")
    return np.array(found).reshape(-1, 2), kinds
