"""Classroom mode on a real viser server, driven by raw websocket clients (viser's wire protocol).

Each client is a "browser": it sends its camera first, then GUI updates, and keeps what the
server sent it (GUI components, scene nodes, pose updates) — see tests/support/ws_client.py.
"""

from __future__ import annotations

import gc
import os
import re
import signal
import subprocess
import sys
import threading
import time
import tracemalloc
import weakref

import numpy as np
import pytest

from ispace_viz.app.serve.classroom import full_message
from ispace_viz.app.serve.factory import build_classroom
from ispace_viz.app.support.loops import LIVE_TICKER
from tests.conftest import ROOT, scene_path
from tests.support.ws_client import ARROWS_NODE, ROBOT_NODE, RawClient

#: The slow tier (tests/conftest.py): a classroom server, websocket clients, `ispace-viz serve` in a subprocess.
pytestmark = pytest.mark.slow

#: Every thread a session starts is named "ispace…" (layers, learn, replay, map, compare).
SESSION_THREADS = ("ispace",)
#: ...except the process-wide ones, made once on first use and shared by every session: the pool of
#: core.parallel (a fixed number of threads; the active-thread count check bounds it) and the one
#: thread that runs every session's live loop (app.support.loops.LIVE_TICKER).
SHARED_POOL = ("ispace-chunks", LIVE_TICKER.name)


def make_classroom(max_clients: int = 24, playing: bool = True, **kwargs):
    return build_classroom(scene_path("two_ellipses_passage"), port=0, scenes_dir=ROOT / "scenes",
                           max_clients=max_clients, test_mode=not playing, **kwargs)


def status(c: RawClient) -> str:
    texts = c.markdown_in("Status")
    return texts[0] if texts else ""


def sim_t(c: RawClient) -> float | None:
    m = re.search(r"t \*\*([0-9.]+) s\*\*", status(c))
    return float(m.group(1)) if m else None


def session_threads() -> list[str]:
    return [t.name for t in threading.enumerate()
            if t.name.startswith(SESSION_THREADS) and not t.name.startswith(SHARED_POOL)]


def rss_mb() -> float:
    with open("/proc/self/status", encoding="utf-8") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


@pytest.fixture
def closing():
    """Clients and classrooms made by a test, closed (clients first) at its end."""
    made: list = []
    yield made
    for obj in reversed(made):
        if isinstance(obj, RawClient):
            obj.close()
    for obj in made:
        if not isinstance(obj, RawClient):
            obj.stop()
            obj.server.stop()


def has_session(room, c: RawClient, timeout: float = 30.0) -> bool:
    """The client's sandbox is built and registered (its status may show before that)."""
    return c.wait_for(lambda c: c.client_id is not None, timeout) and \
        room.wait_for(lambda r: r.session(c.client_id) is not None, timeout)


def connect(room, made: list, ready: bool = True) -> RawClient:
    c = RawClient(room.server.get_port())
    made.append(c)
    if ready:
        assert has_session(room, c), "no sandbox arrived"
    return c


def test_a_slider_changes_only_its_own_sandbox(closing):
    room = make_classroom()
    closing.append(room)
    a, b = connect(room, closing), connect(room, closing)
    assert room.wait_for(lambda r: r.count == 2)
    assert a.wait_for(lambda c: c.node(ARROWS_NODE) is not None and "q (auto)" in status(c))
    assert b.wait_for(lambda c: c.node(ARROWS_NODE) is not None and "q (auto)" in status(c))
    # Every node a client got is its own (owner = its client id), apart from viser's world axes.
    for c in (a, b):
        owners = {n.get("owner") for name, n in c.nodes.items() if name != "/WorldAxes" and "owner" in n}
        assert len(owners) == 1 and "" not in owners
    assert {n.get("owner") for n in a.nodes.values() if "owner" in n} != \
        {n.get("owner") for n in b.nodes.values() if "owner" in n}

    q_line = lambda c: next(ln for ln in status(c).split("\n") if "q (auto)" in ln)  # noqa: E731
    a_q, b_q = q_line(a), q_line(b)
    a_arrows = np.array(a.node(ARROWS_NODE)["props"]["points"])
    b_arrows = np.array(b.node(ARROWS_NODE)["props"]["points"])
    b_updates = len(b.node_updates.get(ARROWS_NODE, ()))
    b_poses, b_pos = len(b.poses), b.node(ROBOT_NODE)["position"]

    a.set_value("a semi-axis (m)", 1.2)  # zone 0: 1.5 → 1.2 m
    assert a.wait_for(lambda c: q_line(c) != a_q, 10), "the mover's status did not change"
    assert a.wait_for(lambda c: not np.array_equal(np.array(c.node(ARROWS_NODE)["props"]["points"]), a_arrows), 10)
    time.sleep(0.5)  # anything that leaked would have arrived by now

    sessions = {cid: app.live.scene.obstacles[0].a for cid, app in room.sessions.items()}
    assert sorted(sessions.values()) == pytest.approx([1.2, 1.5])
    assert q_line(b) == b_q
    assert len(b.node_updates.get(ARROWS_NODE, ())) == b_updates, "the other client got new arrows"
    assert np.array_equal(np.array(b.node(ARROWS_NODE)["props"]["points"]), b_arrows)
    assert b.value("a semi-axis (m)") == pytest.approx(1.5)
    # The other robot kept driving the whole time.
    assert b.wait_for(lambda c: len(c.poses) > b_poses + 10, 5)
    assert b.node(ROBOT_NODE)["position"] != b_pos


