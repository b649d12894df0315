"""Tracing: the Intelligent Space watches teacher runs and turns them into training samples.

The space sees the robot's position only, at its tracking rate, with optional Gaussian tracking
noise (m). The target at a traced position is the *observed* motion direction (central difference
of the tracked positions), and the scan is computed by the space from its map at the traced
position, in the goal-aligned frame (docs/learn.md, step 2 'Tracing'). Several runs from different
start poses make one training set; some starts are held out for testing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ispace_viz.core.geometry.ellipse import EllipseArrays, signed_distances
from ispace_viz.core.run.sim import Trajectory
from ispace_viz.core.world import Scene
from ispace_viz.learn.models import goal_bearing, rotate
from ispace_viz.learn.scan import range_scan

Array = np.ndarray

#: A traced sample whose displacement is below this share of its run's median displacement is a
#: turn (nearly) in place and carries no motion direction (translation < 10% of the cruise: |θ| > 84°).
TURN_IN_PLACE_SHARE = 0.1


@dataclass
class TraceSamples:
    """Traced training/test samples (all in metres / radians).

    Attributes:
        points: (N, 2) tracked positions (with tracking noise).
        frame: (N,) goal bearing at each point, the goal-aligned frame's +x (world, rad).
        scans: (N, Z) goal-frame scan distances from the map.
        targets: (N, 2) unit observed motion directions in the goal-aligned frame.
        run: (N,) index of the teacher run each sample came from.
        true_targets: (N, 2) the same directions from the noise-free positions (for evaluation
            only: the space never sees them). Equal to ``targets`` when noise = 0.
    """

    points: Array
    frame: Array
    scans: Array
    targets: Array
    run: Array
    true_targets: Array | None = None

    def clean(self) -> TraceSamples:
        """The samples with the noise-free directions as targets (evaluation only)."""
        t = self.targets if self.true_targets is None else self.true_targets
        return TraceSamples(self.points, self.frame, self.scans, t, self.run, t)

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def target_angles(self) -> Array:
        """World-frame observed motion directions (N,), rad."""
        w = rotate(self.targets, self.frame)
        return np.arctan2(w[:, 1], w[:, 0])


def start_poses(scene: Scene, n: int, seed: int = 0, spread_m: float = 1.5, heading_spread_deg: float = 30.0,
                clearance_m: float = 0.25) -> Array:
    """(n, 3) start poses: the scene's start first, then n−1 seeded ones near it.

    Others lie within spread_m of the scene's start, inside the room (0.3 m margin), at least
    clearance_m outside every security zone and farther from the goal than its tolerance + 1 m;
    headings are the scene's ± heading_spread_deg.
    """
    r = scene.robot
    out = [np.array([r.start[0], r.start[1], r.heading])]
    if n <= 1:
        return np.array(out[:n]) if n == 1 else np.zeros((0, 3))
    rng = np.random.default_rng(seed)
    W, D = scene.room
    ells = EllipseArrays.of(scene.obstacles) if scene.obstacles else None
    spread = spread_m
    picked: list[Array] = []
    for _ in range(20):
        m = 64 * n
        rad = spread * np.sqrt(rng.random(m))
        ang = 2 * np.pi * rng.random(m)
        p = np.column_stack([r.start[0] + rad * np.cos(ang), r.start[1] + rad * np.sin(ang)])
        ok = (p[:, 0] > 0.3) & (p[:, 0] < W - 0.3) & (p[:, 1] > 0.3) & (p[:, 1] < D - 0.3)
        ok &= np.hypot(p[:, 0] - scene.goal[0], p[:, 1] - scene.goal[1]) > scene.goal_tolerance + 1.0
        if ells is not None:
            ok &= signed_distances(p, ells)[0].min(axis=1) > clearance_m
        heads = r.heading + np.deg2rad(heading_spread_deg) * (2 * rng.random(m) - 1)
        picked += [np.array([*p[i], heads[i]]) for i in np.nonzero(ok)[0][: n - 1 - len(picked)]]
        if len(picked) >= n - 1:
            break
        spread *= 1.5  # a crowded neighbourhood: widen the search
    if len(picked) < n - 1:
        raise ValueError(f"{scene.source or scene.name}: cannot place {n - 1} start poses clear of the zones")
    return np.array(out + picked)


def split_starts(n: int, holdout: float) -> tuple[Array, Array]:
    """Indices of training and held-out starts: the scene's start (0) always trains."""
    if n <= 1:
        return np.arange(n), np.zeros(0, int)
    n_test = min(n - 1, max(1, int(round(holdout * (n - 1))))) if holdout > 0 else 0
    return np.arange(n - n_test), np.arange(n - n_test, n)


