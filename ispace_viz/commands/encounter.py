"""``ispace-viz encounter``: the paper's Fig 4 — N randomised trials × predict none / default / habit.

Prints one table (rich) with each mode's collision rate, robot success, body-to-body distance and
time to goal, and the learned-habit accuracy; ``--json`` prints exactly one strict JSON object
``{"scene", "trials", "none", "default", "habit", "habit_accuracy", …}``.

``--replay-out DIR`` records one encounter for the sandbox's replay view instead (the scene's own
starts, or ``--trial K`` of the N randomised variants): predict none / default / habit with the
robot's and every walker's trajectory, written as a replay folder (``serve --replay DIR`` or
"Load replay" in the GUI opens it); it prints one line per mode (``--json``: one object).
"""

from __future__ import annotations

import argparse
import sys

from ispace_viz.jsonout import dumps
from ispace_viz.scene import SceneError, load_scene

HELP = "the paper's Fig 4: randomised walker encounters with predict = none, default and habit"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file (TOML) with at least one [[walker]]")
    p.add_argument("--trials", type=int, default=40, metavar="N", help="randomised trials (default 40)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the trials and observations (default 0)")
    p.add_argument("--habit", default="scene", choices=("scene", "random"),
                   help="walkers keep the scene's habit (default) or get a random one per trial")
    p.add_argument("--horizon", type=float, default=None, metavar="T", help="prediction horizon, s (default: [space])")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override a scene value, VALUE parsed as TOML (repeatable)")
    p.add_argument("--replay-out", metavar="DIR", default=None,
                   help="record one encounter (none / default / habit, robot and walkers) as a replay folder "
                        "for `serve --replay DIR` instead of the trial statistics")
    p.add_argument("--trial", type=int, default=None, metavar="K",
                   help="with --replay-out: record trial K (0 … N−1) of the randomised variants "
                        "(default: the scene's own starts)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def _fmt(v, spec: str, unit: str = "") -> str:
    return "–" if v is None else f"{v:{spec}}{unit}"


def main(args: argparse.Namespace) -> int:
    from ispace_viz.learn.encounter import EncounterConfig, run_encounter

    cfg = EncounterConfig(trials=args.trials, seed=args.seed, habit=args.habit, horizon=args.horizon)
    try:
        cfg.validate()
    except ValueError as e:
        key, _, msg = str(e).partition(": ")
        raise SceneError("error", f"--{key.replace('_', '-')}", msg) from None
    loaded = load_scene(args.scene, args.overrides)
    for w in loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    scene = loaded.scene
    if not scene.walkers:
        raise SceneError(scene.source, "walker", "the scene has no [[walker]] table: nothing to encounter")
    if args.trial is not None and args.replay_out is None:
        raise SceneError("error", "--trial", "only with --replay-out (the statistics run every trial)")
    if args.replay_out is not None:
        return _replay_out(args, scene, cfg)
    if args.quiet:
        out = run_encounter(scene, cfg)[0]
    else:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                      TimeElapsedColumn(), console=Console(stderr=True), transient=True) as bar:
            task = bar.add_task("encounter", total=1.0)
            out = run_encounter(scene, cfg, lambda f, m: bar.update(task, completed=f, description=m))[0]
    if args.json:
        print(dumps(out))
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{scene.name}: {out['trials']} trials, horizon {out['horizon']:g} s (seed {cfg.seed})")
    t.add_column("predict")
    for col in ("success", "collisions", "robot reached", "min distance m (median / min)", "time to goal s",
                "discomfort", "path m", "CPU ms / sim s", "walkers reached"):
        t.add_column(col, justify="right")
    for mode in ("none", "default", "habit"):
        m = out[mode]
        c = m["crowd"]
        cpu = None if c.get("cpu_per_sim_second") is None else 1e3 * c["cpu_per_sim_second"]
        t.add_row(mode, f"{100 * c['success_rate']:.0f}%", f"{m['collisions']} ({100 * m['collision_rate']:.0f}%)",
                  f"{100 * m['robot_reached_share']:.0f}%",
                  f"{_fmt(m['min_distance_median'], '.2f')} / {_fmt(m['min_distance_min'], '.2f')}",
                  _fmt(m["time_to_goal_median"], ".1f"), f"{100 * c['discomfort_mean']:.1f}%",
                  _fmt(c["path_length_mean"], ".2f"), _fmt(cpu, ".0f"), f"{100 * m['walkers_reached_share']:.0f}%")
    con = Console()
    con.print(t)
    if out["habit_accuracy"] is not None:
        con.print(f"learned habit = true habit in {100 * out['habit_accuracy']:.0f}% of the walkers "
                  f"(guesses: {out['habit_guesses']})")
    return 0


def _replay_out(args: argparse.Namespace, scene, cfg) -> int:
    """``--replay-out DIR``: record one encounter and write the replay folder."""
    from ispace_viz.app.replay_io import replay_dir
    from ispace_viz.learn.encounter_replay import record_encounter
    from ispace_viz.learn.encounter_storage import save_encounter

    if not str(args.replay_out).strip():
        raise SceneError("error", "--replay-out", "no folder given")
    if args.trial is not None and not 0 <= args.trial < cfg.trials:
        raise SceneError("error", "--trial",
                         f"must be in 0 … {cfg.trials - 1} (--trials {cfg.trials}; got {args.trial})")
    out = replay_dir(args.replay_out)
    if out.exists() and not out.is_dir():
        raise SceneError("--replay-out", str(out), "exists and is not a folder")
    rep = record_encounter(scene, args.trial, cfg)
    try:
        save_encounter(rep, out)
    except OSError as e:
        raise SceneError("--replay-out", str(out), f"cannot write ({e.strerror or e})") from None
    if args.json:
        print(dumps({"scene": scene.name, "replay_out": str(out), **rep.info, "lanes": rep.metrics}))
        return 0
    which = "the scene's own starts" if args.trial is None else f"trial {args.trial} of {cfg.trials} (seed {cfg.seed})"
    print(f"{scene.name}: encounter of {which}, recorded to {out}")
    for mode, lane in rep.lanes.items():
        s = lane.summary
        ttg = "–" if s["time_to_goal"] is None else f"{s['time_to_goal']:.1f} s"
        print(f"  {mode:8s} collision {'yes' if s['collision'] else 'no ':3s}  min body distance "
              f"{s['min_distance']:.2f} m  robot at goal {ttg}  ({len(lane.t)} rows)")
    print(f"open it: ispace-viz serve --replay {out}")
    return 0