def test_connect_and_leave_30_times_leaves_nothing_behind(closing):
    apps: list[weakref.ref] = []
    room = make_classroom(on_session=lambda app: apps.append(weakref.ref(app)))
    closing.append(room)
    port = room.server.get_port()

    def cycle(n: int, early_leaver: bool) -> None:
        clients = [RawClient(port) for _ in range(n)]
        quitter = RawClient(port) if early_leaver else None
        if quitter is not None:  # leaves while its sandbox is being built
            quitter.close()
        for c in clients:
            assert has_session(room, c)
        for c in clients:
            c.close()
        assert room.wait_for(lambda r: r.count == 0 and r.ended == r.started and not r._building and not r._gone, 20)

    # Warm-up: all 32 workers of viser's callback pool exist (it grows on demand and keeps them,
    # each with its malloc arena), the field cache holds this scene, every import is done.
    everyone = threading.Barrier(33)
    for _ in range(32):
        room.server._thread_executor.submit(everyone.wait, 10)
    everyone.wait(10)
    # glibc's per-thread arenas then grow to a plateau over the first ~20 sessions (measured, RSS
    # after every 6 cycles of 3: 91, 99, 101, 104, 106, 107 MB; the same plateau with sessions that
    # build slower, only reached sooner): start counting once it is reached.
    for _ in range(8):
        cycle(3, early_leaver=True)
    gc.collect()
    threads0, rss0 = threading.active_count(), rss_mb()
    tracemalloc.start(1)
    traced0 = tracemalloc.get_traced_memory()[0]
    started0 = room.started
    try:
        for _ in range(10):
            cycle(3, early_leaver=True)
    except BaseException:
        tracemalloc.stop()
        raise
    assert room.started - started0 >= 30  # (+ the early leavers whose sandbox was done before they left)
    assert room.ended == room.started
    gc.collect()
    assert session_threads() == []
    assert threading.active_count() <= threads0, [t.name for t in threading.enumerate()]
    end = time.monotonic() + 5.0  # the last disconnect callback may still be returning
    while [r for r in apps if r() is not None] and time.monotonic() < end:
        time.sleep(0.05)
        gc.collect()
    alive = [r for r in apps if r() is not None]
    assert not alive, f"{len(alive)} of {len(apps)} sandboxes are still referenced"
    # Every Python object and numpy buffer allocated (tracemalloc): one session holds ~1.5 MB
    # (BENCHMARKS.md), so 30 kept would be ~45 MB; measured growth: < 0.1 MB.
    grown_mb = (tracemalloc.get_traced_memory()[0] - traced0) / 2**20
    tracemalloc.stop()
    assert grown_mb < 2.0
    # RSS also counts what glibc keeps in its per-thread malloc arenas after a free; the classroom
    # hands that back at every session's end (app/support/memory.py). Measured here: +9 to +14 MB
    # for 30 sessions with it, +30 to +38 MB without (growing ~0.5 MB a session for as long as they
    # came and went) while the traced memory grew < 0.1 MB. So the bound catches what tracemalloc
    # cannot see (native buffers): 30 sessions' worth would exceed it.
    assert rss_mb() - rss0 < 32.0


