"""``ispace-viz serve`` (also plain ``ispace-viz``): the live sandbox in the browser.

Prints the URL and serves until Ctrl-C; then the simulation thread(s) stop first, the server
second. A busy port: viser moves on to the next free one, and this says which was taken.
``--sessions shared`` (default): every tab shows the one sandbox. ``--sessions per-client``
(a class): every browser gets its own sandbox, up to ``--max-clients``.
"""

from __future__ import annotations

import argparse
import ipaddress
import signal
import socket
import sys
import threading
import time
from pathlib import Path

from ispace_viz.app.support.paths import DEFAULT_MAX_CLIENTS, DEFAULT_SCENE

HELP = "open the live sandbox in the browser (the default command)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", nargs="?", default=None,
                   help=f"scene file (TOML); default: {DEFAULT_SCENE} from the scenes folder")
    p.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=_port, default=8080,
                   help="port 0–65535 (default 8080; a busy port moves to the next free one)")
    p.add_argument("--paused", action="store_true", help="start with the simulation paused")
    p.add_argument("--replay", metavar="DIR", default=None,
                   help="open a saved replay folder (Save replay in the GUI, or ispace-viz learn --out DIR); "
                        "without SCENE the sandbox opens the replay's own scene.toml")
    p.add_argument("--sessions", choices=("shared", "per-client"), default="shared",
                   help="shared (default): every browser tab shows the one sandbox; per-client: every browser "
                        "that connects gets its own sandbox (scene, simulation, GUI, view) — for a class")
    p.add_argument("--max-clients", type=_positive, default=DEFAULT_MAX_CLIENTS, metavar="N",
                   help=f"per-client: sandboxes at most (default {DEFAULT_MAX_CLIENTS}); the next browser is told "
                        "the sandbox is full")


def _port(text: str) -> int:
    """argparse type: a TCP port 0–65535 (0 = any free port)."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{port} is outside 0–65535")
    return port


def _positive(text: str) -> int:
    """argparse type: a whole number ≥ 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (got {n})")
    return n


def _is_loopback(host: str) -> bool:
    if host.lower() in ("localhost", "localhost.localdomain"):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        try:  # a host name: what it resolves to
            return ipaddress.ip_address(socket.gethostbyname(host)).is_loopback
        except (OSError, ValueError):
            return False


def _lan_address() -> str | None:
    """This machine's address on its default route (no packet is sent), or None."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # TEST-NET-1: only selects the outgoing interface
            addr = s.getsockname()[0]
    except OSError:
        return None
    return None if addr.startswith("127.") or addr == "0.0.0.0" else addr


def serve_urls(host: str, port: int) -> tuple[list[str], str | None]:
    """(URLs to print, network warning or None) for a bound host.

    Loopback: one URL, no warning. Every interface (0.0.0.0, ::, ""): this machine's URL and,
    if known, its network address; another host: that URL. Both warn that the sandbox is reachable
    from the network (it has no login: whoever reaches the port drives it and uploads scenes).
    """
    def url(h: str) -> str:
        return f"http://[{h}]:{port}" if ":" in h and not h.startswith("[") else f"http://{h}:{port}"

    if _is_loopback(host):
        return [url("127.0.0.1" if host.lower().startswith("localhost") else host)], None
    if host in ("0.0.0.0", "", "::", "[::]"):
        urls = [url("127.0.0.1")]
        lan = _lan_address()
        if lan is not None:
            urls.append(url(lan))
        where = "on every interface"
    else:
        urls = [url(host)]
        where = f"at {host}"
    flag = host if host else "''"
    return urls, (f"the sandbox is reachable from the network {where} (--host {flag}): anyone who can "
                  f"reach port {port} can drive it and upload scenes — there is no login")


def main(args: argparse.Namespace) -> int:
    # imported here: the CLI imports every command to build its parser, and `run` must not import viser
    from ispace_viz.app.replay.folders import load_replay
    from ispace_viz.app.serve.factory import build_app
    from ispace_viz.app.serve.warm import start_warmup
    from ispace_viz.learn.storage import ReplayLoadError

    result = None
    if args.replay:
        try:
            result = load_replay(args.replay)  # before any server starts: a bad folder is one line, exit 2
        except ReplayLoadError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    scene = args.scene if args.scene is not None or result is None else Path(args.replay) / "scene.toml"
    if args.sessions == "per-client":
        return _serve_classroom(args, scene, result)
    session = build_app(scene, args.host, args.port)
    server = session.server
    for w in session.live.loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    if args.paused:
        session.live.pause()
    if result is not None:  # opens the replay view (the live loop pauses until "Back to live sandbox")
        session.replay.install(result, f"loaded from {args.replay}")
        print(f"replay: {args.replay} (scene '{result.scene.name}')", flush=True)
        if session.replay.stale:
            print(f"warning: the replay does not match the live scene ({', '.join(session.replay.stale_parts)} "
                  "differ); it is shown marked stale", file=sys.stderr)
    urls = _announce_port(args, server, "")
    print(f"ispace-viz sandbox: {'  '.join(urls)}  (scene '{session.live.scene.name}', Ctrl-C stops)", flush=True)
    session.start()
    warmup = start_warmup(session.live.scene)  # the compiled kernels, off the critical path

    def stop() -> None:
        warmup.stop(timeout=5.0)
        session.stop()
        server.stop()

    return _serve_until_interrupted(stop)


def _announce_port(args: argparse.Namespace, server, warning_suffix: str) -> list[str]:
    """Say when the asked port was taken and warn when the host exposes the sandbox; the URLs."""
    actual = server.get_port()
    if args.port and actual != args.port:
        print(f"port {args.port} is taken; serving on port {actual} instead", file=sys.stderr)
    urls, warning = serve_urls(args.host, actual)
    if warning is not None:
        print(f"warning: {warning}{warning_suffix}", file=sys.stderr)
    return urls


def _serve_until_interrupted(stop) -> int:
    """Serve until Ctrl-C, then ``stop()`` everything and say so.

    Ctrl-C is made to raise KeyboardInterrupt even when the process was started with SIGINT ignored
    (a shell's background job inherits that, and Python then installs no handler): measured, such a
    server never stopped on Ctrl-C.
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        stop()
        print("stopped", flush=True)
    return 0


def _serve_classroom(args: argparse.Namespace, scene: str | Path | None, result) -> int:
    """``--sessions per-client``: one sandbox per browser, each started when it connects."""
    from ispace_viz.app.serve.factory import build_classroom
    from ispace_viz.app.serve.warm import start_warmup

    def on_session(session) -> None:
        if result is not None:
            session.replay.install(result, f"loaded from {args.replay}")

    def notify(line: str) -> None:
        print(line, flush=True)

    classroom = build_classroom(scene, args.host, args.port, max_clients=args.max_clients, paused=args.paused,
                                on_session=on_session, notify=notify)
    server = classroom.server
    for w in classroom.loaded.warnings:
        print(f"warning: {w}", file=sys.stderr)
    urls = _announce_port(args, server, " (per-client: each browser gets a sandbox; replay folders are saved on "
                                        "this machine)")
    print(f"ispace-viz sandbox: {'  '.join(urls)}  (per-client: one sandbox per browser, at most "
          f"{args.max_clients}; scene '{classroom.loaded.scene.name}', Ctrl-C stops)", flush=True)
    warmup = start_warmup(classroom.loaded.scene)

    def stop() -> None:
        warmup.stop(timeout=5.0)
        classroom.stop()
        server.stop()

    return _serve_until_interrupted(stop)
