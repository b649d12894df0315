"""The observation phase: the Intelligent Space learns each walker's habit from its traced motion.

For each walker the space watches a few seeded runs in the scene's room — the walker going from
(near) its start to (near) its goal past the static zones and walls while a passer-by walks
straight towards it at a seeded lateral offset (the space tracks both). As in ``ispace-viz learn``
(docs/learn.md, step 2 'Tracing') it sees positions only, every
:data:`~ispace_viz.learn.prediction.PREDICT_DT_S` (optionally noisy); the target at a traced
position is the observed motion direction and the scan is computed from its map — here with two
channels, the static map and the moving agents
(:func:`~ispace_viz.learn.prediction.two_channel_scan`). A VFB model (eq 3–6) is fitted by ridge
least squares; that is the walker's :class:`~ispace_viz.learn.prediction.HabitModel`.

**The space's guess of the habit** is the guiding style whose directions are nearest to the
model's over the situations the space observed (the traced positions with the passer-by where it
was): the score of a style is the mean angle between its direction and the model's there (°), the
smallest wins. (Measured while building this: scoring closed-loop rollouts of the model against
the styles' from held-out situations recognised the habit only 12–14 times in 20 — the fitted
model's 4–6° held-out error drifts over a 3–12 s rollout by as much as the styles differ — while
the direction score on the observed situations recognised all 20.)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ispace_viz.core.walkers import Track
from ispace_viz.core.world import HABITS, Scene, WalkerConfig
from ispace_viz.learn.models import VFB
from ispace_viz.learn.prediction import (
    PREDICT_DT_S,
    AgentsAt,
    HabitModel,
    agent_scan,
    style_predictor,
)
from ispace_viz.learn.scan import range_scan
from ispace_viz.learn.walkers import Crowd, Others

Array = np.ndarray


@dataclass(frozen=True)
class ObserveConfig:
    """Settings of the observation phase (lengths m, times s, speeds m/s).

    Attributes:
        runs: traced runs per walker.
        Z, J, r_max, ridge: the VFB model (Z lines per channel).
        noise: tracking noise σ, m.
        dt: simulation step of the observed runs.
        spread: start/goal offsets of the runs (uniform in ±spread per axis).
        passer_offset: the passer-by's lateral offset from the walker's line (uniform in ±).
        passer_speed, passer_radius: the passer-by.
    """

    runs: int = 6
    Z: int = 16
    J: int = 5
    r_max: float = 3.0
    ridge: float = 1e-3
    noise: float = 0.0
    dt: float = 0.05
    spread: float = 0.3
    passer_offset: float = 0.6
    passer_speed: float = 0.5
    passer_radius: float = 0.25


@dataclass
class Observation:
    """What the space learned about one walker.

    Attributes:
        model: the fitted habit model.
        guess: the nearest guiding style (:data:`~ispace_viz.core.world.HABITS`).
        scores: mean angle between the model's and each style's directions on the observed
            situations, °.
        samples: traced training samples.
        paths: the traced runs (list of (T, 2) arrays; training runs first).
        passers: the passer-by's positions at the same times (list of (T, 2)).
    """

    model: HabitModel
    guess: str
    scores: dict[str, float]
    samples: int
    paths: list[Array]
    passers: list[Array]


def _runs(scene: Scene, w: WalkerConfig, n: int, cfg: ObserveConfig, rng: np.random.Generator
          ) -> tuple[Crowd, Array, Array, Array]:
    """A crowd of n copies of w (one per world) and the passers' starts, velocities and end times."""
    W, D = scene.room
    lo, hi = np.array([0.4, 0.4]), np.array([W - 0.4, D - 0.4])
    starts = np.clip(np.array(w.start) + rng.uniform(-cfg.spread, cfg.spread, (n, 2)), lo, hi)
    goals = np.clip(np.array(w.goal) + rng.uniform(-cfg.spread, cfg.spread, (n, 2)), lo, hi)
    line = goals - starts
    u = line / np.hypot(*line.T)[:, None]
    side = np.column_stack([-u[:, 1], u[:, 0]]) * rng.uniform(-cfg.passer_offset, cfg.passer_offset, (n, 1))
    p_start = np.clip(goals + side, lo, hi)
    p_goal = np.clip(starts + side, lo, hi)
    leg = p_goal - p_start
    dist = np.hypot(*leg.T)
    vel = leg / np.maximum(dist, 1e-9)[:, None] * cfg.passer_speed
    walkers = tuple(replace(w, start=tuple(starts[i]), goal=tuple(goals[i])) for i in range(n))
    return Crowd(scene, walkers, np.arange(n)), p_start, vel, dist / cfg.passer_speed


