"""The classroom rows: N per-client sandboxes on one ``ispace-viz serve --sessions per-client``.

A real server subprocess, pinned to one core (``os.sched_setaffinity`` before it starts, so
every thread it makes stays there), and the N raw websocket clients in a second, light process
pinned to the other core (:mod:`benchmarks.classroom_clients`), where every thread of the benchmark
process itself waits meanwhile: a class's browsers run on their own machines, so neither the
clients nor what earlier rows left running here may take the server's core. A fresh server per N,
started ``--paused``. After all N sessions are up and the server is quiet (their set-up sent), the
server's CPU with every session paused, then every client presses Play (all robots start together
from their start poses, none reaches the goal inside the window) and
for ``window`` seconds:

* each loop's **real-time ratio** = simulated time / wall time, from the ``t`` its Status line
  shows at the start and the end of the window (as the student sees it);
* **pose pushes per second** per client (robot position messages received; ≥ 24 of the loop's 30
  required: a saturated server keeps real time by pushing less);
* the **server's CPU per playing session** = the server process's CPU time / wall time / N
  (every thread: loops, pushes, viser's event loop and its msgpack + zstd encoding);
* **server RSS** (VmRSS, sampled; VmHWM peak);
* **slider → redraw latency**: one client (the probe) moves its first zone's γ slider to a new
  value every window / (moves + 1) s while the others play; the time from sending the value until
  that client receives its new arrows (a new value each time, so no field-cache hit). The other
  clients must receive no arrow update at all (nothing one student does reaches another).

On a machine with one core nothing is pinned (the detail says so).
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import time

from benchmarks.classroom_clients import cpu_s, settle
from benchmarks.harness import Row, Stat, not_available
from benchmarks.rows_app import _free_port, _url_line, stop_process
from benchmarks.scenes import ROOT

GOAL_RATIO = 0.9
#: Pose pushes per second every client must still get (80% of the loop's 30 Hz): a saturated
#: server keeps its loops at real time by stepping in bigger chunks and pushing less, so the loops'
#: ratio alone would pass it, and its CPU per session would then be capped at 1 core / N.
GOAL_PUSHES_PER_S = 24.0
#: Share of one core a playing session may cost the server at the row's largest N: N sessions on the
#: one core, 1/N each (issue 23: 40 sessions on one core, ≤ 2.5% each; the 20-session row: 5%).
def goal_core_per_session(n: int) -> float:
    return 1.0 / n
LIMIT_MB = 1536.0


def cores() -> tuple[set[int] | None, set[int] | None]:
    """(the server's core, the clients' cores), or (None, None) with fewer than 2 cores to use."""
    mine = sorted(os.sched_getaffinity(0))
    if len(mine) < 2:
        return None, None
    return {mine[0]}, set(mine[1:])


def _pinned(cpus: set[int] | None):
    if cpus is None:
        return None
    return lambda: os.sched_setaffinity(0, cpus)


@contextlib.contextmanager
def _this_process_on(cpus: set[int] | None):
    """Every thread of this (the benchmark's) process on ``cpus`` inside the block, then back: what
    earlier rows leave running here (e.g. the threads a Dask client starts) stays off the server's core."""
    if cpus is None:
        yield
        return
    tids = [int(t) for t in os.listdir("/proc/self/task")] if os.path.isdir("/proc/self/task") else [0]
    before = {}
    for tid in tids:
        try:
            before[tid] = os.sched_getaffinity(tid)
            os.sched_setaffinity(tid, cpus)
        except OSError:  # a thread that ended meanwhile
            pass
    try:
        yield
    finally:
        for tid, was in before.items():
            try:
                os.sched_setaffinity(tid, was)
            except OSError:
                pass


def run_sessions(n: int, window_s: float, moves: int) -> dict:
    """One server (pinned), one client process (pinned elsewhere) with n sessions: the measurement."""
    server_cpus, client_cpus = cores()
    with _this_process_on(client_cpus):
        c0, w0 = cpu_s(os.getpid()), time.perf_counter()
        out = _run_sessions(n, window_s, moves, server_cpus, client_cpus)
        if "error" not in out:
            out["bench_process_cores"] = (cpu_s(os.getpid()) - c0) / (time.perf_counter() - w0)
        return out


def _run_sessions(n: int, window_s: float, moves: int, server_cpus: set[int] | None,
                  client_cpus: set[int] | None) -> dict:
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "serve", "--sessions", "per-client", "--paused",
                             "--port", str(port), "--max-clients", str(max(24, n))],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT),
                            preexec_fn=_pinned(server_cpus))
    try:
        line = _url_line(proc, timeout_s=90.0)
        if line is None:
            return {"error": f"serve did not print its URL: {proc.stderr.read().strip()[:200]}"}
        settle(proc.pid)  # start-up work (the kernels' warm-up) is not a session's cost
        clients = subprocess.run([sys.executable, "-m", "benchmarks.classroom_clients", "--port", str(port),
                                  "--pid", str(proc.pid), "--sessions", str(n), "--window", str(window_s),
                                  "--moves", str(moves)], capture_output=True, text=True, env=env, cwd=str(ROOT),
                                 preexec_fn=_pinned(client_cpus), timeout=300 + 10 * n)
        lines = [x for x in clients.stdout.splitlines() if x.startswith("{")]
        if not lines:
            return {"error": f"the client process printed no result: {clients.stderr.strip()[-300:]}"}
        out = json.loads(lines[-1])
        out["server_cores"] = sorted(server_cpus) if server_cpus else None
        out["client_cores"] = sorted(client_cpus) if client_cpus else None
        return out
    finally:
        stop_process(proc, grace_s=15.0)


