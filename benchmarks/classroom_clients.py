"""The classroom row's clients, as their own light process: ``python -m benchmarks.classroom_clients``.

:mod:`benchmarks.rows_load` starts this on the core the server is not pinned to (a class's
browsers run on their own machines, not on the server's cores), with the server's port and pid.
It connects N raw websocket clients (:mod:`tests.support.ws_client`), waits until every session
shows its Status, presses Reset in every session and measures one window (see
:func:`measure_sessions`), then prints one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import sys
import time

STATUS_T = re.compile(r"t \*\*([0-9.]+) s\*\*")


def status_t(client) -> float | None:
    """The simulated time the session's Status line shows, s (None before it shows one)."""
    for text in client.markdown_in("Status"):
        m = STATUS_T.search(text)
        if m:
            return float(m.group(1))
    return None


def cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process (every thread), from /proc."""
    with open(f"/proc/{pid}/stat", encoding="utf-8") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    return (int(parts[11]) + int(parts[12])) / os.sysconf("SC_CLK_TCK")


def rss_mb(pid: int) -> tuple[float, float]:
    """(VmRSS, VmHWM) of a process, MB."""
    vals = {}
    with open(f"/proc/{pid}/status", encoding="utf-8") as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                key, v = line.split(":", 1)
                vals[key] = int(v.split()[0]) / 1024
    return vals["VmRSS"], vals["VmHWM"]


def press(client, label: str, becomes: str, timeout_s: float = 20.0, folder: str = "Simulation") -> None:
    """Click the button labelled ``label`` in ``folder`` and wait until that folder's button shows
    ``becomes`` (Play / Pause is one button whose label follows the state; the Replay folder has a
    Play and a Pause of its own, so a label found elsewhere would confirm nothing)."""

    def shown(name: str):
        def has(c) -> bool:
            try:
                c.uuid(name, "GuiButtonMessage", folder)
            except KeyError:
                return False
            return True

        return has

    if not client.wait_for(shown(label), timeout=timeout_s):
        raise RuntimeError(f"no {label!r} button in {folder!r} within {timeout_s:g} s")
    client.click(label, folder)
    if not client.wait_for(shown(becomes), timeout=timeout_s):
        raise RuntimeError(f"pressing {label!r} did not show {becomes!r} within {timeout_s:g} s")


def settle(pid: int, timeout_s: float = 90.0, window_s: float = 0.5, quiet_windows: int = 4,
           busy: float = 0.05) -> float:
    """Wait until a server process has been idle (< ``busy`` of a core) for ``quiet_windows``
    windows of ``window_s`` in a row (at most ``timeout_s``) — by default longer than serve's wait
    before it warms the kernels, so the start-up work including that warm-up is done. The seconds
    waited."""
    t0 = time.perf_counter()
    quiet = 0
    while quiet < quiet_windows and time.perf_counter() - t0 < timeout_s:
        c0, w0 = cpu_s(pid), time.perf_counter()
        time.sleep(window_s)
        quiet = quiet + 1 if (cpu_s(pid) - c0) / (time.perf_counter() - w0) < busy else 0
    return time.perf_counter() - t0


def measure_sessions(port: int, pid: int, n: int, window_s: float, slider_moves: int) -> dict:
    """Connect n raw clients, wait for their sessions and the server to be quiet, press Play in each, measure
    one window.

    In the window: each loop's real-time ratio (the Δt its Status shows / wall time), the robot
    pose messages each client receives per second, the server's RSS and CPU (its process, every
    thread), and the probe client's slider → new arrows latency (a new γ each move); the other
    clients must receive no arrow update. The server runs with ``--paused``: before Play,
    ``idle_cores`` is its CPU over two seconds with every session paused, once it is quiet after the
    sessions' set-up (``setup_s``: from the first connection until then).
    """
    from tests.support.ws_client import ARROWS_NODE, RawClient

    clients = []
    t_connect = time.perf_counter()
    try:
        for _ in range(n):
            clients.append(RawClient(port))
        for c in clients:  # a session is up when its Status shows a time
            if not c.wait_for(lambda c: status_t(c) is not None, timeout=60.0 + 5.0 * n):
                raise RuntimeError(f"a session did not start within {60 + 5 * n} s")
        connect_s = time.perf_counter() - t_connect
        # The sessions start paused (the server runs with --paused). Their set-up (scene, field
        # layers, legend sent to each) may still be running after their first Status line: wait
        # until the server is quiet, and report how long that took (a class that joins at once
        # waits that long for its pictures; the loops are not its cost).
        setup_s = connect_s + settle(pid, timeout_s=30.0 + n, quiet_windows=2, busy=0.15)
        w0, c0 = time.perf_counter(), cpu_s(pid)
        time.sleep(2.0)
        idle = (cpu_s(pid) - c0) / (time.perf_counter() - w0)
        for c in clients:  # all robots start together from their start poses (paused there until now)
            press(c, "Play", "Pause")
        time.sleep(1.0)
        probe, others = clients[0], clients[1:]
        t0 = time.perf_counter()
        cpu0 = cpu_s(pid)
        start_t = [status_t(c) for c in clients]
        start_poses = [len(c.poses) for c in clients]
        others_arrows0 = [len(c.node_updates.get(ARROWS_NODE, ())) for c in others]
        latencies, rss = [], []
        gamma = 11.5
        gap = window_s / (slider_moves + 1)
        for _ in range(slider_moves):
            time.sleep(gap)
            rss.append(rss_mb(pid)[0])
            gamma += 0.5
            before = len(probe.node_updates.get(ARROWS_NODE, ()))
            sent = time.perf_counter()
            probe.set_value("γ angle (deg)", gamma)
            if probe.wait_for(lambda c, before=before: len(c.node_updates.get(ARROWS_NODE, ())) > before, timeout=5.0):
                latencies.append(probe.node_updates[ARROWS_NODE][before] - sent)
        time.sleep(max(0.0, window_s - (time.perf_counter() - t0)))
        wall = time.perf_counter() - t0
        cpu = cpu_s(pid) - cpu0
        rss.append(rss_mb(pid)[0])
        end_t = [status_t(c) for c in clients]
        ratios = [(e - s) / wall for s, e in zip(start_t, end_t, strict=True) if s is not None and e is not None]
        if len(ratios) < n:
            raise RuntimeError(f"{n - len(ratios)} sessions showed no time in their Status")
        pushes = [(len(c.poses) - p0) / wall for c, p0 in zip(clients, start_poses, strict=True)]
        leaked = sum(len(c.node_updates.get(ARROWS_NODE, ())) - a0
                     for c, a0 in zip(others, others_arrows0, strict=True))
        cores = cpu / wall
        return {
            "n": n, "connect_s": connect_s, "setup_s": setup_s, "window_s": wall,
            "ratio_min": min(ratios), "ratio_median": statistics.median(ratios),
            "pushes_per_s_min": min(pushes), "pushes_per_s_median": statistics.median(pushes),
            "rss_mb": statistics.median(rss), "peak_mb": rss_mb(pid)[1],
            "server_cpu_cores": cores, "cores_per_session": cores / n, "idle_cores": idle,
            "slider_ms_median": 1e3 * statistics.median(latencies) if latencies else None,
            "slider_ms_max": 1e3 * max(latencies) if latencies else None,
            "slider_seen": f"{len(latencies)}/{slider_moves}",
            "arrow_updates_seen_by_others": leaked,
            "client_cpu_cores": time.process_time() / max(time.perf_counter() - t_connect, 1e-9),
            "affinity": sorted(os.sched_getaffinity(0)),
        }
    finally:
        for c in clients:
            c.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.classroom_clients", description=__doc__)
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--pid", type=int, required=True, help="the server's process id (its CPU and RSS are read)")
    p.add_argument("--sessions", type=int, required=True)
    p.add_argument("--window", type=float, default=10.0)
    p.add_argument("--moves", type=int, default=10)
    a = p.parse_args(argv)
    try:
        out = measure_sessions(a.port, a.pid, a.sessions, a.window, a.moves)
    except Exception as e:  # noqa: BLE001 - the parent reports it as the row's reason
        out = {"error": f"{type(e).__name__}: {e}"}
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
