"""The crowd benchmark: every controller on the same replayed crowds ("invisible robot" protocol).

The crowds are the CSV files of ``scenes/crowds/<scenario>/`` (generated once by
``scripts/make_crowds.py`` with PySocialForce, without the robot): each trial's walkers replay their
file exactly, whatever the robot does, so every controller meets exactly the same people. Each
controller drives a robot of the scenario's radius and top speed from its start to its goal; the
positions are judged with the project's own metrics (:mod:`ispace_viz.learn.crowd_metrics`, body
discs, the same time step for all).

Controllers: ours (the sliding-mode law on the Intelligent Space's field, ``predict`` none /
default / habit), IR-SIM 2.12's own robots (a differential-drive robot with its ``rvo`` and ``sfm``
behaviours; the walkers are IR-SIM omni obstacles set to the replayed state each step), and a small
dynamic-window approach (:mod:`benchmarks.dwa`).
"""

from __future__ import annotations

import contextlib
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ispace_viz.core.world import Scene, WalkerConfig
from ispace_viz.learn.crowd_metrics import CrowdMetrics, aggregate, body_gaps_over_time, crowd_metrics, path_length
from ispace_viz.scene import load_scene
from ispace_viz.scene_walkers import read_track

ROOT = Path(__file__).resolve().parents[1]
CROWDS = ROOT / "scenes" / "crowds"


@dataclass(frozen=True)
class Scenario:
    """A crowd scenario: the base scene (room, robot, goal, sim) and its replayed trials."""

    name: str
    label: str
    scene_file: str
    folder: str
    walkers: int
    root: Path | None = None  # where the crowds are (default scenes/crowds)

    @property
    def path(self) -> Path:
        return (self.root or CROWDS) / self.folder

    def trials(self) -> list[Path]:
        return sorted(self.path.glob("trial*.csv"))

    def base(self) -> Scene:
        return load_scene(ROOT / "scenes" / self.scene_file).scene

    def scene(self, trial: Path, base: Scene | None = None) -> Scene:
        """The base scene with the trial's walkers as file walkers (axes and radius of the base's)."""
        base = base or self.base()
        proto = base.walkers[0] if base.walkers else WalkerConfig((0.0, 0.0), (1.0, 0.0))
        ws = []
        observe = self.path / "observe.csv"
        for i in range(self.walkers):
            tr = read_track(trial, str(i))
            habit = read_track(observe, str(i)) if observe.exists() else None  # learned from another recording
            ws.append(WalkerConfig(start=tr.start, goal=tr.end, speed=1.0, axes=proto.axes, radius=proto.radius,
                                   reactive=False, track=tr, habit_track=habit))
        # every controller at the same 10 Hz control rate (IR-SIM's and the DWA's step); the sliding
        # law's ε widened for it (ε ≥ θ₀|v|dt/L with margin, docs/maths.md "Sliding-mode tracking")
        ctl = replace(base.controller, epsilon=max(base.controller.epsilon, CONTROL_EPSILON))
        return replace(base, walkers=tuple(ws), sim=replace(base.sim, dt=CONTROL_DT_S), controller=ctl)


#: The control period of every controller in the benchmark, s, and the sliding law's ε at it, rad.
CONTROL_DT_S = 0.1
CONTROL_EPSILON = 0.4


SCENARIOS = (
    Scenario("fig4", "Fig 4 head-on (1 walker)", "fig4_two_walkers.toml", "fig4", 1),
    Scenario("streams", "two streams, 6 walkers", "crowd_streams.toml", "streams", 6),
    Scenario("circle", "circle crossing, 16 walkers", "crowd_circle.toml", "circle", 16),
)
#: The same scenarios on crowds the parameters were never tuned on (``scenes/crowds/heldout/``,
#: ``python scripts/make_crowds.py --seed 7 --out scenes/crowds/heldout``).
HELDOUT = tuple(Scenario(f"heldout {s.name}", f"{s.label}, held-out", s.scene_file, f"heldout/{s.folder}", s.walkers)
                for s in SCENARIOS)


@dataclass
class Outcome:
    """One controller on one trial: the robot's positions at the times t, and the outcome."""

    t: np.ndarray
    robot: np.ndarray
    reached: bool
    left_room: bool
    end_time: float
    cpu_s: float


#: Every run is judged on this time grid (the robot's positions interpolated linearly between its own
#: steps): a peer stepping at 0.1 s would otherwise be checked half as often as ours, s.
JUDGE_DT_S = 0.05


def judge(scene: Scene, out: Outcome) -> CrowdMetrics:
    """The project's metrics of a run from its robot positions (the walkers replayed at the same times)."""
    ts = np.arange(0.0, out.end_time + 1e-9, JUDGE_DT_S)
    if ts[-1] < out.end_time - 1e-9:
        ts = np.append(ts, out.end_time)
    out = Outcome(ts, np.column_stack([np.interp(ts, out.t, out.robot[:, 0]), np.interp(ts, out.t, out.robot[:, 1])]),
                  out.reached, out.left_room, out.end_time, out.cpu_s)
    walkers = np.stack([w.track.position(ts) for w in scene.walkers], 1) if scene.walkers else np.zeros((len(ts), 0, 2))
    rows = ts <= out.end_time + 1e-9
    gaps = body_gaps_over_time(out.robot[rows], scene.robot.radius, walkers[rows], [w.radius for w in scene.walkers])
    return crowd_metrics(gaps, out.reached, out.left_room, out.end_time, path_length(out.robot[rows]), out.cpu_s)


