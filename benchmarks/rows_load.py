"""The classroom load row: N per-client sandboxes on one ``ispace-viz serve --sessions per-client``.

A real server subprocess (its RSS and CPU are its own) and N raw websocket clients
(:mod:`tests.support.ws_client`) in this process, for N = 1, 10, 20 (quick: 1, 3). After all N
sessions are up, every client presses Reset (all robots start together, none reaches the goal
inside the window) and then, for ``window`` seconds:

* each loop's **real-time ratio** = simulated time / wall time, from the ``t`` its Status line
  shows at the start and the end of the window (as the student sees it);
* **pose pushes per second** per client (robot position messages received);
* **server RSS** (VmRSS, sampled; VmHWM peak) and its CPU use (share of one core);
* **slider → redraw latency**: one client (the probe) moves its first zone's γ slider to a new
  value every window / (moves + 1) s (0.9 s) while the others play; the time from sending the slider value until that
  client receives its new arrows (a new value each time, so no field-cache hit). The other
  clients must receive no arrow update at all (nothing one student does reaches another).

The clients share this machine's 2 cores with the server (as a lab's browsers would not), so
the figures are a conservative bound.
"""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import time

from benchmarks.harness import Row, Stat, not_available
from benchmarks.rows_app import _free_port, _rss_mb, _url_line, stop_process
from benchmarks.scenes import ROOT

STATUS_T = re.compile(r"t \*\*([0-9.]+) s\*\*")
GOAL_RATIO = 0.9
LIMIT_MB = 1536.0


def _status_t(client) -> float | None:
    for text in client.markdown_in("Status"):
        m = STATUS_T.search(text)
        if m:
            return float(m.group(1))
    return None


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat", encoding="utf-8") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    return (int(parts[11]) + int(parts[12])) / os.sysconf("SC_CLK_TCK")


def measure_sessions(port: int, pid: int, n: int, window_s: float, slider_moves: int) -> dict:
    """Connect n raw clients, wait for their sessions, reset all, measure one window."""
    from tests.support.ws_client import ARROWS_NODE, RawClient

    clients = []
    t_connect = time.perf_counter()
    try:
        for _ in range(n):
            clients.append(RawClient(port))
        for c in clients:  # a session is up when its Status shows a time
            if not c.wait_for(lambda c: _status_t(c) is not None, timeout=60.0 + 5.0 * n):
                raise RuntimeError(f"a session did not start within {60 + 5 * n} s")
        connect_s = time.perf_counter() - t_connect
        for c in clients:
            c.click("Reset")
        time.sleep(0.5)
        probe, others = clients[0], clients[1:]
        t0 = time.perf_counter()
        cpu0 = _cpu_s(pid)
        start_t = [_status_t(c) for c in clients]
        start_poses = [len(c.poses) for c in clients]
        others_arrows0 = [len(c.node_updates.get(ARROWS_NODE, ())) for c in others]
        latencies, rss = [], []
        gamma = 11.5
        gap = window_s / (slider_moves + 1)
        for _ in range(slider_moves):
            time.sleep(gap)
            rss.append(_rss_mb(pid)[0])
            gamma += 0.5
            before = len(probe.node_updates.get(ARROWS_NODE, ()))
            sent = time.perf_counter()
            probe.set_value("γ angle (deg)", gamma)
            if probe.wait_for(lambda c, before=before: len(c.node_updates.get(ARROWS_NODE, ())) > before, timeout=5.0):
                latencies.append(probe.node_updates[ARROWS_NODE][before] - sent)
        time.sleep(max(0.0, window_s - (time.perf_counter() - t0)))
        wall = time.perf_counter() - t0
        cpu = _cpu_s(pid) - cpu0
        rss.append(_rss_mb(pid)[0])
        end_t = [_status_t(c) for c in clients]
        ratios = [(e - s) / wall for s, e in zip(start_t, end_t, strict=True) if s is not None and e is not None]
        pushes = [(len(c.poses) - p0) / wall for c, p0 in zip(clients, start_poses, strict=True)]
        leaked = sum(len(c.node_updates.get(ARROWS_NODE, ())) - a0
                     for c, a0 in zip(others, others_arrows0, strict=True))
        return {
            "n": n, "connect_s": connect_s, "window_s": wall,
            "ratio_min": min(ratios), "ratio_median": statistics.median(ratios),
            "pushes_per_s_min": min(pushes), "pushes_per_s_median": statistics.median(pushes),
            "rss_mb": statistics.median(rss), "peak_mb": _rss_mb(pid)[1], "server_cpu_cores": cpu / wall,
            "slider_ms_median": 1e3 * statistics.median(latencies) if latencies else None,
            "slider_ms_max": 1e3 * max(latencies) if latencies else None,
            "slider_seen": f"{len(latencies)}/{slider_moves}",
            "arrow_updates_seen_by_others": leaked,
        }
    finally:
        for c in clients:
            c.close()


