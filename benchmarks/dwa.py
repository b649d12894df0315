"""A small dynamic-window approach (Fox, Burgard & Thrun 1997) as a crowd-benchmark peer.

A differential-drive robot (the scenario's radius and top speed, 2 rad/s, accelerations 2 m/s² and
4 rad/s²) samples (v, ω) in its dynamic window every 0.1 s, rolls each pair forward for 2 s at
constant velocity against the walkers extrapolated at their tracked velocity (positions every
0.1 s, as a tracker would see them) and the room's walls, drops the pairs that collide, and takes
the best of progress to the goal, clearance and speed. Vectorized over pairs × walkers × time.
"""

from __future__ import annotations

import time

import numpy as np

from ispace_viz.core.world import Scene

STEP_S = 0.1
HORIZON_S = 2.0
W_MAX = 2.0
ACC_V, ACC_W = 2.0, 4.0
N_V, N_W = 7, 15
#: Weights of heading, clearance and speed in the objective (the original paper's form).
ALPHA, BETA, GAMMA = 1.0, 0.6, 0.3
#: Clearance counted up to this, m.
CLEAR_CAP_M = 1.5


def run_dwa(scene: Scene):
    from benchmarks.crowd import Outcome, in_room

    r = scene.robot
    vmax = r.speed
    n = int(round(scene.sim.duration / STEP_S))
    ts = np.arange(n + 1) * STEP_S
    x, y, th = r.start[0], r.start[1], r.heading
    v, w = 0.0, 0.0
    pos = np.zeros((n + 1, 2))
    pos[0] = (x, y)
    W, D = scene.room
    radii = np.array([wk.radius for wk in scene.walkers])
    tracks = [wk.track for wk in scene.walkers]
    steps = int(round(HORIZON_S / STEP_S))
    tau = np.arange(1, steps + 1) * STEP_S
    goal = np.array(scene.goal)
    prev = np.array([tr.position(0.0) for tr in tracks]).reshape(-1, 2)
    reached, left, end, k_end = False, False, float(ts[-1]), n
    cpu = 0.0
    for k in range(n):
        t = ts[k]
        c0 = time.process_time()
        now = np.array([tr.position(t) for tr in tracks]).reshape(-1, 2)
        vel = (now - prev) / STEP_S if k else np.zeros_like(now)
        prev = now
        vs = np.linspace(max(0.0, v - ACC_V * STEP_S), min(vmax, v + ACC_V * STEP_S), N_V)
        ws = np.linspace(max(-W_MAX, w - ACC_W * STEP_S), min(W_MAX, w + ACC_W * STEP_S), N_W)
        V, Wg = (a.ravel() for a in np.meshgrid(vs, ws))
        # constant (v, ω) arcs, (P, T)
        ang = th + Wg[:, None] * tau[None]
        safe_w = np.where(np.abs(Wg) > 1e-6, Wg, 1.0)[:, None]
        px = np.where(np.abs(Wg)[:, None] > 1e-6, x + V[:, None] / safe_w * (np.sin(ang) - np.sin(th)),
                      x + V[:, None] * tau[None] * np.cos(th))
        py = np.where(np.abs(Wg)[:, None] > 1e-6, y - V[:, None] / safe_w * (np.cos(ang) - np.cos(th)),
                      y + V[:, None] * tau[None] * np.sin(th))
        wall = np.minimum.reduce([px, W - px, py, D - py]) - r.radius  # (P, T)
        if len(tracks):
            fx = now[:, 0][None] + vel[:, 0][None] * tau[:, None]  # (T, M)
            fy = now[:, 1][None] + vel[:, 1][None] * tau[:, None]
            gap = (np.hypot(px[:, :, None] - fx[None], py[:, :, None] - fy[None]) - r.radius - radii).min(axis=2)
            clear = np.minimum(gap, wall).min(axis=1)
        else:
            clear = wall.min(axis=1)
        ok = clear > 0.0
        # progress to the goal over the horizon (the endpoint's heading term of the original stalls a
        # robot whose 2 s arc would overshoot a near goal)
        d0 = np.hypot(goal[0] - x, goal[1] - y)
        d_end = np.hypot(goal[0] - px, goal[1] - py).min(axis=1)
        progress = (d0 - d_end) / max(vmax * HORIZON_S, 1e-9)
        score = (ALPHA * progress + BETA * np.clip(clear, 0, CLEAR_CAP_M) / CLEAR_CAP_M
                 + GAMMA * V / max(vmax, 1e-9))
        if ok.any():
            j = int(np.argmax(np.where(ok, score, -np.inf)))
        else:  # nothing safe: the pair that keeps the most clearance (braking is no escape from a walker
            j = int(np.argmax(clear))  # that does not see the robot)
        v, w = float(V[j]), float(Wg[j])
        if abs(w) > 1e-6:
            x, y, th = (x + v / w * (np.sin(th + w * STEP_S) - np.sin(th)),
                        y - v / w * (np.cos(th + w * STEP_S) - np.cos(th)), th + w * STEP_S)
        else:
            x, y = x + v * STEP_S * np.cos(th), y + v * STEP_S * np.sin(th)
        cpu += time.process_time() - c0
        pos[k + 1] = (x, y)
        if not in_room(scene, pos[k + 1]):
            left, end, k_end = True, float(ts[k + 1]), k + 1
            break
        if np.hypot(x - goal[0], y - goal[1]) <= scene.goal_tolerance:
            reached, end, k_end = True, float(ts[k + 1]), k + 1
            break
    return Outcome(ts[:k_end + 1], pos[:k_end + 1], reached, left, end, cpu)