def _simulate(scene: Scene, crowd: Crowd, p_start: Array, vel: Array, t_stop: Array, cfg: ObserveConfig
              ) -> tuple[Array, Array]:
    """Traced walker and passer positions (T, n, 2) every tracking period until all arrived."""
    n = crowd.n
    every = max(1, int(round(PREDICT_DT_S / cfg.dt)))
    dist = np.hypot(*(crowd.goal - crowd.pos).T)
    steps = int(np.ceil(1.6 * float(np.max(dist / crowd.speed)) / cfg.dt)) + every
    wp, pp = [crowd.pos.copy()], [p_start.copy()]
    for k in range(1, steps + 1):
        t = k * cfg.dt
        passer = p_start + vel * np.minimum(t - cfg.dt, t_stop)[:, None]
        crowd.step(cfg.dt, Others(passer, np.full(n, cfg.passer_radius), np.arange(n)))
        if k % every == 0:
            wp.append(crowd.pos.copy())
            pp.append(p_start + vel * np.minimum(t, t_stop)[:, None])
            if crowd.arrived.all():
                break
    return np.array(wp), np.array(pp)


def _samples(scene: Scene, wp: Array, pp: Array, goals: Array, cfg: ObserveConfig, rng: np.random.Generator
             ) -> tuple[Array, Array, Array, Array, Array]:
    """Traced samples of runs: two-channel goal-frame scans (N, 2Z), unit observed directions in the
    goal frame (N, 2), and the traced positions, goals and passer positions (N, 2) each."""
    p = wp + rng.normal(0.0, cfg.noise, wp.shape) if cfg.noise > 0 else wp
    delta = p[2:] - p[:-2]  # (T-2, n, 2)
    pts, pas = p[1:-1], pp[1:-1]
    g = np.broadcast_to(goals[None], pts.shape)
    keep = np.hypot(delta[..., 0], delta[..., 1]) > max(1e-6, 2.5 * np.sqrt(2) * cfg.noise)
    pts, pas, g, delta = pts[keep], pas[keep], g[keep], delta[keep]
    frame = np.arctan2(g[:, 1] - pts[:, 1], g[:, 0] - pts[:, 0])
    static = range_scan(np.column_stack([pts, frame]), scene, cfg.Z, cfg.r_max)
    moving = agent_scan(pts, frame, pas[:, None, :], np.full((len(pts), 1), cfg.passer_radius),
                        np.ones((len(pts), 1), bool), cfg.Z, cfg.r_max)
    ang = np.arctan2(delta[:, 1], delta[:, 0]) - frame
    return (np.concatenate([static, moving], axis=1), np.column_stack([np.cos(ang), np.sin(ang)]), pts, g, pas)


@dataclass
class _Set:
    scans: Array
    targets: Array


