"""``python -m benchmarks [--quick] [--json] [--markdown] [--only SUBSTRING]``."""

from __future__ import annotations

import argparse
import os
import sys
import time

from benchmarks.harness import (
    cpu_ticks,
    host_line,
    host_probe_ms,
    machine,
    markdown_from_json,
    report,
    run_row,
    steal_percent,
    table,
)
from benchmarks.rows_app import ROWS as APP_ROWS
from benchmarks.rows_core import ROWS as CORE_ROWS
from benchmarks.rows_crowd import LAST as CROWD_TABLE
from benchmarks.rows_crowd import ROWS as CROWD_ROWS
from benchmarks.rows_live import ROWS as LIVE_ROWS
from benchmarks.rows_map import ROWS as MAP_ROWS
from benchmarks.rows_study import ROWS as STUDY_ROWS
from benchmarks.rows_walkers import ROWS as WALKER_ROWS
from ispace_viz.jsonout import dumps

ALL_ROWS = [CORE_ROWS[0], CORE_ROWS[4], CORE_ROWS[1], APP_ROWS[0], CORE_ROWS[3], APP_ROWS[1], APP_ROWS[2],
            APP_ROWS[3], LIVE_ROWS[0], LIVE_ROWS[1], CORE_ROWS[2]]
# Walkers rows (issue 10: one step with 1 / 5 / 20 walkers) go here when the walkers code lands.
ALL_ROWS += MAP_ROWS  # issue 23: the GUI's Map outcomes, wall clock
ALL_ROWS += STUDY_ROWS
ALL_ROWS += WALKER_ROWS
ALL_ROWS += CROWD_ROWS  # issue 21: the crowd benchmark (`--only crowd`)


def _load() -> str:
    """The 1, 5 and 15 minute load averages."""
    return " / ".join(f"{v:.2f}" for v in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    p.add_argument("--quick", action="store_true", help="small sizes and few repeats (CI: the rows cannot rot)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--markdown", action="store_true", help="print the table as Markdown (for BENCHMARKS.md)")
    p.add_argument("--only", action="append", default=[], metavar="SUBSTRING",
                   help="run only rows whose name contains it (repeatable)")
    p.add_argument("--render", metavar="RESULTS.json", help="print the Markdown report of a saved --json run and exit")
    args = p.parse_args(argv)
    if args.render:
        import json

        with open(args.render, encoding="utf-8") as f:
            print(markdown_from_json(json.load(f)))
        return 0
    fns = [f for f in ALL_ROWS if not args.only or any(s in f.row_name for s in args.only)]
    if not fns:
        names = "\n  ".join(f.row_name for f in ALL_ROWS)
        print(f"error: no row's name contains {' or '.join(map(repr, args.only))}; the rows:\n  {names}",
              file=sys.stderr)
        return 2
    rows = []
    load_start = os.getloadavg()[0]
    probe_start, ticks_start = host_probe_ms(), cpu_ticks()
    m = machine()
    print(f"[bench] {m['cpu']}, {m['cores']} cores (this process may use {len(os.sched_getaffinity(0))}); "
          f"load average {_load()} at start", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    for fn in fns:
        print(f"[bench] {fn.row_name} ...", file=sys.stderr, flush=True)
        t = time.perf_counter()
        rows.append(run_row(fn, args.quick))
        print(f"[bench]   done in {time.perf_counter() - t:.1f} s", file=sys.stderr, flush=True)
    ticks_end, probe_end = cpu_ticks(), host_probe_ms()
    print(f"[bench] load average {_load()} at end, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    out = report(rows)
    out["machine"]["load_average_1min_at_start"] = load_start
    out["machine"]["load_average_1min_at_end"] = os.getloadavg()[0]
    out["machine"]["probe_ms_at_start"], out["machine"]["probe_ms_at_end"] = probe_start, probe_end
    out["machine"]["steal_percent"] = steal_percent(ticks_start, ticks_end)
    out["mode"] = "quick" if args.quick else "full"
    out["seconds"] = time.perf_counter() - t0
    out["date_utc"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    if CROWD_TABLE:
        out["crowd"] = CROWD_TABLE
    if args.json:
        print(dumps(out))
    else:
        print(table(rows, markdown=args.markdown))
        m = out["machine"]
        print(f"\nmachine: {m['cpu']}, {m['cores']} cores, Python {m['python']}; {out['date_utc']}; "
              f"{out['mode']} mode, {out['seconds']:.0f} s; load average (1 min) "
              f"{m['load_average_1min_at_start']:.2f} at start, {m['load_average_1min_at_end']:.2f} at end; "
              f"host {host_line(m)}")
        if CROWD_TABLE:
            from benchmarks.crowd import markdown_table

            print("\ncrowd navigation (replayed crowds, invisible-robot protocol):\n")
            print(markdown_table(CROWD_TABLE))
    return 0


ALL_ROWS += __import__("benchmarks.rows_load").rows_load.ROWS  # classroom load (issue 15), registered last

if __name__ == "__main__":
    sys.exit(main())
