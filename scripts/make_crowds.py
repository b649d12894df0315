"""Generate the replayed crowds of the crowd benchmark with PySocialForce (``pip install -e '.[crowds]'``).

Run once; the CSV files under ``scenes/crowds/<scenario>/trialNN.csv`` (columns ``id, t, x, y``,
one row per walker every 0.2 s) are data: the tests and ``python -m benchmarks --only crowd`` read
them without any simulator. The crowd is simulated without the robot (the "invisible robot"
protocol): every controller then meets exactly the same people. ``observe.csv`` beside them is a
separate recording of the same routes (another seed) that the space learns the habits from.

    python scripts/make_crowds.py            # every scenario, 20 trials each (10 for fig4)

Scenarios (rooms and robots: ``benchmarks/crowd_scenarios.py``):

- ``fig4``: the Fig 4 head-on — one walker from (11, 1.8) to (1, 1.8) in the 12 × 3.6 m corridor,
  start and goal offset ±0.3 m, 0.6 m/s ± 15%;
- ``streams``: two streams of 3 walkers each in a 14 × 3.6 m corridor, one with the robot (starting
  beside and behind it, faster than it), one against it;
- ``circle``: 16 walkers on a circle of radius 3 m in a 10 × 8 m room crossing to the antipodal
  point, the robot crossing the room through the centre.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "scenes" / "crowds"
SAMPLE_S = 0.2
SIM_DT = 0.05
#: PySocialForce's desired speed is 1.3 × the initial speed (its max_speed_multiplier).
SPEED_MULTIPLIER = 1.3
#: Within this distance of its goal a walker has arrived and stands, m.
ARRIVED_M = 0.3
#: The observation recording's seed is the trials' plus this.
OBSERVE_SEED_OFFSET = 1000
#: A walker's start keeps at least this centre distance from the robot's start, m (a body gap of
#: 0.05 m for the robot's 0.3 m and the walker's 0.25 m): a walker that starts on the robot makes a
#: trial no controller can pass. A draw that breaks it is drawn again (the others stay as they were).
START_CLEAR_M = 0.6

# PySocialForce 1.1.2 reads the pedestrians' step_width, agent_radius, tau and speed multiplier from
# the top level of its config (PedState gets the whole config), the scene flags from [scene].
CONFIG = f"""
step_width = {SIM_DT}
agent_radius = 0.25
max_speed_multiplier = {SPEED_MULTIPLIER}
tau = 0.5
[scene]
enable_group = false
agent_radius = 0.25
step_width = {SIM_DT}
max_speed_multiplier = {SPEED_MULTIPLIER}
tau = 0.5
resolution = 10
[desired_force]
factor = 1.0
relaxation_time = 0.5
goal_threshold = 0.2
[social_force]
factor = 5.1
lambda_importance = 2.0
gamma = 0.35
n = 2
n_prime = 3
[obstacle_force]
factor = 10.0
sigma = 0.2
threshold = 3.0
"""


def walls(W: float, D: float) -> list[list[float]]:
    """The room's walls as PySocialForce line obstacles [x_min, x_max, y_min, y_max]."""
    return [[0, W, 0, 0], [0, W, D, D], [0, 0, 0, D], [W, W, 0, D]]


