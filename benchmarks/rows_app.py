"""Rows on the layers above the core: range scan, slider → arrows, learner fit, server memory.

Each imports the module it measures when it runs; a module that is not there makes the row
"not available" with the reason, and the other rows still run.
"""

from __future__ import annotations

import math
import os
import queue
import socket
import subprocess
import sys
import threading
import time
from dataclasses import replace

import numpy as np

from benchmarks import irsim_peer
from benchmarks.classroom_clients import settle
from benchmarks.harness import Row, Stat, measure, measure_interleaved, not_available
from benchmarks.scenes import ROOT, SCAN_POSE, five_obstacle_scene, shipped


def _missing(module: str, issue: str) -> str | None:
    try:
        __import__(module)
    except ModuleNotFoundError as e:
        return f"{module} is not on this branch yet ({issue}; ModuleNotFoundError: {e.name})"
    return None


def _limit(seconds_or_mb: float) -> Stat:
    return Stat(seconds_or_mb, seconds_or_mb, seconds_or_mb, 1)


def row_scan(quick: bool) -> Row:
    """One 200-beam scan among 5 obstacles: our range_scan (compiled, as the live robot's once the
    server has warmed its kernels) vs IR-SIM's lidar2d, with the numpy paths beside it."""
    row = Row("200-beam range scan, 5 obstacles", "learn.scan.range_scan (one pose, compiled)",
              "IR-SIM lidar2d, 200 beams", "≥ 30× faster")
    reason = _missing("ispace_viz.learn.scan", "issue 4, branch learn")
    if reason:
        return not_available(row, reason)
    from ispace_viz.core.backend import kernels
    from ispace_viz.learn import scan as scan_module
    from ispace_viz.learn.scan import range_scan, range_scan_batched, range_scan_compiled, scan_one

    scene = five_obstacle_scene()
    pose = np.array([SCAN_POSE])
    compiled = kernels.enabled()
    if compiled:  # numba and the scan kernel loaded, as the server's warm-up loads them (not timed)
        range_scan_compiled(pose, scene, 200, 3.0, 2 * np.pi)
    else:
        row.ours = "learn.scan.range_scan (one pose, numpy: numba not available)"

    def ours() -> object:
        return range_scan(pose, scene, 200, 3.0, 2 * np.pi)

    def ours_numpy() -> object:
        return scan_one(*SCAN_POSE, scene, 200, 3.0, 2 * np.pi)

    reps, number = (3, 20) if quick else (9, 200)
    reason = irsim_peer.available()
    if reason:
        row.ours_stat = measure(ours, repeats=reps, number=number)
        return not_available(row, reason)
    sensor, scan = irsim_peer.lidar(200)
    st = measure_interleaved({"ours": ours, "numpy": ours_numpy, "irsim": scan}, repeats=reps,
                             number={"ours": number, "numpy": number, "irsim": max(5, number // 10)})
    row.ours_stat, row.baseline_stat = st["ours"], st["irsim"]
    # Same world, same beams: the two scans must agree (IR-SIM draws circles as polygons).
    mine = np.asarray(ours())[0]
    theirs = np.asarray(scan(), dtype=float)
    ang_ours = SCAN_POSE[2] + np.linspace(0, 2 * np.pi, 200, endpoint=False)
    ang_theirs = SCAN_POSE[2] + np.asarray(sensor.angle_list, dtype=float)
    theirs_on_ours = np.interp(np.mod(ang_ours, 2 * np.pi), *_sorted_periodic(ang_theirs, theirs))
    hit = (mine < 3.0) & (theirs_on_ours < 3.0)
    diff = float(np.median(np.abs(mine[hit] - theirs_on_ours[hit]))) if hit.any() else float("nan")
    # How the learner uses the scanner: many poses in one call (here 1,000 jittered copies), the
    # compiled path on both cores and the numpy reference.
    many = pose + np.random.default_rng(0).normal(0.0, 0.05, (1000, 3))
    batched = measure(lambda: range_scan(many, scene, 200, 3.0, 2 * np.pi), repeats=3 if quick else 7, number=1)
    batched_np = measure(lambda: range_scan_batched(many, scene, 200, 3.0, 2 * np.pi), repeats=3, number=1)
    per_pose, per_pose_np = batched.median / len(many), batched_np.median / len(many)
    speedup = _two_threads(lambda pp: range_scan(pp, scene, 200, 3.0, 2 * np.pi), many,
                           math.ceil(scan_module.SPLIT_RAYS / 200), 3 if quick else 9) if compiled else {}
    ref = range_scan_batched(many, scene, 200, 3.0, 2 * np.pi)
    agree = float(max(np.abs(range_scan(many, scene, 200, 3.0, 2 * np.pi) - ref).max(),
                      np.abs(np.array([range_scan(p[None], scene, 200, 3.0, 2 * np.pi)[0] for p in many]) - ref).max()))
    agree_one = float(np.abs(np.array([scan_one(*p, scene, 200, 3.0, 2 * np.pi) for p in many]) - ref).max())
    numpy_one = st["numpy"].median
    row.met = bool(row.ratio >= 30)
    row.detail = (f"{int(hit.sum())} beams hit in both, median range difference {diff * 1e3:.1f} mm; "
                  f"numpy scan_one (before numba loads) {numpy_one * 1e6:.1f} µs "
                  f"({row.baseline_stat.median / numpy_one:.0f}× IR-SIM); compiled = numpy batched to "
                  f"{agree:.0e} m, scan_one to {agree_one:.0e} m on 1,000 poses; batched over 1,000 poses "
                  f"{per_pose * 1e6:.1f} µs per scan ({row.baseline_stat.median / per_pose:.0f}× IR-SIM; "
                  f"numpy {per_pose_np * 1e6:.1f} µs)"
                  + (f"; 2 threads / 1 thread (wall): 1,000 poses {speedup['poses_1000']:.2f}×, "
                     f"{speedup['split_poses']} poses (the split limit) {speedup['split']:.2f}×" if speedup else ""))
    row.extra = {"median_range_difference_m": diff, "beams_hit": int(hit.sum()), "compiled": compiled,
                 "numpy_one_pose_s": numpy_one, "batched_per_scan_s": per_pose,
                 "batched_numpy_per_scan_s": per_pose_np, "compiled_vs_numpy_max_abs_m": agree,
                 "scan_one_vs_batched_max_abs_m": agree_one, "two_threads_speedup": speedup}
    return row


def _two_threads(scan_fn, many: np.ndarray, split_poses: int, repeats: int) -> dict:
    """Wall-clock speed-up of 2 threads over 1 for the compiled scan of all ``many`` poses and of
    the first ``split_poses`` (the smallest scan that is split over the cores), interleaved."""
    from ispace_viz.core.backend import parallel

    def on(n: int, poses: np.ndarray):
        def call() -> object:
            with parallel.threads(n):
                return scan_fn(poses)
        return call

    out: dict = {"split_poses": split_poses}
    for key, poses, number in (("poses_1000", many, 1), ("split", many[:split_poses], 5)):
        st = measure_interleaved({"1": on(1, poses), "2": on(2, poses)}, repeats=repeats, number=number, clock="wall")
        out[key] = st["1"].median / st["2"].median
    return out


def _sorted_periodic(angles: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.mod(angles, 2 * np.pi)
    order = np.argsort(a)
    a, v = a[order], values[order]
    return np.concatenate([a - 2 * np.pi, a, a + 2 * np.pi]), np.concatenate([v, v, v])


def row_arrows(quick: bool) -> Row:
    """A δ slider change: new scene → build_field → 50×50 arrow segments ready to send."""
    row = Row("slider change → 50×50 arrows ready to send", "build_field + app.draw.layers.compute_arrow_segments",
              "limit 5 ms", "≤ 5 ms")
    reason = _missing("ispace_viz.app.draw.layers", "issue 3, branch app")
    if reason:
        return not_available(row, reason)
    from ispace_viz.app.draw.layers import compute_arrow_segments

    scene = shipped("cluttered_room")
    values = iter(np.tile(np.linspace(0.1, 0.5, 17), 1000))

    def slider_change() -> None:
        sc = replace(scene, field=replace(scene.field, boundary_layer=float(next(values))))
        field = sc.build_field()
        pts, cols = compute_arrow_segments(field, sc.room, 50)
        assert np.all(np.isfinite(pts)) and np.all(np.isfinite(cols))

    row.ours_stat = measure(slider_change, repeats=5 if quick else 15, number=3 if quick else 10, warmup=3)
    row.baseline_stat = _limit(0.005)
    row.met = bool(row.ours_stat.median <= 0.005)
    row.detail = "cluttered_room (6 zones); ratio = limit / ours"
    return row


def _training_samples(n: int):
    """n real traced samples: teacher runs from several starts, traced by the space every step."""
    from ispace_viz.core.run.sim import run
    from ispace_viz.learn.pipeline import LearnConfig
    from ispace_viz.learn.tracing import TraceSamples, start_poses, trace

    scene = shipped("two_ellipses_passage")
    cfg = LearnConfig()
    field = scene.build_field()
    parts, total, k = [], 0, 0
    while total < n and k < 8:
        starts = start_poses(scene, 6, seed=k)
        trajs = [run(scene.with_start(*s), field) for s in starts]
        s = trace(trajs, scene, cfg.Z, cfg.r_max, cfg.fov_rad, scene.sim.dt, 0.0, seed=k)
        parts.append(s)
        total += len(s)
        k += 1
    names = ("points", "frame", "scans", "targets", "run")
    cat = {f: np.concatenate([getattr(p, f) for p in parts])[:n] for f in names}
    return TraceSamples(**cat), cfg


def row_learn_fit(quick: bool) -> Row:
    """Fit PBG and VFB (ridge least squares) on 20,000 traced samples."""
    n = 2000 if quick else 20_000
    row = Row(f"fit PBG + VFB, {n:,} samples", "learn.models PBG.fit + VFB.fit", "limit 2 s", "≤ 2 s")
    reason = _missing("ispace_viz.learn.models", "issue 4, branch learn")
    if reason:
        return not_available(row, reason)
    from ispace_viz.learn.models import make_model

    samples, cfg = _training_samples(n)
    if len(samples) < n:
        return not_available(row, f"only {len(samples)} traced samples could be made")

    def fit() -> None:
        for kind in ("pbg", "vfb"):
            m = make_model(kind, cfg.Z, cfg.J, cfg.r_max, cfg.fov_rad).fit(samples, cfg.ridge)
            assert m.params is not None and np.all(np.isfinite(m.params))

    row.ours_stat = measure(fit, repeats=3 if quick else 7, clock="wall")  # BLAS threads: wall clock
    row.baseline_stat = _limit(2.0)
    row.met = bool(row.ours_stat.median <= 2.0)
    row.detail = f"Z={cfg.Z}, J={cfg.J}; samples traced from real teacher runs (not timed); wall clock (BLAS threads)"
    return row


def stop_process(proc: subprocess.Popen, grace_s: float = 10.0) -> None:
    """Terminate a server subprocess the benchmarks started; kill it if it outlives ``grace_s``."""
    proc.terminate()
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def row_memory(quick: bool) -> Row:
    """RSS of a real ``ispace-viz serve`` process serving one scene to one connected client."""
    from benchmarks.classroom_clients import rss_mb

    row = Row("server memory, one scene", "ispace-viz serve (RSS, one client)", "limit 300 MB", "≤ 300 MB", unit="MB")
    reason = _missing("ispace_viz.commands.serve", "issue 3, branch app")
    if reason:
        return not_available(row, reason)
    port = _free_port()
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "serve", str(ROOT / "scenes" / "cluttered_room.toml"),
                             "--port", str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = _url_line(proc, timeout_s=90.0)  # the URL line: the server is up
        if line is None:
            return not_available(row, f"serve did not print its URL: {proc.stderr.read().strip()[:200]}")
        url_port = int(line.split("http://", 1)[1].split(":", 1)[1].split()[0].strip("/"))
        settle(proc.pid)  # RSS once the kernels are warm (the steady state)
        clients = _connect_client(url_port, seconds=1.0 if quick else 3.0)
        samples = []
        for _ in range(3 if quick else 6):
            time.sleep(0.3)
            samples.append(rss_mb(proc.pid)[0])
        peak = rss_mb(proc.pid)[1]
        row.ours_stat = Stat.of(samples)
        row.baseline_stat = _limit(300.0)
        row.met = bool(row.ours_stat.median <= 300.0)
        row.detail = f"VmRSS of the serve process, peak (VmHWM) {peak:.0f} MB; client: {clients}"
        row.extra = {"peak_mb": peak}
        return row
    finally:
        stop_process(proc)


def _url_line(proc: subprocess.Popen, timeout_s: float) -> str | None:
    """The first stdout line with the server's URL (viser prints a banner before it)."""
    found: queue.Queue[str | None] = queue.Queue()

    def reader() -> None:
        for line in proc.stdout:
            if "http://" in line and "sandbox" in line:
                found.put(line)
                return
        found.put(None)

    threading.Thread(target=reader, daemon=True).start()
    try:
        return found.get(timeout=timeout_s)
    except queue.Empty:
        return None


def _connect_client(port: int, seconds: float) -> str:
    """Connect the raw websocket client (tests/support/ws_client.py, no camera message) to the viser
    server and take its messages for a while; what it received."""
    try:
        from tests.support.ws_client import RawClient
    except ImportError:
        time.sleep(seconds)
        return "none (websockets not importable)"
    try:
        client = RawClient(port, send_camera=False)
    except Exception:  # refused, or never answered
        return "connected, no messages (or refused)"
    try:
        time.sleep(seconds)
        got = client.frames
    finally:
        client.close()
    return f"{got} messages received" if got else "connected, no messages (or refused)"


ROWS = [row_scan, row_arrows, row_learn_fit, row_memory]
for _fn, _name, _goal in [(row_scan, "200-beam range scan, 5 obstacles", "≥ 20× faster"),
                          (row_arrows, "slider change → 50×50 arrows ready to send", "≤ 5 ms"),
                          (row_learn_fit, "fit PBG + VFB, 20,000 samples", "≤ 2 s"),
                          (row_memory, "server memory, one scene", "≤ 300 MB")]:
    _fn.row_name, _fn.row_goal = _name, _goal
