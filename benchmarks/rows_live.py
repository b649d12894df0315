"""Rows on what a user waits for: ``ispace-viz`` start-up and the live loop's headroom.

(The walkers rows — one step with 1 / 5 / 20 walkers — belong here once issue 10 has landed;
there is no walkers code yet, so there is no row: see docs/bench.md.)
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

from benchmarks.harness import Row, Stat, not_available
from benchmarks.rows_app import _free_port, _missing, stop_process
from benchmarks.scenes import ROOT

#: Start-up limit, s (issue 23): from the command to a page a browser can open.
STARTUP_LIMIT_S = 1.5


def _seconds_to_ready(cmd: list[str], port: int, timeout_s: float = 120.0) -> tuple[float, float, float] | None:
    """Wall seconds from spawning cmd to (its stdout line with the sandbox URL, the server's first
    HTTP answer on ``port``) and the CPU seconds it had used at its URL line; None if either never
    came."""
    import http.client
    import threading

    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env,
                            cwd=str(ROOT))
    got: dict[str, float] = {}

    def read_url() -> None:
        from benchmarks.classroom_clients import cpu_s

        for line in proc.stdout:
            if "http://" in line and "sandbox" in line:
                got["url"] = time.perf_counter() - t0
                got["cpu"] = cpu_s(proc.pid)  # what the start took, whatever the machine's load
                return

    reader = threading.Thread(target=read_url, daemon=True)
    reader.start()
    try:
        deadline = t0 + timeout_s
        while "http" not in got and time.perf_counter() < deadline and proc.poll() is None:
            try:
                c = http.client.HTTPConnection("127.0.0.1", port, timeout=1.0)
                c.request("GET", "/")
                if c.getresponse().status == 200:
                    got["http"] = time.perf_counter() - t0
                c.close()
            except OSError:
                time.sleep(0.01)  # not listening yet
        reader.join(max(0.0, deadline - time.perf_counter()))
        return (got["url"], got["http"], got["cpu"]) if "url" in got and "http" in got else None
    finally:
        stop_process(proc)


_FLOOR = (
    "import sys, viser\n"
    "s = viser.ViserServer(host='127.0.0.1', port=int(sys.argv[1]), verbose=False)\n"
    "print(f'floor sandbox: http://127.0.0.1:{s.get_port()}', flush=True)\n"
    "import time; time.sleep(60)\n"
)


def row_startup(quick: bool) -> Row:
    """``ispace-viz`` (the default scene) from process start until its URL is printed and the server
    answers HTTP (the later of the two; wall clock, a subprocess), interleaved with the floor."""
    row = Row("ispace-viz start-up to the URL", "python -m ispace_viz serve (default scene): URL printed and HTTP "
              "answered", f"limit {STARTUP_LIMIT_S:g} s", f"≤ {STARTUP_LIMIT_S:g} s")
    reason = _missing("ispace_viz.commands.serve", "issue 3, branch app")
    if reason:
        return not_available(row, reason)
    ours, url, http, floor, cpu, floor_cpu = [], [], [], [], [], []
    for k in range(2 if quick else 7):  # interleaved: the floor and ours see the same load
        runs = [("floor", [sys.executable, "-c", _FLOOR]), ("ours", [sys.executable, "-m", "ispace_viz", "serve"])]
        for name, cmd in (runs if k % 2 == 0 else runs[::-1]):
            port = _free_port()
            t = _seconds_to_ready([*cmd, *(["--port"] if name == "ours" else []), str(port)], port)
            if t is None:
                return not_available(row, f"{name}: no URL line or no HTTP answer within 120 s")
            if name == "floor":
                floor.append(max(t[:2]))
                floor_cpu.append(t[2])
            else:
                url.append(t[0])
                http.append(t[1])
                cpu.append(t[2])
                ours.append(max(t[:2]))
    row.ours_stat = Stat.of(ours)
    row.ours_stat.clock = "wall"
    row.baseline_stat = Stat(STARTUP_LIMIT_S, STARTUP_LIMIT_S, STARTUP_LIMIT_S, 1)
    row.met = bool(row.ours_stat.median <= STARTUP_LIMIT_S)
    fl, u, h, c, fc = Stat.of(floor), Stat.of(url), Stat.of(http), Stat.of(cpu), Stat.of(floor_cpu)
    row.detail = (f"wall clock; URL line {u.median:.2f} s ({u.lo:.2f}–{u.hi:.2f}), HTTP answer {h.median:.2f} s "
                  f"({h.lo:.2f}–{h.hi:.2f}); CPU time to the URL {c.median:.2f} s ({c.lo:.2f}–{c.hi:.2f}); "
                  f"floor (python + import viser + ViserServer, HTTP answered) {fl.median:.2f} s "
                  f"({fl.lo:.2f}–{fl.hi:.2f}), CPU {fc.median:.2f} s; ratio = limit / ours")
    row.extra = {"floor_s": fl.median, "url_s": u.median, "http_s": h.median, "cpu_to_url_s": c.median,
                 "floor_cpu_s": fc.median, "runs": {"ours": ours, "floor": floor}}
    return row


#: The live loop's target: time scale 10× at dt = 1 ms is 10,000 steps per wall-clock second.
LIVE_SCALE, LIVE_DT_S = 10.0, 0.001
LIVE_NEEDED = LIVE_SCALE / LIVE_DT_S

# Runs in a subprocess: the real live sandbox (a Session) on a real viser server, its own loop thread pushing
# pose/trail/status/plots/scan as in the browser, one websocket client connected (the parent).
_LIVE_DRIVER = r"""
import json, sys, time
from dataclasses import replace
from ispace_viz.app.serve.factory import build_app
app = build_app(sys.argv[1], port=0, test_mode=True, replay=False)
def live(s):  # dt 1 ms; a slower robot and a long duration keep the run going through the window
    return replace(s, robot=replace(s.robot, speed=0.1), sim=replace(s.sim, dt=%(dt)r, duration=1e4))