def observe_walker(scene: Scene, index: int, cfg: ObserveConfig = ObserveConfig(), seed: int = 0,
                   walker: WalkerConfig | None = None) -> Observation:
    """Trace walker ``index`` of the scene (or ``walker``), fit its habit model and guess its habit."""
    w = walker if walker is not None else scene.walkers[index]
    rng = np.random.default_rng([seed, index, 4242])
    base = replace(scene, walkers=())
    crowd, p_start, vel, t_stop = _runs(base, w, cfg.runs, cfg, rng)
    wp, pp = _simulate(base, crowd, p_start, vel, t_stop, cfg)
    scans, targets, pts, goals, passers = _samples(base, wp, pp, crowd.goal, cfg, rng)
    vfb = VFB(Z=2 * cfg.Z, J=cfg.J, r_max=cfg.r_max).fit(_Set(scans, targets), cfg.ridge)
    model = HabitModel(vfb, cfg.Z, base)
    n = len(pts)
    agents = AgentsAt(passers[:, None, :], np.full((n, 1), cfg.passer_radius), np.zeros(0, int), np.full(n, -1),
                      np.arange(n), np.full(n, w.radius))
    scores = habit_scores(base, model.vectors(pts, goals, agents), pts, goals, agents)
    guess = min(scores, key=scores.get)
    return Observation(model, guess, scores, n, [wp[:, i] for i in range(wp.shape[1])],
                       [pp[:, i] for i in range(pp.shape[1])])


def habit_scores(scene: Scene, directions: Array, points: Array, goals: Array, agents: AgentsAt) -> dict[str, float]:
    """Mean angle (°) between unit directions (N, 2) and each style's at the same situations."""
    out = {}
    for s in HABITS:
        v = style_predictor(scene, s)(points, goals, agents)
        out[s] = float(np.degrees(np.mean(np.arccos(np.clip(np.sum(v * directions, axis=1), -1.0, 1.0)))))
    return out


def trace_samples(track: Track, t_from: float, t_to: float, dt: float = PREDICT_DT_S) -> tuple[Array, Array]:
    """A track as the space traces it: times (T,) every dt from t_from to t_to and positions (T, 2)."""
    t_to = min(t_to, track.t_end)
    times = np.arange(t_from, t_to + 1e-9, dt) if t_to > t_from else np.array([t_from])
    return times, track.position(times)


def observe_trace(scene: Scene, positions: Array, goal: tuple[float, float], radius: float,
                  agents: Array | None = None, agent_radius: Array | None = None,
                  cfg: ObserveConfig = ObserveConfig(), seed: int = 0) -> Observation:
    """Learn a walker's habit from any traced motion: positions every tracking period (T, 2) — a file
    walker's first seconds, a separate recording, a pedestrian simulator's output.

    As :func:`observe_walker` does for its own runs: the target at a traced position is the observed
    motion direction (central difference), the scan is the space's two-channel goal-frame scan —
    the static map and the moving agents where they were at that time — and VFB (eq 3–6) is fitted
    by ridge least squares; the guess is the nearest guiding style on the traced situations.

    Args:
        scene: the room and the static zones (its walkers are ignored).
        positions: (T, 2) traced positions, m, every :data:`~ispace_viz.learn.prediction.PREDICT_DT_S`.
        goal: where the walker goes (the goal frame of every sample), m.
        radius: the walker's body radius, m.
        agents: (T, M, 2) the other moving agents' positions at the same times (None: none).
        agent_radius: (M,) their body radii, m.

    Raises:
        ValueError: fewer than 3 traced positions that move (nothing to learn from).
    """
    base = replace(scene, walkers=())
    wp = np.asarray(positions, dtype=float).reshape(-1, 1, 2)
    T = wp.shape[0]
    if agents is None or np.asarray(agents).size == 0:
        # no one around: one agent far out of range (the moving channel reads r_max everywhere)
        agents, agent_radius = np.full((T, 1, 2), 1e6), np.array([cfg.passer_radius])
    ag = np.asarray(agents, dtype=float).reshape(T, -1, 2)
    ar = np.asarray(agent_radius, dtype=float).reshape(-1)
    rng = np.random.default_rng([seed, 4243])
    p = wp + rng.normal(0.0, cfg.noise, wp.shape) if cfg.noise > 0 else wp
    delta = p[2:, 0] - p[:-2, 0]
    keep = np.hypot(delta[:, 0], delta[:, 1]) > max(1e-6, 2.5 * np.sqrt(2) * cfg.noise)
    pts, delta, seen = p[1:-1, 0][keep], delta[keep], ag[1:-1][keep]
    if len(pts) < 3:
        raise ValueError(f"the trace has {len(pts)} moving positions (need at least 3 to learn a habit)")
    g = np.broadcast_to(np.asarray(goal, dtype=float), pts.shape)
    frame = np.arctan2(g[:, 1] - pts[:, 1], g[:, 0] - pts[:, 0])
    static = range_scan(np.column_stack([pts, frame]), base, cfg.Z, cfg.r_max)
    n, M = len(pts), ar.size
    radii = np.broadcast_to(ar, (n, M))
    moving = agent_scan(pts, frame, seen, radii, np.ones((n, M), bool), cfg.Z, cfg.r_max)
    ang = np.arctan2(delta[:, 1], delta[:, 0]) - frame
    scans, targets = np.concatenate([static, moving], axis=1), np.column_stack([np.cos(ang), np.sin(ang)])
    vfb = VFB(Z=2 * cfg.Z, J=cfg.J, r_max=cfg.r_max).fit(_Set(scans, targets), cfg.ridge)
    model = HabitModel(vfb, cfg.Z, base)
    view = AgentsAt(seen, np.array(radii), np.zeros(0, int), np.full(n, -1), np.arange(n), np.full(n, radius))
    scores = habit_scores(base, model.vectors(pts, g, view), pts, g, view)
    return Observation(model, min(scores, key=scores.get), scores, n, [wp[:, 0]], [ag[:, k] for k in range(M)])