def trace_run(traj: Trajectory, dt: float, interval_s: float, noise_m: float, rng: np.random.Generator
              ) -> tuple[Array, Array, Array]:
    """Tracked positions (M, 2), observed and noise-free motion directions (M,), (M,) of one run.

    Positions are sampled every interval_s, perturbed by N(0, noise_m²) per axis; the direction at
    sample k is that of p_{k+1} − p_{k−1}. Samples whose observed displacement is below the noise's
    own spread (or ~0 when noise-free) are dropped: the space cannot see a direction there. So are
    samples where the robot covers less than TURN_IN_PLACE_SHARE of the run's median displacement:
    it is turning (nearly) in place (|θ| near π/2, docs/maths.md §From every start), and the
    direction of its creep is its heading sweeping round, not where its strategy guides it.
    """
    k = max(1, int(round(interval_s / dt)))
    clean = np.column_stack([traj.x[::k], traj.y[::k]])
    p = clean + rng.normal(0.0, noise_m, clean.shape) if noise_m > 0 else clean
    if p.shape[0] < 3:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    delta = p[2:] - p[:-2]
    true = clean[2:] - clean[:-2]
    disp = np.hypot(delta[:, 0], delta[:, 1])
    floor = max(1e-9, 2.5 * np.sqrt(2) * noise_m, TURN_IN_PLACE_SHARE * float(np.median(disp)))
    keep = (disp > floor) & (np.hypot(true[:, 0], true[:, 1]) > 1e-9)
    return p[1:-1][keep], np.arctan2(delta[keep, 1], delta[keep, 0]), np.arctan2(true[keep, 1], true[keep, 0])


def trace(trajs: list[Trajectory], scene: Scene, Z: int, r_max: float, fov_rad: float, interval_s: float,
          noise_m: float, seed: int) -> TraceSamples:
    """Samples of all runs: traced positions, goal-frame scans (one vectorized call) and targets."""
    rng = np.random.default_rng(seed + 7919)
    pts, dirs, trues, runs = [np.zeros((0, 2))], [np.zeros(0)], [np.zeros(0)], [np.zeros(0, int)]
    for i, tr in enumerate(trajs):
        p, d, dt = trace_run(tr, scene.sim.dt, interval_s, noise_m, rng)
        pts.append(p)
        dirs.append(d)
        trues.append(dt)
        runs.append(np.full(len(d), i))
    points = np.concatenate(pts)
    frame = goal_bearing(points, scene.goal)
    scans = range_scan(np.column_stack([points, frame]), scene, Z, r_max, fov_rad)

    def unit(ang: Array) -> Array:
        return np.stack([np.cos(ang - frame), np.sin(ang - frame)], -1)

    return TraceSamples(points, frame, scans, unit(np.concatenate(dirs)), np.concatenate(runs),
                        unit(np.concatenate(trues)))


def subset(samples: TraceSamples, runs: Array) -> TraceSamples:
    """The samples of the given run indices."""
    m = np.isin(samples.run, runs)
    tt = None if samples.true_targets is None else samples.true_targets[m]
    return TraceSamples(samples.points[m], samples.frame[m], samples.scans[m], samples.targets[m], samples.run[m], tt)