def in_room(scene: Scene, p: np.ndarray) -> bool:
    W, D = scene.room
    r = scene.robot.radius
    return bool(r <= p[0] <= W - r and r <= p[1] <= D - r)


# ---- ours ------------------------------------------------------------------------------------

def run_ours(scene: Scene, mode: str) -> Outcome:
    """The project's robot among the replayed walkers (``learn.space``), predict = mode."""
    from ispace_viz.learn.crowd_nav import CrowdController
    from ispace_viz.learn.habits import observe
    from ispace_viz.learn.space import run_worlds

    sc = replace(scene, space=replace(scene.space, predict=mode))
    c0 = time.process_time()
    models = [o.model for o in observe(sc)] if mode == "habit" else None
    cpu_observe = time.process_time() - c0
    ctrl = CrowdController(sc, mode, models=models)
    r = sc.robot
    run = run_worlds(sc, ctrl, np.array([[r.start[0], r.start[1], r.heading]]), "trajectory")[0]
    tr = run.trajectory
    m = run.metrics
    end = float(tr.t[-1])
    left = bool(tr.end_reason == "left_room") if hasattr(tr, "end_reason") else False
    cpu = (m.cpu_per_sim_second or 0.0) * end
    del cpu_observe  # the observation phase is learning, not control: not in the per-second cost
    return Outcome(np.asarray(tr.t), np.column_stack([tr.x, tr.y]), run.reached_goal, left, end, cpu)


# ---- IR-SIM ----------------------------------------------------------------------------------

def _irsim_world(scene: Scene, behavior: str, step: float) -> str:
    W, D = scene.room
    r = scene.robot
    v = r.speed
    beh = (f"{{name: 'rvo', vxmax: {v}, vymax: {v}, acce: 1.0, factor: 1.0, mode: 'rvo'}}" if behavior == "rvo"
           else f"{{name: 'sfm', vmax: {v}}}")
    states = ", ".join(f"[{w.start[0]:.4f}, {w.start[1]:.4f}, 0]" for w in scene.walkers)
    radii = [w.radius for w in scene.walkers]
    obstacles = ""
    if scene.walkers:
        shapes = ", ".join(f"{{name: 'circle', radius: {rad}}}" for rad in radii)
        obstacles = (f"  - number: {len(scene.walkers)}\n    distribution: {{name: 'manual'}}\n"
                     f"    kinematics: {{name: 'omni'}}\n    shape: [{shapes}]\n    state: [{states}]\n")
    # no wall obstacles: IR-SIM's rvo and sfm robots given the room as a linestring stop 1.3–2.3 m
    # short of a goal 1 m from an end wall (measured on fig4 without walkers); leaving the room
    # still counts as a failure (judged here)
    walls = ""
    return (f"world:\n  height: {D}\n  width: {W}\n  step_time: {step}\n  sample_time: {step}\n"
            "  offset: [0, 0]\n  collision_mode: 'unobstructed'\n  control_mode: 'auto'\n"
            "robot:\n  - kinematics: {name: 'diff'}\n"
            f"    shape: {{name: 'circle', radius: {r.radius}}}\n"
            f"    state: [{r.start[0]}, {r.start[1]}, {r.heading}]\n"
            f"    goal: [{scene.goal[0]}, {scene.goal[1]}, 0]\n    goal_threshold: {0.65 * scene.goal_tolerance}\n"
            f"    vel_max: [{v}, 2.0]\n    vel_min: [-{v}, -2.0]\n    acce: [2.0, 4.0]\n    behavior: {beh}\n"
            f"obstacle:\n{obstacles}{walls}")


def run_irsim(scene: Scene, behavior: str, step: float = 0.1) -> Outcome:
    """IR-SIM's diff-drive robot with its ``rvo`` or ``sfm`` behaviour among the replayed walkers."""
    from benchmarks.irsim_peer import make_env

    env = make_env(_irsim_world(scene, behavior, step))
    robot = env.robot
    peds = [o for o in env.obstacle_list if o.shape == "circle"]
    tracks = [w.track for w in scene.walkers]
    n = int(round(scene.sim.duration / step))
    ts = np.arange(n + 1) * step
    pos = np.zeros((n + 1, 2))
    pos[0] = scene.robot.start
    reached, left, end = False, False, float(ts[-1])
    cpu = 0.0
    k_end = n
    for k in range(n):
        t = ts[k]
        c0 = time.process_time()
        for o, tr in zip(peds, tracks, strict=True):
            p = tr.position(t)
            o.set_state([p[0], p[1], 0.0])  # heading 0: IR-SIM turns an omni velocity by the heading
            o.set_velocity(list(tr.velocity(t)))
        with contextlib.redirect_stdout(sys.stderr):
            env.step()
        cpu += time.process_time() - c0
        s = robot.state[:2, 0]
        pos[k + 1] = s
        if not in_room(scene, s):
            left, end, k_end = True, float(ts[k + 1]), k + 1
            break
        if np.hypot(s[0] - scene.goal[0], s[1] - scene.goal[1]) <= scene.goal_tolerance:
            reached, end, k_end = True, float(ts[k + 1]), k + 1
            break
    return Outcome(ts[:k_end + 1], pos[:k_end + 1], reached, left, end, cpu)


