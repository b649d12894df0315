"""The one raw viser websocket client (no browser): the classroom and walker tests and the
benchmarks' load, memory and live-loop rows drive it.

It speaks viser 1.1's wire protocol as ``viser.infra._infra`` defines it:

* connect with the subprotocol ``viser-v<version>``; the first message sent is a
  ``ViewerCameraMessage`` (viser counts a client as connected only after it);
* client → server frames are plain msgpack of the message's dict (with its ``type`` name);
* server → client frames are ``[8 B inner size][8 B compressed size][zstd msgpack][padding]
  [binary buffers, 8-byte aligned]``; the msgpack holds ``messages``, ``timestampSec`` and
  ``binaryBufferLengths``, and each numpy array in a message is a placeholder
  ``{"__binary_index": i, "dtype": ...}`` for one of the raw buffers.

:class:`RawClient` keeps what a browser would: the GUI components (by uuid, with their props
and value) and the scene nodes (by name: position, orientation, props), and timestamps the pose
updates of one node so the pushes per second and the time until a change shows are measurable.
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

import msgspec
import numpy as np
import viser
import zstandard
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

ROBOT_NODE = "/live/robot"
ARROWS_NODE = "/live/field/arrows"


def decode_frame(frame: bytes) -> list[dict]:
    """The messages of one server → client frame (numpy arrays for the binary placeholders)."""
    inner_size = int.from_bytes(frame[0:8], "little")
    comp_size = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16:16 + comp_size], max_output_size=inner_size)
    payload = msgspec.msgpack.decode(inner)
    buffers = []
    offset = 16 + comp_size
    view = memoryview(frame)
    for n in payload.get("binaryBufferLengths", ()):
        offset += (8 - offset % 8) % 8
        buffers.append(view[offset:offset + n])
        offset += n

    def resolve(v: Any) -> Any:
        if isinstance(v, dict):
            if "__binary_index" in v and "dtype" in v:
                return np.frombuffer(buffers[v["__binary_index"]], dtype=np.dtype(v["dtype"]))
            return {k: resolve(x) for k, x in v.items()}
        if isinstance(v, list):
            return [resolve(x) for x in v]
        return v

    return [resolve(m) for m in payload["messages"]]


def camera_message(position=(0.0, -6.0, 5.0), look_at=(0.0, 0.0, 0.0)) -> dict:
    return {"type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0), "position": tuple(position), "fov": 0.9,
            "near": 0.01, "far": 1000.0, "image_height": 640, "image_width": 1024, "look_at": tuple(look_at),
            "up_direction": (0.0, 0.0, 1.0)}


class RawClient:
    """One websocket "browser" of a viser server, receiving in its own thread.

    Args:
        port: the server's port.
        send_camera: send the first ViewerCameraMessage at once (a browser does).
        watch: the scene node whose position updates are timestamped (the robot).
    """

    def __init__(self, port: int, host: str = "127.0.0.1", send_camera: bool = True, watch: str = ROBOT_NODE) -> None:
        self.ws = connect(f"ws://{host}:{port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                          open_timeout=20, compression=None)
        self.watch = watch
        self.lock = threading.RLock()  # predicates of wait_for read under it
        self.changed = threading.Condition(self.lock)
        self.gui: dict[str, dict] = {}  # uuid → {"type", "value", "props", "container_uuid"}
        self.nodes: dict[str, dict] = {}  # name → {"type", "owner", "props", "position", "wxyz"}
        self.counts: Counter[str] = Counter()
        self.frames = 0
        self.bytes = 0
        self.poses: list[tuple[float, tuple[float, float, float]]] = []  # (receive time, position)
        self.node_updates: dict[str, list[float]] = {}  # name → receive times of prop updates
        self.gui_updates: Counter[str] = Counter()  # uuid → GuiUpdateMessages received for it
        self.closed = False
        self._thread = threading.Thread(target=self._run, name="raw-viser-client", daemon=True)
        self._thread.start()
        if send_camera:
            self.send(camera_message())

    # ---- sending ---------------------------------------------------------------------------
    def send(self, message: dict) -> None:
        self.ws.send(msgspec.msgpack.encode(message))

    def set_value(self, label: str, value: Any) -> None:
        """What moving a slider (typing a number) does in a browser: a GuiUpdateMessage."""
        self.send({"type": "GuiUpdateMessage", "uuid": self.uuid(label), "updates": {"value": value}})

    def click(self, label: str, folder: str | None = None) -> None:
        """A button press (a GuiUpdateMessage with value True, as viser's client sends); ``folder``: the
        button inside that folder (two panels may each have a "Play")."""
        uid = self.uuid(label, "GuiButtonMessage", folder)
        self.send({"type": "GuiUpdateMessage", "uuid": uid, "updates": {"value": True}})

    def close(self) -> None:
        self.closed = True
        try:
            self.ws.close()
        finally:
            self._thread.join(timeout=5.0)

    # ---- what was received -------------------------------------------------------------------
    def uuid(self, label: str, kind: str | None = None, folder: str | None = None) -> str:
        """The first GUI element with this label (and message type, e.g. "GuiButtonMessage"; and directly
        inside a folder of that label)."""
        with self.lock:
            inside = None if folder is None else self._folders(folder)
            for uid, c in self.gui.items():
                if (c["props"].get("label") == label and (kind is None or c["type"] == kind)
                        and (inside is None or c.get("container_uuid") in inside)):
                    return uid
        where = "" if folder is None else f" in the {folder!r} folder"
        raise KeyError(f"no GUI element labelled {label!r}{where}")

    def _folders(self, label: str) -> set[str]:
        """The uuids of the folders with this label (call holding :attr:`lock`)."""
        return {u for u, c in self.gui.items() if c["type"] == "GuiFolderMessage" and c["props"].get("label") == label}

    def value(self, label: str) -> Any:
        uid = self.uuid(label)
        with self.lock:
            return self.gui[uid].get("value")

    def markdown_in(self, folder_label: str) -> list[str]:
        """The text of the markdown elements directly inside a folder."""
        with self.lock:
            folders = self._folders(folder_label)
            return [c["props"].get("_markdown", "") for c in self.gui.values()
                    if c["type"] == "GuiMarkdownMessage" and c.get("container_uuid") in folders]

    def markdowns(self) -> list[str]:
        with self.lock:
            return [c["props"].get("_markdown", "") for c in self.gui.values() if c["type"] == "GuiMarkdownMessage"]

    @property
    def client_id(self) -> int | None:
        """This connection's viser client id (the owner stamped on its own scene nodes), once known."""
        with self.lock:
            for n in self.nodes.values():
                if n.get("owner"):
                    return int(n["owner"])
        return None

    def node(self, name: str) -> dict | None:
        with self.lock:
            n = self.nodes.get(name)
            return dict(n) if n is not None else None

    def wait_for(self, predicate: Callable[[RawClient], bool], timeout: float = 10.0) -> bool:
        end = time.monotonic() + timeout
        with self.changed:
            while True:
                if predicate(self):
                    return True
                left = end - time.monotonic()
                if left <= 0 or self.closed:
                    return bool(predicate(self))
                self.changed.wait(min(left, 0.1))

    # ---- receiving ---------------------------------------------------------------------------
    def _run(self) -> None:
        try:
            while True:
                frame = self.ws.recv()
                if isinstance(frame, str):
                    continue
                now = time.perf_counter()
                messages = decode_frame(frame)
                with self.changed:
                    self.frames += 1
                    self.bytes += len(frame)
                    for m in messages:
                        self._apply(m, now)
                    self.changed.notify_all()
        except (ConnectionClosed, OSError):
            pass
        finally:
            with self.changed:
                self.closed = True
                self.changed.notify_all()

    def _apply(self, m: dict, now: float) -> None:
        kind = m.get("type", "?")
        self.counts[kind] += 1
        if "uuid" in m and "props" in m and kind.startswith("Gui"):  # a GUI component is created
            self.gui[m["uuid"]] = {"type": kind, "value": m.get("value"), "props": dict(m["props"]),
                                   "container_uuid": m.get("container_uuid")}
        elif kind == "GuiUpdateMessage":
            self.gui_updates[m["uuid"]] += 1
            c = self.gui.get(m["uuid"])
            if c is not None:
                for k, v in m["updates"].items():
                    if k == "value":
                        c["value"] = v
                    else:
                        c["props"][k] = v
        elif kind == "GuiRemoveMessage":
            self.gui.pop(m["uuid"], None)
        elif "name" in m and "props" in m:  # a scene node is created
            self.nodes[m["name"]] = {"type": kind, "owner": m.get("owner", ""), "props": dict(m["props"]),
                                     "position": None, "wxyz": None}
        elif kind == "SetPositionMessage":
            n = self.nodes.setdefault(m["name"], {"type": "?", "owner": m.get("owner", ""), "props": {}})
            n["position"] = tuple(m["position"])
            if m["name"] == self.watch:
                self.poses.append((now, tuple(m["position"])))
        elif kind == "SetOrientationMessage":
            self.nodes.setdefault(m["name"], {"type": "?", "props": {}})["wxyz"] = tuple(m["wxyz"])
        elif kind == "SetSceneNodeVisibilityMessage":
            self.nodes.setdefault(m["name"], {"type": "?", "props": {}})["visible"] = bool(m["visible"])
        elif kind == "SceneNodeUpdateMessage":
            n = self.nodes.get(m["name"])
            if n is not None:
                n["props"].update(m["updates"])
            self.node_updates.setdefault(m["name"], []).append(now)
        elif kind == "RemoveSceneNodeMessage":
            self.nodes.pop(m["name"], None)
