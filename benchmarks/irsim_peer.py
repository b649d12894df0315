"""IR-SIM (``pip install ir-sim``) as the peer: the same worlds as ours, display off.

IR-SIM reads its world from YAML; we write it to a temporary file from the same numbers as our
benchmark scenes. Anything IR-SIM prints goes to stderr so ``--json`` stdout stays one object.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

from benchmarks.scenes import FIVE_OBSTACLES, SCAN_POSE, THREE_ZONES, ZONE_RADIUS_M


def available() -> str | None:
    """None if IR-SIM imports, else the reason."""
    try:
        with contextlib.redirect_stdout(sys.stderr):
            import irsim  # noqa: F401
    except Exception as e:  # noqa: BLE001 - any import failure means "not available"
        return f"ir-sim not importable ({e.__class__.__name__}: {e}); install with pip install -e '.[bench]'"
    return None


def _world(obstacles, radius: float, robot_state, lidar_beams: int | None) -> str:
    sensors = ""
    if lidar_beams:
        sensors = (
            "    sensors:\n"
            "      - type: 'lidar2d'\n"
            "        range_min: 0\n"
            "        range_max: 3.0\n"
            "        angle_range: 6.283185307179586\n"
            f"        number: {lidar_beams}\n"
        )
    states = ", ".join(f"[{x}, {y}, 0]" for x, y in obstacles)
    return (
        "world:\n  height: 10\n  width: 10\n  step_time: 0.01\n  sample_time: 0.01\n  offset: [0, 0]\n"
        "  collision_mode: 'stop'\n  control_mode: 'auto'\n"
        "robot:\n  - kinematics: {name: 'acker'}\n"
        "    shape: {name: 'rectangle', length: 0.7, width: 0.4, wheelbase: 0.5}\n"
        f"    state: [{robot_state[0]}, {robot_state[1]}, {robot_state[2]}, 0]\n"
        "    goal: [9, 9, 0]\n    vel_max: [0.5, 1.0]\n    behavior: {name: 'dash'}\n"
        + sensors
        + f"obstacle:\n  - number: {len(obstacles)}\n    distribution: {{name: 'manual'}}\n"
        f"    shape:\n      - {{name: 'circle', radius: {radius}}}\n    state: [{states}]\n"
    )


#: Every environment made stays referenced until the process ends: IR-SIM removes its loguru sinks
#: in a finalizer, and a finalizer run by the garbage collector inside the next environment's
#: ``logger.add`` deadlocks on loguru's lock (seen here: the second ``irsim.make`` hung).
_ENVS: list = []


def make_env(yaml_text: str):
    import irsim

    fd, path = tempfile.mkstemp(suffix=".yaml", prefix="ispace_bench_")
    with os.fdopen(fd, "w") as f:
        f.write(yaml_text)
    try:
        with contextlib.redirect_stdout(sys.stderr):
            env = irsim.make(path, display=False, disable_all_plot=True, log_level="ERROR")
    finally:
        os.unlink(path)
    _ENVS.append(env)
    return env


def step_env():
    """An acker robot driving to its goal among the 3 obstacles of the step row; returns (env, step)."""
    env = make_env(_world(THREE_ZONES, ZONE_RADIUS_M, (1.0, 1.0, 0.785), None))

    def step() -> None:
        with contextlib.redirect_stdout(sys.stderr):
            env.step()
            if env.done():
                env.reset()

    return env, step


def lidar(beams: int = 200):
    """IR-SIM's lidar2d with `beams` beams at the scan pose among the 5 obstacles; returns (lidar, scan)."""
    import numpy as np

    env = make_env(_world(FIVE_OBSTACLES, 0.4, SCAN_POSE, beams))
    sensor = env.robot.sensors[0]
    state = np.array([[SCAN_POSE[0]], [SCAN_POSE[1]], [SCAN_POSE[2]], [0.0]])

    def scan():
        with contextlib.redirect_stdout(sys.stderr):
            sensor.step(state)
        return sensor.range_data

    return sensor, scan
