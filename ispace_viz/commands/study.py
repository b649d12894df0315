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


class StudyProgress:
    """Progress on stderr: a rich bar on a terminal (tasks, robot-steps/s, elapsed, remaining), one
    plain line per 10% of the tasks otherwise (a log file, CI)."""

    def __init__(self, name: str, total: int) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.name, self.total = name, total
        console = Console(stderr=True)
        self.live = console.is_terminal
        self.progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("tasks  {task.fields[rate]}"), TimeElapsedColumn(),
                                 TimeRemainingColumn(), console=console, disable=not self.live)
        self.task = self.progress.add_task(f"study {name}", total=total, rate="")
        self.robot_steps = 0
        self.t0 = time.perf_counter()
        self.last_decile = -1

    def __enter__(self) -> StudyProgress:
        self.t0 = time.perf_counter()
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def __call__(self, done: int, total: int, result: TaskResult) -> None:
        self.robot_steps += result.robot_steps
        elapsed = time.perf_counter() - self.t0
        rate = f"{self.robot_steps / elapsed:,.0f} robot-steps/s" if elapsed > 0 else ""
        self.progress.update(self.task, completed=done, rate=rate)
        decile = done * 10 // max(total, 1)
        if not self.live and decile != self.last_decile:
            self.last_decile = decile
            print(f"study {self.name}: {done}/{total} tasks  {rate}  {elapsed:.1f} s", file=sys.stderr, flush=True)


def _fmt(key: str, v: object) -> str:
    if v is None:
        return "-"
    if key.endswith("_share"):
        return f"{100 * v:.1f}%"  # type: ignore[operator]
    if key == "time_to_goal_median":
        return f"{v:.2f}"
    if key == "min_clearance":
        return f"{v:.3f}"
    return str(v)


def print_table(res: StudyResult, study_path: str) -> None:
    """The human-readable report: a header, one table row per parameter set, the throughput."""
    from rich.console import Console
    from rich.table import Table

    console = Console(width=None if sys.stdout.isatty() else 160)
    keys = list(res.rows[0]["params"]) if res.rows else []
    heads = {"scenes": "scenes", "starts": "starts", "reached_share": "reached", "entered_share": "entered",
             "left_room_share": "left room", "timeout_share": "timeout", "time_to_goal_median": "t goal med s",
             "min_clearance": "min clear m"}
    table = Table(title=f"study {res.study.name}  ({study_path})")
    for k in keys:
        table.add_column(k)
    for k in ROW_KEYS:
        table.add_column(heads[k], justify="right")
    for r in res.rows:
        table.add_row(*[str(r["params"][k]) for k in keys], *[_fmt(k, r[k]) for k in ROW_KEYS])
    console.print(table)
    rate = res.robot_steps / res.seconds if res.seconds > 0 else 0.0
    console.print(f"{res.tasks} tasks = {res.scenes} scenes × {len(res.rows)} parameter sets, start grid "
                  f"{res.study.grid}×{res.study.grid} × {res.study.headings} headings; {res.engine}, "
                  f"{res.workers} worker(s): {res.robot_steps:,} robot-steps in {res.seconds:.1f} s "
                  f"({rate:,.0f} robot-steps/s)", highlight=False, soft_wrap=True)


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
    if args.quiet:
        res = run_study(study, args.scheduler, args.workers, built=built)
    else:
        with StudyProgress(study.name, len(built.tasks)) as bar:
            res = run_study(study, args.scheduler, args.workers, on_result=bar, built=built)
    if args.out:
        write_rows(args.out, res.rows)
    if args.plot:
        plot_rows(args.plot, f"study {study.name}: {res.tasks} sweeps", res.rows)
    if args.json:
        print(dumps(res.as_json()))
        return 0
    print_table(res, args.study)
    for label, path in (("rows", args.out), ("figure", args.plot)):
        if path:
            print(f"saved {label}: {path}")
    return 0
