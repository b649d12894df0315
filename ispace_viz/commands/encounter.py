"""``ispace-viz encounter``: the paper's Fig 4 — N randomised trials × predict none / default / habit.

Prints one table with each mode's collision rate, robot success, body-to-body distance and time
to goal, and how the learned habits were guessed; ``--json`` prints exactly one strict JSON object
``{"scene", "trials", "none", "default", "habit", "habit_accuracy", …}``. Progress goes to stderr:
a rich bar on a terminal, otherwise a line as each stage starts (observing, each mode).

``--replay-out DIR`` records one encounter for the sandbox's replay view instead (the scene's own
starts, or ``--trial K`` of the N randomised variants): predict none / default / habit with the
robot's and every walker's trajectory, written as a replay folder (``serve --replay DIR`` or
"Load replay" in the GUI opens it); it prints one line per mode (``--json``: one object).
"""

from __future__ import annotations

import argparse
import sys

from ispace_viz.commands.progress import ProgressReporter
from ispace_viz.commands.tables import table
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


def _stage(message: str) -> str:
    """The stage of a progress message ("predict = none" of "predict = none: 40 trials, …")."""
    return message.partition(":")[0]


def format_report(out: dict, seed: int) -> str:
    """The human-readable result: a title, one table row per predict mode, the habit guesses."""
    rows = []
    for mode in ("none", "default", "habit"):
        m = out[mode]
        rows.append([mode, f"{m['collisions']} ({100 * m['collision_rate']:.0f}%)",
                     f"{100 * m['robot_reached_share']:.0f}%",
                     f"{_fmt(m['min_distance_median'], '.2f')} / {_fmt(m['min_distance_min'], '.2f')}",
                     _fmt(m["time_to_goal_median"], ".1f"), f"{100 * m['walkers_reached_share']:.0f}%"])
    heads = ["predict", "collisions", "robot\nreached", "min distance m\nmedian / min", "time to goal s\nmedian",
             "walkers\nreached"]
    title = f"{out['scene']}: {out['trials']} trials, horizon {out['horizon']:g} s (seed {seed})"
    crowd = []  # the crowd-navigation metrics (docs/maths.md "Crowds")
    for mode in ("none", "default", "habit"):
        c = out[mode]["crowd"]
        cpu = None if c.get("cpu_per_sim_second") is None else 1e3 * c["cpu_per_sim_second"]
        crowd.append([mode, f"{100 * c['success_rate']:.0f}%", _fmt(c["time_to_goal_mean"], ".1f"),
                      f"{100 * c['discomfort_mean']:.1f}%", _fmt(c["path_length_mean"], ".2f"), _fmt(cpu, ".1f")])
    crowd_heads = ["predict", "success", "time to goal s\nmean (successes)", "discomfort\n(< 0.2 m)", "path m\nmean",
                   "CPU ms per\nsimulated s"]
    return "\n".join([title, "", table(heads, rows), "", table(crowd_heads, crowd), "", *format_guesses(out)])


def format_guesses(out: dict) -> list[str]:
    """The learned-habit guesses as sentences: how many walkers of each true habit were guessed as what."""
    guesses: dict[str, dict[str, int]] = out["habit_guesses"]
    if out["habit_accuracy"] is None:  # only walkers from files: no habit to guess
        return ["the walkers come from files: no habit to guess (predict = habit learned from their traces)"]
    total = sum(sum(g.values()) for g in guesses.values())
    right = sum(g.get(habit, 0) for habit, g in guesses.items())
    lines = [f"learned habit = true habit for {right} of {total} walkers ({100 * out['habit_accuracy']:.0f}%)"]
    for habit, g in guesses.items():
        said = sorted(((n, guess) for guess, n in g.items() if n), key=lambda ng: (-ng[0], ng[1] != habit))
        n = sum(g.values())
        what = ", ".join(f"{k} guessed {guess}" for k, guess in said)
        lines.append(f"  {habit} ({n} walker{'s' if n != 1 else ''}): {what}")
    return lines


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
    # off a terminal: a line as each stage (observing, each mode) starts, not a silent minute
    with ProgressReporter("encounter", enabled=not args.quiet, phase=_stage,
                          plain=lambda f, m, s: f"encounter {100 * f:3.0f}%  {m}  ({s:.0f} s)") as bar:
        out = run_encounter(scene, cfg, bar)[0]
    print(dumps(out) if args.json else format_report(out, cfg.seed))
    return 0


def _replay_out(args: argparse.Namespace, scene, cfg) -> int:
    """``--replay-out DIR``: record one encounter and write the replay folder."""
    from ispace_viz.app.support.paths import replay_dir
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
