"""``ispace-viz encounter``: the paper's Fig 4 — N randomised trials × predict none / default / habit.

Prints one table (rich) with each mode's collision rate, robot success, body-to-body distance and
time to goal, and the learned-habit accuracy; ``--json`` prints exactly one strict JSON object
``{"scene", "trials", "none", "default", "habit", "habit_accuracy", …}``.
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
    for col in ("collisions", "robot reached", "min distance m (median / min)", "time to goal s", "walkers reached"):
        t.add_column(col, justify="right")
    for mode in ("none", "default", "habit"):
        m = out[mode]
        t.add_row(mode, f"{m['collisions']} ({100 * m['collision_rate']:.0f}%)",
                  f"{100 * m['robot_reached_share']:.0f}%",
                  f"{_fmt(m['min_distance_median'], '.2f')} / {_fmt(m['min_distance_min'], '.2f')}",
                  _fmt(m["time_to_goal_median"], ".1f"), f"{100 * m['walkers_reached_share']:.0f}%")
    con = Console()
    con.print(t)
    con.print(f"learned habit = true habit in {100 * out['habit_accuracy']:.0f}% of the walkers "
              f"(guesses: {out['habit_guesses']})")
    return 0