def test_the_client_over_the_limit_is_told_the_sandbox_is_full(closing):
    room = make_classroom(max_clients=24, playing=False)
    closing.append(room)
    port = room.server.get_port()
    students = [RawClient(port) for _ in range(24)]
    closing.extend(students)
    for c in students:
        assert has_session(room, c, 60)
    late = connect(room, closing, ready=False)
    assert late.wait_for(lambda c: full_message(24) in c.markdowns(), 20)
    time.sleep(0.3)
    assert len(late.gui) == 1, "the turned-away browser got more than its one line"
    assert not [n for n in late.nodes if n.startswith("/live")]  # and no sandbox at all
    assert room.count == 24 and room.refused == 1
    # The others are unaffected: a student presses Play and their robot drives.
    first = students[0]
    first.click("Play")
    assert first.wait_for(lambda c: (sim_t(c) or 0.0) > 0.3, 10)
    assert all(full_message(24) not in c.markdowns() for c in students)
    # A place frees up when a student leaves: the next browser gets a sandbox.
    students[-1].close()
    assert room.wait_for(lambda r: r.count == 23)
    connect(room, closing)
    assert room.wait_for(lambda r: r.count == 24)


def test_serve_per_client_gives_each_browser_a_sandbox_and_stops_on_ctrl_c():
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "ispace_viz", "serve", "--sessions", "per-client", "--port", "0",
                             "--max-clients", "1"], cwd=str(ROOT), env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    clients: list[RawClient] = []
    try:
        line = ""
        end = time.time() + 60
        while time.time() < end and "ispace-viz sandbox:" not in line:
            line = proc.stdout.readline()
        assert "per-client: one sandbox per browser, at most 1" in line, line
        port = int(line.split("http://127.0.0.1:")[1].split()[0])
        clients = [RawClient(port), RawClient(port)]
        assert clients[0].wait_for(lambda c: sim_t(c) is not None and (sim_t(c) or 0) > 0.2, 30), "no robot driving"
        assert clients[1].wait_for(lambda c: full_message(1) in c.markdowns(), 30)
        for c in clients:
            c.close()
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        for c in clients:
            c.close()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "session 0 started (1 of 1)" in out and "browser 1 turned away" in out and "stopped" in out
    assert "Traceback" not in err


def test_learn_and_replay_stay_in_their_own_sandbox(closing):
    from tests.app.replay_fixtures import learned

    result = learned()
    room = make_classroom()
    closing.append(room)
    a, b = connect(room, closing), connect(room, closing)
    app_a = room.session(a.client_id)
    b_poses = len(b.poses)
    app_a.replay.install(result, "learned in a test")  # what a finished Learn does in A's sandbox
    assert a.wait_for(lambda c: any(n.startswith("/replay/room2") for n in c.nodes), 10)
    assert a.wait_for(lambda c: (c.node("/live") or {}).get("visible") is False, 10)
    assert app_a.replay.showing and not app_a.live.playing
    time.sleep(0.3)
    assert not [n for n in b.nodes if n.startswith("/replay")], "B got A's replay rooms"
    assert (b.node("/live") or {}).get("visible") is not False
    app_b = room.session(b.client_id)
    assert app_b.live.playing and app_b.replay.runs is None
    assert b.wait_for(lambda c: len(c.poses) > b_poses + 10, 5), "B's robot stopped"
    a.click("Back to live sandbox")
    assert a.wait_for(lambda c: (c.node("/live") or {}).get("visible") is True, 10)
    assert app_a.live.playing


def test_the_lab_folders_stay_in_their_own_sandbox(closing):
    room = make_classroom()
    closing.append(room)
    a, b = connect(room, closing), connect(room, closing)
    app_a, app_b = room.session(a.client_id), room.session(b.client_id)
    a.click("Compare")
    assert a.wait_for(lambda c: any(n.startswith("/compare") for n in c.nodes), 10), "A's compare rooms"
    assert a.wait_for(lambda c: any(t.startswith("A:") for t in c.markdowns()), 10)
    assert app_a.lab.compare.showing and not app_b.lab.compare.showing
    b_poses = len(b.poses)
    time.sleep(0.3)
    assert not [n for n in b.nodes if n.startswith("/compare")], "B got A's compare rooms"
    assert not any(t.startswith("A:") for t in b.markdowns())
    assert b.wait_for(lambda c: len(c.poses) > b_poses + 10, 5), "B's robot stopped"
    a.click("Back to single room")
    assert a.wait_for(lambda c: not any(n.startswith("/compare") for n in c.nodes), 10)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc_trim")
def test_freed_memory_goes_back_to_the_system_when_asked():
    """What a thread freed stays in its malloc arena (RSS) until release_freed_memory hands it back:
    the call a session's end makes."""
    from ispace_viz.app.support.memory import release_freed_memory

    pinned = []

    def work():
        blocks = [bytearray(2000) for _ in range(40_000)]  # ~80 MB of small blocks in this thread's arena
        pinned.append(bytearray(2000))  # above them: free() cannot hand them back by shrinking the heap's top
        del blocks

    t = threading.Thread(target=work)
    t.start()
    t.join()
    before = rss_mb()
    assert release_freed_memory()
    assert rss_mb() < before - 40.0