def _row(largest: int):
    name = f"classroom load: {largest} per-client sessions"
    per_session = goal_core_per_session(largest)
    goal = (f"server on one core: every loop ≥ {GOAL_RATIO:g}× real time, ≥ {GOAL_PUSHES_PER_S:g} pose pushes/s "
            f"per client, ≤ {100 * per_session:g}% of a core per session (the {largest} on one core), ≤ 1.5 GB")

    def row_load(quick: bool) -> Row:
        """N per-client sessions on one pinned server: real-time ratio, CPU per session, RSS, slider latency."""
        row = Row(name, "serve --sessions per-client (server CPU per playing session, % of a core)",
                  f"limit {100 * per_session:g}% of a core", goal, unit="% core")
        try:
            import websockets.sync.client  # noqa: F401
            import zstandard  # noqa: F401

            import ispace_viz.app.serve.classroom  # noqa: F401
        except ModuleNotFoundError as e:
            return not_available(row, f"{e.name} is not importable")
        if quick:
            sizes, window, moves = (1, 3), 3.0, 3
        else:
            sizes, window, moves = ((1, 10, largest) if largest <= 20 else (largest,)), 10.0, 10
        results = []
        for n in sizes:  # a fresh server per N: RSS and CPU are those of N sessions only
            r = run_sessions(n, window, moves)
            if "error" in r:
                return not_available(row, f"N={n}: {r['error']}")
            results.append(r)
        last = results[-1]
        per = [100 * r["cores_per_session"] for r in results]
        row.ours_stat = Stat(per[-1], min(per), max(per), 1)
        row.baseline_stat = Stat(100 * per_session, 100 * per_session, 100 * per_session, 1)
        row.met = bool(all(r["ratio_min"] >= GOAL_RATIO and r["pushes_per_s_min"] >= GOAL_PUSHES_PER_S
                           for r in results)
                       and last["cores_per_session"] <= per_session
                       and last["peak_mb"] <= LIMIT_MB and all(r["arrow_updates_seen_by_others"] == 0 for r in results))
        if quick:
            row.met, row.goal = None, "- (quick: too few sessions to decide)"
        parts = []
        for r in results:
            slider = ("-" if r["slider_ms_median"] is None
                      else f"{r['slider_ms_median']:.0f} ms (max {r['slider_ms_max']:.0f})")
            parts.append(f"N={r['n']}: set up in {r['setup_s']:.1f} s, "
                         f"real-time ratio min {r['ratio_min']:.2f} (median {r['ratio_median']:.2f}), "
                         f"server {r['server_cpu_cores']:.2f} cores = {100 * r['cores_per_session']:.1f}% per session "
                         f"(all paused {r['idle_cores']:.2f}), "
                         f"{r['pushes_per_s_median']:.1f} pose pushes/s per client (min {r['pushes_per_s_min']:.1f}), "
                         f"{r['rss_mb']:.0f} MB (peak {r['peak_mb']:.0f}), slider→arrows {slider}, "
                         f"others' arrow updates {r['arrow_updates_seen_by_others']}")
        pin = (f"server pinned to core {last['server_cores']}, clients and this process to {last['client_cores']} "
               f"(clients used {last['client_cpu_cores']:.2f} cores, this process "
               f"{last.get('bench_process_cores', 0.0):.2f})" if last.get("server_cores")
               else "not pinned (fewer than 2 cores)")
        row.detail = "; ".join(parts) + f"; {pin}; load average {os.getloadavg()[0]:.1f}"
        row.extra = {"sessions": results}
        return row

    row_load.row_name = name
    row_load.row_goal = goal
    return row_load


ROWS = [_row(20), _row(40)]