def row_load(quick: bool) -> Row:
    """N per-client sessions on one server: real-time ratio, pushes, RSS, slider latency."""
    row = Row("classroom load: 20 per-client sessions", "serve --sessions per-client (RSS at the largest N)",
              "limit 1.5 GB", "every loop ≥ 0.9× real time, ≤ 1.5 GB", unit="MB")
    try:
        import websockets.sync.client  # noqa: F401
        import zstandard  # noqa: F401

        import ispace_viz.app.serve.classroom  # noqa: F401
    except ModuleNotFoundError as e:
        return not_available(row, f"{e.name} is not importable")
    sizes, window, moves = ((1, 3), 3.0, 3) if quick else ((1, 10, 20), 10.0, 10)
    results = []
    for n in sizes:  # a fresh server per N: RSS and CPU are those of N sessions only
        port = _free_port()
        env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "serve", "--sessions", "per-client",
                                 "--port", str(port), "--max-clients", str(max(24, n))],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        try:
            line = _url_line(proc, timeout_s=90.0)
            if line is None:
                return not_available(row, f"serve did not print its URL: {proc.stderr.read().strip()[:200]}")
            results.append(measure_sessions(port, proc.pid, n, window, moves))
        finally:
            stop_process(proc, grace_s=15.0)
    last = results[-1]
    row.ours_stat = Stat(last["rss_mb"], last["rss_mb"], last["peak_mb"], 1)
    row.baseline_stat = Stat(LIMIT_MB, LIMIT_MB, LIMIT_MB, 1)
    row.met = bool(all(r["ratio_min"] >= GOAL_RATIO for r in results) and last["peak_mb"] <= LIMIT_MB
                   and all(r["arrow_updates_seen_by_others"] == 0 for r in results))
    parts = []
    for r in results:
        slider = ("-" if r["slider_ms_median"] is None
                  else f"{r['slider_ms_median']:.0f} ms (max {r['slider_ms_max']:.0f})")
        parts.append(f"N={r['n']}: real-time ratio min {r['ratio_min']:.2f} (median {r['ratio_median']:.2f}), "
                     f"{r['pushes_per_s_median']:.1f} pose pushes/s per client (min {r['pushes_per_s_min']:.1f}), "
                     f"{r['rss_mb']:.0f} MB (peak {r['peak_mb']:.0f}), server {r['server_cpu_cores']:.2f} cores, "
                     f"slider→arrows {slider}, others' arrow updates {r['arrow_updates_seen_by_others']}")
    row.detail = "; ".join(parts) + f"; load average {os.getloadavg()[0]:.1f}"
    row.extra = {"sessions": results}
    return row


row_load.row_name = "classroom load: 20 per-client sessions"
row_load.row_goal = "every loop ≥ 0.9× real time, ≤ 1.5 GB"
ROWS = [row_load]