def observe_file_walker(scene: Scene, index: int, cfg: ObserveConfig = ObserveConfig(),
                        walkers: tuple[WalkerConfig, ...] | None = None) -> Observation:
    """The habit of walker ``index`` (of ``walkers``, default the scene's) learned from a trace: its
    ``habit_track`` if it has one (a separate recording; the other walkers' habit tracks at the same
    times are the agents around it), else the first ``[space] observe_seconds`` of its own track
    (the other file walkers at the same times around it)."""
    ws = scene.walkers if walkers is None else walkers
    w = ws[index]
    tr = w.habit_track or w.track
    if tr is None:
        raise ValueError(f"walker {index} has no trajectory to learn from")
    t0 = tr.t[0]
    t1 = tr.t_end if w.habit_track is not None else t0 + scene.space.observe_seconds
    times, pos = trace_samples(tr, t0, t1)
    goal = tr.end if w.habit_track is not None else w.goal
    # the agents around it in the same recording: the other walkers' own traces at the same times
    own = (lambda o: o.track) if w.habit_track is None else (lambda o: o.habit_track)
    others = [o for j, o in enumerate(ws) if j != index and own(o) is not None]
    agents = np.stack([own(o).position(times) for o in others], 1) if others else None
    radii = np.array([o.radius for o in others]) if others else None
    return observe_trace(scene, pos, goal, w.radius, agents, radii, cfg)


def observe(scene: Scene, cfg: ObserveConfig = ObserveConfig(), seed: int = 0) -> list[Observation]:
    """The observation phase for every walker of the scene (file walkers and walkers with a
    ``habit_trace`` from their traces, :func:`observe_file_walker`; the others by watching them)."""
    return [observe_file_walker(scene, i, cfg) if (w.track is not None or w.habit_track is not None)
            else observe_walker(scene, i, cfg, seed) for i, w in enumerate(scene.walkers)]


__all__ = ["ObserveConfig", "Observation", "habit_scores", "observe", "observe_file_walker", "observe_trace",
           "observe_walker", "trace_samples"]