# ---- the table -------------------------------------------------------------------------------

#: Controllers in table order: (name, how to run one trial).
def controllers(irsim: bool = True) -> list[tuple[str, object]]:
    from benchmarks.dwa import run_dwa

    out = [(f"ours (predict {m})", (lambda sc, m=m: run_ours(sc, m))) for m in ("none", "default", "habit")]
    if irsim:
        out += [("IR-SIM rvo", lambda sc: run_irsim(sc, "rvo")), ("IR-SIM sfm", lambda sc: run_irsim(sc, "sfm"))]
    out += [("DWA", run_dwa)]
    return out


def run_benchmark(scenarios: tuple[Scenario, ...] = SCENARIOS, trials: int | None = None, irsim: bool = True,
                  log=None) -> dict:
    """{scenario: {controller: aggregate(...)}} over the trials (all of them, or the first ``trials``)."""
    out: dict = {}
    for sc in scenarios:
        base = sc.base()
        files = sc.trials()[:trials] if trials else sc.trials()
        scenes = [sc.scene(f, base) for f in files]
        out[sc.name] = {"label": sc.label, "trials": len(files), "controllers": {}, "per_trial": {}}
        ctrls = controllers(irsim)
        runs: dict[str, list[CrowdMetrics]] = {name: [] for name, _ in ctrls}
        for s in scenes:  # trial by trial, every controller in turn: their CPU times see the same load
            for name, fn in ctrls:
                runs[name].append(judge(s, fn(s)))
        for name, _ in ctrls:
            agg = aggregate(runs[name])
            out[sc.name]["controllers"][name] = agg
            out[sc.name]["per_trial"][name] = [bool(m.success) for m in runs[name]]
            if log:
                log(f"{sc.name:8s} {name:22s} success {agg['success_rate']:.0%}  collisions "
                    f"{agg['collision_rate']:.0%}  cpu {1e3 * (agg['cpu_per_sim_second'] or 0):.1f} ms/s")
    return out


def markdown_table(result: dict) -> str:
    """The crowd table: one row per scenario × controller."""
    head = ["scenario", "controller", "success", "collision", "time to goal s", "min distance m", "discomfort",
            "path m", "CPU ms / sim s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def f(v, spec):
        return "–" if v is None else format(v, spec)

    for block in result.values():
        for name, a in block["controllers"].items():
            cpu = None if a.get("cpu_per_sim_second") is None else 1e3 * a["cpu_per_sim_second"]
            lines.append("| " + " | ".join([
                f"{block['label']} ({block['trials']} trials)", name, f"{100 * a['success_rate']:.0f}%",
                f"{100 * a['collision_rate']:.0f}%", f(a["time_to_goal_mean"], ".1f"),
                f(a["min_walker_distance_median"], ".2f"), f"{100 * a['discomfort_mean']:.1f}%",
                f(a["path_length_mean"], ".2f"), f(cpu, ".1f")]) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m benchmarks.crowd --crowds DIR``: the crowd table on any folder of crowds (made by
    ``scripts/make_crowds.py --seed N --out DIR``), with each controller's successes trial by trial."""
    import argparse

    from benchmarks import irsim_peer

    p = argparse.ArgumentParser(prog="python -m benchmarks.crowd", description=main.__doc__.splitlines()[0])
    p.add_argument("--crowds", type=Path, default=CROWDS, help="folder with fig4/, streams/, circle/")
    p.add_argument("--only", action="append", default=[], help="scenario (fig4, streams, circle; repeatable)")
    p.add_argument("--trials", type=int, default=None, help="the first N trials only")
    args = p.parse_args(argv)
    scs = tuple(replace(s, root=args.crowds) for s in SCENARIOS if not args.only or s.name in args.only)
    scs = tuple(s for s in scs if s.trials())
    if not scs:
        print(f"{args.crowds}: no trial*.csv under {', '.join(s.folder for s in SCENARIOS)}", file=sys.stderr)
        return 2
    res = run_benchmark(scs, args.trials, irsim=irsim_peer.available() is None,
                        log=lambda m: print(m, file=sys.stderr, flush=True))
    print(markdown_table(res))
    for name, block in res.items():
        print(f"\n{name}, successes by trial (1 = success):")
        for ctrl, ok in block["per_trial"].items():
            print(f"  {ctrl:22s} {''.join('1' if o else '.' for o in ok)}  {sum(ok)}/{len(ok)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