def simulate(starts: np.ndarray, goals: np.ndarray, speeds: np.ndarray, room: tuple[float, float],
             duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions (T, N, 2) every SAMPLE_S of N social-force walkers, and the times (T,)."""
    import pysocialforce as psf

    u = goals - starts
    u /= np.hypot(*u.T)[:, None]
    v0 = u * (speeds / SPEED_MULTIPLIER)[:, None]
    state = np.column_stack([starts, v0, goals])
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(CONFIG)
    sim = psf.Simulator(state, obstacles=walls(*room), config_file=f.name)
    Path(f.name).unlink()
    every = int(round(SAMPLE_S / SIM_DT))
    out = [starts.copy()]
    for k in range(1, int(round(duration / SIM_DT)) + 1):
        sim.step()
        if k % every == 0:
            out.append(sim.peds.pos().copy())
    pos = np.clip(np.array(out), 0.26, np.array(room) - 0.26)  # the body stays inside the room
    # a walker that came within ARRIVED_M of its goal stands there (PySocialForce keeps it jittering)
    near = np.hypot(*(pos - goals[None]).transpose(2, 0, 1)) <= ARRIVED_M
    for i in range(pos.shape[1]):
        k = np.flatnonzero(near[:, i])
        if k.size:
            pos[k[0]:, i] = pos[k[0], i]
    return np.arange(len(out)) * SAMPLE_S, pos


def write(path: Path, times: np.ndarray, pos: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = ["id,t,x,y"]
    for i in range(pos.shape[1]):
        p = np.round(pos[:, i], 3)
        moved = np.flatnonzero(np.any(np.abs(np.diff(p, axis=0)) > 0.005, axis=1))
        last = min(len(p) - 1, int(moved[-1]) + 1) if moved.size else 0  # then it stands: the track holds it
        rows += [f"{i},{t:.1f},{x:.3f},{y:.3f}" for t, (x, y) in zip(times[:last + 1], p[:last + 1], strict=True)]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")


def clear_of(p: np.ndarray, robot: tuple[float, float], gap: float) -> bool:
    return float(np.hypot(p[0] - robot[0], p[1] - robot[1])) >= gap


def fig4(rng: np.random.Generator):
    s = np.array([[11.0, 1.8]]) + rng.uniform(-0.3, 0.3, (1, 2))
    g = np.array([[1.0, 1.8]]) + rng.uniform(-0.3, 0.3, (1, 2))
    return s, g, 0.6 * rng.uniform(0.85, 1.15, 1), (12.0, 3.6), 30.0


def streams(rng: np.random.Generator):
    robot = (1.0, 1.8)
    s, g = [], []
    lanes = np.array([0.7, 1.8, 2.9])
    for lane in lanes:  # with the robot: from beside / behind it
        while True:
            p = np.array([rng.uniform(0.4, 2.4), lane + rng.uniform(-0.2, 0.2)])
            if clear_of(p, robot, 0.8):
                break
        s.append(p)
        g.append([13.6, lane + rng.uniform(-0.2, 0.2)])
    for lane in lanes:  # against it
        s.append([rng.uniform(9.0, 13.6), lane + rng.uniform(-0.2, 0.2)])
        g.append([0.4, lane + rng.uniform(-0.2, 0.2)])
    return np.array(s), np.array(g), rng.uniform(0.9, 1.3, 6), (14.0, 3.6), 30.0


def circle(rng: np.random.Generator):
    n = 16
    robot = (5.0, 0.6)  # the start of scenes/crowd_circle.toml
    c = np.array([5.0, 4.0])
    while True:
        ang = 2 * np.pi * (np.arange(n) + 0.5) / n + rng.uniform(-0.08, 0.08, n)
        r = 3.0 + rng.uniform(-0.15, 0.15, n)
        s = c + np.column_stack([np.cos(ang), np.sin(ang)]) * r[:, None]
        if all(clear_of(p, robot, START_CLEAR_M) for p in s):
            break
    g = c - np.column_stack([np.cos(ang), np.sin(ang)]) * r[:, None]
    return s, g, rng.uniform(0.8, 1.2, n), (10.0, 8.0), 30.0


SCENARIOS = {"fig4": (fig4, 10), "streams": (streams, 20), "circle": (circle, 20)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", action="append", default=[], help="scenario name (repeatable)")
    p.add_argument("--out", default=str(OUT), help="folder to write to (default scenes/crowds)")
    p.add_argument("--seed", type=int, default=2026, help="seed of the trials (default 2026, the shipped crowds)")
    args = p.parse_args(argv)
    out = Path(args.out)
    for name, (make, trials) in SCENARIOS.items():
        if args.only and name not in args.only:
            continue
        for k in range(trials):
            rng = np.random.default_rng([args.seed, k, len(name)])
            s, g, v, room, duration = make(rng)
            times, pos = simulate(s, g, v, room, duration)
            write(out / name / f"trial{k:02d}.csv", times, pos)
        # a separate recording of the same routes (other people: another seed) that the space learns
        # the walkers' habits from (`habit_trace`), so no trial is learned from its own future
        rng = np.random.default_rng([args.seed + OBSERVE_SEED_OFFSET, 0, len(name)])
        s, g, v, room, duration = make(rng)
        times, pos = simulate(s, g, v, room, duration)
        write(out / name / "observe.csv", times, pos)
        print(f"{name}: {trials} trials and observe.csv written to {out / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
