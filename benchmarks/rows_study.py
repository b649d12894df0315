"""Row on studies: the same study in process and on the embedded Dask cluster (1 and 2 workers).

The three runs do exactly the same tasks (built once) and give identical rows (checked); their
wall-clock times are measured interleaved (in process, 1 worker, 2 workers, then the reverse
order) so that a change of machine load hits all three alike. The cluster's times include
starting it, as a user of ``ispace-viz study`` pays it. Wall time, not CPU time: the work runs in
the worker processes.

What the row asks (issue 23). It used to ask for 2 workers to beat the process, when a process
ran its sweeps on one core. Since the compiled step, one process runs its kernels on both cores
(kernel threads) and the embedded cluster's workers one thread each (ISPACE_VIZ_THREADS=1), so
on one machine both use the same cores: the cluster can at best match the process. It is there
for machines the process cannot reach, so the row now asks what it costs on one machine and
whether its workers add up: 2 workers ≥ 0.9× in process (cluster start included) and ≥ 1.6× one
worker, on a study of ~15 s in process.
"""

from __future__ import annotations

import os

from benchmarks.harness import Row, Stat, not_available
from ispace_viz.study import loads_study, run_study, study_tasks

NAME = "study throughput, embedded Dask cluster"
GOAL = "2 workers ≥ 0.9× in process and ≥ 1.6× 1 worker, on a ~15 s study"


def _study_text(quick: bool) -> str:
    # 32 sweeps: ~15 s in process at the compiled step's speed (24 were ~15 s before it; at the compiled
    # step they took 7–12 s by the hour, and the cluster's fixed ~1.6 s start and close, not its
    # workers, decided the row)
    count, grid, headings, duration = (1, 3, 1, 4.0) if quick else (32, 20, 4, 45.0)
    return f"""
name = "bench_study"
[family]
count = {count}
seed = 3
room = [12.0, 9.0]
zones = [2, 5]
gap = 0.7
[sweep]
grid = {grid}
headings = {headings}
[set]
"sim.duration" = {duration}
"""


def row_study(quick: bool, rounds: int | None = None) -> Row:
    """Rounds of (in process, 1 worker, 2 workers), every second round in reverse order (default:
    1 quick, 3 full: a median of three)."""
    study = loads_study(_study_text(quick), "benchmarks/rows_study.py")
    built = study_tasks(study)
    row = Row(f"{NAME}: {len(built.tasks)} sweeps, 2 workers vs in process", "embedded LocalCluster, 2 workers",
              "in process (--scheduler local)", GOAL)
    configs = {"local": ("local", None), "1 worker": (None, 1), "2 workers": (None, 2)}
    base = ["local", "1 worker", "2 workers"]
    rounds = rounds if rounds is not None else (1 if quick else 3)
    order = [name for r in range(rounds) for name in (base if r % 2 == 0 else base[::-1])]
    times: dict[str, list[float]] = {k: [] for k in configs}
    rows, steps = None, None
    for name in order:
        scheduler, workers = configs[name]
        res = run_study(study, scheduler, workers, built=built)
        if rows is None:
            rows, steps = res.rows, res.robot_steps
        elif res.rows != rows:
            return not_available(row, f"{name}: rows differ from the first run")
        times[name].append(res.seconds)
    stats = {}
    for k, v in times.items():
        stats[k] = Stat.of(v)
        stats[k].clock = "wall"
    row.ours_stat, row.baseline_stat = stats["2 workers"], stats["local"]
    scaling = stats["1 worker"].median / stats["2 workers"].median
    row.met = bool(row.ratio >= 0.9 and scaling >= 1.6) if not quick else None
    if quick:
        row.goal = "- (quick: too small a study to decide)"
    rate = {k: steps / s.median for k, s in stats.items()}
    load = os.getloadavg()[0]
    row.detail = (f"{steps:,} robot-steps; robot-steps/s: in process {rate['local']:,.0f}, 1 worker "
                  f"{rate['1 worker']:,.0f}, 2 workers {rate['2 workers']:,.0f} (wall, incl. cluster start); "
                  f"2 workers {scaling:.2f}× 1 worker; in process {stats['local'].median:.1f} s; "
                  f"load {load:.1f} on {os.cpu_count()} cores")
    row.extra = {"robot_steps": steps, "tasks": len(built.tasks), "robot_steps_per_s": rate,
                 "seconds": {k: v for k, v in times.items()}, "one_worker_s": stats["1 worker"].median,
                 "two_vs_one_worker": scaling,
                 "load_average_1min": load}
    return row


ROWS = [row_study]
row_study.row_name, row_study.row_goal = NAME, GOAL
