"""Navigation that holds in crowds: the sliding-mode law steered by what the Intelligent Space predicts.

Walkers that do not yield defeat a field rebuilt from their current zones: they catch the robot from
behind or from the side, where the field has nothing to say (docs/maths.md, "Crowds"). The
:class:`CrowdController` keeps the robot's *static* field (room walls and static zones, built once,
its guard unchanged — docs/maths.md "From every start: no entry, no stall": no entry into a static
zone, no leaving the room) and lets the space choose, every step, the direction ψ and the speed |v|
the sliding-mode law tracks (|v| is a free input of the law):

1. the walkers' paths predicted over the horizon (``[space] predict``: ``none`` = they stay where
   they are, ``default`` = the traffic rule, ``habit`` = the learned models; the space's 10 Hz
   tracking, :class:`~ispace_viz.learn.space.WalkerController`) — *without the robot*: the robot
   does not count on being avoided;
2. candidate motions — directions around the field's φ_ρ and the robot's heading (forwards or, the
   tricycle's fold of eq 12, backwards), each at a few speeds, and waiting (|v| = 0) — rolled
   forward over the look-ahead (:func:`look_ahead_s`: at least :data:`SAFETY_HORIZON_S`, and at least
   the time the tricycle needs to leave a walker's way) with the time it needs to turn to them;
3. each candidate's body-to-body gap to every predicted walker over that horizon: a candidate is
   *safe* if the gap stays above :data:`MARGIN_M`; among the safe ones the robot takes the one that
   progresses most along the field (with a little hysteresis), and when none is safe the least bad:
   the largest worst gap over the horizon, then the latest first conflict (time to collision) — it
   leaves the way, yields or waits. The margin widens with the look-ahead time
   (:data:`MARGIN_GROWTH`, the predictions' uncertainty) for walkers that move.

The law then tracks ψ: the field sample at the robot keeps its distances and normals (the guard's
barrier and exact-step check see the static boundaries exactly as without walkers) and its ρ is
turned to ψ (S = 0: the chosen direction is piecewise constant).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ispace_viz.core.control.law import sliding_mode_law, speed_profile
from ispace_viz.core.field.navigation import FieldSample, NavigationField
from ispace_viz.core.run.engine import Controls
from ispace_viz.core.scalar.field import FastPathUnavailable, ScalarField
from ispace_viz.core.world import Scene
from ispace_viz.learn.crowd_motion import (
    ROLL_DT_S,
    SAFETY_HORIZON_S,
    candidate_set,
    folded_turn,
    look_ahead_s,
    roll_candidates,
    roll_times,
    unit_vectors,
)
from ispace_viz.learn.crowd_plan import CELL_M, WayMap, way_grid, way_map
from ispace_viz.learn.space import WalkerController

Array = np.ndarray

#: How far along its direction a candidate is checked against the walkers that stand (their place is
#: certain: a direction into one is no way out, however long the turn to it takes), m.
STANDING_LOOK_M = 1.0
#: Body-to-body gap a safe candidate keeps from every predicted walker, m, and its growth with the
#: look-ahead time (the predictions' uncertainty), m/s.
MARGIN_M = 0.2
MARGIN_GROWTH = 0.1
#: The gap kept from a walker that stands (arrived, or at the end of its file), m.
STANDING_MARGIN_M = 0.05
#: Share of its progress a candidate loses for turning the chosen direction round by π (hysteresis),
#: and the share of the best progress for which the previous direction, still safe, is kept.
HYSTERESIS = 0.3
COMMIT_SHARE = 0.8
#: The crowd's predictions are refreshed this often, s, and rolled forward at this step, s (the
#: traffic-rule roll-out is most of the cost per simulated second; the path in between is linear).
CROWD_PREDICT_S = 0.25
CROWD_ROLL_S = 0.5
#: The way around the standing crowd (:mod:`ispace_viz.learn.crowd_plan`) is rebuilt at most this often, s.
WAY_REFRESH_S = 0.5



def choose_motion(p0: Array, phi: float, phi_ref: float, speed: float, wheelbase: float, robot_radius: float,
                  walkers: Array, walker_radius: Array, room: tuple[float, float], wall_margin: float,
                  prev_psi: float | None, goal_m: float = np.inf, moving: Array | None = None,
                  way: WayMap | None = None, horizon_s: float = SAFETY_HORIZON_S,
                  walker_speed: Array | None = None) -> tuple[float, float, bool]:
    """The space's choice (ψ rad, |v| m/s, safe) for one robot (see the module docstring).

    Args:
        p0: (2,) robot position; phi: heading; phi_ref: the static field's direction φ_ρ, rad.
        walkers: (T, M, 2) predicted walker positions at the roll-out times ``roll_times(horizon_s)`` (a
            walker may appear several times: one column per hypothesis of where it goes).
        walker_radius: (M,) body radii, m.
        room, wall_margin: the room (W, D) and its walls' margin, m (a candidate must stay inside).
        prev_psi: the previous choice (hysteresis), or None.
        goal_m: distance to the goal, m (no candidate drives further: the robot stops there).
        moving: (M,) False for a walker that stands (its margin does not grow); default all True.
        way: the way around the standing crowd (:mod:`ispace_viz.learn.crowd_plan`), or None: a
            candidate's progress is then how much it shortens that way, not its advance along φ_ρ.
        horizon_s: the look-ahead against the moving walkers, s (:func:`look_ahead_s`).
        walker_speed: (M,) the fastest each column moves over the roll-out times, m/s (default 2).
    """
    times = roll_times(horizon_s)
    T = len(times)
    if moving is None:
        moving = np.ones(walkers.shape[1], bool)
    # only walkers that can come within the margins matter: one that moves at most walker_speed from
    # where it is at the first roll-out time, one that stands within the straight look of a candidate
    vw = 2.0 if walker_speed is None else np.asarray(walker_speed, dtype=float)
    near = np.where(moving, (speed + vw + MARGIN_GROWTH) * times[-1] + MARGIN_M, STANDING_LOOK_M + STANDING_MARGIN_M)
    walker_radius = np.asarray(walker_radius, dtype=float)
    reach = np.hypot(*(walkers[0] - np.asarray(p0, dtype=float)).T) <= near + robot_radius + walker_radius
    walkers, walker_radius, moving = walkers[:, reach], walker_radius[reach], np.asarray(moving)[reach]
    psi, s = candidate_set(phi_ref, phi, speed, prev_psi)
    path = roll_candidates(np.asarray(p0, dtype=float), phi, psi, s, wheelbase, times, goal_m, speed)  # (C, T, 2)
    if walkers.shape[1]:
        rel = path[:, :, None, :] - walkers[None]
        gap = np.sqrt(np.einsum("ctmk,ctmk->ctm", rel, rel)) - robot_radius - walker_radius[None, None, :]
        # predictions grow less certain with time: the margin widens (a cone around each predicted path)
        mv = np.asarray(moving, dtype=bool).reshape(1, 1, -1)
        grow = MARGIN_GROWTH * times[None, :, None]
        g = np.where(mv, gap - grow, np.inf).min(axis=2)  # (C, T): the moving walkers, timed
        if not mv.all():
            # a standing walker is a fixed obstacle: check the candidate's straight segment (as far as
            # STANDING_LOOK_M or the goal), whatever the time it takes to get there, with a small margin
            look = np.linspace(0.0, min(STANDING_LOOK_M, goal_m), 16)
            u = unit_vectors(psi)
            seg = np.asarray(p0, dtype=float)[None, None, :] + look[None, :, None] * u[:, None, :]  # (C, L, 2)
            st = walkers[0, ~mv[0, 0]]
            d = np.hypot(seg[:, :, None, 0] - st[None, None, :, 0], seg[:, :, None, 1] - st[None, None, :, 1])
            blocked = ((d - robot_radius - walker_radius[~mv[0, 0]][None, None, :]).min(axis=(1, 2))
                       < STANDING_MARGIN_M) & (s > 0)
            g = np.where(blocked[:, None], -np.inf, g)
    else:
        g = np.full(path.shape[:2], np.inf)
    W, D = room
    m = wall_margin
    kp = len(times) - 1  # the last step of the moving walkers' horizon
    short = path[:, :kp + 1]  # the room's walls over the short horizon (the guard keeps the robot in anyway)
    inside = ((short[..., 0] >= m) & (short[..., 0] <= W - m) & (short[..., 1] >= m) & (short[..., 1] <= D - m)).all(1)
    bad = g < MARGIN_M
    safe = ~bad.any(axis=1) & inside
    # progress = how far the candidate gets along the field's direction within the horizon (turning
    # time included: a candidate that must first turn round gets less far)
    if way is not None:
        w0 = way.near(p0)
        w1 = way.at(path[:, kp])
        # into a blocked cell: the least progress (a candidate still, if nothing else is safe)
        progress = np.where(np.isfinite(w1), (w0 - w1) / times[kp], -2.0 * speed)
    else:
        u_ref = np.array([np.cos(phi_ref), np.sin(phi_ref)])
        progress = (path[:, kp] - np.asarray(p0, dtype=float)) @ u_ref / times[kp]
    if prev_psi is not None:  # a relative discount: any progress still beats waiting (no stall near the goal)
        change = np.abs(np.angle(np.exp(1j * (psi - prev_psi))))
        progress = np.where(progress > 0, progress * (1.0 - HYSTERESIS * change / np.pi), progress)
    if safe.any():
        j = int(np.argmax(np.where(safe, progress, -np.inf)))
        if prev_psi is not None:  # keep the previous direction while it is safe and nearly as good
            same = safe & (change < 1e-9) & (s > 0)
            if same.any():
                k = int(np.argmax(np.where(same, progress, -np.inf)))
                if progress[k] >= COMMIT_SHARE * progress[j] and progress[k] > 0:
                    j = k
        return float(psi[j]), float(s[j]), True
    # nothing safe: the least bad — the largest worst gap over the horizon (leave the way), then the
    # latest first conflict (yield: it buys time for the next choice)
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), T)  # steps to the first conflict
    key = np.where(inside, np.round(g.min(axis=1), 2) * 100.0 + first / T, -np.inf)
    j = int(np.argmax(key))
    return float(psi[j]), float(s[j]), False


class CrowdController(WalkerController):
    """The robot among walkers on the static field, steered and paced by the space's predictions.

    Same arguments as :class:`~ispace_viz.learn.space.WalkerController` (the walkers, their record,
    the predictions and the tracking are its); the field is the scene's static one.
    """

    def __init__(self, scene: Scene, *args, **kwargs) -> None:
        self.static_field = scene.build_field()
        self._scalar_field = ScalarField.of(self.static_field)
        self._top: Array | None = None  # the walkers' top speeds (made when first needed)
        super().__init__(scene, *args, **kwargs)
        self._psi: list[float | None] = [None] * self.K
        r = scene.robot
        self._grid = way_grid(self.static_scene, r.radius)
        none = np.zeros((0, 2))
        self._open_way = way_map(self._grid, r.radius, none, np.zeros(0), none, np.zeros(0))
        self._ways: dict[int, tuple[bytes, WayMap, float]] = {}
        self._cols: dict[tuple, tuple[Array, Array, Array]] = {}
        self._mine = [np.flatnonzero(self.crowd.world == k) for k in range(self.K)]  # each world's walkers
        self.safe_share = [0, 0]  # steps with a safe candidate, all steps (diagnostics)

    def sample(self, points: Array) -> FieldSample:
        """The static field at points (N, 2): one robot's on the field's scalar twin (numpy costs ~10×
        at N = 1; a point the twin cannot do falls back to the vectorized evaluation)."""
        if len(points) != 1:
            return self.static_field.evaluate(points)
        try:
            s = self._scalar_field.evaluate(float(points[0, 0]), float(points[0, 1]))
        except FastPathUnavailable:
            return self.static_field.evaluate(points)
        return FieldSample(np.array([[s.rho_x, s.rho_y]]), np.array([[[s.j00, s.j01], [s.j10, s.j11]]]),
                           np.array([s.d1]), np.array([s.d2]), np.array([s.k1], np.intp), np.array([s.k2], np.intp),
                           np.array([s.lam]), np.array([s.inside]), np.array([[s.n1x, s.n1y]]),
                           np.array([[s.n2x, s.n2y]]))

    @cached_property
    def look_s(self) -> float:
        """The look-ahead against the moving walkers, s (:func:`look_ahead_s` of the robot and the mode)."""
        r = self.scene.robot
        return look_ahead_s(r.speed, r.wheelbase, r.radius, self.predictor is not None)

    def _build(self, k: int, zones: list) -> NavigationField:
        if k == 0:
            self.record.zones = ()
        return self.static_field

    def zones(self) -> list:
        """Refresh the predicted paths at the tracking rate (no zones are built: the field is static)."""
        c = self.crowd
        if self.predictor is not None and self.horizon > 0 and c.n and c.t - self._pred_t >= CROWD_PREDICT_S - 1e-9:
            from ispace_viz.learn.prediction import predict_paths

            # the robot is left out of the predictions: it must not count on being avoided (a walker that
            # walks into a robot is still a collision; file walkers and reactive = false ones never yield)
            none = np.zeros((0, 2))
            far = self._all_far()
            self.record.paths = None if far else predict_paths(
                self.predictor, c.pos, c.goal, c.speed, c.radius, c.world, c.arrived, none, none, np.zeros(0),
                np.zeros(0, int), self.look_s, CROWD_ROLL_S)
            self._pred_origin = c.pos.copy()
            self._pred_speed = c.speed.copy()  # each predicted path moves at most this, m/s
            self._pred_t = c.t
        return []

    def _all_far(self) -> bool:
        """Whether every walker is too far from its world's robot to matter to the choice until the next
        prediction: further than both can close, at their top speeds, over the look-ahead and the time
        to the next prediction (:func:`choose_motion` would leave every one of them out; then nothing
        is predicted, and the choice is the same)."""
        c, r = self.crowd, self.scene.robot
        if self._top is None:
            self._top = c.top_speed()
        until = CROWD_PREDICT_S + self.scene.sim.dt + ROLL_DT_S
        need = ((r.speed + self._top + MARGIN_GROWTH) * self.look_s + MARGIN_M + r.radius + c.radius
                + (r.speed + 2.0 * self._top) * until)
        return bool((np.hypot(*(c.pos - self._robot[c.world]).T) > need).all())

    def predicted(self) -> Array:
        """(T, H·W, 2) walker positions at the roll-out times (``roll_times(look_s)``) under H hypotheses: the
        latest prediction (moved with the walkers since it was made) and the tracker's constant
        velocity; ``none``: one, where they are now."""
        c = self.crowd
        now = c.pos
        paths = self.record.paths
        times = roll_times(self.look_s)
        if self.predictor is None or paths is None:
            self._ahead_speed = np.zeros(c.n)
            return np.broadcast_to(now, (len(times), c.n, 2))
        stand = c.arrived[None, :, None]
        vel = c.velocity
        straight = now[None] + np.where(stand, 0.0, vel[None] * times[:, None, None])  # the tracker's
        self._ahead_speed = np.concatenate([self._pred_speed, np.where(c.arrived, 0.0, np.hypot(*vel.T))])
        return np.concatenate([self._model_ahead(times), straight], axis=1)

    def _model_ahead(self, times: Array) -> Array:
        c = self.crowd
        now = c.pos
        paths = self.record.paths
        q = (c.t - self._pred_t + times) / CROWD_ROLL_S
        fq, last = np.floor(q), paths.shape[1] - 1
        i0 = np.minimum(np.maximum(fq.astype(int), 0), last)
        i1 = np.minimum(i0 + 1, last)
        f = (q - fq)[:, None, None]
        p = (1 - f) * paths[:, i0].transpose(1, 0, 2) + f * paths[:, i1].transpose(1, 0, 2)
        return p + (now - self._pred_origin)[None]

    def _columns(self, k: int, hyp: int) -> tuple[Array, Array, Array]:
        """World k's columns of :meth:`predicted` (H hypotheses), radii and which move (once per arrival)."""
        c = self.crowd
        mine = self._mine[k]
        key = (k, hyp, c.arrived[mine].tobytes())
        got = self._cols.get(key)
        if got is None:
            cols = (mine[None, :] + c.n * np.arange(hyp)[:, None]).ravel()
            got = self._cols[key] = (cols, np.tile(c.radius[mine], hyp), np.tile(~c.arrived[mine], hyp))
        return got

    def way(self, k: int, p0: Array) -> WayMap | None:
        """World k's way map around its standing and arriving walkers (rebuilt when one arrives), or
        None while they do not lengthen the robot's way from p0 (then the field leads)."""
        c = self.crowd
        mine = self._mine[k]
        if not mine.size:
            return None
        key = c.arrived[mine].tobytes()
        got = self._ways.get(k)
        # rebuilt when someone arrived, at most every WAY_REFRESH_S (arrivals come in bursts; the
        # candidates' own check sees a walker who has just stopped)
        if got is None or (got[0] != key and c.t - got[2] >= WAY_REFRESH_S - 1e-9):
            st, mv = mine[c.arrived[mine]], mine[~c.arrived[mine]]
            r = self.scene.robot
            got = (key, way_map(self._grid, r.radius, c.pos[st], c.radius[st], c.final_goal[mv], c.radius[mv]), c.t)
            self._ways[k] = got
        w = got[1]
        here = w.near(p0)
        longer = here - self._open_way.at_point(float(p0[0]), float(p0[1]))
        return w if np.isfinite(here) and longer > 2 * CELL_M else None

    def __call__(self, t, x, y, phi, beta) -> Controls:
        ids = np.arange(self.K) if self.episode is None or np.ndim(t) else self.episode.running_ids
        if np.ndim(t) == 0:
            self._advance(float(t), ids, x, y)
        sc, r = self.scene, self.scene.robot
        points = np.stack([x, y], -1)
        sample = self.sample(points)
        ahead = self.predicted()
        c = self.crowd
        rho = sample.rho.copy()
        vmag = speed_profile(sc.goal_distance(x, y), r.speed, r.slowdown_radius, r.min_speed)
        hyp = ahead.shape[1] // max(c.n, 1)  # hypotheses per walker (columns of ahead: hypothesis-major)
        for i, k in enumerate(ids):
            cols, radii, moving = self._columns(int(k), hyp)
            way = self.way(int(k), points[i])
            phi_ref = float(np.arctan2(rho[i, 1], rho[i, 0]))
            down = None if way is None else way.descent(points[i])
            phi_ref = phi_ref if down is None else down
            psi, s, safe = choose_motion(points[i], float(phi[i]), phi_ref, r.speed, r.wheelbase, r.radius,
                                         ahead[:, cols], radii, sc.room,
                                         sc.walls.margin if sc.walls.enabled else 0.0, self._psi[k],
                                         float(np.hypot(x[i] - sc.goal[0], y[i] - sc.goal[1])), moving,
                                         way, self.look_s, self._ahead_speed[cols])
            if np.ndim(t) == 0:
                self._psi[k] = psi
                self.safe_share[0] += int(safe)
                self.safe_share[1] += 1
            norm = float(np.hypot(rho[i, 0], rho[i, 1])) or 1.0
            rho[i] = norm * np.cos(psi), norm * np.sin(psi)
            # a large turn is made on the spot (θ saturates at ±π/2) at the full rate |v|/L; then at s
            turning = s > 0 and float(folded_turn(psi, float(phi[i]))) >= sc.controller.epsilon
            vmag[i] = vmag[i] if turning else min(vmag[i], s)
        steered = FieldSample(rho, np.zeros_like(sample.jac), sample.d1, sample.d2, sample.k1, sample.k2,
                              sample.lam, sample.inside, sample.normal1, sample.normal2)
        law = sliding_mode_law(self.static_field, steered, points, phi, beta, r.wheelbase, vmag, sc.controller,
                               sc.sim.dt)
        return Controls(law.theta, law.v, law.sigma, law.beta, law.phi_rho, law.S, sample.lam, sample)


def walker_controller_for(scene: Scene) -> type[WalkerController]:
    """The controller class of the scene's ``[space] navigation``: :class:`CrowdController` for
    ``crowd``, :class:`~ispace_viz.learn.space.WalkerController` for ``field``."""
    return CrowdController if scene.space.navigation == "crowd" else WalkerController


__all__ = ["CrowdController", "walker_controller_for", "MARGIN_M", "SAFETY_HORIZON_S", "candidate_set", "choose_motion",
           "folded_turn", "look_ahead_s", "roll_candidates", "roll_times"]