assert app.live.update_scene(live, restart=True)
app.live.time_scale = %(scale)r
app.live.state.show_scan = True
print("port", app.server.get_port(), flush=True)
sys.stdin.readline()  # the parent's client is connected
app.start()
app.live.resume()
time.sleep(1.0)  # warm-up: caches, the first full pushes
def read():
    st = app.live.state
    with st.lock:
        return st.sim.t, time.perf_counter(), time.process_time(), st.clock.speed_ratio, st.play.playing
t0, w0, c0, _, _ = read()
time.sleep(float(sys.argv[2]))
t1, w1, c1, ratio, playing = read()
app.stop()
app.server.stop()
print(json.dumps({"steps": (t1 - t0) / %(dt)r, "wall": w1 - w0, "cpu": c1 - c0, "speed_ratio": ratio,
                  "playing": playing}), flush=True)
"""


def row_live_loop(quick: bool) -> Row:
    """The sandbox's real-time loop at time scale 10×, dt 1 ms: steps/s it sustains vs 10,000 needed."""
    row = Row(f"live loop headroom, time scale {LIVE_SCALE:g}×, dt {LIVE_DT_S * 1e3:g} ms",
              "LiveSandbox loop (steps + pushes + status + scan, 1 client)", f"{LIVE_NEEDED:,.0f} steps/s needed",
              "sustains ≥ 10,000 steps/s", unit="steps/s", higher_is_better=True)
    reason = _missing("ispace_viz.app.serve.factory", "issue 9, branch structure")
    if reason:
        return not_available(row, reason)
    import json
    import threading

    from benchmarks.rows_app import _connect_client

    window = 2.0 if quick else 5.0
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    code = _LIVE_DRIVER % {"dt": LIVE_DT_S, "scale": LIVE_SCALE}
    proc = subprocess.Popen([sys.executable, "-c", code, str(ROOT / "scenes" / "cluttered_room.toml"), str(window)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=str(ROOT))
    try:
        line = ""
        for line in proc.stdout:  # viser prints its banner first
            if line.startswith("port"):
                break
        if not line.startswith("port"):
            proc.kill()
            return not_available(row, f"the sandbox did not start: {proc.stderr.read().strip()[-300:]}")
        got: dict = {}
        client = threading.Thread(target=lambda: got.update(msg=_connect_client(int(line.split()[1]), window + 3.0)),
                                  daemon=True)
        client.start()
        time.sleep(0.5)
        proc.stdin.write("go\n")
        proc.stdin.flush()
        out = ""
        for out in proc.stdout:  # viser says "Server stopped" before the JSON line
            if out.startswith("{"):
                break
        client.join(timeout=window + 10)
        if not out.startswith("{"):
            proc.kill()
            return not_available(row, f"no measurement: {proc.stderr.read().strip()[-300:]}")
        m = json.loads(out)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
    achieved = m["steps"] / m["wall"]
    busy = m["cpu"] / m["wall"]  # CPU seconds of the whole server process per wall second
    sustained = achieved / min(1.0, max(busy, 1e-9))  # the loop is one Python thread (the GIL)
    row.ours_stat = Stat(sustained, sustained, sustained, 1)
    row.baseline_stat = Stat(LIVE_NEEDED, LIVE_NEEDED, LIVE_NEEDED, 1)
    row.met = bool(achieved >= 0.97 * LIVE_NEEDED and m["playing"] and sustained >= LIVE_NEEDED)
    row.detail = (f"achieved {achieved:,.0f} steps/s (speed ratio {m['speed_ratio']:.2f}) using {busy:.0%} of a core "
                  f"for the whole server process → sustains ~{sustained:,.0f} steps/s; {window:g} s window; "
                  f"client: {got.get('msg', 'none')}; ratio = sustainable / needed (headroom)")
    row.extra = {"achieved_steps_per_s": achieved, "busy_fraction": busy, "sustainable_steps_per_s": sustained,
                 "speed_ratio": m["speed_ratio"]}
    return row


ROWS = [row_startup, row_live_loop]
for _fn, _name, _goal in [(row_startup, "ispace-viz start-up to the URL", f"≤ {STARTUP_LIMIT_S:g} s"),
                          (row_live_loop, "live loop headroom", "sustains ≥ 10,000 steps/s")]:
    _fn.row_name, _fn.row_goal = _name, _goal
