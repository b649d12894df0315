"""``ispace-viz study STUDY.toml``: scene families × parameter grids × start sweeps, on Dask.

One task per (scene, parameter set), each a vectorized batch sweep of the scene's start grid;
by default on an embedded Dask ``LocalCluster`` (one single-threaded worker process per core),
``--scheduler local`` in this process, ``--scheduler tcp://host:port`` on an existing cluster.
Prints a table of the rows (one per parameter set) or, with ``--json``, one strict JSON object;
``--out`` writes the rows (CSV or Parquet), ``--plot`` the outcome shares as a figure.
"""

from __future__ import annotations

import argparse
import sys
import time

from ispace_viz.commands.progress import ProgressReporter
from ispace_viz.commands.tables import WIDTH, table, width, wrap
from ispace_viz.jsonout import dumps
from ispace_viz.study.output import ROW_KEYS, check_out, check_plot, plot_rows, write_rows
from ispace_viz.study.runner import StudyResult, check_scheduler, run_study
from ispace_viz.study.spec import load_study
from ispace_viz.study.tasks import TaskResult, study_tasks

HELP = "run a study (scene family × varied parameters × start grid) in process or on a Dask cluster"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("study", help="study file (TOML; see studies/)")
    p.add_argument("--scheduler", metavar="local|ADDRESS", default=None,
                   help="'local' = in this process without Dask; tcp://host:port = an existing Dask scheduler "
                        "(default: an embedded Dask LocalCluster)")
    p.add_argument("--workers", type=int, metavar="N", default=None,
                   help="worker processes of the embedded cluster (default: the cores); with an address, "
                        "wait for N workers before starting")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--out", metavar="ROWS.csv", help="write the rows (.csv, or .parquet with pyarrow)")
    p.add_argument("--plot", metavar="STUDY.png", help="plot each outcome share against the varied parameters")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def _fmt(key: str, v: object) -> str:
    if v is None:
        return "-"
    if key.endswith("_share"):
        return f"{100 * v:.1f}%"  # type: ignore[operator]
    if key == "time_to_goal_median" or key.startswith("detour_"):
        return f"{v:.2f}"
    if key == "min_clearance":
        return f"{v:.3f}"
    return str(v)


#: Column heads of the table, for the keys of a row (two lines where one would be wide).
HEADS = {"scenes": "scenes", "starts": "starts", "reached_share": "reached", "entered_share": "entered",
         "left_room_share": "left\nroom", "timeout_share": "timeout", "time_to_goal_median": "t goal\nmedian s",
         "detour_median": "detour\nmedian", "detour_max": "detour\nworst", "min_clearance": "min\nclearance m"}


#: The table's outcome columns: :data:`ROW_KEYS` without the detours (they are in the JSON, CSV and
#: figure; the table keeps to 100 columns).
TABLE_KEYS = tuple(k for k in ROW_KEYS if not k.startswith("detour_"))


def _param_head(key: str) -> str:
    """A varied key as a column head, on two lines after its last dot ("field." over "boundary_layer")."""
    table_name, dot, name = key.rpartition(".")
    return f"{table_name}{dot}\n{name}" if dot else key


def report_text(res: StudyResult, study_path: str) -> str:
    """The human-readable report: a header line, one table row per parameter set, the throughput.

    The varied values are the first columns; when they would make the table wider than
    :data:`~ispace_viz.commands.tables.WIDTH`, the sets are numbered and listed above it instead.
    """
    keys = list(res.rows[0]["params"]) if res.rows else []
    outcomes = [[_fmt(k, r[k]) for k in TABLE_KEYS] for r in res.rows]
    heads, right = [HEADS[k] for k in TABLE_KEYS], ["right"] * len(TABLE_KEYS)
    body = [[str(r["params"][k]) for k in keys] + o for r, o in zip(res.rows, outcomes, strict=True)]
    text = table([*map(_param_head, keys), *heads], body, ["left"] * len(keys) + right)
    if width(text) > WIDTH:
        sets = [wrap(f"  #{i + 1}  " + ", ".join(f"{k} = {r['params'][k]}" for k in keys), 6)
                for i, r in enumerate(res.rows)]
        numbered = [[f"#{i + 1}", *o] for i, o in enumerate(outcomes)]
        text = "\n".join(["parameter sets:", *sets, "", table(["set", *heads], numbered, ["left", *right])])
    rate = res.robot_steps / res.seconds if res.seconds > 0 else 0.0
    return "\n".join([
        wrap(f"study {res.study.name}  ({study_path})", 6),
        text,
        wrap(f"{res.tasks} tasks = {res.scenes} scenes × {len(res.rows)} parameter sets, start grid "
             f"{res.study.grid}×{res.study.grid} × {res.study.headings} headings;"),
        wrap(f"{res.engine}, {res.workers} worker(s): {res.robot_steps:,} robot-steps in {res.seconds:.1f} s "
             f"({rate:,.0f} robot-steps/s)"),
    ])


def main(args: argparse.Namespace) -> int:
    check_scheduler(args.scheduler, args.workers)
    if args.out:
        check_out(args.out)
    if args.plot:
        check_plot(args.plot)
    study = load_study(args.study)
    built = study_tasks(study)  # every scene validated before anything runs
    for text, n in built.warnings:
        print(f"warning: {text} (in {n} of {len(built.tasks)} tasks)", file=sys.stderr)
    n_tasks = len(built.tasks)
    with ProgressReporter("study", enabled=not args.quiet, every=0.1) as bar:
        t0, steps = time.perf_counter(), [0]

        def on_result(done: int, total: int, result: TaskResult) -> None:
            steps[0] += result.robot_steps
            rate = steps[0] / max(time.perf_counter() - t0, 1e-9)
            bar(done / total, f"{done}/{total} tasks  {rate:,.0f} robot-steps/s")

        bar(0.0, f"0/{n_tasks} tasks")  # the bar is up while the cluster starts
        res = run_study(study, args.scheduler, args.workers, on_result=on_result, built=built)
    if args.out:
        write_rows(args.out, res.rows)
    if args.plot:
        plot_rows(args.plot, f"study {study.name}: {res.tasks} sweeps", res.rows)
    if args.json:
        print(dumps(res.as_json()))
        return 0
    print(report_text(res, args.study))
    for label, path in (("rows", args.out), ("figure", args.plot)):
        if path:
            print(f"saved {label}: {path}")
    return 0
